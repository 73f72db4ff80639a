"""The names on the print: text in strokes a nozzle prints, each rhombus's name and place.

A plan names its pops by rhombus ("3 B\u2032 out": module 3 from the base, the
rhombus at base vertex B\u2032, see ``kinematics/table1.py``); the print carries
the same names, debossed one layer into the cover of each rhombus's upper
facet (the cover faces out when the sheet is folded nylon out), so that a
person finds "3B\u2032" on a 28-module boom. The strokes are axis-aligned boxes
(seven-segment digits, A and C; B with a narrower upper bowl, not an 8; a
prime), 1.5 nozzles wide, 1 mm inside the facet; ``regions.py`` cuts them,
``checks/labels.py`` checks them and the drawings write the names at the
same places (:func:`sheet_labels`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np
import shapely
from shapely.geometry import Polygon

from . import tol
from .params import Params
from .pattern import Pattern, Sheet, layout


def _snap(region: shapely.Geometry) -> shapely.Geometry:
    """On the common grid, as ``regions._snap`` puts every region (the same points, the same vertices)."""
    return shapely.normalize(shapely.set_precision(region, tol.GRID_MM))


def _shift(geom: shapely.Geometry, steps: int) -> shapely.Geometry:
    """Moved ``steps`` grid steps along y, exactly as ``regions.shift_steps`` moves a module's copy."""
    return shapely.transform(geom, lambda c: np.round(c * tol.GRID_SCALE + (0.0, steps)) / tol.GRID_SCALE)


def _inset(tri: np.ndarray, d: float) -> Polygon:
    """A convex polygon's edges moved in by ``d``: a mitred inward offset is exact for a convex polygon."""
    return Polygon(tri).buffer(-d, join_style="mitre")


#: Seven-segment strokes of each digit: top, upper right, lower right,
#: bottom, lower left, upper left, middle. A and C are seven-segment letters;
#: B is drawn apart (:func:`_glyph`), with a narrower upper bowl than an 8.
_DIGITS = {"0": "abcdef", "1": "bc", "2": "abged", "3": "abgcd", "4": "fgbc", "5": "afgcd", "6": "afgedc",
           "7": "abc", "8": "abcdefg", "9": "abcdfg", "A": "abcefg", "C": "adef"}

#: The rhombi of a module as the planner names them (kinematics: bit 0, 1, 2 of a state), in
#: order of x on the sheet from the seam: A' is the first type-A facet pair right of the seam line.
RHOMBUS_LETTERS = ("A", "B", "C")
PRIME = "\u2032"


def _glyph(ch: str, x: float, y: float, w: float, h: float, s: float) -> list[tuple[float, float, float, float]]:
    """One character's strokes at (x, y), ``w`` x ``h``, strokes ``s`` wide, as boxes (x0, y0, x1, y1)."""
    if ch == PRIME:  # a short stroke at the top, a half-gap after the letter
        boxes = [(0, 0.6 * h, s, h)]
    elif ch == "B":  # the upper bowl one stroke narrower than the lower: not an 8
        boxes = [(0, 0, s, h), (0, h - s, w - s, h), (w - 2 * s, h / 2, w - s, h), (0, h / 2 - s / 2, w, h / 2 + s / 2),
                 (w - s, 0, w, h / 2 + s / 2), (0, 0, w, s)]
    else:
        strokes = {"a": (0, h - s, w, h), "b": (w - s, h / 2, w, h), "c": (w - s, 0, w, h / 2), "d": (0, 0, w, s),
                   "e": (0, 0, s, h / 2), "f": (0, h / 2, s, h), "g": (0, h / 2 - s / 2, w, h / 2 + s / 2)}
        boxes = [strokes[k] for k in _DIGITS[ch]]
    return [(x + a, y + b, x + c, y + d) for a, b, c, d in boxes]


def _placed(text: str, x: float, y: float, h: float, s: float) -> list[tuple[str, float, float]]:
    """Each character of ``text`` with its box's lower left corner, the text centred on (x, y):
    glyphs ``0.6 h`` wide (a prime ``s``), a quarter ``h`` apart (half that before a prime)."""
    w, gap = 0.6 * h, 0.25 * h
    adv = [s if c == PRIME else w for c in text]
    gaps = [0.0] + [gap / 2 if c == PRIME else gap for c in text[1:]]
    x0, out = x - (sum(adv) + sum(gaps)) / 2, []
    for c, a, g in zip(text, adv, gaps):
        x0 += g
        out.append((c, x0, y - h / 2))
        x0 += a
    return out


def text_boxes(text: str, x: float, y: float, h: float, s: float) -> np.ndarray:
    """The strokes of ``text`` (digits, A, B, C and a prime), ``s`` wide and ``h`` high, centred
    on (x, y): (K, 4) boxes x0, y0, x1, y1 (characters a quarter ``h`` apart do not touch)."""
    boxes = []
    for c, x0, y0 in _placed(text, x, y, h, s):
        boxes += _glyph(c, x0, y0, 0.6 * h, h, s)
    return np.array(boxes, float)


def text_region(text: str, x: float, y: float, h: float, s: float) -> shapely.Geometry:
    """:func:`text_boxes` as one region: each glyph's strokes united once per glyph and size
    (:func:`_glyph_region`) and moved into place, every glyph's parts in one call (each point
    plus its glyph's corner); the glyphs are a gap apart, so their union is the set of them."""
    placed = _placed(text, x, y, h, s)
    glyphs = [shapely.get_parts(_glyph_region(c, h, s)) for c, _, _ in placed]
    parts = np.concatenate(glyphs)
    corner = np.repeat(np.array([(x0, y0) for _, x0, y0 in placed], float), [len(g) for g in glyphs], axis=0)
    shift = np.repeat(corner, shapely.get_num_coordinates(parts), axis=0)
    return shapely.multipolygons(shapely.transform(parts, lambda xy: xy + shift))


@lru_cache(maxsize=512)
def _glyph_region(ch: str, h: float, s: float) -> shapely.Geometry:
    """One glyph's strokes as one region, its box's lower left corner at the origin."""
    return shapely.union_all(shapely.box(*np.array(_glyph(ch, 0.0, 0.0, 0.6 * h, h, s), float).T))


#: A name's heights tried, largest first (mm), and where: at the incentre, then a quarter and half
#: of the way to the facet's horizontal side (where it is wider).
LABEL_HEIGHTS_MM = (5.0, 4.0, 3.0)
_SHIFTS = (0.0, 0.25, 0.5)


def text_width(text: str, h: float, s: float) -> float:
    """How wide :func:`text_boxes` sets ``text`` (every glyph as wide as the next, a prime one stroke)."""
    return sum(s if c == PRIME else 0.6 * h for c in text) + sum(0.125 * h if c == PRIME else 0.25 * h for c in text[1:])


def _placement(nozzle_mm: float, tri: bytes, text: str) -> tuple[float, float, float] | None:
    """(height, x, y) of ``text`` in the facet ``tri`` ((3, 2) float64 bytes, counter-clockwise): the
    largest of LABEL_HEIGHTS_MM whose box (``h`` high, :func:`text_width` wide) stays 1 mm inside
    each edge; None where none fits. The box, not the strokes: the rule depends on the name's
    length only, so a sweep's closed form (:func:`names_area`) places every name as the build does."""
    return _box_placement(nozzle_mm, tri, tuple(c == PRIME for c in text))


@lru_cache(maxsize=8192)
def _box_placement(nozzle_mm: float, tri: bytes, primes: tuple[bool, ...]) -> tuple[float, float, float] | None:
    t = np.frombuffer(tri).reshape(3, 2)
    e = np.roll(t, -1, axis=0) - t
    inward = np.stack([-e[:, 1], e[:, 0]], -1) / np.linalg.norm(e, axis=1, keepdims=True)
    side = np.linalg.norm(np.roll(t, -1, axis=0) - np.roll(t, 1, axis=0), axis=1)  # opposite each corner
    centre = (side[:, None] * t).sum(0) / side.sum()
    lo = t[:, 1].min()
    wide = lo if np.sum(np.isclose(t[:, 1], lo)) == 2 else t[:, 1].max()  # the y of the horizontal side
    s = 1.5 * nozzle_mm
    text = "".join(PRIME if q else "8" for q in primes)
    for h in LABEL_HEIGHTS_MM:
        half = text_width(text, h, s) / 2
        for f in _SHIFTS:
            y = centre[1] + f * (wide - centre[1])
            corners = np.array([(-half, -h / 2), (half, -h / 2), (half, h / 2), (-half, h / 2)]) + (centre[0], y)
            if np.all(np.einsum("kij,ij->ki", corners[:, None, :] - t[None], inward) >= 1.0 - 1e-9):
                return h, float(centre[0]), float(y)
    return None


def _glyph_area(ch: str, h: float, s: float) -> float:
    return float(_glyph_region(ch, h, s).area)


def name_area(nozzle_mm: float, tri: np.ndarray, text: str) -> float:
    """The area of a name's strokes where :func:`rhombus_labels` puts it in ``tri`` (0 where it fits
    none), closed form: its glyphs' areas (they do not touch), for a sweep's metrics. Any triangle
    of the facet's shape gives the same (the rule moves with it)."""
    at = _placement(nozzle_mm, np.ascontiguousarray(tri, float).tobytes(), text)
    return 0.0 if at is None else sum(_glyph_area(c, at[0], 1.5 * nozzle_mm) for c in text)


def label_region(p: Params, module: Pattern, number: int) -> shapely.Geometry | None:
    """A number in seven-segment digits, centred on the incentre of the
    module's first regular facet (:func:`label_facet`), to be debossed one layer into its cover.

    Strokes are 1.5 nozzles wide; the number stays 1 mm inside the facet
    (clear of every crease). ``None`` when it does not fit the facet or the
    cover is a single layer.
    """
    if p.t2_mm < 2 * p.printer.layer_mm - tol.LAYER_EPS_MM:
        return None
    tri = module.facets[label_facet(module)]
    side = np.linalg.norm(np.roll(tri, -1, axis=0) - np.roll(tri, 1, axis=0), axis=1)  # opposite each corner
    centre = (side[:, None] * tri).sum(0) / side.sum()
    room = _inset(tri, 1.0)
    s = 1.5 * p.printer.nozzle_mm
    for h in (5.0, 4.0, 3.0):
        mark = text_region(str(number), centre[0], centre[1], h, s)
        if room.is_valid and room.contains(mark):
            return _snap(mark)
    return None


def label_facet(module: Pattern) -> int:
    """The facet (index into a one-module layout) that carries a segment's number: the first regular one."""
    return int(np.flatnonzero(~module.seam)[0])


def module_marks(p: Params, module: Pattern, label: int, number: int) -> tuple[tuple[int, shapely.Geometry], ...]:
    """Every mark debossed into one module's cover, as (facet index, strokes): the segment
    number ``label`` (0: none) and the names of module ``number``'s rhombi (0: none)."""
    marks = []
    if label and (g := label_region(p, module, label)) is not None:
        marks.append((label_facet(module), g))
    if number:
        marks += [(int(i), g) for (_, g), i in zip(rhombus_labels(p, module, number), rhombus_facets(module))
                  if g is not None]
    return tuple(marks)


def rhombus_facets(module: Pattern) -> np.ndarray:
    """The facet (index into a one-module layout) that carries each rhombus's
    label: the upper facet of each type-A pair (odd row; the lower one of the
    first carries a segment's number), A' B' C' in order of x from the seam."""
    n = len(module.facets) // 4
    return 2 * n + np.arange(n)


def rhombus_labels(p: Params, module: Pattern, number: int) -> tuple[tuple[str, shapely.Geometry | None], ...]:
    """(name, strokes) of each rhombus of module ``number`` (from 1 at the
    base), in the one-module frame: "3B\u2032" in strokes 1.5 nozzles wide, 5 mm
    high where it fits (else 4 or 3), 1 mm inside its facet; strokes None
    where it fits no facet or the cover is one layer. Only n = 3 has names."""
    if p.n != len(RHOMBUS_LETTERS):
        return ()
    one_layer = p.t2_mm < 2 * p.printer.layer_mm - tol.LAYER_EPS_MM
    out = []
    for letter, i in zip(RHOMBUS_LETTERS, rhombus_facets(module)):
        name = f"{number}{letter}{PRIME}"
        out.append((name, None if one_layer else _fitted_named(p.printer.nozzle_mm, np.ascontiguousarray(module.facets[i], float).tobytes(), name)))
    return tuple(out)


@lru_cache(maxsize=4096)
def _fitted_named(nozzle_mm: float, tri: bytes, name: str) -> shapely.Geometry | None:
    """A name's strokes where :func:`_placement` puts them, once per facet shape (the sheet's
    regions and its checks both ask)."""
    at = _placement(nozzle_mm, tri, name)
    return None if at is None else _snap(text_region(name, at[1], at[2], at[0], 1.5 * nozzle_mm))


def labels_area(p: Params, module: Pattern, numbers) -> float:
    """The strokes' area of every rhombus name of modules ``numbers`` (0 when p.labels is off or
    nothing is labelled): what the labels take out of the cover's top layer, mm^2."""
    if not p.labels or p.n != len(RHOMBUS_LETTERS) or p.t2_mm < 2 * p.printer.layer_mm - tol.LAYER_EPS_MM:
        return 0.0
    tris = [module.facets[i] for i in rhombus_facets(module)]
    return float(sum(name_area(p.printer.nozzle_mm, t, f"{k}{c}{PRIME}") for k in numbers
                     for c, t in zip(RHOMBUS_LETTERS, tris)))


def names_area(length_mm: float, w_mm: float, nozzle_mm: float, modules: int) -> float:
    """:func:`labels_area` of modules 1..``modules`` from the facet's size alone (base L, height w:
    the rule is the same wherever the facet lies), for a sweep's vectorized metrics."""
    tri = np.array([(0.0, 0.0), (length_mm, 0.0), (length_mm / 2, w_mm)])
    return float(sum(name_area(nozzle_mm, tri, f"{k}{c}{PRIME}") for k in range(1, modules + 1) for c in RHOMBUS_LETTERS))


@dataclass(frozen=True)
class RhombusLabel:
    """One rhombus's name on a sheet, in the sheet's frame.

    Attributes:
        name: module number and letter, "3B\u2032".
        module, letter: the boom's module number (from 1 at the base) and A, B or C.
        facet: the facet it is debossed into (its upper facet, one layer into the cover).
        strokes: the debossed strokes; None where the name fits no facet (then the
            drawings still name the rhombus, the print does not).
    """

    name: str
    module: int
    letter: str
    facet: Polygon
    strokes: shapely.Geometry | None

    @property
    def centre(self) -> tuple[float, float]:
        """Where the drawings write the name: the middle of the strokes' box (else the facet's)."""
        x0, y0, x1, y1 = (self.strokes if self.strokes is not None else self.facet).bounds
        return (x0 + x1) / 2, (y0 + y1) / 2


@lru_cache(maxsize=16)
def design_labels(p: Params, sheet: Sheet, module_step: int) -> tuple[RhombusLabel, ...]:
    """:func:`sheet_labels` of design ``p``'s ``sheet``, made once (a build's checks and its drawings both ask)."""
    return sheet_labels(p, layout(replace(p, modules=1)), sheet, module_step) if sheet.first_module else ()


def sheet_labels(p: Params, module: Pattern, sheet: Sheet, module_step: int) -> tuple[RhombusLabel, ...]:
    """Every rhombus label of a sheet whose modules are ``module_step`` grid steps apart (its
    regions' ``module_step``), placed as :func:`_sheet_regions` places its modules' labels."""
    if not sheet.first_module:
        return ()
    out, facets = [], rhombus_facets(module)
    for j in range(sheet.count):
        number = sheet.first_module + j
        for (name, g), i in zip(rhombus_labels(p, module, number), facets):
            out.append(RhombusLabel(name, number, name[len(str(number))], _shift(Polygon(module.facets[i]), j * module_step),
                                    None if g is None else _shift(g, j * module_step)))
    return tuple(out)
