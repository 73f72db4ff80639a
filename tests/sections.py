"""Plan sections of meshes read back from written files (trimesh + shapely)."""

from __future__ import annotations

import numpy as np
import shapely
import trimesh


def read_stl(path) -> trimesh.Trimesh:
    return trimesh.load(path, file_type="stl")


def section(meshes, z: float) -> shapely.Geometry:
    """Union of the meshes' sections by the horizontal plane at ``z``."""
    if isinstance(meshes, trimesh.Trimesh):
        meshes = [meshes]
    out = []
    for mesh in meshes:
        path = mesh.section(plane_origin=[0, 0, z], plane_normal=[0, 0, 1])
        if path is None:
            continue
        planar, _ = path.to_2D(to_2D=np.eye(4))
        out.extend(planar.polygons_full)
    return shapely.union_all(out)


def interior_rings(region: shapely.Geometry) -> list[shapely.Polygon]:
    return [shapely.Polygon(r) for p in shapely.get_parts(region) for r in p.interiors]


def circle_fit(ring: shapely.Polygon) -> tuple[float, float, float]:
    """Least-squares circle through a ring's vertices: x, y, diameter."""
    c = np.asarray(ring.exterior.coords)[:-1]
    a = np.c_[2 * c, np.ones(len(c))]
    sol = np.linalg.lstsq(a, (c**2).sum(1), rcond=None)[0]
    return sol[0], sol[1], 2 * np.sqrt(sol[2] + sol[0] ** 2 + sol[1] ** 2)
