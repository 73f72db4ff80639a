"""Why the membrane candidate's 2 pop-out falls below 000 on a valley (issue 24, session 7): the folded
rhombus's open flap. The figures docs/mechanics.md's "The 2 pop-out's open flap" quotes.

    python benchmarks/mechanics_valley_flap.py [--models bars bars-E membrane] [--sides valley vertex]
        [--states 000 110 111] [--energy] [--keywords '{"resolution": 2}'] [--tpu-E 24.32]

For each model (``bars``: the default; ``bars-E``: the default's elements with the membrane candidate's
TPU modulus, 24.32 MPa; ``membrane``: the candidate, ``mechanics/presets.py``; ``custom``: the rig's
keywords ``--keywords`` (JSON) on the default design, its TPU modulus ``--tpu-E``: the one-at-a-time
decomposition docs/mechanics.md quotes) and side: the linear
load-point stiffness of the 000, 110 and 111 centres at the unloaded rig (``bending.rig(...,
facet_contact=True)`` + ``linear_response``, the open flap: the figure the stiffness table quotes, the
contact being open there), and for 110 the flap (``bending.flap``: how far the folded rhombus's facets
stand apart, how fast the ring's travel shuts them, the travel at which they would bear) and the
stiffness with them bearing (``linear_response(..., facets_bearing=True)``). ``--energy`` adds where the
ring's unit travel goes: ``u^T K u`` (the load-point stiffness) split by element group into its
material part and the prestress's geometric part (bars: ``k (e . du)^2`` and ``t / L |du_perp|^2``;
hinges: ``k (grad . du)^2`` and ``M du^T H du``; the caps' bars, the stops and the membranes whole). One
JSON line per case, CPU seconds by ``resource.getrusage``.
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

import numpy as np  # noqa: E402

from yoshifab.errors import GeometryError  # noqa: E402
from yoshifab.mechanics.elements import dihedral_derivatives, internal  # noqa: E402
from yoshifab.mechanics.model import GROUPS  # noqa: E402
from yoshifab.mechanics.presets import PRESETS, preset  # noqa: E402
from yoshifab.params import default_params  # noqa: E402

bending = importlib.import_module("yoshifab.mechanics.bending")


def cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def energy_split(r) -> dict:
    """``u^T K u`` of the ring's unit travel at the unloaded rig by element group, N/mm (they sum to
    the load-point stiffness): ``{group: [material, geometric]}``."""
    m, boom = r.model, r.boom
    _, u = bending.unit_travel(r)
    x, U = m.x0 + r.u0.reshape(-1, 3), u.reshape(-1, 3)
    p, q = m.bars.T
    d = x[q] - x[p]
    L = np.linalg.norm(d, axis=1)
    e, du = d / L[:, None], U[q] - U[p]
    ed = np.einsum("ij,ij->i", e, du)
    t = m.bar_k * (L - m.bar_rest_mm)
    b_mat, b_geo = m.bar_k * ed**2, t / L * (np.einsum("ij,ij->i", du, du) - ed**2)
    th, g, h = dihedral_derivatives(x, m.hinges)
    uh = U[m.hinges].reshape(-1, 12)
    h_mat = m.hinge_k * np.einsum("ij,ij->i", g, uh) ** 2
    h_geo = m.hinge_k * (th - m.hinge_rest) * np.einsum("ij,ijk,ik->i", uh, h, uh)
    out = {}
    for name in GROUPS:
        bi, hi = boom.groups[name]
        out[name] = [float(b_mat[bi].sum() + h_mat[hi].sum()), float(b_geo[bi].sum() + h_geo[hi].sum())]
    out["caps"] = [float((b_mat + b_geo)[len(boom.model.bars):].sum()), 0.0]
    none = dict(bars=np.zeros((0, 2)), bar_k=[], hinges=np.zeros((0, 4)), hinge_k=[], hinge_rest=[])
    for name, sub in (("stops", dataclasses.replace(m, **none, webs=None, web_pairs=None, web_q=None)),
                      ("membrane", dataclasses.replace(m, **none, stops=None, stop_sign=None, stop_angle=None,
                                                       stop_k=None, stop_band=None))):
        _, _, K = internal(sub, r.u0)
        out[name] = [float(u @ (K @ u)), 0.0]
    return {k: [round(a, 4), round(b, 4)] for k, (a, b) in out.items()}


def model(name: str, keywords: dict, tpu_E: float | None):
    p = default_params()
    if name in ("bars-E", "custom"):
        E = PRESETS["membrane"].tpu_E_MPa if name == "bars-E" else tpu_E
        if E is not None:
            p = dataclasses.replace(p, tpu=dataclasses.replace(p.tpu, youngs_modulus_MPa=E))
        return p, ({} if name == "bars-E" else dict(keywords))
    return preset(p, name)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--models", nargs="+", default=["bars", "bars-E", "membrane"])
    ap.add_argument("--sides", nargs="+", default=["valley", "vertex"])
    ap.add_argument("--states", nargs="+", default=["000", "110", "111"])
    ap.add_argument("--energy", action="store_true", help="the unit travel's u^T K u by element group")
    ap.add_argument("--keywords", type=json.loads, default={}, help="the custom model's rig keywords (JSON)")
    ap.add_argument("--tpu-E", type=float, default=None, help="the custom model's TPU modulus, MPa")
    a = ap.parse_args()
    for name in a.models:
        p, opts = model(name, a.keywords, a.tpu_E)
        for side in a.sides:
            for state in a.states:
                t = cpu()
                try:
                    r = bending.rig(p, state, side, facet_contact=True, **opts)
                except GeometryError as e:  # the state does not hold under its prestress
                    print(json.dumps({"model": name, "keywords": opts, "side": side, "centre": state,
                                      "error": str(e)[:120], "cpu_s": round(cpu() - t, 2)}), flush=True)
                    continue
                row = {"model": name, "keywords": opts, "tpu_E_MPa": p.tpu.youngs_modulus_MPa, "side": side, "centre": state,
                       "k_N_per_mm": bending.linear_response(r)["load_point_stiffness_N_per_mm"]}
                fl = bending.flap(r)
                if fl["gap_deg"]:
                    row.update(flap=fl, k_bearing_N_per_mm=bending.linear_response(r, facets_bearing=True)[
                        "load_point_stiffness_N_per_mm"])
                if a.energy:
                    row["energy"] = energy_split(r)
                row["cpu_s"] = round(cpu() - t, 2)
                print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
