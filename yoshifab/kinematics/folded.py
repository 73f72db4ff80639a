"""The folded (0 pop-out) state: paper equations (2) and (3)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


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


def folded_positions(n: int, beta_deg: float, length_mm: float, x: np.ndarray, line: np.ndarray) -> np.ndarray:
    """Where points of the ideal crease pattern lie in the folded (0 pop-out) boom.

    The pattern's horizontal lines are ``y = line * w``; a point at ``x`` on
    line ``k`` goes to the regular n-gon ring of circumradius
    ``R = L / (2 sin(pi/n))`` at height ``k h / 2``, at angle ``2 pi x / (n L)``.
    Consecutive rings are turned by pi/n against each other, so every facet
    keeps its edge lengths: ``(L / 2 cos beta)^2 = (L / 2 cos(pi/2n))^2 + (h/2)^2``
    is equation (3). Points between the ring's vertices (the seam's split
    facets) lie on the chord, not on the circle.

    Returns:
        (N, 3) positions in millimetres; the boom axis is z.
    """
    state = folded_state(n, beta_deg)
    L = length_mm
    h = state.height_over_L * L
    R = L / (2 * math.sin(math.pi / n))
    x = np.asarray(x, float)
    line = np.asarray(line)
    # Ring vertices of line k sit at x = (j + 1/2) L (k even) or j L (k odd).
    half = np.where(line % 2 == 0, 0.5, 0.0)
    j = np.floor(x / L - half)
    t = x / L - half - j  # 0 at a ring vertex, else the fraction along the chord
    angle = lambda jj: 2 * math.pi * (jj + half) / n  # noqa: E731  (counter-clockwise: the front faces out)
    a0, a1 = angle(j), angle(j + 1)
    p0 = np.stack([R * np.cos(a0), R * np.sin(a0)], -1)
    p1 = np.stack([R * np.cos(a1), R * np.sin(a1)], -1)
    xy = p0 + t[:, None] * (p1 - p0)
    return np.column_stack([xy, line * h / 2])
