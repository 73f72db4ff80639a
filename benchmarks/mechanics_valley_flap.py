"""Why the membrane candidate's 2 pop-out falls below 000 on a valley (issue 24, session 8): the folded
rhombus's open flap. The figures docs/mechanics.md's "The 2 pop-out's open flap" quotes.

    python benchmarks/mechanics_valley_flap.py [--models bars bars-E membrane] [--sides valley vertex]

For each model (``bars``: the default; ``bars-E``: the default's elements with the membrane candidate's
TPU modulus, 24.32 MPa; ``membrane``: the candidate, ``mechanics/presets.py``) and side: the linear
load-point stiffness of the 000, 110 and 111 centres at the unloaded rig (``bending.rig(...,
facet_contact=True)`` + ``linear_response``, the open flap: the figure the stiffness table quotes, the
contact being open there), and for 110 the flap (``bending.flap``: how far the folded rhombus's facets
stand apart, how fast the ring's travel shuts them, the travel at which they would bear) and the
stiffness with them bearing (``linear_response(..., facets_bearing=True)``). One JSON line per case, CPU
seconds by ``resource.getrusage``.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import json
import resource
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from yoshifab.mechanics.presets import PRESETS, preset  # noqa: E402
from yoshifab.params import default_params  # noqa: E402

bending = importlib.import_module("yoshifab.mechanics.bending")


def cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def model(name: str):
    p = default_params()
    if name == "bars-E":
        tpu = dataclasses.replace(p.tpu, youngs_modulus_MPa=PRESETS["membrane"].tpu_E_MPa)
        return dataclasses.replace(p, tpu=tpu), {}
    return preset(p, name)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--models", nargs="+", default=["bars", "bars-E", "membrane"])
    ap.add_argument("--sides", nargs="+", default=["valley", "vertex"])
    ap.add_argument("--states", nargs="+", default=["000", "110", "111"])
    a = ap.parse_args()
    for name in a.models:
        p, opts = model(name)
        for side in a.sides:
            for state in a.states:
                t = cpu()
                r = bending.rig(p, state, side, facet_contact=True, **opts)
                row = {"model": name, "tpu_E_MPa": p.tpu.youngs_modulus_MPa, "side": side, "centre": state,
                       "k_N_per_mm": bending.linear_response(r)["load_point_stiffness_N_per_mm"]}
                fl = bending.flap(r)
                if fl["gap_deg"]:
                    row.update(flap=fl, k_bearing_N_per_mm=bending.linear_response(r, facets_bearing=True)[
                        "load_point_stiffness_N_per_mm"])
                row["cpu_s"] = round(cpu() - t, 2)
                print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
