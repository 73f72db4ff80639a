"""Contact in the compression test: the plates, the folded stack, and the stroke under the moving plate.

The real test presses the boom between two flat plates, the top one moving down at a fixed speed; the
boom stands on the bottom one and may lift off the top one (the load is never a pull), and its modules
fold until their facets stack. Here:

* **the top plate** is a plane at ``z = z0 - s`` (``s`` its travel, the control parameter) against
  the top ring's nodes, one-sided: an **active set** (``plate_stroke``). A node in contact has its
  ``z`` prescribed at the plane (its reaction is the plate's load on it); a node whose reaction turns
  into a pull is released, a free node that reaches the plane is caught. An active set, not a
  penalty, because while every node touches the plate it is exactly the old displacement control of
  the ring (the first peak does not move), and no penalty stiffness has to be chosen against the
  boom's stiff link bars. The ring starts seated: each of its nodes touches the plate at its height
  in the starting state (the relaxed ring is uneven by ~0.03 mm; the print's ring is one flat part
  and the measured curves start with a ~0.4 mm seating toe, which is where that is taken up). The
  ring's ``x, y`` stay held throughout (the plates hold the rings by
  friction while they touch; a ring that lifts off keeps its place in the model, an approximation
  that only matters while the load is zero). The bottom ring is held (it never lifts: the load
  presses it down).
* **the folded stack** (``folded_stack``, ``stack_terms``): a module cannot shorten below its
  stacked height, where its printed layers lie on each other (``stacking.stacked``: the most facets a
  line along the axis crosses in a folded module, four, times the sheet's ``t3 + t1 + t2``: 4.8 mm
  for the default design); between its kinematic 000 height (11.03 mm, where rigid facets would lock)
  and that, the model's own elements carry the folded module. A penalty on the mean height of each
  module (between the mean ``z`` of the rings that bound it), a plane-against-ring contact per module,
  and row by row on each node of its mid ring, held half the stacked height off each of its rings (on
  its mean alone a module was pressed through itself). A penalty here because the contact is
  between moving rings (no single DOF to prescribe); it acts only once a module is pressed that thin.
* **across a pop-in** (``minimize``): a quasi-static test really jumps where the equilibrium it
  followed ends (a snap-back of the boom under a held plate) or turns unstable (a bifurcation): the
  step then minimizes the total potential at the new plate position (Newton on the potential, its
  tangent shifted to positive definite while it is not, an Armijo line search on the energy, and a step
  along the tangent's negative mode at a saddle; far from convergence on a tangent positive definite
  a step ago, the step by GMRES preconditioned with that factor, the inertia read afresh at every
  small residual), so it lands in the nearest *stable* equilibrium
  downhill, which is what a damped dynamic jump reaches, without integrating the dynamics (the drop's
  path through time is not asked for, only where it lands and the load there).
* **the strips' floor** (``floor.TriangleFloor``, optional in ``minimize`` and ``plate_stroke``): its
  penalty joins the potential, and a descent step or a plate step that would crush a strip triangle
  or fold a hinge through flat is refused (halved, or taken as a jump).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..errors import ParamError
from .elements import Model, energy as element_energy, free_dofs, internal
from .floor import TriangleFloor, floor_into
from .newton import Factor, Space, extent_mm, floor_N, krylov_solve, newton_solve, softest_mode
from .paths import GROWTH

__all__ = ["Descent", "FoldedStack", "Stroke", "energy", "flattest_hinge", "folded_stack", "minimize", "plate_stroke",
           "stack_terms"]

#: The folded stack's penalty, N/mm of a module's mean height below its folded height: ~100x the
#: deployed boom's axial stiffness (~40 N/mm), so a module folded under 100 N sinks ~0.01 mm into it.
STACK_N_PER_MM = 5000.0

#: A contact node's reaction (N) above which it is pulling on the plate (released), and a free node's
#: height above the plate (mm) at which it has reached it (caught): rounding, not physics.
PULL_N = 1e-7
REACH_MM = 1e-9

#: ``minimize``'s shift (a fraction of the tangent's diagonal) at or under which the unshifted tangent
#: is tried again: the shift's floor (1e-6) and the decade above it (the descent's start, 1e-5).
PLAIN_MU = 1.5e-5


@dataclass(frozen=True)
class FoldedStack:
    """The folded-stack contact of a boom: module ``k`` spans rings ``k`` and ``k + 1``.

    Two kinds of contact row, each a one-sided penalty ``k/2 min(0, gap)^2``: a module's mean height
    at least its stacked height (``folded_mm``), and, row by row, each node of a module's mid ring at
    least ``row_mm`` (the layers a row piles) above the mean of the ring below it and below the ring
    above it: a module cannot be pressed flat through itself, its mid vertices passing its rings.

    Attributes:
        heights: (M, 3N) sparse rows ``a_k`` with ``a_k . u`` the change of module k's mean height, mm.
        rest_mm: (M,) each module's mean height in the reference state, mm.
        folded_mm: the height at which a module's contact engages (its stacked layers), mm.
        k_N_per_mm: the penalty stiffness.
        contacts: (R, 3N) every contact row (the M modules' first, then the rows' nodes), or None for
            the modules' only.
        contact_rest_mm: (R,) each contact row's value in the reference state, mm.
        contact_floor_mm: (R,) where each engages, mm.
    """

    heights: sp.csr_array
    rest_mm: np.ndarray
    folded_mm: float
    k_N_per_mm: float = STACK_N_PER_MM
    contacts: sp.csr_array | None = None
    contact_rest_mm: np.ndarray | None = None
    contact_floor_mm: np.ndarray | None = None

    def heights_mm(self, u: np.ndarray) -> np.ndarray:
        """(M,) each module's mean height at ``u``, mm."""
        return self.rest_mm + self.heights @ u

    def gaps_mm(self, u: np.ndarray) -> np.ndarray:
        """(M,) each module's height above its contact height, mm (negative: pressed into the stack)."""
        return self.heights_mm(u) - self.folded_mm

    def contact_gaps_mm(self, u: np.ndarray) -> np.ndarray:
        """(R,) every contact row's gap, mm (negative: pressed): the modules', then the rows' nodes."""
        if self.contacts is None:
            return self.gaps_mm(u)
        return self.contact_rest_mm + self.contacts @ u - self.contact_floor_mm

    def rows(self) -> sp.csr_array:
        """(R, 3N) the contact rows whose gaps ``contact_gaps_mm`` gives."""
        return self.heights if self.contacts is None else self.contacts


def _ring_planes(boom) -> tuple[np.ndarray, np.ndarray]:
    """(M+1, 3) centroids and unit normals (up) of the boom's kinematic rings, base first.

    Ring ``k`` is the base ring of module ``k`` (the top ring for ``k = M``): the corners of the
    facets ``model._kinematic_facets`` lists twelve a module, its first three based on that ring and
    its last three on the one above. A 1 or 2 pop-out module tilts its top ring, so a ring is a
    plane, not a height.
    """
    F = boom.facets
    M = len(boom.states)
    rings = [F[12 * k:12 * k + 3, 1] for k in range(M)] + [F[12 * M - 3:12 * M, 2]]
    c = np.array([r.mean(axis=0) for r in rings])
    n = np.array([np.cross(r[1] - r[0], r[2] - r[0]) for r in rings])
    n *= np.sign(n[:, 2:3]) / np.linalg.norm(n, axis=1, keepdims=True)
    return c, n


def folded_stack(boom, folded_mm: float, k_N_per_mm: float = STACK_N_PER_MM,
                 row_mm: float | None = None) -> FoldedStack:
    """The folded-stack contact of ``boom`` (a ``model.Boom``): each module stopped at ``folded_mm``.

    ``compression`` gives it the stacked height (``stacking.stacked``), not the kinematic 000 height:
    a folded module pressed below its kinematic height is the elements' to carry.

    The rings are the base ground nodes, the nodes within a fifth of the lower adjacent module's
    height of each kinematic ring between modules (measured normal to the ring's plane: the
    horizontal creases there and their strip ends), and the top ground nodes; a module's height is
    the difference of its two rings' mean ``z``. With ``row_mm``, each node within a fifth of a
    module's height of its middle plane (the mid vertices, the valley creases and their strips) is
    held ``row_mm`` above the mean ``z`` of the ring below and below the ring above.

    Raises:
        ParamError: a ring or a module's middle holds no node (a state the rings cannot be found in).
    """
    m = boom.model
    M = len(boom.states)
    x = m.x0
    z = x[:, 2]
    c, n = _ring_planes(boom)
    H = np.linalg.norm(np.diff(c, axis=0), axis=1)                     # (M,) each module's height
    near = lambda p0, normal, h: np.flatnonzero(np.abs((x - p0) @ normal) < 0.2 * h)  # noqa: E731
    rings = [np.asarray(boom.bottom)]
    rings += [near(c[k], n[k], min(H[k - 1], H[k])) for k in range(1, M)]
    rings.append(np.asarray(boom.top))
    middles = [near((c[k] + c[k + 1]) / 2, (n[k] + n[k + 1]) / np.linalg.norm(n[k] + n[k + 1]), H[k])
               for k in range(M)]
    wanted = [*((f"ring {k}", r) for k, r in enumerate(rings))]
    if row_mm is not None:
        wanted += [(f"the middle of module {k}", r) for k, r in enumerate(middles)]
    for k, nodes in wanted:
        if len(nodes) == 0:
            raise ParamError("states", f"{','.join(boom.states)}: no node of the model lies at {k}",
                             "compress a boom whose modules stand on level rings (000 and 111 in any order)")
    rows, cols, vals = [], [], []
    rest = np.empty(M)
    for k in range(M):
        lo, hi = rings[k], rings[k + 1]
        rows += [k] * (len(lo) + len(hi))
        cols += list(3 * hi + 2) + list(3 * lo + 2)
        vals += [1.0 / len(hi)] * len(hi) + [-1.0 / len(lo)] * len(lo)
        rest[k] = z[hi].mean() - z[lo].mean()
    A = sp.csr_array((vals, (rows, cols)), shape=(M, m.n_dofs))
    if row_mm is None:
        return FoldedStack(A, rest, float(folded_mm), float(k_N_per_mm))
    r, c_, v, rest_rows = [], [], [], []
    for k in range(M):
        sides = ((rings[k], n[k], 1.0), (rings[k + 1], n[k + 1], -1.0))  # above the ring below; below the one above
        for j in middles[k]:
            for ring, normal, sign in sides:
                # Normal to the ring's plane (along z when it is level); a node that starts nearer
                # the ring than a row's height is not a layer resting on it (in a tilted module's
                # middle) and gets no row.
                gap = sign * float(x[j] @ normal - (x[ring] @ normal).mean())
                if gap <= row_mm:
                    continue
                axes = np.flatnonzero(normal != 0.0)
                row = M + len(rest_rows)
                r += [row] * (len(axes) * (1 + len(ring)))
                c_ += [3 * j + a for a in axes] + [3 * i + a for i in ring for a in axes]
                v += [sign * normal[a] for a in axes] + [-sign * normal[a] / len(ring) for i in ring for a in axes]
                rest_rows.append(gap)
    R = M + len(rest_rows)
    B = sp.csr_array((v, (r, c_)), shape=(R, m.n_dofs))
    C = sp.csr_array(sp.vstack([A, B[M:]]))
    floor = np.r_[np.full(M, float(folded_mm)), np.full(len(rest_rows), float(row_mm))]
    return FoldedStack(A, rest, float(folded_mm), float(k_N_per_mm), C, np.r_[rest, rest_rows], floor)


def stack_terms(stack: FoldedStack, u: np.ndarray):
    """The folded stack's penalty at ``u``: ``(energy N mm, force (3N,) N, tangent or None)``.

    Energy ``k/2 min(0, gap)^2`` per contact row; the tangent is ``k a a^T`` for each row pressed
    (None when none is, so the elements' tangent keeps its sparsity).
    """
    g = stack.contact_gaps_mm(u)
    pressed = g < 0.0
    n = stack.heights.shape[1]
    if not pressed.any():
        return 0.0, np.zeros(n), None
    k = stack.k_N_per_mm
    A = stack.rows()[pressed]
    gp = g[pressed]
    f = k * (A.T @ gp)
    K = k * (A.T @ A)
    return 0.5 * k * float(gp @ gp), np.asarray(f).reshape(-1), sp.csr_array(K)


def energy(model: Model, u: np.ndarray, stack: FoldedStack | None = None, floor: TriangleFloor | None = None) -> float:
    """The total potential at ``u`` (no external work: the plates' loads are reactions), N mm: every
    element's (the walls' stops and the vertex membranes too, when built), the stack's, the floor's."""
    e = element_energy(model, u)
    if stack is not None:
        g = np.minimum(stack.contact_gaps_mm(u), 0.0)
        e += 0.5 * stack.k_N_per_mm * float(g @ g)
    if floor is not None:
        e += floor.energy(u, model)
    return e


def _total(model, u, stack, floor=None):
    """The total potential's energy, force and tangent at ``u``: the elements', the floor's (added
    into the elements' own sparsity, ``floor.floor_into``) and the folded stack's; nothing pressed
    adds exactly nothing."""
    e, f, K = internal(model, u)
    if floor is not None:
        e2, f2, K = floor_into(floor, model, u, K)
        e, f = e + e2, f + f2
    if stack is not None:
        e2, f2, K2 = stack_terms(stack, u)
        if K2 is not None:
            e, f, K = e + e2, f + f2, sp.csr_array(K + K2)
    return e, f, K


@dataclass(frozen=True)
class Descent:
    """Where ``minimize`` ended: the state, whether it is a stable equilibrium, the iterations taken,
    and the factorized tangent there (None unless converged)."""

    u: np.ndarray
    converged: bool
    iterations: int
    factor: Factor | None


def minimize(model: Model, space: Space, u: np.ndarray, stack: FoldedStack | None = None, tol: float = 1e-9,
             max_iterations: int = 400, max_move_mm: float = 1.0, floor: TriangleFloor | None = None) -> Descent:
    """The nearest stable equilibrium downhill of ``u`` in ``space`` (the other DOFs as given).

    Newton on the total potential: where the tangent is not positive definite it is shifted by
    ``mu (|diag K| + a floor)`` (``mu`` raised tenfold until it is), so each step goes down; an Armijo line search
    on the energy takes the step, no longer than ``max_move_mm`` at any DOF (a jump crosses the
    energy landscape in short steps, not one long one into a far valley); at a stationary point that
    is not a minimum (a saddle: the tangent has a negative pivot) it steps along the softest mode,
    downhill, and goes on. Converged: the residual at the tolerance and the tangent positive definite.
    With a ``floor``, its penalty is in the potential and the line search refuses a step that takes a
    guarded triangle below ``GUARD_FRACTION`` of its floor or across its axis (``TriangleFloor.allows``):
    halved instead, as a step that would invert an element is.
    """
    u = u.copy()
    extent = extent_mm(model)
    e = energy(model, u, stack, floor)
    mu_last, decaying = 1e-5, True
    last_plain = None      # the last unshifted factor, positive definite: the next step's preconditioner
    for it in range(max_iterations + 1):
        _, f, K = _total(model, u, stack, floor)
        g = space.reduce(f)
        res = float(np.linalg.norm(g))
        small = res <= tol * max(float(np.linalg.norm(f)), 1e-12) + floor_N(K, extent + float(np.abs(u).max()))
        du, fac, stable = None, None, False
        if not small and last_plain is not None:
            # Far from convergence on a tangent that was positive definite a step ago: the Newton step
            # by GMRES on this tangent, preconditioned by that factor (no factorization), taken if it
            # still goes down; the inertia is read again where it decides (at a small residual).
            q = krylov_solve(space, K, last_plain, -g)
            if q is not None and float(g @ q) < 0.0:
                du = q
        if du is None:
            last_plain = None
            # The unshifted tangent is factorized only where it may be positive definite: at a small
            # residual (the convergence test needs its inertia) or once the shift has decayed to its
            # floor. While the last iteration needed a shift above that, the tangent is taken as still
            # indefinite and the shift loop starts at once (its first trial a decade below the last
            # shift): a factorization an iteration saved, where they were half the descent's time.
            plain = small or mu_last <= PLAIN_MU
            fac = space.factorize(K) if plain else None
            stable = plain and fac.lu is not None and not fac.singular and fac.negative == 0
            if small and stable:
                return Descent(u, True, it, fac)
        if it == max_iterations:
            break
        if du is not None:
            pass
        elif stable:
            last_plain = fac
            du = -fac.solve(g)
        elif small:
            # A saddle: leave it along its negative mode, whichever way is downhill.
            _, mode = softest_mode(fac)
            if mode is None:
                break
            du = 1e-3 * max_move_mm * mode / np.abs(mode).max()
            if energy(model, u - space.expand(du), stack, floor) < energy(model, u + space.expand(du), stack, floor):
                du = -du
        else:
            diag = K.diagonal()
            # A DOF whose own stiffness vanishes (a crushed triangle's) still gets a shift.
            floor_diag = 1e-3 * float(np.abs(diag).mean())
            every = np.arange(len(diag))  # (a COO diagonal: scipy 1.11 has no diags_array)
            # Start a decade below the last shift that worked (the landscape changes slowly), unless
            # that decade failed last time too: then at the last shift itself.
            mu, shifted = max(mu_last * 0.1, 1e-6) if decaying else mu_last, None
            first = mu
            while mu < 1e3:
                shift = sp.csr_array((mu * (np.abs(diag) + floor_diag), (every, every)), shape=K.shape)
                shifted = space.factorize(sp.csr_array(K + shift))
                if shifted.lu is not None and not shifted.singular and shifted.negative == 0:
                    break
                mu *= 10.0
            else:
                break
            mu_last, decaying = mu, mu == first
            du = -shifted.solve(g)
        big = float(np.abs(du).max())
        if big > max_move_mm:
            du *= max_move_mm / big
        slope = float(g @ du)
        alpha = 1.0
        for _ in range(30):
            trial = u + space.expand(alpha * du)
            e_try = energy(model, trial, stack, floor)
            if (floor is None or floor.allows(u, trial, model)) and e_try <= e + 1e-4 * alpha * min(slope, 0.0) + 1e-13 * abs(e):
                break
            alpha *= 0.5
        else:
            break
        u, e = trial, e_try
    return Descent(u, False, it, None)


@dataclass(frozen=True)
class Stroke:
    """A plate-controlled stroke: the top plate's travel, the load it carries, and what happened.

    Attributes:
        displacement_mm: (S,) the plate's travel from the start, mm, at every state reached: the steps
            asked for, the cut steps before a jump, and each jump's landing (at the same travel as the
            state it jumped from: the drop a machine records).
        load_N: (S,) the plate's load (>= 0: the sum of the contact nodes' reactions), N.
        contacts: (S,) how many top-ring nodes touch the plate.
        stack_gaps_mm: (S, M) each module's height above its folded height (empty without a stack).
        jumps: each step across which the equilibrium followed ended and the boom jumped to another
            (a pop-in): ``{"displacement_mm", "load_N" (before), "to_load_N" (after), "step"}``.
        u: (S, 3N) the states.
        converged: the stroke was followed to its end.
        stopped: why it ended early, if it did.
        iterations: Newton (or descent) iterations over the whole stroke.
        crushed_hinge: the hinge whose triangle the failed descent crushed flat (``flattest_hinge``),
            when that is why the stroke stopped; else None.
    """

    displacement_mm: np.ndarray
    load_N: np.ndarray
    contacts: np.ndarray
    stack_gaps_mm: np.ndarray
    jumps: list
    u: np.ndarray
    converged: bool
    stopped: str | None
    iterations: int
    crushed_hinge: int | None = None


def _jump(model, c, u, f, active, s_new, stack, tol, floor=None):
    """Where the boom lands when the plate reaches ``s_new`` and the state ``u`` has no equilibrium
    nearby: ``minimize`` with the active set corrected until it holds; (u, f, active, factor,
    iterations), or the state the descent reached when it failed."""
    act = active | (c.z0 + u[c.dofs] > c.z_plate0 - s_new)
    its = 0
    for _ in range(2 * len(c.nodes) + 2):
        desc = minimize(model, c.space(act), c.place(u, act, s_new), stack, tol, floor=floor)
        its += desc.iterations
        if not desc.converged:
            return desc.u
        _, f_new, _ = _total(model, desc.u, stack, floor)
        nxt = c.update(desc.u, f_new, act, s_new)
        if nxt is None:
            return desc.u, f_new, act, desc.factor, its
        u, act = desc.u, nxt
    return u


def flattest_hinge(model: Model, u: np.ndarray) -> tuple[int, float]:
    """The hinge whose wing lies nearest its axis at ``u`` and that distance, mm: a triangle crushed
    flat (a wing on its axis) has no fold angle, and its force grows without bound."""
    if not len(model.hinges):
        return -1, np.inf
    x = model.x0 + u.reshape(-1, 3)
    i, j, k, l = model.hinges.T
    axis = x[k] - x[j]
    length = np.linalg.norm(axis, axis=1)
    h1 = np.linalg.norm(np.cross(x[i] - x[j], axis), axis=1) / length
    h2 = np.linalg.norm(np.cross(x[l] - x[j], axis), axis=1) / length
    h = np.minimum(h1, h2)
    worst = int(np.argmin(h))
    return worst, float(h[worst])


class _Contact:
    """The plate's active set and the solve spaces it makes (one per set, each keeping its order)."""

    def __init__(self, model: Model, nodes: np.ndarray, seated: np.ndarray):
        self.model, self.nodes = model, np.asarray(nodes, dtype=np.int64)
        self.dofs = 3 * self.nodes + 2
        self.z0 = model.x0[self.nodes, 2]
        # Each node's contact level at the start: the ring seated on the plate (see plate_stroke).
        self.z_plate0 = np.asarray(seated, dtype=float)
        self.free = free_dofs(model)
        self.spaces: dict[bytes, Space] = {}

    def space(self, active: np.ndarray) -> Space:
        key = active.tobytes()
        if key not in self.spaces:
            self.spaces[key] = Space(self.model.n_dofs, np.setdiff1d(self.free, self.dofs[active]))
        return self.spaces[key]

    def place(self, u: np.ndarray, active: np.ndarray, s: float) -> np.ndarray:
        u = u.copy()
        u[self.dofs[active]] = self.z_plate0[active] - s - self.z0[active]
        return u

    def update(self, u: np.ndarray, f: np.ndarray, active: np.ndarray, s: float) -> np.ndarray | None:
        """The active set corrected at a solved state (None when it already holds): pulling nodes
        released, free nodes that reached the plate caught."""
        pull = active & (f[self.dofs] > PULL_N)
        above = ~active & (self.z0 + u[self.dofs] > self.z_plate0 - s + REACH_MM)
        if not pull.any() and not above.any():
            return None
        new = active.copy()
        if pull.any():
            # Release the node pulling hardest only: releasing one redistributes the others' loads.
            new[np.flatnonzero(pull)[np.argmax(f[self.dofs][pull])]] = False
        new |= above
        return new

    def load(self, f: np.ndarray, active: np.ndarray) -> float:
        return float(-f[self.dofs][active].sum())


def plate_stroke(model: Model, plate_nodes, u0: np.ndarray, travel_mm, stack: FoldedStack | None = None,
                 tol: float = 1e-9, max_iterations: int = 25, cutbacks: int = 4, progress=None,
                 floor: TriangleFloor | None = None) -> Stroke:
    """Follow the top plate through ``travel_mm`` (its travel at each step, mm, from ``u0``'s contact).

    Each step solves the equilibrium at the plate's new position from the last state (Newton, its
    reached state checked stable, the active set corrected until no node pulls and none passes the
    plate); a step that fails is cut in half up to ``cutbacks`` times; where even the shortest fails
    (the equilibrium followed has ended, or turned unstable) the boom jumps: ``minimize`` at that
    plate position, recorded in ``jumps``.

    Args:
        model: the bar-and-hinge model; the plate nodes' ``z`` must be free, their ``x, y`` held.
        plate_nodes: the nodes the plate touches (the top ring), all in contact at ``u0``.
        u0: the starting equilibrium (e.g. the relaxed, prestressed boom, free of load).
        travel_mm: the plate's travel at each recorded step, mm (increasing: pressing; may decrease).
        stack: the folded stack's contact, or None.
        floor: the crease strips' triangle floor (``strip_floor``), or None: a step whose state takes a
            triangle below its guard is refused (cut, or taken as a jump), as the descent's are.
        tol, max_iterations: Newton's tolerance and iterations per step.
        cutbacks: halvings of a failing step before it is taken as a jump.
        progress: optional callable(fraction).
    """
    travel = np.asarray(travel_mm, dtype=float).reshape(-1)
    if travel.size == 0 or not np.all(np.isfinite(travel)):
        raise ParamError("travel_mm", "must be a non-empty list of finite plate positions", "give e.g. [0.1, 0.2]")
    nodes = np.asarray(plate_nodes, dtype=np.int64)
    c = _Contact(model, nodes, model.x0[nodes, 2] + u0[3 * nodes + 2])
    assemble = None if stack is None and floor is None else (lambda v: _total(model, v, stack, floor))
    active = np.ones(len(nodes), dtype=bool)
    u = c.place(u0, active, 0.0)
    _, f, _ = _total(model, u, stack, floor)
    out_d, out_F, out_n, out_g, out_u, jumps = [0.0], [c.load(f, active)], [int(active.sum())], [], [u.copy()], []
    gaps = (lambda v: stack.gaps_mm(v)) if stack is not None else (lambda v: np.zeros(0))
    out_g.append(gaps(u))
    s, iterations = 0.0, 0
    _, _, K0 = _total(model, u, stack, floor)
    # (factor, tangent, active set) of the last state reached, for the predictor
    last = (c.space(active).factorize(K0), K0, active)
    step_ref = None        # (|du|, dh) of the last continuous step, for the continuity check

    def solve(u, act, s_new):
        """Newton at plate travel s_new from the state u, the active set corrected; (u, f, act) or None.

        The first solve starts from the tangent predictor (the free DOFs following the plate's move as
        the last tangent says) and must stay on the branch: corrected by under half the predictor's
        move, and moving at most ``GROWTH`` times as far as the last step for its size (otherwise
        Newton went to another branch: a jump that the descent must find, not a step).
        """
        nonlocal iterations
        space = c.space(act)
        u_pred = c.place(u, act, s_new)
        factor = None
        if last is not None and np.array_equal(last[2], act) and last[0].lu is not None:
            factor = last[0]
            delta = u_pred - u
            u_pred = u_pred - space.expand(factor.solve(space.reduce(last[1] @ delta)))
        first = True
        for _ in range(2 * len(nodes) + 2):
            r = newton_solve(model, space, u_pred, np.zeros(space.size), tol, max_iterations, factor=factor,
                             assemble=assemble, krylov=True)
            iterations += r.iterations
            if not r.converged or r.end_unstable or (floor is not None and not floor.allows(u, r.u, model)):
                return None
            if first:
                moved = float(np.linalg.norm(u_pred - u))
                if np.linalg.norm(r.u - u_pred) > 0.5 * moved + 1e-12 * (1 + np.linalg.norm(u)):
                    return None
                if step_ref is not None and (np.linalg.norm(r.u - u)
                                             > GROWTH * step_ref[0] * abs(s_new - s) / step_ref[1] + 1e-12):
                    return None
                first = False
            new = c.update(r.u, r.f_int, act, s_new)
            if new is None:
                return r.u, r.f_int, act, r.factor, r.K
            act, factor = new, None
            space = c.space(act)
            u_pred = c.place(r.u, act, s_new)
        return None

    def record():
        out_d.append(float(s)), out_F.append(c.load(f, active)), out_n.append(int(active.sum()))
        out_g.append(gaps(u)), out_u.append(u.copy())

    stopped, crushed = None, None
    for k, target in enumerate(travel):
        h = target - s
        h_min = abs(h) * 2.0**-cutbacks
        while abs(target - s) > 1e-12 * max(1.0, abs(target)):
            h = np.sign(target - s) * min(abs(h), abs(target - s))
            got = solve(u, active, s + h)
            if got is not None:
                u_new, f, act_new, fac, K = got
                step_ref = (float(np.linalg.norm(u_new - u)), abs(h)) if np.array_equal(act_new, active) else None
                u, active, s = u_new, act_new, s + h
                last = (fac, K, active)
                h *= 2.0  # grow back after a cut, up to what is left of the step
                record()
                continue
            if abs(h) > h_min * (1 + 1e-9):
                h *= 0.5
                continue
            # The equilibrium followed has ended (or turned unstable): the boom jumps.
            landed = _jump(model, c, u, f, active, s + h, stack, tol, floor)
            if not isinstance(landed, tuple):
                stopped = (f"the jump at plate travel {s + h:.4g} mm (load {c.load(f, active):.4g} N) found "
                           "no stable equilibrium (the descent did not converge)")
                worst, height = flattest_hinge(model, landed)
                if height < 1e-3 * extent_mm(model):
                    crushed = worst
                    stopped += (f": hinge {worst}'s triangle is crushed flat on the way (a wing "
                                f"{height:.2g} mm from its axis)")
                break
            before = c.load(f, active)
            u, f, active, fac, its = landed
            iterations += its
            s += h
            _, _, K = _total(model, u, stack, floor)
            last, step_ref = (fac, K, active), None
            jumps.append({"displacement_mm": float(s), "load_N": float(before), "to_load_N": c.load(f, active),
                          "step": len(out_d)})
            record()
        if stopped:
            break
        if progress:
            progress((k + 1) / len(travel))
    return Stroke(np.asarray(out_d), np.asarray(out_F), np.asarray(out_n), np.asarray(out_g), jumps,
                  np.asarray(out_u), stopped is None, stopped, iterations, crushed)
