"""Regions -> solids. The only module that imports manifold3d.

Each material's solid is the union of its layer slabs, each slab one
extrusion of a plan-view region. manifold3d's union is exact on the coplanar
faces where slabs meet; the result is then simplified at ``tol.WELD_TOL_MM`` so
no two vertices are closer than a float32 STL can keep apart.
"""

from __future__ import annotations

from dataclasses import dataclass

import manifold3d as m3d
import numpy as np
import shapely

from . import tol
from .errors import GeometryError


@dataclass(frozen=True)
class Solid:
    """A closed triangle mesh of one material, in millimetres.

    Attributes:
        material: ``"tpu"`` or ``"nylon"``.
        vertices: (V, 3) float64.
        triangles: (T, 3) int, counter-clockwise seen from outside.
        volume: enclosed volume, mm^3, as manifold3d computed it.
    """

    material: str
    vertices: np.ndarray
    triangles: np.ndarray
    volume: float
    manifold: m3d.Manifold

    @property
    def bounds(self) -> np.ndarray:
        return np.array([self.vertices.min(0), self.vertices.max(0)])


def cross_section(region: shapely.Geometry) -> m3d.CrossSection:
    """A shapely (multi)polygon as a manifold3d CrossSection.

    Rings are oriented first (outer counter-clockwise, holes clockwise): with
    the Positive fill rule a clockwise outer ring would give an empty section
    without any error.
    """
    contours = []
    for poly in shapely.get_parts(shapely.orient_polygons(region)):
        contours.append(np.asarray(poly.exterior.coords)[:-1])
        contours.extend(np.asarray(r.coords)[:-1] for r in poly.interiors)
    cs = m3d.CrossSection(contours, m3d.FillRule.Positive)
    if not region.is_empty and cs.is_empty():
        raise GeometryError("a non-empty region gave an empty cross-section")
    return cs


def slab(region: shapely.Geometry, z0: float, z1: float) -> m3d.Manifold:
    """The prism of a region between two heights."""
    return cross_section(region).extrude(z1 - z0).translate((0.0, 0.0, z0))


def solid(material: str, slabs) -> Solid:
    """Union a material's slabs into one checked solid.

    Args:
        material: the material's key.
        slabs: iterable of (z0, z1, region).

    Raises:
        GeometryError: manifold3d reports an error or the solid is empty.
    """
    parts = [slab(r, z0, z1) for z0, z1, r in slabs if not r.is_empty]
    body = m3d.Manifold.batch_boolean(parts, m3d.OpType.Add) if len(parts) > 1 else parts[0]
    body = body.simplify(tol.WELD_TOL_MM)
    if body.status() != m3d.Error.NoError or body.is_empty():
        raise GeometryError(f"{material} solid: manifold3d status {body.status()}")
    mesh = body.to_mesh()
    return Solid(material, np.asarray(mesh.vert_properties[:, :3], float),
                 np.asarray(mesh.tri_verts, np.int64), float(body.volume()), body)


def overlap_volume(a: Solid, b: Solid, levels) -> float:
    """Volume the two solids share, mm^3, measured on their meshes.

    Both solids are prisms between the layer heights ``levels``, so the shared
    volume is the sum over layers of the shared area of their sections at the
    layer's mid-height times its thickness. (A 3-D intersection is not used:
    on solids that touch along coplanar faces manifold3d's symbolic
    perturbation may count whole touching prisms as shared.)
    """
    z = sorted(set(levels))
    total = 0.0
    for z0, z1 in zip(z, z[1:]):
        mid = (z0 + z1) / 2
        total += (a.manifold.slice(mid) ^ b.manifold.slice(mid)).area() * (z1 - z0)
    return float(total)
