"""The paper's load tests predicted by the model against the authors' data (tests/data/mechanics/).

The compression runs take ~10-20 s each, so they are marked slow (``pytest -m slow``). The fitted
figure is the TPU's modulus, fitted on the pure-TPU curve's initial stiffness; the nylon + TPU
predictions use it unchanged. The model meets the nylon sample's initial stiffness but misses its first
peak and where it comes (docs/mechanics.md): those tests are strict xfails that say by how much, so a model that meets them turns them red to be
promoted.
"""

from __future__ import annotations

import glob
import json
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest

from yoshifab.mechanics import curves, loadtests
from yoshifab.mechanics.bending import linear_response, rig
from yoshifab.params import default_params, load_profile, make_params

DATA = Path(__file__).parent / "data" / "mechanics"


@lru_cache(maxsize=None)
def measured(name: str) -> dict:
    figs = [curves.summary(c.displacement_mm, c.load_N)
            for c in (curves.read_curve(f) for f in sorted(glob.glob(str(DATA / f"{name}_Test_*.csv"))))]
    return {"k": float(np.mean([f["initial_stiffness_N_per_mm"] for f in figs])),
            "peak": float(np.mean([f["first_limit"]["load_N"] for f in figs])),
            "at": float(np.mean([f["first_limit"]["displacement_mm"] for f in figs]))}


@lru_cache(maxsize=None)
def predicted(profile: str) -> dict:
    return loadtests.compression(make_params(load_profile(profile)), stroke_mm=3.0)


pytestmark = pytest.mark.slow


def test_tpu_only_initial_stiffness_is_the_fitted_one():
    doc, m = predicted("table2-tpu"), measured("TPU_Full_Expand")
    assert doc["initial_stiffness_N_per_mm"] == pytest.approx(m["k"], rel=0.15)


def test_tpu_only_first_peak_within_15_percent():
    doc, m = predicted("table2-tpu"), measured("TPU_Full_Expand")
    assert doc["first_limit"] is not None
    assert doc["first_limit"]["load_N"] == pytest.approx(m["peak"], rel=0.15)


def test_nylon_initial_stiffness_within_25_percent():
    """Met since each crease counts its two TPU walls in series (38.0 against 32.7 N/mm, +16 %)."""
    doc, m = predicted("table2"), measured("Nylon_Full_expand")
    assert doc["initial_stiffness_N_per_mm"] == pytest.approx(m["k"], rel=0.25)


@pytest.mark.xfail(strict=True, reason="model 22.9 N against 54.8 (-58 %): the model's pop-in does not draw on "
                   "the nylon facets' stiffness (its peak is the TPU sample's); it is set by the "
                   "annealing prestress (half of it: 77 N; the half-fold strip rest: 53.9 N, but then the "
                   "pure-TPU 111 does not settle; the crease walls' contact, opt-in, acts only under the default rest: 80.8 N "
                   "at 1.78 mm but 54.1 N/mm; the base round each vertex as a membrane, opt-in, with the walls: 41.1 N at "
                   "1.84 mm, 27.6 N/mm, but the pure-TPU 111 does not settle on it; at resolution 2 52.1 N at "
                   "2.89 mm; with the pure-TPU 111 settled past its branch and E refit on it, every figure in "
                   "tolerance: opt-in, the sixth_round tests below), docs/mechanics.md")
def test_nylon_first_peak_within_25_percent():
    doc, m = predicted("table2"), measured("Nylon_Full_expand")
    assert doc["first_limit"]["load_N"] == pytest.approx(m["peak"], rel=0.25)


@pytest.mark.xfail(strict=True, reason="model 0.69 mm against 2.86 (-76 %); every variant tried "
                   "runs straight to a snap or bifurcation by 1.9 mm (the vertex membrane alone: 25.8 N at 2.15 mm, "
                   "but 12.5 N/mm), docs/mechanics.md")
def test_nylon_first_peak_displacement_within_30_percent():
    doc, m = predicted("table2"), measured("Nylon_Full_expand")
    assert doc["first_limit"]["displacement_mm"] == pytest.approx(m["at"], rel=0.30)


@lru_cache(maxsize=None)
def membrane_walls_resolution_2() -> dict:
    """The sixth round's closest combination (opt-in, docs/mechanics.md): the vertex membrane, the walls'
    contact, resolution 2, on the nylon + TPU sample (~35 s of CPU)."""
    return loadtests.compression(default_params(), stroke_mm=3.0, resolution=2, vertex_web="membrane",
                                 wall_contact=True)


def test_membrane_walls_resolution_2_meets_the_nylon_peak_and_where_it_comes():
    """The first combination in six rounds whose nylon curve has the test's peak: 52.1 N at 2.89 mm
    (measured 54.8 N at 2.86 mm), at the unrefit modulus; the pure-TPU 111 does not settle on it by
    continuation (``test_membrane_walls_resolution_2_does_not_hold_the_pure_tpu_111_by_continuation``)."""
    doc, m = membrane_walls_resolution_2(), measured("Nylon_Full_expand")
    assert doc["model"]["membranes"] == 21 and doc["model"]["stops"] > 0 and doc["model"]["resolution"] == 2
    assert doc["first_limit"]["load_N"] == pytest.approx(m["peak"], rel=0.25)
    assert doc["first_limit"]["displacement_mm"] == pytest.approx(m["at"], rel=0.30)


@pytest.mark.xfail(strict=True, reason="24.4 N/mm against 32.7 (-25.5 %; 24.36 at 0.05 mm steps): the "
                   "membrane with the walls at resolution 2 is just soft of the 25 % band, docs/mechanics.md")
def test_membrane_walls_resolution_2_nylon_initial_stiffness_within_25_percent():
    doc, m = membrane_walls_resolution_2(), measured("Nylon_Full_expand")
    assert doc["initial_stiffness_N_per_mm"] == pytest.approx(m["k"], rel=0.25)


def test_membrane_walls_resolution_2_does_not_hold_the_pure_tpu_111_by_continuation():
    """The pure-TPU 111 (the fitted figure's sample) on that combination: the continuation's symmetric
    branch loses stability at ~57 % of the annealing prestress, for any TPU modulus (all its stiffnesses
    and the prestress scale with it); ``settle_by="descent"`` goes on past it (the tests below)."""
    from yoshifab.errors import GeometryError

    with pytest.raises(GeometryError, match="does not settle"):
        loadtests.compression(make_params(load_profile("table2-tpu")), stroke_mm=3.0, resolution=2,
                              vertex_web="membrane", wall_contact=True)


@lru_cache(maxsize=None)
def sixth_round(profile: str, tpu_E_MPa: float | None = None) -> dict:
    """The sixth round's candidate (opt-in, docs/mechanics.md): the vertex membrane, the walls' contact,
    resolution 2, the prestress settled past the branch by a descent; its curve's figures read by the
    rule the measured ones are (``curves.summary``: the first drop of at least 3 % or 0.5 N), at the TPU
    modulus given (default the profile's). ~30-45 s of CPU each."""
    import dataclasses

    p = make_params(load_profile(profile))
    if tpu_E_MPa is not None:
        p = dataclasses.replace(p, tpu=dataclasses.replace(p.tpu, youngs_modulus_MPa=tpu_E_MPa))
        if p.nylon.name.startswith("TPU"):   # the pure-TPU profile prints extruder 2 in TPU as well
            p = dataclasses.replace(p, nylon=dataclasses.replace(p.nylon, youngs_modulus_MPa=tpu_E_MPa))
    doc = loadtests.compression(p, stroke_mm=3.0, resolution=2, vertex_web="membrane", wall_contact=True,
                                settle_by="descent")
    return curves.summary(doc["curve"]["displacement_mm"], doc["curve"]["load_N"])


def sixth_round_fitted_E() -> float:
    """The one fitted figure refit by the same procedure on the same files: the pure-TPU model is linear
    in E, so E = E0 * k_measured / k_model(E0)."""
    e0 = make_params(load_profile("table2-tpu")).tpu.youngs_modulus_MPa
    return e0 * measured("TPU_Full_Expand")["k"] / sixth_round("table2-tpu")["initial_stiffness_N_per_mm"]


def test_sixth_round_tpu_only_refit_stiffness_and_first_peak():
    e = sixth_round_fitted_E()
    got, m = sixth_round("table2-tpu", e), measured("TPU_Full_Expand")
    assert got["initial_stiffness_N_per_mm"] == pytest.approx(m["k"], rel=0.02)      # the fit, reproduced
    assert got["first_limit"]["load_N"] == pytest.approx(m["peak"], rel=0.15)


def test_sixth_round_nylon_stiffness_first_peak_and_where_with_the_refit_modulus():
    got, m = sixth_round("table2", sixth_round_fitted_E()), measured("Nylon_Full_expand")
    assert got["initial_stiffness_N_per_mm"] == pytest.approx(m["k"], rel=0.25)
    assert got["first_limit"]["load_N"] == pytest.approx(m["peak"], rel=0.25)
    assert got["first_limit"]["displacement_mm"] == pytest.approx(m["at"], rel=0.30)


def test_nylon_sample_is_stiffer_than_the_tpu_one():
    """What the model does get: nylon facets raise the stiffness (measured x1.72)."""
    assert predicted("table2")["initial_stiffness_N_per_mm"] > 1.3 * predicted("table2-tpu")["initial_stiffness_N_per_mm"]


def test_documents_carry_the_names_a_check_reads(tmp_path):
    doc = predicted("table2")
    for k in ("initial_stiffness_N_per_mm", "first_limit", "curve", "snap_throughs", "fitted", "model", "inputs"):
        assert k in doc
    assert len(doc["curve"]["displacement_mm"]) == len(doc["curve"]["load_N"]) > 5
    cmp = loadtests.compare(doc, DATA / "Nylon_Full_expand_Test_1.csv")
    out = loadtests.files(doc, cmp)
    assert set(out) == {"mechanics.json", "curve.csv", "curve.png"}
    back = json.loads(out["mechanics.json"])
    assert back["first_limit"] == doc["first_limit"]
    assert back["compare"]["measured"]["first_limit_load_N"] == pytest.approx(54.8, rel=0.05)
    assert out["curve.png"][:8] == b"\x89PNG\r\n\x1a\n"
    f = tmp_path / "curve.csv"
    f.write_bytes(out["curve.csv"])
    assert curves.read_curve(f).load_N[-1] == pytest.approx(doc["curve"]["load_N"][-1], rel=1e-5)


@pytest.mark.parametrize("side", ["valley", "vertex"])
def test_bending_load_point_stiffness_orders_the_centre_states(side):
    """The issue's bar: 000 < 2 pop-out < 111 on both load sides (the ring fixture on the simply
    supported 5-module sample; the 2 pop-out loaded on its folded rhombus or on the opposite vertex)."""
    p = default_params()
    k = {s: linear_response(rig(p, s, side))["load_point_stiffness_N_per_mm"]
         for s in ("000", "110", "111")}
    assert k["000"] < k["110"] < k["111"]


@pytest.mark.slow
def test_bending_two_popout_on_a_vertex_snaps_through():
    """The paper: the 2 pop-out state loaded on a vertex snaps through (its popped facets, compressed
    on the loaded side, buckle in). ~300 arcs to the limit (about 30 s)."""
    doc = loadtests.bending(default_params(), "110", "vertex", deflection_mm=4.0, max_steps=400)
    assert doc["snap_throughs"], doc["stopped"]
    assert doc["load_point_stiffness_N_per_mm"] > 0
    assert doc["first_limit"]["load_N"] > 5.0
    ma = doc["moment_angle"]
    assert len(ma["angle_rad"]) == len(ma["moment_Nmm"]) == len(doc["curve"]["load_N"])
    assert doc["snap_throughs"][0]["moment_Nmm"] == pytest.approx(doc["snap_throughs"][0]["load_N"]
                                                                  * doc["span_mm"] / 4)


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="on the valley the model's 2 pop-out reaches a limit at 5.8 N "
                   "(223 N mm, 3.3 deg; a 0.35 N ripple, the 111 module next to the folded rhombus popping "
                   "in), below the vertex's 11.0 N: the paper's valley curve is close to linear. The folded "
                   "facets' contact (facet_contact=True) lifts it to 6.5-7.4 N but does not remove it, and "
                   "at the layer stack's stiffness the path cannot be followed past its onset (docs)")
def test_bending_two_popout_on_a_valley_stays_near_linear():
    doc = loadtests.bending(default_params(), "110", "valley", deflection_mm=4.0, max_steps=400)
    assert not doc["snap_throughs"] and doc["first_limit"] is None


def test_stiffness_table_has_every_state():
    doc = loadtests.stiffness(default_params())
    assert sorted(doc["states"]) == [f"{i:03b}" for i in range(8)]
    assert doc["states"]["111"]["axial_N_per_mm"] > doc["states"]["000"]["axial_N_per_mm"]


def test_the_membrane_model_carries_the_modulus_refit_on_it():
    """``yoshifab mechanics --model membrane`` runs the sixth round's candidate at its own fit of the one
    figure: the preset's modulus is the refit this file makes (same procedure, same files)."""
    from yoshifab.mechanics.presets import PRESETS, preset

    assert PRESETS["membrane"].tpu_E_MPa == pytest.approx(sixth_round_fitted_E(), rel=0.005)
    p, options = preset(default_params(), "membrane")
    assert options == {"resolution": 2, "vertex_web": "membrane", "wall_contact": True, "settle_by": "descent",
                       "facet_contact": True, "facet_onset_mm": 0.1}


@lru_cache(maxsize=None)
def candidate_with_pair_floor(profile: str) -> dict:
    """The membrane preset with the floor on its vertex membrane's pairs (web8, ``membrane_floor=True``),
    3 mm (~25-30 s of CPU each)."""
    from yoshifab.mechanics.presets import preset

    p, kw = preset(make_params(load_profile(profile)), "membrane")
    return loadtests.compression(p, stroke_mm=3.0, membrane_floor=True, **kw)


def test_the_candidate_with_the_pair_floor_keeps_the_nylon_tolerances_and_follows_the_stroke():
    """With its pairs floored the nylon stroke is followed to 3 mm (the preset stops at 2.81) and its
    first peak moves up and later (64.3 N at 2.24 mm, against 62.4 at 2.13), still inside the bars."""
    doc, m = candidate_with_pair_floor("table2"), measured("Nylon_Full_expand")
    got = curves.summary(doc["curve"]["displacement_mm"], doc["curve"]["load_N"])
    assert doc["stopped"] is None and doc["reached_mm"] == pytest.approx(3.0)
    assert got["initial_stiffness_N_per_mm"] == pytest.approx(m["k"], rel=0.25)
    assert got["first_limit"]["load_N"] == pytest.approx(m["peak"], rel=0.25)
    assert got["first_limit"]["displacement_mm"] == pytest.approx(m["at"], rel=0.30)
    assert got["first_limit"]["load_N"] > 63.0 and got["first_limit"]["displacement_mm"] > 2.2


def test_the_candidate_with_the_pair_floor_keeps_the_pure_tpu_fit():
    """The pure-TPU sample's pairs stay above their floor to 3 mm: the fitted modulus holds unchanged."""
    doc, m = candidate_with_pair_floor("table2-tpu"), measured("TPU_Full_Expand")
    got = curves.summary(doc["curve"]["displacement_mm"], doc["curve"]["load_N"])
    assert got["initial_stiffness_N_per_mm"] == pytest.approx(m["k"], rel=0.02)
    assert got["first_limit"]["load_N"] == pytest.approx(m["peak"], rel=0.15)
