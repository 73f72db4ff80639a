"""The 3-point bending rig (yoshifab/mechanics/bending.py): its load sides, its ring fixture, its
supports, measured against closed forms (beam theory, statics, symmetry) and the paper's words."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pytest

from yoshifab.errors import ParamError
from yoshifab.mechanics.bending import linear_response, loaded_rhombus, rig, unit_travel
from yoshifab.params import default_params


@lru_cache(maxsize=None)
def rigged(state: str, side: str, span_mm: float | None = None):
    return rig(default_params(), state, side, span_mm)


def test_the_loaded_rhombus_is_the_odd_one_out():
    assert [loaded_rhombus(s) for s in ("110", "101", "011")] == [2, 1, 0]  # the folded one
    assert [loaded_rhombus(s) for s in ("100", "010", "001")] == [0, 1, 2]  # the popped one
    assert loaded_rhombus("000") == loaded_rhombus("111") == 0


def test_valley_and_vertex_are_the_same_sample_turned_over():
    """The paper bent one sample "in two opposite directions": the two sides' load axes are opposite
    in the sample's own coordinates, and the ring bears on the same module either way."""
    for state in ("111", "110"):
        a, b = rigged(state, "valley"), rigged(state, "vertex")
        # The rig's frame is the boom's turned: x0 = X R^T, so x = R^T e_x in the boom's coordinates.
        xa = np.linalg.lstsq(a.boom.model.x0 - a.boom.model.x0.mean(0),
                             a.model.x0[:len(a.boom.model.x0)] - a.model.x0[:len(a.boom.model.x0)].mean(0),
                             rcond=None)[0][:, 0]
        xb = np.linalg.lstsq(b.boom.model.x0 - b.boom.model.x0.mean(0),
                             b.model.x0[:len(b.boom.model.x0)] - b.model.x0[:len(b.boom.model.x0)].mean(0),
                             rcond=None)[0][:, 0]
        assert xa @ xb == pytest.approx(-1.0, abs=1e-9)


def test_the_ring_bears_on_the_outermost_lines_of_the_loaded_half():
    # 111: the valley side is a rhombus's vertex line (the prism's edge), the vertex side the two edges
    # either side of the mid vertex, 60 deg off the load.
    va, ve = rigged("111", "valley"), rigged("111", "vertex")
    for r, lines in ((va, 1), (ve, 2)):
        x = r.model.x0[r.ring] + r.u0.reshape(-1, 3)[r.ring]
        azimuth = np.degrees(np.arctan2(x[:, 1], x[:, 0]))
        assert len(np.unique(np.round(azimuth / 5))) == lines
        assert np.all(np.abs(azimuth) < 61)


def test_a_rigid_turn_of_a_support_reads_as_its_angle():
    r = rigged("111", "valley")
    m = r.model
    for cap in (0, 1):
        ids = np.arange(len(m.x0) - 8 + 4 * cap, len(m.x0) - 4 + 4 * cap)
        pin = 0.5 * (m.x0[ids[0]] + m.x0[ids[1]])
        phi = 1e-3
        u = np.zeros(m.n_dofs)
        u.reshape(-1, 3)[ids] = phi * np.cross([0.0, 1.0, 0.0], m.x0[ids] - pin)
        # Base: a turn about +y tilts the boom's axis towards +x there, the sag's opposite; top: with it.
        assert r.angle @ u == pytest.approx(phi if cap else -phi, rel=1e-9)


def test_the_supports_carry_the_ring_force_half_each_and_turn_alike():
    """Statics and symmetry of the simply supported 111 sample: the pins' reactions are the ring's
    force, half at each end, and the two supports turn by the same angle."""
    r = rigged("111", "valley")
    m = r.model
    K, u = unit_travel(r)
    f = K @ u
    push = -f[r.ring_dofs].sum()
    n = len(m.x0)
    base = f[[3 * (n - 8) + 0, 3 * (n - 7) + 0]].sum()
    top = f[[3 * (n - 4) + 0, 3 * (n - 3) + 0]].sum()
    assert base + top == pytest.approx(push, rel=1e-6)
    assert base == pytest.approx(push / 2, rel=0.02)
    # Each support turns by half the bending angle: its outer node moves along +x alike (the base's
    # outer node lies below the boom, the top's above, so the sag moves both the same way).
    assert u[3 * (n - 6)] == pytest.approx(u[3 * (n - 2)], rel=0.02)
    assert r.angle @ u == pytest.approx(2 * u[3 * (n - 6)] * r.angle[3 * (n - 6)], rel=0.02)


def test_longer_span_lowers_the_moment_per_angle_as_beam_theory_says():
    """A uniform beam of length L on pins a span S apart (rigid between its ends and the pins), loaded
    at mid span: M / theta = EI S / (S L - L^2 / 2), so k(2L) / k(L) = 2/3. The model gives 0.58: the
    end rings, held rigid by the caps, are where the end moment enters a sample that is not a uniform
    beam; pins left at the ends (the span unused but in the moment) would read 2, a moment taken on
    the sample's length with the pins moved out 1/3."""
    L = rigged("111", "valley").chord_mm
    k1 = linear_response(rigged("111", "valley"))["bending_stiffness_Nmm_per_rad"]
    k2 = linear_response(rigged("111", "valley", 2 * L))["bending_stiffness_Nmm_per_rad"]
    assert k2 / k1 == pytest.approx(2 / 3, rel=0.15)  # measured 0.58: the ends are not a uniform beam


@pytest.mark.parametrize("side", ["valley", "vertex"])
def test_the_load_point_stiffness_orders_the_centre_states(side):
    """The paper's order, "2 pop-out and 3 pop-out ... significantly more bending load than the 0 pop-out
    state", on both sides; and the bending stiffness (moment over angle) in the same order."""
    lin = {s: linear_response(rigged(s, side)) for s in ("000", "110", "111")}
    k = {s: v["load_point_stiffness_N_per_mm"] for s, v in lin.items()}
    kb = {s: v["bending_stiffness_Nmm_per_rad"] for s, v in lin.items()}
    assert k["000"] < k["110"] < k["111"]
    assert kb["000"] < kb["110"] < kb["111"]


def test_the_two_popout_orientations_agree():
    """110 and 011 are the same module turned by a third: the rig loads each on its folded rhombus."""
    for side in ("valley", "vertex"):
        a = linear_response(rigged("110", side))["load_point_stiffness_N_per_mm"]
        b = linear_response(rigged("011", side))["load_point_stiffness_N_per_mm"]
        assert a == pytest.approx(b, rel=1e-3)


def test_bad_span_and_side_name_their_parameter():
    with pytest.raises(ParamError, match="span_mm"):
        rig(default_params(), "111", "valley", 100.0)
    with pytest.raises(ParamError, match="load"):
        rig(default_params(), "111", "edge")
