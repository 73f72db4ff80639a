"""Pure checks -> findings; one policy decides what fails (SPEC section 4).

Every check takes values (meshes read back from the bytes that will be
written, regions, parameters) and returns a list of :class:`Finding`.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from enum import Enum

import numpy as np
import shapely

from .. import tol
from ..bodies import cross_rows, row_norms
from ..params import Params, fits_either_way


class Severity(str, Enum):
    PASS = "pass"
    INFO = "info"
    WARN = "warn"
    FAIL = "fail"


@dataclass(frozen=True)
class Finding:
    """One result of one check: what, where, measured against what limit."""

    check: str
    where: str
    value: float
    limit: float
    severity: Severity
    message: str

    def to_dict(self) -> dict:
        d = asdict(self)
        d["severity"] = self.severity.value
        return d


def verdict(findings) -> Severity:
    """The policy: the worst severity among the findings (PASS if none)."""
    order = [Severity.PASS, Severity.INFO, Severity.WARN, Severity.FAIL]
    return max((f.severity for f in findings), key=order.index, default=Severity.PASS)


def _f(check, where, value, limit, ok, message, bad=Severity.FAIL):
    return Finding(check, where, float(value), float(limit), Severity.PASS if ok else bad, message)


def is_closed_mesh(body: str, vertices: np.ndarray, triangles: np.ndarray, status: str, volume: float) -> list[Finding]:
    """Closed, consistently oriented, positive volume, no degenerate triangles.

    The mesh is the body as read back from its written STL bytes (corners
    merged by position), so float32 rounding is part of what is checked;
    ``status`` is manifold3d's verdict on that mesh (``NoError`` only for a
    closed, oriented 2-manifold) and ``volume`` its enclosed volume.
    """
    tri = vertices[triangles]
    areas = 0.5 * row_norms(cross_rows(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]))[:, 0]
    bad = areas < 1e-9
    degenerate = int(np.count_nonzero(bad))
    where_bad = f" first at {np.round(tri[bad][0].mean(0), 3).tolist()}" if degenerate else ""
    closed = status == "NoError"
    where = body
    if not closed:  # say where: the first edge not matched by exactly one opposite edge
        e = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
        key = np.sort(e, axis=1)
        _, inv, cnt = np.unique(key, axis=0, return_inverse=True, return_counts=True)
        fwd = np.zeros(len(cnt), int)
        np.add.at(fwd, inv.reshape(-1), (e[:, 0] < e[:, 1]).astype(int))
        bad = np.flatnonzero((cnt != 2) | (fwd != 1))
        if len(bad):
            first = np.flatnonzero(inv.reshape(-1) == bad[0])[0]
            where = f"{body} at {np.round(vertices[e[first]].mean(0), 3).tolist()}"
    return [
        _f("manifold.closed", where, 0 if closed else 1, 0, closed,
           "closed, consistently oriented 2-manifold" if closed else f"not a closed oriented 2-manifold ({status})"),
        _f("manifold.volume", body, volume, 0, volume > 0, f"enclosed volume {volume:.6g} mm^3"),
        _f("manifold.degenerate", body, degenerate, 0, degenerate == 0,
           f"{degenerate} triangles of zero area{where_bad}"),
    ]


def volume_matches(body: str, measured: float, planned: float, exact: float, chord_allowance: float) -> list[Finding]:
    """The solid's volume against plan area x thickness, two ways.

    ``planned`` uses the hole polygons that were extruded: the two differ by
    round-off only. ``exact`` uses true circles: they differ by at most
    ``chord_allowance`` (hole perimeter x chord tolerance x thickness).
    """
    rel = abs(measured - planned) / planned
    dev = abs(measured - exact)
    return [
        _f("volume.plan", body, rel, tol.VOLUME_RTOL, rel <= tol.VOLUME_RTOL,
           f"mesh {measured:.6g} mm^3 vs plan area x thickness {planned:.6g} mm^3"),
        _f("volume.analytic", body, dev, chord_allowance, dev <= chord_allowance + tol.VOLUME_RTOL * exact,
           f"mesh {measured:.6g} mm^3 vs exact-circle design {exact:.6g} mm^3"),
    ]


def no_overlap(volume: float) -> list[Finding]:
    return [_f("bodies.overlap", "tpu & nylon", volume, tol.OVERLAP_EPS_MM3, volume <= tol.OVERLAP_EPS_MM3,
               f"the bodies share {volume:.3g} mm^3")]


def layer_multiples(p: Params, extra: tuple[str, ...] = ()) -> list[Finding]:
    """Every layer thickness is a positive multiple of the printer's layer height
    (``extra``: the joint's step, on a sheet that has a joint)."""
    out = []
    h = p.printer.layer_mm
    for name in ("t1_mm", "t2_mm", "t3_mm", "seam_step_mm", *extra):
        t = getattr(p, name)
        k = t / h
        off = abs(k - round(k)) * h
        ok = round(k) >= 1 and off <= tol.LAYER_EPS_MM
        out.append(_f("thickness.layers", name, t, h, ok,
                      f"{t:g} mm is {k:.4g} layers of {h:g} mm" + ("" if ok else
                      f"; fix: give {name} = {max(1, round(k)) * h:g}")))
    return out


def thin_features(layer: str, region: shapely.Geometry, width: float) -> list[Finding]:
    """Parts of a region narrower than ``width``, found by morphological opening.

    Erode then dilate by ``width/2`` with mitre joins (round joins would flag
    every convex corner); what the opening removes is too thin to print.
    """
    return thin_findings(layer, thin_pieces(region, width), width)


def thin_pieces(region: shapely.Geometry, width: float) -> list[shapely.Geometry]:
    """The pieces of a region narrower than ``width`` (:func:`thin_features`' opening); of an
    array of regions, all their pieces. The opening of two regions that do not touch is the two
    openings: a region's pieces are the pieces of its parts (``checks/labels.py`` checks each
    glyph shape once, and each label's cover on its own)."""
    r = width / 2
    opened = shapely.buffer(shapely.buffer(region, -r, join_style="mitre", mitre_limit=10), r, join_style="mitre",
                            mitre_limit=10)
    # The opening is grown by a hair first so that round-off along edges it
    # kept is not reported; a piece less than half a nozzle across is a corner
    # trimmed where a hole polygon meets a straight edge, not a feature.
    opened = shapely.buffer(opened, 100 * tol.GRID_MM, join_style="mitre", mitre_limit=10)
    return [g for g in shapely.get_parts(shapely.difference(region, opened))
            if shapely.minimum_bounding_radius(g) >= width / 4]


def thin_findings(layer: str, lost: list, width: float) -> list[Finding]:
    """:func:`thin_features`' findings from its pieces: a pass, or the 20 largest pieces."""
    if not lost:
        return [_f("thickness.features", layer, width, width, True, f"no feature narrower than {width:g} mm")]
    out = []
    for g in sorted(lost, key=lambda g: -g.area)[:20]:
        c = g.representative_point()
        est = 2 * g.area / max(g.length, 1e-12)  # a sliver's width: area / half its perimeter
        out.append(_f("thickness.features", f"{layer} at ({c.x:.2f}, {c.y:.2f})", est, width, False,
                      f"a sliver of {g.area:.3g} mm^2, about {est:.3g} mm wide, is narrower than {width:g} mm",
                      bad=Severity.WARN))
    return out


def bed_fit(p: Params, size_xy) -> list[Finding]:
    """The sheet against the bed, either way round; otherwise how to split it."""
    return bed_fit_printer(p.printer, size_xy)


def bed_fit_printer(printer, size_xy) -> list[Finding]:
    """The same, for a printer alone (``yoshifab check`` has no design).

    The sheet must fit inside the bed less ``bed_margin_mm`` on every side,
    either way round (a turn is the 3MF build transform's).
    """
    sx, sy = size_xy
    bx, by = printer.bed_x_mm, printer.bed_y_mm
    m = printer.bed_margin_mm
    ux, uy = printer.usable_mm
    fits = fits_either_way(ux, uy, sx, sy)
    where = f"the {bx:g} x {by:g} mm bed" + (f" less {m:g} mm margins" if m else "")
    if fits:
        turned = printer.orientation(sx, sy)
        how = " only turned 90 deg (a build's 3MF turns it; turn an STL in the slicer)" if turned else ""
        return [_f("printability.bed", "sheet", max(sx, sy), max(ux, uy), True,
                   f"{sx:.1f} x {sy:.1f} mm fits {where}{how}")]
    long_side = max(ux, uy)
    segments = math.ceil(sy / long_side) if sx <= min(ux, uy) else math.ceil(sy / min(ux, uy))
    return [_f("printability.bed", "sheet", sy, long_side, False,
               f"{sx:.1f} x {sy:.1f} mm does not fit {where}; print it in about {segments} segments along "
               "the boom (yoshifab build splits it by itself unless told --segments 1)", bad=Severity.WARN)]


def overhang(area: float) -> list[Finding]:
    return [Finding("printability.overhang", "seam facets", float(area), 0.0, Severity.INFO,
                    f"{area:.1f} mm^2 of nylon overhangs the base edge at the seam (unsupported)")]
