"""The annealing prestress: where each part's energy sits, and how the crease strips' rest angles are taken.

One module (a couple of seconds per relaxation), so these run with the fast suite. They hold the two
findings docs/mechanics.md reports: in the kinematic 111 every printed crease is flat (the folds are in
the facets), and the folded model's inclined strips are turned over, which the default rest inherits.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pytest

from yoshifab.errors import ParamError
from yoshifab.mechanics.elements import internal
from yoshifab.mechanics.model import build
from yoshifab.mechanics.prestress import annealed_rest, crease_folds, deploy
from yoshifab.params import default_params


@lru_cache(maxsize=None)
def deployed(strip_rest: str):
    return deploy(default_params(modules=1), ("111",), strip_rest=strip_rest)


def wrap(a):
    return np.pi - np.mod(np.pi - np.asarray(a), 2 * np.pi)


def test_group_energies_sum_to_the_models_energy():
    dep = deployed("folded")
    parts = dep.boom.energy_by_group(dep.u)
    assert sum(parts.values()) == pytest.approx(internal(dep.boom.model, dep.u)[0], rel=1e-12)
    # The prestress sits in the crease strips' hinges (they were turned from their 000 rest), not in
    # the panels, which keep the deployed state's rest.
    strips = parts["strip_inclined.hinge"] + parts["strip_horizontal.hinge"]
    assert strips > 0.5 * sum(parts.values())
    assert parts["panel.hinge"] < 0.05 * strips


def test_in_the_kinematic_111_every_crease_is_flat():
    """All of 111's folding is along the popped rhombi's vertical diagonals, through the facets."""
    folds = crease_folds(deployed("folded"))
    for kind in ("inclined", "horizontal"):
        assert np.abs(folds[kind]["kinematic_deg"]).max() < 6.0
        assert np.abs(folds[kind]["rest_deg"]).min() > 130.0  # 000 folds them far (139 and 142 deg)


def test_half_fold_rest_turns_each_strip_edge_by_half_its_panels_fold():
    p = default_params(modules=1)
    boom, folded = build(p, ("111",)), build(p, ("000",))
    rest = annealed_rest(boom, folded.model.hinge_rest)
    start, f000 = boom.model.hinge_rest, folded.model.hinge_rest
    folds = crease_folds(deployed("half-fold"))
    for kind, flipped in (("inclined", True), ("horizontal", False)):
        # every segment's two edges: their turns sum to the folded state's fold and are equal halves
        assert np.allclose(np.abs(folds[kind]["rest_deg"]), {"inclined": 139.2, "horizontal": 142.2}[kind], atol=0.5)
        hinges = boom.groups["strip_" + kind][1]
        edge = hinges[boom.panel_node[boom.model.hinges[hinges, 0]] & ~boom.panel_node[boom.model.hinges[hinges, 3]]]
        off = np.abs(wrap(f000[edge] - rest[edge]))
        # the folded model's own edge angle is the half fold, or (a strip turned over) 180 deg from it
        assert np.allclose(off, np.pi if flipped else 0.0, atol=0.05), kind
    others = np.setdiff1d(np.arange(len(start)), boom.groups["strip"][1])
    assert np.array_equal(rest[others], start[others])


def test_the_default_rest_folds_the_inclined_creases_the_wrong_way():
    """With the folded model's turned-over strips as rest, the relaxed 111's inclined creases fold
    against their 000 fold; with the half-fold rest they fold with it (docs/mechanics.md)."""
    for strip_rest, sign in (("folded", -1.0), ("half-fold", 1.0)):
        f = crease_folds(deployed(strip_rest))["inclined"]
        big = np.abs(f["relaxed_deg"]) > 10.0
        assert big.mean() > 0.9
        assert np.all(np.sign(f["relaxed_deg"][big]) == sign * np.sign(f["rest_deg"][big])), strip_rest


def test_unknown_strip_rest_is_a_param_error():
    with pytest.raises(ParamError, match="strip_rest"):
        deploy(default_params(modules=1), ("111",), strip_rest="flat")


def test_the_walls_stop_the_default_rests_wrong_way_folds_at_their_contact():
    """With the walls' stops (``wall_contact``) each stop's fold is its crease's (``crease_folds``, the
    sign towards the walls); the default rest drives the inclined creases towards their walls, which
    now hold them within ~1 deg past d1 / h = 57.3 deg (62-73 deg without); the half-fold rest folds
    them away from the walls and is unchanged by them."""
    from yoshifab.mechanics.elements import stop_folds

    p = default_params(modules=1)
    for strip_rest in ("folded", "half-fold"):
        dep = deploy(p, ("111",), strip_rest=strip_rest, wall_contact=True)
        m = dep.boom.model
        phi = np.degrees(stop_folds(m, m.x0 + dep.u.reshape(-1, 3)))
        folds = crease_folds(dep)
        both = np.concatenate([folds["inclined"]["relaxed_deg"], folds["horizontal"]["relaxed_deg"]])
        assert np.allclose(np.sort(np.abs(phi)), np.sort(np.abs(both)), atol=1e-9)
        inclined = folds["inclined"]["relaxed_deg"]
        if strip_rest == "folded":
            assert np.all(np.abs(inclined) > 56.0) and np.all(np.abs(inclined) < 57.3 + 1.5)
            assert phi.max() > 57.3  # the inclined stops are pressed
        else:
            bare = crease_folds(deployed("half-fold"))["inclined"]["relaxed_deg"]
            assert np.allclose(inclined, bare, atol=1e-6)
            assert np.all(phi < np.degrees(m.stop_angle))  # no stop is touched
