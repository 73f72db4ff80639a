"""Sweep throughput: cases per second against chunk size and workers, process pool and Dask.

    python benchmarks/bench_sweep.py [--cases 400] [--full 48] [--png docs/sweep-throughput.png]

"running" is cases over the time from the executor being up to the last row
(what a sweep on a running cluster sees); "whole" adds the executor's
start-up (a Dask LocalCluster takes about a second to start here). The
chunk sizes are the cases a worker task runs; "auto" is the default, sized
from the first cases' measured cost (about 0.5 s of work a task, at least 4
tasks a worker). The machine has 2 cores and is noisy.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from yoshifab.bench import sweep_cases
from yoshifab.bench import sweep_chart as chart
from yoshifab.bench import sweep_scan as scan


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--cases", type=int, default=400)
    ap.add_argument("--full", type=int, default=48)
    ap.add_argument("--png", type=Path, default=None)
    a = ap.parse_args()
    rows = scan(*sweep_cases(a.cases, a.full))
    print("| depth | executor | workers | chunk | cases | running cases/s | whole cases/s | start-up s |")
    print("|---|---|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        print(f"| {r['depth']} | {r['executor']} | {r['workers']} | {r['chunk']} | {r['cases']} | {r['running']:.1f} "
              f"| {r['whole']:.1f} | {r['startup_s']:.2f} |")
    for depth in ("metrics-only", "full build"):
        pool = next(r for r in rows if r["depth"] == depth and r["executor"] == "process" and r["chunk"] == "auto")
        dask = next(r for r in rows if r["depth"] == depth and r["executor"] == "dask" and r["workers"] == 2
                    and r["chunk"] == "auto")
        print(f"{depth}: Dask / process pool, 2 workers, auto chunks: {dask['running'] / pool['running']:.0%} running, "
              f"{dask['whole'] / pool['whole']:.0%} whole")
    if a.png:
        from yoshifab.export.png import figure_png
        from yoshifab.export.write import write_atomic

        write_atomic(a.png, figure_png(chart(rows)))


if __name__ == "__main__":
    main()
