"""Table 1 for any admissible beta, the module transform and the chain (section 3.1).

States are three bits, one per rhombus of a module: the rhombus at the base
triangle's vertex A' (on the +y axis), at B', at C' (counter-clockwise).
1 is popped out. The module frame has the base triangle centred on the
origin in the z = 0 plane, A' on the +y axis and B'C' parallel to x.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .folded import folded_state
from .popout import one_popout, two_popout

STATES = tuple(f"{i:03b}" for i in range(8))

# Phase: the rotation about z that makes a state symmetric about the y-z plane
# (appendix A). The symmetric 1 pop-out pops A'; the symmetric 2 pop-out keeps A'.
_PHASE = {"000": 0.0, "111": 0.0, "100": 0.0, "011": 0.0,
          "010": 2 * math.pi / 3, "101": 2 * math.pi / 3, "001": -2 * math.pi / 3, "110": -2 * math.pi / 3}


@dataclass(frozen=True)
class StateParams:
    """One row of Table 1: phase and tilt (radians), slant height (units of L)."""

    psi: float
    gamma: float
    d_over_L: float


def check_states(states) -> tuple[str, ...]:
    """Validate a state sequence; raise ValueError naming the bad entry."""
    out = []
    for k, s in enumerate(states):
        s = str(s).strip()
        if len(s) != 3 or set(s) - {"0", "1"}:
            raise ValueError(f"state {k + 1} = {s!r}: a state is three bits, one per rhombus (A', B', C'), "
                             "e.g. 111 or 100")
        out.append(s)
    if not out:
        raise ValueError("no states: give one state per module, e.g. 111,100,011")
    return tuple(out)


@lru_cache(maxsize=256)
def table1(beta_deg: float, n: int = 3) -> dict[str, StateParams]:
    """psi, gamma, d for all eight states at this beta (the paper's Table 1)."""
    if n != 3:
        raise ValueError(f"n = {n}: the pop-out model (paper section 2.1) is for n = 3")
    fold = folded_state(n, beta_deg)
    one, two = one_popout(beta_deg), two_popout(beta_deg)
    t = math.tan(math.radians(beta_deg))
    rows = {}
    for s in STATES:
        pops = s.count("1")
        if pops == 0:
            g, d = 0.0, fold.height_over_L
        elif pops == 3:
            g, d = 0.0, t  # all facets upright: height 2w
        elif pops == 1:
            g, d = one["gamma"], one["d_over_L"]  # tilted away from the popped rhombus
        else:
            g, d = -two["gamma"], two["d_over_L"]  # tilted the other way (appendix A)
        rows[s] = StateParams(_PHASE[s], g, d)
    return rows


def _rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def _rx(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def module_transform(psi: float, gamma: float, d: float) -> np.ndarray:
    """Rot_z(psi) Rot_x(gamma/2) Tr_z(d) Rot_x(gamma/2) Rot_z(-psi): base frame -> top frame."""
    tz = np.eye(4)
    tz[2, 3] = d
    return _rz(psi) @ _rx(gamma / 2) @ tz @ _rx(gamma / 2) @ _rz(-psi)


def state_transform(beta_deg: float, state: str, length: float = 1.0) -> np.ndarray:
    """The module transform of one state, lengths in the unit of ``length``."""
    r = table1(beta_deg)[state]
    return module_transform(r.psi, r.gamma, r.d_over_L * length)


def chain(beta_deg: float, states, length: float = 1.0) -> np.ndarray:
    """(m + 1, 4, 4) frames of a boom's interfaces: the base, then each module's top (T2)."""
    frames = [np.eye(4)]
    for s in check_states(states):
        frames.append(frames[-1] @ state_transform(beta_deg, s, length))
    return np.array(frames)


def base_triangle(length: float = 1.0) -> np.ndarray:
    """A', B', C' of the base interface triangle, counter-clockwise, A' on +y."""
    r = length / math.sqrt(3)
    a = math.pi / 2 + np.arange(3) * 2 * math.pi / 3
    return np.column_stack([r * np.cos(a), r * np.sin(a), np.zeros(3)])


def stack_length(beta_deg: float, states) -> float:
    """Arc length of a stack, units of L: the sum of the slant heights."""
    rows = table1(beta_deg)
    return float(sum(rows[s].d_over_L for s in check_states(states)))


def curvature(beta_deg: float, states) -> float:
    """kappa = sum(gamma) / sum(d) of modules bending in one plane (section 3.2), per L."""
    rows = table1(beta_deg)
    states = check_states(states)
    return float(sum(rows[s].gamma for s in states) / sum(rows[s].d_over_L for s in states))
