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
from .table1 import base_triangle, check_states, state_transform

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


def _residual(m: np.ndarray, base, top, leg, w, state):
    r, jac = [], []
    for k in range(3):
        for p in (base[k], base[(k + 1) % 3], top[k], top[(k + 1) % 3]):
            d = m[k] - p
            n = np.linalg.norm(d)
            r.append(n - leg)
            row = np.zeros(9)
            row[3 * k:3 * k + 3] = d / n
            jac.append(row)
    for j in range(3):
        a, b = (j - 1) % 3, j
        row = np.zeros(9)
        if state[j] == "1":
            r.append(np.linalg.norm(base[j] - top[j]) - 2 * w)  # fixed by the top's placement
        else:
            d = m[a] - m[b]
            n = np.linalg.norm(d)
            r.append(n - 1.0)
            row[3 * a:3 * a + 3] = d / n
            row[3 * b:3 * b + 3] = -d / n
        jac.append(row)
    return np.array(r), np.array(jac)


@lru_cache(maxsize=512)
def _unit_nodes(beta_deg: float, state: str) -> np.ndarray:
    beta = math.radians(beta_deg)
    leg, w = 1 / (2 * math.cos(beta)), math.tan(beta) / 2
    base = base_triangle(1.0)
    tr = state_transform(beta_deg, state, 1.0)
    top = base @ tr[:3, :3].T + tr[:3, 3]
    ang = math.pi / 2 + math.pi / 3 + np.arange(3) * 2 * math.pi / 3  # between base vertices
    r0 = 1 / math.sqrt(3)
    best = (math.inf, None)
    for scale in (1.0, 0.5, 0.8, 0.3, 1.2):
        for zf in (0.5, 1.0, -0.5, 0.25, 1.5):
            m = np.column_stack([scale * r0 * np.cos(ang), scale * r0 * np.sin(ang), np.full(3, zf * tr[2, 3])])
            for _ in range(60):
                r, jac = _residual(m, base, top, leg, w, state)
                if np.abs(r).max() < 1e-14:
                    break
                m = m + np.linalg.lstsq(jac, -r, rcond=None)[0].reshape(3, 3)
            res = float(np.abs(_residual(m, base, top, leg, w, state)[0]).max())
            if res < best[0]:
                best = (res, m)
            if res < 1e-13:
                return np.vstack([base, m, top])
    raise GeometryError(f"state {state} at beta = {beta_deg} deg: no rigid module closes "
                        f"(best residual {best[0]:.2e})")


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
