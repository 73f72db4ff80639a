"""Bar-and-hinge elements (after Liu & Paulino, MERLIN2): energy, internal force and consistent tangent.

A model is nodes joined by axial bars (energy ``k/2 (L - L0)^2``) and rotational hinges about a bar
(energy ``k/2 (theta - theta0)^2``), mm / N / rad throughout. The dihedral angle and its gradient follow
Liu & Paulino 2017 (Proc. R. Soc. A 473:20170348, section 3): with ``a = x_i - x_j``, ``b = x_k - x_j``,
``c = x_k - x_l``, ``m = a x b``, ``n = b x c``::

    theta = eta * arccos(m.n / |m||n|)  mod 2 pi,     eta = sign(m . c)  (1 when m . c = 0)
    d theta / d x_i =  |b| m / |m|^2
    d theta / d x_l = -|b| n / |n|^2
    d theta / d x_j = (a.b / |b|^2 - 1) d theta/d x_i - (c.b / |b|^2) d theta/d x_l
    d theta / d x_k = (c.b / |b|^2 - 1) d theta/d x_l - (a.b / |b|^2) d theta/d x_i

so that theta = pi is flat and the angle grows as wing ``i`` turns towards ``m``. The Hessian is the
exact derivative of these four vectors (product rule through ``m``, ``n``, ``|b|`` and the two
projections), which is what the paper's closed-form Hessian expands to; the tests hold both the force
and the tangent against central differences.

A *stop* is a one-sided rotational spring on a fold measured by two hinges (a crease strip's two edges):
the fold ``phi = s_a (theta_a - pi) + s_b (theta_b - pi)`` (``s`` = +-1 orients each edge so that phi
grows as the fold closes on the side the stop guards), energy ``k/2 max(0, phi - phi_c)^2``: nothing
until the fold reaches the contact angle ``phi_c``, a spring beyond it (``stack.Stack.wall_contact``:
the crease walls meeting). Its force and tangent are the chain rule through the same dihedral
derivatives; the tangent is taken as zero at ``phi = phi_c`` exactly (a state built at its contact is
not stiffened by it). A stop may have an *onset band* ``b`` (rad, ``stop_band``; zero by default: the
sharp stop above, to the bit): its moment then rises from zero continuously over ``phi_c - b/2 ..
phi_c + b/2``, ``M = k s^2 / 2b`` with ``s = phi - phi_c + b/2`` (energy ``k s^3 / 6b``, tangent ``k s /
b``), and beyond the band is the sharp stop's, ``M = k (phi - phi_c)`` (energy ``k/2 (phi - phi_c)^2 + k
b^2 / 24``, tangent ``k``): the same bearing once closed, a tangent that rises from zero to ``k`` over
the band instead of jumping (a path follower's Newton steps can cross it).

A *membrane* is a coupled pair network (``web.pair_coupling``: the base round a vertex, its condensed
plane-stress stiffness carried on the distances between its nodes): up to ``WEB_NODES`` nodes, the
distance changes ``delta`` of its pairs, energy ``1/2 delta^T Q delta`` with ``Q`` symmetric positive
semi-definite. Distances make it invariant to rigid motion in 3-D; its tangent is ``J^T Q J`` (``J`` the
pairs' unit vectors) plus each pair's geometric term at the pair force ``(Q delta)_p``, as a bar's.

Every element quantity is computed for all elements at once (stacked 3-vectors and 12 x 12 blocks) and
assembled into the tangent's fixed CSR slots, found once per model: the force by one bincount, the
tangent's data by one sparse product of the elements' values (``Model._assembly``; a bar contributes
its 3 x 3 block's six distinct entries). The small kernels (``rows_cross``, ``rows_dot``,
``rows_norm``) are written out on (n, 3) arrays, where numpy's general routines spend their time on
axis handling, and sum in numpy's order, so the results are numpy's to the bit.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.sparse as sp

#: A 3 x 3 symmetric block's entry (p, q) as one of its six distinct ones (00 01 02 11 12 22).
_SYM6 = np.array([[0, 1, 2], [1, 3, 4], [2, 4, 5]])
_SYM_P, _SYM_Q = np.array([0, 0, 0, 1, 1, 2]), np.array([0, 1, 2, 1, 2, 2])

#: The most nodes a membrane element has (a vertex's strip ends; fewer are padded with its first node).
WEB_NODES = 8

__all__ = ["Model", "bar_lengths", "energy", "dihedral", "dihedral_derivatives", "free_dofs", "internal", "mesh_bars_hinges",
           "rows_cross", "rows_dot", "rows_norm", "stop_folds", "stop_response"]


@dataclass(frozen=True)
class Model:
    """A bar-and-hinge model in its reference (stress-free) state.

    Attributes:
        x0: (N, 3) node coordinates, mm, in the reference state.
        bars: (B, 2) int node indices.
        bar_k: (B,) axial stiffness EA/L0, N/mm.
        hinges: (H, 4) int nodes (i, j, k, l): rotation axis j-k, wing i on one side, l on the other.
        hinge_k: (H,) rotational stiffness, N*mm/rad (already times the hinge length).
        hinge_rest: (H,) rest dihedral angle, rad (pi = flat, in (0, 2 pi)).
        fixed: (F,) int DOF indices held at zero (dof = 3 * node + axis).
        stops: (S, 2, 4) int the two hinges (i, j, k, l) whose turns from flat sum to each stop's fold
            (none by default).
        stop_sign: (S, 2) +-1, each hinge's turn counted towards the guarded side.
        stop_angle: (S,) the contact fold phi_c, rad.
        stop_k: (S,) the stop's rotational stiffness beyond contact, N*mm/rad (times its length).
        stop_band: (S,) each stop's onset band, rad (zero: sharp; the module docstring).
        webs: (W, WEB_NODES) int the membrane elements' nodes (none by default).
        web_pairs: (W, P, 2) int each membrane's pairs, as indices into its ``webs`` row.
        web_q: (W, P, P) each membrane's coupling ``Q``, N/mm (zero rows for padded pairs).
    """

    x0: np.ndarray
    bars: np.ndarray
    bar_k: np.ndarray
    hinges: np.ndarray
    hinge_k: np.ndarray
    hinge_rest: np.ndarray
    fixed: np.ndarray
    stops: np.ndarray = None
    stop_sign: np.ndarray = None
    stop_angle: np.ndarray = None
    stop_k: np.ndarray = None
    stop_band: np.ndarray = None
    webs: np.ndarray = None
    web_pairs: np.ndarray = None
    web_q: np.ndarray = None

    def __post_init__(self):
        # Normalise dtypes and empty shapes once, so every kernel can index without special cases.
        put = object.__setattr__
        put(self, "x0", np.asarray(self.x0, dtype=float).reshape(-1, 3))
        put(self, "bars", np.asarray(self.bars, dtype=np.int64).reshape(-1, 2))
        put(self, "bar_k", np.asarray(self.bar_k, dtype=float).reshape(-1))
        put(self, "hinges", np.asarray(self.hinges, dtype=np.int64).reshape(-1, 4))
        put(self, "hinge_k", np.asarray(self.hinge_k, dtype=float).reshape(-1))
        put(self, "hinge_rest", np.asarray(self.hinge_rest, dtype=float).reshape(-1))
        put(self, "fixed", np.unique(np.asarray(self.fixed, dtype=np.int64).reshape(-1)))
        put(self, "stops", np.asarray([] if self.stops is None else self.stops, dtype=np.int64).reshape(-1, 2, 4))
        for name in ("stop_sign", "stop_angle", "stop_k"):
            v = getattr(self, name)
            put(self, name, np.asarray([] if v is None else v, dtype=float).reshape((-1, 2) if name == "stop_sign" else -1))
        put(self, "stop_band", np.zeros(len(self.stops)) if self.stop_band is None
            else np.asarray(self.stop_band, dtype=float).reshape(-1))
        put(self, "webs", np.asarray([] if self.webs is None else self.webs, dtype=np.int64).reshape(-1, WEB_NODES))
        npair = 0 if self.web_q is None else np.asarray(self.web_q).shape[-1]
        put(self, "web_pairs", np.asarray([] if self.web_pairs is None else self.web_pairs,
                                          dtype=np.int64).reshape(len(self.webs), npair, 2))
        put(self, "web_q", np.asarray([] if self.web_q is None else self.web_q, dtype=float).reshape(len(self.webs), npair, npair))
        n = len(self.x0)
        if len(self.webs) and (self.web_lengths(self.x0) == 0.0).any():
            raise ValueError("a membrane pair has zero length")
        if not len(self.stop_sign) == len(self.stop_angle) == len(self.stop_k) == len(self.stop_band) == len(self.stops):
            raise ValueError(f"stop_sign / stop_angle / stop_k / stop_band need {len(self.stops)} entries, one per stop")
        if (self.stop_band < 0.0).any() or not np.isfinite(self.stop_band).all():
            raise ValueError("stop_band must be finite and >= 0")
        if len(self.bar_k) != len(self.bars):
            raise ValueError(f"bar_k has {len(self.bar_k)} entries for {len(self.bars)} bars")
        if len(self.hinge_k) != len(self.hinges) or len(self.hinge_rest) != len(self.hinges):
            raise ValueError(f"hinge_k / hinge_rest need {len(self.hinges)} entries, one per hinge")
        for name, idx in (("bars", self.bars), ("hinges", self.hinges), ("stops", self.stops), ("webs", self.webs)):
            if idx.size and (idx.min() < 0 or idx.max() >= n):
                raise ValueError(f"{name} refer to nodes outside 0..{n - 1}")
        if self.fixed.size and (self.fixed.min() < 0 or self.fixed.max() >= 3 * n):
            raise ValueError(f"fixed DOFs outside 0..{3 * n - 1}")
        # A zero-length bar or a wing on its hinge's axis has no direction: its force would be NaN.
        if len(self.bars) and (short := np.flatnonzero(bar_lengths(self.x0, self.bars) == 0.0)).size:
            raise ValueError(f"bars {short[:5].tolist()} have zero length")
        if len(self.hinges):
            _, b, _, m, nv = _vectors(self.x0, self.hinges)
            tiny = 1e-12 * np.einsum("ij,ij->i", b, b)
            flat = np.flatnonzero((np.einsum("ij,ij->i", m, m) <= tiny**2) | (np.einsum("ij,ij->i", nv, nv) <= tiny**2))
            if flat.size:
                raise ValueError(f"hinges {flat[:5].tolist()} have a wing on their axis (no dihedral angle)")

    @property
    def n_dofs(self) -> int:
        """Number of degrees of freedom, three per node."""
        return 3 * len(self.x0)

    def web_lengths(self, x: np.ndarray) -> np.ndarray:
        """(W, P) the membranes' pair distances at node positions ``x``, mm."""
        xw = np.asarray(x, float)[self.webs]
        w = np.arange(len(self.webs))[:, None]
        return np.linalg.norm(xw[w, self.web_pairs[..., 1]] - xw[w, self.web_pairs[..., 0]], axis=2)

    @cached_property
    def web_rest_mm(self) -> np.ndarray:
        """(W, P) the membranes' pair distances in the reference state, mm."""
        return self.web_lengths(self.x0)

    @cached_property
    def bar_rest_mm(self) -> np.ndarray:
        """(B,) rest length of each bar, mm (the reference state is stress-free)."""
        return bar_lengths(self.x0, self.bars)

    @cached_property
    def _element_dofs(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        # (B, 6), (H, 12), (S, 24) and (W, 3 WEB_NODES) global DOFs of each element, in the order of
        # its local coordinates.
        axes = np.arange(3)
        return ((3 * self.bars[:, :, None] + axes).reshape(-1, 6),
                (3 * self.hinges[:, :, None] + axes).reshape(-1, 12),
                (3 * self.stops.reshape(-1, 8)[:, :, None] + axes).reshape(-1, 24),
                (3 * self.webs[:, :, None] + axes).reshape(-1, 3 * WEB_NODES))

    @cached_property
    def _pattern(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        # The tangent's sparsity never changes: map every element entry to its CSR slot once, so
        # each assembly is one bincount instead of a COO sort (a third of internal() at 2,000 DOFs).
        bd, hd, sd, wd = self._element_dofs
        nw = 3 * WEB_NODES
        rows = np.concatenate([np.repeat(bd, 6, axis=1).ravel(), np.repeat(hd, 12, axis=1).ravel(),
                               np.repeat(sd, 24, axis=1).ravel(), np.repeat(wd, nw, axis=1).ravel()])
        cols = np.concatenate([np.tile(bd, (1, 6)).ravel(), np.tile(hd, (1, 12)).ravel(), np.tile(sd, (1, 24)).ravel(),
                               np.tile(wd, (1, nw)).ravel()])
        keys, slot = np.unique(rows * self.n_dofs + cols, return_inverse=True)
        indptr = np.searchsorted(keys // self.n_dofs, np.arange(self.n_dofs + 1))
        return slot.reshape(-1), (keys % self.n_dofs).astype(np.int32), indptr.astype(np.int32)


    @cached_property
    def _assembly(self) -> tuple[sp.csr_array, np.ndarray]:
        # The tangent's data as one sparse product ``S @ v`` of the elements' values ``v``: a bar's
        # block [[K, -K], [-K, K]] is its 3 x 3 ``K``'s six distinct entries (each put into the 36
        # slots it fills, with its sign), every other element's block entry by entry. S's rows
        # (the CSR slots) hold their entries in element order, so each slot sums the same numbers in
        # the same order as a bincount over the full blocks did: the same bits, a sixth of the bars'
        # values to build. Returns (S, the force's DOFs in the order ``internal`` lists the forces).
        slot, indices, _ = self._pattern
        nb = len(self.bars)
        r1, p, r2, q = np.unravel_index(np.arange(36), (2, 3, 2, 3))
        sym = _SYM6[p, q]
        bar_col = (6 * np.arange(nb)[:, None] + sym).ravel()
        bar_sign = np.tile(np.where(r1 == r2, 1.0, -1.0), nb)
        rest = len(slot) - 36 * nb
        cols = np.r_[bar_col, 6 * nb + np.arange(rest)]
        signs = np.r_[bar_sign, np.ones(rest)]
        S = sp.csr_array((signs, (slot, cols)), shape=(len(indices), 6 * nb + rest))
        S.sort_indices()
        bd, hd, sd, wd = self._element_dofs
        return S, np.concatenate([bd.ravel(), hd.ravel(), sd.ravel(), wd.ravel()])


def free_dofs(model: Model) -> np.ndarray:
    """The DOF indices not held by ``model.fixed``, ascending."""
    mask = np.ones(model.n_dofs, dtype=bool)
    mask[model.fixed] = False
    return np.flatnonzero(mask)


def bar_lengths(x: np.ndarray, bars: np.ndarray) -> np.ndarray:
    """(B,) length of each bar at node positions ``x`` (N, 3), mm."""
    return np.linalg.norm(x[bars[:, 1]] - x[bars[:, 0]], axis=1)


def mesh_bars_hinges(triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The bars (every edge once) and hinges (every edge two triangles share) of a triangle mesh.

    Args:
        triangles: (T, 3) node indices, consistently oriented or not.

    Returns:
        ``(bars (B, 2), hinges (H, 4))``; a hinge (i, j, k, l) has its axis j-k on the shared edge and
        i, l the triangles' third nodes. An edge shared by more than two triangles raises ValueError.
    """
    t = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    # Each triangle's three edges (a, b) with its opposite node o.
    a = t[:, [0, 1, 2]].ravel()
    b = t[:, [1, 2, 0]].ravel()
    o = t[:, [2, 0, 1]].ravel()
    key = np.sort(np.stack([a, b], axis=1), axis=1)
    bars, inverse, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    if counts.max(initial=0) > 2:
        raise ValueError("an edge is shared by more than two triangles: not a manifold sheet")
    inverse = inverse.reshape(-1)
    order = np.argsort(inverse, kind="stable")
    shared = np.flatnonzero(counts == 2)
    first = np.searchsorted(inverse[order], shared)
    e1, e2 = order[first], order[first + 1]
    hinges = np.stack([o[e1], key[e1, 0], key[e1, 1], o[e2]], axis=1)
    return bars, hinges


def rows_cross(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """(n, 3) row-wise ``p x q``, written out: ``np.cross`` spends most of its time on axis handling
    for arrays this small (a few hundred rows), and gives the same bits (the same products and sums)."""
    p0, p1, p2 = p[:, 0], p[:, 1], p[:, 2]
    q0, q1, q2 = q[:, 0], q[:, 1], q[:, 2]
    out = np.empty(p.shape)
    out[:, 0] = p1 * q2 - p2 * q1
    out[:, 1] = p2 * q0 - p0 * q2
    out[:, 2] = p0 * q1 - p1 * q0
    return out


def rows_dot(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """(n,) row-wise ``p . q``, summed in the order ``einsum("ij,ij->i")`` sums three terms (its
    unrolled loop adds the first and third first): the same bits, so a path is not moved by rounding."""
    return (p[:, 0] * q[:, 0] + p[:, 2] * q[:, 2]) + p[:, 1] * q[:, 1]


def rows_norm(p: np.ndarray) -> np.ndarray:
    """(n,) row-wise ``|p|``, summed in ``np.linalg.norm(p, axis=1)``'s order (the same bits)."""
    return np.sqrt((p[:, 0] * p[:, 0] + p[:, 1] * p[:, 1]) + p[:, 2] * p[:, 2])


def _cross_table() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Where the entries of m's and n's Jacobians come from: columns of ``[0, a, b, c, b - a, b - c]``
    (16 columns, 0 a zero) and their signs, for ``(Dm, Dn)`` (3 x 12 each, blocks x_i, x_j, x_k, x_l).

    With a = x_i - x_j, b = x_k - x_j, c = x_k - x_l, ``m = a x b`` has the blocks -[b]x, [b - a]x,
    [a]x, 0 and ``n = b x c`` 0, [c]x, [b - c]x, -[b]x (``[v]x w = v x w``): the same numbers the
    product with constant selection matrices gives (its sums add exact zeros), by one gather."""
    def blocks(vectors, signs):
        idx, sgn = np.zeros((3, 12), np.int64), np.zeros((3, 12))
        for block, (v, s) in enumerate(zip(vectors, signs)):
            if v is None:
                continue
            base = 1 + 3 * v
            # [v]x = [[0, -v2, v1], [v2, 0, -v0], [-v1, v0, 0]]
            for r, col, comp, sign in ((0, 1, 2, -1), (0, 2, 1, 1), (1, 0, 2, 1), (1, 2, 0, -1), (2, 0, 1, -1),
                                       (2, 1, 0, 1)):
                idx[r, 3 * block + col], sgn[r, 3 * block + col] = base + comp, sign * s
        return idx, sgn
    a, b, c, ba, bc = range(5)
    return (*blocks((b, ba, a, None), (-1, 1, 1, 0)), *blocks((None, c, bc, b), (0, 1, 1, -1)))


_DM_IDX, _DM_SIGN, _DN_IDX, _DN_SIGN = _cross_table()


def _vectors(x: np.ndarray, hinges: np.ndarray):
    i, j, k, l = hinges.T
    a = x[i] - x[j]
    b = x[k] - x[j]
    c = x[k] - x[l]
    return a, b, c, rows_cross(a, b), rows_cross(b, c)


def _angles(m: np.ndarray, n: np.ndarray, c: np.ndarray) -> np.ndarray:
    """The dihedral angle from the wings' normals ``m``, ``n`` and the vector ``c`` (``dihedral``)."""
    cos = rows_dot(m, n) / (rows_norm(m) * rows_norm(n))
    eta = np.where(rows_dot(m, c) < 0.0, -1.0, 1.0)
    return np.mod(eta * np.arccos(np.clip(cos, -1.0, 1.0)), 2.0 * np.pi)


def dihedral(x: np.ndarray, hinges: np.ndarray) -> np.ndarray:
    """(H,) dihedral angle of each hinge at node positions ``x``, rad, in [0, 2 pi); pi is flat."""
    hinges = np.asarray(hinges, dtype=np.int64).reshape(-1, 4)
    _, _, c, m, n = _vectors(np.asarray(x, dtype=float), hinges)
    return _angles(m, n, c)


def dihedral_derivatives(x: np.ndarray, hinges: np.ndarray, hessian: bool = True):
    """Dihedral angles with their gradient and (optionally) Hessian in the hinge's 12 coordinates.

    Args:
        x: (N, 3) node positions, mm.
        hinges: (H, 4) node indices (i, j, k, l).
        hessian: also return the (H, 12, 12) Hessian.

    Returns:
        ``(theta (H,), grad (H, 12), hess (H, 12, 12) or None)``; the 12 coordinates are
        x_i, x_j, x_k, x_l in that order.
    """
    x = np.asarray(x, dtype=float)
    hinges = np.asarray(hinges, dtype=np.int64).reshape(-1, 4)
    a, b, c, m, n = _vectors(x, hinges)
    theta = _angles(m, n, c)
    h = len(hinges)
    mm, nn, bb = rows_dot(m, m), rows_dot(n, n), rows_dot(b, b)
    lb = np.sqrt(bb)
    A, B = rows_dot(a, b) / bb, rows_dot(c, b) / bb
    gi = (lb / mm)[:, None] * m
    gl = -(lb / nn)[:, None] * n
    gj = (A - 1.0)[:, None] * gi - B[:, None] * gl
    gk = (B - 1.0)[:, None] * gl - A[:, None] * gi
    grad = np.concatenate([gi, gj, gk, gl], axis=1)
    if not hessian:
        return theta, grad, None

    # The Jacobians (3 x 12) of m = a x b and n = b x c, gathered (_cross_table).
    ba, bc = b - a, b - c
    zero = np.zeros((h, 3))
    W = np.concatenate([zero[:, :1], a, b, c, ba, bc], axis=1)             # (H, 16), see _cross_table
    Dm = W[:, _DM_IDX] * _DM_SIGN                                           # (H, 3, 12)
    Dn = W[:, _DN_IDX] * _DN_SIGN
    bDb = np.concatenate([zero, -b, b, zero], axis=1)                      # b^T d b / dx, (H, 12)
    Dlb = bDb / lb[:, None]
    # d|m|^2 = 2 m^T Dm, and m^T [v]x = (m x v)^T: six cross products in one call.
    mx = rows_cross(np.concatenate([m, m, m, n, n, n]), np.concatenate([b, ba, a, c, bc, b])).reshape(6, h, 3)
    Dmm = 2.0 * np.concatenate([-mx[0], mx[1], mx[2], zero], axis=1)
    Dnn = 2.0 * np.concatenate([zero, mx[3], mx[4], -mx[5]], axis=1)
    outer = lambda p, q: p[:, :, None] * q[:, None, :]  # noqa: E731 - (H,3) x (H,12) -> (H,3,12)
    # g_i = |b| m / |m|^2 and g_l = -|b| n / |n|^2 by the product rule.
    Dgi = (outer(m, Dlb) + lb[:, None, None] * Dm) / mm[:, None, None] - outer(gi, Dmm / mm[:, None])
    Dgl = -(outer(n, Dlb) + lb[:, None, None] * Dn) / nn[:, None, None] - outer(gl, Dnn / nn[:, None])
    Dbb = 2.0 * bDb
    # d(a.b) = b^T da + a^T db, d(c.b) = b^T dc + c^T db, block by block.
    DA = np.concatenate([b, -b - a, a, zero], axis=1) / bb[:, None] - (A / bb)[:, None] * Dbb
    DB = np.concatenate([zero, -c, b + c, -b], axis=1) / bb[:, None] - (B / bb)[:, None] * Dbb
    Dgj = outer(gi, DA) + (A - 1.0)[:, None, None] * Dgi - outer(gl, DB) - B[:, None, None] * Dgl
    Dgk = outer(gl, DB) + (B - 1.0)[:, None, None] * Dgl - outer(gi, DA) - A[:, None, None] * Dgi
    hess = np.concatenate([Dgi, Dgj, Dgk, Dgl], axis=1).reshape(h, 12, 12)
    # Exact up to rounding; symmetrised so the assembled tangent is symmetric to the last bit.
    hess = 0.5 * (hess + hess.transpose(0, 2, 1))
    return theta, grad, hess


def stop_folds(model: Model, x: np.ndarray) -> np.ndarray:
    """(S,) each stop's fold ``phi`` at node positions ``x``, rad (positive towards its guarded side)."""
    theta = dihedral(x, model.stops.reshape(-1, 4)).reshape(-1, 2)
    return np.sum(model.stop_sign * (theta - np.pi), axis=1)


def stop_response(model: Model, phi: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """The stops' energy (summed) and (S,) each one's moment ``dE/dphi`` and tangent ``d2E/dphi2`` at
    its fold ``phi`` (the module docstring: sharp where ``stop_band`` is zero, the smooth onset over the
    band elsewhere; all sharp, the figures are the sharp stop's arithmetic to the bit)."""
    k, b = model.stop_k, model.stop_band
    over = np.maximum(phi - model.stop_angle, 0.0)
    if not (b > 0.0).any():                                                 # every stop sharp
        return 0.5 * float(np.dot(k, over ** 2)), k * over, k * (over > 0.0)
    s = phi - model.stop_angle + 0.5 * b
    ramp = (s > 0.0) & (s < b)
    past = (s >= b) & (s > 0.0)
    bb = np.where(ramp, b, 1.0)
    e = np.where(ramp, k * s ** 3 / (6.0 * bb), np.where(past, 0.5 * k * over ** 2 + k * b * b / 24.0, 0.0))
    moment = np.where(ramp, k * s * s / (2.0 * bb), np.where(past, k * over, 0.0))
    tangent = np.where(ramp, k * s / bb, np.where(past, k, 0.0))
    return float(e.sum()), moment, tangent


def _stop_terms(model: Model, x: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """The stops' energy, (S*24,) force and (S*24*24,) tangent entries at positions ``x``."""
    n = len(model.stops)
    theta, grad, hess = dihedral_derivatives(x, model.stops.reshape(-1, 4))
    sign = model.stop_sign.reshape(-1)
    phi = np.sum((sign * (theta - np.pi)).reshape(n, 2), axis=1)
    e, moment, tangent = stop_response(model, phi)                          # N*mm, N*mm, N*mm/rad
    g = (sign[:, None] * grad).reshape(n, 24)                               # d phi / d x, both hinges
    hd = np.zeros((n, 2, 12, 2, 12))
    hs = (sign[:, None, None] * hess).reshape(n, 2, 12, 12)
    hd[:, 0, :, 0], hd[:, 1, :, 1] = hs[:, 0], hs[:, 1]
    k = (moment[:, None, None] * hd.reshape(n, 24, 24)
         + tangent[:, None, None] * g[:, :, None] * g[:, None, :])
    return e, (moment[:, None] * g).ravel(), k.ravel()


def _web_terms(model: Model, x: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """The membranes' energy, (W*3*WEB_NODES,) force and (W*(3*WEB_NODES)^2,) tangent entries at ``x``."""
    nw, m = len(model.webs), WEB_NODES
    xw = x[model.webs]                                                      # (W, M, 3)
    w = np.arange(nw)[:, None]
    i, j = model.web_pairs[..., 0], model.web_pairs[..., 1]
    d = xw[w, j] - xw[w, i]                                                 # (W, P, 3)
    L = np.linalg.norm(d, axis=2)
    e = d / L[..., None]
    delta = L - model.web_rest_mm
    t = np.einsum("wpq,wq->wp", model.web_q, delta)                         # pair forces, N
    sel = np.zeros(model.web_pairs.shape[:2] + (m,))                        # (W, P, M): +1 at j, -1 at i
    np.put_along_axis(sel, j[..., None], 1.0, axis=2)
    np.put_along_axis(sel, i[..., None], -1.0, axis=2)
    J = (sel[..., :, None] * e[..., None, :]).reshape(nw, -1, 3 * m)      # d delta / d x, (W, P, 3M)
    force = np.einsum("wpa,wp->wa", J, t)
    K = np.einsum("wpa,wpq,wqb->wab", J, model.web_q, J)
    geo = (t / L)[..., None, None] * (np.eye(3) - e[..., :, None] * e[..., None, :])   # (W, P, 3, 3)
    K += np.einsum("wpn,wpm,wpkl->wnkml", sel, sel, geo).reshape(nw, 3 * m, 3 * m)
    return 0.5 * float(np.einsum("wp,wp->", delta, t)), force.ravel(), K.ravel()


def energy(model: Model, u: np.ndarray) -> float:
    """The stored energy of every element (bars, hinges, stops, membranes) at displacement ``u``, N*mm:
    ``internal``'s energy without its force and tangent (a line search's figure)."""
    x = model.x0 + np.asarray(u, dtype=float).reshape(-1, 3)
    e = 0.5 * float(np.dot(model.bar_k, (bar_lengths(x, model.bars) - model.bar_rest_mm) ** 2))
    if len(model.hinges):
        e += 0.5 * float(np.dot(model.hinge_k, (dihedral(x, model.hinges) - model.hinge_rest) ** 2))
    if len(model.stops):
        e += stop_response(model, stop_folds(model, x))[0]
    if len(model.webs):
        delta = model.web_lengths(x) - model.web_rest_mm
        e += 0.5 * float(np.einsum("wp,wpq,wq->", delta, model.web_q, delta))
    return e


def internal(model: Model, u: np.ndarray) -> tuple[float, np.ndarray, sp.csr_array]:
    """Stored energy, internal force and tangent stiffness at displacement ``u``.

    Args:
        model: the bar-and-hinge model.
        u: (3N,) nodal displacements, mm (fixed DOFs are taken as given; solvers keep them at zero).

    Returns:
        ``(energy N*mm, force (3N,) N, tangent (3N, 3N) N/mm as CSR)``; the force is the gradient of
        the energy and the tangent its exact Hessian (including the geometric terms).
    """
    u = np.asarray(u, dtype=float).reshape(-1)
    ndof = model.n_dofs
    x = model.x0 + u.reshape(-1, 3)
    energy = 0.0
    fvals, kvals = [], []

    if len(model.bars):
        p, q = model.bars.T
        d = x[q] - x[p]
        L = np.linalg.norm(d, axis=1)
        e = d / L[:, None]
        stretch = L - model.bar_rest_mm
        t = model.bar_k * stretch                                            # axial force, N
        energy += 0.5 * float(np.dot(model.bar_k, stretch**2))
        fq = t[:, None] * e
        fvals.append(np.concatenate([-fq, fq], axis=1).ravel())
        # k e e^T + (t / L)(I - e e^T): material plus geometric stiffness, the six distinct entries of
        # the 3 x 3 K of the bar's [[K, -K], [-K, K]] block (``Model._assembly`` spreads them).
        kb = (model.bar_k - t / L)[:, None] * (e[:, _SYM_P] * e[:, _SYM_Q])
        kb[:, [0, 3, 5]] += (t / L)[:, None]
        kvals.append(kb.ravel())

    if len(model.hinges):
        theta, grad, hess = dihedral_derivatives(x, model.hinges)
        dtheta = theta - model.hinge_rest
        moment = model.hinge_k * dtheta                                     # N*mm
        energy += 0.5 * float(np.dot(model.hinge_k, dtheta**2))
        fvals.append((moment[:, None] * grad).ravel())
        hess *= moment[:, None, None]
        hess += model.hinge_k[:, None, None] * grad[:, :, None] * grad[:, None, :]
        kvals.append(hess.ravel())

    if len(model.stops):
        e_stop, f_stop, k_stop = _stop_terms(model, x)
        energy += e_stop
        fvals.append(f_stop)
        kvals.append(k_stop)

    if len(model.webs):
        e_web, f_web, k_web = _web_terms(model, x)
        energy += e_web
        fvals.append(f_web)
        kvals.append(k_web)

    _, indices, indptr = model._pattern
    S, dofs = model._assembly
    force = np.bincount(dofs, weights=np.concatenate(fvals), minlength=ndof) if fvals else np.zeros(ndof)
    data = S @ np.concatenate(kvals) if kvals else np.zeros(0)
    K = sp.csr_array((data, indices, indptr), shape=(ndof, ndof))
    return energy, force, K
