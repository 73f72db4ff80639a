"""The compression test's contacts (yoshifab.mechanics.contact) against closed forms.

A bar pressed onto a one-sided plate and let go (its load is the bar's, then zero once the plate
leaves it: it lifts off at zero load); a two-bar snap-through truss pressed through a soft spring
by a one-sided plate, which loses its equilibrium at the spring-and-truss path's snap-back and jumps
at constant plate travel to the far branch, where the closed form puts it; the folded stack's
penalty against its own closed form.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

from yoshifab.errors import ParamError
from yoshifab.mechanics import contact, floor
from yoshifab.mechanics.elements import Model, internal
from yoshifab.mechanics.model import build
from yoshifab.params import default_params


def _bar_model(k=40.0, L=10.0):
    """A vertical bar, its foot held, its head free along z only (the plate's node)."""
    x0 = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, L]])
    return Model(x0, [[0, 1]], [k], np.zeros((0, 4)), [], [], fixed=[0, 1, 2, 3, 4])


def test_bar_pressed_onto_a_plate_and_let_go():
    """Load k s while pressed (s > 0), then the plate leaves the bar: zero load, the bar at rest."""
    k = 40.0
    m = _bar_model(k)
    travel = np.r_[np.linspace(0.1, 1.0, 10), np.linspace(0.9, -0.5, 15)]
    r = contact.plate_stroke(m, [1], np.zeros(6), travel)
    assert r.converged and r.stopped is None and not r.jumps
    d, F = r.displacement_mm, r.load_N
    np.testing.assert_allclose(F, k * np.maximum(d, 0.0), atol=1e-9 * k)
    lifted = d < -1e-12
    assert lifted.any() and np.all(r.contacts[lifted] == 0) and np.all(r.contacts[d > 1e-12] == 1)
    # Lifted off, the bar is at its rest length (not pulled up with the plate).
    np.testing.assert_allclose(r.u[lifted][:, 5], 0.0, atol=1e-12)
    assert F.min() >= 0.0


def _truss(a=10.0, h=3.0, k=100.0, ks=1.0, Ls=30.0):
    """Supports A, B; apex C (free along z); cap D (free along z) on a soft spring above C."""
    x0 = np.array([[-a, 0, 0], [a, 0, 0], [0, 0, h], [0, 0, h + Ls]], float)
    fixed = list(range(6)) + [6, 7, 9, 10]
    return Model(x0, [[0, 2], [1, 2], [2, 3]], [k, k, ks], np.zeros((0, 4)), [], [], fixed=fixed)


def test_snap_through_truss_under_a_one_sided_plate_jumps_to_the_far_branch():
    """The path d(w) = w + F(w)/ks turns back at w1 (dF/dw = -ks); the plate, past it, finds no
    equilibrium near, and the boom jumps at d* = d(w1) to w2 > w1 with d(w2) = d*: its load F(w2)."""
    a, h, k, ks = 10.0, 3.0, 100.0, 1.0
    L0 = np.hypot(a, h)

    def F(w):  # the truss's load on its apex, up, as the apex goes down by w
        L = np.hypot(a, h - w)
        return 2 * k * (L0 - L) * (h - w) / L

    def dF(w, e=1e-6):
        return (F(w + e) - F(w - e)) / (2 * e)

    w1 = brentq(lambda w: dF(w) + ks, 0.01, h)   # the snap-back of the spring-and-truss path
    d_star = w1 + F(w1) / ks
    w2 = brentq(lambda w: w + F(w) / ks - d_star, 2 * h, 4 * h)
    m = _truss(a, h, k, ks)
    travel = np.arange(0.25, d_star + 3.0, 0.25)
    r = contact.plate_stroke(m, [3], np.zeros(12), travel, tol=1e-11, cutbacks=12)
    assert r.converged and len(r.jumps) == 1
    jump = r.jumps[0]
    # Cut steps put the jump within 0.25 / 2^12 mm past the snap-back.
    assert jump["displacement_mm"] == pytest.approx(d_star, abs=1e-4)
    # The state jumped from is the last one reached, within sqrt(2 * 6e-5 / |d''|) ~ 3e-3 mm of w1.
    assert jump["load_N"] == pytest.approx(F(w1), abs=0.01)
    assert jump["to_load_N"] == pytest.approx(F(w2), rel=1e-3)
    assert jump["to_load_N"] < 0.6 * jump["load_N"]  # a pop-in: the load drops by 49 %
    # Every state on both branches is the closed form's: the apex at w, the load F(w), d = w + F/ks.
    w = -r.u[:, 8]
    np.testing.assert_allclose(r.load_N, F(w), rtol=1e-7, atol=1e-7)
    np.testing.assert_allclose(r.displacement_mm, w + r.load_N / ks, atol=1e-7)
    assert r.load_N.min() >= 0.0
    assert np.all(w[r.displacement_mm > d_star + 1e-3] > 2 * h)


def test_truss_with_a_stiff_spring_is_followed_without_a_jump():
    """A spring stiffer than the truss's steepest fall: the plate-controlled path has no snap-back;
    where the truss's load would turn into a pull (w > h), the cap lifts off and the truss snaps
    through by itself to its mirror image (w = 2 h), at zero load."""
    a, h, k, ks = 10.0, 3.0, 100.0, 500.0
    m = _truss(a, h, k, ks)
    r = contact.plate_stroke(m, [3], np.zeros(12), np.arange(0.2, 7.0, 0.2), tol=1e-11)
    assert r.converged
    w = -r.u[:, 8]
    assert r.load_N.min() >= 0.0
    # The truss crossed over (a jump, the cap lifted) and stands inverted under no load until caught.
    assert any(j["to_load_N"] == 0.0 for j in r.jumps)
    free = r.contacts == 0
    assert free.any()
    np.testing.assert_allclose(w[free], 2 * h, atol=1e-6)


def _ring_facets(z_rings) -> np.ndarray:
    """Facets (12 a module, as ``model._kinematic_facets`` lists them) whose rings lie level at ``z_rings``."""
    M = len(z_rings) - 1
    F = np.zeros((12 * M, 4, 3))
    tri = np.array([[np.cos(a), np.sin(a), 0.0] for a in 2 * np.pi * np.arange(3) / 3])
    for k in range(M):
        F[12 * k:12 * k + 3, 1] = tri + [0, 0, z_rings[k]]
    F[12 * M - 3:, 2] = tri + [0, 0, z_rings[-1]]
    return F


def test_folded_stack_penalty_against_its_closed_form():
    """Energy k/2 min(0, gap)^2 per module; force and tangent its exact derivatives."""
    from types import SimpleNamespace

    # Two modules, one node per ring, on a line: ring z = 0, 10, 20; folded height 4.
    x0 = np.array([[0, 0, 0.0], [0, 0, 10.0], [0, 0, 20.0]])
    m = Model(x0, [[0, 1], [1, 2]], [1.0, 1.0], np.zeros((0, 4)), [], [], fixed=[0, 1, 2])
    boom = SimpleNamespace(model=m, states=("111", "111"), height_mm=20.0, bottom=np.array([0]),
                           top=np.array([2]), facets=_ring_facets([0.0, 10.0, 20.0]))
    st = contact.folded_stack(boom, 4.0, k_N_per_mm=1000.0)
    np.testing.assert_allclose(st.rest_mm, [10.0, 10.0])
    u = np.zeros(9)
    u[5], u[8] = -7.0, -13.0        # module 0: 3 mm tall (1 mm into the stack); module 1: 4 mm (touching)
    np.testing.assert_allclose(st.gaps_mm(u), [-1.0, 0.0])
    np.testing.assert_allclose(st.heights_mm(u), [3.0, 4.0])
    e, f, K = contact.stack_terms(st, u)
    assert e == pytest.approx(0.5 * 1000.0)
    np.testing.assert_allclose(f[[2, 5, 8]], [1000.0, -1000.0, 0.0])
    np.testing.assert_allclose(K.toarray()[np.ix_([2, 5], [2, 5])], [[1000.0, -1000.0], [-1000.0, 1000.0]])
    assert contact.stack_terms(st, np.zeros(9))[2] is None


def test_folded_stack_rows_hold_the_mid_ring_off_its_rings():
    """Row by row: a mid-ring node held ``row_mm`` above the ring below and below the ring above,
    energy k/2 min(0, gap)^2 per row, the force its derivative, in ``energy`` as in ``stack_terms``."""
    from types import SimpleNamespace

    # One module, one node per ring and one mid node, on a line: z = 0, 5, 10; rows 3 mm, stack 4 mm.
    x0 = np.array([[0, 0, 0.0], [0, 0, 5.0], [0, 0, 10.0]])
    m = Model(x0, [[0, 1], [1, 2]], [1.0, 1.0], np.zeros((0, 4)), [], [], fixed=[0])
    boom = SimpleNamespace(model=m, states=("111",), height_mm=10.0, bottom=np.array([0]), top=np.array([2]),
                           facets=_ring_facets([0.0, 10.0]))
    st = contact.folded_stack(boom, 4.0, k_N_per_mm=1000.0, row_mm=3.0)
    u = np.zeros(9)
    u[5] = -3.0                      # the mid node 2 mm above the ring below: 1 mm into its row
    np.testing.assert_allclose(st.contact_gaps_mm(u), [6.0, -1.0, 5.0])
    e, f, K = contact.stack_terms(st, u)
    assert e == pytest.approx(500.0)
    np.testing.assert_allclose(f[[2, 5, 8]], [1000.0, -1000.0, 0.0])
    np.testing.assert_allclose(K.toarray()[np.ix_([2, 5], [2, 5])], [[1000.0, -1000.0], [-1000.0, 1000.0]])
    assert contact.energy(m, u, st) == pytest.approx(e + 0.5 * (3.0 ** 2 + 3.0 ** 2))  # + the bars, 3 mm off
    assert contact.stack_terms(st, np.zeros(9))[2] is None


@pytest.mark.parametrize("states", [("000", "111", "111"), ("111", "000", "100"), ("110", "111", "111")])
def test_folded_stack_finds_the_rings_of_a_boom_in_mixed_states(states):
    """Rings found by the kinematic rings' planes, not the mean module height (which found none in
    a boom with a folded module, and crashed), and no contact row pressed before the plate moves."""
    boom = build(default_params(), states)
    st = contact.folded_stack(boom, 4.8, row_mm=2.4)
    u = np.zeros(boom.model.n_dofs)
    assert (st.contact_gaps_mm(u) > 0).all()
    assert len(st.contact_rest_mm) > len(states)          # the middles' rows as well as the modules'
    # A module on level rings (every module up to it 000 or 111) is its kinematic height tall.
    level = [k for k in range(len(states)) if all(s in ("000", "111") for s in states[:k + 1])]
    kin = [build(default_params(), (states[k],) * 3).height_mm / 3 for k in level]
    np.testing.assert_allclose(st.rest_mm[level], kin, atol=0.6)   # strip ends sit off the rings


def test_stroke_rejects_an_empty_travel():
    with pytest.raises(ParamError, match="travel_mm"):
        contact.plate_stroke(_bar_model(), [1], np.zeros(6), [])


def test_minimize_leaves_a_saddle_for_a_stable_state():
    """The truss held flat (w = h, an unstable equilibrium at zero load) descends to a stable one."""
    a, h, k = 10.0, 3.0, 100.0
    x0 = np.array([[-a, 0, 0], [a, 0, 0], [0, 0, h]], float)
    m = Model(x0, [[0, 2], [1, 2]], [k, k], np.zeros((0, 4)), [], [], fixed=list(range(6)) + [6, 7])
    from yoshifab.mechanics.newton import Space
    from yoshifab.mechanics.elements import free_dofs

    u = np.zeros(9)
    u[8] = -h
    assert np.linalg.norm(internal(m, u)[1][8]) < 1e-9      # an equilibrium (the flat truss)
    d = contact.minimize(m, Space(9, free_dofs(m)), u)
    assert d.converged
    assert abs(d.u[8]) == pytest.approx(0.0, abs=1e-6) or d.u[8] == pytest.approx(-2 * h, abs=1e-6)


def test_boom_compression_never_pulls_and_keeps_its_first_peak():
    """The 3-module boom under the one-sided plate: the first peak is displacement control's (every
    ring node on the plate until then, the same equilibria), the pop-in there is a jump at which the
    boom stands clear of the plate (its prestress folds it further by itself), and the load is never
    a pull."""
    from yoshifab.mechanics import loadtests
    from yoshifab.mechanics.prestress import deploy
    from yoshifab.mechanics.solvers import displacement_control
    from yoshifab.params import default_params

    p = default_params()
    doc = loadtests.compression(p, stroke_mm=1.0)
    dep = deploy(p, ("111",) * 3)
    old = displacement_control(dep.boom.model, 3 * dep.boom.top + 2, -1.0, 10, u0=dep.u)
    assert old.stopped and "snap-back" in old.stopped
    ref = max(old.limits, key=lambda x: x["load_N"]) if old.limits else None
    i = int(np.argmax(old.load_N))
    peak = ref or {"load_N": float(old.load_N[i]), "displacement_mm": float(old.displacement_mm[i])}
    assert doc["first_limit"]["load_N"] == pytest.approx(peak["load_N"], rel=1e-6)
    assert doc["first_limit"]["displacement_mm"] == pytest.approx(peak["displacement_mm"], rel=1e-6)
    # Read by the data's rule (the first drop of 3 % or 0.5 N), the same peak at its sampled step.
    assert doc["first_peak"] == doc["snap_throughs"][0]
    assert doc["first_peak"]["load_N"] == pytest.approx(doc["first_limit"]["load_N"], rel=0.02)
    assert doc["first_peak"]["displacement_mm"] == pytest.approx(doc["first_limit"]["displacement_mm"], abs=0.1)
    F = np.asarray(doc["curve"]["load_N"])
    assert F.min() >= -1e-9 * F.max()
    assert doc["jumps"] and doc["jumps"][0]["to_load_N"] == pytest.approx(0.0, abs=1e-9)
    assert doc["lift_off_mm"] and doc["converged"] and F[-1] > 0   # caught again by 1 mm
    # the same states as displacement control while every node is on the plate
    d = np.asarray(doc["curve"]["displacement_mm"])
    for k in range(1, 8):
        j = int(np.argmin(np.abs(d - 0.1 * k)))
        assert F[j] == pytest.approx(old.load_N[k], rel=1e-7)


def _wing_model(h=1.0, L=10.0, pull=None):
    """A triangle's wing over its axis (two held nodes on x), free along y only; ``pull``: a bar from
    the wing to a held node that far below the axis, at half its length's rest (it drags the wing
    across the axis)."""
    x0 = [[0.0, 0.0, 0.0], [L, 0.0, 0.0], [0.5 * L, h, 0.0]]
    bars, k = [], []
    if pull is not None:
        x0.append([0.5 * L, -pull, 0.0])
    m = Model(np.array(x0), bars, k, np.zeros((0, 4)), [], [], fixed=[d for d in range(3 * len(x0)) if d != 7])
    if pull is not None:
        # a pulling bar: rest length half of its length, so it shortens across the axis
        m = Model(m.x0, [[2, 3]], [5.0], np.zeros((0, 4)), [], [], fixed=m.fixed)
        object.__setattr__(m, "bar_rest_mm", np.array([0.5 * (h + pull)]))
    return m


def test_height_derivatives_against_central_differences():
    rng = np.random.default_rng(3)
    x = rng.normal(size=(3, 3))
    tri = np.array([[0, 1, 2]])
    h, g, H = floor.height_derivatives(x, tri)
    assert h[0] == pytest.approx(floor.triangle_heights(x, tri)[0], rel=1e-14)
    eps = 1e-6
    for q in range(9):
        d = np.zeros(9)
        d[q] = eps
        hp, gp, _ = floor.height_derivatives(x + d.reshape(3, 3), tri)
        hm, gm, _ = floor.height_derivatives(x - d.reshape(3, 3), tri)
        assert g[0, q] == pytest.approx((hp[0] - hm[0]) / (2 * eps), abs=1e-8)
        np.testing.assert_allclose(H[0, q], (gp[0] - gm[0]) / (2 * eps), atol=1e-7)


def test_a_triangle_pressed_below_its_floor_meets_the_penalty_closed_form():
    """The wing pressed to 0.3 mm over its axis against a 0.4 mm floor: energy k/2 0.1^2, force -0.1 k
    along the height (pushing it back), tangent k along it; above the floor nothing at all."""
    m = _wing_model(h=1.0)
    fl = floor.TriangleFloor(np.array([[2, 0, 1]]), np.array([0.4]), np.array([200.0]))
    assert floor.floor_terms(fl, m, np.zeros(9))[2] is None
    u = np.zeros(9)
    u[7] = -0.7
    e, f, K = floor.floor_terms(fl, m, u)
    assert e == pytest.approx(0.5 * 200.0 * 0.1**2, rel=1e-12)
    assert f[7] == pytest.approx(-0.1 * 200.0, rel=1e-12)
    assert K.toarray()[7, 7] == pytest.approx(200.0, rel=1e-12)
    assert contact.energy(m, u, floor=fl) == pytest.approx(e, rel=1e-12)


def test_a_descent_that_would_invert_a_triangle_is_bounded():
    """A bar drags the wing across its axis. Without a floor the descent goes through (the triangle
    inverts); with a stiff floor it stops where the bar's pull meets the penalty (closed form); with
    a floor too soft to hold the pull it still never takes the wing below the guard."""
    from yoshifab.mechanics.elements import free_dofs
    from yoshifab.mechanics.newton import Space

    h, D = 1.0, 4.0
    m = _wing_model(h=h, pull=D)
    space = Space(m.n_dofs, free_dofs(m))
    tri = np.array([[2, 0, 1]])
    free = contact.minimize(m, space, np.zeros(m.n_dofs))
    assert free.converged and free.u[7] == pytest.approx(-(h + D) / 2, abs=1e-6)   # through the axis
    k = 200.0
    stiff = floor.TriangleFloor(tri, np.array([0.4]), np.array([k]))
    d = contact.minimize(m, space, np.zeros(m.n_dofs), floor=stiff)
    y = h + d.u[7]
    # equilibrium: bar 5 (y + D - (h + D) / 2) = k (0.4 - y)
    y_closed = (k * 0.4 - 5.0 * (D - (h + D) / 2)) / (k + 5.0)
    assert d.converged and y == pytest.approx(y_closed, abs=1e-8)
    soft = floor.TriangleFloor(tri, np.array([0.4]), np.array([0.01]))
    d = contact.minimize(m, space, np.zeros(m.n_dofs), floor=soft)
    assert not d.converged and h + d.u[7] >= floor.GUARD_FRACTION * 0.4


def test_the_strip_floor_leaves_the_boom_unpressed_to_its_first_peak():
    """The floor sits below every strip triangle of the relaxed boom, so the stroke to past the first
    peak is the one without it, to the last bit."""
    from yoshifab.mechanics import loadtests
    from yoshifab.mechanics.prestress import deploy
    from yoshifab.params import default_params

    p = default_params()
    dep = deploy(p, ("111",) * 3)
    fl = floor.strip_floor(dep.boom)
    assert len(fl.triangles) and np.all(fl.heights_mm(dep.u, dep.boom.model) > fl.floor_mm)
    assert np.all(fl.floor_mm <= p.t3_mm)
    a = loadtests.compression(p, stroke_mm=1.0)
    b = loadtests.compression(p, stroke_mm=1.0, triangle_floor=False)
    assert a["curve"] == b["curve"] and a["first_limit"] == b["first_limit"]


def test_a_strip_hinge_folded_past_its_limit_meets_the_penalty_closed_form():
    """A hinge folded to within 0.05 rad of 2 pi against a limit at 2 pi - 0.2: energy k/2 0.15^2,
    its force and tangent the exact derivatives of the floor's energy (central differences)."""
    L, r = 10.0, 1.0
    phi = 2 * np.pi - 0.05                  # the dihedral angle asked for
    # axis j-k on x; wing i on +y; wing l turned about x so that the dihedral angle is phi
    x0 = np.array([[5.0, r, 0.0], [0.0, 0.0, 0.0], [L, 0.0, 0.0], [5.0, r * np.cos(phi), r * np.sin(phi)]])
    m = Model(x0 + 1e-3 * np.arange(12).reshape(4, 3) ** 0.5, [], [], np.zeros((0, 4)), [], [], fixed=[])
    hinge = np.array([[0, 1, 2, 3]])
    from yoshifab.mechanics.elements import dihedral

    theta = dihedral(m.x0, hinge)[0]
    theta_mirror = dihedral(x0, hinge)[0]
    assert min(theta_mirror, 2 * np.pi - theta_mirror) == pytest.approx(0.05, abs=1e-9)
    k = 700.0
    lim = dict(hinges=hinge, fold_lo=[0.2], fold_hi=[2 * np.pi - 0.2], fold_k=[k])
    fl = floor.TriangleFloor(np.zeros((0, 3), int), np.zeros(0), np.zeros(0), **lim)
    over = min(theta, 2 * np.pi - theta) - 0.2
    assert over < 0                          # the perturbed hinge is past a limit
    e, f, K = floor.floor_terms(fl, m, np.zeros(12))
    assert e == pytest.approx(0.5 * k * over**2, rel=1e-12) and e == pytest.approx(fl.energy(np.zeros(12), m))
    eps = 1e-6
    for q in range(12):
        d = np.zeros(12)
        d[q] = eps
        assert f[q] == pytest.approx((fl.energy(d, m) - fl.energy(-d, m)) / (2 * eps), abs=1e-5)
        fp, fm = floor.floor_terms(fl, m, d)[1], floor.floor_terms(fl, m, -d)[1]
        np.testing.assert_allclose(K.toarray()[q], (fp - fm) / (2 * eps), atol=1e-3)
    # a step that folds it on through 2 pi (its angle wraps: the wing gone through its neighbour) is
    # refused; one that unfolds it as far is taken
    def wing_at(angle):
        u = np.zeros(12)
        u[9:] = np.array([5.0, r * np.cos(angle), r * np.sin(angle)]) - m.x0[3]
        return u

    assert dihedral(m.x0 + wing_at(phi + 0.1).reshape(4, 3), hinge)[0] < 1.0
    assert not fl.allows(np.zeros(12), wing_at(phi + 0.1), m)
    assert fl.allows(np.zeros(12), wing_at(phi - 0.1), m)


@pytest.mark.slow
@pytest.mark.parametrize("profile, last_measured_mm", [
    pytest.param("table2-tpu", 59.7, id="tpu"),
    pytest.param("table2", 67.9, id="nylon"),
])
def test_the_whole_stroke_is_folded_within_3_mm_of_the_measured_last_pop_in(profile, last_measured_mm):
    """Issue 24's bar for the whole stroke: followed to 70 mm, never a pull, folded within 3 mm of the
    measured last pop-in (the authors' data summary)."""
    from yoshifab.mechanics import loadtests
    from yoshifab.params import load_profile, make_params

    doc = loadtests.compression(make_params(load_profile(profile)), stroke_mm=70.0)
    assert doc["converged"] and doc["reached_mm"] == pytest.approx(70.0)
    assert min(doc["curve"]["load_N"]) >= -1e-9
    assert doc["folded_at_mm"] is not None
    assert abs(doc["folded_at_mm"] - last_measured_mm) <= 3.0


def test_the_floor_added_into_the_elements_pattern_equals_the_sparse_sum():
    """``floor_into`` (the floor's tangent bincounted into the elements' CSR slots) against the
    elements' tangent plus ``floor_terms``' COO tangent, on the boom with every strip triangle pressed
    and every hinge past a fold limit (both kinds of block placed); and a tangent whose pattern
    lacks the floor's entries gets the plain sum."""
    import dataclasses

    import scipy.sparse as sp

    from yoshifab.mechanics.prestress import deploy
    from yoshifab.params import default_params

    dep = deploy(default_params(), ("111",) * 3)
    m = dep.boom.model
    u = dep.u + 1e-3 * np.sin(np.arange(m.n_dofs))
    base = floor.strip_floor(dep.boom)
    theta = __import__("yoshifab.mechanics.elements", fromlist=["dihedral"]).dihedral(m.x0 + u.reshape(-1, 3),
                                                                                       base.hinges)
    fl = dataclasses.replace(base, floor_mm=2.0 * base.heights_mm(u, m), fold_hi=theta - 0.01)
    assert np.all(fl.heights_mm(u, m) < fl.floor_mm) and np.all(fl.fold_overs(u, m) > 0)
    _, _, K = internal(m, u)
    e, f, K2 = floor.floor_terms(fl, m, u)
    want = (K + K2).toarray()
    for _ in range(2):                               # the slots found, then taken from the cache
        e1, f1, K1 = floor.floor_into(fl, m, u, K)
        assert e1 == e and np.array_equal(f1, f)
        assert np.array_equal(K1.indices, K.indices) and np.array_equal(K1.indptr, K.indptr)
        assert np.abs(K1.toarray() - want).max() <= 1e-12 * np.abs(want).max()
    assert fl.cache["slots"] is not None
    # A floor made from it by replace starts with its own cache (fewer triangles, other slots).
    half = dataclasses.replace(fl, triangles=fl.triangles[::2], floor_mm=fl.floor_mm[::2], k_N_per_mm=fl.k_N_per_mm[::2])
    assert half.cache == {} and half.cache is not fl.cache
    e3, f3, K3 = floor.floor_terms(half, m, u)
    want = (K + K3).toarray()
    assert np.abs(floor.floor_into(half, m, u, K)[2].toarray() - want).max() <= 1e-12 * np.abs(want).max()
    D = sp.csr_array(sp.identity(m.n_dofs))
    _, _, K3 = floor.floor_into(fl, m, u, D)
    assert np.abs(K3.toarray() - (D + K2).toarray()).max() <= 1e-12 * np.abs(want).max()
    # nothing pressed: the tangent handed back is the elements' own
    e4, f4, K4 = floor.floor_into(base, m, dep.u, K)
    assert K4 is K and e4 == 0.0 and not f4.any()


def test_krylov_solve_is_the_newton_step_on_the_new_tangent():
    """GMRES preconditioned by a factor of the relaxed boom's tangent solves a moved state's tangent
    (the plate stroke's inexact Newton step) to its tolerance, on the true residual; with the
    tangent's own factor it is the direct solve; a preconditioner too far off gives up (None)."""
    import scipy.sparse as sp

    from yoshifab.mechanics.elements import free_dofs
    from yoshifab.mechanics.newton import KRYLOV_RTOL, Space, krylov_solve
    from yoshifab.mechanics.prestress import deploy
    from yoshifab.params import default_params

    dep = deploy(default_params(), ("111",) * 3)
    m = dep.boom.model
    space = Space(m.n_dofs, free_dofs(m))
    _, _, K0 = internal(m, dep.u)
    squeeze = np.zeros_like(m.x0)
    squeeze[:, 2] = -1e-4 * m.x0[:, 2] / m.x0[:, 2].max()      # a plate's kind of move (the link bars'
    _, _, K1 = internal(m, dep.u + squeeze.ravel())                # prestress makes 1e-4 mm matter)
    rhs = np.sin(np.arange(space.size) + 1.0)
    near = space.factorize(K0)
    direct = space.factorize(K1).solve(rhs)
    q = krylov_solve(space, K1, near, rhs)
    A = space.restrict(K1)
    assert q is not None and np.linalg.norm(A @ q - rhs) <= 2 * KRYLOV_RTOL * np.linalg.norm(rhs)
    assert np.linalg.norm(A @ near.solve(rhs) - rhs) > 10 * KRYLOV_RTOL * np.linalg.norm(rhs)  # it had work
    assert np.linalg.norm(q - direct) <= 1e-2 * np.linalg.norm(direct)
    own = krylov_solve(space, K1, space.factorize(K1), rhs)
    np.testing.assert_allclose(own, direct, rtol=0, atol=1e-9 * np.abs(direct).max())
    crude = space.factorize(sp.csr_array(sp.diags(np.abs(K1.diagonal()) + 1.0)))  # (scipy 1.11: no diags_array)
    assert krylov_solve(space, K1, crude, rhs, steps=2) is None
