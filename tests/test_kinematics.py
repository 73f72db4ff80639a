"""The paper's kinematic model: closed forms, Table 1, the chain, the configuration space."""

import math

import numpy as np
import pytest

from yoshifab.kinematics import (STATES, chain, curvature, folded_state, golden_closed_forms, lower_bound_roots,
                                 one_popout, stack_length, state_transform, table1, two_popout)
from yoshifab.kinematics.gray import boom_path, gray_code, shortest_paths
from yoshifab.kinematics.module import boom, facets, module_nodes
from yoshifab.kinematics.space import enumerate_tops, sequence
from yoshifab.params import GOLDEN_BETA_DEG

PHI = (1 + 5**0.5) / 2
G = GOLDEN_BETA_DEG

# The paper's Table 1 (psi, gamma, d), closed forms at the Golden Ratio.
_g = 2 * math.asin(1 / (math.sqrt(3) * PHI))
PAPER = {
    "000": (0, 0, math.sqrt(1 - PHI**2 / 3) / PHI), "001": (-2 * math.pi / 3, _g, 1 / (3 * PHI)),
    "010": (2 * math.pi / 3, _g, 1 / (3 * PHI)), "011": (0, -_g, 2 / (3 * PHI)),
    "100": (0, _g, 1 / (3 * PHI)), "101": (2 * math.pi / 3, -_g, 2 / (3 * PHI)),
    "110": (-2 * math.pi / 3, -_g, 2 / (3 * PHI)), "111": (0, 0, 1 / PHI),
}


def test_table1_at_the_golden_ratio_to_1e9():
    rows = table1(G)
    for s, (psi, gamma, d) in PAPER.items():
        assert rows[s].psi == pytest.approx(psi, abs=1e-9)
        assert rows[s].gamma == pytest.approx(gamma, abs=1e-9)
        assert rows[s].d_over_L == pytest.approx(d, abs=1e-9)


def test_quoted_values():
    rows = table1(G)
    assert math.degrees(rows["100"].gamma) == pytest.approx(41.81, abs=0.005)
    assert math.degrees(-rows["011"].gamma) == pytest.approx(41.81, abs=0.005)
    assert [round(rows[s].d_over_L, 4) for s in ("000", "100", "011", "111")] == [0.2205, 0.2060, 0.4120, 0.6180]


def test_numerical_solutions_meet_the_closed_forms_at_the_golden_ratio():
    cf = golden_closed_forms()
    one, two = one_popout(G), two_popout(G)
    assert one.success and two.success
    for k in ("theta", "eta", "alpha", "gamma"):
        assert one[k] == pytest.approx(cf[k], abs=1e-9)
    assert two["theta"] == pytest.approx(0, abs=1e-9) and two["gamma"] == pytest.approx(cf["gamma"], abs=1e-9)
    # tan(gamma/2) = 1/phi^2 at the Golden Ratio.
    assert math.tan(one["gamma"] / 2) == pytest.approx(1 / PHI**2, abs=1e-12)


def test_the_golden_ratio_is_the_only_root_of_equation_11_in_range():
    assert lower_bound_roots() == pytest.approx([1 / PHI], abs=1e-12)


def test_no_popout_below_the_golden_ratio():
    for f in (one_popout, two_popout):
        with pytest.raises(ValueError, match="Golden Ratio"):
            f(G - 1e-3)
        assert f(G + 1e-9).success


def test_solvers_at_the_bounds_converge_or_refuse_never_a_wrong_root():
    betas = np.concatenate([G + np.logspace(-9, -1, 9), np.linspace(32, 89.9, 60)])
    prev = -1.0
    for b in betas:
        one = one_popout(float(b))
        assert one.success and one.residual < 1e-9
        assert 0 <= one["eta"] <= math.pi / 6 + 1e-12       # alpha real, on the physical branch
        assert math.sin(one["eta"]) == pytest.approx(math.sin(one["alpha"]) / 2, abs=1e-12)  # eq. (4)
        assert one["theta"] >= prev - 1e-12                 # one continuous branch: theta grows with beta
        prev = one["theta"]
        two = two_popout(float(b))
        assert two.success and two.residual < 1e-9 and 0 <= two["theta"] < math.pi / 2
    # theta -> 0 at the lower bound, continuously.
    assert one_popout(G + 1e-9)["theta"] < 1e-3 and two_popout(G + 1e-9)["theta"] < 1e-3


def test_tilt_is_largest_at_the_golden_ratio():
    betas = np.linspace(G, 60, 80)
    for solver in (one_popout, two_popout):
        gammas = [solver(float(b))["gamma"] for b in betas]
        assert np.argmax(gammas) == 0 and np.all(np.diff(gammas) < 0)


def test_stroke_of_three_modules():
    L = 50.0
    full = chain(G, ["111"] * 3, L)[-1][:3, 3]
    folded = chain(G, ["000"] * 3, L)[-1][:3, 3]
    assert np.linalg.norm(full) - np.linalg.norm(folded) == pytest.approx(
        3 * L * (math.tan(math.radians(G)) - folded_state(3, G).height_over_L), abs=1e-9)


@pytest.mark.parametrize("pair", [("111",), ("001", "110"), ("100", "011"), ("010", "101")])
def test_straight_stacks_grow_by_one_over_phi(pair):
    """Section 3.2: 111, or a 1 pop-out then the 2 pop-out of the same phase, stacks straight."""
    top = chain(G, pair)[-1]
    assert np.allclose(top[:3, :3], np.eye(3), atol=1e-12)
    assert np.linalg.norm(top[:3, 3]) == pytest.approx(1 / PHI, abs=1e-12)


def test_length_and_curvature():
    """000 gives the least length per module of the stacks that stay straight
    (000, 111, and same-phase 1 + 2 pop-out pairs); tilted modules are not straight."""
    assert stack_length(G, ["000"]) == pytest.approx(0.2205, abs=5e-5)
    straight = {"000": stack_length(G, ["000"]), "111": stack_length(G, ["111"]),
                "001+110": stack_length(G, ["001", "110"]) / 2}
    assert min(straight, key=straight.get) == "000"
    k = {s: curvature(G, [s]) for s in STATES}
    assert k["000"] == 0 and k["111"] == 0
    assert abs(k["100"]) > abs(k["011"]) > 0  # 1 pop-out bends most, 2 pop-out less


@pytest.mark.parametrize("beta", [G, 32.5, 36.0, 40.0, 45.0, 60.0])
def test_every_facet_keeps_its_edges_in_every_state(beta):
    L = 50.0
    w = L / 2 * math.tan(math.radians(beta))
    leg = L / (2 * math.cos(math.radians(beta)))
    for s in STATES:
        v = module_nodes(beta, s, L)
        lengths = sorted(np.linalg.norm(v[a] - v[b]) for tri in facets(s) for a, b in ((tri[0], tri[1]),
                                                                                      (tri[1], tri[2]),
                                                                                      (tri[2], tri[0])))
        expected = []
        for tri in facets(s):
            for a, b in ((tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0])):
                same_ring = (a < 3 and b < 3) or (a >= 6 and b >= 6) or (3 <= a < 6 and 3 <= b < 6)
                apexes = {a, b} in ({0, 6}, {1, 7}, {2, 8})
                expected.append(L if same_ring else 2 * w if apexes else leg)
        assert np.allclose(lengths, sorted(expected), rtol=1e-9), s
        top = v[6:]
        assert np.allclose(np.linalg.norm(top - np.roll(top, 1, 0), axis=1), L, rtol=1e-9)  # equilateral
        assert np.allclose(top, base_of_next(beta, s, L), atol=1e-9)


@pytest.mark.parametrize("beta", [G, 33.0, 50.0])
def test_states_solved_together_are_each_solved_alone(beta):
    """The rigid module's eight states are one batched iteration, each state stopping
    where its own residual does: a state alone takes the very same steps."""
    from yoshifab.kinematics.module import _solve

    together = _solve(beta, STATES)
    for s in STATES:
        assert np.array_equal(_solve(beta, (s,))[s], together[s]), s


def test_below_the_bound_every_state_says_why():
    """Below the Golden Ratio bound Table 1 has no pop-out states: asking for any
    state of the module is the bound's message (every time, not a cached one)."""
    below = G - 1e-3
    depth = set()
    for s in (*STATES, "001"):
        with pytest.raises(ValueError, match="Golden Ratio bound") as info:
            module_nodes(below, s)
        depth.add(len(_frames(info.value)))
    assert len(depth) == 1  # a fresh error each time, not one whose traceback grows


def _frames(exc):
    out, tb = [], exc.__traceback__
    while tb is not None:
        out.append(tb)
        tb = tb.tb_next
    return out


def base_of_next(beta, state, L):
    from yoshifab.kinematics.table1 import base_triangle

    t = state_transform(beta, state, L)
    return base_triangle(L) @ t[:3, :3].T + t[:3, 3]


def test_chain_composes_and_modules_meet():
    states = ["111", "100", "011", "000", "010"]
    nodes, frames = boom(G, states, 50.0)
    for i in range(len(states) - 1):
        assert np.allclose(nodes[i, 6:], nodes[i + 1, :3], atol=1e-9)  # a module's top is the next one's base
        assert np.allclose(frames[i + 1], frames[i] @ state_transform(G, states[i], 50.0))


def test_configuration_space():
    for m in (1, 2, 3):
        c, r = enumerate_tops(G, m)
        assert len(c) == 8**m
        k = 8**m // 3
        assert np.allclose(c[k], chain(G, sequence(k, m))[-1][:3, 3], atol=1e-12)
    c1, r1 = enumerate_tops(G, 1)
    poses = {tuple(np.round(np.concatenate([c, r.ravel()]), 9)) for c, r in zip(c1, r1)}
    assert len(poses) == 8  # the eight one-module end poses are distinct


def test_gray_code_and_actuation_paths():
    for bits in (3, 6):
        code = gray_code(bits)
        assert len(set(code)) == 2**bits
        assert all(sum(x != y for x, y in zip(a, b)) == 1 for a, b in zip(code, code[1:]))
    paths = shortest_paths("000", "111")
    assert len(paths) == 6 and all(len(p) == 4 for p in paths)
    assert ["000", "001", "011", "111"] in paths and ["000", "100", "110", "111"] in paths  # the paper's two
    path = boom_path(("000", "111"), ("110", "101"))
    assert path[0] == ("000", "111") and path[-1] == ("110", "101") and len(path) == 1 + 3  # Hamming distance 3
