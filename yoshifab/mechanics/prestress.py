"""The deployed boom's prestress: the creases were annealed folded, so a popped state pulls on them.

The paper (section 4.1) anneals the welded sample folded flat into 000 (140 C, 15 min, held in a frame)
"to reduce tension along the crease lines": the TPU strips' stress-free fold is the folded state's.
Deployed into another state the strips are turned away from that rest, and the boom settles where
their moments balance the stretch of everything else. This module takes each crease strip's rest
angle from the same model built in 000 and relaxes the deployed model into that equilibrium, its base
ring held and its top ring free along the axis (standing on a plate, unloaded): the start of every test.
The panels keep the rest of the state they are in (the nylon is not annealed into a fold).
``annealed_rest`` gives the strips' rests as half their panels' fold per edge (the default takes the
folded model's own edge angles, which turns the inclined strips over: docs/mechanics.md);
``crease_folds`` says how far the relaxed creases are folded against the kinematic state and their rest.
With the walls' contact (``wall_contact=True``) the anneal also moves each crease's contact to its 000
fold where 000 pressed the walls together (the horizontal creases).

``relax`` is the relaxation: a continuation in the rest angles (``RAMP_STEPS`` increments, doubled
after each success up to ``MAX_RAMP``, halved on failure) with full Newton steps
(``newton_solve(line_search=False)``): a step here overshoots mostly along the stiff bars, which the
next full step puts right, and a line search that cuts the step also cuts the soft motion the step is
there to make (the default 3-module 111 took 166 factorizations with it, 35 without, to the same state
within 1e-9 mm). ``deploy`` is kept per process (memoized, its ``u`` read-only; ``forget_deployed``
drops them), so the tests of one design relax it once. Where the continuation's branch loses stability
before the whole prestress (a flat vertex's mode: docs/mechanics.md), ``deploy(..., settle_by="descent")``
goes on as a pop-in does, to the nearest stable state downhill at the whole prestress
(``contact.minimize``); by default it gives up there.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np

from ..errors import GeometryError, ParamError
from ..params import Params
from .contact import minimize
from .elements import Model, dihedral, free_dofs, stop_folds
from .floor import TriangleFloor, strip_floor
from .model import DEFAULT_RESOLUTION, Boom, build
from .newton import Space, newton_solve

#: Increments of the rest angles from the deployed state's to the annealed ones: the relaxation is
#: large (creases turned up to ~110 degrees) and Newton needs a continuation.
RAMP_STEPS = 10

#: The longest continuation step (a fraction of the whole relaxation) a run of successes grows to.
MAX_RAMP = 0.25

#: The shortest continuation step tried before the relaxation gives up (the state does not hold).
MIN_RAMP = 1.0 / 1024

#: Relaxed designs kept per process (each holds one displacement vector; the models are
#: ``model.cached_model``'s).
DEPLOYED_CACHE = 32


@dataclass(frozen=True)
class Deployed:
    """A boom relaxed in its state under the annealing prestress.

    Attributes:
        boom: the model, its crease hinges' rest angles the folded state's.
        u: (3N,) the relaxed displacements from the kinematic shape, mm (an equilibrium).
        annealed: True when the strips' rests are the folded state's (False: stress free as built).
        settle_mm: how far the top ring sank relaxing (mean), mm.
        held_fraction: the share of the prestress the continuation followed the state to: 1 when it
            held all of it; less when the rest was crossed by a descent (``deploy``'s ``settle_by``).
    """

    boom: Boom
    u: np.ndarray
    annealed: bool
    settle_mm: float
    held_fraction: float = 1.0


#: How the crease strips' annealed rest angles are taken (``deploy``'s ``strip_rest``): "folded", the
#: folded model's own hinge angles (the calibrated default); "half-fold", each strip edge turned by
#: half its panels' fold (``annealed_rest``; docs/mechanics.md says what it changes and why it is not
#: the default yet).
STRIP_RESTS = ("folded", "half-fold")

#: How ``deploy`` reaches the prestressed state (its ``settle_by``): "continuation" (the default) follows
#: the state from stress free to the whole prestress and gives up where that branch loses stability;
#: "descent" then goes on as a pop-in does (``contact.minimize``): to the nearest stable equilibrium
#: downhill at the whole prestress, from the branch's last stable state (docs/mechanics.md, sixth round:
#: the pure-TPU 111 on the vertex membrane has one, next to its symmetric branch).
SETTLES = ("continuation", "descent")


def _kept_per_process(deploy_fn):
    """``deploy`` memoized per process on its arguments (the states as a tuple), its ``u`` read-only:
    the state is shared by every caller, so none may change another's."""

    @functools.lru_cache(maxsize=DEPLOYED_CACHE)
    def kept(p, states, args, kwargs):
        dep = deploy_fn(p, states, *args, **dict(kwargs))
        dep.u.setflags(write=False)
        return dep

    @functools.wraps(deploy_fn)
    def deploy(p, states, *args, **kwargs):
        return kept(p, states if isinstance(states, str) else tuple(states), args, tuple(sorted(kwargs.items())))

    deploy.cache_clear = kept.cache_clear
    return deploy


@_kept_per_process
def deploy(p: Params, states, resolution: int = DEFAULT_RESOLUTION, annealed: bool = True,
           free_top: bool = True, strip_links: int = 1, *, strip_rest: str = "folded",
           wall_contact: bool = False, vertex_web: str = "bars", settle_by: str = "continuation") -> Deployed:
    """The boom of ``p`` in ``states``, relaxed under the annealing prestress (or stress free).

    Args:
        p: the design.
        states: the state of each module.
        resolution: the mesh resolution (``model.build``).
        annealed: take the crease strips' rest angles from the folded state (the print's history);
            False keeps the deployed shape stress free.
        free_top: relax with the top ring free along z (standing); False holds it (clamped ends).
        strip_links: links across each crease strip (``model.build``).
        strip_rest: "folded" (default) or "half-fold" (``STRIP_RESTS``).
        wall_contact: the crease walls' one-sided stops (``model.build``); the anneal sets them where
            000 pressed them together.
        vertex_web: the base round each vertex, "bars" (default) or "membrane" (``model.build``).
        settle_by: "continuation" (default) or "descent" (``SETTLES``): where the continuation's branch
            loses stability, descend to the nearest stable state at the whole prestress.

    Raises:
        ParamError: ``strip_rest`` or ``settle_by`` is not one of its choices.
        GeometryError: the relaxation does not converge (the state does not hold under its prestress).
    """
    if strip_rest not in STRIP_RESTS:
        raise ParamError("strip_rest", f"{strip_rest!r} is not one of {', '.join(STRIP_RESTS)}",
                         'give strip_rest="folded" (the default) or "half-fold"')
    if settle_by not in SETTLES:
        raise ParamError("settle_by", f"{settle_by!r} is not one of {', '.join(SETTLES)}",
                         'give settle_by="continuation" (the default) or "descent"')
    boom = build(p, states, resolution, strip_links=strip_links, wall_contact=wall_contact, vertex_web=vertex_web)
    m = boom.model
    if not annealed:
        return Deployed(boom, np.zeros(m.n_dofs), False, 0.0)
    folded = build(p, ("000",) * len(boom.states), resolution, strip_links=strip_links, wall_contact=wall_contact,
                   vertex_web=vertex_web)
    strips = boom.groups["strip"][1]
    if not np.array_equal(folded.model.hinges[strips], m.hinges[strips]):
        raise GeometryError("the folded and the deployed model do not share their crease hinges")
    start = m.hinge_rest.copy()
    target = start.copy()
    target[strips] = (folded.model.hinge_rest if strip_rest == "folded"
                      else annealed_rest(boom, folded.model.hinge_rest))[strips]
    if len(m.stops):
        # The anneal sets the walls too: where 000 folded a crease further towards its walls than
        # they meet (the horizontal creases, ~140 deg against 86), they were pressed into that
        # shape, and touch again only there.
        if not np.array_equal(folded.model.stops, m.stops):
            raise GeometryError("the folded and the deployed model do not share their crease walls")
        m = dataclasses.replace(m, stop_angle=np.maximum(m.stop_angle, _wrap(stop_folds(folded.model, folded.model.x0))))
    held = np.setdiff1d(m.fixed, 3 * boom.top + 2) if free_top else np.union1d(m.fixed, 3 * boom.top + 2)
    model = dataclasses.replace(m, hinge_rest=target)
    floor = strip_floor(dataclasses.replace(boom, model=model)) if settle_by == "descent" else None
    u, held_fraction = relax(m, start, target, held, boom.states, descend_floor=floor)
    sank = float(np.mean(u[3 * boom.top + 2]))
    return Deployed(dataclasses.replace(boom, model=model), u, True, sank, held_fraction)


def forget_deployed() -> None:
    """Drop every relaxed state ``deploy`` keeps (a benchmark's fresh start; the next call relaxes anew)."""
    deploy.cache_clear()


def relax(m: Model, start: np.ndarray, target: np.ndarray, held: np.ndarray, states=(),
          descend_floor: TriangleFloor | None = None) -> tuple[np.ndarray, float]:
    """The equilibrium of ``m`` with its hinges' rests turned from ``start`` to ``target``, DOFs ``held``.

    A continuation from the stress-free state (u = 0 at the rests ``start``), each step Newton with
    full steps from the last state, each state reached checked stable (a positive definite tangent).

    Args:
        m: the model (its own ``hinge_rest`` and ``fixed`` are replaced by the ramp's and ``held``).
        start, target: (H,) the hinges' rest angles at the start and at the end, rad.
        held: the DOFs held at zero.
        states: the boom's states, for the error's message.
        descend_floor: where a continuation step of ``MIN_RAMP`` fails, descend at the whole prestress
            from the last stable state to the nearest stable one (``contact.minimize``, this floor on
            the strips' triangles), instead of giving up; None (default) gives up.

    Returns:
        (3N,) the relaxed displacements, mm, and the share of the prestress the continuation held (1
        unless a descent took the rest).

    Raises:
        GeometryError: a continuation step of ``MIN_RAMP`` fails (the state does not hold), and, given
            ``descend_floor``, the descent finds no stable state either.
    """
    space = Space(m.n_dofs, free_dofs(dataclasses.replace(m, fixed=held)))
    zero = np.zeros(space.size)
    u = np.zeros(m.n_dofs)
    a, da = 0.0, 1.0 / RAMP_STEPS
    while a < 1.0:
        nxt = min(1.0, a + da)
        step = dataclasses.replace(m, hinge_rest=start + nxt * (target - start), fixed=held)
        r = newton_solve(step, space, u, zero, 1e-8, 40, allowed_negative=space.size, line_search=False)
        if r.converged and r.factor.negative == 0:
            a, u, da = nxt, r.u, min(2 * da, MAX_RAMP)
            continue
        da /= 2  # a continuation step too long for Newton (or past a fold): shorten it
        if da < MIN_RAMP:
            if descend_floor is not None:
                # The branch followed loses stability here (a bifurcation, or a fold of the branch):
                # the state goes on as a pop-in does, downhill to the nearest stable equilibrium.
                whole = dataclasses.replace(m, hinge_rest=target, fixed=held)
                landed = minimize(whole, space, u, floor=descend_floor, max_iterations=2000)
                if landed.converged:
                    return landed.u, a
            raise GeometryError(f"the deployed state {','.join(states)} does not settle under the "
                                f"annealing prestress (relaxation stopped at {a:.0%} of it"
                                f"{'; no stable state downhill either' if descend_floor is not None else ''})")
    return u, 1.0


def _wrap(a: np.ndarray) -> np.ndarray:
    """Angles wrapped into (-pi, pi]."""
    return np.pi - np.mod(np.pi - a, 2 * np.pi)


def _segments(boom: Boom) -> np.ndarray:
    """(S,) the panel-A edge hinge of every interior crease segment (its panel-B edge is the next
    hinge: ``model._build`` adds a segment's hinges as panel-A edge, panel-B edge, diagonal)."""
    m = boom.model
    wing_a, wing_b = boom.panel_node[m.hinges[:, 0]], boom.panel_node[m.hinges[:, 3]]
    hinges = boom.groups["strip"][1]
    edge_b = set(hinges[wing_b[hinges] & ~wing_a[hinges]].tolist())
    return np.array([h for h in hinges[wing_a[hinges] & ~wing_b[hinges]] if h + 1 in edge_b], dtype=np.int64)


def annealed_rest(boom: Boom, folded_rest: np.ndarray) -> np.ndarray:
    """The crease hinges' rest angles after the anneal in 000, on the deployed model ``boom``.

    A strip's two edges turn by half its panels' fold each: the strip folds with its panels. Taking
    the folded model's own edge angles instead is wrong where a crease folds far with its strip on
    the inside: there the strip's two ends, each hung ``eccentricity`` off its panel, pass each other
    (a 0.5 mm offset each side of a 1 mm channel cross beyond a 90 degree fold; the inclined creases
    of 000 fold 139 degrees), the folded model's strip points backwards, and its edge angles are
    180 degrees off the fold's half: the deployed creases would be driven to fold the wrong way (the
    print's base strip bulges there, it does not turn over). Every other hinge (diagonals, end-ring
    half channels) turns by its own change from the deployed state to 000, the short way round.

    Args:
        boom: the deployed model (its ``hinge_rest`` is the deployed state's, stress free).
        folded_rest: (H,) the same hinges' angles in the folded state 000.

    Returns:
        (H,) rest angles: the strips' from the anneal, the other hinges' unchanged.
    """
    start = boom.model.hinge_rest
    rest = start.copy()
    strips = boom.groups["strip"][1]
    rest[strips] = start[strips] + _wrap(folded_rest[strips] - start[strips])
    a = _segments(boom)
    fold = _wrap(folded_rest[a] + folded_rest[a + 1] - 2 * np.pi) - _wrap(start[a] + start[a + 1] - 2 * np.pi)
    rest[a] = start[a] + fold / 2
    rest[a + 1] = start[a + 1] + fold / 2
    return rest


def crease_folds(dep: Deployed) -> dict[str, dict[str, np.ndarray]]:
    """How far each printed crease is folded: kinematically, relaxed, and at its annealed rest.

    A crease strip's fold is the turn between its two panels, the sum of its two edge hinges' turns
    from flat (a one-link strip; a diagonal's warp is not a fold). In the kinematic 111 every crease
    is flat (the popped rhombi fold along their vertical diagonals, through the facets): a relaxed
    fold far from zero says the prestressed model has moved off the paper's shape.

    Returns:
        ``{"inclined" | "horizontal": {"kinematic_deg", "relaxed_deg", "rest_deg"}}``, (S,) arrays
        over the creases' interior segments (an end ring's half channel has one edge and is left out).
    """
    boom = dep.boom
    m = boom.model
    angles = {"kinematic_deg": dihedral(m.x0, m.hinges),
              "relaxed_deg": dihedral(m.x0 + dep.u.reshape(-1, 3), m.hinges),
              "rest_deg": m.hinge_rest}
    segments = _segments(boom)
    out = {}
    for kind in ("inclined", "horizontal"):
        a = segments[np.isin(segments, boom.groups["strip_" + kind][1])]
        out[kind] = {k: np.degrees(_wrap(v[a] + v[a + 1] - 2 * np.pi)) for k, v in angles.items()}
    return out
