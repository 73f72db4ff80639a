"""The folded rhombus's two facets bear on each other: a one-sided stop on its diagonal (issue 24).

A rhombus folded flat (a 2 pop-out's odd one, every rhombus of a 000 module) lays its two facets on
each other: in the kinematic model, whose sheet has no thickness, their mid-planes coincide, node for
node. In the print each facet is ``t1 + t2 + t3`` thick, so the two lie face to face and bear on each
other; in the bar-and-hinge model nothing stops one passing through the other (the strip along the
diagonal folding on past flat, facet B turning through facet A about it). This module gives that
contact as ``elements.Model``'s stops (a one-sided rotational spring on a fold measured by two hinges):
on every segment of the folded diagonal's crease strip, the fold of its two edge hinges, each counted
in the sense it has turned to fold the rhombus, may not close further than the model is built.

Where the contact starts: the model's zero-thickness facets lie on each other as built, so their
printed faces (each ``(t1 + t2 + t3) / 2`` off the mid-plane) already touch there: the contact fold is
the built one, which leaves the model stress free as built (the same rule as the walls' stops where a
state is built folded past their contact). How hard: facet B turning ``dphi`` into facet A presses the
two facets' faces together over the half-facet triangle the segment carries (base ``l`` on the
diagonal, height ``h`` to the apex), the TPU of the two faces (``t3`` and ``t2``) in series compressed by
``r dphi`` at the distance ``r`` from the diagonal: a moment ``E / (t2 + t3) * l h^3 / 12`` per radian
(the triangle's second moment about its base). The nylon between, thirty times stiffer, is rigid.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..params import Params
from .elements import Model, dihedral, dihedral_derivatives
from .floor import triangle_heights

__all__ = ["COINCIDENT_MM", "FacetContact", "face_compliance", "facet_contact", "folded_pairs", "with_contact"]

def face_compliance(p: Params) -> float:
    """The compliance of two facets pressed face to face, mm^3/N (mm per MPa): from one's mid-plane to
    the other's the layers met are, in series, one facet's whole stack (half of each facet's, the two
    halves together ``t3`` TPU, ``t1`` of the body, ``t2`` TPU)."""
    return p.t3_mm / p.tpu.youngs_modulus_MPa + p.t1_mm / p.nylon.youngs_modulus_MPa + p.t2_mm / p.tpu.youngs_modulus_MPa


#: Two facets whose nodes all lie within this of each other's are folded onto each other, mm.
COINCIDENT_MM = 1e-6


@dataclass(frozen=True)
class FacetContact:
    """The folded rhombi's facet contact as ``elements.Model`` stop fields.

    Attributes:
        pairs: (P, 2) int the facets folded onto each other (facet indices of ``Boom.facets``).
        stops: (S, 2, 4) int each diagonal strip segment's two edge hinges (facet A's, facet B's).
        stop_sign: (S, 2) +-1, each hinge's turn counted in the sense it folds the rhombus.
        stop_angle: (S,) the contact fold: the built one, rad.
        stop_k: (S,) the contact's rotational stiffness, N*mm/rad.
    """

    pairs: np.ndarray
    stops: np.ndarray
    stop_sign: np.ndarray
    stop_angle: np.ndarray
    stop_k: np.ndarray


def folded_pairs(boom) -> np.ndarray:
    """(P, 2) the facets of ``boom`` folded onto each other: each rhombus's two facets (``4k + 3 + 2j``
    and the next... of module ``k``) whose panel nodes coincide (within ``COINCIDENT_MM``)."""
    x = boom.model.x0
    per = int(boom.panel_node.sum()) // len(boom.facets)
    out = []
    for k in range(len(boom.facets) // 12):
        for j in range(3):
            a, b = 12 * k + 3 + 2 * j, 12 * k + 4 + 2 * j
            xa, xb = x[a * per:(a + 1) * per], x[b * per:(b + 1) * per]
            d = np.linalg.norm(xa[:, None] - xb[None], axis=2).min(axis=1)
            if d.max() <= COINCIDENT_MM:
                out.append((a, b))
    return np.array(out, dtype=np.int64).reshape(-1, 2)


def facet_contact(boom, p: Params) -> FacetContact:
    """The contact of every rhombus of ``boom`` (a ``model.Boom`` of design ``p``) folded flat
    (``folded_pairs``): a stop on each segment of its diagonal's crease strip, and one at the collapsed
    vertex, on the angle between the two facets' apex planes about the diagonal (``_apex_stop``; the
    module docstring)."""
    m = boom.model
    per = int(boom.panel_node.sum()) // len(boom.facets)
    pairs = folded_pairs(boom)
    strip = np.asarray(boom.groups["strip"][1], dtype=np.int64)
    hinges = m.hinges[strip]
    theta = dihedral(m.x0, hinges)
    facet = np.where(boom.panel_node, np.arange(len(m.x0)) // per, -1)
    wing = np.where(boom.panel_node[hinges[:, 0]], hinges[:, 0], hinges[:, 3])   # a strip edge's panel node
    rows = []
    for a, b in pairs:
        on_a = np.flatnonzero(facet[wing] == a)
        on_b = np.flatnonzero(facet[wing] == b)
        for ia in on_a:
            strip_a = set(hinges[ia].tolist()) - {int(wing[ia])}
            for ib in on_b:
                if len(strip_a & set(hinges[ib].tolist())) == 2:          # the same segment across the strip
                    rows.append((ia, ib))
    stops, sign, built, k = [], [], [], []
    if rows:
        ia, ib = np.array(rows).T
        stops.append(np.stack([hinges[ia], hinges[ib]], axis=1))
        turn = np.stack([theta[ia], theta[ib]], axis=1) - np.pi
        sign.append(np.where(turn < 0.0, -1.0, 1.0))                       # the sense each edge folds in
        tri = hinges[ia][:, :3].copy()
        tri[:, 0] = wing[ia]
        h = triangle_heights(m.x0, tri)
        l = np.linalg.norm(m.x0[hinges[ia, 2]] - m.x0[hinges[ia, 1]], axis=1)
        k.append(l * h**3 / (12.0 * face_compliance(p)))
    for a, b in pairs:
        stop, h, l = _apex_stop(boom, a, b, per)
        stops.append(stop[None])
        sign.append(np.ones((1, 2)))
        k.append(np.array([l * h**3 / (12.0 * face_compliance(p))]))
    if not stops:
        empty = np.zeros((0,))
        return FacetContact(pairs, np.zeros((0, 2, 4), np.int64), np.zeros((0, 2)), empty, empty)
    stops, sign = np.concatenate(stops), np.concatenate(sign)
    if rows:
        # The apex stops' sense: B's apex passes into A the way the diagonal's folding on moves B's
        # wing on it (B turning about the diagonal as a whole): the side the strip's fold closes to.
        _, g, _ = dihedral_derivatives(m.x0, hinges[ib], hessian=False)
        close = sign[:len(rows), 1, None] * g[:, 9:12]                      # d theta_B / d wing B, oriented
        for q, (a, b) in enumerate(pairs):
            ap = stops[len(rows) + q]
            _, ga, _ = dihedral_derivatives(m.x0, ap, hessian=False)
            towards = ga[1, 9:12] @ close[np.flatnonzero(facet[wing[ib]] == b)[0]]
            sign[len(rows) + q] = np.sign(towards) or 1.0
    turn = dihedral(m.x0, stops.reshape(-1, 4)).reshape(-1, 2) - np.pi
    built = np.sum(sign * turn, axis=1)
    return FacetContact(pairs, stops, sign, built, np.concatenate(k))


def _apex_stop(boom, a: int, b: int, per: int):
    """The collapsed vertex's stop of the pair (a, b): the fold about facet A's base line (the diagonal)
    from A's apex to B's apex, measured as two hinges through a third node ``X`` well off A's plane
    (the module's panel node farthest from it): the two turns add to the angle between the two apex
    planes whatever ``X`` does, and neither comes near 0 or 2 pi, where a dihedral wraps, as one hinge
    from A's apex to B's (which coincide as built) would. Returns the (2, 4) hinges, A's height and
    base length."""
    x = boom.model.x0
    corners = boom.facets
    node = lambda f, c: f * per + int(np.argmin(np.linalg.norm(x[f * per:(f + 1) * per] - corners[f, c], axis=1)))  # noqa: E731
    apex_a, j, kk = node(a, 0), node(a, 1), node(a, 2)
    apex_b = node(b, 0)
    n = np.cross(x[j] - x[apex_a], x[kk] - x[apex_a])
    n /= np.linalg.norm(n)
    module = (a // 12) * 12
    others = np.arange(module * per, (module + 12) * per)
    others = others[(others // per != a) & (others // per != b)]
    far = int(others[np.argmax(np.abs((x[others] - x[apex_a]) @ n))])
    h = triangle_heights(x, np.array([[apex_a, j, kk]]))[0]
    return np.array([[apex_a, j, kk, far], [far, j, kk, apex_b]]), h, float(np.linalg.norm(x[kk] - x[j]))


def with_contact(model: Model, contact: FacetContact) -> Model:
    """``model`` with ``contact``'s stops added to its own (its walls', if any)."""
    if not len(contact.stops):
        return model
    return dataclasses.replace(
        model, stops=np.concatenate([model.stops, contact.stops]),
        stop_sign=np.concatenate([model.stop_sign, contact.stop_sign]),
        stop_angle=np.concatenate([model.stop_angle, contact.stop_angle]),
        stop_k=np.concatenate([model.stop_k, contact.stop_k]))
