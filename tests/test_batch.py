"""Metrics-only sweeps as array math (batch.py, sweep_batches.py) give the per-case rows."""

import math

import numpy as np
import pyarrow.parquet as pq
import pytest

from yoshifab.sweeps import batches as sb
from yoshifab.sweeps.tables import finish_batches
from yoshifab.bench.suite import row_differences
from yoshifab.kinematics.hinge import strip_fold, strip_folds
from yoshifab.kinematics.popout import one_popout, one_popout_gamma
from yoshifab.params import GOLDEN_BETA_DEG
from yoshifab.sweeps.cases import base_profile as make_params_profile
from yoshifab.sweeps.percase import run

MERGED = make_params_profile("table2", {})


def _random_cases(seed: int, count: int) -> list[dict]:
    """Designs across the space, refused ones and odd spellings among them."""
    rng = np.random.default_rng(seed)
    betas = list(np.round(rng.uniform(28, 62, 14), 3)) + ["golden", GOLDEN_BETA_DEG, "31.72"]
    out = []
    for _ in range(count):
        c = {"beta_deg": betas[rng.integers(len(betas))], "length_mm": float(np.round(rng.uniform(8, 95), 2)),
             "d1_mm": float(np.round(rng.uniform(0.2, 2.6), 2)), "d2_mm": float(np.round(rng.uniform(0.2, 2.6), 2)),
             "d3_mm": float(np.round(rng.uniform(0.15, 1.1), 2)),
             "t1_mm": float(rng.choice([0.3, 0.4, 0.6, 0.65, 0.8, 1.2])),
             "modules": int(rng.integers(1, 40)), "r1_mm": float(np.round(rng.uniform(0.4, 2.2), 2)),
             "r2_mm": float(np.round(rng.uniform(0.4, 2.2), 2)),
             "seam_overlap_mm": float(np.round(rng.uniform(0.3, 5.5), 2))}
        roll = rng.random()
        if roll < 0.06:
            c["n"] = int(rng.choice([4, 5]))
        elif roll < 0.12:
            c["allow_non_metastable"] = "true"
        elif roll < 0.15:
            c["length_mm"] = "-3"       # out of its bound
        elif roll < 0.17:
            c["d1_mm"] = "wide"        # not a number
        elif roll < 0.20:
            c["hinge_safety_factor"] = float(rng.choice([1.0, 20.0]))
        out.append(c)
    return out


def _differ(got: list[dict], ref: list[dict]) -> list[str]:
    return row_differences(got, ref)[0]


@pytest.mark.parametrize("seed", [1, 2])
def test_rows_equal_the_per_case_path(tmp_path, seed):
    cases = _random_cases(seed, 150)
    ref = run(cases, MERGED, tmp_path / "one", jobs=1, progress=False)
    done = sb.run(sb.Cases.listed(cases), MERGED, tmp_path / "arr", jobs=1, progress=False, batch=64)
    got = sb.rows(tmp_path / "arr")
    assert [r["case"] for r in got] == list(range(len(cases)))
    bad = _differ(got, ref)
    assert not bad, bad[:10]
    statuses = {r["status"] for r in ref}
    assert {"pass", "warn", "fail", "invalid"} <= statuses  # the suite reaches every verdict
    assert done["slow"] < len(cases) / 4  # most run as arrays


def test_a_grid_runs_as_arrays_and_its_keys_are_the_case_keys(tmp_path):
    from yoshifab.sweeps.cases import case_key

    axes = {"beta_deg": ["31.8", "36", "golden"], "length_mm": [40, 50.0], "t1_mm": [0.6, 0.65]}
    cases = sb.Cases.grid(axes)
    done = sb.run(cases, MERGED, tmp_path, jobs=1, progress=False)
    got = sb.rows(tmp_path)
    assert done["slow"] == 0 and len(got) == 12
    assert [r["key"] for r in got] == [case_key(MERGED, c, True) for c in cases.dicts(0, 12)]
    ref = run(cases.dicts(0, 12), MERGED, tmp_path / "ref", jobs=1, progress=False)
    assert not _differ(got, ref)


def test_a_killed_batched_sweep_resumes_by_batch(tmp_path):
    cases = sb.Cases.grid({"beta_deg": list(np.round(np.linspace(32, 44, 9), 3)), "length_mm": [30, 45, 60, 75]})
    folder = tmp_path / "sw"
    first = sb.run(cases, MERGED, folder, jobs=1, progress=False, batch=8, stop_after=2)
    assert first["count"] == 16
    kept = {f.name: f.read_bytes() for f in sb.batch_files(folder)}
    broken = sb.batch_file(folder, 16, 24)
    broken.write_bytes(b"PAR1 torn")  # a batch cut short by the kill
    done = sb.run(cases, MERGED, folder, jobs=2, progress=False, batch=8)
    assert done["count"] == 36 and done["batches"] == 5
    assert all(sb.batch_file(folder, 0, 8).parent.joinpath(n).read_bytes() == b for n, b in kept.items())
    rows = sb.rows(folder)
    assert [r["case"] for r in rows] == list(range(36))
    stamps = {f.name: f.stat().st_mtime_ns for f in sb.batch_files(folder)}
    again = sb.run(cases, MERGED, folder, jobs=1, progress=False, batch=8)  # nothing left to do
    assert again["count"] == 36 and {f.name: f.stat().st_mtime_ns for f in sb.batch_files(folder)} == stamps


def test_the_table_streams_from_the_batches(tmp_path):
    cases = sb.Cases.grid({"beta_deg": [32, 36, 40, 44], "d1_mm": [0.5, 1.0, 1.5]})
    work = tmp_path / ".w"
    sb.run(cases, MERGED, work, jobs=1, progress=False, batch=5)
    paths = {p.name: p for p in finish_batches(work, tmp_path / "out", ["beta_deg", "d1_mm"])}
    t = pq.read_table(paths["results.parquet"])
    assert t.column("case").to_pylist() == list(range(12))
    lines = paths["results.csv"].read_text().splitlines()
    assert lines[0].startswith("case,key,status,reasons") and len(lines) == 13
    assert t.column("d1_mm").to_pylist() == [0.5, 1.0, 1.5] * 4
    assert not work.exists() and (tmp_path / "out" / "batches").is_dir()


def test_vectorized_strip_folds_equal_the_scalar_model():
    rng = np.random.default_rng(7)
    for _ in range(60):
        d, d3, t1, t2, t3 = rng.uniform(0.3, 2.5), rng.uniform(0.2, 1.0), rng.uniform(0.2, 1.2), \
            rng.uniform(0.1, 0.4), rng.uniform(0.2, 0.8)
        rho = float(rng.choice([0.0, rng.uniform(1, 179)]))
        want = strip_fold(d, d3, t1, t2, t3, rho)
        clear, squash = strip_folds(d, d3, t1, t2, t3, rho)
        assert float(clear) == pytest.approx(want.nylon_clearance_mm, abs=1e-12)
        assert float(squash) == pytest.approx(want.wall_squash_mm, abs=1e-12)


def test_vectorized_tilt_equals_the_scalar_bisection():
    betas = np.r_[GOLDEN_BETA_DEG, np.linspace(31.8, 59.9, 40)]
    got = one_popout_gamma(betas)
    want = [one_popout(float(b))["gamma"] for b in betas]
    assert np.max(np.abs(got - want)) < 1e-12
    assert math.degrees(got[0]) == pytest.approx(41.81, abs=0.01)  # the paper's tilt at the bound


def test_cases_the_arrays_do_not_cover_run_one_by_one(tmp_path):
    """A printer key is not a design field: those cases take the per-case path, rows the same."""
    cases = [{"printer.nozzle_mm": 0.4, "beta_deg": 32.0}, {"printer.nozzle_mm": 0.8, "beta_deg": 36.0},
             {"printer.nozzle_mm": 9.0}]
    ref = run(cases, MERGED, tmp_path / "one", jobs=1, progress=False)
    done = sb.run(sb.Cases.listed(cases), MERGED, tmp_path / "arr", jobs=1, progress=False)
    got = sb.rows(tmp_path / "arr")
    assert done["slow"] == 3 and [r["status"] for r in got][2] == "invalid"  # nozzle 9 mm is out of bound
    assert not _differ(got, ref)
    assert "thickness.features" in got[1]["reasons"]  # d3 = 0.5 mm under a 0.8 mm nozzle
    from yoshifab.sweeps.cases import case_key

    listed = [{"tpu.density_g_cm3": 1.3, "beta_deg": 33.0}, {"beta_deg": 34.0}, {"tpu.density_g_cm3": 1.1}]
    c = sb.Cases.listed(listed)  # a case leaving a key out takes the base's value, in its hash too
    assert sb.CaseKeys(MERGED, c, True).of(c, 0, 3) == [case_key(MERGED, x, True) for x in listed]


def test_a_design_the_arrays_break_on_is_an_error_row_as_per_case(tmp_path):
    """beta = 89.9999 deg: the rigid module of a pop-out state does not close (GeometryError in the
    fold model); the batch falls back to run_case, whose row says so, and the sweep goes on."""
    cases = [{"beta_deg": 89.9999, "seam_overlap_mm": 1.5}, {"beta_deg": 36.0}, {"beta_deg": 89.9999}]
    ref = run(cases, MERGED, tmp_path / "one", jobs=1, progress=False)
    sb.run(sb.Cases.listed(cases), MERGED, tmp_path / "arr", jobs=1, progress=False)
    got = sb.rows(tmp_path / "arr")
    assert [r["status"] for r in ref] == ["error", "pass", "invalid"]  # the third: refused before any fold
    assert "GeometryError" in got[0]["reasons"]
    assert not _differ(got, ref)


def test_label_areas_over_arrays_are_names_area_to_the_bit():
    """The labels' heights decided over arrays, names_area run once per distinct (modules, heights):
    each case's area is the per-case one exactly, on facets across the range and next to where a
    name stops fitting (small L and beta, where the 5/4/3 mm heights switch), modules of one, two
    and three digits."""
    from yoshifab.labels import names_area
    from yoshifab.params import make_params
    from yoshifab.sweeps import arrays

    base = make_params(MERGED)
    rng = np.random.default_rng(5)
    n = 400
    L = np.r_[np.round(rng.uniform(8, 95, n), 2), np.linspace(14, 26, 200)]
    beta = np.r_[rng.uniform(30, 62, n), np.full(200, 31.72)]
    w = L / 2 * np.tan(np.radians(beta))
    m = np.r_[rng.choice([1, 3, 9, 10, 28, 99, 100, 140], n), np.full(200, 12)]
    d = {"labels": np.ones(len(L), bool), "n": np.full(len(L), 3), "t2_mm": np.full(len(L), base.t2_mm),
         "length_mm": L, "modules": m}
    got = arrays._labels_area(base, d, {"w": w})
    want = np.array([names_area(float(a), float(b), base.printer.nozzle_mm, int(k)) for a, b, k in zip(L, w, m)])
    assert np.array_equal(got, want)
    assert (want == 0).any() and len(np.unique(want[n:])) >= 3  # names that fit no height, and switches


def test_a_small_sweep_runs_here_a_larger_on_the_pool(tmp_path, monkeypatch):
    """The runner's choice (batches.estimated_s against POOL_MIN_S): 15 cases of 5 betas without
    worker processes, whatever --jobs; the 798-case beta sweep of issue 28 on the pool, in 8 even
    batches; the rows the same either way."""
    from yoshifab.sweeps import batches

    small = sb.Cases.grid({"beta_deg": [32, 33, 34, 35, 36], "length_mm": [40, 50, 60]})
    big = sb.Cases.grid({"beta_deg": [round(31.72 + 0.05 * i, 2) for i in range(266)], "length_mm": [40, 50, 60]})
    assert batches.estimated_s(small) < batches.POOL_MIN_S < batches.estimated_s(big)
    assert batches.batch_size(big.count) == 100  # 8 batches: two workers get 4 each
    kinds = []
    real = batches.open_executor

    def spy(kind, jobs, scheduler):
        kinds.append(kind)
        return real(kind, jobs, scheduler)

    monkeypatch.setattr(batches, "open_executor", spy)
    sb.run(small, MERGED, tmp_path / "here", jobs=2, progress=False)
    monkeypatch.setattr(batches, "POOL_MIN_S", 0.0)
    sb.run(small, MERGED, tmp_path / "pool", jobs=2, progress=False)
    assert kinds == ["serial", "process"]
    assert _differ(sb.rows(tmp_path / "here"), sb.rows(tmp_path / "pool")) == []


def test_meanwhile_runs_once_the_batches_are_handed_out():
    """as_finished calls ``started`` after every task is submitted (a fork pool's workers exist
    by then, so a thread it starts is not forked into them), before any result is read."""
    from yoshifab.sweeps.executors import as_finished

    log = []

    class Pool:
        def submit(self, fn, task):
            from concurrent.futures import Future

            log.append(("submit", task))
            f = Future()
            f.set_result(fn(task))
            return f

    out = list(as_finished(Pool(), lambda t: t * 2, [1, 2, 3], lambda: log.append("started")))
    assert sorted(out) == [2, 4, 6] and log == [("submit", 1), ("submit", 2), ("submit", 3), "started"]
    log.clear()
    assert list(as_finished(None, lambda t: log.append(t) or t, [1, 2], lambda: log.append("started"))) == [1, 2]
    assert log == ["started", 1, 2]


def test_batches_evaluated_together_are_the_batches_evaluated_apart(tmp_path, monkeypatch):
    """A task of consecutive batches (one call to the array math) writes each batch's own file,
    with the rows a task per batch writes (random designs, refused ones among them); a pool of
    two splits a sweep's batches into two tasks."""
    cases = sb.Cases.listed(_random_cases(3, 90))
    together = sb.run(cases, MERGED, tmp_path / "together", jobs=1, progress=False, batch=16)
    assert sb.batches_per_task(16, 6, 1) == 6 and sb.batches_per_task(16, 6, 2) == 3
    assert sb.batches_per_task(sb.BATCH, 6, 1) == 1 and sb.batches_per_task(5000, 8, 2) == 3  # within BATCH cases
    monkeypatch.setattr(sb, "batches_per_task", lambda batch, todo, workers: 1)
    apart = sb.run(cases, MERGED, tmp_path / "apart", jobs=1, progress=False, batch=16)
    assert together == apart and together["batches"] == 6
    assert [f.name for f in sb.batch_files(tmp_path / "together")] == [f.name for f in sb.batch_files(tmp_path / "apart")]
    assert _differ(sb.rows(tmp_path / "together"), sb.rows(tmp_path / "apart")) == []
    runs = sb.tasks(MERGED, cases, [(0, 16), (16, 32), (48, 64), (64, 80)], False, 3)
    assert [(t[2], t[1].count, t[4]) for t in runs] == [(0, 32, [16, 32]), (48, 32, [16, 32])]  # gaps split tasks


def test_the_progress_bar_is_for_a_terminal_and_a_long_sweep(monkeypatch):
    import io

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    small = sb.Cases.grid({"beta_deg": [32, 33, 34], "length_mm": [40, 50]})
    big = sb.Cases.grid({"beta_deg": [round(31.72 + 0.01 * i, 2) for i in range(1200)], "length_mm": [40, 50, 60]})
    assert sb.estimated_s(small) < sb.PROGRESS_MIN_S <= sb.estimated_s(big)
    monkeypatch.setattr("sys.stdout", Terminal())
    assert not sb.shows_progress(small) and sb.shows_progress(big)
    monkeypatch.setattr("sys.stdout", io.StringIO())  # a pipe or a file: never
    assert not sb.shows_progress(big)
