"""Whole commands as a user runs them, taken in turn (interleaved) ``--repeat`` times, medians.

    python benchmarks/bench_commands.py [--repeat 5] [--against OTHER/bin/yoshifab] [--only build]

The figures docs/performance.md ("Whole commands now") and the README's speed line quote: wall
and CPU (user + sys of the child) medians, and each as a multiple of the import floor's in the
same rounds (on a shared machine the ratios and CPU times move less than the wall times).
PYTHONDONTWRITEBYTECODE is removed from the children's environment (a user's Python keeps its
bytecode; this machine sets it, which recompiles the package on every command). ``--against``
takes each yoshifab command a second time with another install's ``yoshifab`` (a branch point's
venv, say) in the same rounds, its rows marked ``[against]``; ``--only`` keeps the commands whose
name starts with the word (and the floors).
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import tempfile
import time

SWEEP = ["sweep", "--vary", "beta=31.72:45:0.05", "--vary", "length=40,50,60", "--metrics-only"]


def commands(out: str, y: tuple[str, ...] = ("yoshifab",)) -> dict[str, list[str]]:
    y = list(y)
    return {
        "import numpy, shapely, manifold3d (the floor)": ["python", "-c", "import numpy, shapely, manifold3d"],
        # the same with one OpenBLAS thread, as yoshifab's commands run (cli.main): the pool's start is not in it
        "the floor, one BLAS thread": ["env", "OPENBLAS_NUM_THREADS=1", "python", "-c", "import numpy, shapely, manifold3d"],
        "import yoshifab.cli": ["python", "-c", "import yoshifab.cli"],
        "build --help": [*y, "build", "--help"],
        "build (3 modules)": [*y, "build", "--out", out],
        "build --no-labels": [*y, "build", "--no-labels", "--out", out],
        "build --modules 10 --segments 1": [*y, "build", "--modules", "10", "--segments", "1", "--out", out],
        "build --modules 10 --segments 1 --no-labels": [*y, "build", "--modules", "10", "--segments", "1",
                                                        "--no-labels", "--out", out],
        "build --modules 36 --segments 1": [*y, "build", "--modules", "36", "--segments", "1", "--out", out],
        "build --modules 28": [*y, "build", "--modules", "28", "--out", out],
        "sweep, 798 cases": [*y, *SWEEP, "--out", out, "--name", "b"],
        "sweep, 798 cases, --no-charts": [*y, *SWEEP, "--no-charts", "--out", out, "--name", "c"],
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--against", help="another install's yoshifab executable, taken in the same rounds")
    ap.add_argument("--only", help="only the commands whose name starts with this (and the floors)")
    a = ap.parse_args()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    with tempfile.TemporaryDirectory() as out:
        cmds = commands(out)
        if a.only:
            cmds = {k: v for k, v in cmds.items() if "floor" in k or k.startswith(a.only)}
        if a.against:
            other = commands(f"{out}/against", (a.against,))
            cmds = {kk: vv for k, v in cmds.items()
                    for kk, vv in ((k, v), *(((f"{k} [against]", other[k]),) if v[0] == "yoshifab" else ()))}
        runs: dict[str, list[float]] = {k: [] for k in cmds}
        cpu: dict[str, list[float]] = {k: [] for k in cmds}  # user + sys of the child: less moved by a busy machine
        for _ in range(a.repeat):
            for k, c in cmds.items():
                r0, t = resource.getrusage(resource.RUSAGE_CHILDREN), time.perf_counter()
                subprocess.run(c, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=False)
                runs[k].append(time.perf_counter() - t)
                r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
                cpu[k].append(r1.ru_utime + r1.ru_stime - r0.ru_utime - r0.ru_stime)
    floor = next(iter(cmds))
    f_wall, f_cpu = statistics.median(runs[floor]), statistics.median(cpu[floor])
    print(f"load average {os.getloadavg()[0]:.2f}; medians of {a.repeat} interleaved runs; x floor: the median "
          "over the floor's median")
    print(f"{'':58s} {'wall s':>8s} {'(min)':>8s} {'x floor':>8s} {'CPU s':>8s} {'x floor':>8s}")
    for k, v in runs.items():
        c = statistics.median(cpu[k])
        print(f"{k:58s} {statistics.median(v):8.3f} {min(v):8.3f} {statistics.median(v) / f_wall:8.2f} {c:8.3f} "
              f"{c / f_cpu:8.2f}")


if __name__ == "__main__":
    main()
