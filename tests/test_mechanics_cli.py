"""``yoshifab mechanics``: the command writes the document it prints, and refuses bad input with the fix."""

from __future__ import annotations

import json

from typer.testing import CliRunner

from yoshifab.cli import app

runner = CliRunner()


def test_stiffness_json_is_the_file(tmp_path):
    r = runner.invoke(app, ["mechanics", "--test", "stiffness", "--states", "111,111,111", "--out", str(tmp_path),
                            "--json"])
    assert r.exit_code == 0, r.output
    printed = json.loads(r.stdout)
    assert printed == json.loads((tmp_path / "mechanics.json").read_text())
    k = printed["states"]["111"]
    assert k["axial_N_per_mm"] > 0 and k["bending_y_N_per_mm"] > 0


def test_bad_input_is_exit_2_with_the_fix(tmp_path):
    for args, word in ((["--test", "tension"], "test"), (["--test", "compression", "--states", "112"], "states"),
                       (["--test", "stiffness", "--set", "n=4"], "beta_deg"),
                       (["--test", "compression", "--compare", str(tmp_path / "none.csv")], "compare")):
        r = runner.invoke(app, ["mechanics", *args, "--out", str(tmp_path / "o")])
        assert r.exit_code == 2, (args, r.output)
        assert word in r.stderr and "fix" in r.stderr, r.stderr
        assert not (tmp_path / "o" / "mechanics.json").exists()


def test_build_mechanics_block_is_the_stiffness_table(tmp_path):
    from yoshifab.mechanics import stiffness
    from yoshifab.params import default_params

    r = runner.invoke(app, ["build", "--mechanics", "--out", str(tmp_path)])
    assert r.exit_code == 0, r.output
    report = json.loads(next(tmp_path.glob("*/report.json")).read_text())
    want = stiffness(default_params())["states"]
    assert report["mechanics"]["states"].keys() == want.keys()
    assert report["mechanics"]["states"]["111"]["axial_N_per_mm"] == want["111"]["axial_N_per_mm"]


def test_sweep_mechanics_columns_are_the_model_at_the_base(tmp_path):
    """The sweep's fast columns (one reduced model, thicknesses as arrays) equal the full linear model
    at the base design, and stiffen with thicker nylon."""
    import pyarrow.parquet as pq

    from yoshifab.mechanics import state_stiffness
    from yoshifab.params import default_params

    r = runner.invoke(app, ["sweep", "--vary", "t1=0.5,0.6,0.8", "--metrics-only", "--mechanics", "--no-charts",
                            "--jobs", "1", "--out", str(tmp_path), "--name", "m"])
    assert r.exit_code == 0, r.output
    rows = {row["t1_mm"]: row for row in pq.read_table(tmp_path / "sweep-m" / "results.parquet").to_pylist()}
    full = state_stiffness(default_params(), "111")
    assert abs(rows[0.6]["k111_axial_N_per_mm"] / full["axial_N_per_mm"] - 1) < 1e-6
    assert rows[0.5]["k111_axial_N_per_mm"] < rows[0.6]["k111_axial_N_per_mm"] < rows[0.8]["k111_axial_N_per_mm"]
    assert rows[0.8]["k111_mass_g"] > rows[0.6]["k111_mass_g"]


def test_sweep_mechanics_needs_metrics_only(tmp_path):
    r = runner.invoke(app, ["sweep", "--vary", "t1=0.5,0.6", "--mechanics", "--out", str(tmp_path)])
    assert r.exit_code == 2 and "metrics-only" in r.stderr


def test_the_model_is_chosen_by_name_with_its_own_fitted_modulus():
    """--model membrane: the sixth round's keywords and its refit modulus on every TPU layer (the
    pure-TPU profile's facets too); an unknown name or a model the linear table is not built on is
    exit 2 with the fix."""
    from yoshifab.mechanics.presets import PRESETS, preset
    from yoshifab.params import default_params, load_profile, make_params

    p = default_params()
    assert preset(p, "bars") == (p, {})
    q, options = preset(p, "membrane")
    assert options == {"resolution": 2, "vertex_web": "membrane", "wall_contact": True, "settle_by": "descent",
                       "facet_contact": True, "facet_onset_mm": 0.1}
    assert preset(p, "membrane", "compression")[1] == {**options, "membrane_floor": True}  # the plates' stroke only
    assert preset(p, "bars", "compression") == (p, {})
    assert q.tpu.youngs_modulus_MPa == PRESETS["membrane"].tpu_E_MPa and q.nylon == p.nylon
    t = make_params(load_profile("table2-tpu"))
    qt, _ = preset(t, "membrane")
    assert qt.tpu.youngs_modulus_MPa == qt.nylon.youngs_modulus_MPa == PRESETS["membrane"].tpu_E_MPa
    for args in (["--test", "compression", "--model", "finest"], ["--test", "stiffness", "--model", "membrane"]):
        r = runner.invoke(app, ["mechanics", *args, "--out", "/nonexistent/o"])
        assert r.exit_code == 2 and "model" in r.stderr and "fix" in r.stderr, r.output
