"""``yoshifab bench``: speed against accuracy, measured, with the project's budgets.

Every point is measured here (medians of repeats); nothing is estimated.
Charts (PNG) and a table (JSON and CSV) go to ``OUT/``:

* tessellation: chord tolerance -> triangles, build time, file size, and the
  hole error measured on the written STL (sectioned, against true circles);
* methods: the stack and CSG solids -> time, volume error, and how many of a
  set of hard cases each writes watertight;
* solver: tolerance -> bisection steps, time, tilt error;
* scaling: whole-command time and peak memory from 1 to 100 modules, fitted;
* plan: beam width -> search time and error against the exact optimum
  (m <= 7, proven by branch and bound) and the best found (m = 28) (bench/plan.py);
* whole builds: the budgets' commands and the plain-script floor, taken in
  turn (interleaved) so that they share the machine's moods;
* budgets: the targets beside the measurements, and a B-rep CAD build of the
  same 10-module sheet (build123d, if installed) as the peer, taken in turn with ours.
"""

from __future__ import annotations

import csv
import io
import json
import math
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from ..export.png import figure_png, pyplot
from .processes import in_turn, whole_process, yoshifab

#: The project's targets (the build and sweep issues; the speed issue's 0.4 / 0.6 s and ratio 2).
BUDGETS = {
    "whole build, 3 modules (s)": ("le", 0.4), "whole build, 36 modules (s)": ("le", 0.6),
    "whole build / floor, 36 modules (ratio)": ("le", 2.0),
    "whole build, 28 modules in 4 segments (s)": ("le", 1.5),
    # issue 28: a small build at the speed of start-up (0.32 s whole, about 2x the 0.15 s import floor)
    "whole build, 10 modules, one sheet (s)": ("le", 0.32),
    "build's fixed cost above the import floor, 10 modules (s)": ("le", 0.17),
    "geometry, 3 modules (s)": ("le", 0.06), "geometry, 36 modules (s)": ("le", 0.3),
    "sweep metrics-only, one core (cases/s)": ("ge", 20000.0), "sweep metrics-only, 2 workers (cases/s)": ("ge", 20000.0),
    "sweep full builds (cases/s)": ("ge", 5.0),
    "whole sweep, 798-case beta x L metrics-only (s)": ("le", 1.2),
    "whole sweep, 798-case beta x L metrics-only, --no-charts (s)": ("le", 0.6),
    "Dask / process pool, metrics-only (ratio)": ("ge", 0.8), "Dask / process pool, full build (ratio)": ("ge", 0.8),
    "plan, 28 modules, default (s)": ("le", 0.2), "plan, 28 modules, --quality (s)": ("le", 2.0),
    "plan, 28 modules, search at the default width (CPU s)": ("le", 0.3),
    "plan, chain-made 28-module target recovered, search (s)": ("le", 0.1),
    "plan, m <= 5 plan above the exhaustive optimum (% RMS)": ("le", 0.5),
}
#: Issue 28's beta sweep (266 betas x 3 lengths), as a user types it.
SWEEP_798 = ["sweep", "--vary", "beta=31.72:45:0.05", "--vary", "length=40,50,60", "--metrics-only"]
#: The import floor, as the issue times it: the imports a build cannot do without, and nothing else.
IMPORT_FLOOR = [sys.executable, "-c", "import numpy, shapely, manifold3d"]
#: The printer's resolutions, marked on the tessellation chart (mm).
RESOLUTION = {"nozzle 0.4": 0.4, "layer 0.1": 0.1, "XY step 0.0125": 0.0125}

def _sweeps_798(tmp: str, repeat: int) -> dict[str, dict]:
    """Issue 28's 798-case beta x L sweep, with its charts and ``--no-charts``, and the import floor,
    taken in turn ``repeat`` times (after one unmeasured run of each): each sweep's median wall and CPU
    time and its wall as a multiple of the floor's in the same rounds (the machine's mood apart)."""
    commands = {extra: yoshifab(*SWEEP_798, *extra.split(", ")[1:], "--out", tmp, "--name", f"b798{i}")
                for i, extra in enumerate(("", ", --no-charts"))}
    cpu: dict = {}
    runs = in_turn({**commands, "floor": IMPORT_FLOOR}, repeat, cpu)
    floor = statistics.median(runs["floor"])
    return {k: {"s": statistics.median(runs[k]), "cpu_s": statistics.median(cpu[k]), "floor_s": floor,
                "x_floor": statistics.median(runs[k]) / floor} for k in commands}


def median_time(fn, repeat):
    runs = []
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        runs.append(time.perf_counter() - t)
    return statistics.median(runs), out


def tessellation(tols, modules: int, repeat: int) -> list[dict]:
    from ..bodies import mesh_section
    from ..export.stl import read_stl
    from ..pipeline import build
    from ..params import default_params

    rows = []
    for tol in tols:
        p = default_params(chord_tol=tol, modules=modules)
        dt, b = median_time(lambda: build(p), repeat)
        v, t = read_stl(b.files[f"{b.name}-tpu.stl"])
        sec = mesh_section(v, t, p.t3_mm / 2)
        rings = [np.asarray(r.coords)[:-1] for g in getattr(sec, "geoms", [sec]) for r in g.interiors]
        radial, area = [], []
        for x, y, d in b.pattern.holes:
            ring = min(rings, key=lambda c: np.hypot(*(c.mean(0) - (x, y))))
            pts = np.vstack([ring, (ring + np.roll(ring, -1, 0)) / 2])  # corners and chord midpoints
            radial.append(np.max(np.abs(np.hypot(pts[:, 0] - x, pts[:, 1] - y) - d / 2)))
            a = 0.5 * abs(np.dot(ring[:, 0], np.roll(ring[:, 1], -1)) - np.dot(ring[:, 1], np.roll(ring[:, 0], -1)))
            area.append(abs(a - math.pi * d * d / 4) / (math.pi * d * d / 4))
        rows.append({"chord_tol_mm": tol, "triangles": sum(b.report["derived"]["triangles"].values()),
                     "build_s": dt, "file_kb": sum(len(x) for x in b.files.values()) / 1024,
                     "radial_error_mm": float(np.max(radial)), "area_error": float(np.max(area))})
    return rows


HARD = {"default": {}, "n4 beta40": {"n": 4, "beta_deg": 40.0}, "beta 32": {"beta_deg": 32.0},
        "holes cut walls": {"r1": 2.0, "r2": 2.0}, "thin walls": {"d3": 0.05, "d1": 1.9, "d2": 2.4},
        "L 8": {"length": 8.0, "d1": 0.5, "d2": 0.5, "d3": 0.2, "r1": 0.3, "r2": 0.2, "seam_overlap_mm": 1.0},
        "n6 m5": {"n": 6, "modules": 5}, "beta 44": {"beta_deg": 44.0}}


def methods(repeat: int, cases=HARD) -> list[dict]:
    from ..pipeline import build
    from ..params import default_params

    rows = []
    for method in ("stack", "csg"):
        ok, errors, times = 0, [], []
        for over in cases.values():
            p = default_params(**over)
            dt, b = median_time(lambda: build(p, method=method), repeat)
            times.append(b.report["timings_s"]["solids"])
            ok += b.ok
            plan = {k: sum(r.area * (z1 - z0) for z0, z1, r in v) for k, v in b.regions.layers(p).items()}
            errors.append(max(abs(b.report["derived"]["volume_mm3"][k] - plan[k]) / plan[k] for k in plan))
        rows.append({"method": method, "solids_s_median": statistics.median(times),
                     "volume_error_max": float(max(errors)), "watertight_cases": ok, "cases": len(cases)})
    return rows


def solver(beta_deg: float = 36.0) -> list[dict]:
    from ..kinematics import one_popout, two_popout

    ref1, ref2 = one_popout(beta_deg, 1e-16), two_popout(beta_deg, 1e-16)
    rows = []
    for e in range(2, 16):
        tol = 10.0 ** -e
        t1, s1 = median_time(lambda: one_popout(beta_deg, tol), 11)
        t2, s2 = median_time(lambda: two_popout(beta_deg, tol), 11)
        rows.append({"tol": tol, "steps_1": s1.iterations, "us_1": t1 * 1e6, "err_1": abs(s1["gamma"] - ref1["gamma"]),
                     "steps_2": s2.iterations, "us_2": t2 * 1e6, "err_2": abs(s2["gamma"] - ref2["gamma"])})
    return rows


def scaling(modules_list, repeat: int, tmp: str) -> list[dict]:
    """Whole command, peak memory and the report's time per stage (of the last run) per length."""
    rows = []
    exe = yoshifab("build", "--out", tmp, "--segments", "1")  # one sheet, any length
    for m in modules_list:
        dt, rss = whole_process([*exe, "--modules", str(m), "--name", f"scale-{m}"], repeat)
        stages = json.loads((Path(tmp) / f"scale-{m}" / "report.json").read_text())["timings_s"]
        rows.append({"modules": m, "facets": 12 * m, "whole_s": dt, "peak_rss_mib": rss, "stages_s": stages})
    return rows


def _floor_script() -> Path:
    return Path(__file__).with_name("floor.py")


def whole_builds(repeat: int, tmp: str) -> dict:
    """The budgets' whole commands and the floor, interleaved ``repeat`` times, medians:
    ``yoshifab build`` of 3, 10 and 36 modules (one sheet), the plain numpy + shapely floor
    (floor.py) for the 36-module solids, the import floor (``python -c "import numpy,
    shapely, manifold3d"``) and the 28-module boom in 4 segments. On
    2 noisy cores one command's runs in a row move with the machine; runs taken
    in turn share its moods, so the figures (and yoshifab / floor) are comparable."""
    import importlib.util

    from ..params import default_params
    from ..pipeline import build

    spec = importlib.util.spec_from_file_location("yoshifab_floor", _floor_script())
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    b = build(default_params(modules=36), patterns=False)
    slabs = Path(tmp) / "slabs-36.npz"
    mod.dump(b.regions.layers(b.params), slabs)
    exe = yoshifab("build", "--out", tmp)
    commands = {"import floor": IMPORT_FLOOR,
                "10 modules": [*exe, "--segments", "1", "--modules", "10"],
                "3 modules": [*exe, "--segments", "1", "--modules", "3"],
                "36 modules": [*exe, "--segments", "1", "--modules", "36"],
                "floor, 36 modules": [sys.executable, str(_floor_script()), str(slabs), str(Path(tmp) / "floor")],
                "28 modules in 4 segments": [*exe, "--modules", "28"]}
    cpu: dict = {}
    runs = in_turn(commands, repeat, cpu)
    whole = {k: statistics.median(v) for k, v in runs.items()}
    return {"repeat": repeat, "whole_s": whole, "runs_s": runs,
            "cpu_s": {k: statistics.median(v) for k, v in cpu.items()},
            "floor": {"modules": 36, "yoshifab_s": whole["36 modules"], "floor_s": whole["floor, 36 modules"],
                      "ratio": whole["36 modules"] / whole["floor, 36 modules"]}}


def sweep_rate(cases, metrics_only, jobs, executor="process", chunk=None):
    """One sweep's throughput. Metrics-only cases (a ``sweeps.cases.Cases``) run as array
    math in batches of ``chunk`` cases; full builds (a list) run case by case in chunks."""
    from ..sweeps import batches as sb
    from ..sweeps.cases import base_profile
    from ..sweeps.percase import run

    merged = base_profile("table2", {})
    with tempfile.TemporaryDirectory() as tmp:
        tm = {}
        if metrics_only:
            done = sb.run(cases, merged, Path(tmp), jobs=jobs, executor=executor, progress=False, timings=tm,
                          batch=chunk)
            count, ok = done["count"], sum(v for k, v in done["counts"].items() if k in ("pass", "warn", "fail"))
        else:
            rows = run(cases, merged, Path(tmp), metrics_only=False, jobs=jobs, executor=executor,
                       progress=False, timings=tm, chunk=chunk)
            count, ok = len(rows), sum(r["status"] in ("pass", "warn", "fail") for r in rows)
    return {"running": count / tm["run_s"], "whole": count / (tm["run_s"] + tm["startup_s"]),
            "startup_s": tm["startup_s"], "ok": ok}


#: Batch sizes the sweep panel scans (cases per worker task; the default is sweeps.batches.BATCH).
BATCHES = (1024, 4096, 16384, 65536)


def sweep_scan(metrics, full, batches=BATCHES, quick: bool = False):
    """Every executor and worker count over the batch sizes on the metrics-only cases (array
    math); the full builds case by case in automatic chunks. ``quick`` leaves out one Dask
    worker (a cluster's start-up a run)."""
    import importlib.util

    from ..sweeps.batches import BATCH

    rows = []
    have_dask = importlib.util.find_spec("dask") is not None and importlib.util.find_spec("distributed") is not None
    configs = [("serial", 1), ("process", 2)] + ([("dask", 2)] + ([] if quick else [("dask", 1)]) if have_dask else [])
    for executor, jobs in configs:  # Dask is optional: pip install '.[sweep]'
        for size in batches:
            rows.append({"depth": "metrics-only", "executor": executor, "workers": jobs,
                         "chunk": "auto" if size == BATCH else size, "batch": size, "cases": metrics.count,
                         **sweep_rate(metrics, True, jobs, "process" if executor == "serial" else executor, size)})
        if executor != "serial" and jobs == 2:
            rows.append({"depth": "full build", "executor": executor, "workers": 2, "chunk": "auto", "batch": None,
                         "cases": len(full), **sweep_rate(full, False, 2, executor)})
    return rows


def dask_ratio(metrics, full, rounds: int = 3) -> dict:
    """Dask against the process pool, 2 workers, default batch / automatic chunks: the two
    interleaved ``rounds`` times (the machine is noisy), the median of the ratios (running)."""
    out = {}
    for depth, cases, metrics_only in (("metrics-only", metrics, True), ("full build", full, False)):
        ratios = []
        for _ in range(rounds):
            pool = sweep_rate(cases, metrics_only, 2, "process")["running"]
            ratios.append(sweep_rate(cases, metrics_only, 2, "dask")["running"] / pool)
        out[depth] = {"median": statistics.median(ratios), "ratios": ratios}
    return out


def sweep_chart(rows):
    plt = pyplot()

    fig, ax = plt.subplots(figsize=(7, 4.4), dpi=100)
    styles = {("serial", 1): ("k:", "one core, no pool"), ("process", 2): ("o-", "process pool, 2 workers"),
              ("dask", 1): ("s--", "Dask LocalCluster, 1 worker"), ("dask", 2): ("s-", "Dask LocalCluster, 2 workers")}
    for (executor, jobs), (style, label) in styles.items():
        pts = [r for r in rows if r["depth"] == "metrics-only" and r["executor"] == executor and r["workers"] == jobs]
        if pts:
            ax.loglog([r["batch"] for r in pts], [r["running"] for r in pts], style, label=label)
    ax.set_xlabel("cases per batch (a worker's task)")
    ax.set_ylabel("metrics-only cases/s (running)")
    ax.set_title(f"sweep throughput against batch size ({rows[0]['cases']} cases, array math)", fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def sweep_cases(count: int, full: int):
    """About ``count`` metrics-only cases on a beta x L x d1 x t1 grid, as a designer sweeps
    (a ``sweeps.cases.Cases``), and ``full`` betas to build."""
    from ..sweeps.cases import Cases
    from ..sweeps.cases import grid

    side = max(2, int(round((count / 100) ** 0.5)))
    metrics = Cases.grid({"beta_deg": list(np.linspace(31.72, 44, side).round(4)),
                          "length_mm": list(np.linspace(30, 90, side).round(3)),
                          "d1_mm": list(np.linspace(0.8, 1.7, 10).round(3)),
                          "t1_mm": list(np.linspace(0.4, 1.3, 10).round(3))})
    return metrics, grid({"beta_deg": list(np.linspace(31.72, 44, full).round(4))})


def _geometry(modules: int, repeat: int) -> float:
    from ..pipeline import build
    from ..params import default_params

    p = default_params(modules=modules)
    runs = [build(p).report["timings_s"] for _ in range(repeat)]
    return statistics.median(r["layout"] + r["regions"] + r["solids"] for r in runs)


def plan_panel(quick: bool) -> dict:
    """The planner's trade (a smaller run of benchmarks/bench_plan.py) and its budgets' figures."""
    from . import plan as B
    from ..kinematics import plan as P

    widths = (16, P.BEAM, 256) if quick else (16, 64, P.BEAM, 256, 1024, 4096)
    return {"small": B.trade((5,) if quick else (5, 6, 7), 3 if quick else 4, widths),
            "big": B.trade((28,), 3 if quick else 6, widths),
            "recovery": B.recovery(28, 3 if quick else 10),
            "default": B.whole(28, 3 if quick else 6, P.BEAM),
            "quality": B.whole(28, 3 if quick else 6, P.QUALITY_BEAM),
            "beam_plans": B.beam_plans((4,) if quick else (4, 5), 3 if quick else 4)}


def budgets(quick: bool, repeat: int, tmp: str, whole: dict, plan: dict, sweep_rows: list[dict],
            ratios: dict) -> list[dict]:
    from ..kinematics.plan import BEAM

    measured = {"plan, 28 modules, default (s)": plan["default"]["median_s"],
                "plan, 28 modules, --quality (s)": plan["quality"]["median_s"],
                "plan, 28 modules, search at the default width (CPU s)": next(
                    w["median_s"] for w in plan["big"]["widths"] if w["width"] == BEAM),
                "plan, chain-made 28-module target recovered, search (s)": plan["recovery"]["max_s"],
                "plan, m <= 5 plan above the exhaustive optimum (% RMS)": 100 * plan["beam_plans"]["worst_err"]}
    for m in (3, 36):  # one sheet (--segments 1), as the budget was set
        measured[f"whole build, {m} modules (s)"] = whole["whole_s"][f"{m} modules"]
        measured[f"geometry, {m} modules (s)"] = _geometry(m, repeat)
    # the paper's meter-scale boom: 4 bed-sized segments and every output
    measured["whole build, 28 modules in 4 segments (s)"] = whole["whole_s"]["28 modules in 4 segments"]
    measured["whole build / floor, 36 modules (ratio)"] = whole["floor"]["ratio"]
    # the fixed cost: the whole 10-module command less the bare imports of numpy, shapely and manifold3d
    # (both taken in the same interleaved rounds)
    measured["whole build, 10 modules, one sheet (s)"] = whole["whole_s"]["10 modules"]
    measured["build's fixed cost above the import floor, 10 modules (s)"] = (whole["whole_s"]["10 modules"]
                                                                           - whole["whole_s"]["import floor"])
    # the sweep budgets: the scan's process pool, 2 workers, chunks sized automatically, start-up included
    pick = {(r["depth"], r["executor"]): r for r in sweep_rows if r["chunk"] == "auto"}
    measured["sweep metrics-only, one core (cases/s)"] = pick[("metrics-only", "serial")]["running"]
    measured["sweep metrics-only, 2 workers (cases/s)"] = pick[("metrics-only", "process")]["whole"]
    measured["sweep full builds (cases/s)"] = pick[("full build", "process")]["whole"]
    # beside each whole command: its multiple of the import floor taken in the same rounds, and its CPU
    # time (a slow machine moves the floor too; a slow command does not)
    notes = {}
    floor = whole["whole_s"]["import floor"]
    for k, m in (("whole build, 3 modules (s)", "3 modules"), ("whole build, 36 modules (s)", "36 modules"),
                 ("whole build, 28 modules in 4 segments (s)", "28 modules in 4 segments"),
                 ("whole build, 10 modules, one sheet (s)", "10 modules")):
        notes[k] = (f"{whole['whole_s'][m] / floor:.2f}x the import floor ({floor:.3f} s) in the same rounds; "
                    f"CPU {whole['cpu_s'][m]:.3f} s")
    # the beta sweep a designer runs, the whole command, with its charts and without taken in turn
    for extra, t in _sweeps_798(tmp, repeat).items():
        k = f"whole sweep, 798-case beta x L metrics-only{extra} (s)"
        measured[k] = t["s"]
        notes[k] = (f"{t['x_floor']:.2f}x the import floor ({t['floor_s']:.3f} s) in the same rounds; "
                    f"CPU {t['cpu_s']:.3f} s")
    for depth, r in ratios.items():  # interleaved runs (dask_ratio): one scan's pair is noise on 2 cores
        measured[f"Dask / process pool, {depth} (ratio)"] = r["median"]
    rows = []
    for k, (op, target) in BUDGETS.items():
        if k not in measured:  # Dask not installed: nothing to compare
            continue
        v = measured[k]
        rows.append({"budget": k, "target": target, "measured": v, "met": v <= target if op == "le" else v >= target,
                     **({"note": notes[k]} if k in notes else {})})
    try:
        import build123d  # noqa: F401
    except ImportError:
        rows.append({"budget": "B-rep peer (build123d)", "target": None, "measured": None, "met": None,
                     "note": "build123d not installed: pip install -e '.[bench]' (or pip install build123d)"})
    else:
        r = peer(1 if quick else 3, tmp)
        k = "B-rep peer / yoshifab build, 10 modules, one sheet (ratio)"
        rows.append({"budget": k, "target": PEER_RATIO, "measured": r["ratio"], "met": r["ratio"] >= PEER_RATIO,
                     "note": f"build123d/OCCT {r['peer_s']:.1f} s, yoshifab {r['ours_s']:.2f} s (medians of "
                             f"{len(r['pairs'])} pairs taken in turn; the ratio the pairs' median)"})
    return rows


#: Issue 28: the whole 10-module build at least this many times faster than the B-rep script of the same sheet.
PEER_RATIO = 20.0


def peer(pairs: int, tmp: str) -> dict:
    """The B-rep peer (build123d/OCCT, ``bench/peer_brep.py``) of the 10-module sheet and ``yoshifab
    build`` of it, each a whole process, taken in turn ``pairs`` times (after one unmeasured run of
    each): their medians and the median of the pairs' ratios (peer / yoshifab)."""
    ours = yoshifab("build", "--segments", "1", "--modules", "10", "--out", tmp)
    theirs = [sys.executable, "-m", "yoshifab.bench.peer_brep", "10", tmp]
    t = in_turn({"ours": ours, "theirs": theirs}, pairs)
    runs = list(zip(t["ours"], t["theirs"]))
    return {"pairs": runs, "ours_s": statistics.median(a for a, _ in runs),
            "peer_s": statistics.median(b for _, b in runs), "ratio": statistics.median(b / a for a, b in runs)}


def startup(repeat: int) -> float:
    return whole_process([sys.executable, "-c", "import yoshifab.cli"], repeat)[0]


def _charts(res: dict) -> dict[str, bytes]:
    plt = pyplot()

    out = {}
    t = res["tessellation"]
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2), dpi=100)
    tol = [r["chord_tol_mm"] for r in t]
    ax[0].loglog(tol, [r["radial_error_mm"] for r in t], "o-", label="hole radius error (measured), mm")
    ax[0].loglog(tol, [r["area_error"] for r in t], "s-", label="hole area error (relative)")
    for name, v in RESOLUTION.items():
        ax[0].axhline(v, ls=":", c="grey")
        ax[0].text(tol[0], v * 1.1, name, fontsize=7, color="grey")
    ax[0].axvline(0.01, c="tab:red", lw=1)
    ax[0].text(0.01, ax[0].get_ylim()[0] * 2, " default", color="tab:red", fontsize=8)
    ax[0].set_xlabel("chord tolerance, mm")
    ax[0].invert_xaxis()
    ax[0].legend(fontsize=7)
    ax[0].set_title("accuracy")
    ax[1].semilogx(tol, [r["triangles"] for r in t], "o-", label="triangles")
    ax[1].set_xlabel("chord tolerance, mm")
    ax[1].set_ylabel("triangles")
    ax[1].invert_xaxis()
    a2 = ax[1].twinx()
    a2.semilogx(tol, [r["build_s"] for r in t], "k--", label="build s")
    a2.set_ylabel("build time, s")
    ax[1].set_title("cost")
    fig.tight_layout()
    out["tessellation.png"] = figure_png(fig)
    s = res["scaling"]
    fig, ax = plt.subplots(figsize=(6, 4.2), dpi=100)
    f = np.array([r["facets"] for r in s])
    w = np.array([r["whole_s"] for r in s])
    ax.plot(f, w, "o", label="whole build, s")
    if len(f) > 1:
        k, c = np.polyfit(f, w, 1)
        ax.plot(f, k * f + c, "-", label=f"fit: {k * 1e3:.2f} ms/facet + {c:.2f} s")
    a2 = ax.twinx()
    a2.plot(f, [r["peak_rss_mib"] for r in s], "s", c="tab:orange", label="peak RSS, MiB")
    a2.set_ylabel("MiB")
    ax.set_xlabel("facets (12 per module)")
    ax.set_ylabel("s")
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title("scaling")
    out["scaling.png"] = figure_png(fig)
    m = res["methods"]
    fig, ax = plt.subplots(figsize=(6, 4.2), dpi=100)
    for r in m:  # watertight_cases counts builds with no failing check (b.ok), the README's words
        ax.scatter(r["solids_s_median"], max(r["volume_error_max"], 1e-16), s=60,
                   label=f"{r['method']}: {r['watertight_cases']}/{r['cases']} hard cases with no failing check")
    ax.set_yscale("log")
    errs = [max(r["volume_error_max"], 1e-16) for r in m]
    ax.set_ylim(min(errs) / 4, max(errs) * 4)  # at least a decade: labelled decades, not crowded minor ticks
    from matplotlib.ticker import NullFormatter

    ax.yaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("solids time, median s")
    ax.set_ylabel("max relative volume error (mesh vs plan)")
    ax.legend(fontsize=8)
    ax.set_title("solid-making methods on the hard cases" + (" (quick run)" if res.get("quick") else ""))
    fig.subplots_adjust(left=0.2, right=0.97, bottom=0.13, top=0.91)  # room for "4.5x10^-7" tick labels
    out["methods.png"] = figure_png(fig)
    sv = res["solver"]
    fig, ax = plt.subplots(figsize=(6, 4.2), dpi=100)
    ax.loglog([r["tol"] for r in sv], [max(r["err_1"], 1e-17) for r in sv], "o-", label="1 pop-out tilt error, rad")
    ax.loglog([r["tol"] for r in sv], [max(r["err_2"], 1e-17) for r in sv], "s-", label="2 pop-out tilt error, rad")
    ax.invert_xaxis()
    ax.set_xlabel("solver tolerance")
    ax.legend(fontsize=8)
    ax.set_title("kinematics solver (steps: log2(width/tol))")
    out["solver.png"] = figure_png(fig)
    from .plan import chart

    out["plan.png"] = figure_png(chart(res["plan"]["small"], res["plan"]["big"]))
    out["stages.png"] = figure_png(stages_chart(res["scaling"]))
    out["sweep.png"] = figure_png(sweep_chart(res["sweep"]))
    return out


#: The report's stages, in the order a build runs them.
STAGES = ("layout", "regions", "solids", "checks", "stl", "3mf", "pattern")


def stages_chart(rows: list[dict]):
    """The whole command's time per stage, stacked, per boom length (the rest: start-up, files, CLI)."""
    plt = pyplot()

    fig, ax = plt.subplots(figsize=(7, 4.4), dpi=100)
    x = np.arange(len(rows))
    bottom = np.zeros(len(rows))
    for stage in STAGES:
        h = np.array([r["stages_s"].get(stage, 0.0) for r in rows])
        ax.bar(x, h, bottom=bottom, label=stage)
        bottom += h
    rest = np.array([r["whole_s"] for r in rows]) - bottom
    ax.bar(x, rest, bottom=bottom, color="lightgrey", label="start-up, writing, the rest")
    ax.set_xticks(x, [str(r["modules"]) for r in rows])
    ax.set_xlabel("modules (one sheet)")
    ax.set_ylabel("s (whole yoshifab build command)")
    ax.set_title("where a build's time goes")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    return fig


def run_bench(out: Path, quick: bool = False) -> dict:
    from ..export.write import write_files

    repeat = 1 if quick else 5
    with tempfile.TemporaryDirectory() as tmp:
        res = {"quick": quick, "startup_s": startup(3 if quick else 7)}
        tols = [0.5, 0.05, 0.005, 5e-4] if quick else [0.5, 0.2, 0.1, 0.05, 0.02, 0.01, 0.005, 0.002, 1e-3, 5e-4, 1e-4]
        res["tessellation"] = tessellation(tols, 1 if quick else 3, repeat)
        res["methods"] = methods(1 if quick else 3, dict(list(HARD.items())[:3]) if quick else HARD)
        res["solver"] = solver()
        res["scaling"] = scaling([1, 3] if quick else [1, 3, 10, 36, 100], 1 if quick else 3, tmp)
        res["plan"] = plan_panel(quick)
        res["whole"] = whole_builds(1 if quick else 7, tmp)
        res["floor"] = res["whole"]["floor"]
        cases = sweep_cases(4000 if quick else 200_000, 6 if quick else 20)
        res["sweep"] = sweep_scan(*cases, batches=(1024, 16384) if quick else BATCHES, quick=quick)
        res["dask_ratio"] = dask_ratio(*cases, rounds=1 if quick else 3) if any(
            r["executor"] == "dask" for r in res["sweep"]) else {}
        res["budgets"] = budgets(quick, 1 if quick else 3, tmp, res["whole"], res["plan"], res["sweep"],
                                 res["dask_ratio"])
    table = io.StringIO()
    w = csv.writer(table, lineterminator="\n")
    w.writerow(["section", "key", "value"])
    for section in ("tessellation", "methods", "solver", "scaling", "sweep", "budgets"):
        for i, row in enumerate(res[section]):
            for k, v in row.items():
                w.writerow([section, f"{i}.{k}", v])
    files = {"bench.json": (json.dumps(res, indent=1) + "\n").encode(), "bench.csv": table.getvalue().encode(),
             **_charts(res)}
    write_files(out, files)
    return res


def row_differences(got: list[dict], ref: list[dict], rtol: float = 1e-9) -> tuple[list[str], float]:
    """Where two sweeps' rows differ, case by case (floats beyond ``rtol`` relative, the rest
    exactly; timings aside), and the largest relative difference of any float."""
    from ..sweeps.record import TIMING

    notes, worst = [], 0.0
    for a, b in zip(got, ref):
        for k, y in b.items():
            x = a.get(k)
            if k in TIMING:
                continue
            if isinstance(x, float) and isinstance(y, float):
                rel = abs(x - y) / max(1.0, abs(y))
                worst = max(worst, rel)
                same = rel <= rtol
            else:
                same = x == y
            if not same:
                notes.append(f"case {b['case']} {k}: arrays {x!r}, per case {y!r}")
    if len(got) != len(ref):
        notes.append(f"case count: arrays {len(got)}, per case {len(ref)}")
    return notes, worst


def sweep_agreement(count: int, seed: int = 0) -> dict:
    """Array math against the per-case path on ``count`` random cases across the design space
    (refused ones among them): rows that differ (beyond 1e-9 relative) and the largest difference."""
    from ..sweeps import batches as sb
    from ..sweeps.cases import base_profile
    from ..sweeps.percase import run

    rng = np.random.default_rng(seed)
    betas = list(np.round(rng.uniform(30, 60, 24), 3)) + ["golden"]
    cases = [{"beta_deg": betas[rng.integers(len(betas))], "length_mm": float(np.round(rng.uniform(8, 95), 2)),
              "d1_mm": float(np.round(rng.uniform(0.2, 2.6), 2)), "d2_mm": float(np.round(rng.uniform(0.2, 2.6), 2)),
              "d3_mm": float(np.round(rng.uniform(0.15, 1.1), 2)), "t1_mm": float(rng.choice([0.4, 0.6, 0.65, 1.2])),
              "modules": int(rng.integers(1, 40)), "seam_overlap_mm": float(np.round(rng.uniform(0.3, 5.5), 2))}
             for _ in range(count)]
    merged = base_profile("table2", {})
    with tempfile.TemporaryDirectory() as tmp:
        ref = run(cases, merged, Path(tmp) / "one", jobs=1, progress=False)
        done = sb.run(sb.Cases.listed(cases), merged, Path(tmp) / "arr", jobs=1, progress=False)
        got = sb.rows(Path(tmp) / "arr")
    notes, worst = row_differences(got, ref)
    differ = len({n.split(" ")[1] for n in notes})
    statuses: dict = {}
    for r in ref:
        statuses[r["status"]] = statuses.get(r["status"], 0) + 1
    return {"cases": count, "rows_differ": differ, "max_rel_diff": worst, "one_by_one": done["slow"],
            "statuses": statuses}
