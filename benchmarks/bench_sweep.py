"""Sweep throughput: metrics-only and full-build cases per second, 1 and 2 workers.

    python benchmarks/bench_sweep.py [--cases 200] [--full 20]

Wall time of the whole run, pool start-up included; the machine has 2 cores.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from yoshifab.sweeps import grid, make_params_profile, run


def rate(cases, metrics_only, jobs, executor="process"):
    merged = make_params_profile("table2", {})
    with tempfile.TemporaryDirectory() as tmp:
        t = time.perf_counter()
        rows = run(cases, merged, Path(tmp), metrics_only=metrics_only, jobs=jobs, executor=executor, progress=False)
        dt = time.perf_counter() - t
    return len(rows) / dt, dt, sum(r["status"] in ("pass", "warn", "fail") for r in rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--cases", type=int, default=200)
    ap.add_argument("--full", type=int, default=20)
    a = ap.parse_args()
    side = int(np.ceil(np.sqrt(a.cases)))
    metrics = grid({"beta_deg": list(np.linspace(31.72, 44, side).round(4)),
                    "length_mm": list(np.linspace(30, 90, side).round(3))})[:a.cases]
    full = grid({"beta_deg": list(np.linspace(31.72, 44, a.full).round(4))})
    print("| cases | depth | workers | cases/s | seconds | built |")
    print("|---:|---|---:|---:|---:|---:|")
    for label, cases, mo in (("metrics-only", metrics, True), ("full build (3 modules)", full, False)):
        for jobs in (1, 2):
            r, dt, ok = rate(cases, mo, jobs)
            print(f"| {len(cases)} | {label} | {jobs} | {r:.1f} | {dt:.2f} | {ok} |")
    r, dt, ok = rate(metrics, True, 2, "dask")
    print(f"| {len(metrics)} | metrics-only, Dask LocalCluster | 2 | {r:.1f} | {dt:.2f} | {ok} |")


if __name__ == "__main__":
    main()
