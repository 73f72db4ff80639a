"""The folded rhombus's facets bearing on each other (issue 24): does the contact take away the 2 pop-out's
early limit on a valley? The figures docs/mechanics.md's bending section quotes for the trial.

    python benchmarks/mechanics_facets.py [--soften 1 100 1000] [--sides valley vertex] [--arcs 400]
        [--model bars|membrane] [--onset 0 0.1 0.2] [--states 110] [--deflection 4]

For the 110 centre, on each side asked for: the arc-length path to 4 mm of ring travel with the facets'
contact (``bending(..., facet_contact=True)``, ``mechanics/facets.py``), its first limit, snap-throughs and
where it stopped. ``--soften F`` divides the contact's stiffness by F (the layer stack's full-face figure
at F = 1): a trial of how the result depends on it, not a model option (the library has no such knob;
this script scales ``facets.face_compliance`` for the run). ``--onset MM``: the contact's onset band
(``bending(..., facet_onset_mm=MM)``, ``facets.facet_contact``; 0, sharp, by default). ``--states``: other
centres (000 and 111 have no folded rhombus: the contact adds nothing; their curves are the order's
ends). The path stiffness ``k_after`` is the secant of the curve over its last 1.5 mm (past the
2 pop-out's onset, ~2.5 mm, on the candidate's valley; ``--window``); ``--curves F`` keeps the curves. ``--model membrane``: the sixth round's candidate
(``mechanics/presets.py``; ~1 min of CPU per case). CPU seconds per case (``resource.getrusage``).
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from yoshifab.mechanics import facets  # noqa: E402
from yoshifab.mechanics.bending import bending  # noqa: E402
from yoshifab.mechanics.presets import PRESETS, preset  # noqa: E402
from yoshifab.params import default_params  # noqa: E402


def cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--soften", type=float, nargs="+", default=[1.0])
    ap.add_argument("--sides", nargs="+", default=["valley", "vertex"])
    ap.add_argument("--arcs", type=int, default=400)
    ap.add_argument("--model", choices=list(PRESETS), default="bars")
    ap.add_argument("--onset", type=float, nargs="+", default=[0.0])
    ap.add_argument("--states", nargs="+", default=["110"])
    ap.add_argument("--deflection", type=float, default=4.0)
    ap.add_argument("--window", type=float, default=1.5, help="k_after's window: the curve's last WINDOW mm")
    ap.add_argument("--curves", help="append each case's curve to this file (JSON lines)")
    a = ap.parse_args()
    p, opts = preset(default_params(), a.model)
    full = facets.face_compliance
    for soften in a.soften:
        facets.face_compliance = lambda q, s=soften: full(q) * s  # the trial's scaling (module docstring)
        for onset, side, state in ((o, s, c) for o in a.onset for s in a.sides for c in a.states):
            t = cpu()
            d = bending(p, state, side, deflection_mm=a.deflection, max_steps=a.arcs, facet_contact=True,
                        facet_onset_mm=onset, **opts)
            x, F = np.array(d["curve"]["displacement_mm"]), np.array(d["curve"]["load_N"])
            back = x >= x[-1] - a.window
            k_after = float(np.polyfit(x[back], F[back], 1)[0]) if back.sum() > 2 else float("nan")
            lim = d["first_limit"]
            snaps = ", ".join(f"{e['load_N']:.2f} N at {e['displacement_mm']:.2f} mm (-{e['drop_N']:.2f} N)"
                              for e in d["snap_throughs"])
            print(f"soften {soften:g} onset {onset:g} mm {state} {side:6s}: k = {d['load_point_stiffness_N_per_mm']:.2f} N/mm; first limit "
                  + (f"{lim['load_N']:.2f} N = {lim['moment_Nmm']:.0f} N mm at {math.degrees(lim['angle_rad']):.2f} deg"
                     if lim else "none")
                  + f"; snaps [{snaps}]; max {max(d['curve']['load_N']):.2f} N; end {x[-1]:.2f} mm {F[-1]:.2f} N; "
                  + f"k_after {k_after:.2f} N/mm ({max(x[-1] - a.window, 0):.2f}-{x[-1]:.2f} mm); {d['stopped']}; "
                  + f"{len(x)} points; {cpu() - t:.1f} s CPU", flush=True)
            if a.curves:
                with open(a.curves, "a") as out:
                    out.write(json.dumps({"model": a.model, "soften": soften, "onset_mm": onset, "centre": state,
                                          "side": side, **d["curve"]}) + "\n")
    facets.face_compliance = full


if __name__ == "__main__":
    main()
