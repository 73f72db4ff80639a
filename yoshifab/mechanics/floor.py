"""The crease strips' triangles cannot be crushed flat: a floor on their heights (issue 24).

A bar-and-hinge strip is a row of slivers (a crease ~25 mm long, ~1 mm wide at resolution 1); pressed
across, a sliver's wing node can be pushed onto its hinge's axis, where the dihedral angle is undefined
and the hinge's force unbounded: that is where the whole stroke stopped. The printed strip is TPU
``t3`` thick, so its two sides cannot come closer than that: each strip triangle's height (its wing's
distance from the axis line) has a one-sided floor at ``t3``, below which the strip's own across
stiffness ``E t3 / (1 - nu^2)`` over the width the triangle spans pushes it back (``strip_floor``,
``floor_terms``). A penalty is finite at the axis, so the solvers also refuse a step that takes a
triangle under a tenth of its floor or turns its height over (``TriangleFloor.allows``), as FE codes
bound a step that would invert an element. The same holds for a fold: a hinge folded flat onto its
neighbour (its angle at 0 or 2 pi, where it wraps and the energy jumps) is a collision of the two
layers, so every hinge gets fold limits a TPU layer short of flat, with that layer's stiffness
beyond, and a step across the wrap is refused. Above its floor and inside its limits nothing adds
anything: an un-pressed state is bit-identical to one without the floor.

The vertex membrane (``vertex_web="membrane"``) is carried on the distances between a vertex's strip
ends; its energy is quadratic in them, so a pair pressed to zero length (two strip ends pushed onto
each other through the printed base) is a cone with no equilibrium: where the membrane candidate's
stroke stopped (docs/mechanics.md). ``pair_floor`` (opt-in) gives every membrane pair the same kind of
one-sided floor on its distance, with the same guard (a step below ``GUARD_FRACTION`` of the floor, or
turning the pair over, is refused).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from .elements import Model, dihedral, dihedral_derivatives, rows_cross, rows_dot, rows_norm

__all__ = ["GUARD_FRACTION", "PAIR_FLOOR_FRACTION", "TriangleFloor", "floor_into", "floor_slots", "floor_terms",
           "height_derivatives", "height_vectors", "pair_floor", "strip_floor", "triangle_heights", "with_pair_floor"]

#: A guarded triangle may be pressed into its floor, but a descent or a step that takes it below this
#: fraction of its floor height is refused (the height's direction, and the hinge's angle, would be
#: lost near zero: an inverted element, which FE codes guard against the same way).
GUARD_FRACTION = 0.1

#: A membrane pair's floor is the base's thickness t3 or this fraction of its rest distance, if less
#: (``pair_floor``): the candidate's prestressed state already has pairs at 0.254 of their rest (0.198
#: mm, under t3 = 0.4 mm), so a floor at t3 would press it, and it would then not be the equilibrium
#: the stroke starts from; a tenth (0.075-0.078 mm on the shortest pairs) leaves it untouched.
PAIR_FLOOR_FRACTION = 0.1


@dataclass(frozen=True)
class TriangleFloor:
    """A one-sided floor on the heights of the crease strips' triangles: the strip is TPU ``t3`` thick,
    so a wing node cannot be pressed onto its hinge's axis (where the fold angle is undefined and the
    hinge's force unbounded); below ``floor_mm`` the strip's own across stiffness pushes it back.

    Attributes:
        triangles: (T, 3) int nodes (wing, axis start, axis end): the wing's height above the axis line.
        floor_mm: (T,) the height below which the penalty acts, mm (the strip's thickness t3).
        k_N_per_mm: (T,) the penalty's stiffness, N/mm (the strip's ``E t3 / (1 - nu^2)`` over the
            triangle's rest height, times the axis's rest length: the strip squeezed across its width).
        hinges: (H, 4) int the hinges (i, j, k, l) whose fold is limited (none by default).
        fold_lo, fold_hi: (H,) each one's limits, rad: its dihedral angle stays in (lo, hi) of (0, 2 pi),
            a wing not folded through flat onto its neighbour.
        fold_k: (H,) the limits' rotational stiffness beyond them, N*mm/rad.
        pairs: (Q, 2) int node pairs whose distance is floored (the vertex membranes' pairs,
            ``pair_floor``; none by default).
        pair_floor_mm, pair_k: (Q,) each pair's floor distance, mm, and the penalty's stiffness, N/mm.
    """

    triangles: np.ndarray
    floor_mm: np.ndarray
    k_N_per_mm: np.ndarray
    hinges: np.ndarray = None
    fold_lo: np.ndarray = None
    fold_hi: np.ndarray = None
    fold_k: np.ndarray = None
    pairs: np.ndarray = None
    pair_floor_mm: np.ndarray = None
    pair_k: np.ndarray = None
    #: ``floor_slots``' cache (the tangent pattern it last placed the floor's entries in, and where); not an
    #: argument, so a floor made by ``dataclasses.replace`` starts with its own, empty.
    cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self):
        put = object.__setattr__
        put(self, "hinges", np.asarray([] if self.hinges is None else self.hinges, dtype=np.int64).reshape(-1, 4))
        put(self, "pairs", np.asarray([] if self.pairs is None else self.pairs, dtype=np.int64).reshape(-1, 2))
        for name in ("fold_lo", "fold_hi", "fold_k", "pair_floor_mm", "pair_k"):
            put(self, name, np.asarray([] if getattr(self, name) is None else getattr(self, name), float).reshape(-1))

    def fold_overs(self, u: np.ndarray, model: Model) -> np.ndarray:
        """(H,) how far each guarded hinge's angle is past its fold limit, rad (0 inside the limits)."""
        theta = dihedral(model.x0 + np.asarray(u, float).reshape(-1, 3), self.hinges)
        return np.maximum(theta - self.fold_hi, 0.0) + np.maximum(self.fold_lo - theta, 0.0)

    def energy(self, u: np.ndarray, model: Model) -> float:
        """The floor's and the fold limits' penalty energy at ``u``, N mm."""
        g = np.minimum(self.heights_mm(u, model) - self.floor_mm, 0.0)
        e = 0.5 * float(self.k_N_per_mm @ g**2)
        if len(self.hinges):
            o = self.fold_overs(u, model)
            e += 0.5 * float(self.fold_k @ o**2)
        if len(self.pairs):
            g = np.minimum(self.pair_lengths_mm(u, model) - self.pair_floor_mm, 0.0)
            e += 0.5 * float(self.pair_k @ g**2)
        return e

    def pair_lengths_mm(self, u: np.ndarray, model: Model) -> np.ndarray:
        """(Q,) each floored pair's distance at ``u``, mm."""
        x = model.x0 + np.asarray(u, float).reshape(-1, 3)
        return rows_norm(x[self.pairs[:, 1]] - x[self.pairs[:, 0]])

    def heights_mm(self, u: np.ndarray, model: Model) -> np.ndarray:
        """(T,) each triangle's height (its wing's distance from the axis line) at ``u``, mm."""
        x = model.x0 + np.asarray(u, float).reshape(-1, 3)
        return triangle_heights(x, self.triangles)

    def allows(self, u_from: np.ndarray, u_to: np.ndarray, model: Model) -> bool:
        """True when the step from ``u_from`` to ``u_to`` may be taken: no triangle ends below
        ``GUARD_FRACTION`` of its floor, and none has its height turned over (its wing gone across
        its axis in one step, which the end state's height alone would not show)."""
        v0 = height_vectors(model.x0 + np.asarray(u_from, float).reshape(-1, 3), self.triangles)
        v1 = height_vectors(model.x0 + np.asarray(u_to, float).reshape(-1, 3), self.triangles)
        h1 = rows_norm(v1)
        if not (np.all(h1 >= GUARD_FRACTION * self.floor_mm) and np.all(rows_dot(v0, v1) > 0.0)):
            return False
        if len(self.pairs):
            x0 = model.x0 + np.asarray(u_from, float).reshape(-1, 3)
            x1 = model.x0 + np.asarray(u_to, float).reshape(-1, 3)
            d0 = x0[self.pairs[:, 1]] - x0[self.pairs[:, 0]]
            d1 = x1[self.pairs[:, 1]] - x1[self.pairs[:, 0]]
            if not (np.all(rows_norm(d1) >= GUARD_FRACTION * self.pair_floor_mm) and np.all(rows_dot(d0, d1) > 0.0)):
                return False
        if not len(self.hinges):
            return True
        # a fold through 0 / 2 pi in one step: the angle wraps, the panel gone through its neighbour
        t0 = dihedral(model.x0 + np.asarray(u_from, float).reshape(-1, 3), self.hinges)
        t1 = dihedral(model.x0 + np.asarray(u_to, float).reshape(-1, 3), self.hinges)
        return bool(np.all(np.abs(t1 - t0) < np.pi))


def height_vectors(x: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """(T, 3) each triangle's height vector: from the foot on the line through its second and third
    nodes to its first node, mm."""
    w, j, k = triangles.T
    a, b = x[w] - x[j], x[k] - x[j]
    t = rows_dot(a, b) / rows_dot(b, b)
    return a - t[:, None] * b


def triangle_heights(x: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """(T,) the distance of each triangle's first node from the line through its other two, mm."""
    w, j, k = np.asarray(triangles).T
    b = x[k] - x[j]
    return rows_norm(rows_cross(x[w] - x[j], b)) / rows_norm(b)


def height_derivatives(x: np.ndarray, triangles: np.ndarray):
    """Heights with their gradient and Hessian in the 9 coordinates (wing, axis start, axis end).

    ``h = |a - t b|`` with ``a = x_w - x_j``, ``b = x_k - x_j`` and ``t = a.b / |b|^2`` the foot of
    the height on the axis. ``t`` minimizes ``|a - t b|``, so the gradient is that at ``t`` held (the
    envelope theorem): ``e (1, -(1 - t), -t)`` with ``e`` the unit height vector; the Hessian is the
    held-``t`` one, ``c c^T (I - e e^T) / h``, less the foot's motion, ``g g^T / (h |b|^2)`` with ``g``
    the gradient of ``(a - t b).b`` at ``t`` held.

    Returns:
        ``(h (T,), grad (T, 9), hess (T, 9, 9))``.
    """
    w, j, k = np.asarray(triangles, dtype=np.int64).reshape(-1, 3).T
    a, b = x[w] - x[j], x[k] - x[j]
    bb = rows_dot(b, b)
    t = rows_dot(a, b) / bb
    v = a - t[:, None] * b
    h = rows_norm(v)
    e = v / h[:, None]
    c = np.stack([np.ones_like(t), t - 1.0, -t], axis=1)                     # (T, 3) node weights
    grad = (c[:, :, None] * e[:, None, :]).reshape(-1, 9)
    proj = (np.eye(3) - e[:, :, None] * e[:, None, :]) / h[:, None, None]
    held = (c[:, :, None, None, None] * c[:, None, None, :, None] * proj[:, None, :, None, :])
    held = held.reshape(-1, 9, 9)
    gk = a - 2.0 * t[:, None] * b
    g = np.concatenate([b, -b - gk, gk], axis=1)                             # d((a - t b).b)/dx, t held
    hess = held - g[:, :, None] * g[:, None, :] / (h * bb)[:, None, None]
    return h, grad, hess


def strip_floor(boom) -> TriangleFloor:
    """The floor on every crease-strip hinge's two triangles of ``boom`` (a ``model.Boom``), and the
    fold limits of every hinge (none folds through flat onto its neighbour).

    Each triangle's floor is the strip's thickness t3 (or half its rest height, if that is less, so
    that no triangle starts pressed: the reference state stays unloaded by it); its stiffness is the
    strip's across stiffness ``E t3 / (1 - nu^2)`` per mm of crease, over the triangle's rest height
    (the strip's width it spans), times the axis's rest length.
    """
    m = boom.model
    hinges = m.hinges[np.asarray(boom.groups["strip"][1], dtype=np.int64)]
    tri = np.concatenate([hinges[:, [0, 1, 2]], hinges[:, [3, 1, 2]]])
    # one entry per (wing, axis) pair: a triangle shared by two hinges on one axis counts once
    key = np.column_stack([tri[:, 0], np.sort(tri[:, 1:], axis=1)])
    _, first = np.unique(key, axis=0, return_index=True)
    tri = tri[np.sort(first)]
    rest = triangle_heights(m.x0, tri)
    length = np.linalg.norm(m.x0[tri[:, 2]] - m.x0[tri[:, 1]], axis=1)
    floor = np.minimum(boom.stack.strip_t_mm, 0.5 * rest)
    k = boom.stack.strip_stretch_N_per_mm2() * length / rest
    # Fold limits, on every hinge (a panel's too: a facet pair folded onto itself is the same
    # collision): a hinge folded flat (0 or 2 pi) lays its wing on its neighbour, their TPU layers
    # meeting at an angle t3 / h (h its shorter wing's height); beyond, the layer pressed by the wing
    # turning, E (r dphi) / t3 over its height: a moment E h^3 l / (3 t3) dphi.
    x = m.x0
    hinges = m.hinges
    i, j, kk, l = hinges.T
    h = np.minimum(triangle_heights(x, hinges[:, [0, 1, 2]]), triangle_heights(x, hinges[:, [3, 1, 2]]))
    t3 = boom.stack.strip_t_mm
    margin = np.minimum(t3 / h, 0.5)
    rest = m.hinge_rest
    hi = np.maximum(2.0 * np.pi - margin, 0.5 * (rest + 2.0 * np.pi))
    lo = np.minimum(margin, 0.5 * rest)
    axis = np.linalg.norm(x[kk] - x[j], axis=1)
    fold_k = boom.stack.strip_E_MPa * h**3 * axis / (3.0 * t3)
    return TriangleFloor(tri, floor, k, hinges, lo, hi, fold_k)


def pair_floor(boom, fraction: float = PAIR_FLOOR_FRACTION) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The floor on every vertex-membrane pair of ``boom`` (a ``model.Boom`` built with
    ``vertex_web="membrane"``): ``(pairs (Q, 2) nodes, floor_mm (Q,), k_N_per_mm (Q,))``.

    Two strip ends of a vertex cannot be pressed onto each other through the printed base: each pair's
    floor is the base's thickness t3, or ``fraction`` of its rest distance if that is less
    (``PAIR_FLOOR_FRACTION``, why a tenth); below it the base between the two ends, squeezed across the
    floor's gap, pushes back with its own across stiffness ``E t3 / (1 - nu^2)`` per mm of the pair's
    rest distance over the floor (as ``strip_floor``'s triangles: that stiffness over the width
    pressed, times the length pressing). Padded pairs (a zero row of the coupling) and a pair shared by
    two membranes are counted once; no membrane, no pairs.
    """
    m = boom.model
    if not len(m.webs):
        return np.empty((0, 2), dtype=np.int64), np.empty(0), np.empty(0)
    real = np.abs(m.web_q).sum(axis=2) > 0.0                                 # (W, P)
    w = np.arange(len(m.webs))[:, None]
    nodes = np.stack([m.webs[w, m.web_pairs[..., 0]], m.webs[w, m.web_pairs[..., 1]]], axis=2)[real]
    nodes = nodes[nodes[:, 0] != nodes[:, 1]]
    _, first = np.unique(np.sort(nodes, axis=1), axis=0, return_index=True)
    nodes = nodes[np.sort(first)]
    rest = rows_norm(m.x0[nodes[:, 1]] - m.x0[nodes[:, 0]])
    floor = np.minimum(boom.stack.strip_t_mm, fraction * rest)
    k = boom.stack.strip_stretch_N_per_mm2() * rest / floor
    return nodes, floor, k


def with_pair_floor(floor: TriangleFloor | None, boom, fraction: float = PAIR_FLOOR_FRACTION) -> TriangleFloor:
    """``floor`` (None: no strip floor) with ``pair_floor(boom, fraction)`` on the membranes' pairs."""
    pairs, pf, pk = pair_floor(boom, fraction)
    if floor is None:
        floor = TriangleFloor(np.empty((0, 3), dtype=np.int64), np.empty(0), np.empty(0))
    return dataclasses.replace(floor, pairs=pairs, pair_floor_mm=pf, pair_k=pk)


def floor_terms(floor: TriangleFloor, model: Model, u: np.ndarray):
    """The floor's penalty at ``u``: ``(energy N mm, force (3N,) N, tangent or None)``.

    Energy ``k/2 min(0, h - floor)^2`` per triangle; the tangent is the penalty's exact Hessian,
    ``k (grad h grad h^T + (h - floor) hess h)``, for the triangles pressed (None when none is, so an
    un-pressed state is bit-identical to one without the floor).
    """
    n = model.n_dofs
    e, f, parts = _pressed_terms(floor, model, u)
    if not parts:
        return e, f, None
    rows = np.concatenate([np.repeat(d, d.shape[1], axis=1).ravel() for _, d, _ in parts])
    cols = np.concatenate([np.tile(d, (1, d.shape[1])).ravel() for _, d, _ in parts])
    vals = np.concatenate([k.ravel() for _, _, k in parts])
    return e, f, sp.csr_array(sp.coo_array((vals, (rows, cols)), shape=(n, n)))


def floor_into(floor: TriangleFloor, model: Model, u: np.ndarray, K: sp.csr_array):
    """``floor_terms`` with its tangent added into ``K`` (a canonical CSR tangent whose pattern holds
    the model's hinges, e.g. ``elements.internal``'s): ``(energy, force, K + the floor's tangent)``.

    Every entry the floor touches (a hinge's 12 x 12 block, a strip triangle's 9 x 9 inside one) is
    a slot of ``K``'s pattern, found once per pattern (``floor_slots``), so a call is one bincount
    into ``K``'s data: no COO sort and no sparse sum, and the tangent keeps the single sparsity its
    factorizations' elimination order was found for. Nothing pressed returns ``K`` itself
    (bit-identical to no floor); a ``K`` whose pattern lacks an entry gets the sparse sum.
    """
    e, f, parts = _pressed_terms(floor, model, u)
    if not parts:
        return e, f, K
    slots = floor_slots(floor, K)
    if slots is None:
        _, _, K2 = floor_terms(floor, model, u)
        return e, f, sp.csr_array(K + K2)
    name = {"fold": "hinge", "floor": "triangle", "pair": "pair"}
    where = np.concatenate([slots[name[kind]][rows].ravel()
                            for (kind, rows), _, _ in parts])
    vals = np.concatenate([k.ravel() for _, _, k in parts])
    data = K.data + np.bincount(where, weights=vals, minlength=len(K.data))
    return e, f, sp.csr_array((data, K.indices, K.indptr), shape=K.shape)


def floor_slots(floor: TriangleFloor, K: sp.csr_array) -> dict | None:
    """Where each guarded hinge's 12 x 12 and each triangle's 9 x 9 tangent entries sit in ``K``'s
    data (``{"hinge": (H, 144), "triangle": (T, 81)}``), cached per pattern; None when ``K``'s
    pattern lacks one of them."""
    cache = floor.cache
    if cache.get("pattern") is not None:
        indptr, indices = cache["pattern"]
        if np.array_equal(indptr, K.indptr) and np.array_equal(indices, K.indices):
            return cache["slots"]
    n = K.shape[0]
    keys = np.repeat(np.arange(n, dtype=np.int64), np.diff(K.indptr)) * n + K.indices
    slots = {}
    for kind, nodes in (("hinge", floor.hinges), ("triangle", floor.triangles), ("pair", floor.pairs)):
        m = 3 * nodes.shape[1]
        dofs = (3 * np.asarray(nodes, dtype=np.int64)[:, :, None] + np.arange(3)).reshape(len(nodes), m)
        want = (np.repeat(dofs, m, axis=1) * n + np.tile(dofs, (1, m))).reshape(len(nodes), m * m)
        at = np.minimum(np.searchsorted(keys, want), len(keys) - 1)
        if not np.array_equal(keys[at], want):
            slots = None
            break
        slots[kind] = at
    cache["pattern"], cache["slots"] = (K.indptr.copy(), K.indices.copy()), slots
    return slots


def _pressed_terms(floor: TriangleFloor, model: Model, u: np.ndarray):
    """The floor's and the fold limits' energy and force at ``u`` and their tangents' blocks:
    ``(energy, force, [((kind, rows), dofs (m, d), blocks (m, d, d)), ...])`` for the hinges past
    their limits (kind "fold", ``rows`` into ``floor.hinges``) and the triangles pressed ("floor",
    into ``floor.triangles``); no part when nothing is."""
    x = model.x0 + np.asarray(u, float).reshape(-1, 3)
    n = model.n_dofs
    e, f, parts = 0.0, np.zeros(n), []
    if len(floor.hinges):
        over = np.flatnonzero(floor.fold_overs(u, model) > 0.0)
        if over.size:
            e, f, dofs, K = _fold_terms(floor, x, over, n)
            parts.append((("fold", over), dofs, K))
    if len(floor.pairs):
        d = x[floor.pairs[:, 1]] - x[floor.pairs[:, 0]]
        near = np.flatnonzero(rows_norm(d) < floor.pair_floor_mm)
        if near.size:
            e2, f2, dofs, K = _pair_terms(floor, x, near, n)
            e, f = e + e2, f + f2
            parts.append((("pair", near), dofs, K))
    h = triangle_heights(x, floor.triangles)
    pressed = np.flatnonzero(h < floor.floor_mm)
    if not pressed.size:
        return e, f, parts
    tri = floor.triangles[pressed]
    h, grad, hess = height_derivatives(x, tri)
    k = floor.k_N_per_mm[pressed]
    gap = h - floor.floor_mm[pressed]                                        # < 0
    dofs = (3 * tri[:, :, None] + np.arange(3)).reshape(-1, 9)
    f_tri = np.bincount(dofs.ravel(), weights=((k * gap)[:, None] * grad).ravel(), minlength=n)
    K_el = k[:, None, None] * (grad[:, :, None] * grad[:, None, :] + gap[:, None, None] * hess)
    parts.append((("floor", pressed), dofs, K_el))
    return e + 0.5 * float(k @ gap**2), f + f_tri, parts


def _fold_terms(floor: TriangleFloor, x: np.ndarray, over: np.ndarray, n: int):
    """The fold limits' energy, force, DOFs (m, 12) and tangent blocks (m, 12, 12) for the hinges
    ``over`` their limits."""
    hin = floor.hinges[over]
    theta, grad, hess = dihedral_derivatives(x, hin)
    hi, lo, k = floor.fold_hi[over], floor.fold_lo[over], floor.fold_k[over]
    # signed excess: positive past the upper limit, negative past the lower one
    d = np.where(theta > hi, theta - hi, theta - lo)
    dofs = (3 * hin[:, :, None] + np.arange(3)).reshape(-1, 12)
    f = np.bincount(dofs.ravel(), weights=((k * d)[:, None] * grad).ravel(), minlength=n)
    K = k[:, None, None] * (grad[:, :, None] * grad[:, None, :] + d[:, None, None] * hess)
    return 0.5 * float(k @ d**2), f, dofs, K


def _pair_terms(floor: TriangleFloor, x: np.ndarray, near: np.ndarray, n: int):
    """The pair floor's energy, force, DOFs (m, 6) and tangent blocks (m, 6, 6) for the pairs ``near``
    (closer than their floor): ``k/2 (L - floor)^2``, ``dL/dx = (-e, e)``, the Hessian
    ``k (dL dL^T + (L - floor) (I - e e^T) / L [[1, -1], [-1, 1]])``."""
    pr = floor.pairs[near]
    d = x[pr[:, 1]] - x[pr[:, 0]]
    L = rows_norm(d)
    e = d / L[:, None]
    k = floor.pair_k[near]
    gap = L - floor.pair_floor_mm[near]                                      # < 0
    grad = np.concatenate([-e, e], axis=1)                                   # (m, 6)
    dofs = (3 * pr[:, :, None] + np.arange(3)).reshape(-1, 6)
    f = np.bincount(dofs.ravel(), weights=((k * gap)[:, None] * grad).ravel(), minlength=n)
    proj = (np.eye(3) - e[:, :, None] * e[:, None, :]) / L[:, None, None]
    sign = np.array([[1.0, -1.0], [-1.0, 1.0]])
    hess = (sign[None, :, None, :, None] * proj[:, None, :, None, :]).reshape(-1, 6, 6)
    K = k[:, None, None] * (grad[:, :, None] * grad[:, None, :] + gap[:, None, None] * hess)
    return 0.5 * float(k @ gap**2), f, dofs, K
