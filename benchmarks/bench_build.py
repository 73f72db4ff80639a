"""Build benchmark: geometry time, whole-process time, triangles, peak memory.

    python benchmarks/bench_build.py [--repeat 7] [--json docs/bench-build.json]

Every figure is measured here (medians over repeats); nothing is estimated.
The machine is small and noisy: compare medians and ratios, not single runs.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
from pathlib import Path

from yoshifab import build, default_params
from yoshifab.bench.processes import whole_process

TARGETS = {  # from the build issue: whole command and geometry (layout + regions + solids), seconds
    3: {"whole": 0.6, "geometry": 0.06},
    36: {"whole": 0.8, "geometry": 0.3},
}
GEOMETRY = ("layout", "regions", "solids")


def geometry_time(modules: int, method: str, repeat: int) -> tuple[float, dict, dict]:
    runs = []
    for _ in range(repeat):
        b = build(default_params(modules=modules), method=method)
        runs.append(b.report["timings_s"])
    stages = {k: statistics.median(r[k] for r in runs) for k in runs[0]}
    return statistics.median(sum(r[k] for k in GEOMETRY) for r in runs), stages, b.report["derived"]["triangles"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--modules", type=int, nargs="*", default=[3, 12, 36])
    ap.add_argument("--json", type=Path, default=None)
    a = ap.parse_args()
    exe = [sys.executable, "-m", "yoshifab.cli"]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        startup, _ = whole_process([sys.executable, "-c", "import yoshifab.cli"], a.repeat)
        for m in a.modules:
            geo, stages, tris = geometry_time(m, "stack", a.repeat)
            geo_csg, _, tris_csg = geometry_time(m, "csg", max(3, a.repeat // 2))
            whole, rss = whole_process([*exe, "build", "--segments", "1", "--modules", str(m), "--out", tmp], a.repeat)
            rows.append({"modules": m, "facets": 12 * m, "geometry_s": geo, "geometry_csg_s": geo_csg,
                         "stages_s": stages, "whole_s": whole, "peak_rss_mib": rss,
                         "triangles": tris, "triangles_csg": tris_csg, "targets": TARGETS.get(m)})
    print(f"start-up (import yoshifab.cli): {startup:.3f} s, median of {a.repeat}")
    print("| modules | facets | geometry s (stack) | geometry s (csg) | whole `yoshifab build` s | peak RSS MiB "
          "| triangles TPU / nylon | target whole / geometry |")
    print("|---:|---:|---:|---:|---:|---:|---:|---|")
    for r in rows:
        t = r["targets"]
        tgt = "-" if not t else (f"{t['whole']} / {t['geometry']} "
                                 f"({'met' if r['whole_s'] <= t['whole'] and r['geometry_s'] <= t['geometry'] else 'MISSED'})")
        print(f"| {r['modules']} | {r['facets']} | {r['geometry_s']:.3f} | {r['geometry_csg_s']:.3f} | {r['whole_s']:.3f} "
              f"| {r['peak_rss_mib']:.0f} | {r['triangles']['tpu']} / {r['triangles']['nylon']} | {tgt} |")
    for r in rows:
        print(f"stages at {r['modules']} modules, s: " + ", ".join(f"{k} {v:.3f}" for k, v in r["stages_s"].items()))
    if len(rows) >= 2:
        a0, a1 = rows[0], rows[-1]
        slope = (a1["geometry_s"] - a0["geometry_s"]) / (a1["facets"] - a0["facets"])
        print(f"geometry time per facet, {a0['modules']} -> {a1['modules']} modules: {slope * 1e3:.3f} ms")
    if a.json:
        a.json.write_text(json.dumps({"startup_s": startup, "repeat": a.repeat, "rows": rows}, indent=2) + "\n")


if __name__ == "__main__":
    main()
