"""The paper's 3-point bending test (section 4.2, Fig. 5b, c) on the bar-and-hinge model.

The 5-module sample (111, 111, S, 111, 111) is set in a rig the paper describes in words only:

* **Load sides.** "We bent the Yoshimura sample in two opposite directions: one involving loading on a
  valley crease and the other on a vertex": the same sample turned over, so one orientation of the
  centre module serves both sides. For n = 3 a rhombus's middle (its horizontal diagonal, the valley
  crease of the folded pattern) is diametrically opposite the mid vertex between the other two rhombi.
  The rhombus chosen is the centre state's odd one out (``loaded_rhombus``): in a 2 pop-out the folded
  rhombus, whose valley crease is the only one left (the popped rhombi's "disappear", section 2); so the
  valley load presses the folded rhombus and the vertex load the vertex between the two popped ones,
  which puts the popped facets on the compressed, loaded side under a vertex load, as the paper says of
  its snaps ("the popped-out facets, under compression in this loading condition, ... buckled").
* **The ring fixture** ("distributed the transverse load more evenly over Yoshimura's surface"): a rigid
  ring round the centre module, as wide as the module, whose inner face fits the module's outer envelope.
  Pressed across the boom it bears on the outermost nodes of the module's loaded half (those within
  ``RING_GAP`` of the envelope's radius about the collar's axis, on the half facing the load), which move
  together along the load and slide freely across it (frictionless, glued along the load: the ring
  does not lift off in the small travels asked for).
* **The supports**: a 3-point rig is simply supported. Each end ring is held by a rigid cap (stiff bars
  from every ring node to four cap nodes) pinned on the bending axis through the boom's axis: one end
  a pin, the other a roller (free along the boom's chord). The span is the distance between the pins;
  the paper does not publish it, so by default it is the 111 sample's length (5 module heights), the
  same for every centre state (a shorter 000 sample reaches the pins on rigid end fittings).

The frame of the rig: z along the chord from the base ring's centre to the top's, x the loaded side's
outward normal (the ring pushes along -x), y = z x x the bending axis. The bending angle is the
supports' relative rotation about y (the angle between the boom's end tangents, positive as the boom
sags under the ring), the moment the one at mid span, ``F span / 4``; the load-point stiffness is the
ring's force over its travel.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from ..errors import GeometryError, ParamError
from ..params import Params
from . import curves, facets
from .documents import FITTED, check_states, describe, inputs
from .elements import Model, free_dofs, internal
from .model import DEFAULT_RESOLUTION
from .prestress import deploy
from .solvers import arc_length, equilibrium

SIDES = ("valley", "vertex")

#: The centre module of the 5-module sample (0-based from the base).
CENTRE = 2

#: How far inside the ring's face (the envelope's radius) a node may sit and still bear on it, as a
#: fraction of that radius: 2 % (0.6 mm on the default design) takes the outermost line of nodes (a 111
#: module's vertex lines, a 000 module's vertices) and none of the facets' interiors.
RING_GAP = 0.02

#: The parts the end rings' reactions are let go in when the sample is set on its supports.
SETTLE_STEPS = 8

#: The folded rhombus's facets bear on each other in the rig (``facets``; docs/mechanics.md).
FACET_CONTACT = False


@dataclasses.dataclass(frozen=True)
class Rig:
    """The sample in the 3-point rig, unloaded.

    Attributes:
        model: the boom turned into the rig's frame with its two support caps.
        u0: (3N,) the rig's unloaded equilibrium (the annealing prestress settled on the supports).
        ring: (R,) the nodes the ring fixture bears on.
        ring_dofs: (R,) their DOFs along the load axis (x), moved together.
        angle: (3N,) ``angle @ (u - u0)`` is the bending angle, rad.
        span_mm: the distance between the supports' pins.
        chord_mm: the distance between the end rings' centres.
        boom: the boom as deployed (its original frame).
        annealed: the prestress was applied.
    """

    model: Model
    u0: np.ndarray
    ring: np.ndarray
    ring_dofs: np.ndarray
    angle: np.ndarray
    span_mm: float
    chord_mm: float
    boom: object
    annealed: bool


def loaded_rhombus(state: str) -> int:
    """The rhombus of a module whose middle faces the valley load: the odd one out of ``state`` (a 2
    pop-out's folded rhombus, a 1 pop-out's popped one), rhombus 0 when all three agree."""
    for j in range(3):
        others = {state[k] for k in range(3) if k != j}
        if len(others) == 1 and state[j] not in others:
            return j
    return 0


def _frame(boom, centre_state: str, side: str) -> np.ndarray:
    """Rows x, y, z of the rig's frame (see the module docstring), in the boom's coordinates."""
    x0 = boom.model.x0
    z = x0[boom.top].mean(axis=0) - x0[boom.bottom].mean(axis=0)
    z /= np.linalg.norm(z)
    fac = boom.facets[12 * CENTRE:12 * CENTRE + 12]
    j = loaded_rhombus(centre_state)
    rhombus = fac[3 + 2 * j:5 + 2 * j, :3].reshape(-1, 3).mean(axis=0)  # its two facets' corners
    s = rhombus - fac[:, :3].reshape(-1, 3).mean(axis=0)
    if side == "vertex":
        s = -s
    x = s - (s @ z) * z
    x /= np.linalg.norm(x)
    return np.array([x, np.cross(z, x), z])


def ring_nodes(x: np.ndarray, boom) -> np.ndarray:
    """The centre module's panel nodes the ring bears on, at positions ``x`` (N, 3) in the rig's frame:
    on the loaded half (x > the module's centre), within ``RING_GAP`` of the outermost radius about the
    collar's axis (z through the module's centre)."""
    per = int(boom.panel_node.sum()) // len(boom.facets)
    nodes = np.arange(12 * CENTRE * per, 12 * (CENTRE + 1) * per)
    c = x[nodes].mean(axis=0)
    rho = np.hypot(x[nodes, 0] - c[0], x[nodes, 1] - c[1])
    half = x[nodes, 0] > c[0]
    r_max = rho[half].max()
    return nodes[half & (rho >= (1 - RING_GAP) * r_max)]


def _caps(x: np.ndarray, boom, span_mm: float, radius_mm: float, k: float):
    """The support caps' nodes, bars and held DOFs: per end four nodes (two on the pin's axis y, one
    out along the chord, one along x) tied by stiff bars to each other and to every node of the end
    ring; the base pin held in x, y, z, the top one in x and y and its outer node in y (a roller)."""
    n = len(x)
    mid = 0.5 * (x[boom.bottom].mean(axis=0) + x[boom.top].mean(axis=0))
    new, bars, held, tilt = [], [], [], []
    for e, (ring, out) in enumerate(((boom.bottom, -1.0), (boom.top, 1.0))):
        pin = mid + np.array([0.0, 0.0, out * span_mm / 2])
        pts = [pin + [0, radius_mm, 0], pin - [0, radius_mm, 0], pin + [0, 0, out * radius_mm],
               pin + [radius_mm, 0, 0]]
        ids = n + len(new) + np.arange(4)
        new.extend(pts)
        bars += [(ids[a], ids[b]) for a in range(4) for b in range(a + 1, 4)]
        bars += [(g, c) for g in ring for c in ids]
        if e == 0:
            held += [3 * ids[a] + d for a in (0, 1) for d in range(3)]
        else:
            held += [3 * ids[a] + d for a in (0, 1) for d in (0, 1)] + [3 * ids[2] + 1]
        tilt.append(ids[2])
    new = np.array(new)
    xs = np.vstack([x, new])
    bars = np.array(bars, dtype=np.int64)
    lengths = np.linalg.norm(xs[bars[:, 0]] - xs[bars[:, 1]], axis=1)
    return new, bars, np.full(len(bars), k) * (radius_mm / lengths), np.array(held), tilt


def settle(m: Model, u: np.ndarray, centre_state: str = "", steps: int = SETTLE_STEPS) -> np.ndarray:
    """The equilibrium on the supports from ``u``, the state held by the end rings: the rings' reactions
    there (the prestress's, which the caps now carry) are let go in ``steps`` parts (halved where Newton
    fails), a Newton solve each (all at once, Newton overshoots on the soft sample).

    Raises:
        GeometryError: a step does not converge.
    """
    free = free_dofs(m)
    _, r0, _ = internal(m, u)
    f0 = np.zeros(m.n_dofs)
    f0[free] = r0[free]
    t, dt = 0.0, 1.0 / steps
    while t < 1.0:
        step = min(dt, 1.0 - t)
        eq = equilibrium(m, (1 - t - step) * f0, u0=u, tol=1e-9, max_iterations=40)
        if eq.converged:
            t, u = t + step, eq.u
            continue
        dt = step / 2  # a stiffening or softening stretch: smaller parts there
        if dt < 1.0 / (64 * steps):
            raise GeometryError(f"the {centre_state} sample does not settle on the supports ({t:.0%} of the "
                                f"end rings' reactions let go; residual {eq.residual_N:.2e} N)")
    return u


def rig(p: Params, centre_state: str = "111", load_side: str = "valley", span_mm: float | None = None,
        resolution: int = DEFAULT_RESOLUTION, annealed: bool = True, wall_contact: bool = False,
        facet_contact: bool = FACET_CONTACT, vertex_web: str = "bars", settle_by: str = "continuation",
        facet_onset_mm: float = 0.0) -> Rig:
    """The 5-module sample with centre ``centre_state`` in the 3-point rig, settled and unloaded
    (``wall_contact``: the crease walls' one-sided stops, ``model.build``; off by default, as for
    compression; ``facet_contact``: a folded rhombus's two facets bear on each other, ``facets``;
    ``facet_onset_mm``: the gap over which that contact's moment rises from zero, ``facets.facet_contact``
    (0, the default: sharp; opt-in, a layer height: the path can follow its onset);
    ``vertex_web``: the base round each vertex, "bars" or "membrane", ``model.build``; ``settle_by``: how
    the prestress is reached, ``prestress.SETTLES``).

    Raises:
        ParamError: a bad state, side or span (shorter than the sample).
        GeometryError: the sample does not settle on its supports.
    """
    if load_side not in SIDES:
        raise ParamError("load", f"{load_side!r} is not a load side", "use --load valley or --load vertex")
    (centre_state,) = check_states(p, [centre_state])
    q = dataclasses.replace(p, modules=5)
    states = ("111", "111", centre_state, "111", "111")
    dep = deploy(q, states, resolution, annealed, free_top=False, wall_contact=wall_contact,
                 vertex_web=vertex_web, settle_by=settle_by)  # both end rings held (u = 0 there)
    boom, m = dep.boom, dep.boom.model
    frame = _frame(boom, centre_state, load_side)
    x = m.x0 @ frame.T
    u = (dep.u.reshape(-1, 3) @ frame.T).ravel()
    chord = float(np.linalg.norm(x[boom.top].mean(axis=0) - x[boom.bottom].mean(axis=0)))
    full = 5 * float(np.ptp(boom.facets[:12, :, 2]))  # the 111 sample's length (its modules all alike)
    span = full if span_mm is None else float(span_mm)
    if not (np.isfinite(span) and span >= chord - 1e-6 and span <= 10 * full):
        raise ParamError("span_mm", f"{span_mm!r} must be at least the sample's length, {chord:.1f} mm "
                         f"(and at most {10 * full:.0f} mm)", f"give --span {full:.1f} (the 111 sample's length)")
    radius = float(np.max(np.hypot(x[boom.bottom, 0] - x[boom.bottom, 0].mean(),
                                   x[boom.bottom, 1] - x[boom.bottom, 1].mean())))
    new, cap_bars, cap_k, held, tilt = _caps(x, boom, span, radius, float(m.bar_k.max()))  # as the links
    ends = np.concatenate([boom.bottom, boom.top])
    released = np.setdiff1d(m.fixed, (3 * ends[:, None] + np.arange(3)).ravel())
    if facet_contact:
        m = facets.with_contact(m, facets.facet_contact(boom, q, facet_onset_mm))
    rigged = dataclasses.replace(m, x0=np.vstack([x, new]), bars=np.vstack([m.bars, cap_bars]),
                                 bar_k=np.concatenate([m.bar_k, cap_k]), fixed=np.union1d(released, held))
    u = np.concatenate([u, np.zeros(3 * len(new))])
    u = settle(rigged, u, centre_state)
    ring = ring_nodes(x + u[:3 * len(x)].reshape(-1, 3), boom)
    angle = np.zeros(rigged.n_dofs)
    angle[3 * np.array(tilt)] = 1.0 / radius  # the base cap's outer node moves -x, the top's +x
    return Rig(rigged, u, ring, 3 * ring, angle, span, chord, boom, dep.annealed)


def unit_travel(r: Rig):
    """The tangent ``K`` at the unloaded rig and the displacement ``u`` with the ring's nodes moved
    together along -x by a unit (free across it), everything else in equilibrium (one factorization)."""
    import scipy.sparse as sp
    from scipy.sparse.linalg import splu

    m = r.model
    _, _, K = internal(m, r.u0)
    K = sp.csr_array(K)
    rest = np.setdiff1d(free_dofs(m), r.ring_dofs)
    u = np.zeros(m.n_dofs)
    u[r.ring_dofs] = -1.0
    u[rest] = splu(sp.csc_array(K[rest][:, rest])).solve(-(K[rest][:, r.ring_dofs] @ u[r.ring_dofs]))
    return K, u


def facet_stops(r: Rig) -> int:
    """The index of the rig's first facet-contact stop (``rig(..., facet_contact=True)`` appends them
    after the walls'): ``len(r.model.stops)`` when it has none.

    Raises:
        ParamError: the sample has a folded rhombus but the rig was built without its contact.
    """
    first = len(r.boom.model.stops)
    if len(r.model.stops) == first and len(facets.folded_pairs(r.boom)):
        raise ParamError("facet_contact", "the rig was built without its folded rhombus's contact",
                         "build it with rig(..., facet_contact=True)")
    return first


def linear_response(r: Rig, facets_bearing: bool = False) -> dict:
    """The ring's linear stiffness and the bending stiffness at the unloaded rig (``unit_travel``).

    ``facets_bearing``: read them with a folded rhombus's two facets bearing on each other at the
    unloaded rig (``facets.bearing``; the rig built with ``facet_contact=True``), where the anneal's
    prestress has sprung its fold open (``flap``): the stiffness the ring meets once its travel has shut
    the flap (a valley load; on a vertex the travel opens it and nothing bears). Off (the default), the
    figures are the open flap's, as the rig is."""
    if facets_bearing:
        # One-sided: a stop the ring's travel opens does not bear; the set that bears is the one whose
        # stops all close along the travel it gives (found in a few passes; none on a vertex load).
        first, base = facet_stops(r), r
        which = np.ones(len(r.model.stops) - first, bool)
        for _ in range(len(which) + 1):
            r = dataclasses.replace(base, model=facets.bearing(base.model, base.u0, first, which))
            K, u = unit_travel(r)
            closes = facets.closing(r.model, r.u0, u, first) >= 0.0
            if np.array_equal(closes, which):
                break
            which = closes
        r = dataclasses.replace(base, model=facets.bearing(base.model, base.u0, first, which))
    K, u = unit_travel(r)
    g = np.zeros(r.model.n_dofs)
    g[r.ring_dofs] = -1.0
    force = float(g @ (K @ u))  # the ring's push, N per mm of travel
    theta = float(r.angle @ u)
    moment = force * r.span_mm / 4
    return {"load_point_stiffness_N_per_mm": force if force > 0 else None,
            "bending_stiffness_Nmm_per_rad": moment / theta if force > 0 and theta > 0 else None,
            "angle_per_mm_rad": theta}


def flap(r: Rig) -> dict:
    """How far a folded rhombus's facets stand apart at the unloaded rig (the rig built with
    ``facet_contact=True``) and how fast the ring's travel shuts them (linear, ``unit_travel``):
    ``gap_deg`` (each facet stop's, ``facets.gaps``: the diagonal's segments, then the collapsed vertex),
    ``closing_deg_per_mm`` (``facets.closing``, positive: towards contact) and ``travel_mm``, the
    ring's travel at which the first of them would bear at that rate (None if none closes)."""
    first = facet_stops(r)
    _, u = unit_travel(r)
    gap = np.degrees(facets.gaps(r.model, r.u0, first))
    rate = np.degrees(facets.closing(r.model, r.u0, u, first))
    shut = gap[rate > 0] / rate[rate > 0]
    return {"gap_deg": gap.tolist(), "closing_deg_per_mm": rate.tolist(),
            "travel_mm": float(shut.min()) if shut.size else None}


def bending(p: Params, center_state: str = "111", load_side: str = "valley", span_mm: float | None = None,
            deflection_mm: float = 4.0, steps: int = 15, resolution: int = DEFAULT_RESOLUTION,
            annealed: bool = True, max_steps: int = 400, wall_contact: bool = False,
            facet_contact: bool = FACET_CONTACT, vertex_web: str = "bars", settle_by: str = "continuation",
            facet_onset_mm: float = 0.0) -> dict:
    """The paper's 3-point bending: 5 modules (111, 111, S, 111, 111) simply supported, the ring
    fixture round the centre module pressed on a valley crease or on a vertex (module docstring).

    Args:
        p: the design.
        center_state: the centre module's state S.
        load_side: "valley" or "vertex".
        span_mm: the supports' span (default the 111 sample's length); at least the sample's length.
        deflection_mm: the ring's travel to follow, mm (> 0), by arc length (through limits and
            snap-backs) in at most ``max_steps`` arcs; the default reaches the 2 pop-out's snap on a
            vertex (the paper's one nonlinear case; it comes at ~3.2 mm).
        steps, resolution, annealed: the first arc (``arc_length``), the mesh, the prestress.
        max_steps: the most arcs (a 2 pop-out's path takes ~300 to its limit: its arcs stay short).
        wall_contact: the crease walls' one-sided stops (``rig``).
        facet_contact: a folded rhombus's facets bear on each other (``rig``, ``facets``).
        facet_onset_mm: the gap over which that contact comes on (``rig``; 0: sharp).
        vertex_web: the base round each vertex, "bars" (default) or "membrane" (``rig``).
        settle_by: how the prestress is reached (``rig``; ``prestress.SETTLES``).

    Returns:
        The document: ``load_point_stiffness_N_per_mm`` and ``bending_stiffness_Nmm_per_rad`` (linear,
        at the unloaded rig), the curve of ring force against ring travel, the ``moment_angle`` curve
        (``angle_rad``, ``moment_Nmm``), ``first_limit`` and ``snap_throughs``.
    """
    if not (isinstance(deflection_mm, (int, float)) and deflection_mm > 0):
        raise ParamError("deflection_mm", f"{deflection_mm!r} must be > 0", "give deflection_mm=4 (the default)")
    t0 = time.perf_counter()
    r = rig(p, center_state, load_side, span_mm, resolution, annealed, wall_contact, facet_contact, vertex_web,
            settle_by, facet_onset_mm)
    lin = linear_response(r)
    f = np.zeros(r.model.n_dofs)
    f[r.ring_dofs] = -1.0 / len(r.ring)  # 1 N in all along -x; f . u is then the ring's travel
    path = arc_length(r.model, f, f.copy(), d_max_mm=float(deflection_mm), steps=steps, max_steps=max_steps,
                      u0=r.u0, plate=r.ring_dofs, tol=1e-7)
    d, F = np.asarray(path.displacement_mm, float), np.asarray(path.load_N, float)
    angle = (np.asarray(path.u) - r.u0) @ r.angle
    event = lambda x: {"load_N": float(x["load_N"]), "displacement_mm": float(x["displacement_mm"]),  # noqa: E731
                       "moment_Nmm": float(x["load_N"]) * r.span_mm / 4,
                       "angle_rad": float(angle[x["step"]]) if "step" in x else None,
                       **({"drop_N": float(x["drop_N"])} if "drop_N" in x else {})}
    first = event(path.limits[0]) if path.limits else None
    (centre_state,) = check_states(p, [center_state])
    return {
        "test": "bending",
        "inputs": inputs(dataclasses.replace(p, modules=5), states=["111", "111", centre_state, "111", "111"],
                         center_state=centre_state, load_side=load_side, span_mm=r.span_mm,
                         deflection_mm=float(deflection_mm), steps=steps, wall_contact=wall_contact,
                         facet_contact=facet_contact, vertex_web=vertex_web, settle_by=settle_by,
                         **({"facet_onset_mm": float(facet_onset_mm)} if facet_onset_mm else {})),
        "model": {**describe(r.boom, r.annealed),
                  "supports": f"simply supported: rigid caps on the end rings, pinned on the bending axis "
                              f"{r.span_mm:.1f} mm apart (base a pin, top a roller along the chord); "
                              f"the sample's chord {r.chord_mm:.1f} mm",
                  "fixture": f"a rigid ring round the centre module bearing on {len(r.ring)} outermost nodes "
                             f"of its {load_side} half, moved together along the load, free across it",
                  "loaded_rhombus": loaded_rhombus(centre_state),
                  "bending_angle": "the supports' relative rotation about the bending axis (rad)",
                  "moment": "F span / 4 at mid span (N mm)"},
        "fitted": {**FITTED, "value_MPa": p.tpu.youngs_modulus_MPa},
        "span_mm": r.span_mm,
        "load_point_stiffness_N_per_mm": lin["load_point_stiffness_N_per_mm"],
        "bending_stiffness_Nmm_per_rad": lin["bending_stiffness_Nmm_per_rad"],
        "initial_stiffness_N_per_mm": curves.initial_stiffness(d, F, first["load_N"] if first else None),
        "first_limit": first,
        "snap_throughs": [event(x) for x in path.snap_throughs],
        "curve": {"displacement_mm": d.tolist(), "load_N": F.tolist()},
        "moment_angle": {"angle_rad": angle.tolist(), "moment_Nmm": (F * r.span_mm / 4).tolist()},
        "converged": bool(path.converged),
        "stopped": path.stopped,
        "solver": path.method,
        "seconds": time.perf_counter() - t0,
    }


__all__ = ["CENTRE", "RING_GAP", "Rig", "SIDES", "bending", "facet_stops", "flap", "linear_response", "loaded_rhombus",
           "rig", "unit_travel", "ring_nodes"]
