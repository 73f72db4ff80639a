"""The printed hinge: a TPU strip that bends, not a pin (SPEC section 4).

Across a crease the 0.4 mm base spans an open channel ``d`` wide (d1 across
an inclined crease, d2 across a horizontal one); the walls (``d3`` wide,
``t1 + t2`` tall) and the nylon (``t1`` thick, from ``d3`` past the channel
edge) ride rigidly on its two ends. A fold of angle ``rho`` bends the strip
into a circular arc whose mid-surface keeps its length ``d`` (the neutral
surface of a bent plate is its mid-plane), radius ``R = d / rho``. In the
plane across the crease, with the left panel fixed:

* the nylon clearance is the distance between the two panels' nylon
  (rectangles ``t1`` thick, a facet height long); where they would meet,
  minus the overlap of the two stacks (how far one panel's nylon reaches
  past the other's top face);
* the wall squash is the shortest move that parts the two walls: how far
  they must give, against their width ``2 d3``;
* the hinge strain is the strip's surface strain ``(t3 / 2) / R``.

Only folds that close on the nylon side bring the nylon together; the
others open it (their strain still counts). Closed forms on four-corner
rectangles (numpy): no meshing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np


@dataclass(frozen=True)
class StripFold:
    """One fold of one channel, by the strip model.

    Attributes:
        fold_deg: the fold, degrees (closing on the nylon side if positive).
        nylon_clearance_mm: nearest distance of the two panels' nylon,
            negative when they would interpenetrate (by that depth).
        wall_squash_mm: how deep the two TPU walls would overlap (0 if they do not).
        wall_squash_fraction: that over the two walls' width ``2 d3``.
        strain: the base strip's surface strain (0.32 = 32 %).
    """

    fold_deg: float
    nylon_clearance_mm: float
    wall_squash_mm: float
    wall_squash_fraction: float
    strain: float


def panels(d: float, d3: float, t1: float, t2: float, t3: float, rho: float, length: float):
    """The two sides at a fold ``rho`` (radians, closing on the nylon side when
    positive), in the plane across the crease with the left side fixed: for
    each side its nylon and wall rectangles and its frame (origin at the
    strip's end on the mid-surface, the panel's direction, its normal)."""
    zn = t3 / 2  # the mid-surface keeps its length
    if abs(rho) < 1e-12:
        end, t, n = np.array([d / 2, zn]), np.array([1.0, 0.0]), np.array([0.0, 1.0])
    else:
        r = d / rho  # signed: negative bends the other way
        centre = np.array([-d / 2, zn + r])
        end = centre + r * np.array([math.sin(rho), -math.cos(rho)])
        t, n = np.array([math.cos(rho), math.sin(rho)]), np.array([-math.sin(rho), math.cos(rho)])
    frames = ((np.array([-d / 2, zn]), np.array([-1.0, 0.0]), np.array([0.0, 1.0])), (end, t, n))

    def rect(frame, s0, s1, w0, w1):
        o, u, v = frame
        sw = np.array([(s0, w0), (s1, w0), (s1, w1), (s0, w1)])
        return o + sw[:, :1] * u + (sw[:, 1:] - zn) * v

    nylon, wall = (d3, d3 + length, t3, t3 + t1), (0.0, d3, t3, t3 + t1 + t2)
    return [(rect(f, *nylon), rect(f, *wall), f) for f in frames]


def _sat_overlap(pa: np.ndarray, pb: np.ndarray) -> float:
    """The least overlap of two convex polygons' projections on their edge
    normals (separating axes): positive when they overlap (the shortest move
    that parts them), zero or negative when they are apart."""
    best = math.inf
    for poly in (pa, pb):
        edges = np.roll(poly, -1, axis=0) - poly
        axes = np.c_[-edges[:, 1], edges[:, 0]] / np.linalg.norm(edges, axis=1, keepdims=True)
        sa, sb = pa @ axes.T, pb @ axes.T
        best = min(best, float(np.min(np.minimum(sa.max(0), sb.max(0)) - np.maximum(sa.min(0), sb.min(0)))))
    return best


def _distance(pa: np.ndarray, pb: np.ndarray) -> float:
    """The distance between two disjoint convex polygons: the nearest corner to edge."""
    best = math.inf
    for p, q in ((pa, pb), (pb, pa)):
        a, b = q, np.roll(q, -1, axis=0)
        ab = b - a
        t = np.clip(((p[:, None, :] - a[None]) * ab[None]).sum(-1) / (ab * ab).sum(-1)[None], 0.0, 1.0)
        near = a[None] + t[..., None] * ab[None]
        best = min(best, float(np.sqrt(((p[:, None, :] - near) ** 2).sum(-1)).min()))
    return best


def _overlap(p: np.ndarray, frame, s0: float, s1: float, top: float, zn: float) -> float:
    """How far corners of ``p`` reach past the face ``w = top`` of the panel in
    ``frame`` (within its length ``s0..s1``) towards its base: the stack overlap."""
    o, u, v = frame
    c = p - o
    s, w = c @ u, c @ v + zn
    within = (s >= s0 - 1e-12) & (s <= s1 + 1e-12)
    return float(np.max(top - w[within], initial=0.0))


@lru_cache(maxsize=4096)
def strip_fold(d: float, d3: float, t1: float, t2: float, t3: float, fold_deg: float,
               length: float = 15.0) -> StripFold:
    """The strip model's figures for one fold (degrees, + closing on the nylon side).

    Where the two panels' nylon meets, the clearance is minus the overlap of
    the two stacks: how far one panel's nylon reaches past the other's top
    face (at 180 degrees, the two nylon thicknesses less the gap the bent
    strip leaves between the base tops).
    """
    rho = math.radians(fold_deg)
    (ln, lw, lf), (rn, rw, rf) = panels(d, d3, t1, t2, t3, rho, length)
    zn = t3 / 2
    # Past the other's top face is overlap, whether the rectangles still
    # intersect or (a narrow strip folded far) have passed through each other.
    depth = max(_overlap(rn, lf, d3, d3 + length, t3 + t1, zn), _overlap(ln, rf, d3, d3 + length, t3 + t1, zn))
    nylon = -depth if depth > 0 or _sat_overlap(ln, rn) > 0 else _distance(ln, rn)
    squash = max(_sat_overlap(lw, rw), 0.0)
    return StripFold(fold_deg, nylon, squash, squash / (2 * d3), (t3 / 2) * abs(rho) / d)


def strip_folds(d, d3, t1, t2, t3, fold_deg, length: float = 15.0) -> tuple[np.ndarray, np.ndarray]:
    """:func:`strip_fold`'s nylon clearance and wall squash (mm) over arrays (broadcast together).

    The points and vectors are kept as their x and y arrays: a sum over an axis of two
    (``(a * b).sum(-1)``) is numpy's slowest way to add two numbers, and it is these very
    products and sums, in this order, so the answers are the same to the bit.
    """
    d, d3, t1, t2, t3, rho = np.broadcast_arrays(*(np.asarray(x, float) for x in (d, d3, t1, t2, t3,
                                                                                  np.radians(fold_deg))))
    zn = t3 / 2
    flat = np.abs(rho) < 1e-12
    r = d / np.where(flat, 1.0, rho)
    ex = np.where(flat, d / 2, -d / 2 + r * np.sin(rho))
    ey = np.where(flat, zn, zn + r - r * np.cos(rho))
    tx, ty = np.where(flat, 1.0, np.cos(rho)), np.where(flat, 0.0, np.sin(rho))
    one, zero = np.ones_like(d), 0 * d
    left = ((-d / 2, zn), (-one, zero), (zero, one))          # origin, u, v: (x, y) each
    right = ((ex, ey), (tx, ty), (-ty, tx))

    def rect(frame, s0, s1, w0, w1):
        (ox, oy), (ux, uy), (vx, vy) = frame
        s = np.stack([s0, s1, s1, s0], -1)
        w = np.stack([w0, w0, w1, w1], -1) - zn[..., None]
        return (ox[..., None] + s * ux[..., None] + w * vx[..., None],
                oy[..., None] + s * uy[..., None] + w * vy[..., None])

    ny = (d3, d3 + length, t3, t3 + t1)
    wa = (0 * d3, d3, t3, t3 + t1 + t2)
    ln, lw, rn, rw = rect(left, *ny), rect(left, *wa), rect(right, *ny), rect(right, *wa)
    top = t3 + t1
    depth = np.maximum(_overlaps(rn, left, d3, d3 + length, top, zn), _overlaps(ln, right, d3, d3 + length, top, zn))
    clear = np.where((depth > 0) | (_sat_overlaps(ln, rn) > 0), -depth, _distances(ln, rn))
    return clear, np.maximum(_sat_overlaps(lw, rw), 0.0)


def _sat_overlaps(pa, pb) -> np.ndarray:
    """:func:`_sat_overlap` over arrays of quadrilaterals, each its corners' (x, y) arrays (..., 4)."""
    best = None
    for px, py in (pa, pb):
        ex, ey = np.roll(px, -1, axis=-1) - px, np.roll(py, -1, axis=-1) - py
        n = np.sqrt(ex * ex + ey * ey)  # np.linalg.norm of the edge
        ax, ay = -ey / n, ex / n                                           # (..., 4) the edges' normals
        sa = pa[0][..., :, None] * ax[..., None, :] + pa[1][..., :, None] * ay[..., None, :]  # (..., corner, axis)
        sb = pb[0][..., :, None] * ax[..., None, :] + pb[1][..., :, None] * ay[..., None, :]
        o = (np.minimum(sa.max(-2), sb.max(-2)) - np.maximum(sa.min(-2), sb.min(-2))).min(-1)
        best = o if best is None else np.minimum(best, o)
    return best


def _distances(pa, pb) -> np.ndarray:
    """:func:`_distance`: nearest corner to edge, both ways."""
    best = None
    for (px, py), (qx, qy) in ((pa, pb), (pb, pa)):
        abx, aby = np.roll(qx, -1, axis=-1) - qx, np.roll(qy, -1, axis=-1) - qy
        dx, dy = px[..., :, None] - qx[..., None, :], py[..., :, None] - qy[..., None, :]
        t = (dx * abx[..., None, :] + dy * aby[..., None, :]) / (abx * abx + aby * aby)[..., None, :]
        t = np.clip(t, 0.0, 1.0)
        nx, ny = qx[..., None, :] + t * abx[..., None, :], qy[..., None, :] + t * aby[..., None, :]
        o = np.sqrt((px[..., :, None] - nx) ** 2 + (py[..., :, None] - ny) ** 2).min((-1, -2))
        best = o if best is None else np.minimum(best, o)
    return best


def _overlaps(p, frame, s0, s1, top, zn) -> np.ndarray:
    """:func:`_overlap`: how far corners of ``p`` reach past the face ``w = top`` of the panel in ``frame``."""
    (ox, oy), (ux, uy), (vx, vy) = frame
    cx, cy = p[0] - ox[..., None], p[1] - oy[..., None]
    s = cx * ux[..., None] + cy * uy[..., None]
    w = cx * vx[..., None] + cy * vy[..., None] + zn[..., None]
    within = (s >= s0[..., None] - 1e-12) & (s <= s1[..., None] + 1e-12)
    return np.where(within, top[..., None] - w, 0.0).max(-1).clip(min=0.0)


#: The design the authors printed, welded and folded into its states (paper
#: section 4.1, Table 2): a design's folds are judged against this one's.
PRINTED = {"d1_mm": 1.0, "d2_mm": 1.5, "d3_mm": 0.5, "t1_mm": 0.6, "t2_mm": 0.2, "t3_mm": 0.4}

#: How much worse than the printed sample's a fold's nylon overlap may be
#: before it is a warning, mm: half a layer.
WORSE_TOL_MM = 0.05

ORIENTATIONS = ("nylon outside", "nylon inside")


@dataclass(frozen=True)
class FoldReport:
    """The strip model over every state of a design, both ways out.

    Attributes:
        folds: orientation -> state -> crease kind -> the :class:`StripFold`
            of the largest fold closing on the nylon side (0 if none does).
        strain: state -> kind -> the strip's surface strain at the largest
            fold either way.
        folded: orientation -> the worst nylon clearance in the folded state 000.
        side_out: the orientation to fold with (the one whose folded state
            clears best, if it clears), or None when neither does.
    """

    folds: dict
    strain: dict
    folded: dict
    side_out: str | None

    @property
    def margin_mm(self) -> float:
        """The worst nylon clearance of the folded state, the better way out."""
        return max(self.folded.values())


@lru_cache(maxsize=512)
def fold_report(beta_deg: float, d1_mm: float, d2_mm: float, d3_mm: float, t1_mm: float, t2_mm: float,
                t3_mm: float) -> FoldReport:
    """The strip model for every state's folds (cached: a sweep asks often)."""
    from .clearance import clearance

    d = {"inclined": d1_mm, "horizontal": d2_mm}
    both = {c.orientation: c for c in clearance(beta_deg, d1_mm, d2_mm, t1_mm + t2_mm)}
    folds = {o: {s: {k: strip_fold(d[k], d3_mm, t1_mm, t2_mm, t3_mm, rho) for k, rho in worst.items()}
                 for s, worst in both[o].worst_deg.items()} for o in ORIENTATIONS}
    strain = {s: {k: (t3_mm / 2) * math.radians(max(both[o].worst_deg[s][k] for o in ORIENTATIONS)) / d[k]
                  for k in d} for s in both[ORIENTATIONS[0]].worst_deg}
    folded = {o: min(f.nylon_clearance_mm for f in folds[o]["000"].values()) for o in ORIENTATIONS}
    best = max(ORIENTATIONS, key=lambda o: folded[o])
    return FoldReport(folds, strain, folded, best if folded[best] >= 0 else None)


@dataclass(frozen=True)
class FoldArrays:
    """:func:`fold_report`'s figures over arrays of designs, one element per design.

    Attributes:
        closed: (N,) every state's rigid module closes at the design's beta
            (where not, the figures below are NaN: the per-design model raises).
        worst_deg: (N, 2, 8, 2) the largest fold closing on the nylon side, per
            orientation (``ORIENTATIONS``), state (``STATES``) and kind
            (horizontal, inclined).
        nylon_clearance_mm, wall_squash_mm: (N, 2, 8, 2) the strip model of those folds.
        strain: (N, 8, 2) the strip's surface strain at the largest fold either way.
        folded_mm: (N, 2) per orientation the worst nylon clearance of the folded state 000.
    """

    closed: np.ndarray
    worst_deg: np.ndarray
    nylon_clearance_mm: np.ndarray
    wall_squash_mm: np.ndarray
    strain: np.ndarray
    folded_mm: np.ndarray

    @property
    def margin_mm(self) -> np.ndarray:
        """(N,) the worst nylon clearance of the folded state, the better way out."""
        return self.folded_mm.max(-1)


def fold_arrays(beta_deg, d1_mm, d2_mm, d3_mm, t1_mm, t2_mm, t3_mm, fast: bool = False) -> FoldArrays:
    """:func:`fold_report` over arrays of designs (broadcast together): the rigid
    modules of every distinct beta solved at once (``clearance.closing_folds``; ``fast``: its
    fast way, the double-root states' folds within ~1e-6 deg),
    each distinct fold's strip model once (a grid repeats them across its other axes)."""
    from .clearance import closing_folds
    from .table1 import STATES

    beta, d1, d2, d3, t1, t2, t3 = (a.reshape(-1) for a in np.broadcast_arrays(
        *(np.asarray(x, float) for x in (beta_deg, d1_mm, d2_mm, d3_mm, t1_mm, t2_mm, t3_mm))))
    betas, which = np.unique(beta, return_inverse=True)
    worst_b, closed_b = closing_folds(betas, fast)
    which = which.reshape(-1)
    closed = closed_b[which]
    worst = np.where(closed_b[:, None, None, None], worst_b, 0.0)[which]  # (N, orientation, state, kind)
    dd = np.stack([d2, d1], -1)                                             # kind 0 horizontal, 1 inclined
    clear, squash = np.empty(worst.shape), np.empty(worst.shape)
    for kind in (0, 1):
        key = np.stack([beta, dd[:, kind], d3, t1, t2, t3], -1)
        uniq, back = np.unique(key, axis=0, return_inverse=True)
        back = back.reshape(-1)
        first = np.zeros(len(uniq), np.int64)
        first[back] = np.arange(len(back))
        c, q = strip_folds(*(uniq[:, i, None, None] for i in range(1, 6)), worst[first][..., kind])
        clear[..., kind], squash[..., kind] = c[back], q[back]
    strain = (t3[:, None, None] / 2) * np.radians(worst.max(1)) / dd[:, None, :]
    folded = clear[:, :, STATES.index("000"), :].min(-1)
    for a in (worst, clear, squash, strain, folded):
        a[~closed] = np.nan
    return FoldArrays(closed, worst, clear, squash, strain, folded)


def printed_report() -> FoldReport:
    """The strip model of the design the authors printed (at the Golden Ratio angle)."""
    from ..params import GOLDEN_BETA_DEG

    return fold_report(GOLDEN_BETA_DEG, *(PRINTED[k] for k in ("d1_mm", "d2_mm", "d3_mm", "t1_mm", "t2_mm", "t3_mm")))
