"""The paper's load tests (section 4.2) on the bar-and-hinge model, as documents a command prints.

``compression`` presses the boom between flat plates along its axis (the base ring held, the top ring
moved down by a rigid plate, displacement control); ``bending`` is the 3-point bending of the 5-module
sample (end modules 111, the centre module in the state asked for, loaded at the centre on a valley
crease or on a vertex; its rig lives in ``bending.py``, re-exported here); ``stiffness`` is the linear
table of every state. Each returns a plain dict
(the document ``mechanics.json`` holds) with the names a check reads: ``initial_stiffness_N_per_mm``,
``first_limit`` (``load_N``, ``displacement_mm``; None when the stroke has none), ``curve``
(``displacement_mm``, ``load_N``), ``snap_throughs``; ``load_point_stiffness_N_per_mm`` for bending; a
``states`` table for stiffness. ``files`` turns a document into ``mechanics.json``, ``curve.csv`` and
``curve.png``; ``compare`` sets it against a measured curve.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np

from ..errors import ParamError
from ..export.png import figure_png, pyplot
from ..params import Params
from . import curves
from .bending import bending
from .documents import FITTED
from .documents import check_states as _check_states
from .documents import describe as _describe
from .documents import inputs as _inputs
from .model import DEFAULT_RESOLUTION, strip_side
from .prestress import deploy
from .solvers import displacement_control

#: Plate travel per step of a compression, mm: fine enough to place the first peak to ~2 %.
STEP_MM = 0.1


def compression(p: Params, states=None, stroke_mm: float = 6.0, steps: int | None = None,
                resolution: int = DEFAULT_RESOLUTION, annealed: bool = True, progress=None,
                strip_links: int = 1, strip_rest: str = "folded", wall_contact: bool = False) -> dict:
    """Compression between flat plates along the boom's axis, as far along ``stroke_mm`` as the path goes.

    Args:
        p: the design (``default_params()`` is the paper's nylon + TPU sample; ``--profile table2-tpu``
            the pure-TPU one).
        states: one state per module (default 111 for every module), a tuple or "111,111,111".
        stroke_mm: the plate's travel asked for, mm (> 0).
        steps: plate increments (default: one per ``STEP_MM``).
        resolution: the model's mesh resolution.
        annealed: start from the annealing prestress (the print's history) or stress free.
        progress: optional callable(fraction) for a progress bar.
        strip_links: links across each crease strip (1, the calibrated default, or 2; ``model.build``).
        strip_rest: how the annealed crease rests are taken (``prestress.STRIP_RESTS``).
        wall_contact: the crease walls' one-sided stops (``model.build``; off by default).

    Returns:
        The document (see the module docstring); ``stopped`` says why the path ended early, if it did.
    """
    if not (isinstance(stroke_mm, (int, float)) and 0 < stroke_mm <= 1000):
        raise ParamError("stroke_mm", f"{stroke_mm!r} must be > 0 and <= 1000", "give stroke_mm=6 (past the first peak)")
    states = _check_states(p, states)
    steps = int(steps or max(1, math.ceil(stroke_mm / STEP_MM)))
    t0 = time.perf_counter()
    dep = deploy(p, states, resolution, annealed, strip_links=strip_links, strip_rest=strip_rest,
                 wall_contact=wall_contact)
    boom = dep.boom
    path = displacement_control(boom.model, 3 * boom.top + 2, -float(stroke_mm), steps, u0=dep.u)
    if progress:
        progress(1.0)
    d, F = np.asarray(path.displacement_mm, float), np.asarray(path.load_N, float)
    limits = [{"load_N": float(x["load_N"]), "displacement_mm": float(x["displacement_mm"])} for x in path.limits]
    first = limits[0] if limits else None
    if first is None and not path.converged and len(F) > 2 and F[-1] < F.max():
        # The path stopped just past a maximum it had not yet called one (a step short of the drop).
        i = int(np.argmax(F))
        first = {"load_N": float(F[i]), "displacement_mm": float(d[i])}
    k0 = curves.initial_stiffness(d, F, first["load_N"] if first else None)
    return {
        "test": "compression",
        "inputs": _inputs(p, states=list(states), stroke_mm=float(stroke_mm), steps=steps),
        "model": _describe(boom, dep.annealed),
        "fitted": {**FITTED, "value_MPa": p.tpu.youngs_modulus_MPa},
        "initial_stiffness_N_per_mm": k0,
        "first_limit": first,
        "snap_throughs": [{"load_N": float(x["load_N"]), "displacement_mm": float(x["displacement_mm"])}
                          for x in path.snap_throughs],
        "curve": {"displacement_mm": d.tolist(), "load_N": F.tolist()},
        "reached_mm": float(d[-1]) if len(d) else 0.0,
        "converged": bool(path.converged),
        "stopped": path.stopped,
        "solver": path.method,
        "seconds": time.perf_counter() - t0,
    }


def stiffness(p: Params, states=None, resolution: int = DEFAULT_RESOLUTION) -> dict:
    """The linear stiffness of a boom of ``p.modules`` modules in each state (all 8 by default).

    Axial: a force along the top frame's axis spread over the top ring; bending about the valley and
    the vertex side: a transverse tip force towards a wall's middle and towards a vertex; torsion: a
    torque about the axis. Each is load over the top ring's mean motion along it (N/mm, N mm/rad),
    one sparse solve each, the base ring held, the stress-free (unannealed) state.
    """
    from ..kinematics.table1 import STATES
    from .linear import state_stiffness

    chosen = STATES if states is None else _check_states(p, states)
    t0 = time.perf_counter()
    table = {s: state_stiffness(p, s, resolution) for s in chosen}
    return {"test": "stiffness", "inputs": _inputs(p, states=list(chosen)),
            "model": {"resolution": resolution, "prestress": "none (linear, stress free)"},
            "fitted": {**FITTED, "value_MPa": p.tpu.youngs_modulus_MPa},
            "states": table, "seconds": time.perf_counter() - t0}


def compare(document: dict, measured_csv_path: str | Path) -> dict:
    """A document's figures against a measured curve's (the authors' export or displacement_mm,load_N).

    Returns:
        ``{"measured": {...}, "predicted": {...}, "difference": {name: predicted - measured, ...},
        "relative": {name: (predicted - measured) / measured}}`` for the initial stiffness, the first
        peak's load and displacement and the number of snap-throughs.
    """
    c = curves.read_curve(measured_csv_path)
    meas = curves.summary(c.displacement_mm, c.load_N)

    def figures(doc):
        fl = doc.get("first_limit") or {}
        return {"initial_stiffness_N_per_mm": doc.get("initial_stiffness_N_per_mm"),
                "first_limit_load_N": fl.get("load_N"), "first_limit_displacement_mm": fl.get("displacement_mm"),
                "snap_throughs": len(doc.get("snap_throughs") or [])}

    pm, pp = figures(meas), figures(document)
    diff = {k: (pp[k] - pm[k]) if pp[k] is not None and pm[k] is not None else None for k in pm}
    rel = {k: (diff[k] / pm[k]) if diff[k] is not None and pm[k] else None for k in pm}
    return {"measured_file": str(measured_csv_path), "measured": pm, "predicted": pp, "difference": diff,
            "relative": rel, "measured_curve": {"displacement_mm": c.displacement_mm.tolist(),
                                                "load_N": c.load_N.tolist()}}


def files(document: dict, measured: dict | None = None) -> dict[str, bytes]:
    """``mechanics.json``, ``curve.csv`` and ``curve.png`` of a document (bytes; nothing is written).

    Args:
        document: from ``compression``, ``bending`` or ``stiffness``.
        measured: optional ``compare()`` result, overlaid on the chart (its curve) and kept in the JSON
            (without the raw curve).
    """
    doc = {k: v for k, v in document.items() if k != "seconds"}  # the same input, the same bytes
    if measured is not None:
        doc["compare"] = {k: v for k, v in measured.items() if k != "measured_curve"}
    out = {"mechanics.json": (json.dumps(doc, indent=2, default=_jsonable) + "\n").encode()}
    if "curve" in document:
        out["curve.csv"] = curves.curve_csv(document["curve"]["displacement_mm"], document["curve"]["load_N"])
        out["curve.png"] = _chart(document, measured)
    return out


def _jsonable(v):
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    return str(v)


def _chart(doc: dict, measured: dict | None) -> bytes:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=110)
    if measured is not None:
        mc = measured["measured_curve"]
        ax.plot(mc["displacement_mm"], mc["load_N"], color="0.6", lw=1.0, label="measured")
    c = doc["curve"]
    ax.plot(c["displacement_mm"], c["load_N"], color="#c0392b", lw=1.8, label="model")
    if doc.get("first_limit"):
        fl = doc["first_limit"]
        ax.plot([fl["displacement_mm"]], [fl["load_N"]], "o", color="#c0392b", ms=6,
                label=f"first limit {fl['load_N']:.1f} N at {fl['displacement_mm']:.2f} mm")
    if doc.get("stopped"):
        ax.annotate("model stops: " + doc["stopped"].split(":")[0], xy=(c["displacement_mm"][-1], c["load_N"][-1]),
                    xytext=(10, -25), textcoords="offset points", fontsize=7, arrowprops={"arrowstyle": "->"})
    inp = doc.get("inputs", {})
    ax.set_title(f"{doc.get('test', '')}: {','.join(inp.get('states', []))}  "
                 f"(facets: {inp.get('materials', {}).get('facets', {}).get('name', '')})", fontsize=9)
    ax.set_xlabel("plate travel, mm" if doc.get("test") == "compression" else "pad travel, mm")
    ax.set_ylabel("load, N")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return figure_png(fig)  # no software stamp: the same document, the same bytes


__all__ = ["compression", "bending", "stiffness", "compare", "files", "FITTED", "strip_side"]
