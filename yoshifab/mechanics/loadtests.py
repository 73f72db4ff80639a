"""The paper's load tests (section 4.2) on the bar-and-hinge model, as documents a command prints.

``compression`` presses the boom between flat plates along its axis (the base ring held, the top ring
moved down by a rigid plate, displacement control); ``bending`` is the 3-point bending of the 5-module
sample (end modules 111, the centre module in the state asked for, loaded at the centre on a valley
crease or on a vertex); ``stiffness`` is the linear table of every state. Each returns a plain dict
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
from .contact import folded_stack, plate_stroke
from .events import path_events
from .model import DEFAULT_RESOLUTION, build, strip_side
from .prestress import deploy
from .solvers import arc_length

#: How the compression's plates meet the boom (contact.py), as every compression document says.
PLATES = ("bottom ring held; the top plate a one-sided contact on the top ring's nodes (active set: "
          "seated at the start, released when a node pulls, caught when it returns; x, y held by "
          "friction), moved down in steps (displacement control of the plate); each pop-in crossed by "
          "descending the total potential to the nearest stable state; each module stops at its folded "
          "height (a penalty on its mean height, the stacked facets)")

#: What the one fitted figure is, where it came from (docs/mechanics.md): every document carries it.
FITTED = {
    "figure": "tpu.youngs_modulus_MPa",
    "fitted_on": "tests/data/mechanics/TPU_Full_Expand_Test_1..7.csv (the pure-TPU 3-module sample, 111)",
    "target": "its initial stiffness, 19.0 N/mm (mean of 7, 20-60 % of the first peak)",
    "how": "the pure-TPU model is linear in E (every layer TPU), so E = E0 * 19.0 / k_model(E0)",
}

#: Plate travel per step of a compression, mm: fine enough to place the first peak to ~2 %.
STEP_MM = 0.1
#: ... for the first this many mm of the stroke (the first peak and the first pop-ins), and then
#: ``STROKE_STEP_MM`` per step: the whole stroke's pop-ins are located by the steps' cut-backs (a
#: jump lands within 1/16 of a step of where the equilibrium ended), not by the step itself.
FINE_MM = 3.0
STROKE_STEP_MM = 0.5
#: A module is folded when its height is within this of its folded (stacked) height, mm.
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


def _check_states(p: Params, states, default: str = "111") -> tuple[str, ...]:
    from ..kinematics.table1 import check_states

    if states is None:
        states = (default,) * p.modules
    if isinstance(states, str):
        states = tuple(s.strip() for s in states.split(","))
    try:
        return check_states(states)
    except ValueError as exc:
        raise ParamError("states", str(exc), "give one state per module, e.g. 111,111,111") from None


def _inputs(p: Params, **extra) -> dict:
    return {"design": {k: getattr(p, k) for k in ("n", "beta_deg", "length_mm", "modules", "d1_mm", "d2_mm",
                                                    "d3_mm", "t1_mm", "t2_mm", "t3_mm")},
            "materials": {k: {"name": m.name, "youngs_modulus_MPa": m.youngs_modulus_MPa,
                              "poisson_ratio": m.poisson_ratio} for k, m in (("tpu", p.tpu), ("facets", p.nylon))},
            **extra}


def _describe(boom, annealed: bool) -> dict:
    m, s = boom.model, boom.stack
    return {"kind": "bar and hinge (Liu & Paulino 2017; compliant creases after Zhu & Filipov 2019; "
                    "panels after Filipov et al. 2017)",
            "resolution": boom.resolution, "nodes": len(m.x0), "bars": len(m.bars), "hinges": len(m.hinges),
            "panel_membrane_N_per_mm": s.membrane_N_per_mm, "panel_bending_Nmm": s.bending_Nmm,
            "strip_eccentricity_mm": s.eccentricity_mm,
            "prestress": ("crease strips at rest in the folded state 000 (annealed folded, paper 4.1)"
                          if annealed else "none: the tested state is stress free"),
            "leaves_out": ["viscoelasticity (rate, relaxation, the drift between repeats)",
                           "contact between facets (channels closing, facets passing through each "
                           "other) beyond each module's folded height",
                           "plasticity and damage of the TPU", "gravity"]}


def compression(p: Params, states=None, stroke_mm: float = 6.0, steps: int | None = None,
                resolution: int = DEFAULT_RESOLUTION, annealed: bool = True, progress=None,
                strip_links: int = 1, strip_rest: str = "folded", wall_contact: bool = False) -> dict:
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

    Returns:
        The document (see the module docstring), and: ``snap_throughs`` the curve's load drops (by the
        rule the measured curves' pop-ins are counted with, ``curves.drops``), ``jumps`` every jump of
        the solver, ``last_pop_in_mm``, ``folded_at_mm`` (the travel at which every module is within
        ``FOLDED_MM`` of its folded height; None if not reached), ``lift_off_mm`` (the travels at which
        the boom stood clear of the plate), ``module_gaps_mm`` (each module above its folded height
        at the end); ``stopped`` says why the stroke ended early, if it did.
    """
    if not (isinstance(stroke_mm, (int, float)) and 0 < stroke_mm <= 1000):
        raise ParamError("stroke_mm", f"{stroke_mm!r} must be > 0 and <= 1000", "give stroke_mm=6 (past the first peak)")
    states = _check_states(p, states)
    travel = stroke_travel(float(stroke_mm), steps)
    t0 = time.perf_counter()
    dep = deploy(p, states, resolution, annealed, strip_links=strip_links, strip_rest=strip_rest,
                 wall_contact=wall_contact)
    boom = dep.boom
    folded_mm = build(p, ("000",) * len(states), resolution, strip_links=strip_links).height_mm / len(states)
    stack = folded_stack(boom, folded_mm)
    path = plate_stroke(boom.model, boom.top, dep.u, travel, stack=stack, progress=progress)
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
    stacked = np.flatnonzero(np.all(gaps <= FOLDED_MM, axis=1)) if gaps.size else np.zeros(0, int)
    lifted = np.flatnonzero(path.contacts == 0)
    stopped = path.stopped
    if path.crushed_hinge is not None:
        group = next((g for g, (_, h) in boom.groups.items() if path.crushed_hinge in h), "?")
        stopped += (f" (a {group} hinge: the triangle is crushed flat, which contact between the facets "
                    "and the crease walls, not in this model, would prevent)")
    return {
        "test": "compression",
        "inputs": _inputs(p, states=list(states), stroke_mm=float(stroke_mm), steps=len(travel)),
        "model": {**_describe(boom, dep.annealed), "plates": PLATES,
                  "folded_height_mm": folded_mm},
        "fitted": {**FITTED, "value_MPa": p.tpu.youngs_modulus_MPa},
        "initial_stiffness_N_per_mm": k0,
        "first_limit": first,
        "snap_throughs": pops,
        "jumps": [{k: float(v) for k, v in j.items() if k != "step"} for j in path.jumps],
        "last_pop_in_mm": pops[-1]["displacement_mm"] if pops else None,
        "folded_at_mm": float(d[stacked[0]]) if len(stacked) else None,
        "lift_off_mm": [float(d[i]) for i in lifted],
        "curve": {"displacement_mm": d.tolist(), "load_N": F.tolist()},
        "module_gaps_mm": gaps[-1].tolist() if gaps.size else [],
        "reached_mm": float(d[-1]) if len(d) else 0.0,
        "converged": bool(path.converged),
        "stopped": stopped,
        "solver": "plate stroke (contact.plate_stroke)",
        "seconds": time.perf_counter() - t0,
    }


def _pad_nodes(boom, module: int, where: str):
    """The ring fixture's contact: the centre module's panel nodes on the loaded side (those within a
    third of the module's radius of the side's outermost point, along the load), and the inward
    load direction. ``valley``: the side of a wall's middle (the mid vertex M_0, where a wall folds);
    ``vertex``: the opposite side, the rhombus-0 vertex line."""
    m = boom.model
    fac = boom.facets[12 * module:12 * module + 12]
    centre = fac[:, :3].reshape(-1, 3).mean(axis=0)
    target = fac[0, 0] if where == "valley" else fac[3, 3]
    inward = centre - target
    inward[2] = 0.0
    inward /= np.linalg.norm(inward)
    panel = np.flatnonzero(boom.panel_node)
    x = m.x0[panel]
    zlo, zhi = fac[..., 2].min(), fac[..., 2].max()
    within = (x[:, 2] > zlo + 0.25 * (zhi - zlo)) & (x[:, 2] < zhi - 0.25 * (zhi - zlo))
    depth = (x - target) @ inward  # 0 at the loaded point, growing inwards
    radius = float(np.linalg.norm((target - centre)[:2]))
    near = panel[within & (depth < radius / 3)]
    return near, inward


def _pad_stiffness(m, u0: np.ndarray, nodes: np.ndarray, inward: np.ndarray) -> float | None:
    """The pad's linear stiffness at the deployed state: the tangent there, the pad's nodes moved
    together along ``inward`` by a unit, the force it takes (one sparse factorization)."""
    import scipy.sparse as sp
    from scipy.sparse.linalg import splu

    from .elements import free_dofs, internal

    _, _, K = internal(m, u0)
    free = free_dofs(m)
    # The pad as a constraint: u_pad = s * inward; condense by a basis vector for the pad's DOFs.
    pad = (3 * nodes[:, None] + np.arange(3)).ravel()
    rest = np.setdiff1d(free, pad)
    g = np.zeros(m.n_dofs)
    g[pad] = np.tile(inward, len(nodes))
    Krr = sp.csc_array(K[rest][:, rest])
    Krp = K[rest][:, pad] @ g[pad]
    ur = splu(Krr).solve(-Krp)
    u = g.copy()
    u[rest] = ur
    k = float(g @ (K @ u))
    return k if k > 0 else None


def bending(p: Params, center_state: str = "111", load_side: str = "valley", span_mm: float | None = None,
            deflection_mm: float = 0.8, steps: int = 12, resolution: int = DEFAULT_RESOLUTION,
            annealed: bool = True, max_steps: int = 60) -> dict:
    """The paper's 3-point bending: 5 modules (111, 111, S, 111, 111), ends held, load at the centre.

    The end rings are held (the fixture's supports at the span's ends; the span is the boom's length,
    the paper does not publish its own); the load is a rigid pad pressing a third of the centre
    module's side at mid height towards the axis, on a valley crease or on a vertex, followed by arc
    length to ``deflection_mm`` of pad travel or ``max_steps`` arcs (through limits and snap-backs).

    Returns:
        The document: ``load_point_stiffness_N_per_mm`` (the linear stiffness at the pad), the curve of
        pad force against pad travel, ``first_limit`` and ``snap_throughs``.
    """
    import dataclasses

    if load_side not in ("valley", "vertex"):
        raise ParamError("load", f"{load_side!r} is not a load side", "use --load valley or --load vertex")
    (center_state,) = _check_states(p, [center_state])
    if not (deflection_mm > 0):
        raise ParamError("deflection_mm", f"{deflection_mm!r} must be > 0", "give deflection_mm=3")
    q = dataclasses.replace(p, modules=5)
    states = ("111", "111", center_state, "111", "111")
    t0 = time.perf_counter()
    dep = deploy(q, states, resolution, annealed, free_top=False)
    boom = dep.boom
    m = boom.model
    held = np.union1d(m.fixed, 3 * boom.top + 2)
    m = dataclasses.replace(m, fixed=held)
    nodes, inward = _pad_nodes(boom, 2, load_side)
    # The pad moves the loaded nodes together along the inward direction's dominant axis (a rigid
    # pad); arc length on the pad's force follows the path through its limits and snap-backs.
    ax = int(np.argmax(np.abs(inward)))
    sign = math.copysign(1.0, inward[ax])
    ctrl = 3 * nodes + ax
    k_lin = _pad_stiffness(m, dep.u, nodes, inward)
    f = np.zeros(m.n_dofs)
    f[ctrl] = sign / len(nodes)
    path = arc_length(m, f, f.copy(), d_max_mm=float(deflection_mm), steps=steps, max_steps=max_steps,
                      u0=dep.u, plate=ctrl, tol=1e-7)
    d, F = np.asarray(path.displacement_mm, float), np.asarray(path.load_N, float)
    ev = {"first_limit": ({"load_N": float(path.limits[0]["load_N"]),
                           "displacement_mm": float(path.limits[0]["displacement_mm"])} if path.limits else None),
          "snap_throughs": [{"load_N": float(x["load_N"]), "displacement_mm": float(x["displacement_mm"])}
                            for x in path.snap_throughs]}
    ev["initial_stiffness_N_per_mm"] = curves.initial_stiffness(
        d, F, ev["first_limit"]["load_N"] if ev["first_limit"] else None)
    span = span_mm if span_mm is not None else float(boom.height_mm)
    return {
        "test": "bending",
        "inputs": _inputs(q, states=list(states), center_state=center_state, load_side=load_side,
                          span_mm=span, deflection_mm=float(deflection_mm), steps=steps),
        "model": {**_describe(boom, dep.annealed), "supports": "both end rings held (span = the boom's length)",
                  "pad": f"{len(nodes)} nodes round the centre module's {load_side}, moved together along "
                         f"the {'xyz'[ax]} axis"},
        "fitted": {**FITTED, "value_MPa": p.tpu.youngs_modulus_MPa},
        "load_point_stiffness_N_per_mm": k_lin,
        "initial_stiffness_N_per_mm": ev["initial_stiffness_N_per_mm"],
        "first_limit": ev["first_limit"],
        "snap_throughs": ev["snap_throughs"],
        "curve": {"displacement_mm": d.tolist(), "load_N": F.tolist()},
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
