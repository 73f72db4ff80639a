"""Where the membrane candidate with the pair floor stops on the 70 mm nylon stroke (web8, docs/mechanics.md).

    nice -n 10 python benchmarks/mechanics_membrane_floor_stop.py      # ~165 s CPU

Runs ``compression(table2, stroke_mm=70, the "membrane" preset, membrane_floor=True)``, keeping the
stroke's path, and prints at its first, middle and last state how many membrane pairs and strip
triangles are under their floor (and the least over its floor) and how many hinges are past a fold limit.
"""
import numpy as np, resource
from yoshifab.mechanics import loadtests, contact
from yoshifab.mechanics.presets import preset
from yoshifab.params import load_profile, make_params
got = {}
orig = loadtests.plate_stroke
def wrap(model, *a, **kw):
    path = orig(model, *a, **kw); got.update(model=model, path=path, floor=kw["floor"]); return path
loadtests.plate_stroke = wrap
p, kw = preset(make_params(load_profile("table2")), "membrane")
doc = loadtests.compression(p, stroke_mm=70.0, membrane_floor=True, **kw)
print("reached", doc["reached_mm"], doc["stopped"])
m, path, fl = got["model"], got["path"], got["floor"]
for idx in (0, len(path.u) // 2, len(path.u) - 1):
    u = np.asarray(path.u[idx])
    L = fl.pair_lengths_mm(u, m); r = L / fl.pair_floor_mm
    h = fl.heights_mm(u, m) / fl.floor_mm
    print(f"state {idx} travel {path.displacement_mm[idx]:.3f}: pairs pressed {(r < 1).sum()}, min L/floor {r.min():.3g}; "
          f"triangles pressed {(h < 1).sum()}, min h/floor {h.min():.3g}; folds over {(fl.fold_overs(u, m) > 0).sum()}")
print("cpu", resource.getrusage(resource.RUSAGE_SELF).ru_utime)
