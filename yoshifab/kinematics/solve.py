"""A bracketed root finder that reports what it did.

Bisection on a sign-change bracket: it cannot leave the bracket, so it never
returns a root of another branch, and its cost is known in advance,
``log2(width / tol)`` steps -- what the speed-against-accuracy chart plots.
(The build must not import SciPy, 0.2 s, for one scalar root.)
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class Solution:
    """A numerical solution: values, whether it converged, how well, how fast."""

    values: dict[str, float]
    success: bool
    residual: float
    iterations: int
    message: str = ""
    extra: dict = field(default_factory=dict)

    def __getitem__(self, key: str) -> float:
        return self.values[key]


def bisect(f, lo: float, hi: float, tol: float = 1e-14, max_iter: int = 200) -> tuple[float, int, bool]:
    """The root of ``f`` in ``[lo, hi]`` where ``f(lo)`` and ``f(hi)`` differ in sign.

    Returns:
        (root, iterations, converged): converged when the bracket is below ``tol``.
    """
    flo = f(lo)
    for k in range(1, max_iter + 1):
        mid = 0.5 * (lo + hi)
        fm = f(mid)
        if fm == 0:
            return mid, k, True
        if (fm > 0) == (flo > 0):
            lo, flo = mid, fm
        else:
            hi = mid
        if hi - lo <= tol:
            return 0.5 * (lo + hi), k, True
    return 0.5 * (lo + hi), max_iter, False


def bisect_array(f, lo, hi, tol: float = 1e-14, max_iter: int = 200):
    """:func:`bisect` on arrays of brackets at once, each element stepping exactly as
    the scalar search would (its own early stop), so the roots are the scalar ones.

    Returns:
        (roots, iterations, converged) arrays.
    """
    import numpy as np

    lo, hi = np.array(lo, float), np.array(hi, float)
    flo = f(lo)
    root = np.full(lo.shape, np.nan)
    iters = np.full(lo.shape, max_iter)
    active = np.ones(lo.shape, bool)
    for k in range(1, max_iter + 1):
        mid = 0.5 * (lo + hi)
        fm = f(mid)
        hit = active & (fm == 0)
        root[hit], iters[hit] = mid[hit], k
        active &= ~hit
        same = (fm > 0) == (flo > 0)
        step_lo = active & same
        lo, flo = np.where(step_lo, mid, lo), np.where(step_lo, fm, flo)
        hi = np.where(active & ~same, mid, hi)
        done = active & (hi - lo <= tol)
        root[done], iters[done] = 0.5 * (lo + hi)[done], k
        active &= ~done
        if not active.any():
            break
    root[active] = 0.5 * (lo + hi)[active]
    return root, iters, ~active
