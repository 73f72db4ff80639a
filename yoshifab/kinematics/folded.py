"""The folded (0 pop-out) state: paper equations (2) and (3)."""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class FoldedState:
    """Dihedral angle between a rhombus' facets and the module's folded height.

    Attributes:
        theta_rad: from ``tan(beta) cos(theta) = tan(pi / 2n)``.
        height_over_L: ``h / L = tan(beta) sin(theta)``.
    """

    theta_rad: float
    height_over_L: float


def folded_state(n: int, beta_deg: float) -> FoldedState:
    """The 0 pop-out state of a generalized Yoshimura (closed form).

    Raises:
        ValueError: ``beta <= pi/(2n)`` (no Yoshimura exists there; at the
            bound itself the pattern is the flat-foldable traditional one, and
            ``theta = 0`` is returned).
    """
    beta = math.radians(beta_deg)
    c = math.tan(math.pi / (2 * n)) / math.tan(beta)
    if c > 1 + 1e-12:
        raise ValueError(f"beta_deg = {beta_deg} is below pi/(2n) = {90 / n} deg")
    theta = math.acos(min(1.0, c))
    return FoldedState(theta, math.tan(beta) * math.sin(theta))
