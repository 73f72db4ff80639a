"""Shape planning: the state of every module for a wanted curve, and the pops that get there.

The objective, exactly. A boom of m modules in states s_1..s_m has interface
centres c_0 = 0, c_1, .., c_m (mm, ``yoshifab shape``'s frame) and arc
length sigma_i = d(s_1) + .. + d(s_i) along its centre line (a module's
centres are d apart, Table 1). The target is a polyline P(s) by arc length,
of length S, starting at the base. A plan minimises

    J = sum_i |c_i - P(min(sigma_i, S))|^2  +  |c_m - P(S)|^2      (mm^2),

each module's top centre against the target at the same arc length, plus
the tip against the target's end. J is a sum over the modules, so a boom
grown from the base scores its prefix exactly, and two partial booms whose
last frames and arc lengths coincide have the same best future: the search
keeps the cheaper (a merge that loses nothing). Reported beside J: the RMS
and maximum distance of the centres from the target curve, the symmetric
Hausdorff and discrete Frechet distances between the centre line and the
target, the tip error (all mm), none of them the objective.

Search: every one of the 8^m sequences, vectorized in chunks, for m <= 7
(the exact baseline); above that a beam over the modules from the base,
merging coincident partial booms, ranked by J so far plus an admissible
bound on the rest (:func:`ahead`), a second beam also by the boom's axis
(:func:`search` takes the better), checked against a beam 8x as wide. Ties
are broken by fewer pops from the starting states. A planar target in one
of the boom's three bending planes is also solved exactly over the four
in-plane states (branch and bound, the beam's J the first bound) up to 12
modules, so the beam is never worse than that optimum there.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from functools import lru_cache

import numpy as np

from .contact import clearance, cores, least, touches_new
from .table1 import STATES, state_transform, table1

#: Partial booms whose end frames agree to this many L (and their arc lengths) are one.
MERGE_TOL_L = 1e-9
#: The exhaustive baseline up to this many modules (8^7 = 2.1 M sequences, about a second here).
EXHAUSTIVE_MAX = 7
#: The in-plane exact search up to this many modules.
INPLANE_MAX = 12
#: Default beam and the --quality beam.
BEAM = 32
QUALITY_BEAM = 256
#: Rotations tried as the first guess of --align free.
FREE_STARTS = 256
#: A planar target: every point this close to a bending plane (in L).
PLANAR_TOL_L = 1e-9
#: A target "starts at the base" within this distance (mm).
BASE_TOL_MM = 0.01
RHOMBI = ("A'", "B'", "C'")
_POPS = np.array([s.count("1") for s in STATES])
# The three planes through the boom axis the bends lie in: the phase psi of
# the states bending in them; with the two straight states, four states each.
_PLANES = {0.0: ("000", "111", "100", "011"), 2 * math.pi / 3: ("000", "111", "010", "101"),
           -2 * math.pi / 3: ("000", "111", "001", "110")}


@dataclass(frozen=True)
class Model:
    """One design's eight module transforms (mm) and slant heights, and its sheet thickness."""

    beta_deg: float
    length_mm: float
    thickness_mm: float
    transforms: np.ndarray = field(repr=False)  # (8, 4, 4), STATES order
    d_mm: np.ndarray = field(repr=False)        # (8,)


@lru_cache(maxsize=32)
def model(beta_deg: float, length_mm: float, thickness_mm: float) -> Model:
    """The transforms of every state at this beta and L."""
    t = np.array([state_transform(beta_deg, s, length_mm) for s in STATES])
    d = np.array([table1(beta_deg)[s].d_over_L * length_mm for s in STATES])
    t.setflags(write=False)
    d.setflags(write=False)
    return Model(beta_deg, length_mm, thickness_mm, t, d)


@dataclass(frozen=True)
class Curve:
    """A target polyline by arc length: points (N, 3) mm, cumulative lengths (N,), unit directions (N - 1, 3)."""

    points: np.ndarray
    s: np.ndarray
    unit: np.ndarray

    @property
    def length(self) -> float:
        return float(self.s[-1])

    def at(self, sigma: np.ndarray) -> np.ndarray:
        """Points at arc lengths ``sigma`` (any shape), clamped to the ends: (..., 3)."""
        sigma = np.minimum(np.maximum(sigma, 0.0), self.s[-1])
        j = np.minimum(np.searchsorted(self.s, sigma, side="right") - 1, len(self.s) - 2)
        return self.points[j] + (sigma - self.s[j])[..., None] * self.unit[j]


def curve(points) -> Curve:
    """A :class:`Curve` of a polyline; repeated points dropped."""
    p = np.asarray(points, float)
    keep = np.concatenate([[True], np.linalg.norm(np.diff(p, axis=0), axis=1) > 0])
    p = p[keep]
    if len(p) == 1:  # one distinct point: a curve of no length (the boundary refuses these)
        p = np.vstack([p, p])
    seg = np.diff(p, axis=0)
    ln = np.linalg.norm(seg, axis=1)
    s = np.concatenate([[0.0], np.cumsum(ln)])
    return Curve(p, s, seg / np.where(ln > 0, ln, 1.0)[:, None])


@dataclass(frozen=True)
class Found:
    """What one search returns: states (indices into STATES), J, flips from the start."""

    states: np.ndarray
    objective: float
    flips: int
    method: str
    beam: int | None
    optimal: bool | None
    axis_look: bool = False


# ----------------------------------------------------------------------------- the searches

def _popcount(a: np.ndarray) -> np.ndarray:
    return _POPS[a]


def _grow(mdl: Model, tgt: Curve, frames, sigma, cost, flips, level: int, m: int, start: np.ndarray,
          allowed: np.ndarray):
    """Every child of every partial boom one module further: arrays (n * k, ...), k = len(allowed)."""
    k = len(allowed)
    f = np.matmul(frames[:, None], mdl.transforms[allowed][None]).reshape(-1, 4, 4)
    sig = (sigma[:, None] + mdl.d_mm[allowed][None]).reshape(-1)
    c = f[:, :3, 3]
    step = ((c - tgt.at(sig)) ** 2).sum(1)
    if level == m - 1:
        step = step + ((c - tgt.points[-1]) ** 2).sum(1)
    cost = np.repeat(cost, k) + step
    flips = np.repeat(flips, k) + np.tile(_popcount(allowed ^ start[level]), len(frames))
    return f, sig, cost, flips


#: The modules ahead whose terms the look-ahead bounds (a sum of some of the terms still bounds J).
_AHEAD = np.array([1, 2, 3, 4, 6, 8, 11, 15, 20, 27, 36, 48, 64, 85, 113, 150, 200])


def ahead(mdl: Model, tgt: Curve, frames, sigma, level: int, m: int) -> np.ndarray:
    """A lower bound on the J still to come after ``level`` (0-based) modules: admissible, cheap.

    Module j further on is at most j * d_max from the boom's end c (the sum of
    its modules' d); its target point P(s) has s <= sigma + j * d_max, and
    |c - P(s)| - (s - sigma) only falls as s grows (P is by arc length), so
    its term is at least max(0, |c - P(sigma + j d_max)| - j d_max)^2; the tip
    term likewise against P(S). Only the modules in _AHEAD are counted,
    which keeps it a bound and its cost logarithmic in what is left.
    """
    left = m - 1 - level
    if left <= 0:
        return np.zeros(len(frames))
    c = frames[:, :3, 3]
    reach = float(mdl.d_mm.max()) * _AHEAD[_AHEAD <= left]
    far = np.linalg.norm(c[:, None] - tgt.at(sigma[:, None] + reach[None]), axis=2) - reach[None]
    tip = np.linalg.norm(c - tgt.points[-1], axis=1) - reach[-1]
    return (np.maximum(far, 0.0) ** 2).sum(1) + np.maximum(tip, 0.0) ** 2


def _order(cost: np.ndarray, flips: np.ndarray) -> np.ndarray:
    """Best first: J (to 1e-9 relative), then fewer flips, then the order given (deterministic)."""
    scale = max(float(np.abs(cost).max(initial=0.0)), 1e-300)
    return np.lexsort((flips, np.round(cost / scale, 9)))


_HASH = np.random.default_rng(20261216).integers(1, 2 ** 62, 13, dtype=np.int64) | 1


def _merge(frames, sigma, length_mm: float) -> np.ndarray:
    """Indices of the first of each group of coincident partial booms (frame and arc length).

    The frame's twelve numbers and the arc length, rounded to MERGE_TOL_L, are
    hashed to one 64-bit integer (odd multipliers, wrapping): two different
    booms share a hash with odds of about 2^-64, and a shared hash only costs
    the search a candidate, never a wrong J.
    """
    q = 1.0 / (MERGE_TOL_L * length_mm)
    key = np.concatenate([np.round(frames[:, :3, :].reshape(len(frames), -1) * (q / length_mm)),
                          np.round(sigma * q)[:, None]], axis=1).astype(np.int64)
    with np.errstate(over="ignore"):
        h = (key * _HASH).sum(1)
    _, first = np.unique(h, return_index=True)
    return np.sort(first)


def exhaustive(mdl: Model, tgt: Curve, m: int, start: np.ndarray, tail: int = 5) -> Found:
    """The optimum over all 8^m sequences (exact; m <= EXHAUSTIVE_MAX).

    The tree of sequences is grown level by level, each prefix once: the
    first m - ``tail`` levels whole, then the last ``tail`` levels below each
    of those prefixes in turn (8^5 = 32768 booms at a time, memory bounded).
    """
    every = np.arange(8)
    head = max(0, m - tail)

    def grow(frames, sigma, cost, flips, states, first, last):
        for level in range(first, last):
            frames, sigma, cost, flips = _grow(mdl, tgt, frames, sigma, cost, flips, level, m, start, every)
            states = np.concatenate([np.repeat(states, 8, axis=0), np.tile(every, len(states))[:, None]], axis=1)
        return frames, sigma, cost, flips, states

    root = grow(np.eye(4)[None], np.zeros(1), np.zeros(1), np.zeros(1, np.int64), np.zeros((1, 0), np.int64),
                0, head)
    best = (math.inf, math.inf, None)
    for i in range(len(root[0])):
        _, _, cost, flips, states = grow(*(a[i:i + 1] for a in root), head, m)
        j = _order(cost, flips)[0]
        if (cost[j], flips[j]) < best[:2]:
            best = (float(cost[j]), int(flips[j]), states[j])
    return Found(best[2], best[0], best[1], "exhaustive", None, True)


def beam(mdl: Model, tgt: Curve, m: int, width: int, start: np.ndarray, avoid_contact: bool = False,
         allowed: np.ndarray | None = None, bound: float = math.inf, axis_look: bool = False) -> Found | None:
    """Beam search from the base: keep the ``width`` best partial booms at every module.

    Partial booms are ranked by their J so far plus :func:`ahead`'s bound on
    the rest; with ``axis_look`` also by how far one module on along the
    boom's axis lands from the target (which helps where the target runs
    on smoothly and misleads at sharp corners: :func:`search` runs both).
    With ``avoid_contact`` a partial boom whose new module touches an earlier
    one (contact.py) is dropped. With a finite ``bound`` and an unlimited
    width it is branch and bound: partial booms at or above the bound are
    dropped (J only grows), the rest all kept, so the answer is exact.
    None if every partial boom was dropped.
    """
    allowed = np.arange(8) if allowed is None else np.asarray(allowed)
    frames = np.eye(4)[None]
    sigma, cost, flips = np.zeros(1), np.zeros(1), np.zeros(1, np.int64)
    history = np.zeros((1, 0), np.int64)
    trail = frames[:, None] if avoid_contact else None  # every interface frame, for the contact test
    trail_cores = np.zeros((1, 0, 6, 3)) if avoid_contact else None  # and every module's core
    for level in range(m):
        f, sig, c, fl = _grow(mdl, tgt, frames, sigma, cost, flips, level, m, start, allowed)
        parent = np.repeat(np.arange(len(frames)), len(allowed))
        state = np.tile(allowed, len(frames))
        rank = c + ahead(mdl, tgt, f, sig, level, m)  # what a partial boom costs at least, in the end
        if axis_look and math.isinf(bound) and level < m - 1:
            # the way the boom points: one mean module on along its axis, against the target there
            # (not a bound, so branch and bound leaves it out)
            dbar = float(mdl.d_mm.mean())
            rank = rank + ((f[:, :3, 3] + f[:, :3, 2] * dbar - tgt.at(sig + dbar)) ** 2).sum(1)
        keep = np.flatnonzero(rank < bound) if math.isfinite(bound) else np.arange(len(c))
        if not len(keep):
            return None
        if len(keep) > 4 * width:  # the candidates that can make the beam, before the sort
            keep = np.sort(keep[np.argpartition(rank[keep], 4 * width)[:4 * width]])
        keep = keep[_order(rank[keep], fl[keep])]
        keep = keep[_merge(f[keep], sig[keep], mdl.length_mm)]  # the first of a group is its best
        if avoid_contact:
            ok = []
            for lo in range(0, len(keep), max(width, 64)):
                part = keep[lo:lo + max(width, 64)]
                tr = np.concatenate([trail[parent[part]], f[part][:, None]], axis=1)
                old = trail_cores[parent[part], :max(level - 1, 0)]
                part = part[~touches_new(tr, mdl.length_mm, mdl.thickness_mm, old)]
                ok.append(part)
                if sum(map(len, ok)) >= width:
                    break
            keep = np.concatenate(ok) if ok else keep[:0]
        keep = keep[:width]
        if not len(keep):
            return None
        if avoid_contact:
            trail = np.concatenate([trail[parent[keep]], f[keep][:, None]], axis=1)
            trail_cores = np.concatenate([trail_cores[parent[keep]],
                                          cores(trail[:, -2:], mdl.length_mm, mdl.thickness_mm)], axis=1)
        frames, sigma, cost, flips = f[keep], sig[keep], c[keep], fl[keep]
        history = np.concatenate([history[parent[keep]], state[keep][:, None]], axis=1)
    exact = math.isfinite(bound) and width >= 8 ** m
    return Found(history[0], float(cost[0]), int(flips[0]), "beam", width, True if exact else None, axis_look)


def scores(mdl: Model, tgt: Curve, seqs: np.ndarray, start: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """J and pops from ``start`` of many sequences (n, m) at once."""
    n, m = seqs.shape
    frames = np.broadcast_to(np.eye(4), (n, 4, 4))
    sigma, cost = np.zeros(n), np.zeros(n)
    for level in range(m):
        frames = np.matmul(frames, mdl.transforms[seqs[:, level]])
        sigma = sigma + mdl.d_mm[seqs[:, level]]
        cost = cost + ((frames[:, :3, 3] - tgt.at(sigma)) ** 2).sum(1)
    cost = cost + ((frames[:, :3, 3] - tgt.points[-1]) ** 2).sum(1)
    return cost, _popcount(seqs ^ start[None]).sum(1)


def objective(mdl: Model, tgt: Curve, states: np.ndarray) -> float:
    """J of one sequence (indices into STATES), as the searches score it."""
    return float(scores(mdl, tgt, np.asarray(states)[None], np.zeros(len(states), np.int64))[0][0])


def chain_frames(mdl: Model, states: np.ndarray) -> np.ndarray:
    """(m + 1, 4, 4) interface frames of one sequence."""
    frames = [np.eye(4)]
    for s in states:
        frames.append(frames[-1] @ mdl.transforms[s])
    return np.array(frames)


# ----------------------------------------------------------------------------- planes and alignment

def bending_plane(points: np.ndarray, length_mm: float) -> float | None:
    """The phase psi of the bending plane the target lies in, or None."""
    for psi in _PLANES:
        normal = np.array([math.cos(psi), math.sin(psi), 0.0])
        if np.abs(points @ normal).max() <= PLANAR_TOL_L * length_mm * max(1.0, np.abs(points).max()
                                                                         / length_mm):
            return psi
    return None


def inplane_optimum(mdl: Model, tgt: Curve, m: int, start: np.ndarray, bound: float) -> Found | None:
    """The exact optimum over the four in-plane states, or None if none beats ``bound``."""
    psi = bending_plane(tgt.points, mdl.length_mm)
    if psi is None:
        return None
    allowed = np.array([STATES.index(s) for s in _PLANES[psi]])
    found = beam(mdl, tgt, m, 4 ** m, start, allowed=allowed, bound=bound * (1 + 1e-12) + 1e-300)
    if found is None:
        return None
    return replace(found, method="in-plane", beam=None, optimal=None)


def _rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _quaternion(q: np.ndarray) -> np.ndarray:
    """The rotation matrix of a unit quaternion (w, x, y, z)."""
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def matched(mdl: Model, tgt: Curve, states: np.ndarray):
    """The boom's centres and the target points J pairs them with (the tip twice)."""
    frames = chain_frames(mdl, states)
    sigma = np.cumsum(mdl.d_mm[states])
    c = frames[1:, :3, 3]
    q = tgt.at(sigma)
    return np.vstack([c, c[-1:]]), np.vstack([q, tgt.points[-1:]])


def best_spin(c: np.ndarray, q: np.ndarray) -> float:
    """The turn about z that brings the target points q closest to the centres c (least squares)."""
    cross = (q[:, 0] * c[:, 1] - q[:, 1] * c[:, 0]).sum()
    dot = (q[:, 0] * c[:, 0] + q[:, 1] * c[:, 1]).sum()
    return math.atan2(cross, dot)


def kabsch(c: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotation R and translation t minimising |R q + t - c|^2 (proper rotations only)."""
    mc, mq = c.mean(0), q.mean(0)
    h = (q - mq).T @ (c - mc)
    u, _, vt = np.linalg.svd(h)
    dfix = np.diag([1.0, 1.0, math.copysign(1.0, np.linalg.det(vt.T @ u.T))])
    r = vt.T @ dfix @ u.T
    return r, mc - r @ mq


# ----------------------------------------------------------------------------- the figures

def _point_to_polyline(x: np.ndarray, poly: np.ndarray, pairs: int = 1 << 20) -> np.ndarray:
    """Distance of each point x (n, 3) to the polyline (k, 3); in chunks of points, memory bounded."""
    if len(poly) == 1:
        return np.linalg.norm(x - poly[0], axis=1)
    a, b = poly[:-1], poly[1:]
    ab = b - a
    den = np.maximum((ab * ab).sum(1), 1e-300)
    out = np.empty(len(x))
    step = max(1, pairs // len(a))
    for lo in range(0, len(x), step):
        part = x[lo:lo + step]
        t = np.einsum("nsk,sk->ns", part[:, None] - a[None], ab) / den
        p = a[None] + np.clip(t, 0, 1)[..., None] * ab[None]
        out[lo:lo + step] = np.linalg.norm(part[:, None] - p, axis=2).min(1)
    return out


def _resample(poly: np.ndarray, step: float) -> np.ndarray:
    c = curve(poly)
    n = max(2, int(math.ceil(c.length / step)) + 1)
    return c.at(np.linspace(0.0, c.length, n))


def frechet(a: np.ndarray, b: np.ndarray) -> float:
    """Discrete Frechet distance between two point sequences (by anti-diagonals, vectorized)."""
    d = np.linalg.norm(a[:, None] - b[None], axis=2)
    n, k = d.shape
    ca = np.full((n + 1, k + 1), np.inf)  # padded: row and column 0 are outside
    ca[0, 0] = -np.inf
    for r in range(n + k - 1):
        i = np.arange(max(0, r - k + 1), min(n, r + 1))
        j = r - i
        prev = np.minimum(np.minimum(ca[i, j + 1], ca[i, j]), ca[i + 1, j])
        ca[i + 1, j + 1] = np.maximum(d[i, j], prev)
    return float(ca[n, k])


def figures(mdl: Model, tgt: Curve, states: np.ndarray) -> dict:
    """The neutral errors of a plan (mm)."""
    frames = chain_frames(mdl, states)
    centres = frames[:, :3, 3]
    step = mdl.length_mm / 10
    dist = _point_to_polyline(centres[1:], tgt.points)
    line, aim = _resample(centres, step / 2), _resample(tgt.points, step / 2)
    hausdorff = max(_point_to_polyline(line, tgt.points).max(), _point_to_polyline(aim, centres).max())
    return {"rms_mm": float(np.sqrt((dist ** 2).mean())), "max_mm": float(dist.max()),
            "hausdorff_mm": float(hausdorff),
            "frechet_mm": frechet(_resample(centres, step), _resample(tgt.points, step)),
            "tip_mm": float(np.linalg.norm(centres[-1] - tgt.points[-1]))}


# ----------------------------------------------------------------------------- flips

def flips(mdl: Model, start: np.ndarray, states: np.ndarray) -> tuple[list, bool, float]:
    """An order of single pops from ``start`` to ``states`` with no self-contact on the way.

    The pops from the base first, every intermediate shape tested at once;
    where one touches, greedy from there: the first remaining pop whose shape
    is clear, an order that would collide passed over and tried again later.

    Returns:
        ([(module, rhombus, "out"|"in"), ...], every step clear, the least bound on the way in mm).
    """
    bits = np.array([[int(ch) for ch in STATES[s]] for s in start])
    goal = np.array([[int(ch) for ch in STATES[s]] for s in states])
    todo = [tuple(int(v) for v in x) for x in np.argwhere(bits != goal)]
    out, clear, least_seen = [], True, math.inf
    while todo:
        path = [bits]
        for mod, j in todo:  # the rest in order from the base, all at once
            nxt = path[-1].copy()
            nxt[mod, j] ^= 1
            path.append(nxt)
        lower = least(np.array([chain_frames(mdl, _indices(b)) for b in path[1:]]), mdl.length_mm,
                      mdl.thickness_mm)
        bad = np.flatnonzero(lower <= 0)
        ok = len(todo) if not bad.size else int(bad[0])
        for step in range(ok):
            mod, j = todo[step]
            out.append((mod + 1, RHOMBI[j], "out" if path[step + 1][mod, j] else "in"))
        least_seen = min(least_seen, float(lower[:ok].min(initial=math.inf)))
        bits, todo = path[ok], todo[ok:]
        if not todo:
            break
        # the next pop in order touches: the first later one that does not, else take it anyway
        trials = []
        for k, (mod, j) in enumerate(todo):
            t = bits.copy()
            t[mod, j] ^= 1
            trials.append(t)
        lower = least(np.array([chain_frames(mdl, _indices(t)) for t in trials]), mdl.length_mm,
                      mdl.thickness_mm)
        good = np.flatnonzero(lower > 0)
        k = int(good[0]) if good.size else 0
        clear = clear and bool(good.size)
        mod, j = todo.pop(k)
        bits = trials[k]
        least_seen = min(least_seen, float(lower[k]))
        out.append((mod + 1, RHOMBI[j], "out" if bits[mod, j] else "in"))
    return out, clear, least_seen


def _indices(bits: np.ndarray) -> np.ndarray:
    return bits @ np.array([4, 2, 1])


def _clearance(mdl: Model, states: np.ndarray, exact: bool = False) -> float:
    """The least distance between non-neighbouring modules' cores (mm); <= 0 is contact."""
    _, lower, _ = clearance(chain_frames(mdl, states), mdl.length_mm, mdl.thickness_mm, exact=exact)
    return float(lower.min(initial=math.inf))


def states_of(text) -> np.ndarray:
    """State strings -> indices into STATES."""
    return np.array([STATES.index(s) for s in text], np.int64)


# ----------------------------------------------------------------------------- the plan

@dataclass(frozen=True)
class Plan:
    """A plan and everything the ``plan`` command reports about it."""

    states: tuple[str, ...]
    objective: float
    method: str
    beam: int | None
    optimal: bool | None
    converged: bool
    self_contact: bool
    min_clearance_mm: float
    flips: tuple[tuple[int, str, str], ...]
    flips_clear: bool
    figures: dict
    target: np.ndarray = field(repr=False)  # (N, 3) mm, as aligned
    transform: np.ndarray = field(repr=False)  # (4, 4) applied to the target
    warnings: tuple[str, ...]
    seconds: float

    def to_dict(self) -> dict:
        m = len(self.states)
        return {"states": list(self.states), "modules": m, "objective": self.objective,
                "objective_rms_mm": math.sqrt(self.objective / (m + 1)), **self.figures,
                "method": self.method, "beam": self.beam, "optimal": self.optimal, "converged": self.converged,
                "self_contact": self.self_contact,
                "min_clearance_mm": self.min_clearance_mm if math.isfinite(self.min_clearance_mm) else None,
                "flips": [list(f) for f in self.flips], "flips_clear": self.flips_clear,
                "transform": self.transform.tolist(), "warnings": list(self.warnings), "seconds": self.seconds}


def default_modules(mdl: Model, length_mm: float) -> int:
    """The fewest modules whose longest boom (every module 111) is as long as the target."""
    return max(1, math.ceil(length_mm / float(mdl.d_mm.max()) - 1e-9))


def suggest_modules(mdl: Model, tgt: Curve, fewest: int) -> tuple[int, float]:
    """The module count (from ``fewest`` to as short as the shortest modules) a quick beam fits best."""
    best = (math.inf, fewest)
    for m in range(fewest, max(fewest, math.floor(tgt.length / float(mdl.d_mm.min()))) + 1):
        found = beam(mdl, tgt, m, 16, np.zeros(m, np.int64))
        best = min(best, (math.sqrt(found.objective / (m + 1)), m))
    return best[1], best[0]


def search(mdl: Model, tgt: Curve, m: int, width: int, start: np.ndarray, avoid_contact: bool = False) -> Found:
    """The better of two beams of ``width``, one ranking by the bound alone, one by the axis too."""
    runs = [beam(mdl, tgt, m, width, start, avoid_contact, axis_look=look) for look in (False, True)]
    runs = [r for r in runs if r is not None]
    if not runs:
        return None
    return min(runs, key=lambda r: (r.objective, r.flips))


def _search(mdl: Model, tgt: Curve, m: int, width: int, start: np.ndarray, exact: bool) -> Found:
    if exact and m <= EXHAUSTIVE_MAX:
        return exhaustive(mdl, tgt, m, start)
    return search(mdl, tgt, m, width, start)


def _moved(points: np.ndarray, t: np.ndarray) -> np.ndarray:
    return points @ t[:3, :3].T + t[:3, 3]


def _aligned(mdl: Model, tgt0: Curve, solve, align: str, width: int) -> np.ndarray:
    """The rigid motion (4, 4) applied to the target before the last search.

    ``solve(transform, width, exact)`` plans for the target so moved. Spin:
    a scan over a third of a turn (the boom is three-fold symmetric about its
    axis) with a narrow beam, then least squares about z for the plan's
    pairing, three rounds. Free: the spin's answer and FREE_STARTS rotations
    spread over SO(3) (fixed seed), each with the target's start at the base,
    scored by a narrow beam; from the best few, Kabsch rounds (the plan's
    pairing -> the best rigid motion -> a new plan) while J falls.
    """
    if align == "fixed":
        return np.eye(4)
    base = np.eye(4)
    base[:3, 3] = -tgt0.points[0]  # a no-op for spin, whose target starts at the base

    def turned(a):
        r = np.eye(4)
        r[:3, :3] = _rz(a)
        return r @ base

    trials = [(solve(turned(a), max(32, width // 8), False)[0].objective, a)
              for a in np.radians(np.arange(0.0, 120.0, 7.5))]
    a = min(trials)[1]
    for _ in range(3):
        found, tgt = solve(turned(a), width, False)
        c, q = matched(mdl, tgt, found.states)
        a = a + best_spin(c, q)
    if align == "spin":
        return turned(a)
    quat = np.random.default_rng(11).normal(size=(FREE_STARTS, 4))
    starts = [turned(a)]
    for qt in quat / np.linalg.norm(quat, axis=1, keepdims=True):
        t = np.eye(4)
        t[:3, :3] = _quaternion(qt)
        t[:3, 3] = -t[:3, :3] @ tgt0.points[0]
        starts.append(t)
    scored = sorted((solve(t, 16, False)[0].objective, k) for k, t in enumerate(starts[1:], 1))
    best = (math.inf, np.eye(4))
    for k in [0] + [k for _, k in scored[:3]]:
        cur = (solve(starts[k], width, False)[0].objective, starts[k])
        for _ in range(12):
            found, tgt = solve(cur[1], width, False)
            c, q = matched(mdl, tgt, found.states)
            r, tr = kabsch(c, q)
            step = np.eye(4)
            step[:3, :3], step[:3, 3] = r, tr
            trial = step @ cur[1]
            j = solve(trial, width, False)[0].objective
            if j >= cur[0] * (1 - 1e-9):
                break
            cur = (j, trial)
        best = min(best, cur, key=lambda x: x[0])
    return best[1]


def plan(mdl: Model, points: np.ndarray, modules: int | None = None, align: str = "fixed",
         width: int = BEAM, start: tuple[str, ...] | None = None, exhaustive_max: int = EXHAUSTIVE_MAX) -> Plan:
    """The states of every module that bring the boom closest to ``points`` (mm, from the base).

    Args:
        align: "fixed" (the target as given), "spin" (turned about the boom axis
            as well) or "free" (also moved and turned any way: Kabsch rounds).
        width: the beam; a second beam 8x as wide checks it.
        start: the states the pops start from (default: folded, all 000).
        exhaustive_max: search every sequence up to this many modules.
    """
    t0 = time.perf_counter()
    warnings = []
    tgt0 = curve(points)
    m = modules or (len(start) if start else default_modules(mdl, tgt0.length))
    begin = states_of(start) if start else np.zeros(m, np.int64)
    lo, hi = m * float(mdl.d_mm.min()), m * float(mdl.d_mm.max())
    if not lo <= tgt0.length <= hi:
        warnings.append(f"the target is {tgt0.length:.1f} mm long, and {m} modules reach {lo:.1f} to {hi:.1f} mm "
                        f"along their centre line: this is the closest plan; for a closer one give --modules "
                        f"{default_modules(mdl, tgt0.length)} to {max(1, math.floor(tgt0.length / lo * m))}")
    exact = m <= exhaustive_max

    def solve(t, w=width, ex=exact):
        tgt = curve(_moved(tgt0.points, t))
        return _search(mdl, tgt, m, w, begin, ex), tgt

    transform = _aligned(mdl, tgt0, solve, align, width)
    found, tgt = solve(transform)
    converged = True
    if found.method == "beam":
        wide = beam(mdl, tgt, m, 8 * width, begin, axis_look=found.axis_look)  # the ranking that won
        if (wide.objective, wide.flips) < (found.objective * (1 - 1e-9), found.flips):
            found, converged = wide, False
    if m <= INPLANE_MAX and found.method != "exhaustive" and found.objective > 0:
        better = inplane_optimum(mdl, tgt, m, begin, found.objective)
        if better is not None and better.objective < found.objective:
            found = replace(better, method=found.method, beam=found.beam, optimal=None)
    lower = _clearance(mdl, found.states, exact=True)
    optimal = found.optimal
    if lower <= 0:
        free = search(mdl, tgt, m, min(8 ** m, max(2 * width, 128)), begin, avoid_contact=True)
        free_lower = -math.inf if free is None else _clearance(mdl, free.states, exact=True)
        if free_lower > 0:
            warnings.append(f"the closest plan (J = {found.objective:.4g} mm^2) passes the boom through itself; "
                            f"this is the closest that does not")
            found, optimal, lower = replace(free, optimal=False), False, free_lower
        else:
            warnings.append("every plan found passes the boom through itself: no plan; fix: a target that "
                            "does not cross or come back within the tube's width of itself")
    rms = math.sqrt(found.objective / (m + 1))
    if modules is None and start is None and rms > 0.1 * mdl.length_mm:
        better_m = suggest_modules(mdl, tgt0, m)
        if better_m[0] != m:
            warnings.append(f"the fewest modules as long as the target ({m}) follow it to {rms:.1f} mm RMS; "
                            f"{better_m[0]} modules to {better_m[1]:.1f} mm in a quick search (bends shorten a "
                            f"module): give --modules {better_m[0]}")
    pops, clear, _ = flips(mdl, begin, found.states)
    if not clear:
        warnings.append("no order of single pops from the start avoids self-contact on the way: "
                        "the flips are listed from the base, and one step touches")
    return Plan(tuple(STATES[s] for s in found.states), found.objective, found.method, found.beam, optimal,
                converged, lower <= 0, lower, tuple(pops), clear, figures(mdl, tgt, found.states), tgt.points,
                transform, tuple(warnings), time.perf_counter() - t0)
