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
import tempfile
from pathlib import Path

import numpy as np

from yoshifab.sweeps import grid, make_params_profile, run


def rate(cases, metrics_only, jobs, executor="process", chunk=None):
    merged = make_params_profile("table2", {})
    with tempfile.TemporaryDirectory() as tmp:
        tm = {}
        rows = run(cases, merged, Path(tmp), metrics_only=metrics_only, jobs=jobs, executor=executor,
                   progress=False, timings=tm, chunk=chunk)
    return {"running": len(rows) / tm["run_s"], "whole": len(rows) / (tm["run_s"] + tm["startup_s"]),
            "startup_s": tm["startup_s"], "ok": sum(r["status"] in ("pass", "warn", "fail") for r in rows)}


def scan(metrics, full, chunks=(1, 4, 16, 64, None)):
    """Every executor, worker count and chunk size on the metrics-only cases; auto on the full builds."""
    rows = []
    for executor in ("process", "dask"):
        for jobs in (1, 2):
            if executor == "process" and jobs == 1:
                continue  # one worker runs in the parent: no pool, no chunks
            for chunk in chunks:
                rows.append({"depth": "metrics-only", "executor": executor, "workers": jobs,
                             "chunk": chunk or "auto", "cases": len(metrics), **rate(metrics, True, jobs, executor, chunk)})
        rows.append({"depth": "full build", "executor": executor, "workers": 2, "chunk": "auto", "cases": len(full),
                     **rate(full, False, 2, executor)})
    rows.append({"depth": "metrics-only", "executor": "serial", "workers": 1, "chunk": "-", "cases": len(metrics),
                 **rate(metrics, True, 1)})
    return rows


def chart(rows):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.4), dpi=100)
    for (executor, jobs), style in ((("process", 2), "o-"), (("dask", 1), "s--"), (("dask", 2), "s-")):
        pts = [r for r in rows if r["depth"] == "metrics-only" and r["executor"] == executor
               and r["workers"] == jobs and r["chunk"] != "auto"]
        if pts:
            ax.semilogx([r["chunk"] for r in pts], [r["running"] for r in pts], style,
                        label=f"{'process pool' if executor == 'process' else 'Dask LocalCluster'}, {jobs} worker(s)")
    serial = next(r for r in rows if r["executor"] == "serial")
    ax.axhline(serial["running"], color="grey", ls=":", label="serial (one core)")
    ax.set_xlabel("cases per worker task (chunk)")
    ax.set_ylabel("metrics-only cases/s (running)")
    ax.set_title("sweep throughput against chunk size")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--cases", type=int, default=400)
    ap.add_argument("--full", type=int, default=48)
    ap.add_argument("--png", type=Path, default=None)
    a = ap.parse_args()
    side = int(np.ceil(np.sqrt(a.cases)))
    metrics = grid({"beta_deg": list(np.linspace(31.72, 44, side).round(4)),
                    "length_mm": list(np.linspace(30, 90, side).round(3))})[:a.cases]
    full = grid({"beta_deg": list(np.linspace(31.72, 44, a.full).round(4))})
    rows = scan(metrics, full)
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
