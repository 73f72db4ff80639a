"""The membrane candidate with and without the floor on its vertex membrane's pairs (web8, docs/mechanics.md).

    nice -n 10 python benchmarks/mechanics_membrane_floor.py [table2|table2-tpu] [STROKE_MM] [both|floor|preset] [SAVE.json]

Runs ``compression(p, stroke_mm, the "membrane" preset's keywords [+ membrane_floor=True])`` and prints
the document's initial stiffness and first limit, ``curves.summary``'s (the rule the measured curves are
read by), the jumps, how far the stroke got and why it stopped, and each run's CPU seconds (getrusage, this process); SAVE.json gets
each run's curve and jumps (keyed "floor" / "preset").
"""

import json, resource, sys
import numpy as np
from yoshifab.mechanics import curves, loadtests
from yoshifab.mechanics.presets import preset
from yoshifab.params import load_profile, make_params


def cpu():
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def run(profile, stroke, floor):
    p, kw = preset(make_params(load_profile(profile)), "membrane")
    t = cpu()
    doc = loadtests.compression(p, stroke_mm=stroke, membrane_floor=floor, **kw)
    s = curves.summary(doc["curve"]["displacement_mm"], doc["curve"]["load_N"])
    fl, sf = doc["first_limit"], s["first_limit"]
    print(f"{profile} stroke {stroke} membrane_floor={floor} E={p.tpu.youngs_modulus_MPa}: CPU {cpu() - t:.1f} s")
    print(f"  doc: k0 {doc['initial_stiffness_N_per_mm']:.3f} N/mm, first limit "
          f"{fl and round(fl['load_N'], 3)} N at {fl and round(fl['displacement_mm'], 4)} mm")
    print(f"  summary: k0 {s['initial_stiffness_N_per_mm']:.3f} N/mm, first limit "
          f"{sf and round(sf['load_N'], 3)} N at {sf and round(sf['displacement_mm'], 4)} mm")
    print(f"  jumps {[(round(j['displacement_mm'], 4), round(j.get('load_N', np.nan), 2)) for j in doc['jumps']][:8]}"
          f" ({len(doc['jumps'])}); reached {doc['reached_mm']:.4f} mm, stopped {doc['stopped']!r}")
    print(f"  floored pairs {doc['model'].get('membrane_floor_pairs')}; pops "
          f"{[(round(q['displacement_mm'], 3), round(q['load_N'], 2)) for q in doc['snap_throughs']][:6]}")
    return doc


if __name__ == "__main__":
    profile = sys.argv[1] if len(sys.argv) > 1 else "table2"
    stroke = float(sys.argv[2]) if len(sys.argv) > 2 else 3.0
    which = sys.argv[3] if len(sys.argv) > 3 else "both"
    saved = {}
    for floor in {"both": (False, True), "floor": (True,), "preset": (False,)}[which]:
        doc = run(profile, stroke, floor)
        saved["floor" if floor else "preset"] = {k: doc[k] for k in ("curve", "jumps", "snap_throughs", "stopped",
                                                                      "reached_mm", "first_limit",
                                                                      "initial_stiffness_N_per_mm")}
    if len(sys.argv) > 4:
        with open(sys.argv[4], "w") as out:
            json.dump(saved, out)
