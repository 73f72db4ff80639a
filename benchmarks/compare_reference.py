"""How closely a build reproduces the authors' print file, layer by layer.

    python benchmarks/compare_reference.py [--beta golden] [--chord-tol 0.01]

Sections the written STLs and tests/data/reference/Assem_N3.3MF at mid-height
of each layer (as tests/test_reference.py does) and prints the area of their
symmetric difference per region, and the worst facet's Hausdorff distance.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import shapely

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from test_reference import Z_BASE, Z_MID, Z_STEP, Z_TOP, _aligned, _ours  # noqa: E402
from reference import load_parts, on_bed  # noqa: E402
from sections import interior_rings, section  # noqa: E402

from yoshifab import build, default_params, write  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--beta", default="golden")
    ap.add_argument("--chord-tol", type=float, default=None)
    a = ap.parse_args()
    over = {"beta": a.beta} | ({"chord_tol": a.chord_tol} if a.chord_tol else {})
    parts = on_bed(load_parts())
    theirs = {
        "base": section(parts["base+walls"], Z_BASE), "walls": section(parts["base+walls"], Z_MID),
        "top": shapely.union(section(parts["base+walls"], Z_TOP), section(parts["cover"], Z_TOP)),
        "nylon": section(parts["nylon"], Z_MID), "overhang": section(parts["nylon"], Z_STEP),
    }
    with tempfile.TemporaryDirectory() as tmp:
        files = {p.name: p for p in write(build(default_params(**over)), tmp)}
        ours = _ours(files)
    ref = _aligned(theirs, ours)
    ref["holes"] = shapely.union_all(interior_rings(ref["base"]))
    ours["holes"] = shapely.union_all(interior_rings(ours["base"]))
    print(f"beta = {a.beta}, chord tolerance = {a.chord_tol or 'default'}")
    print("| region | reference mm^2 | ours mm^2 | symmetric difference mm^2 | % of region |")
    print("|---|---:|---:|---:|---:|")
    for k in ("base", "walls", "top", "nylon", "overhang", "holes"):
        sd = ref[k].symmetric_difference(ours[k]).area
        print(f"| {k} | {ref[k].area:.3f} | {ours[k].area:.3f} | {sd:.4f} | {100 * sd / ref[k].area:.4f} |")
    mine = list(shapely.get_parts(ours["nylon"]))
    worst = max(shapely.hausdorff_distance(f, min(mine, key=lambda g: g.centroid.distance(f.centroid)))
                for f in shapely.get_parts(ref["nylon"]))
    print(f"worst facet Hausdorff distance: {worst:.5f} mm")


if __name__ == "__main__":
    main()
