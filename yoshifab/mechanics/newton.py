"""The linear algebra and Newton's method under the path solvers of a bar-and-hinge model.

* ``Factor`` / ``factorize``: a sparse factorization of a symmetric tangent, with its inertia.
* ``Space``: the unknowns of a solve (free DOFs, some tied to move as one, a rigid plate), and
  ``Space.factorize``: their tangent gathered from the full one and factorized in an elimination
  order found once per sparsity.
* ``newton_solve``: Newton with the consistent tangent in a ``Space``, reusing a factor while it
  contracts the residual fast (or, ``krylov=True``, as the preconditioner of ``krylov_solve``'s
  GMRES on each iterate's own tangent: the plate stroke's steps); ``equilibrium`` is its public face
  under a fixed load.
* ``linear_solve``, ``negative_eigenvalues``: one factorization of the tangent.

Stability is read from the tangent on the unknowns by Sylvester's law of inertia: it is factorized as
``P K P^T = L D L^T`` (SuperLU with symmetric, diagonal pivoting), and the number of negative pivots is
the number of negative eigenvalues. Every converged state's tangent is factorized (for its inertia and
the next predictor); Newton's iterations reuse the last factor while it contracts the residual fast and
factorize afresh when it does not, and each factor serves every solve made with it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from ..errors import GeometryError, ParamError
from .elements import Model, free_dofs, internal

__all__ = [
    "Equilibrium", "Factor", "NewtonResult", "Space", "checked_vector", "equilibrium", "extent_mm",
    "factorize", "floor_N", "krylov_solve", "linear_solve", "negative_eigenvalues", "newton_solve", "softest_mode",
    "stalled",
]

# A pivot below this fraction of the largest counts as zero: the tangent is singular (a mechanism or
# a critical point). Double precision leaves ~1e-16 on a true zero; 1e-12 keeps four orders of margin.
SINGULAR_PIVOT = 1e-12

# A factor (the last converged state's, or one made this step) is reused while it cuts the residual
# tenfold per iteration (modified Newton: an assembly and a solve, no factorization); an iteration that
# does worse has the tangent at the current iterate factorized. A looser bound (0.25) let a stiff-and-
# soft model (the boom's link bars) crawl linearly through 15 cheap iterations where Newton takes 4.
REUSE_CONTRACTION = 0.1

# ``krylov_solve``'s relative residual (the inexact Newton step's forcing term: the step is a Newton
# step to this fraction, so Newton's convergence is linear at this rate at worst), and its GMRES steps
# before it gives up and the tangent is factorized: a step costs a solve with the factor (~0.35 ms on
# the 3-module boom) and a factorization ~6 ms, so past ~8 steps factorizing is cheaper.
KRYLOV_RTOL = 1e-4
KRYLOV_STEPS = 8


@dataclass(frozen=True)
class Equilibrium:
    """An equilibrium state found by Newton's method.

    Attributes:
        u: (3N,) displacements, mm.
        converged: the residual met the tolerance.
        residual_N: norm of the out-of-balance force on the free DOFs at ``u``.
        iterations: Newton iterations taken.
        negative_eigenvalues: of the tangent on the free DOFs at ``u`` (0: stable).
    """

    u: np.ndarray
    converged: bool
    residual_N: float
    iterations: int
    negative_eigenvalues: int


# --------------------------------------------------------------------------------------------- linear algebra

@dataclass(frozen=True)
class Factor:
    """An LDL^T-like factorization of a symmetric tangent: solve, inertia, singularity."""

    lu: object | None            # scipy SuperLU, None when exactly singular
    negative: int                # negative pivots = negative eigenvalues (Sylvester)
    singular: bool               # a pivot is (numerically) zero
    order: np.ndarray | None = None  # lu is of K[order][:, order] (Space.factorize); None: of K

    def solve(self, b: np.ndarray) -> np.ndarray:
        if self.order is None:
            return self.lu.solve(b)
        y = self.lu.solve(np.ascontiguousarray(b[self.order]))
        x = np.empty_like(y)
        x[self.order] = y
        return x


def factorize(K: sp.csc_array) -> Factor:
    """Factorize the symmetric tangent ``K`` (on the unknowns) for solves and its inertia."""
    return _factor(K, "MMD_AT_PLUS_A", None)


def _factor(K: sp.csc_array, permc_spec: str, order: np.ndarray | None) -> Factor:
    n = K.shape[0]
    if n == 0:
        return Factor(None, 0, False)
    try:
        # No row pivoting off the diagonal: the pivots are those of P K P^T = L D L^T, whose signs
        # give the inertia. A stiffness matrix near a stable state is well served by this.
        lu = splu(K, permc_spec=permc_spec, diag_pivot_thresh=0.0, options={"SymmetricMode": True})
    except RuntimeError:
        return Factor(None, n, True)
    if not np.array_equal(lu.perm_r, lu.perm_c):
        # SuperLU left the diagonal (a zero pivot met): inertia unknown, factor again with pivoting.
        try:
            lu = splu(K)
        except RuntimeError:
            return Factor(None, n, True)
        return Factor(lu, n, True, order)
    d = lu.U.diagonal()
    scale = np.abs(d).max()
    singular = not np.isfinite(scale) or scale == 0.0 or np.abs(d).min() <= SINGULAR_PIVOT * scale
    return Factor(lu, int(np.count_nonzero(d < 0.0)), bool(singular), order)


class _Gather:
    """How a Space's tangent is taken from the full one and factorized: its entries gathered (and
    summed over a tie) straight into a CSC matrix already in a fill-reducing elimination order.

    The order is the one ``factorize`` finds (minimum degree on K + K^T), found once from the
    sparsity alone, which never changes along a solve (the elements' DOFs are fixed); finding it
    afresh, and slicing K, was a fifth of every factorization of the boom's tangent.
    """

    def __init__(self, space: Space, K: sp.csr_array):
        self.indptr, self.indices = K.indptr.copy(), K.indices.copy()
        size = space.size
        where = np.full(space.n, -1, dtype=np.int64)   # the unknown each DOF moves with, -1: none
        if space.T is None:
            where[space.idx] = np.arange(size)
        else:
            t = space.T.tocoo()
            where[t.row] = t.col
        a = where[np.repeat(np.arange(K.shape[0]), np.diff(K.indptr))]
        b = where[K.indices]
        keep = (a >= 0) & (b >= 0)
        self.take, a, b = np.flatnonzero(keep), a[keep], b[keep]
        self.size = size
        # The order from the structure alone: minimum degree on a diagonally dominant matrix of the
        # same pattern (so SuperLU keeps to the diagonal), then the inverse of its column permutation.
        off = a != b
        degree = np.bincount(b[off], minlength=size).astype(float)
        diag = np.arange(size)  # the diagonal in the same COO build (scipy 1.11 has no diags_array)
        pattern = sp.csc_array((np.concatenate([np.full(int(off.sum()), -1.0), degree + 1.0]),
                                (np.concatenate([a[off], diag]), np.concatenate([b[off], diag]))), shape=(size, size))
        lu = splu(pattern, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True})
        position = np.asarray(lu.perm_c, dtype=np.int64)   # unknown i is eliminated position[i]-th
        self.order = np.argsort(position)
        key = position[b] * size + position[a]             # column-major: CSC
        keys, self.slot = np.unique(key, return_inverse=True)
        self.slot = self.slot.reshape(-1)
        self.nnz = len(keys)
        self.rows = (keys % size).astype(np.int32)
        self.colptr = np.searchsorted(keys // size, np.arange(size + 1)).astype(np.int32)

    def fits(self, K: sp.csr_array) -> bool:
        return np.array_equal(K.indptr, self.indptr) and np.array_equal(K.indices, self.indices)

    def factor(self, K: sp.csr_array) -> Factor:
        data = np.bincount(self.slot, weights=K.data[self.take], minlength=self.nnz)
        B = sp.csc_array((data, self.rows, self.colptr), shape=(self.size, self.size))
        return _factor(B, "NATURAL", self.order)


def _sub(K: sp.csr_array, rows: np.ndarray, cols: np.ndarray | None = None) -> sp.csc_array:
    cols = rows if cols is None else cols
    return sp.csc_array(K[rows][:, cols])


class Space:
    """The unknowns of a solve: free DOFs, some of them tied to move as one (a rigid plate).

    Without a tie it is an index set; with one, ``u = T q`` with ``T`` putting the tie's single unknown
    on each of its DOFs, so the tangent is ``T^T K T`` and a force on the tie is the sum over its DOFs.
    """

    def __init__(self, n: int, unknown: np.ndarray, tied: np.ndarray | None = None):
        self.n = n
        self._gather = None
        unknown = np.asarray(unknown, dtype=np.int64)
        if tied is None or len(tied) == 0:
            self.idx, self.T, self.Tt, self.size = unknown, None, None, len(unknown)
            return
        tied = np.unique(np.asarray(tied, dtype=np.int64))
        rest = np.setdiff1d(unknown, tied)
        rows = np.r_[rest, tied]
        cols = np.r_[np.arange(len(rest)), np.full(len(tied), len(rest))]
        self.idx, self.size = None, len(rest) + 1
        self.T = sp.csr_array((np.ones(len(rows)), (rows, cols)), shape=(n, self.size))
        self.Tt = sp.csr_array(self.T.T)

    def restrict(self, K: sp.csr_array) -> sp.csc_array:
        return _sub(K, self.idx) if self.T is None else sp.csc_array(self.Tt @ K @ self.T)

    def factorize(self, K: sp.csr_array) -> Factor:
        """``factorize(self.restrict(K))``, in an elimination order found once for K's sparsity."""
        if self.size == 0:
            return Factor(None, 0, False)
        K = K if isinstance(K, sp.csr_array) else sp.csr_array(K)
        if self._gather is None or not self._gather.fits(K):
            self._gather = _Gather(self, K)
        return self._gather.factor(K)

    def reduce(self, v: np.ndarray) -> np.ndarray:
        return v[self.idx] if self.T is None else self.Tt @ v

    def expand(self, q: np.ndarray) -> np.ndarray:
        if self.T is not None:
            return self.T @ q
        full = np.zeros(self.n)
        full[self.idx] = q
        return full


def negative_eigenvalues(model: Model, u: np.ndarray) -> int:
    """Number of negative eigenvalues of the tangent on the free DOFs at ``u`` (0: a stable state).

    Raises:
        GeometryError: the tangent is singular there (a mechanism or a critical point).
    """
    _, _, K = internal(model, u)
    fac = factorize(_sub(K, free_dofs(model)))
    if fac.singular:
        raise GeometryError("the tangent on the free DOFs is singular: a mechanism or a critical point")
    return fac.negative


def linear_solve(model: Model, f: np.ndarray) -> np.ndarray:
    """The linear response ``K(0) u = f`` on the free DOFs, by one sparse factorization.

    Args:
        model: the bar-and-hinge model (its fixed DOFs held at zero).
        f: (3N,) nodal loads, N (entries on fixed DOFs are carried by the supports).

    Returns:
        (3N,) displacements, mm, zero on the fixed DOFs.

    Raises:
        GeometryError: the free DOFs are not all restrained (the stress-free tangent is singular).
    """
    f = checked_vector(f, model.n_dofs, "f")
    free = free_dofs(model)
    _, _, K = internal(model, np.zeros(model.n_dofs))
    fac = factorize(_sub(K, free))
    if fac.singular:
        raise GeometryError(f"the stress-free tangent on {len(free)} free DOFs is singular: the model is a "
                            "mechanism (fix more DOFs, or add bars / hinges)")
    u = np.zeros(model.n_dofs)
    u[free] = fac.solve(f[free])
    return u


# --------------------------------------------------------------------------------------------- Newton

@dataclass(frozen=True)
class NewtonResult:
    """Where ``newton_solve`` ended, with the tangent there for the next step."""

    u: np.ndarray
    converged: bool
    residual_N: float
    iterations: int
    factor: Factor | None        # of the tangent on the unknowns at u (when converged)
    went_indefinite: bool        # an iterate's tangent had more negative pivots than allowed
    end_unstable: bool           # the converged state's tangent has more negative pivots than allowed
    f_int: np.ndarray
    K: sp.csr_array | None       # the full tangent at u


def extent_mm(model: Model) -> float:
    """The model's largest coordinate, mm (the scale of ``floor_N``'s rounding)."""
    return float(np.abs(model.x0).max(initial=0.0))


def floor_N(K: sp.csr_array, x_extent_mm: float) -> float:
    """The residual's rounding floor: a few ulps of the largest stiffness times the coordinates.

    An element force is k (L - L0) with L computed from coordinates of size |x|, so it carries an
    error near eps k |x|; a stiff model far from the origin cannot balance forces better than that,
    whatever the relative tolerance asks.
    """
    if not K.nnz:
        return 0.0
    counts = np.diff(K.indptr)
    # Each row's sum of |K| by one reduceat over the data (the same sums, in the same order, as
    # ``abs(K).sum(axis=1)``, without building |K|); reduceat cannot give an empty row its zero.
    row = (float(np.add.reduceat(np.abs(K.data), K.indptr[:-1]).max()) if counts.all()
           else float(np.abs(K).sum(axis=1).max()))
    return 64.0 * np.finfo(float).eps * row * x_extent_mm


def stalled(history: list[float]) -> bool:
    """Newton is going nowhere: the residual grew a thousandfold, or six iterations did not halve it.

    A step that fails is halved anyway; saying so early saves the iterations (near a limit point
    every halving fails until the step is small, and each failure used to run to the iteration cap).
    """
    if len(history) > 1 and history[-1] > 1e3 * history[0]:
        return True
    return len(history) > 6 and min(history[-6:]) > 0.5 * min(history[:-6])


def newton_solve(model: Model, space: Space, u_start: np.ndarray, g: np.ndarray, tol: float,
            max_iterations: int, allowed_negative: int = 0, factor: Factor | None = None,
            line_search: bool = True, extra=None, krylov: bool = False, assemble=None) -> NewtonResult:
    """Newton on ``f_int(u) = g`` in ``space`` from ``u_start`` (the other DOFs stay as given).

    ``factor`` (a factorized tangent near ``u_start``, e.g. the last converged state's) is used while
    it contracts the residual fast; the converged state's own tangent is always factorized, for its
    inertia and the next predictor. ``line_search=False`` takes every Newton step whole: the
    prestress relaxation (``prestress.deploy``) converges in a third of the iterations so, because
    its steps overshoot mostly along the stiff bars, which the next full step puts right, while a
    step cut short also cuts the soft motion that it is there to make. ``extra(u) -> (energy, force,
    tangent)`` adds terms that are not elements (``contact.stack_terms``, the folded stack's contact);
    ``assemble(u) -> (energy, force, tangent)`` replaces the elements' and ``extra``'s sum altogether
    (``contact``'s, which adds the floor into the elements' own sparsity).
    ``krylov=True`` takes each step as an inexact Newton step (``krylov_solve``: GMRES on the
    iterate's tangent, preconditioned by the factor on hand), factorizing afresh only where GMRES
    does not converge: the plate stroke's steps converge in a third of the assemblies so.
    """
    def total(v):
        if assemble is not None:
            return assemble(v)
        e, f, k = internal(model, v)
        if extra is None:
            return e, f, k
        e2, f2, k2 = extra(v)
        return e + e2, f + f2, (k if k2 is None else sp.csr_array(k + k2))

    u = u_start.copy()
    went_indefinite = False
    res_prev = np.inf
    use = factor
    extent = extent_mm(model)
    history = []
    _, f_int, K = total(u)
    r = space.reduce(f_int) - g
    res = float(np.linalg.norm(r))
    for it in range(max_iterations + 1):
        if not np.isfinite(res):
            break
        scale = max(float(np.linalg.norm(f_int)), float(np.linalg.norm(g)), 1e-12)
        if res <= tol * scale + floor_N(K, extent + float(np.abs(u).max(initial=0.0))):
            fac = space.factorize(K)
            unstable = fac.singular or fac.negative > allowed_negative
            return NewtonResult(u, True, res, it, fac, went_indefinite or unstable, unstable, f_int, K)
        history.append(res)
        if it == max_iterations or stalled(history):
            break
        q = None
        if krylov and use is not None and use.lu is not None:
            # The factor on hand (the last state's, or an earlier iterate's) preconditions GMRES on
            # this iterate's own tangent: a Newton step at the price of a few solves, not of a
            # factorization or of a dozen modified-Newton iterations.
            q = krylov_solve(space, K, use, -r)
        if q is None:
            if use is None or krylov or res > REUSE_CONTRACTION * res_prev:
                use = space.factorize(K)
                went_indefinite |= use.singular or use.negative > allowed_negative
                if use.lu is None:
                    break
            q = use.solve(-r)
        du = space.expand(q)
        if not np.all(np.isfinite(du)):
            break
        res_prev = res
        # Crisfield's line search on the potential: along du the potential's slope is r . du, negative
        # at the start on a stable state; a full step that ends with the slope turned well positive
        # overshot (a stiff-and-soft model, the boom's link bars turning with its creases, swung the
        # residual up 100x every other iteration), and one secant step to the slope's zero follows.
        u_try = u + du
        _, f_try, K_try = total(u_try)
        r_try = space.reduce(f_try) - g
        s0, s1 = float(r @ space.reduce(du)), float(r_try @ space.reduce(du))
        if line_search and s0 < 0.0 and abs(s1) > 0.5 * abs(s0):
            alpha = float(np.clip(s0 / (s0 - s1), 0.1, 1.0)) if s1 != s0 else 1.0
            if alpha < 1.0:
                u_try = u + alpha * du
                _, f_try, K_try = total(u_try)
                r_try = space.reduce(f_try) - g
        res_try = float(np.linalg.norm(r_try))
        u, f_int, K, r, res = u_try, f_try, K_try, r_try, res_try
    return NewtonResult(u, False, res, it, None, went_indefinite, False, None, None)


def krylov_solve(space: Space, K: sp.csr_array, factor: Factor, rhs: np.ndarray, rtol: float | None = None,
                 steps: int | None = None) -> np.ndarray | None:
    """``K q = rhs`` on ``space``'s unknowns by GMRES right-preconditioned with ``factor`` (of a nearby
    tangent); None when ``steps`` GMRES steps do not bring the residual under ``rtol |rhs|``
    (defaults ``KRYLOV_RTOL``, ``KRYLOV_STEPS``).

    The preconditioned operator ``K F^-1`` is the identity plus what the tangent changed since the
    factor was made, so a few steps solve it. Right preconditioning, so the residual GMRES minimizes
    is the true one, ``K q - rhs`` (not the preconditioned one scipy's ``gmres`` tests).
    """
    rtol = KRYLOV_RTOL if rtol is None else rtol
    steps = KRYLOV_STEPS if steps is None else steps
    target = rtol * float(np.linalg.norm(rhs))
    x0 = factor.solve(rhs)
    r0 = rhs - space.reduce(K @ space.expand(x0))
    beta = float(np.linalg.norm(r0))
    if not np.isfinite(beta):
        return None
    if beta <= target:
        return x0
    V = np.empty((steps + 1, len(rhs)))
    Z = np.empty((steps, len(rhs)))
    H = np.zeros((steps + 1, steps))
    cs, sn = np.zeros(steps), np.zeros(steps)
    gam = np.zeros(steps + 1)          # the rotated right-hand side: |gam[k+1]| is the residual
    gam[0] = beta
    V[0] = r0 / beta
    for k in range(steps):
        Z[k] = factor.solve(V[k])
        w = space.reduce(K @ space.expand(Z[k]))
        for i in range(k + 1):              # modified Gram-Schmidt
            H[i, k] = float(w @ V[i])
            w = w - H[i, k] * V[i]
        h_next = float(np.linalg.norm(w))
        for i in range(k):                  # the earlier Givens rotations on the new column
            H[i, k], H[i + 1, k] = cs[i] * H[i, k] + sn[i] * H[i + 1, k], -sn[i] * H[i, k] + cs[i] * H[i + 1, k]
        rho = float(np.hypot(H[k, k], h_next))
        if not np.isfinite(rho) or rho == 0.0:
            return None
        cs[k], sn[k] = H[k, k] / rho, h_next / rho
        H[k, k] = rho
        gam[k + 1], gam[k] = -sn[k] * gam[k], cs[k] * gam[k]
        if abs(gam[k + 1]) <= target or h_next <= 1e-14 * beta:
            y = np.linalg.solve(np.triu(H[:k + 1, :k + 1]), gam[:k + 1])
            q = x0 + y @ Z[:k + 1]
            return q if abs(gam[k + 1]) <= 2.0 * target else None
        V[k + 1] = w / h_next
    return None


def equilibrium(model: Model, f: np.ndarray, u0: np.ndarray | None = None, tol: float = 1e-10,
                max_iterations: int = 30) -> Equilibrium:
    """Newton's method with the consistent tangent for the equilibrium under the dead load ``f``.

    Args:
        model: the bar-and-hinge model.
        f: (3N,) nodal loads, N.
        u0: starting displacements (zero by default).
        tol: the residual norm over the larger of the internal and external force norms.
        max_iterations: Newton iterations allowed.
    """
    f = checked_vector(f, model.n_dofs, "f")
    u0 = np.zeros(model.n_dofs) if u0 is None else checked_vector(u0, model.n_dofs, "u0").copy()
    free = free_dofs(model)
    u0[model.fixed] = 0.0
    r = newton_solve(model, Space(model.n_dofs, free), u0, f[free], tol, max_iterations, allowed_negative=len(free))
    neg = r.factor.negative if r.factor is not None else -1
    return Equilibrium(r.u, r.converged, r.residual_N, r.iterations, neg)


# --------------------------------------------------------------------------------------------- helpers

def checked_vector(v, n: int, name: str) -> np.ndarray:
    """``v`` as a flat (n,) float array.

    Raises:
        ParamError: ``v`` (named ``name``) does not have one entry per DOF.
    """
    v = np.asarray(v, dtype=float).reshape(-1)
    if v.shape != (n,):
        raise ParamError(name, f"has {v.size} entries, the model has {n} DOFs", f"give a ({n},) vector")
    return v


def softest_mode(fac: Factor) -> tuple[float, np.ndarray | None]:
    """The tangent's eigenvalue of least magnitude and its unit mode, by inverse iteration on the factor."""
    if fac.lu is None:
        return 0.0, None
    x = np.random.default_rng(0).standard_normal(fac.lu.shape[0])
    x /= np.linalg.norm(x)
    for _ in range(30):
        y = fac.solve(x)
        x = y / np.linalg.norm(y)
    return float(x @ fac.solve(x)) ** -1 if np.any(x) else 0.0, x
