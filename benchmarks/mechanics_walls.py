"""The crease walls' contact (issue 24, fourth round): the figures docs/mechanics.md quotes.

    python benchmarks/mechanics_walls.py            # ~1 min of CPU

For the nylon + TPU (``table2``) and the pure-TPU (``table2-tpu``) 3-module samples in 111, with the
walls' one-sided stops (``wall_contact=True``; ``stack.Stack.wall_contact``) under both strip rests:

1. each crease kind's contact fold ``d / h`` and stop stiffness, and how far the relaxed 1-module 111's
   creases fold (``prestress.crease_folds``) with and without the walls;
2. the compression to 3 mm (initial stiffness, first limit, where the path stops);
3. the bending load-point stiffness of the centre states in the 3-point rig (annealed with the walls,
   and stress free).

Not a test: the model's numbers, to be read against the data (``../shared/mechanics/README.md``).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from yoshifab.errors import GeometryError  # noqa: E402
from yoshifab.mechanics import loadtests  # noqa: E402
from yoshifab.mechanics.bending import linear_response, rig  # noqa: E402
from yoshifab.mechanics.prestress import crease_folds, deploy  # noqa: E402
from yoshifab.mechanics.stack import layer_stack  # noqa: E402
from yoshifab.params import default_params, load_profile, make_params  # noqa: E402

PROFILES = ("table2", "table2-tpu")
RESTS = ("folded", "half-fold")


def contact() -> None:
    p = default_params()
    s = layer_stack(p)
    for kind, d in (("inclined", p.d1_mm), ("horizontal", p.d2_mm)):
        rho, k = s.wall_contact(d)
        print(f"{kind}: d = {d} mm, walls meet at {math.degrees(rho):.1f} deg, stop {k:.2f} N*mm/rad per mm "
              f"(the fold's own {s.crease_bending(d):.3f})")
    q = default_params(modules=1)
    for rest in RESTS:
        for walls in (False, True):
            f = crease_folds(deploy(q, ("111",), strip_rest=rest, wall_contact=walls))
            print(f"  1 module, {rest} rest, walls {walls}: " + ", ".join(
                f"{k} {np.abs(v['relaxed_deg']).min():.1f}-{np.abs(v['relaxed_deg']).max():.1f} deg" for k, v in f.items()))


def compression() -> None:
    for prof in PROFILES:
        p = make_params(load_profile(prof))
        for rest in RESTS:
            try:
                d = loadtests.compression(p, stroke_mm=3.0, strip_rest=rest, wall_contact=True)
            except GeometryError as exc:
                print(f"{prof}, {rest} rest, walls: {exc}")
                continue
            lim = d["first_limit"]
            print(f"{prof}, {rest} rest, walls: k = {d['initial_stiffness_N_per_mm']:.2f} N/mm, first limit "
                  + (f"{lim['load_N']:.1f} N at {lim['displacement_mm']:.2f} mm" if lim else "none")
                  + f"; {(d['stopped'] or 'reached 3 mm')[:90]}")


def bending() -> None:
    p = default_params()
    for label, annealed, walls in (("annealed, walls", True, True), ("stress free", False, False)):
        for side in ("valley", "vertex"):
            row = {s: linear_response(rig(p, s, side, annealed=annealed, wall_contact=walls))
                   ["load_point_stiffness_N_per_mm"] for s in ("000", "110", "111")}
            print(f"bending, {label}, {side}: " + ", ".join(f"{s} {k:.2f}" for s, k in row.items()))


if __name__ == "__main__":
    contact()
    compression()
    bending()
