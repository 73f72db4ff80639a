"""Every vertex of a module in each state: a rigid-facet solve.

A module (n = 3) has the base triangle B (its A', B', C'), the top triangle
T = transform(state) . B, and three mid vertices M_k, M_k between base
vertices k and k+1. Every mid vertex is a facet apex joined to two base and
two top vertices by legs of length L / (2 cos beta). Rhombus j (at base vertex
j, made of the facets B_j M_(j-1) M_j and T_j M_(j-1) M_j) folds along its
horizontal diagonal M_(j-1) M_j (length L) when in, and, popped out, along
its vertical diagonal B_j T_j (length 2 w). That is 15 lengths for the 9
coordinates of the mid vertices: with the top placed by Table 1 they are
over-determined, so a solve that closes (residual ~1e-15) is a check of the
kinematic model, not an assumption.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from ..errors import GeometryError
from .table1 import STATES, base_triangle, check_states, state_transform

#: Facets of a module as vertex indices into [B0 B1 B2 M0 M1 M2 T0 T1 T2].
_B, _M, _T = (0, 1, 2), (3, 4, 5), (6, 7, 8)


def facets(state: str) -> list[tuple[int, int, int]]:
    """The module's rigid triangles in this state, counter-clockwise seen from outside."""
    out = []
    for k in range(3):
        out.append((_B[k], _B[(k + 1) % 3], _M[k]))        # row 0, base on the base triangle
        out.append((_T[(k + 1) % 3], _T[k], _M[k]))        # row 1, base on the top triangle
    for j in range(3):
        a, b = _M[(j - 1) % 3], _M[j]
        if state[j] == "1":  # popped: hinged on B_j T_j
            out += [(_B[j], _T[j], a), (_T[j], _B[j], b)]
        else:
            out += [(_B[j], b, a), (_T[j], a, b)]
    return out


#: The mid vertex of each of the 12 legs (mid vertex k to base[k], base[k+1], top[k], top[k+1]).
_LEG_MID = np.repeat(np.arange(3), 4)


def _residuals(m: np.ndarray, ends: np.ndarray, popped: np.ndarray, fixed: np.ndarray, leg: float):
    """The 15 length residuals of each of S modules and their Jacobians.

    Args:
        m: (S, 3, 3) mid vertices.
        ends: (S, 12, 3) each leg's far end (a base or top vertex).
        popped: (S, 3) rhombus j popped (its length is the top's, fixed).
        fixed: (S, 3) a popped rhombus's residual, |B_j T_j| - 2 w.
    """
    d = m[:, _LEG_MID] - ends
    n = np.sqrt(np.einsum("sij,sij->si", d, d))
    jac = np.zeros((len(m), 15, 3, 3))
    jac[:, np.arange(12), _LEG_MID] = d / n[..., None]
    a, b = (np.arange(3) - 1) % 3, np.arange(3)
    e = m[:, a] - m[:, b]  # the horizontal diagonal M_(j-1) M_j of each rhombus
    en = np.sqrt(np.einsum("sij,sij->si", e, e))
    unit = np.where(popped[..., None], 0.0, e / en[..., None])
    jac[:, 12 + b, a] = unit
    jac[:, 12 + b, b] = -unit
    r = np.concatenate([n - leg, np.where(popped, fixed, en - 1.0)], axis=1)
    return r, jac.reshape(len(m), 15, 9)


def _solve(beta_deg: float, states: tuple[str, ...]) -> dict[str, np.ndarray | Exception]:
    """Every vertex of a unit module in each of ``states``, solved together: a
    Gauss-Newton iteration on the 15 lengths from a few starting guesses, each
    state stopping where its residual does (~1e-15; where two facets of a state
    lie flat the root is double, the iteration converges linearly and the
    vertices are good to ~1e-8). A state whose module does not close (or that
    does not exist at this beta) maps to the error it raises."""
    beta = math.radians(beta_deg)
    leg, w = 1 / (2 * math.cos(beta)), math.tan(beta) / 2
    base = base_triangle(1.0)
    out: dict = {}
    tops = {}
    for s in states:
        try:
            tr = state_transform(beta_deg, s, 1.0)
        except ValueError as exc:
            out[s] = exc
            continue
        tops[s] = (base @ tr[:3, :3].T + tr[:3, 3], tr[2, 3])
    todo = list(tops)
    ends = np.array([[p for k in range(3) for p in (base[k], base[(k + 1) % 3], tops[s][0][k], tops[s][0][(k + 1) % 3])]
                     for s in todo]).reshape(len(todo), 12, 3)
    popped = np.array([[c == "1" for c in s] for s in todo], bool).reshape(len(todo), 3)
    fixed = np.array([[np.linalg.norm(base[j] - tops[s][0][j]) - 2 * w for j in range(3)] for s in todo]).reshape(-1, 3)
    height = np.array([tops[s][1] for s in todo])
    ang = math.pi / 2 + math.pi / 3 + np.arange(3) * 2 * math.pi / 3  # between base vertices
    r0 = 1 / math.sqrt(3)
    best = np.full(len(todo), math.inf)
    left = np.arange(len(todo))
    for scale in (1.0, 0.5, 0.8, 0.3, 1.2):
        for zf in (0.5, 1.0, -0.5, 0.25, 1.5):
            if not len(left):
                break
            m = np.zeros((len(left), 3, 3))
            m[:, :, 0], m[:, :, 1] = scale * r0 * np.cos(ang), scale * r0 * np.sin(ang)
            m[:, :, 2] = zf * height[left, None]
            going = np.ones(len(left), bool)
            for _ in range(60):
                r, jac = _residuals(m, ends[left], popped[left], fixed[left], leg)
                going &= np.abs(r).max(axis=1) >= 1e-14
                if not going.any():
                    break
                step = np.linalg.pinv(jac[going], rcond=_RCOND) @ -r[going, :, None]
                m[going] += step.reshape(-1, 3, 3)
            res = np.abs(_residuals(m, ends[left], popped[left], fixed[left], leg)[0]).max(axis=1)
            for i, k in enumerate(left):
                if res[i] < best[k]:
                    best[k] = res[i]
                if res[i] < 1e-13:
                    out[todo[k]] = np.vstack([base, m[i], tops[todo[k]][0]])
            left = left[res >= 1e-13]
    for k in left:
        out[todo[k]] = GeometryError(f"state {todo[k]} at beta = {beta_deg} deg: no rigid module closes "
                                     f"(best residual {best[k]:.2e})")
    return out


#: Singular values below this share of the largest are dropped from a step
#: (as numpy's lstsq does by default: machine epsilon times the 15 rows).
_RCOND = 15 * np.finfo(float).eps


@lru_cache(maxsize=512)
def _module_states(beta_deg: float) -> dict[str, np.ndarray | Exception]:
    """All eight states of a module at this beta, solved together (a sweep and a
    build's fold model ask for all of them)."""
    return _solve(beta_deg, STATES)


def _unit_nodes(beta_deg: float, state: str) -> np.ndarray:
    nodes = _module_states(beta_deg)[state]
    if isinstance(nodes, Exception):
        raise type(nodes)(*nodes.args)  # a new one each time: a cached one's traceback would grow
    return nodes


def module_nodes(beta_deg: float, state: str, length: float = 1.0) -> np.ndarray:
    """(9, 3) vertices B0 B1 B2, M0 M1 M2, T0 T1 T2 of one module in its base frame."""
    (state,) = check_states([state])
    return _unit_nodes(float(beta_deg), state) * length


def boom(beta_deg: float, states, length: float = 1.0):
    """Every vertex of a boom: (modules, 9, 3) in the boom's base frame, and the frames."""
    from .table1 import chain

    states = check_states(states)
    frames = chain(beta_deg, states, length)
    nodes = np.array([module_nodes(beta_deg, s, length) @ f[:3, :3].T + f[:3, 3] for s, f in zip(states, frames)])
    return nodes, frames
