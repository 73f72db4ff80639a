"""Self-contact of a folded boom: does it pass through itself?

A module's body here is its core: the convex hull of its two interface
triangles (base and top), the prism or wedge the tube's cross-section sweeps,
shrunk about its centroid by the sheet's thickness. Two things are left out,
on purpose. The facet apexes: a bend folds one side of a module flat, and the
rigid model then lays the facets of neighbouring bends over one another in
shapes the paper prints and loads (with the apexes in, the hulls of modules
two apart overlap by 17 mm in three equal bends). And the touching: a bend's
base and top share a hinge edge, so modules two or more apart meet there by
construction; shrunk by the thickness, they come apart (0.75 mm at the
default), and what still overlaps is a boom passing through itself. Measured
on every 3- and 4-module sequence: no contact; nine equal bends (a full turn
about the hinge, 9 x 41.8 deg): modules 1 and 9 overlap; five (209 deg) with
a module before and after them: those two overlap.

Modules next to each other share an interface and are not tested; every
other pair is. A pair is clear when a plane separates the two bodies: tried
first along the interfaces' normals and the line between the centroids
(which settles nearly every pair of a boom that does not come back on
itself), then by Gilbert's iteration on the Minkowski difference (the
Frank-Wolfe form, vectorized over every pair at once), which gives the
distance's lower bound (a separating plane, certified) and upper bound (two
points, one in each body).
"""

from __future__ import annotations

import math

import numpy as np

#: Gilbert iterations; pairs the axis tests did not settle are few and converge in tens.
ITERATIONS = 96


def cores(frames: np.ndarray, length: float, thickness: float) -> np.ndarray:
    """(..., m + 1, 4, 4) interface frames -> (..., m, 6, 3) each module's core, shrunk by ``thickness``."""
    from .table1 import base_triangle

    tri = np.einsum("...ij,kj->...ki", frames[..., :3, :3], base_triangle(length)) + frames[..., None, :3, 3]
    nodes = np.concatenate([tri[..., :-1, :, :], tri[..., 1:, :, :]], axis=-2)
    centre = nodes.mean(axis=-2, keepdims=True)
    scale = max(0.0, 1.0 - thickness / (length / math.sqrt(3)))
    return centre + (nodes - centre) * scale


def pairs(modules: int, first: int = 0) -> np.ndarray:
    """(P, 2) index pairs (i, j), j >= i + 2, of modules that are not neighbours; j >= ``first``."""
    i, j = np.triu_indices(modules, k=2)
    keep = j >= first
    return np.column_stack([i[keep], j[keep]])


def gaps(a: np.ndarray, b: np.ndarray, axes: np.ndarray | None = None,
         exact: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Distance bounds between the convex hulls of point sets a (P, n, 3) and b (P, k, 3).

    Args:
        axes: optional (P, q, 3) directions to try as separating-plane normals first.
        exact: iterate on every pair (for the figure reported), not only on
            the pairs no trial axis separates (enough to decide contact).

    Returns:
        (lower, upper), each (P,): lower > 0 is a certified separation (a plane
        with a on one side and b on the other, ``lower`` apart); lower <= 0
        means no separating plane was found: the bodies overlap, or come
        within the iteration's tolerance of it. ``upper`` is inf where the
        iteration did not run.
    """
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    trial = [(b.mean(1) - a.mean(1))[:, None]]
    if axes is not None:
        trial.append(np.asarray(axes, float))
    trial = np.concatenate(trial, axis=1)
    trial = trial / (np.linalg.norm(trial, axis=-1, keepdims=True) + 1e-300)
    pa = np.einsum("pnk,pqk->pqn", a, trial)
    pb = np.einsum("pnk,pqk->pqn", b, trial)
    # along +u b lies beyond a, along -u a beyond b
    lower = np.maximum(pb.min(-1) - pa.max(-1), pa.min(-1) - pb.max(-1)).max(-1, initial=-np.inf)
    upper = np.full(len(a), np.inf)
    todo = np.arange(len(a)) if exact else np.flatnonzero(lower <= 0)
    if todo.size:
        lo, up = _gilbert(a[todo], b[todo])
        lower[todo] = np.maximum(lower[todo], lo)
        upper[todo] = up
    return lower, upper


def _gilbert(a: np.ndarray, b: np.ndarray, iterations: int = ITERATIONS):
    """Closest point of conv(a - b) to the origin by Gilbert's (Frank-Wolfe) iteration."""
    diff = (a[:, :, None, :] - b[:, None, :, :]).reshape(len(a), -1, 3)
    rows = np.arange(len(a))
    x = diff.mean(1)
    lower = np.full(len(a), -np.inf)
    for _ in range(iterations):
        norm = np.linalg.norm(x, axis=1)
        dots = np.einsum("pnk,pk->pn", diff, x)
        k = dots.argmin(1)
        s = diff[rows, k]
        lower = np.maximum(lower, dots[rows, k] / np.maximum(norm, 1e-300))
        step = s - x
        t = np.clip(-(x * step).sum(1) / np.maximum((step * step).sum(1), 1e-300), 0.0, 1.0)
        x = x + t[:, None] * step
        if np.all(norm - lower <= 1e-9 * (1 + norm)):
            break
    return lower, np.linalg.norm(x, axis=1)


def _axes(frames: np.ndarray, pr: np.ndarray) -> np.ndarray:
    """The interfaces between two modules: their normals separate a boom that does not turn back."""
    normals = frames[..., :3, 2]
    return np.stack([normals[..., pr[:, 0] + 1, :], normals[..., (pr[:, 0] + pr[:, 1] + 1) // 2, :],
                     normals[..., pr[:, 1], :]], axis=-2)


def clearance(frames: np.ndarray, length: float, thickness: float,
              exact: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every pair of non-neighbouring modules of one boom and their distance bounds.

    Args:
        frames: (m + 1, 4, 4) the interface frames, base first.

    Returns:
        (pairs (P, 2), lower (P,), upper (P,)), in the unit of ``length``.
    """
    pr = pairs(len(frames) - 1)
    body = cores(frames, length, thickness)
    if not len(pr):
        return pr, np.zeros(0), np.zeros(0)
    lower, upper = gaps(body[pr[:, 0]], body[pr[:, 1]], _axes(frames, pr), exact=exact)
    return pr, lower, upper


def least(frames: np.ndarray, length: float, thickness: float) -> np.ndarray:
    """(K, m + 1, 4, 4) frames of K booms -> (K,) each boom's least pair bound (<= 0: contact).

    Decides contact, as the search does (the iteration runs only where no
    trial axis separates); for the figure reported use :func:`clearance`.
    """
    k, m = frames.shape[0], frames.shape[1] - 1
    pr = pairs(m)
    if not len(pr):
        return np.full(k, np.inf)
    body = cores(frames, length, thickness)  # (K, m, 6, 3)
    axes = _axes(frames, pr)  # (K, P, 3, 3)
    lower, _ = gaps(body[:, pr[:, 0]].reshape(-1, 6, 3), body[:, pr[:, 1]].reshape(-1, 6, 3),
                    axes.reshape(-1, 3, 3))
    return lower.reshape(k, -1).min(1)


def touches_new(frames: np.ndarray, length: float, thickness: float, old: np.ndarray | None = None) -> np.ndarray:
    """(n, k + 1, 4, 4) frames of n booms of k modules -> (n,) bool: does module k touch modules 1..k-2?

    For a search that grows booms one module at a time: only the new module is
    tested. Spheres about each core reject the pairs that are far apart first.

    Args:
        old: the cores of modules 1..k-2, (n, k - 2, 6, 3), if the search keeps them
            (they do not change as a boom grows); made from ``frames`` otherwise.
    """
    n, k = frames.shape[0], frames.shape[1] - 1
    hit = np.zeros(n, bool)
    if k < 3:
        return hit
    new = cores(frames[:, k - 1:], length, thickness)[:, 0]
    if old is None:
        old = cores(frames[:, :k - 1], length, thickness)  # modules 1 .. k-2 (0-based 0 .. k-3)
    c_new, c_old = new.mean(1), old.mean(2)
    r_new = np.linalg.norm(new - c_new[:, None], axis=-1).max(-1)
    r_old = np.linalg.norm(old - c_old[:, :, None], axis=-1).max(-1)
    near = np.linalg.norm(c_old - c_new[:, None], axis=-1) <= r_old + r_new[:, None]
    rows, cols = np.nonzero(near)
    if rows.size:
        axes = np.stack([frames[rows, cols + 1, :3, 2], frames[rows, (cols + k) // 2, :3, 2],
                         frames[rows, k - 1, :3, 2]], axis=1)
        lower, _ = gaps(old[rows, cols], np.broadcast_to(new[rows], (len(rows), 6, 3)), axes)
        hit[rows[lower <= 0]] = True
    return hit
