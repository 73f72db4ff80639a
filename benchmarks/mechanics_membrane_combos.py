"""Issue 24, sixth round: the vertex membrane with the walls' contact, combined with what the earlier
rounds named as holding the pure-TPU 111 (the figures docs/mechanics.md's trials table quotes).

    python benchmarks/mechanics_membrane_combos.py --profile table2 --resolution 2
    python benchmarks/mechanics_membrane_combos.py --profile table2-tpu --facet-contact
    python benchmarks/mechanics_membrane_combos.py --chart docs/mechanics-membrane.png   # ~3 min of CPU

One compression (``loadtests.compression``, 3 modules, 111, ``stroke_mm=3``, annealed) per run, with
``vertex_web="membrane"`` and ``wall_contact=True`` and the options given; prints one JSON line: the
initial stiffness (20-60 % of the first peak), the first limit, where and why the path stops (or why
the boom does not settle under the annealing prestress), the model's stops and membranes, and the CPU
seconds (``resource.getrusage``: the machine is shared, wall time is noise).

Not a test: the model's numbers, to be read against the data (``../shared/mechanics/README.md``).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import resource
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from yoshifab.errors import GeometryError  # noqa: E402
from yoshifab.mechanics.loadtests import compression  # noqa: E402
from yoshifab.params import default_params, load_profile, make_params  # noqa: E402


#: Plate travels at which the load is printed, mm (the measured nylon curve's shape is quoted at these
#: in docs/mechanics.md: ~1 N at 0.2 mm, 5.7, 12.8, 26.6, 41.0, 50.4 N at 0.4, 0.6, 1.0, 1.5, 2.0 mm).
SAMPLES_MM = (0.2, 0.4, 0.6, 1.0, 1.5, 2.0, 2.5, 3.0)


#: The TPU modulus refit on the candidate (membrane + walls, resolution 2, settled by descent) by the
#: fitted figure's procedure, read by ``curves.summary`` (tests/test_mechanics_paper.py recomputes it).
REFIT_MPA = 24.32


def _cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def run(profile: str, resolution: int, facet_contact: bool, walls: bool, web: str, tpu_E: float | None,
        stroke_mm: float, steps: int | None = None,
        strip_rest: str = "folded", settle_by: str = "continuation") -> dict:
    """One compression's figures (or why it did not run) as a plain dict."""
    p = default_params() if profile == "table2" else make_params(load_profile(profile))
    p = _with_tpu_E(p, tpu_E)
    row = {"profile": profile, "resolution": resolution, "vertex_web": web, "wall_contact": walls,
           "facet_contact": facet_contact, "tpu_E_MPa": p.tpu.youngs_modulus_MPa, "steps": steps,
           "strip_rest": strip_rest, "settle_by": settle_by}
    t0 = _cpu()
    try:
        doc = compression(p, stroke_mm=stroke_mm, resolution=resolution, wall_contact=walls,
                          vertex_web=web, facet_contact=facet_contact, steps=steps,
                          strip_rest=strip_rest, settle_by=settle_by)
    except GeometryError as exc:
        row.update(settled=False, why=str(exc), cpu_s=round(_cpu() - t0, 1))
        return row
    fl = doc["first_limit"]
    d, F = np.asarray(doc["curve"]["displacement_mm"]), np.asarray(doc["curve"]["load_N"])
    row.update(settled=True, k_N_per_mm=doc["initial_stiffness_N_per_mm"],
               peak_N=fl and fl["load_N"], at_mm=fl and fl["displacement_mm"],
               reached_mm=doc["reached_mm"], stopped=doc["stopped"],
               jumps=[(round(j["displacement_mm"], 3), round(j.get("load_N", float("nan")), 2))
                      for j in doc["jumps"]][:4],
               stops=doc["model"]["stops"], membranes=doc["model"]["membranes"],
               held_fraction=doc["model"]["prestress_held_by_continuation"],
               drops=[(round(x["displacement_mm"], 3), round(x["load_N"], 2)) for x in doc["snap_throughs"][:4]],
               module_heights_mm=[round(h, 2) for h in doc["module_heights_mm"][0]],
               load_at_N={f"{t:g}": round(float(np.interp(t, d, F)), 1) for t in SAMPLES_MM if t <= d[-1]},
               cpu_s=round(_cpu() - t0, 1))
    return row


#: The runs the chart draws, for each sample: (label, resolution, vertex web, walls' contact, settle_by,
#: TPU modulus or None for the profile's).
CHARTED = (("default (bars' web, resolution 1)", 1, "bars", False, "continuation", None),
           ("membrane + walls, resolution 1", 1, "membrane", True, "continuation", None),
           ("membrane + walls, resolution 2", 2, "membrane", True, "continuation", None),
           ("... settled by descent, E refit 24.3 MPa", 2, "membrane", True, "descent", REFIT_MPA))


def _with_tpu_E(p, tpu_E: float | None):
    if tpu_E is None:
        return p
    p = dataclasses.replace(p, tpu=dataclasses.replace(p.tpu, youngs_modulus_MPa=tpu_E))
    if p.nylon.name.startswith("TPU"):  # the pure-TPU profile prints extruder 2 in TPU too
        p = dataclasses.replace(p, nylon=dataclasses.replace(p.nylon, youngs_modulus_MPa=tpu_E))
    return p


def chart(out: str) -> None:
    """Both samples' 3 mm compression, measured (the seven repeats) against ``CHARTED``; the pure-TPU
    sample's membrane runs by continuation do not settle and are left out."""
    import glob

    from yoshifab.export.png import figure_png, pyplot
    from yoshifab.mechanics import curves

    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10.5, 4.3), dpi=110)
    data = Path(__file__).resolve().parents[1] / "tests" / "data" / "mechanics"
    samples = (("table2", "Nylon_Full_expand", "nylon + TPU", (54.8, 2.86)),
               ("table2-tpu", "TPU_Full_Expand", "TPU only", (25.6, 2.27)))
    for ax, (profile, stem, title, (peak, at)) in zip(axes, samples):
        for i, f in enumerate(sorted(glob.glob(str(data / f"{stem}_Test_*.csv")))):
            c = curves.read_curve(f)
            keep = c.displacement_mm <= 4.0
            ax.plot(c.displacement_mm[keep], c.load_N[keep], color="0.7", lw=0.8,
                    label="measured (7 repeats)" if i == 0 else None)
        base = default_params() if profile == "table2" else make_params(load_profile(profile))
        for (label, res, web, walls, settle_by, tpu_E), colour in zip(CHARTED, ("#7f8c8d", "#2980b9", "#c0392b", "#27ae60")):
            try:
                doc = compression(_with_tpu_E(base, tpu_E), stroke_mm=3.0, resolution=res, vertex_web=web,
                                  wall_contact=walls, settle_by=settle_by)
            except GeometryError:
                continue
            c = doc["curve"]
            fl = curves.first_peak(np.asarray(c["displacement_mm"]), np.asarray(c["load_N"]))
            ax.plot(c["displacement_mm"], c["load_N"], color=colour, lw=1.6,
                    label=f"{label}: {fl['load_N']:.1f} N at {fl['displacement_mm']:.2f} mm" if fl else label)
        ax.plot([at], [peak], "k*", ms=9, label=f"measured first peak {peak} N at {at} mm")
        ax.set_xlabel("plate travel, mm")
        ax.set_ylabel("load, N")
        ax.set_title(f"{title}, 3 modules, 111 (first peaks by the data's rule)", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6.5, loc="upper left")
    fig.tight_layout()
    Path(out).write_bytes(figure_png(fig))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--profile", default="table2", choices=("table2", "table2-tpu"))
    ap.add_argument("--resolution", type=int, default=1)
    ap.add_argument("--facet-contact", action="store_true")
    ap.add_argument("--no-walls", action="store_true")
    ap.add_argument("--web", default="membrane", choices=("bars", "membrane"))
    ap.add_argument("--tpu-E", type=float, default=None, help="the TPU's modulus, MPa (a refit)")
    ap.add_argument("--stroke", type=float, default=3.0)
    ap.add_argument("--steps", type=int, default=None, help="equal plate steps (default 0.1 mm steps)")
    ap.add_argument("--strip-rest", default="folded", choices=("folded", "half-fold"))
    ap.add_argument("--settle-by", default="continuation", choices=("continuation", "descent"))
    ap.add_argument("--chart", metavar="PNG", help="draw the nylon + TPU chart (CHARTED) to this file instead")
    a = ap.parse_args()
    if a.chart:
        chart(a.chart)
        return
    print(json.dumps(run(a.profile, a.resolution, a.facet_contact, not a.no_walls, a.web, a.tpu_E, a.stroke, a.steps,
                         a.strip_rest, a.settle_by)))


if __name__ == "__main__":
    main()
