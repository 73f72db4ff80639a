"""A folded rhombus's two facets bear on each other: one-sided stops on its fold (issue 24).

A rhombus folded beside a popped one (a 2 pop-out's odd one, a 1 pop-out's two) is folded flat: in the
kinematic model, whose sheet has no thickness, its two facets' mid-planes coincide, node for node
(``folded_pairs``; a 000 module's rhombi are not folded that far, a 111's are popped). In the print each facet is ``t1 + t2 + t3`` thick and the two lie face to face, bearing on
each other; in the bar-and-hinge model nothing stops one passing through the other. This module gives
that contact as ``elements.Model``'s stops (a one-sided rotational spring ``k/2 max(0, phi - phi_c)^2``
on a fold measured by two hinges), so every solver carries it through ``elements.internal``:

* on every segment of the folded diagonal's crease strip, the fold of its two edge hinges, each counted
  in the sense it has turned to fold the rhombus: facet B turning on through facet A about the diagonal;
* at the collapsed vertex (the two apexes, coincident as built), the angle between the two facets' apex
  planes about the diagonal (``_apex_stop``): with the diagonal's stops alone the apexes still pass each
  other, the facets folding about their altitudes while the strip's fold is held.

Where the contact starts: the model's facets are their mid-planes, so lying on each other as built is
where the printed faces (each half the stack off its mid-plane) touch: the contact fold is the built
one, which also leaves the model stress free as built (the walls' stops' rule where a state is built
folded past their contact). How hard: a turn ``dphi`` past it presses the faces together by ``r dphi``
at the distance ``r`` from the diagonal, through the layers between the two mid-planes
(``face_compliance``: the faces that meet are the outer ones, so twice the layers from a facet's neutral
plane out to its cover), over the facet (base ``L`` on the diagonal, height ``h``): ``L h^3 / (12 c)``
per radian, its second moment about its base (the full-face bound: the contact is taken to meet the
whole face at once). B turned rigidly about the diagonal presses the diagonal's stops and the apex stop
together, so each family carries half of it: a segment ``l h^3 / (24 c)``, the apex ``L h^3 / (24 c)``.

The onset (opt-in, ``onset_mm``; zero, the default, is the sharp stop): the printed faces are not the
planes the model's are, so they meet over a gap, not at one fold; a stop given ``onset_mm`` takes its
moment up from zero over a band of folds ``onset_mm / h`` wide (``elements``' onset band, centred on
the contact fold: the faces' far edge, ``h`` from the diagonal, closing ``onset_mm``), and beyond it
bears exactly as the sharp one. A layer height (``p.layer_mm``, 0.1 mm) is the print's scale for it.
A sharp stop as stiff as the layer stack's is one the arc length cannot pass (docs/mechanics.md, "The
2 pop-out's open flap"); the band gives its tangent a ramp to climb instead of a jump.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..errors import ParamError
from ..params import Params
from .elements import Model, dihedral, dihedral_derivatives, stop_folds
from .floor import triangle_heights
from .stack import layer_stack

__all__ = ["BEARING_RAD", "COINCIDENT_MM", "FacetContact", "bearing", "face_compliance", "facet_contact", "folded_pairs",
           "gaps", "with_contact"]


def face_compliance(p: Params) -> float:
    """The compliance of two facets pressed face to face, mm^3/N (mm per MPa).

    A rhombus folds in on its diagonal (a valley seen from outside, as every Yoshimura rhombus does), so
    its two outer faces meet; the model's sheet has the nylon outside, the cover outermost. From one
    facet's mid-plane (the model's facet is its neutral plane, ``stack.layer_stack``) to the other's,
    the layers met are, in series, twice the stack above the neutral plane: the cover ``t2`` and the
    body above it.
    """
    zn = layer_stack(p).neutral_mm
    layers = [(0.0, p.t3_mm, p.tpu), (p.t3_mm, p.t3_mm + p.t1_mm, p.nylon),
              (p.t3_mm + p.t1_mm, p.t3_mm + p.t1_mm + p.t2_mm, p.tpu)]
    return 2.0 * sum(max(0.0, z1 - max(z0, zn)) / m.youngs_modulus_MPa for z0, z1, m in layers)


#: Two facets whose nodes all lie within this of each other's are folded onto each other, mm.
COINCIDENT_MM = 1e-6

#: How far past its contact ``bearing`` puts a stop, rad: enough for its one-sided tangent to be the
#: bearing one (``elements``: zero at the contact exactly), too little for its moment to matter
#: (1e-9 rad on the layer stack's 1e5 N mm/rad is 1e-4 N mm).
BEARING_RAD = 1e-9


@dataclass(frozen=True)
class FacetContact:
    """The folded rhombi's facet contact as ``elements.Model`` stop fields.

    Attributes:
        pairs: (P, 2) int the facets folded onto each other (facet indices of ``Boom.facets``).
        stops: (S, 2, 4) int the two hinges of each stop: a diagonal strip segment's two edges (facet A's,
            facet B's), then one apex stop per pair (``_apex_stop``).
        stop_sign: (S, 2) +-1, each hinge's turn counted in the sense the fold closes.
        stop_angle: (S,) the contact fold: the built one, rad.
        stop_k: (S,) the contact's rotational stiffness, N*mm/rad.
        stop_band: (S,) the onset band, rad (``onset_mm / h``; zeros: sharp).
    """

    pairs: np.ndarray
    stops: np.ndarray
    stop_sign: np.ndarray
    stop_angle: np.ndarray
    stop_k: np.ndarray
    stop_band: np.ndarray = None

    def __post_init__(self):
        if self.stop_band is None:
            object.__setattr__(self, "stop_band", np.zeros(len(self.stop_k)))


def folded_pairs(boom) -> np.ndarray:
    """(P, 2) the facets of ``boom`` folded onto each other: the two facets of a rhombus (``12 k + 3 + 2 j``
    and ``12 k + 4 + 2 j``, rhombus ``j`` of module ``k``) whose panel nodes coincide (within
    ``COINCIDENT_MM``)."""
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


def facet_contact(boom, p: Params, onset_mm: float = 0.0) -> FacetContact:
    """The contact of every rhombus of ``boom`` (a ``model.Boom`` of design ``p``) folded flat
    (``folded_pairs``): a stop on each segment of its diagonal's crease strip, and one at the collapsed
    vertex, on the angle between the two facets' apex planes about the diagonal (``_apex_stop``; the
    module docstring). ``onset_mm``: the faces' gap over which each stop's moment rises from zero
    (its band ``onset_mm / h``, ``h`` the facet's height in its stiffness; zero: sharp).

    Raises:
        ParamError: a negative or non-finite ``onset_mm``.
    """
    if not (np.isfinite(onset_mm) and onset_mm >= 0.0):
        raise ParamError("facet_onset_mm", f"{onset_mm!r} must be >= 0", "give 0 (sharp) or a layer height, 0.1")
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
    stops, sign, built, k, band = [], [], [], [], []
    if rows:
        ia, ib = np.array(rows).T
        stops.append(np.stack([hinges[ia], hinges[ib]], axis=1))
        turn = np.stack([theta[ia], theta[ib]], axis=1) - np.pi
        sign.append(np.where(turn < 0.0, -1.0, 1.0))                       # the sense each edge folds in
        tri = hinges[ia][:, :3].copy()
        tri[:, 0] = wing[ia]
        h = triangle_heights(m.x0, tri)
        l = np.linalg.norm(m.x0[hinges[ia, 2]] - m.x0[hinges[ia, 1]], axis=1)
        k.append(l * h**3 / (24.0 * face_compliance(p)))          # half the face (module docstring)
        band.append(onset_mm / h)
    for a, b in pairs:
        stop, h, l = _apex_stop(boom, a, b, per)
        stops.append(stop[None])
        sign.append(np.ones((1, 2)))
        k.append(np.array([l * h**3 / (24.0 * face_compliance(p))]))
        band.append(np.array([onset_mm / h]))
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
    return FacetContact(pairs, stops, sign, built, np.concatenate(k), np.concatenate(band))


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
        stop_k=np.concatenate([model.stop_k, contact.stop_k]),
        stop_band=np.concatenate([model.stop_band, contact.stop_band]))


def gaps(model: Model, u: np.ndarray, first: int) -> np.ndarray:
    """(S,) how far each of ``model``'s stops from ``first`` on (a folded rhombus's, ``with_contact``
    appends them after the walls') is open at displacement ``u``, rad: its contact fold less its fold,
    positive while the facets stand apart."""
    x = model.x0 + np.asarray(u, float).reshape(-1, 3)
    return model.stop_angle[first:] - stop_folds(model, x)[first:]


def closing(model: Model, u: np.ndarray, du: np.ndarray, first: int) -> np.ndarray:
    """(S,) the rate each stop from ``first`` on closes at ``u`` along the displacement ``du``, rad per
    unit of ``du`` (the fold's first derivative; positive: towards contact)."""
    x = model.x0 + np.asarray(u, float).reshape(-1, 3)
    stops = model.stops[first:]
    _, g, _ = dihedral_derivatives(x, stops.reshape(-1, 4), hessian=False)
    d = np.asarray(du, float).reshape(-1, 3)[stops.reshape(-1, 4)].reshape(-1, 12)
    return np.sum((model.stop_sign[first:].reshape(-1) * np.einsum("ij,ij->i", g, d)).reshape(-1, 2), axis=1)


def bearing(model: Model, u: np.ndarray, first: int, which: np.ndarray | None = None) -> Model:
    """``model`` with its stops from ``first`` on (those ``which`` marks, default all) bearing at
    displacement ``u``: each one's contact moved to its fold there, ``BEARING_RAD`` short of it, so that
    its tangent at ``u`` is the pressed face's and its moment nothing. The reading of a folded rhombus
    whose two facets lie on each other at ``u``, where the model's has sprung open (docs/mechanics.md,
    "The 2 pop-out's open flap"); the contact stays one-sided (it bears only as the fold closes). A
    moved stop is read sharp (its onset band, if any, dropped: the faces already lie on each other)."""
    angle, band = model.stop_angle.copy(), model.stop_band.copy()
    x = model.x0 + np.asarray(u, float).reshape(-1, 3)
    moved = stop_folds(model, x)[first:] - BEARING_RAD
    which = np.ones(len(moved), bool) if which is None else np.asarray(which, bool)
    angle[first:] = np.where(which, moved, angle[first:])
    band[first:] = np.where(which, 0.0, band[first:])
    return dataclasses.replace(model, stop_angle=angle, stop_band=band)
