"""The 3-point bending rig (issue 24): the figures and the chart docs/mechanics.md quotes.

    python benchmarks/mechanics_bending.py [--out docs/mechanics-bending.png] [--mm 4] [--arcs 400]

For the centre states 000, 110 (a 2 pop-out: loaded on its folded rhombus or on the opposite vertex)
and 111, on both sides: the linear load-point stiffness (N/mm) and bending stiffness (moment over angle,
N mm/rad) at the unloaded rig, then the arc-length path to ``--mm`` of ring travel: its first limit and
snap-throughs, as moment and bending angle (what the paper's Fig. 5c plots). The chart is moment
against bending angle, one panel per side, each path drawn until its moment first falls below zero.
CPU seconds per case are printed (``resource.getrusage``).

Not a test: the model's numbers, to be read against the paper's words (``../shared/mechanics/README.md``).
"""

from __future__ import annotations

import argparse
import math
import resource
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from yoshifab.export.png import figure_png, pyplot  # noqa: E402
from yoshifab.mechanics.bending import bending  # noqa: E402
from yoshifab.params import default_params  # noqa: E402

STATES = {"000": "000 (0 pop-out)", "110": "110 (2 pop-out)", "111": "111 (3 pop-out)"}
COLOURS = {"000": "#2c7fb8", "110": "#d95f0e", "111": "#31a354"}


def cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=None)
    ap.add_argument("--mm", type=float, default=4.0)
    ap.add_argument("--arcs", type=int, default=400)
    a = ap.parse_args()
    p = default_params()
    docs = {}
    for side in ("valley", "vertex"):
        for s in STATES:
            t = cpu()
            d = bending(p, s, side, deflection_mm=a.mm, max_steps=a.arcs)
            docs[side, s] = d
            lim = d["first_limit"]
            print(f"{side:6s} {s}: k = {d['load_point_stiffness_N_per_mm']:.2f} N/mm, "
                  f"M/theta = {d['bending_stiffness_Nmm_per_rad']:.0f} N mm/rad, "
                  f"reached {d['curve']['displacement_mm'][-1]:.2f} mm / "
                  f"{math.degrees(max(d['moment_angle']['angle_rad'])):.2f} deg; first limit "
                  + (f"{lim['load_N']:.2f} N = {lim['moment_Nmm']:.0f} N mm at {math.degrees(lim['angle_rad']):.2f} deg"
                     if lim else "none")
                  + f"; {len(d['snap_throughs'])} snap(s); {cpu() - t:.1f} s CPU")
    if a.out:
        plt = pyplot()
        fig, axes = plt.subplots(1, 2, figsize=(9.6, 4.0), dpi=110, sharey=True)
        for ax, side in zip(axes, ("valley", "vertex")):
            for s, label in STATES.items():
                d = docs[side, s]
                ma = d["moment_angle"]
                # Drawn until the moment first falls below zero: past a limit arc length may follow the
                # path on into an unloaded branch (the 111 on a valley), which no rig records.
                below = [i for i, x in enumerate(ma["moment_Nmm"]) if x < 0]
                n = below[0] if below else len(ma["moment_Nmm"])
                ax.plot([math.degrees(x) for x in ma["angle_rad"][:n]], ma["moment_Nmm"][:n], color=COLOURS[s], lw=1.6,
                        label=f"{label}: {d['bending_stiffness_Nmm_per_rad']:.0f} N mm/rad")
                for e in d["snap_throughs"]:
                    ax.plot([math.degrees(e["angle_rad"])], [e["moment_Nmm"]], "o", color=COLOURS[s], ms=5)
            ax.set_title(f"loaded on a {'valley crease' if side == 'valley' else 'vertex'} "
                         f"(span {docs[side, '111']['span_mm']:.1f} mm)", fontsize=9)
            ax.set_xlabel("bending angle, deg (the supports' relative turn)")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7, title="centre (linear M/theta); o: limit", title_fontsize=7)
        axes[0].set_ylabel("moment at mid span F span / 4, N mm")
        fig.suptitle("3-point bending of the 5-module sample (model; the ring fixture on the centre module)",
                     fontsize=9)
        fig.tight_layout()
        Path(a.out).write_bytes(figure_png(fig))
        print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
