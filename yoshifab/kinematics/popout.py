"""The 1 and 2 pop-out modules (paper section 2.1, n = 3), for any admissible beta.

1 pop-out (one valley crease pushed out): unknowns theta, eta, alpha from

* (4)  sin(eta) = sin(alpha) / 2
* (7)  2 tan^2(beta)(1 - sin theta) + (2 cos eta + cos alpha)^2
       - 2 tan(beta) cos(theta) (2 cos eta + cos alpha) = 3
* (9)  tan(beta) cos(theta) = (1 - sin eta) / cos eta,  i.e.  eta = pi/2 - 2 atan(tan(beta) cos theta)

(9) gives eta and (4) alpha for each theta, leaving one equation in theta on
the bracket where eta lies in [0, pi/6] (alpha real). The tilt is (10) in its
first, unsimplified form, tan(gamma/2) = (w - w sin theta) / (L cos eta +
L/2 cos alpha - w cos theta), and the slant height d = 2 (w + 2 w sin theta) / 3.

2 pop-out: (12) tan^2(beta)(1 - sin theta) + tan(beta) cos(theta) = 1, tilt
(13) tan(gamma/2) = (w - w sin theta) / (L/2 + w cos theta), and
d = 2 (w sin theta + 2 w) / 3.

The simplified right-hand sides printed beside (10) and (13) in the paper put
tan(beta) in the wrong place: at the Golden Ratio they give 138.2 and 63.4
degrees instead of the 41.81 the paper reports. The first forms give 41.81,
and a rigid module (every facet keeps its edges; ``module.py``) built on
these tilts and heights closes exactly for every beta tested; that is the
check of record (tests/test_kinematics.py).
"""

from __future__ import annotations

import math

import numpy as np

from ..params import GOLDEN_BETA_DEG
from .solve import Solution, bisect

PHI = (1 + math.sqrt(5)) / 2


def _check_beta(beta_deg: float) -> float:
    if not 0 < beta_deg < 90:
        raise ValueError(f"beta_deg = {beta_deg}: must be in (0, 90)")
    return math.radians(beta_deg)


def _eq7(theta: float, t: float) -> tuple[float, float, float]:
    """Residual of (7) at theta, with eta from (9) and alpha from (4)."""
    eta = math.pi / 2 - 2 * math.atan(t * math.cos(theta))
    alpha = math.asin(min(1.0, max(-1.0, 2 * math.sin(eta))))
    k = 2 * math.cos(eta) + math.cos(alpha)
    return 2 * t * t * (1 - math.sin(theta)) + k * k - 2 * t * math.cos(theta) * k - 3, eta, alpha


#: How far below the bound a beta may sit and still count as on it (float
#: rounding of atan(1/phi)); the residual at theta = 0 is then ~1e-15.
_ON_BOUND = 1e-12


def one_popout(beta_deg: float, tol: float = 1e-14) -> Solution:
    """theta, eta, alpha, gamma (radians) and d (units of L) of a 1 pop-out module.

    Raises:
        ValueError: no 1 pop-out state exists (beta below the Golden Ratio bound).
    """
    beta = _check_beta(beta_deg)
    t = math.tan(beta)
    lo = math.acos(min(1.0, 1 / t)) if t > 1 else 0.0  # eta >= 0
    hi = math.acos(min(1.0, 1 / (math.sqrt(3) * t)))  # eta <= pi/6: alpha real
    f_lo = _eq7(lo, t)[0]
    if f_lo < -_ON_BOUND or hi <= lo:
        raise ValueError(f"no 1 pop-out state at beta = {beta_deg} deg: it exists only for beta >= "
                         f"{GOLDEN_BETA_DEG:.4f} deg (the Golden Ratio bound)")
    if f_lo <= _ON_BOUND:
        theta, iters, ok = lo, 0, True
    else:
        theta, iters, ok = bisect(lambda x: _eq7(x, t)[0], lo, hi, tol)
    res, eta, alpha = _eq7(theta, t)
    gamma = 2 * math.atan(t * (1 - math.sin(theta)) / (2 * math.cos(eta) + math.cos(alpha) - t * math.cos(theta)))
    d = t * (1 + 2 * math.sin(theta)) / 3
    return Solution({"theta": theta, "eta": eta, "alpha": alpha, "gamma": gamma, "d_over_L": d},
                    ok, abs(res), iters, "" if ok else "bracket not reduced to the tolerance")


def _eq7_array(theta, t):
    eta = math.pi / 2 - 2 * np.arctan(t * np.cos(theta))
    alpha = np.arcsin(np.clip(2 * np.sin(eta), -1.0, 1.0))
    k = 2 * np.cos(eta) + np.cos(alpha)
    return 2 * t * t * (1 - np.sin(theta)) + k * k - 2 * t * np.cos(theta) * k - 3, eta, alpha


def one_popout_gamma(beta_deg, tol: float = 1e-14) -> np.ndarray:
    """The 1 pop-out tilt gamma (radians) of :func:`one_popout` over an array of
    betas at or above the Golden Ratio bound: the same bracket and bisection,
    vectorized (a sweep's tilt column)."""
    from .solve import bisect_array

    t = np.tan(np.radians(np.asarray(beta_deg, float)))
    lo = np.where(t > 1, np.arccos(np.minimum(1.0, 1 / t)), 0.0)
    hi = np.arccos(np.minimum(1.0, 1 / (np.sqrt(3) * t)))
    f_lo = _eq7_array(lo, t)[0]
    if np.any(f_lo < -_ON_BOUND) or np.any(hi <= lo):
        raise ValueError(f"no 1 pop-out state below beta = {GOLDEN_BETA_DEG:.4f} deg (the Golden Ratio bound)")
    on = f_lo <= _ON_BOUND
    theta = lo.copy()
    if not on.all():
        theta[~on] = bisect_array(lambda x: _eq7_array(x, t[~on])[0], lo[~on], hi[~on], tol)[0]
    _, eta, alpha = _eq7_array(theta, t)
    return 2 * np.arctan(t * (1 - np.sin(theta)) / (2 * np.cos(eta) + np.cos(alpha) - t * np.cos(theta)))


def two_popout(beta_deg: float, tol: float = 1e-14) -> Solution:
    """theta, gamma (radians) and d (units of L) of a 2 pop-out module.

    Raises:
        ValueError: no 2 pop-out state exists (beta below the Golden Ratio bound).
    """
    beta = _check_beta(beta_deg)
    t = math.tan(beta)

    def eq12(theta):
        return t * t * (1 - math.sin(theta)) + t * math.cos(theta) - 1

    f_lo = eq12(0.0)
    if f_lo < -_ON_BOUND:
        raise ValueError(f"no 2 pop-out state at beta = {beta_deg} deg: it exists only for beta >= "
                         f"{GOLDEN_BETA_DEG:.4f} deg (the Golden Ratio bound)")
    if f_lo <= _ON_BOUND:
        theta, iters, ok = 0.0, 0, True
    else:
        theta, iters, ok = bisect(eq12, 0.0, math.pi / 2, tol)
    gamma = 2 * math.atan(t * (1 - math.sin(theta)) / (1 + t * math.cos(theta)))
    d = t * (2 + math.sin(theta)) / 3
    return Solution({"theta": theta, "gamma": gamma, "d_over_L": d}, ok, abs(eq12(theta)), iters,
                    "" if ok else "bracket not reduced to the tolerance")


def golden_closed_forms() -> dict[str, float]:
    """The paper's closed forms at tan(beta) = 1/phi (radians; d in units of L)."""
    return {
        "beta": math.atan(1 / PHI), "theta": 0.0, "eta": math.pi / 2 - 2 * math.atan(1 / PHI),
        "alpha": math.atan(2.0), "gamma": 2 * math.asin(1 / (math.sqrt(3) * PHI)),
        "d000": math.sqrt(1 - PHI**2 / 3) / PHI, "d1": 1 / (3 * PHI), "d2": 2 / (3 * PHI), "d111": 1 / PHI,
    }


def lower_bound_roots() -> np.ndarray:
    """Real roots of the paper's (11) in tan(beta) within [2 - sqrt 3, 1].

    (11): (t - 1/phi)(t - phi)(5t^4 + 4 sqrt5 t^3 - 2t^2 - 4 sqrt5 t - 7) = 0,
    the theta = 0 limit of (7) with eta = pi/2 - 2 beta. The interval is
    beta in [pi/12, pi/4], where eta = pi/2 - 2 beta keeps alpha real.
    """
    s5 = math.sqrt(5)
    poly = np.polymul(np.polymul([1, -1 / PHI], [1, -PHI]), [5, 4 * s5, -2, -4 * s5, -7])
    roots = np.roots(poly)
    real = roots[np.abs(roots.imag) < 1e-9].real
    return np.sort(real[(real >= 2 - math.sqrt(3) - 1e-12) & (real <= 1 + 1e-12)])
