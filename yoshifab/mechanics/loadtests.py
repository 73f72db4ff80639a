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
import textwrap
import time
from pathlib import Path

import numpy as np

from ..errors import ParamError
from ..export.png import figure_png, pyplot
from ..params import Params
from . import curves, facets
from .bending import bending
from .contact import folded_stack, plate_stroke
from .floor import strip_floor, with_pair_floor
from .documents import FITTED
from .documents import check_states as _check_states
from .documents import describe as _describe
from .documents import inputs as _inputs
from .events import path_events
from .model import DEFAULT_RESOLUTION, build, strip_side
from .prestress import deploy
from .stacking import stacked

#: How the compression's plates meet the boom (contact.py), as every compression document says.
PLATES = ("bottom ring held; the top plate a one-sided contact on the top ring's nodes (active set: "
          "seated at the start, released when a node pulls, caught when it returns; x, y held by "
          "friction), moved down in steps (displacement control of the plate); each pop-in crossed by "
          "descending the total potential to the nearest stable state; each module stops at its stacked "
          "height (a penalty on its mean height where its layers lie on each other: the most facets on "
          "a line along the axis times t3 + t1 + t2), and each node of its mid ring half that above "
          "the ring below it and below the ring above; between its kinematic 000 height and that, "
          "the elements carry it")

#: Plate travel per step of a compression, mm: fine enough to place the first peak to ~2 %.
STEP_MM = 0.1
#: ... for the first this many mm of the stroke (the first peak and the first pop-ins), and then
#: ``STROKE_STEP_MM`` per step: the whole stroke's pop-ins are located by the steps' cut-backs (a
#: jump lands within 1/16 of a step of where the equilibrium ended), not by the step itself.
FINE_MM = 3.0
STROKE_STEP_MM = 0.5
#: A module is folded when its height is at most this above its kinematic 000 height, mm.
FOLDED_MM = 0.05


def stroke_travel(stroke_mm: float, steps: int | None = None) -> np.ndarray:
    """The plate's travel at each step of a compression: ``steps`` equal steps, or ``STEP_MM`` steps
    to ``FINE_MM`` and ``STROKE_STEP_MM`` steps beyond."""
    if steps:
        return np.linspace(stroke_mm / steps, stroke_mm, steps)
    fine = np.arange(1, int(np.floor(min(stroke_mm, FINE_MM) / STEP_MM + 1e-9)) + 1) * STEP_MM
    coarse = FINE_MM + np.arange(1, int(np.floor((stroke_mm - FINE_MM) / STROKE_STEP_MM + 1e-9)) + 1) * STROKE_STEP_MM
    t = np.r_[fine, coarse]
    return np.r_[t[t < stroke_mm - 1e-9], stroke_mm]


def compression(p: Params, states=None, stroke_mm: float = 6.0, steps: int | None = None,
                resolution: int = DEFAULT_RESOLUTION, annealed: bool = True, progress=None,
                strip_links: int = 1, strip_rest: str = "folded", wall_contact: bool = False,
                triangle_floor: bool = True, vertex_web: str = "bars", facet_contact: bool = False,
                settle_by: str = "continuation", facet_onset_mm: float = 0.0, membrane_floor: bool = False) -> dict:
    """Compression between flat plates along the boom's axis, the top plate moved ``stroke_mm`` down.

    The plate is a one-sided contact on the top ring and each module stops at its folded height
    (``contact``): the load drops at each pop-in (a jump to the nearest stable state), is zero while
    the boom stands clear of the plate, and rises steeply once every module is folded.

    Args:
        p: the design (``default_params()`` is the paper's nylon + TPU sample; ``--profile table2-tpu``
            the pure-TPU one).
        states: one state per module (default 111 for every module), a tuple or "111,111,111".
        stroke_mm: the plate's travel asked for, mm (> 0; the whole stroke: 70).
        steps: equal plate steps (default: ``stroke_travel``'s, fine to ``FINE_MM`` and coarser beyond).
        resolution: the model's mesh resolution.
        annealed: start from the annealing prestress (the print's history) or stress free.
        progress: optional callable(fraction) for a progress bar.
        strip_links: links across each crease strip (1, the calibrated default, or 2; ``model.build``).
        strip_rest: how the annealed crease rests are taken (``prestress.STRIP_RESTS``).
        wall_contact: the crease walls' one-sided stops (``model.build``; off by default).
        triangle_floor: the crease strips' triangles cannot be pressed below the strip's thickness
            (``contact.strip_floor``; on by default; it acts only on a triangle pressed that thin).
        vertex_web: the base round each vertex, "bars" (default) or "membrane" (``model.build``).
        facet_contact: a folded rhombus's two facets bear on each other (``facets``; off by default;
            only a state with a rhombus folded flat as built, e.g. 110, has any).
        facet_onset_mm: the gap over which that contact comes on (``facets.facet_contact``; 0: sharp).
        settle_by: how the prestressed state is reached, "continuation" (default) or "descent"
            (``prestress.SETTLES``).
        membrane_floor: the vertex membranes' pairs cannot be pressed below the base's thickness or a
            tenth of their rest distance (``floor.pair_floor``; off by default; only a
            ``vertex_web="membrane"`` model has pairs; the plate stroke's, not the prestress's).

    Returns:
        The document (see the module docstring), and: ``snap_throughs`` the curve's load drops (by the
        rule the measured curves' pop-ins are counted with, ``curves.drops``), ``jumps`` every jump of
        the solver, ``last_pop_in_mm``, ``folded_at_mm`` (the travel at which every module is at most
        ``FOLDED_MM`` above its kinematic 000 height; None if not reached), ``lift_off_mm`` (the
        travels at which the boom stood clear of the plate), ``module_gaps_mm`` (each module above
        its stacked height at the end), ``module_heights_mm`` (each module's height at every state of
        the curve, base first);
        ``stopped`` says why the stroke ended early, if it did.
    """
    if not (isinstance(stroke_mm, (int, float)) and 0 < stroke_mm <= 1000):
        raise ParamError("stroke_mm", f"{stroke_mm!r} must be > 0 and <= 1000", "give stroke_mm=6 (past the first peak)")
    states = _check_states(p, states)
    travel = stroke_travel(float(stroke_mm), steps)
    t0 = time.perf_counter()
    dep = deploy(p, states, resolution, annealed, strip_links=strip_links, strip_rest=strip_rest,
                 wall_contact=wall_contact, vertex_web=vertex_web, settle_by=settle_by)
    boom = dep.boom
    m = facets.with_contact(boom.model, facets.facet_contact(boom, p, facet_onset_mm)) if facet_contact else boom.model
    folded_mm = build(p, ("000",) * len(states), resolution, strip_links=strip_links).height_mm / len(states)
    layers = stacked(p)
    stack = folded_stack(boom, layers.height_mm, row_mm=layers.row_mm)
    floor = strip_floor(boom) if triangle_floor else None
    if membrane_floor:
        floor = with_pair_floor(floor, boom)
    path = plate_stroke(m, boom.top, dep.u, travel, stack=stack, progress=progress, floor=floor)
    d, F = np.asarray(path.displacement_mm, float), np.asarray(path.load_N, float)
    # The first limit on the path before its first jump, located between steps as every path's is
    # (``events.path_events``); a path that jumps from a rising load (a bifurcation) peaks there.
    n1 = path.jumps[0]["step"] if path.jumps else len(d)
    arc = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(path.u[:n1], axis=0), axis=1))]
    limits, _, _ = path_events(d[:n1], F[:n1], arc)
    if limits:
        first = {"load_N": float(limits[0]["load_N"]), "displacement_mm": float(limits[0]["displacement_mm"])}
    elif path.jumps:
        first = {"load_N": float(F[n1 - 1]), "displacement_mm": float(d[n1 - 1])}
    else:
        first = None
    k0 = curves.initial_stiffness(d[:n1], F[:n1], first["load_N"] if first else None)
    pops = curves.drops(d, F)
    gaps = path.stack_gaps_mm
    heights = gaps + stack.folded_mm
    # folded: every module at (or pressed below) its kinematic 000 height, its last pop-in behind it
    folded = np.flatnonzero(np.all(heights <= folded_mm + FOLDED_MM, axis=1)) if gaps.size else np.zeros(0, int)
    lifted = np.flatnonzero(path.contacts == 0)
    stopped = path.stopped
    if path.crushed_hinge is not None:
        group = next((g for g, (_, h) in boom.groups.items() if path.crushed_hinge in h), "?")
        stopped += (f" (a {group} hinge: the triangle is crushed flat, which contact between the facets "
                    "and the crease walls, not in this model, would prevent)")
    return {
        "test": "compression",
        "inputs": _inputs(p, states=list(states), stroke_mm=float(stroke_mm), steps=len(travel)),
        "model": {**_describe(boom, dep.annealed), "plates": PLATES, **_options(m, vertex_web, wall_contact, facet_contact),
                  **({"facet_onset_mm": float(facet_onset_mm)} if facet_onset_mm else {}),
                  **({"membrane_floor_pairs": len(floor.pairs)} if membrane_floor else {}),
                  "prestress_held_by_continuation": dep.held_fraction,
                  "folded_height_mm": folded_mm, "stacked_height_mm": layers.height_mm,
                  "stacked_layers": layers.layers},
        "fitted": {**FITTED, "value_MPa": p.tpu.youngs_modulus_MPa},
        "initial_stiffness_N_per_mm": k0,
        "first_limit": first,
        # The first peak read by the rule the measured curves are (``curves.first_peak``: the first
        # drop of 3 % or 0.5 N), which passes a limit whose drop is a ripple.
        "first_peak": pops[0] if pops else None,
        "snap_throughs": pops,
        "jumps": [{k: float(v) for k, v in j.items() if k != "step"} for j in path.jumps],
        "last_pop_in_mm": pops[-1]["displacement_mm"] if pops else None,
        "folded_at_mm": float(d[folded[0]]) if len(folded) else None,
        "lift_off_mm": [float(d[i]) for i in lifted],
        "curve": {"displacement_mm": d.tolist(), "load_N": F.tolist()},
        "module_gaps_mm": gaps[-1].tolist() if gaps.size else [],
        "module_heights_mm": heights.tolist() if gaps.size else [],
        "reached_mm": float(d[-1]) if len(d) else 0.0,
        "converged": bool(path.converged),
        "stopped": stopped,
        "solver": "plate stroke (contact.plate_stroke)",
        "seconds": time.perf_counter() - t0,
    }


def _options(m, vertex_web: str, wall_contact: bool, facet_contact: bool) -> dict:
    """The model options a compression ran with, and what they put in the model (a check can see an
    option reached it): the vertex web, the walls' and facets' contact, the stops and membranes."""
    return {"vertex_web": vertex_web, "wall_contact": bool(wall_contact), "facet_contact": bool(facet_contact),
            "stops": len(m.stops), "membranes": len(m.webs)}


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
        limit's and the first peak's (by the data's rule) load and displacement, the number of snap-throughs.
    """
    c = curves.read_curve(measured_csv_path)
    meas = curves.summary(c.displacement_mm, c.load_N)

    def figures(doc):
        fl = doc.get("first_limit") or {}
        fp = doc.get("first_peak", fl) or {}   # a measured curve's first limit is its first peak
        return {"initial_stiffness_N_per_mm": doc.get("initial_stiffness_N_per_mm"),
                "first_limit_load_N": fl.get("load_N"), "first_limit_displacement_mm": fl.get("displacement_mm"),
                "first_peak_load_N": fp.get("load_N"), "first_peak_displacement_mm": fp.get("displacement_mm"),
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
        # inside the axes, wrapped: a long reason drawn beside them would squeeze the plot
        ax.plot([c["displacement_mm"][-1]], [c["load_N"][-1]], "x", color="k", ms=6)
        ax.text(0.98, 0.03, textwrap.fill("x: the model stops: " + doc["stopped"].split(":")[0], 48),
                transform=ax.transAxes, ha="right", va="bottom", fontsize=7)
    inp = doc.get("inputs", {})
    ax.set_title(f"{doc.get('test', '')}: {','.join(inp.get('states', []))}  "
                 f"(facets: {inp.get('materials', {}).get('facets', {}).get('name', '')})", fontsize=9)
    ax.set_xlabel("plate travel, mm" if doc.get("test") == "compression" else "ring travel, mm")
    ax.set_ylabel("load, N")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return figure_png(fig)  # no software stamp: the same document, the same bytes


__all__ = ["compression", "bending", "stiffness", "compare", "files", "FITTED", "strip_side"]
