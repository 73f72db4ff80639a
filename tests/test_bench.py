"""`yoshifab bench --quick`: every chart and a table of real measurements."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from yoshifab.cli import app


def test_quick_bench(tmp_path):
    r = CliRunner().invoke(app, ["bench", "--quick", "--out", str(tmp_path)])
    assert r.exit_code == 0, r.output
    res = json.loads((tmp_path / "bench.json").read_text())
    for name in ("tessellation.png", "methods.png", "solver.png", "scaling.png", "bench.csv"):
        assert (tmp_path / name).stat().st_size > 1000
    t = res["tessellation"]
    tol = [row["chord_tol_mm"] for row in t]
    assert tol == sorted(tol, reverse=True)
    # Finer tolerance: smaller measured error, more triangles; the error stays within the tolerance.
    assert np.all(np.diff([row["radial_error_mm"] for row in t]) < 0)
    assert np.all(np.diff([row["area_error"] for row in t]) < 0)
    assert np.all(np.diff([row["triangles"] for row in t]) > 0)
    assert all(row["radial_error_mm"] <= row["chord_tol_mm"] + 1e-6 for row in t)
    stack = next(m for m in res["methods"] if m["method"] == "stack")
    assert stack["watertight_cases"] == stack["cases"] and stack["volume_error_max"] < 1e-6
    assert all(s["steps_1"] > 0 for s in res["solver"]) and res["solver"][-1]["err_1"] < 1e-13
    assert [row["modules"] for row in res["scaling"]] == [1, 3] and all(row["whole_s"] > 0 for row in res["scaling"])
    names = {b["budget"] for b in res["budgets"]}
    assert "geometry, 3 modules (s)" in names and "sweep full builds (cases/s)" in names
    assert "whole build, 28 modules in 4 segments (s)" in names
    assert 0 < res["startup_s"] < 5
    # the planner's panel: errors measured against a reference, chain-made targets found
    plan = res["plan"]
    assert (tmp_path / "plan.png").stat().st_size > 1000
    for suite in (plan["small"], plan["big"]):
        errs = [w["median_err"] for w in suite["widths"]]
        assert all(e >= 0 for e in errs) and suite["targets"] >= 3
    assert plan["small"]["reference"] == "exact optimum" and plan["recovery"]["max_error_L"] < 1e-6
    assert "plan, 28 modules, default (s)" in names
    assert {"whole sweep, 798-case beta x L metrics-only (s)", "whole sweep, 798-case beta x L metrics-only, "
            "--no-charts (s)"} <= names  # issue 28's beta sweep, the whole command with and without charts
    # the speed issue's figures: the floor measured against the build, where the time goes, sweep throughput
    fl, whole = res["floor"], res["whole"]
    assert fl["modules"] == 36 and fl["floor_s"] > 0 and fl["ratio"] == fl["yoshifab_s"] / fl["floor_s"]
    assert set(whole["runs_s"]) == {"import floor", "10 modules", "3 modules", "36 modules", "floor, 36 modules",
                                    "28 modules in 4 segments"}
    assert all(len(v) == whole["repeat"] and min(v) > 0 for v in whole["runs_s"].values())
    by_name = {b["budget"]: b["measured"] for b in res["budgets"]}
    assert by_name["whole build, 36 modules (s)"] == whole["whole_s"]["36 modules"] == fl["yoshifab_s"]
    # issue 28's fixed cost: the 10-module build less the import floor, from the same rounds
    assert by_name["build's fixed cost above the import floor, 10 modules (s)"] == pytest.approx(
        whole["whole_s"]["10 modules"] - whole["whole_s"]["import floor"], abs=1e-12)
    assert all(set(r["stages_s"]) >= {"regions", "solids", "checks", "3mf"} for r in res["scaling"])
    # the B-rep peer of the 10-module sheet (build123d, where installed) against our whole build, taken in turn
    peer = next(b for b in res["budgets"] if b["budget"].startswith("B-rep peer"))
    assert peer["measured"] is None and "not installed" in peer["note"] or peer["measured"] > 1 and peer["target"] == 20
    execs = {(r["executor"], r["workers"]) for r in res["sweep"]}
    assert {("process", 2), ("dask", 2), ("serial", 1)} <= execs and all(r["running"] > 0 for r in res["sweep"])
    for name in ("stages.png", "sweep.png"):
        assert (tmp_path / name).stat().st_size > 1000
