"""How thin a folded module can be pressed: its layers stacked, from the design.

The kinematic 000 height (``h = L tan(beta) sin(theta)``, 11.03 mm for the default design) is where
the rigid facets lock, not where the print stops: the printed module can be pressed below it, its
creases and facets deforming (the model's own elements carry that), until the sheet's layers lie on
each other. That contact is a pure function of the design: the sheet's thickness, the TPU base ``t3``
under the facet body ``t1`` and the cover ``t2`` (the TPU walls stand as tall, ``t3`` plus ``t1 + t2``
on it: SPEC section 2), times the most facets a line along the axis crosses in a folded (000) module.
That count is read off the rigid 000 module seen along its axis: its rows are mirror images across the
mid plane, so each facet of the upper row lies over one of the lower row, and within a row a facet on
the base triangle overlaps a rhombus facet on the mid triangle (the two triangles make a hexagram in
plan) — four layers over the centre of every rhombus for n = 3.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

from shapely.geometry import Polygon
from shapely.ops import polygonize, unary_union

from ..kinematics.module import facets, module_nodes
from ..params import Params

#: Facets closer than this (mm, as a fraction of L) in plan are taken as touching, not overlapping.
EDGE_FRACTION = 1e-9


@dataclass(frozen=True)
class Stacked:
    """A folded module's stacked layers.

    Attributes:
        layers: the most facets a line along the axis crosses in the folded (000) module.
        layer_mm: one layer's thickness, the printed sheet's ``t3 + t1 + t2`` (the walls' height), mm.
        height_mm: ``layers * layer_mm``, the module's height with its layers pressed on each other, mm.
        kinematic_mm: the rigid 000 module's height, mm (where the facets lock kinematically).
    """

    layers: int
    layer_mm: float
    height_mm: float
    kinematic_mm: float

    @property
    def row_mm(self) -> float:
        """One row's share, mm: the upper row is the lower's mirror across the mid plane, so each
        piles half the layers between the mid ring and its own ring."""
        return 0.5 * self.height_mm


@lru_cache(maxsize=64)
def plan_layers(beta_deg: float, state: str = "000") -> int:
    """The most facets of one module in ``state`` over any point of its plan (seen along its axis).

    Exact: the facets' outlines cut the plan into cells (``shapely.ops.polygonize``), and each cell's
    inner point is counted against every facet (each shrunk by ``EDGE_FRACTION`` of L, so that
    facets meeting along an edge do not count as piled).
    """
    x = module_nodes(beta_deg, state, 1.0)
    tris = [Polygon(x[list(f), :2]) for f in facets(state)]
    tris = [t for t in tris if t.area > EDGE_FRACTION]  # a facet seen edge-on covers nothing
    inner = [t.buffer(-EDGE_FRACTION) for t in tris]
    cells = polygonize(unary_union([t.exterior for t in tris]))
    best = 0
    for cell in cells:
        pt = cell.representative_point()
        best = max(best, sum(t.contains(pt) for t in inner))
    return int(best)


def stacked(p: Params) -> Stacked:
    """The stacked height of a folded module of ``p``: its plan's layers times the sheet's thickness."""
    layers = plan_layers(float(p.beta_deg))
    layer = float(p.t3_mm + p.t1_mm + p.t2_mm)
    x = module_nodes(float(p.beta_deg), "000", float(p.length_mm))
    kinematic = float(x[6:9, 2].mean() - x[0:3, 2].mean())
    return Stacked(layers, layer, layers * layer, kinematic)


__all__ = ["EDGE_FRACTION", "Stacked", "plan_layers", "stacked"]

