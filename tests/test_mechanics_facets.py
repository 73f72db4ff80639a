"""The folded rhombus's facets bearing on each other (yoshifab/mechanics/facets.py): which facets, the
stop's energy, force and tangent against a closed form and central differences, its stiffness from
the layer stack, and that the unloaded rig does not feel it."""

from __future__ import annotations

import dataclasses
from functools import lru_cache

import numpy as np
import pytest

from yoshifab.mechanics.elements import Model, dihedral, internal, stop_folds
from yoshifab.mechanics.facets import FacetContact, face_compliance, facet_contact, folded_pairs, with_contact
from yoshifab.mechanics.model import build
from yoshifab.params import default_params


@lru_cache(maxsize=None)
def sample(centre: str):
    p = dataclasses.replace(default_params(), modules=5)
    return p, build(p, ("111", "111", centre, "111", "111"), 1)


def test_only_a_rhombus_folded_beside_a_popped_one_is_folded_onto_itself():
    """The 2 pop-out's odd rhombus (rhombus 2 of 110, the centre module's facets 7 and 8) lies flat on
    itself node for node, as do a 1 pop-out's folded ones; a 111's popped rhombi and a 000's folded
    ones (not flat) do not."""
    _, b = sample("110")
    assert folded_pairs(b).tolist() == [[24 + 7, 24 + 8]]
    assert folded_pairs(sample("011")[1]).tolist() == [[24 + 3, 24 + 4]]  # rhombus 0, another 2 pop-out's
    assert folded_pairs(sample("111")[1]).size == 0
    assert folded_pairs(sample("000")[1]).size == 0


def test_the_stops_sit_on_the_folded_diagonal_at_its_built_fold():
    p, b = sample("110")
    c = facet_contact(b, p)
    per = int(b.panel_node.sum()) // len(b.facets)
    assert c.stops.shape == (3, 2, 4)  # the diagonal's two segments at resolution 1, the collapsed vertex
    for (ha, hb) in c.stops[:2]:
        wings = {ha[0], ha[3]} | {hb[0], hb[3]}
        facets = {int(n) // per for n in wings if b.panel_node[n]}
        assert facets == {31, 32}  # one edge on each facet of the pair
    # the diagonal is folded flat: its two edges' turns sum to about pi (the strip's eccentric arc)
    assert np.allclose(c.stop_angle[:2], np.pi, atol=0.1)
    # the apex planes coincide as built: their angle is 0
    assert c.stop_angle[2] == pytest.approx(0.0, abs=1e-9)
    assert np.allclose(stop_folds(with_contact(b.model, c), b.model.x0), c.stop_angle)


def test_a_one_pop_out_has_two_folded_rhombi_each_with_its_stops_at_their_built_folds():
    """001: rhombi 0 and 1 folded flat, two pairs, six stops (two apex stops, whose senses are found
    per pair), all at their built folds and stress free as built."""
    p, b = sample("001")
    assert folded_pairs(b).tolist() == [[24 + 3, 24 + 4], [24 + 5, 24 + 6]]
    c = facet_contact(b, p)
    assert c.stops.shape == (6, 2, 4)
    m = with_contact(b.model, c)
    assert np.allclose(stop_folds(m, m.x0), c.stop_angle)
    assert np.allclose(c.stop_angle[4:], 0.0, atol=1e-9)
    assert set(np.abs(c.stop_sign[4:, 0]).tolist()) == {1.0}
    assert internal(m, np.zeros(m.n_dofs))[0] == pytest.approx(internal(b.model, np.zeros(m.n_dofs))[0], abs=1e-12)


def test_the_apex_stop_is_the_angle_between_the_apex_planes_whatever_its_third_node_does():
    """B's apex turned about A's base line by 0.05 rad changes the apex stop's fold by 0.05 (a closed
    form); moving its through-node X anywhere off the planes changes nothing."""
    p, b = sample("110")
    c = facet_contact(b, p)
    m = with_contact(b.model, c)
    (ia, j, k, X), (_, _, _, ib) = c.stops[2]
    x = m.x0.copy()
    axis = (x[k] - x[j]) / np.linalg.norm(x[k] - x[j])
    r = x[ib] - x[j]
    for a in (0.05, -0.05):
        y = x.copy()
        y[ib] = x[j] + r * np.cos(a) + np.cross(axis, r) * np.sin(a) + axis * (axis @ r) * (1 - np.cos(a))
        assert abs(stop_folds(m, y)[2] - c.stop_angle[2]) == pytest.approx(0.05, rel=1e-9)
        y[X] += np.array([0.7, -1.1, 0.4])
        assert abs(stop_folds(m, y)[2] - c.stop_angle[2]) == pytest.approx(0.05, rel=1e-9)


def test_the_faces_that_meet_are_the_covers_pressed_through_twice_the_stack_above_the_neutral_plane():
    """All TPU, the neutral plane is the stack's middle: the two outer halves are one facet's whole
    stack, ``t / E``; with nylon, between twice the cover (the nylon rigid) and twice the cover and the
    whole body."""
    from yoshifab.params import load_profile, make_params

    q = make_params(load_profile("table2-tpu"))
    t = q.t1_mm + q.t2_mm + q.t3_mm
    assert face_compliance(q) == pytest.approx(t / q.tpu.youngs_modulus_MPa, rel=1e-12)
    p = default_params()
    lo = 2 * p.t2_mm / p.tpu.youngs_modulus_MPa
    assert lo < face_compliance(p) < lo + 2 * p.t1_mm / p.nylon.youngs_modulus_MPa


def test_a_rigid_turn_of_the_facet_meets_the_full_face_once():
    """The diagonal's segments carry the facet's triangles about the diagonal and the apex stop the
    whole facet, each half the full-face bound, so a rigid turn, which closes both, meets
    ``L h^3 / (12 c)`` once, not twice."""
    p, b = sample("110")
    c = facet_contact(b, p)
    x = b.model.x0
    (apex, j, kk, _), _ = c.stops[2]
    L = np.linalg.norm(x[kk] - x[j])
    h = np.linalg.norm(np.cross(x[apex] - x[j], x[kk] - x[j])) / L
    # (the segments' triangles are the facet's two halves as meshed, their bases the strip edge's: to 0.1 %)
    assert c.stop_k.sum() == pytest.approx(L * h**3 / 12 / face_compliance(p), rel=2e-3)
    assert c.stop_k[:2].sum() == pytest.approx(c.stop_k[2], rel=2e-3)   # half each
    for (ha, _), k in zip(c.stops[:2], c.stop_k[:2]):  # each segment: its half-facet triangle, halved
        w, jj, kk_ = (ha[0] if b.panel_node[ha[0]] else ha[3]), ha[1], ha[2]
        axis = x[kk_] - x[jj]
        hs = np.linalg.norm(np.cross(x[w] - x[jj], axis)) / np.linalg.norm(axis)
        assert k == pytest.approx(np.linalg.norm(axis) * hs**3 / 24 / face_compliance(p))


def strip_pair(turn: float):
    """Two unit wings on a strip 1 mm wide (axes along y at x = 0 and x = 1), each edge turned by
    ``turn`` from flat, and the contact on it at the built fold."""
    c, s = np.cos(turn), np.sin(turn)
    x0 = np.array([[-c, 0.5, s], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0],   # wing A, axis A
                   [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [1.0 + c, 0.5, s]])  # axis B, wing B
    hinges = np.array([[0, 1, 2, 3], [1, 3, 4, 5]])  # wing A | axis 1-2 | strip; strip | axis 3-4 | wing B
    bars = np.array([[0, 1], [0, 2], [1, 2], [1, 3], [2, 4], [1, 4], [3, 4], [3, 5], [4, 5]])
    m = Model(x0, bars, np.zeros(len(bars)), hinges, np.zeros(2), dihedral(x0, hinges), fixed=np.arange(9))
    theta = dihedral(x0, hinges)
    sign = np.where(theta < np.pi, -1.0, 1.0)
    stop = FacetContact(np.zeros((0, 2)), hinges[None], sign[None], np.array([np.sum(sign * (theta - np.pi))]),
                        np.array([7.0]))
    return with_contact(m, stop)


def test_a_stop_closed_past_its_contact_against_the_closed_form_and_central_differences():
    m = strip_pair(1.2)
    e0, f0, K0 = internal(m, np.zeros(m.n_dofs))
    assert e0 == 0.0 and not f0.any() and not K0.toarray().any()  # stress free at its contact as built
    # wing B turned on about its axis by 0.1 rad in the sense its edge folds: the fold closes by 0.1
    for delta, want in ((0.1, 0.5 * 7.0 * 0.1**2), (-0.1, 0.0)):  # closing presses, opening is free
        u = turned(m, delta)
        phi = stop_folds(m, m.x0 + u.reshape(-1, 3))[0] - m.stop_angle[0]
        assert phi == pytest.approx(delta, rel=1e-9)
        assert internal(m, u)[0] == pytest.approx(want, rel=1e-9, abs=1e-15)
        assert internal(m, u)[1] @ (turned(m, delta + 1e-7) - u) / 1e-7 == pytest.approx(7.0 * max(delta, 0), rel=1e-5,
                                                                                         abs=1e-9)  # the moment
    # pressed and perturbed: force = grad energy, tangent = grad force (central differences)
    u = turned(m, 0.2) + 1e-3 * np.random.default_rng(3).standard_normal(m.n_dofs)
    e, f, K = internal(m, u)
    assert e > 0
    h = 1e-6
    fd = np.array([(internal(m, u + h * v)[0] - internal(m, u - h * v)[0]) / (2 * h) for v in np.eye(m.n_dofs)])
    Kd = np.array([(internal(m, u + h * v)[1] - internal(m, u - h * v)[1]) / (2 * h) for v in np.eye(m.n_dofs)])
    assert np.allclose(f, fd, atol=1e-6 * np.abs(f).max())
    assert np.allclose(K.toarray(), Kd, atol=1e-5 * np.abs(Kd).max())


def turned(m: Model, delta: float) -> np.ndarray:
    """The displacement turning ``strip_pair``'s wing B about its axis so that its fold closes by ``delta``."""
    axis = (m.x0[4] - m.x0[3]) / np.linalg.norm(m.x0[4] - m.x0[3])
    r = m.x0[5] - m.x0[3]
    a = m.stop_sign[0, 1] * delta  # a right-hand turn about axis 3-4 grows hinge B's angle
    rot = r * np.cos(a) + np.cross(axis, r) * np.sin(a) + axis * (axis @ r) * (1 - np.cos(a))
    u = np.zeros(m.n_dofs)
    u[15:18] = m.x0[3] + rot - m.x0[5]
    return u


def test_the_unloaded_rig_does_not_feel_the_contact():
    """The anneal's prestress opens the folded diagonal a little (178.8 deg against 184.0 built): at the
    settled rig the stops are not pressed, so the rig and its linear figures are those without them (to
    rounding)."""
    import importlib

    bending = importlib.import_module("yoshifab.mechanics.bending")
    p = default_params()
    a = bending.rig(p, "110", "valley", facet_contact=False)
    b = bending.rig(p, "110", "valley", facet_contact=True)
    assert len(b.model.stops) == len(a.model.stops) + 3
    assert np.allclose(a.u0, b.u0, rtol=0, atol=1e-9)  # to rounding: the stops' zeros change the sums' order
    la, lb = bending.linear_response(a), bending.linear_response(b)
    assert lb == pytest.approx(la, rel=1e-9)
    x = b.model.x0 + b.u0.reshape(-1, 3)
    assert np.all(stop_folds(b.model, x) < b.model.stop_angle)


@lru_cache(maxsize=None)
def rigged(centre: str, side: str, facet_contact: bool, model: str = "bars"):
    import importlib

    from yoshifab.mechanics.presets import preset

    bending = importlib.import_module("yoshifab.mechanics.bending")
    p, opts = preset(default_params(), model)
    return bending, bending.rig(p, centre, side, **{**opts, "facet_contact": facet_contact})


def test_the_2_popouts_folded_rhombus_stands_open_at_the_rig_and_the_valley_load_shuts_it():
    """The anneal's prestress springs the folded rhombus open (its diagonal's rest is 000's 142 deg fold,
    the rhombus is folded flat): at the settled rig its facets stand 5.3 deg apart on the diagonal and 4.0
    at the collapsed vertex, and the valley ring (on the compressed side of the bend) shuts them, 14.2
    and 4.1 deg per mm of travel, so they would bear after 0.37 mm. The unloaded rig's stiffness is the
    open flap's (2.98 N/mm, the stiffness table's); with the facets bearing it is 8.65 N/mm."""
    bending, r = rigged("110", "valley", True)
    fl = bending.flap(r)
    gap, rate = np.array(fl["gap_deg"]), np.array(fl["closing_deg_per_mm"])
    assert len(gap) == 3 and np.all(gap > 0)                       # two diagonal segments and the apex
    assert gap[:2] == pytest.approx(5.254, abs=0.01) and gap[2] == pytest.approx(4.006, abs=0.01)
    assert np.all(rate > 0) and rate[0] == pytest.approx(14.22, abs=0.05)
    assert fl["travel_mm"] == pytest.approx(gap[0] / rate[0]) and fl["travel_mm"] == pytest.approx(0.369, abs=0.005)
    k_open = bending.linear_response(r)["load_point_stiffness_N_per_mm"]
    k_bearing = bending.linear_response(r, facets_bearing=True)["load_point_stiffness_N_per_mm"]
    assert k_open == pytest.approx(2.978, abs=0.001)
    assert k_bearing == pytest.approx(8.647, abs=0.01) and k_bearing > 2.5 * k_open


def test_facets_bearing_changes_nothing_without_a_folded_rhombus_and_needs_the_contact_built():
    """A 111 centre has no folded pair: bearing reads the same figures to the bit; nor does a 2 pop-out
    loaded on a vertex, whose travel opens the flap further (the contact is one-sided). A 2 pop-out's
    rig built without its contact cannot be read with the facets bearing."""
    from yoshifab.errors import ParamError
    from yoshifab.mechanics.facets import bearing, gaps

    bending, r = rigged("111", "valley", False)
    assert bending.linear_response(r, facets_bearing=True) == bending.linear_response(r)
    assert bending.flap(r) == {"gap_deg": [], "closing_deg_per_mm": [], "travel_mm": None}
    _, r = rigged("110", "valley", True)
    first = bending.facet_stops(r)
    b = bearing(r.model, r.u0, first)
    assert np.allclose(gaps(b, r.u0, first), -1e-9, rtol=0, atol=1e-13)   # a hair past contact
    assert np.array_equal(b.stop_angle[:first], r.model.stop_angle[:first])
    _, r = rigged("110", "vertex", True)           # the folded rhombus on the stretched side: it opens
    assert np.all(np.array(bending.flap(r)["closing_deg_per_mm"]) < 0) and bending.flap(r)["travel_mm"] is None
    assert bending.linear_response(r, facets_bearing=True) == bending.linear_response(r)   # one-sided: none bears
    _, r = rigged("110", "valley", False)
    with pytest.raises(ParamError, match="facet_contact"):
        bending.linear_response(r, facets_bearing=True)


def test_an_onset_band_is_the_gap_over_the_facets_height_and_leaves_the_unloaded_rig_and_its_readings():
    """``onset_mm``: each stop's band is the gap closed at its facet's far edge, ``onset_mm / h`` (h the
    height its stiffness uses), stops, folds and stiffness unchanged; the default rig's flap stands open
    5.3 deg, far wider than a layer's band (0.1 mm over the 14.1 mm facet: 0.41 deg), so the rig settles
    to the bit as the sharp one's, and the bearing reading (which reads a stop sharp at the faces) is the same."""
    import importlib

    from yoshifab.errors import ParamError
    from yoshifab.mechanics.facets import bearing

    p, b = sample("110")
    sharp, soft = facet_contact(b, p), facet_contact(b, p, onset_mm=0.1)
    assert np.array_equal(sharp.stop_band, np.zeros(3))
    for name in ("stops", "stop_sign", "stop_angle", "stop_k"):
        assert np.array_equal(getattr(sharp, name), getattr(soft, name))
    x = b.model.x0
    (apex, j, kk, _), _ = soft.stops[2]
    h = np.linalg.norm(np.cross(x[apex] - x[j], x[kk] - x[j])) / np.linalg.norm(x[kk] - x[j])
    assert soft.stop_band[2] == pytest.approx(0.1 / h, rel=1e-12)
    assert np.all((soft.stop_band > 0.005) & (soft.stop_band < 0.03))
    with pytest.raises(ParamError, match="facet_onset_mm"):
        facet_contact(b, p, onset_mm=-0.1)
    bending = importlib.import_module("yoshifab.mechanics.bending")
    _, r = rigged("110", "valley", True)
    r1 = bending.rig(default_params(), "110", "valley", facet_contact=True, facet_onset_mm=0.1)
    first = bending.facet_stops(r1)
    assert np.all(r1.model.stop_band[first:] > 0) and np.all(r1.model.stop_band[:first] == 0)
    assert np.array_equal(r1.u0, r.u0)
    assert bending.linear_response(r1) == bending.linear_response(r)
    assert np.all(bearing(r1.model, r1.u0, first).stop_band == 0)
    assert bending.linear_response(r1, facets_bearing=True) == bending.linear_response(r, facets_bearing=True)


@pytest.mark.slow
def test_the_membrane_candidates_valley_order_is_broken_by_the_open_flap_and_holds_with_the_facets_bearing():
    """The sixth round's candidate (``--model membrane``) breaks 000 < 2 pop-out < 111 on a valley at the
    unloaded rig (1.70, 1.46, 10.84 N/mm): its softer vertex membrane lets the prestress spring the folded
    rhombus 12-14 deg open, and the ring must travel ~1.7 mm to shut it. With the facets bearing the
    order holds (1.70 < 6.54 < 10.84). About 50 s of CPU."""
    k = {}
    for c in ("000", "110", "111"):
        bending, r = rigged(c, "valley", True, "membrane")
        k[c] = bending.linear_response(r)["load_point_stiffness_N_per_mm"]
    assert k["000"] == pytest.approx(1.699, abs=0.005) and k["111"] == pytest.approx(10.84, abs=0.02)
    assert k["110"] == pytest.approx(1.464, abs=0.005) and k["110"] < k["000"]          # the break, as found
    fl = bending.flap(r := rigged("110", "valley", True, "membrane")[1])
    assert min(fl["gap_deg"]) > 10.0 and np.all(np.array(fl["closing_deg_per_mm"]) > 0) and fl["travel_mm"] > 1.5
    k_bearing = bending.linear_response(r, facets_bearing=True)["load_point_stiffness_N_per_mm"]
    assert k["000"] < k_bearing < k["111"]
    assert k_bearing == pytest.approx(6.538, abs=0.01)


@pytest.mark.slow
def test_the_candidates_valley_path_passes_the_facets_onset_with_a_layer_high_band():
    """With the layer stack's full contact stiffness the arc length stops at the facets' onset (2.47 mm,
    docs/mechanics.md); with an onset band of a layer (0.1 mm) the candidate's 2 pop-out on a valley is
    followed to 4 mm with no limit: 1.47 N/mm while the flap shuts (to ~2.4 mm), then bearing at 5-6.5
    N/mm (the bearing reading at the rig: 6.54), 12.6 N at 4 mm. About 60 s of CPU."""
    from yoshifab.mechanics.bending import bending
    from yoshifab.mechanics.presets import preset

    p, opts = preset(default_params(), "membrane")
    assert opts["facet_contact"] and opts["facet_onset_mm"] == 0.1  # the preset's own (the lead applied it)
    d = bending(p, "110", "valley", deflection_mm=4.0, max_steps=300, **opts)
    x, F = np.array(d["curve"]["displacement_mm"]), np.array(d["curve"]["load_N"])
    assert d["stopped"] is None and x[-1] >= 4.0 and d["first_limit"] is None and not d["snap_throughs"]
    slope = lambda a, b: np.polyfit(x[(x >= a) & (x <= b)], F[(x >= a) & (x <= b)], 1)[0]  # noqa: E731
    assert slope(0.0, 2.0) == pytest.approx(1.47, abs=0.05)           # the open flap shutting
    assert 5.0 < slope(2.7, 4.1) < 6.5                                  # the facets bearing (5.80)
    assert F[-1] == pytest.approx(12.63, abs=0.2)
