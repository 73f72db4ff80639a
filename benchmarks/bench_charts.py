"""What each sweep chart costs, and the whole sweep command with and without them.

The rows are the 798-case beta x L sweep of issue 28
(``--vary beta=31.72:45:0.05 --vary length=40,50,60 --metrics-only``), made
once through the Python API; each chart is then drawn ``--repeat`` times and
the median said (CPU and wall: the machine is shared), with matplotlib's import
in a fresh process, and the metrics figure's blank (the axes, made ahead by the
sweep's charts process while the rows are computed) apart. ``--ref COMMIT``
draws the same rows with the charts module of that commit too (e.g. ``main``),
interleaved with the current one. ``--whole`` times the command itself,
``--no-charts`` and with charts interleaved, with PYTHONDONTWRITEBYTECODE
unset (a user's setting: the package's bytecode is cached).

    python benchmarks/bench_charts.py --ref 372ada2 --whole
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
AXES = {"beta_deg": [round(31.72 + 0.05 * i, 2) for i in range(266)], "length_mm": [40, 50, 60]}
COMMAND = ["sweep", "--vary", "beta=31.72:45:0.05", "--vary", "length=40,50,60", "--metrics-only"]


def rows() -> list[dict]:
    from yoshifab.sweeps import sweep

    return sweep(AXES, jobs=1).to_pylist()


def charts_at(commit: str):
    """``yoshifab/sweeps/charts.py`` as it was at ``commit``, as a module."""
    text = subprocess.run(["git", "-C", str(ROOT), "show", f"{commit}:yoshifab/sweeps/charts.py"],
                          check=True, capture_output=True, text=True).stdout
    spec = importlib.util.spec_from_loader("yoshifab.sweeps.charts_ref", loader=None)
    mod = importlib.util.module_from_spec(spec)
    mod.__package__ = "yoshifab.sweeps"
    sys.modules[spec.name] = mod  # (a dataclass in it looks its module up)
    exec(compile(text, f"{commit}:charts.py", "exec"), mod.__dict__)
    return mod


def time_import(repeat: int) -> None:
    """matplotlib's figure and Agg canvas imported in a fresh process that has numpy (as the
    sweep's charts process has), CPU seconds, median of ``repeat``."""
    code = ("import time, numpy; t = time.process_time(); "
            "from matplotlib.backends.backend_agg import FigureCanvasAgg; from matplotlib.figure import Figure; "
            "print(time.process_time() - t)")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    runs = [float(subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True,
                                 env=env).stdout) for _ in range(repeat)]
    print(f"{'import matplotlib (Figure, Agg)':34s} CPU median {statistics.median(runs):.3f} s  (min {min(runs):.3f})")


def time_charts(table: list[dict], repeat: int, ref: str | None) -> None:
    from yoshifab.sweeps import charts as now

    varied = list(AXES)
    blanks: list = []
    runs = {"metrics.png": lambda: now.metrics_png(table, varied),
            "  of which its blank figure": lambda: blanks.append(now.blank()),
            "  metrics.png on a blank made ahead": lambda: now.metrics_png(table, varied, ready=blanks.pop()),
            "status-map.png": lambda: now.status_png(table, varied)}
    if ref:
        old = charts_at(ref)
        runs[f"metrics.png ({ref})"] = lambda: old.metrics_png(table, varied)
        runs[f"status-map.png ({ref})"] = lambda: old.status_png(table, varied)
    for fn in runs.values():  # warm: fonts cached
        fn()
    seconds: dict[str, list[tuple[float, float]]] = {k: [] for k in runs}
    for _ in range(repeat):  # interleaved: a slow moment of the machine hits every variant
        for name, fn in runs.items():
            t, c = time.perf_counter(), time.process_time()
            fn()
            seconds[name].append((time.perf_counter() - t, time.process_time() - c))
    for name, s in seconds.items():
        w, c = [x[0] for x in s], [x[1] for x in s]
        print(f"{name:34s} CPU median {statistics.median(c):.3f} s  (min {min(c):.3f}); wall median "
              f"{statistics.median(w):.3f} s, {repeat} runs")


def time_whole(repeat: int) -> None:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    exe = [sys.executable, "-m", "yoshifab.cli"]
    seconds: dict[str, list[float]] = {"with charts": [], "--no-charts": []}
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(repeat + 1):
            for name, extra in (("with charts", []), ("--no-charts", ["--no-charts"])):
                t = time.perf_counter()
                subprocess.run([*exe, *COMMAND, *extra, "--out", tmp], check=True, env=env, capture_output=True)
                if i:  # the first round warms the bytecode cache and the disk
                    seconds[name].append(time.perf_counter() - t)
    for name, s in seconds.items():
        print(f"whole command, {name:12s} median {statistics.median(s):.3f} s  (min {min(s):.3f}, {repeat} runs)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--ref", help="also time the charts module of this commit (e.g. main)")
    ap.add_argument("--whole", action="store_true", help="also time the whole command, with and without charts")
    a = ap.parse_args()
    table = rows()
    print(f"{len(table)} rows")
    time_import(a.repeat)
    time_charts(table, a.repeat, a.ref)
    if a.whole:
        time_whole(a.repeat)


if __name__ == "__main__":
    main()
