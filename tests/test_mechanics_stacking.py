"""The folded module's stacked height (``mechanics.stacking``) against a hand count of its layers."""

from __future__ import annotations

import pytest

from yoshifab.mechanics import stacking
from yoshifab.mechanics.model import build
from yoshifab.params import default_params, load_profile, make_params


def test_a_folded_module_piles_four_layers_by_hand_count():
    """Seen along the axis, a 000 module's top triangle lies over its base triangle and its mid
    triangle is the base turned half a turn (a hexagram). Each row holds a facet on the base (or top)
    triangle's edge and a rhombus facet on the mid triangle's, which overlap over the hexagram's
    centre: 2 a row, and the upper row is the lower's mirror across the mid plane: 2 x 2 = 4."""
    for beta in (31.7175, 35.0, 45.0, 60.0):
        assert stacking.plan_layers(beta) == 4


def test_the_stacked_height_is_the_layers_times_the_sheet():
    """Default design: t3 + t1 + t2 = 0.4 + 0.6 + 0.2 = 1.2 mm a layer, 4 layers: 4.8 mm, under the
    kinematic 000 height (11.03 mm, the model's own); the pure-TPU sample has the same sheet."""
    s = stacking.stacked(default_params())
    assert (s.layers, s.layer_mm, s.height_mm) == (4, pytest.approx(1.2), pytest.approx(4.8))
    assert s.row_mm == pytest.approx(2.4)  # each row piles half: its mid ring 2.4 mm off its ring
    one = build(default_params(modules=1), ("000",))
    assert s.kinematic_mm == pytest.approx(one.height_mm, rel=1e-9)
    assert s.kinematic_mm == pytest.approx(11.026, abs=1e-3)
    assert stacking.stacked(make_params(load_profile("table2-tpu"))).height_mm == pytest.approx(4.8)
    thick = stacking.stacked(default_params(t1=1.0, t3=0.5))
    assert thick.height_mm == pytest.approx(4 * (0.5 + 1.0 + 0.2))


def test_a_folded_boom_is_pressed_below_its_kinematic_height_by_its_elements():
    """The compression's stack stops a module at its layers (4.8 mm), not at 11.03: a folded
    (000,000,000) boom pressed 2 mm shortens by the plate's travel, every module below its
    kinematic height, none near its stack, and the load is the elements' (a few N/mm, not the
    penalty's 5000 N/mm a module)."""
    from yoshifab.mechanics import loadtests

    doc = loadtests.compression(default_params(), states=("000",) * 3, stroke_mm=2.0, steps=8)
    assert doc["model"]["stacked_height_mm"] == pytest.approx(4.8) and doc["model"]["stacked_layers"] == 4
    start, end = doc["module_heights_mm"][0], doc["module_heights_mm"][-1]
    assert sum(start) - sum(end) == pytest.approx(2.0, abs=1e-6)
    kinematic = doc["model"]["folded_height_mm"]
    assert all(h < kinematic - 0.3 for h in end) and all(h > 4.8 + 3.0 for h in end)
    assert doc["folded_at_mm"] == 0.0
    load = doc["curve"]["load_N"][-1]
    assert 1.0 < load / 2.0 < 20.0
