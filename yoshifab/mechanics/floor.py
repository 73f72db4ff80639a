"""The crease strips' triangles cannot be crushed flat: a floor on their heights (issue 24).

A bar-and-hinge strip is a row of slivers (a crease ~25 mm long, ~1 mm wide at resolution 1); pressed
across, a sliver's wing node can be pushed onto its hinge's axis, where the dihedral angle is undefined
and the hinge's force unbounded: that is where the whole stroke stopped. The printed strip is TPU
``t3`` thick, so its two sides cannot come closer than that: each strip triangle's height (its wing's
distance from the axis line) has a one-sided floor at ``t3``, below which the strip's own across
stiffness ``E t3 / (1 - nu^2)`` over the width the triangle spans pushes it back (``strip_floor``,
``floor_terms``). A penalty is finite at the axis, so the solvers also refuse a step that takes a
triangle under a tenth of its floor or turns its height over (``TriangleFloor.allows``), as FE codes
bound a step that would invert an element. Above its floor a triangle adds exactly nothing: an
un-pressed state is bit-identical to one without the floor.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .elements import Model

__all__ = ["GUARD_FRACTION", "TriangleFloor", "floor_terms", "height_derivatives", "height_vectors", "strip_floor",
           "triangle_heights"]

#: A guarded triangle may be pressed into its floor, but a descent or a step that takes it below this
#: fraction of its floor height is refused (the height's direction, and the hinge's angle, would be
#: lost near zero: an inverted element, which FE codes guard against the same way).
GUARD_FRACTION = 0.1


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
    """

    triangles: np.ndarray
    floor_mm: np.ndarray
    k_N_per_mm: np.ndarray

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
        h1 = np.linalg.norm(v1, axis=1)
        return bool(np.all(h1 >= GUARD_FRACTION * self.floor_mm) and np.all(np.einsum("ij,ij->i", v0, v1) > 0.0))


def height_vectors(x: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """(T, 3) each triangle's height vector: from the foot on the line through its second and third
    nodes to its first node, mm."""
    w, j, k = triangles.T
    a, b = x[w] - x[j], x[k] - x[j]
    t = np.einsum("ij,ij->i", a, b) / np.einsum("ij,ij->i", b, b)
    return a - t[:, None] * b


def triangle_heights(x: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """(T,) the distance of each triangle's first node from the line through its other two, mm."""
    w, j, k = triangles.T
    b = x[k] - x[j]
    return np.linalg.norm(np.cross(x[w] - x[j], b), axis=1) / np.linalg.norm(b, axis=1)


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
    bb = np.einsum("ij,ij->i", b, b)
    t = np.einsum("ij,ij->i", a, b) / bb
    v = a - t[:, None] * b
    h = np.linalg.norm(v, axis=1)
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
    """The floor on every crease-strip hinge's two triangles of ``boom`` (a ``model.Boom``).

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
    return TriangleFloor(tri, floor, k)


def floor_terms(floor: TriangleFloor, model: Model, u: np.ndarray):
    """The floor's penalty at ``u``: ``(energy N mm, force (3N,) N, tangent or None)``.

    Energy ``k/2 min(0, h - floor)^2`` per triangle; the tangent is the penalty's exact Hessian,
    ``k (grad h grad h^T + (h - floor) hess h)``, for the triangles pressed (None when none is, so an
    un-pressed state is bit-identical to one without the floor).
    """
    x = model.x0 + np.asarray(u, float).reshape(-1, 3)
    n = model.n_dofs
    h = triangle_heights(x, floor.triangles)
    pressed = np.flatnonzero(h < floor.floor_mm)
    if not pressed.size:
        return 0.0, np.zeros(n), None
    tri = floor.triangles[pressed]
    h, grad, hess = height_derivatives(x, tri)
    k = floor.k_N_per_mm[pressed]
    gap = h - floor.floor_mm[pressed]                                        # < 0
    dofs = (3 * tri[:, :, None] + np.arange(3)).reshape(-1, 9)
    f = np.bincount(dofs.ravel(), weights=((k * gap)[:, None] * grad).ravel(), minlength=n)
    K = k[:, None, None] * (grad[:, :, None] * grad[:, None, :] + gap[:, None, None] * hess)
    rows = np.repeat(dofs, 9, axis=1).ravel()
    cols = np.tile(dofs, (1, 9)).ravel()
    return 0.5 * float(k @ gap**2), f, sp.csr_array(sp.coo_array((K.ravel(), (rows, cols)), shape=(n, n)))

