"""Plan-view regions of each layer: pattern + params -> shapely regions.

Facet edges, walls and channels are exact half-plane offsets (mitred), never
rounded buffers; only the relief holes are polygons, with at most
``chord_tol_mm`` between chord and arc.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon, box

from . import tol
from .errors import ParamError
from .params import Params
from .labels import module_marks
from .pattern import Pattern, Sheet

_FAR = 1e6  # a half-plane is a box this far out, mm


@dataclass(frozen=True)
class Regions:
    """The sheet's plan-view regions, one per layer, in the pattern frame.

    Attributes:
        base: TPU base, ``z in [0, t3]`` (relief holes cut out).
        walls: TPU walls, ``z in [t3, t3+t1+t2]`` (holes cut out).
        nylon: nylon facets, ``z in [t3, t3+t1]``.
        overhang: the seam facets' overhang, ``z in [t3-step, t3]``.
        cover: TPU cover, ``z in [t3+t1, t3+t1+t2]``.
        top: walls and cover together, the TPU at ``[t3+t1, t3+t1+t2]``.
        holes: the relief-hole polygons, interior holes then edge notches.
        outline: the base before the relief holes are cut.
        walls_full: the walls before the relief holes are cut.
        module: one module's regions (a one-module sheet), of which the
            others are copies: checks of in-plane widths run on it.
        module_step: the copies' spacing in y, in grid steps (tol.GRID_MM).
        hole_sites: (H, 3) centre x, y and diameter of each of ``holes``.
        sheet: which part of the boom this is (all of it, by default).
        ply_low, ply_high: a jointed sheet's laps: its base runs on as the
            lower ply ``z in [0, t3-step]`` (male end) or starts as the upper
            ply ``z in [t3-step, t3]`` (female end); empty on other sheets.
        variants: (lower, upper, label) -> that module's regions, for the
            modules that are not copies of ``module`` (a sheet's end modules).
        label, top_label: the number debossed one layer into the cover
            (segments only), and the cover's top layer without it.
    """

    base: shapely.Geometry
    walls: shapely.Geometry
    nylon: shapely.Geometry
    overhang: shapely.Geometry
    cover: shapely.Geometry
    top: shapely.Geometry
    holes: tuple[Polygon, ...]
    outline: shapely.Geometry
    walls_full: shapely.Geometry
    module: dict
    module_step: int
    hole_sites: np.ndarray = None
    sheet: Sheet = None
    ply_low: shapely.Geometry = shapely.Polygon()
    ply_high: shapely.Geometry = shapely.Polygon()
    base_low: shapely.Geometry = None
    base_high: shapely.Geometry = None
    variants: dict = None
    label: shapely.Geometry = shapely.Polygon()
    top_label: shapely.Geometry = None

    def layers(self, p: Params) -> dict[str, list[tuple[float, float, shapely.Geometry]]]:
        """Per material, the (z0, z1, region) slabs that make its solid."""
        return layer_stack(p, vars(self))


def layer_stack(p: Params, r, split: bool = False, split_top: bool = False) -> dict[str, list[tuple[float, float, shapely.Geometry]]]:
    """The process as data: which region fills which heights, per material.

    A joint's lap has the base in two plies, ``[0, t3 - joint_step]`` and
    ``[t3 - joint_step, t3]``; ``split`` gives a module without plies the
    same two base slabs, so that its mesh meets a jointed neighbour's at the
    same heights. A label is cut out of the cover's top layer; ``split_top``
    gives the other modules of a labelled sheet the same two cover slabs.
    """
    t1, t2, t3 = p.t1_mm, p.t2_mm, p.t3_mm
    if split or _has_plies(r):
        z = t3 - p.joint_step_mm
        base = [(0.0, z, r.get("base_low") or r["base"]), (z, t3, r.get("base_high") or r["base"])]
    else:
        base = [(0.0, t3, r["base"])]
    top = [(t3 + t1, t3 + t1 + t2, r["top"])]
    if split_top or _has(r, "label"):  # a label debossed one layer into the cover
        z = t3 + t1 + t2 - p.printer.layer_mm
        top = [(t3 + t1, z, r["top"]), (z, t3 + t1 + t2, r.get("top_label") or r["top"])]
    return {
        "tpu": [*base, (t3, t3 + t1, r["walls"]), *top],
        "nylon": [(t3 - p.seam_step_mm, t3, r["overhang"]), (t3, t3 + t1, r["nylon"])],
    }


def _has(r, key: str) -> bool:
    return r.get(key) is not None and not r[key].is_empty


def _has_plies(r) -> bool:
    return _has(r, "ply_low") or _has(r, "ply_high")


def offset_convex(poly: np.ndarray, d: float) -> np.ndarray:
    """Move every edge of a counter-clockwise convex polygon out by ``d``.

    The exact mitred offset: each vertex moves to the meeting point of its two
    offset edge lines, ``v + d (n0 + n1) / (1 + n0 . n1)``. Negative ``d``
    insets. Pure closed form, no buffering.
    """
    e = np.roll(poly, -1, axis=0) - poly
    nrm = np.stack([e[:, 1], -e[:, 0]], -1) / np.linalg.norm(e, axis=1, keepdims=True)
    n_prev = np.roll(nrm, 1, axis=0)
    return poly + d * (n_prev + nrm) / (1 + np.sum(n_prev * nrm, axis=1, keepdims=True))


def wall_facets(pat: Pattern) -> np.ndarray:
    """The triangles that get walls: every facet, and the seam facets again at
    their wrapped place on the far edge (the pocket their overhang lands in)."""
    seam = pat.facets[np.flatnonzero(pat.seam)] + (pat.circumference, 0.0)
    return np.concatenate([pat.facets, seam])


def facet_walls(p: Params, pat: Pattern) -> np.ndarray:
    """Each facet's TPU wall, one polygon per :func:`wall_facets` triangle.

    A wall is the facet's exact mitred offset by ``d3`` less every facet (a
    sharp facet's mitre can reach past the channel into its neighbour), cut
    back from the horizontal channels (bands ``d2`` wide about every groove
    line; the sheet's lower and upper edges count as half grooves), inside the
    strip ``[0, C] x [0, H]``. Neighbouring walls are apart where a channel d1
    or d2 lies between them, so the sheet's walls are the union of these
    pieces and (but where two mitre tips meet) their area the sum: the build
    (:func:`plan`) takes the union, a metrics-only sweep (``metrics.py``) the sum.
    """
    tris = wall_facets(pat)
    outer = shapely.polygons([offset_convex(t, p.d3_mm) for t in tris])
    rings = shapely.difference(outer, shapely.union_all(shapely.polygons(tris)))
    lines = np.concatenate([[0.0], pat.groove_lines, [pat.height]])
    bands = shapely.union_all([box(-_FAR, y - p.d2_mm / 2, _FAR, y + p.d2_mm / 2) for y in lines])
    return shapely.intersection(shapely.difference(rings, bands), box(0.0, 0.0, pat.circumference, pat.height))


def circle(x: float, y: float, diameter: float, chord_tol: float) -> Polygon:
    """An inscribed regular polygon whose chords are within ``chord_tol`` of the circle.

    The segment count is the fewest whose sagitta ``r (1 - cos(pi/N))`` is at
    most the tolerance, rounded up to a multiple of 4 so the polygon keeps the
    circle's symmetry about the groove centre line. Vertices sit half a step
    off the axes, so a hole as wide as its channel (the authors' 1.5 mm hole
    in a 1.5 mm channel) stays a sagitta clear of the walls instead of
    touching them at a single vertex.
    """
    r = diameter / 2
    n = 4 if chord_tol >= r else math.ceil(math.pi / math.acos(1 - chord_tol / r))
    n = max(8, 4 * math.ceil(n / 4))
    a = (np.arange(n) + 0.5) * (2 * math.pi / n)
    return Polygon(np.c_[x + r * np.cos(a), y + r * np.sin(a)])


def circles(sites: np.ndarray, chord_tol: float) -> np.ndarray:
    """:func:`circle` at each ``(x, y, diameter)`` row of ``sites``, as an array
    of polygons made together (the same coordinates, one shapely call per size)."""
    sites = np.asarray(sites, float).reshape(-1, 3)
    out = np.empty(len(sites), dtype=object)
    for d in np.unique(sites[:, 2], return_counts=True)[0]:  # (counts: a plain np.unique imports numpy.ma, 30 ms)
        unit = np.asarray(circle(0.0, 0.0, d, chord_tol).exterior.coords)[:-1]  # r cos(a), r sin(a)
        rows = np.flatnonzero(sites[:, 2] == d)
        out[rows] = shapely.polygons(sites[rows, None, :2] + unit)
    return out


def segments_for(diameter: float, chord_tol: float) -> int:
    """How many sides :func:`circle` gives a hole (for reports and benchmarks)."""
    return len(circle(0, 0, diameter, chord_tol).exterior.coords) - 1


def chord(poly: Polygon, x: float) -> tuple[float, float]:
    """The y-interval a convex polygon covers on the vertical line at ``x``
    (NaN, NaN where the line misses it)."""
    _, y0, _, y1 = poly.intersection(LineString([(x, -_FAR), (x, _FAR)])).bounds
    return y0, y1


def _seam_chord(poly: Polygon) -> tuple[float, float]:
    """:func:`chord` on the seam line x = 0, which must cross the seam facets."""
    y0, y1 = chord(poly, 0.0)
    if math.isnan(y0):
        raise ParamError("seam_overlap_mm", "the seam line misses the seam facets",
                         "give seam_overlap_mm - seam_clearance_mm < length_mm / 2")
    return y0, y1


def _tile(p: Params, pat: Pattern) -> dict[str, shapely.Geometry]:
    """Every layer's region of a sheet, computed directly (exact, slower)."""
    C, H = pat.circumference, pat.height
    tris = [Polygon(t) for t in pat.facets]
    seam_idx = np.flatnonzero(pat.seam)
    seam_tris = {int(i): tris[i] for i in seam_idx}

    walls = shapely.union_all(facet_walls(p, pat))

    holes = list(circles(np.vstack([pat.holes, pat.edge_holes]), p.chord_tol_mm))
    hole_union = shapely.union_all(holes)

    # Nylon: regular facets whole; each seam facet whole right of the seam and,
    # left of it, inset by the seam clearance (it overhangs the base edge and
    # steps down by seam_step_mm there).
    right_half = box(0.0, -_FAR, _FAR, _FAR)
    left_half = box(-_FAR, -_FAR, 0.0, _FAR)
    facets, over = [], []
    for i, t in enumerate(tris):
        if i in seam_tris:
            inset = Polygon(offset_convex(pat.facets[i], -p.seam_clearance_mm)).intersection(left_half)
            facets.append(shapely.union(t.intersection(right_half), inset))
            over.append(inset)
        else:
            facets.append(t)
    walls_full = _snap(walls)
    walls_holed = walls.difference(hole_union)  # (once: the walls and the top both start from it)
    cover = _snap(shapely.union_all(tris))
    outline = _snap(_outline(p, pat))
    return {
        "strip": box(0.0, 0.0, C, H), "walls_full": walls_full, "walls": _snap(walls_holed),
        "nylon": _snap(shapely.union_all(facets)), "overhang": _snap(shapely.union_all(over)),
        "cover": cover, "top": _snap(shapely.union(walls_holed, cover)),
        "base": _snap(outline.difference(hole_union)), "outline": outline,
    }


def _outline(p: Params, pat: Pattern) -> shapely.Geometry:
    """The base before holes: the strip and the seam's fingers.

    Right (far) edge: a finger under each seam facet's chord at x = 0, so that
    wrapped it lies beneath the facet. Left edge: at each module mid-line, a
    finger filling the open channel between the seam facets' walls.
    """
    C, f = pat.circumference, p.seam_overlap_mm
    seam_idx = np.flatnonzero(pat.seam)
    right = []
    for i in seam_idx:
        y0, y1 = _seam_chord(Polygon(pat.facets[i]))
        right.append(box(C, y0, C + f, y1))
    by_row = {int(pat.rows[i]): int(i) for i in seam_idx}
    left = []
    for j in range(p.modules):
        lo = Polygon(offset_convex(pat.facets[by_row[2 * j]], p.d3_mm))
        hi = Polygon(offset_convex(pat.facets[by_row[2 * j + 1]], p.d3_mm))
        y0, y1 = _seam_chord(lo)[1], _seam_chord(hi)[0]
        if y1 > y0:
            left.append(box(-f, y0, 0.0, y1))
    return shapely.union_all([box(0.0, 0.0, C, pat.height)] + right + left)


def _stack(tile: shapely.Geometry, pitch: float, count: int) -> shapely.Geometry:
    """``count`` copies of a tile's (disjoint) parts, one tile height apart in y.

    Tiles are moved by whole grid steps (the tile height rounded to the grid),
    and rounded as GEOS's set_precision rounds (x * scale, rounded, / scale):
    a tile's top edge and the next tile's bottom edge then land on the very
    same points, and so do the walls and the base they stand on.
    """
    parts = shapely.get_parts(tile)
    if count == 1 or not len(parts):
        return tile
    step = round(pitch * tol.GRID_SCALE)
    copies = []
    for j in range(count):
        copies.extend(shapely.transform(parts, lambda c, j=j: np.round(c * tol.GRID_SCALE + (0.0, j * step)) / tol.GRID_SCALE))
    return shapely.multipolygons(copies)


def sheet_regions(p: Params, pat: Pattern, module: Pattern, sheet: Sheet | None = None, tile: dict | None = None,
         variants: dict | None = None) -> Regions:
    """Every layer's region of the sheet (pure).

    Modules are identical, so one module (``module``: the layout of a
    one-module sheet, whose edge half-grooves and half-holes are the
    interfaces) is computed exactly and stacked; only the base, continuous
    across modules, is assembled whole.

    ``sheet`` gives the kinds of the sheet's two ends (see
    :class:`~yoshifab.pattern.Sheet`); its modules are moved by whole grid
    steps, so a segment moved by whole steps again lies exactly where the
    unsegmented sheet's modules do. ``tile`` is :func:`module_tile`'s value, when the
    caller has it already, and ``variants`` a cache of its end variants (a
    boom's segments share both).
    """
    sheet = sheet or Sheet(p.modules)
    tile = tile if tile is not None else module_tile(p, module)
    cache = {} if variants is None else variants
    if sheet.first_module:  # the same sheet without marks, and its marks: the names change nothing else
        bare = sheet_regions(p, pat, module, replace(sheet, label=0, first_module=0), tile, cache)
        return _marked(p, module, tile, bare, sheet, cache)
    if not sheet.plain:
        return _sheet_regions(p, pat, module, tile, sheet, cache)
    dy = 2 * pat.pitch
    stacked = {k: _stack(tile[k], dy, p.modules) for k in ("walls_full", "walls", "nylon", "overhang", "cover", "top")}
    sites = np.vstack([pat.holes, pat.edge_holes])
    holes = tuple(circles(sites, p.chord_tol_mm))
    # The outline from the stacked tile too, so that points the walls and the
    # base share are computed once (copies computed apart may round apart).
    outline = _snap(shapely.union_all(shapely.get_parts(_stack(tile["outline"], dy, p.modules))))
    base = tile["base"] if p.modules == 1 else _base(outline, holes, len(pat.holes))
    return Regions(
        base=base, walls=stacked["walls"], nylon=stacked["nylon"], overhang=stacked["overhang"],
        cover=stacked["cover"], top=stacked["top"], holes=holes, outline=outline, walls_full=stacked["walls_full"],
        module=tile, module_step=round(dy * tol.GRID_SCALE), hole_sites=sites, sheet=sheet,
    )


def module_tile(p: Params, module: Pattern) -> dict:
    """One module's regions (``module`` is the layout of a one-module sheet)."""
    return _tile(replace(p, modules=1), module)


def shift_steps(geom: shapely.Geometry, steps: int) -> shapely.Geometry:
    """A region moved ``steps`` grid steps along y, exactly as :func:`_stack` moves copies."""
    return shapely.transform(geom, lambda c: np.round(c * tol.GRID_SCALE + (0.0, steps)) / tol.GRID_SCALE)


def _band(geom: shapely.Geometry, y0: float, y1: float) -> shapely.Geometry:
    return _snap(shapely.intersection(geom, box(-_FAR, y0, _FAR, y1)))


def end_tile(p: Params, module: Pattern, tile: dict, lower: str, upper: str, label: int = 0, number: int = 0,
             unlabelled: dict | None = None) -> dict:
    """One module's regions with its two ends of the given kinds (pure).

    The module's own frame: y from 0 to one module height, a half groove at
    each end. The joint follows the seam's principle (paper section 4.1: one
    part's protrusion meets the other's exposed base, and welded the sheet is
    as thick as anywhere else): for ``joint_lap_mm`` past the interface line,

    * the male end's base runs on as the lower ply ``[0, t3 - joint_step]``,
      a tab printed flat on the bed;
    * the female end's base there is only the upper ply ``[t3 - joint_step,
      t3]``; its first row's walls and facets stand on it as on any base.

    The lap is cut along the interface line, through the relief holes there,
    so both plies end in the half-round notches a plain sheet end has (a
    straight cut anywhere else in the channel would leave webs between the
    holes and the cut narrower than a nozzle). The male's ply is the female's
    shifted by one module: the two plies of a joint are one and the same region.

    ``label`` is a segment's number for its first facet, ``number`` the
    module's boom number for its rhombus labels (0: none): both are debossed
    one layer into the cover (``label``, ``top_label``; ``label_cells`` has
    each mark with its facet). Every other region is the unlabelled module's
    (``unlabelled``, this function's value without them, when the caller has
    it): a labelled module differs from it only there.
    """
    out = unlabelled if unlabelled is not None else _end_regions(p, module, tile, lower, upper)
    marks = module_marks(p, module, label, number)
    if not marks:
        return out
    # Each mark in a facet of its own: their union is the set of their polygons (no overlay).
    mark = marks[0][1] if len(marks) == 1 else shapely.normalize(shapely.multipolygons(
        np.concatenate([shapely.get_parts(g) for _, g in marks])))
    out = dict(out)
    out["label"] = mark
    out["label_cells"] = tuple((Polygon(module.facets[i]), g) for i, g in marks)
    out["top_label"] = _punched(out["top"], mark)
    return out


def _punched(region: shapely.Geometry, mark: shapely.Geometry) -> shapely.Geometry:
    """``region`` less ``mark``, both on the grid: each of the mark's polygons lies properly
    inside one polygon of the region (a label inside its facet's cover), so it becomes a hole
    there and its own holes (a glyph's counter) islands; no overlay, no snapping (either way
    the same points). Anything else: the overlay, snapped."""
    parts, marks = shapely.get_parts(region), shapely.get_parts(mark)
    where, part = shapely.STRtree(parts).query(marks, predicate="within")
    if len(where) != len(marks) or not np.all(shapely.contains_properly(parts[part], marks[where])):
        return _snap(shapely.difference(region, mark))
    holes: dict[int, list] = {}
    islands = []
    for m, k in zip(where, part):
        holes.setdefault(int(k), []).append(marks[m].exterior)
        islands.extend(Polygon(r) for r in marks[m].interiors)
    out = [Polygon(g.exterior, [*g.interiors, *holes[k]]) if k in holes else g for k, g in enumerate(parts)]
    return shapely.normalize(shapely.multipolygons(out + islands))


def _end_regions(p: Params, module: Pattern, tile: dict, lower: str, upper: str) -> dict:
    """:func:`end_tile` without labels."""
    if lower == upper == "plain":
        return tile
    step = round(module.height * tol.GRID_SCALE)
    top_y = step / tol.GRID_SCALE
    C, M = module.circumference, p.end_margin_mm
    edge = module.edge_holes
    notch = {"lower": edge[edge[:, 1] < top_y / 2], "upper": edge[edge[:, 1] > top_y / 2]}
    cut = [module.holes]
    full, low, high = tile["outline"], shapely.Polygon(), shapely.Polygon()
    # The lap with its half notches, cut once: the female's ply, and shifted the male's.
    notches = shapely.union_all(circles(notch["lower"], p.chord_tol_mm))
    lap_raw = _band(tile["outline"], 0.0, p.joint_lap_mm)
    lap = _snap(shapely.difference(lap_raw, notches))
    raw = []  # the laps before their notches, for the outline
    if lower != "margin":
        cut.append(notch["lower"])
    if upper != "margin":
        cut.append(notch["upper"])
    if lower == "margin":
        full = shapely.union(full, box(0.0, -M, C, 0.0))
    elif lower == "female":
        full, high = shapely.difference(full, box(-_FAR, -_FAR, _FAR, p.joint_lap_mm)), lap
        raw.append(lap_raw)
    if upper == "margin":
        full = shapely.union(full, box(0.0, top_y, C, top_y + M))
    elif upper == "male":
        low = shift_steps(lap, step)
        raw.append(shift_steps(lap_raw, step))
    sites = np.vstack(cut)
    hole_union = shapely.union_all(circles(sites, p.chord_tol_mm))
    out = dict(tile)
    outline = _snap(shapely.union_all([full, *raw]))
    full = _snap(shapely.difference(full, hole_union))
    out.update(outline=outline, base=full, ply_low=low, ply_high=high, hole_sites=sites,
               base_low=_snap(shapely.union(full, low)), base_high=_snap(shapely.union(full, high)))
    if "margin" in (lower, upper):  # walls keep no notch at a solid end
        out["walls"] = _snap(tile["walls_full"].difference(hole_union))
        out["top"] = _snap(shapely.union(out["walls"], tile["cover"]))
    return out


def _variants(p: Params, module: Pattern, tile: dict, ends, cache: dict) -> dict:
    """The regions of each kind of module in ``ends`` (lower, upper, label, number), made once
    into ``cache``: a marked module's are its unmarked ones' and its marks (:func:`end_tile`)."""
    for k in dict.fromkeys(ends):
        if k not in cache:
            bare = (*k[:2], 0, 0)
            if bare not in cache:
                cache[bare] = end_tile(p, module, tile, *bare)
            cache[k] = end_tile(p, module, tile, *k, unlabelled=cache[bare])
    return {k: cache[k] for k in dict.fromkeys(ends)}


def _marked(p: Params, module: Pattern, tile: dict, bare: Regions, sheet: Sheet, cache: dict) -> Regions:
    """The regions of ``sheet`` (named rhombi, and its number if a segment) from those of the same
    sheet unmarked (``bare``): the same regions, and each module's marks and top layer without them."""
    ends = sheet.module_ends()
    variants = _variants(p, module, tile, ends, cache)
    pieces = [(variants[k], j * bare.module_step) for j, k in enumerate(ends)]
    marks = [shift_steps(shapely.get_parts(v["label"]), off) for v, off in pieces if v.get("label") is not None]
    if not marks:  # no name fits: the print is the unmarked sheet's
        return replace(bare, sheet=sheet)
    label = shapely.multipolygons(np.concatenate(marks))  # disjoint: each module's marks lie inside its own facets
    top_label = shapely.multipolygons(np.concatenate([shift_steps(shapely.get_parts(v.get("top_label") or v["top"]), off)
                                                      for v, off in pieces]))
    return replace(bare, sheet=sheet, variants={k: v for k, v in variants.items() if v is not tile}, label=label,
                   top_label=top_label)


def _sheet_regions(p: Params, pat: Pattern, module: Pattern, tile: dict, sheet: Sheet, cache: dict) -> Regions:
    """The regions of a sheet with joint, margin or label ends: each module a
    copy of ``tile`` or, at the sheet's ends, of its end variant."""
    step = round(2 * pat.pitch * tol.GRID_SCALE)
    ends = sheet.module_ends()
    variants = _variants(p, module, tile, ends, cache)
    pieces = [(variants[k], j * step) for j, k in enumerate(ends)]

    def stacked(key):
        parts = [shift_steps(g[~shapely.is_empty(g)], off) for v, off in pieces if v.get(key) is not None
                 for g in [shapely.get_parts(v[key])]]  # each module's parts in one call
        return shapely.multipolygons(np.concatenate(parts)) if parts else shapely.Polygon()

    def whole(key):
        return _snap(shapely.union_all(shapely.get_parts(stacked(key))))

    layers = {k: stacked(k) for k in ("walls_full", "walls", "nylon", "overhang", "cover", "top")}
    sites = np.vstack([v.get("hole_sites", np.vstack([module.holes, module.edge_holes])) + (0.0, off / tol.GRID_SCALE, 0.0)
                       for v, off in pieces])
    sites = np.unique(np.round(sites, 5), axis=0, return_counts=True)[0]  # a site shared by two modules, once
    sites = sites[np.lexsort((sites[:, 0], sites[:, 1]))]
    base, low, high = whole("base"), whole("ply_low"), whole("ply_high")
    outline = whole("outline")
    label = whole("label")
    top_label = shapely.multipolygons([shift_steps(g, off) for v, off in pieces
                                       for g in shapely.get_parts(v.get("top_label") or v["top"])])
    holes = circles(sites, p.chord_tol_mm)
    cuts = shapely.intersects(holes, outline)  # the sites whose holes cut this sheet
    sites, holes = sites[cuts], holes[cuts]
    return Regions(
        base=base, walls=layers["walls"], nylon=layers["nylon"], overhang=layers["overhang"],
        cover=layers["cover"], top=layers["top"], holes=tuple(holes),
        outline=outline, walls_full=layers["walls_full"], module=tile, module_step=step,
        hole_sites=sites, sheet=sheet, ply_low=low, ply_high=high,
        base_low=_snap(shapely.union(base, low)), base_high=_snap(shapely.union(base, high)),
        variants={k: v for k, v in variants.items() if v is not tile},
        label=label, top_label=top_label if not label.is_empty else None,
    )


def _base(outline: shapely.Geometry, holes: tuple[Polygon, ...], interior: int) -> shapely.Geometry:
    """The outline less the holes: interior holes become rings directly when
    they lie properly inside and apart (an overlay of thousands of holes is
    the slow way to the same polygon); the edge notches are cut."""
    # On the grid as set_precision puts them, without its overlay per hole (17 ms
    # for 438 holes): a convex polygon's points are far apart next to the grid.
    inner = shapely.transform(np.asarray(holes[:interior]), lambda c: np.round(c * tol.GRID_SCALE) / tol.GRID_SCALE)
    notches = list(holes[interior:])
    shell = _snap(outline.difference(shapely.union_all(notches))) if notches else outline
    if shell.geom_type == "Polygon" and not shell.interiors:
        shapely.prepare(shell)
        a, b = shapely.STRtree(inner).query(inner, predicate="intersects")
        if np.all(shapely.contains_properly(shell, inner)) and np.all(a == b):
            # Shell and holes are on the grid already: no snapping of the whole.
            return shapely.normalize(Polygon(shell.exterior, [h.exterior for h in inner]))
    return _snap(shell.difference(shapely.union_all(inner)))


def _snap(region: shapely.Geometry) -> shapely.Geometry:
    """Snap to the common grid so one point computed twice is one vertex.

    The same corner (say where a facet edge crosses the seam line) is computed
    separately in different layers; left as is, the copies differ by ~1e-14 mm,
    become two vertices of the solid, and merge into a degenerate triangle once
    written as float32.
    """
    return shapely.normalize(shapely.set_precision(region, tol.GRID_MM))


def sheet_box(reg: Regions) -> tuple[np.ndarray, np.ndarray]:
    """Plan (x, y) bounding box of the sheet: base, nylon and cover."""
    b = np.array([g.bounds for g in (reg.outline, reg.nylon, reg.cover) if not g.is_empty])
    return b[:, :2].min(0), b[:, 2:].max(0)
