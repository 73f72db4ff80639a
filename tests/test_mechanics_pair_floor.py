"""The floor on the vertex membrane's pairs (web8: ``floor.pair_floor``, ``compression(membrane_floor=True)``):
closed forms, central differences, the guard, and what ``compression`` hands the stroke."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from yoshifab.mechanics import contact, floor, loadtests
from yoshifab.mechanics.elements import Model, free_dofs, internal
from yoshifab.mechanics.model import build
from yoshifab.mechanics.newton import Space
from yoshifab.params import default_params


def _pair_model(pull=None):
    """Node 0 held at the origin, node 1 at x = 1 free along x only; ``pull``: a bar from node 1 to a
    held node at x = -pull, its rest half its length (5 N/mm), dragging node 1 through node 0."""
    x0 = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]] + ([[-pull, 0.0, 0.0]] if pull is not None else [])
    fixed = [d for d in range(3 * len(x0)) if d != 3]
    if pull is None:
        return Model(np.array(x0), [], [], np.zeros((0, 4)), [], [], fixed=fixed)
    m = Model(np.array(x0), [[1, 2]], [5.0], np.zeros((0, 4)), [], [], fixed=fixed)
    object.__setattr__(m, "bar_rest_mm", np.array([0.5 * (1.0 + pull)]))
    return m


def _pairs_only(pairs, floor_mm, k):
    return floor.TriangleFloor(np.empty((0, 3), dtype=np.int64), np.empty(0), np.empty(0),
                               pairs=np.array(pairs), pair_floor_mm=np.array(floor_mm), pair_k=np.array(k))


def test_a_pair_pressed_below_its_floor_meets_the_penalty_closed_form():
    """Node 1 pressed to 0.03 mm from node 0 against a 0.1 mm floor: energy k/2 0.07^2, force -0.07 k
    along the pair (pushing it apart), tangent k along it and k gap / L across; above the floor nothing."""
    m = _pair_model()
    fl = _pairs_only([[0, 1]], [0.1], [200.0])
    assert floor.floor_terms(fl, m, np.zeros(6))[2] is None and fl.energy(np.zeros(6), m) == 0.0
    u = np.zeros(6)
    u[3] = -0.97
    e, f, K = floor.floor_terms(fl, m, u)
    assert e == pytest.approx(0.5 * 200.0 * 0.07**2, rel=1e-12)
    assert f[3] == pytest.approx(-0.07 * 200.0, rel=1e-12) and f[0] == pytest.approx(0.07 * 200.0, rel=1e-12)
    K = K.toarray()
    assert K[3, 3] == pytest.approx(200.0, rel=1e-12) and K[0, 3] == pytest.approx(-200.0, rel=1e-12)
    assert K[4, 4] == pytest.approx(200.0 * -0.07 / 0.03, rel=1e-12)      # across: k gap / L (< 0)
    assert contact.energy(m, u, floor=fl) == pytest.approx(e, rel=1e-12)


def test_the_pair_floor_force_and_tangent_are_its_energy_derivatives():
    rng = np.random.default_rng(8)
    x0 = rng.normal(size=(4, 3))
    m = Model(x0, [], [], np.zeros((0, 4)), [], [], fixed=[])
    L = np.linalg.norm(x0[[1, 3]] - x0[[0, 2]], axis=1)
    fl = _pairs_only([[0, 1], [2, 3]], 1.5 * L, [70.0, 130.0])      # both pressed
    u = np.zeros(12)
    e, f, K = floor.floor_terms(fl, m, u)
    K = K.toarray()
    eps = 1e-6
    for q in range(12):
        d = np.zeros(12)
        d[q] = eps
        ep, fp, _ = floor.floor_terms(fl, m, u + d)
        em, fm, _ = floor.floor_terms(fl, m, u - d)
        assert f[q] == pytest.approx((ep - em) / (2 * eps), abs=1e-6)
        np.testing.assert_allclose(K[q], (fp - fm) / (2 * eps), atol=1e-5)


def test_the_guard_refuses_a_pair_under_a_tenth_of_its_floor_or_turned_over():
    m = _pair_model()
    fl = _pairs_only([[0, 1]], [0.4], [200.0])
    at = lambda x: np.r_[0.0, 0.0, 0.0, x - 1.0, 0.0, 0.0]
    assert fl.allows(at(1.0), at(0.05), m)                                   # pressed, above the guard
    assert not fl.allows(at(1.0), at(0.039), m)                              # under GUARD_FRACTION of 0.4
    assert not fl.allows(at(0.5), at(-0.5), m)                               # through node 0 in one step


def test_a_descent_that_would_pass_one_node_through_the_other_is_bounded():
    """A bar drags node 1 through node 0. Without the floor the descent goes through; with a stiff one
    it stops where the bar's pull meets the penalty (closed form); with one too soft to hold the pull
    it never takes the pair below the guard."""
    D = 4.0
    m = _pair_model(pull=D)
    space = Space(m.n_dofs, free_dofs(m))
    free = contact.minimize(m, space, np.zeros(m.n_dofs))
    assert free.converged and 1.0 + free.u[3] == pytest.approx(0.5 * (1.0 + D) - D, abs=1e-6)
    k = 200.0
    d = contact.minimize(m, space, np.zeros(m.n_dofs), floor=_pairs_only([[0, 1]], [0.4], [k]))
    y = 1.0 + d.u[3]
    # equilibrium: 5 (y + D - (1 + D) / 2) = k (0.4 - y)
    assert d.converged and y == pytest.approx((k * 0.4 - 5.0 * (D - 0.5 * (1.0 + D))) / (k + 5.0), abs=1e-8)
    d = contact.minimize(m, space, np.zeros(m.n_dofs), floor=_pairs_only([[0, 1]], [0.4], [0.01]))
    assert not d.converged and 1.0 + d.u[3] >= floor.GUARD_FRACTION * 0.4


@pytest.fixture(scope="module")
def boom():
    """The default design's 3-module 111 with the vertex membranes, at the candidate's resolution."""
    return build(default_params(), ("111",) * 3, resolution=2, vertex_web="membrane")


def test_every_membrane_pair_is_floored_once_at_t3_or_a_tenth_of_its_rest(boom):
    m = boom.model
    pairs, fl, k = floor.pair_floor(boom)
    real = int((np.abs(m.web_q).sum(axis=2) > 0).sum())
    assert len(pairs) == real == 510 and len(np.unique(np.sort(pairs, axis=1), axis=0)) == len(pairs)
    rest = np.linalg.norm(m.x0[pairs[:, 1]] - m.x0[pairs[:, 0]], axis=1)
    t3, E2 = boom.stack.strip_t_mm, boom.stack.strip_stretch_N_per_mm2()
    np.testing.assert_allclose(fl, np.minimum(t3, floor.PAIR_FLOOR_FRACTION * rest), rtol=1e-14)
    np.testing.assert_allclose(k, E2 * rest / fl, rtol=1e-14)
    assert np.all(rest > fl)                                                  # none pressed as built
    assert len(floor.pair_floor(build(default_params(), ("111",) * 3))[0]) == 0  # no membrane, no pairs


def test_the_pair_floor_added_into_the_elements_pattern_equals_the_sparse_sum(boom):
    m = boom.model
    u = 1e-3 * np.sin(np.arange(m.n_dofs))
    base = floor.with_pair_floor(floor.strip_floor(boom), boom)
    fl = dataclasses.replace(base, pair_floor_mm=2.0 * base.pair_lengths_mm(u, m))
    _, _, K = internal(m, u)
    e, f, K2 = floor.floor_terms(fl, m, u)
    assert e > 0 and floor.floor_slots(fl, K) is not None
    e3, f3, K3 = floor.floor_into(fl, m, u, K)
    assert e3 == e and np.array_equal(f3, f)
    np.testing.assert_allclose(K3.toarray(), (K + K2).toarray(), rtol=1e-12, atol=1e-9)
    # un-pressed: the tangent handed back is the elements' own, bit for bit
    assert floor.floor_into(base, m, u, K)[2] is K


class _Reached(Exception):
    """Raised by a stand-in solver to hand back what the test under it was given."""


def test_compression_hands_the_pair_floor_to_the_stroke_only_when_asked(monkeypatch):
    def grab(model, *args, **kwargs):
        raise _Reached(kwargs["floor"])

    monkeypatch.setattr(loadtests, "plate_stroke", grab)

    def floor_of(**options):
        with pytest.raises(_Reached) as got:
            loadtests.compression(default_params(), stroke_mm=0.1, annealed=False, vertex_web="membrane", **options)
        return got.value.args[0]

    assert len(floor_of().pairs) == 0
    on = floor_of(membrane_floor=True)
    assert len(on.pairs) == 510 and len(on.triangles) > 0        # every membrane pair, with the strips' floor
    only = floor_of(membrane_floor=True, triangle_floor=False)
    assert len(only.triangles) == 0 and len(only.pairs) == len(on.pairs)
