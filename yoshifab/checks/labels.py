"""The rhombus labels checked like any feature: printable strokes, inside their facets.

A label is debossed one layer into the cover of its rhombus's upper facet
(``regions.rhombus_labels``); what the nozzle must print is the strokes (the
deboss) and the cover left between them, and the crease stays clear when the
strokes keep ``LABEL_INSET_MM`` from every edge of the facet.
"""

from __future__ import annotations


import numpy as np
import shapely

from .. import tol
from ..params import Params
from ..labels import design_labels
from ..regions import Regions
from . import rules
from .rules import Finding, Severity

#: How far inside its facet every stroke of a label stays, mm (clear of the walls, holes and creases).
LABEL_INSET_MM = 1.0


def label_findings(p: Params, reg: Regions) -> list[Finding]:
    """Thin features of the strokes and of the cover between them, each label's distance to
    its facet's edge, and the rhombi whose name fits no facet."""
    if reg.sheet is None or not reg.sheet.first_module:
        return []
    return check_labels(p, design_labels(p, reg.sheet, reg.module_step))


def _thin_parts(region: shapely.Geometry, width: float) -> list:
    """:func:`rules.thin_pieces` of a region of many copies of few shapes (the glyphs of every
    name): the parts apart do not touch, so the pieces are each part's; parts that are the same
    shape moved (the same points, on the grid, less their lowest corner) are opened once and
    the pieces moved with them."""
    parts = shapely.get_parts(shapely.normalize(region))
    xy, which = shapely.get_coordinates(parts, return_index=True)
    rings = shapely.get_num_interior_rings(parts)
    starts = np.r_[0, np.cumsum(np.bincount(which, minlength=len(parts)))]
    done: dict = {}
    out = []
    for k, g in enumerate(parts):
        c = xy[starts[k]:starts[k + 1]]
        corner = c.min(axis=0)
        key = (int(rings[k]), np.round((c - corner) * tol.GRID_SCALE).astype(np.int64).tobytes())
        if key not in done:
            done[key] = (corner, rules.thin_pieces(g, width))
        at, pieces = done[key]
        out += [shapely.transform(q, lambda v, d=corner - at: v + d) for q in pieces]
    return _in_order(out)


def _in_order(pieces: list) -> list:
    """In order of y, then x: the same whatever order the parts came in."""
    return sorted(pieces, key=lambda q: q.bounds[1::-1])


def check_labels(p: Params, labels) -> list[Finding]:
    """:func:`label_findings` of the given :class:`~yoshifab.labels.RhombusLabel` list."""
    if not labels:
        return [Finding("labels.fit", "rhombus labels", 0.0, 0.0, Severity.INFO,
                        f"n = {p.n}: rhombi are named A', B', C' for n = 3 only (the pop-out model's)")]
    drawn = [lb for lb in labels if lb.strokes is not None]
    out = []
    missing = [lb.name for lb in labels if lb.strokes is None]
    if missing:
        out.append(Finding("labels.fit", ", ".join(missing[:6]) + (" ..." if len(missing) > 6 else ""),
                           float(len(missing)), 0.0, Severity.WARN,
                           f"{len(missing)} of {len(labels)} rhombus names fit no facet 1 mm inside at 3 mm high, "
                           "or the cover is one layer: only the drawings name them; fix: a larger L or t2 of 2 layers"))
    if not drawn:
        return out
    # Each label in a facet of its own: the strokes are the set of every label's polygons (no overlay).
    nozzle = p.printer.nozzle_mm
    strokes = shapely.multipolygons(np.concatenate([shapely.get_parts(lb.strokes) for lb in drawn]))
    cover = shapely.union_all([lb.facet for lb in drawn]).difference(strokes)
    out += rules.thin_findings("labels (strokes)", _thin_parts(strokes, nozzle), nozzle)
    out += rules.thin_features("labels (cover between strokes)", cover, nozzle)
    gaps = shapely.distance(shapely.boundary(shapely.polygons([shapely.get_exterior_ring(lb.facet) for lb in drawn])),
                            [lb.strokes for lb in drawn])
    k = int(gaps.argmin())
    ok = gaps[k] >= LABEL_INSET_MM - tol.GRID_MM
    out.append(Finding("labels.inside", drawn[k].name, float(gaps[k]), LABEL_INSET_MM,
                       Severity.PASS if ok else Severity.FAIL,
                       f"{len(drawn)} rhombus labels, each at least {gaps[k]:.3f} mm inside its facet (the least: "
                       f"{drawn[k].name})" + ("" if ok else f", less than {LABEL_INSET_MM:g} mm")))
    return out

