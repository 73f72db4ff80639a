"""Linear stiffness of a state: one factorization, four loads; and the same for many designs at once.

For a fixed angle, crease length and state the model's stiffness matrix is a sum over element groups
of one figure of the layer stack times a fixed matrix (``model.GROUPS``): the panel bars scale with
the laminate's membrane stiffness, the panel hinges with its bending stiffness, the crease strips of
each kind with ``E t3 / d`` (bars) and ``E t3^3 / d`` (hinges), the web with ``E t3``. The geometry
moves a little with the channels (each facet is shrunk by half a channel) and with the eccentricity;
the fast path keeps the base design's geometry and changes only the figures (its error against the
full model is held by a test and shown by the benchmark). It projects each group's matrix on a Ritz
basis (the static responses of the base design and of designs with one figure scaled up or down),
so that a design's stiffness is a few small dense solves, batched over designs with numpy.
"""

from __future__ import annotations

import dataclasses
import math
from functools import lru_cache

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from ..kinematics.table1 import STATES, chain
from ..params import Params
from .elements import Model, free_dofs, internal
from .model import DEFAULT_RESOLUTION, GROUPS, build

#: The loads of the linear table, in the top frame.
LOADS = ("axial", "bending_x", "bending_y", "torsion")


def _loads(boom, frame: np.ndarray) -> np.ndarray:
    """(3N, 4) unit loads on the top ring: axial (down the top frame's z), transverse along its x
    and y (a tip force), and a unit torque about its z; the measure of each is its transpose."""
    m = boom.model
    top = boom.top
    R, o = frame[:3, :3], frame[:3, 3]
    ex, ey, ez = R[:, 0], R[:, 1], R[:, 2]
    f = np.zeros((m.n_dofs, 4))
    r = m.x0[top] - o
    r = r - (r @ ez)[:, None] * ez
    tang = np.cross(ez, r)
    for col, vec in ((0, -ez), (1, ex), (2, ey)):
        f[3 * top[:, None] + np.arange(3), col] = vec / len(top)
    f[3 * top[:, None] + np.arange(3), 3] = tang / float(np.sum(r * r))
    return f


#: The top plate's bars (a rigid cap bonded to the top ring) over the model's stiffest bar.
CAP_FACTOR = 10.0


def _free_model(boom) -> Model:
    """The model with its base ring held and a rigid cap on its top ring (every two of the top
    ring's ground nodes joined by a stiff bar), free, for the tip loads."""
    m, b, t = boom.model, boom.bottom, boom.top
    i, j = np.triu_indices(len(t), 1)
    cap = np.c_[t[i], t[j]]
    cap = cap[np.linalg.norm(m.x0[cap[:, 0]] - m.x0[cap[:, 1]], axis=1) > 1e-6]  # ends of two half strips meet
    k = np.full(len(cap), CAP_FACTOR * float(m.bar_k.max()))
    return dataclasses.replace(m, bars=np.vstack([m.bars, cap]), bar_k=np.r_[m.bar_k, k],
                               fixed=(3 * b[:, None] + np.arange(3)).ravel())


def state_stiffness(p: Params, state: str, resolution: int = DEFAULT_RESOLUTION) -> dict:
    """The linear stiffness of a boom of ``p.modules`` modules all in ``state`` (base ring held).

    Returns:
        ``axial_N_per_mm`` (a force down the top's axis over the top ring's mean travel along it),
        ``bending_x_N_per_mm`` and ``bending_y_N_per_mm`` (a tip force along the top frame's x, and
        along its y: the plane through the rhombus-0 vertex and the opposite wall's valley crease),
        ``torsion_Nmm_per_rad``, ``mass_g`` and the per-gram axial and bending figures.
    """
    states = (state,) * p.modules
    boom = build(p, states, resolution)
    frame = chain(p.beta_deg, states, p.length_mm)[-1]
    m = _free_model(boom)
    _, _, K = internal(m, np.zeros(m.n_dofs))
    free = free_dofs(m)
    f = _loads(boom, frame)
    lu = splu(sp.csc_array(K[free][:, free]))
    u = np.zeros_like(f)
    u[free] = lu.solve(f[free])
    flex = np.einsum("ij,ij->j", f, u)  # the measure of each load is the load itself (unit loads)
    k = 1.0 / flex
    # the torque column is a unit torque over sum r^2: its measure is the mean twist angle
    mass = mass_g(p)
    return {"axial_N_per_mm": float(k[0]), "bending_x_N_per_mm": float(k[1]), "bending_y_N_per_mm": float(k[2]),
            "torsion_Nmm_per_rad": float(k[3]), "mass_g": mass,
            "axial_N_per_mm_per_g": float(k[0]) / mass, "bending_y_N_per_mm_per_g": float(k[2]) / mass}


def mass_g(p: Params) -> float:
    """The printed boom's mass, closed form (:func:`_mass_arrays` for one design)."""
    return float(_mass_arrays(p, {"d1": p.d1_mm, "d2": p.d2_mm, "t1": p.t1_mm, "t2": p.t2_mm, "t3": p.t3_mm}))


# ------------------------------------------------------------------------------------ the fast path

def group_scales(stack, d1_mm: float, d2_mm: float) -> np.ndarray:
    """(G,) the figure each element group's stiffness is proportional to (``model.GROUPS`` order)."""
    s = stack
    e_t = s.strip_stretch_N_per_mm2()
    return np.array([s.membrane_N_per_mm, s.crease_stretch(d1_mm), s.crease_stretch(d2_mm), e_t, s.membrane_N_per_mm])


def _stack_arrays(p: Params, cases: dict) -> dict:
    """Per-case layer figures (vectorized ``stack.layer_stack``)."""
    n = len(next(iter(cases.values()))) if cases else 1
    get = lambda k, default: np.broadcast_to(np.asarray(cases.get(k, default), float), (n,))  # noqa: E731
    t1, t2, t3 = get("t1_mm", p.t1_mm), get("t2_mm", p.t2_mm), get("t3_mm", p.t3_mm)
    d1, d2 = get("d1_mm", p.d1_mm), get("d2_mm", p.d2_mm)
    Et, Eb = get("tpu.youngs_modulus_MPa", p.tpu.youngs_modulus_MPa), get("nylon.youngs_modulus_MPa", p.nylon.youngs_modulus_MPa)
    nut, nub = p.tpu.poisson_ratio, p.nylon.poisson_ratio
    qt, qb = Et / (1 - nut ** 2), Eb / (1 - nub ** 2)
    z = [(0 * t3, t3, qt), (t3, t3 + t1, qb), (t3 + t1, t3 + t1 + t2, qt)]
    a = sum(q * (z1 - z0) for z0, z1, q in z)
    zn = sum(q * (z1 ** 2 - z0 ** 2) / 2 for z0, z1, q in z) / a
    D = sum(q * ((z1 - zn) ** 3 - (z0 - zn) ** 3) / 3 for z0, z1, q in z)
    e_t = qt * t3
    d_s = qt * t3 ** 3 / 12
    # a crease: the strip in series with its two TPU wall bands, less the laminate bands (stack.Stack)
    tw = t3 + t1 + t2
    walls_a = 2 * p.d3_mm * (1 / (qt * tw) - 1 / a)
    walls_d = 2 * p.d3_mm * (1 / (qt * tw ** 3 / 12) - 1 / D)
    crease = {f"{k}_{i}": 1 / np.maximum(d / f + w, 1e-3 * d / f)
              for i, d in ((1, d1), (2, d2)) for k, f, w in (("stretch", e_t, walls_a), ("bend", d_s, walls_d))}
    return {"A": a, "D": D, "e_t": e_t, "d_s": d_s, "d1": d1, "d2": d2, "n": n, "t1": t1, "t2": t2, "t3": t3,
            **crease}


@dataclasses.dataclass(frozen=True)
class Reduced:
    """A state's stiffness as group matrices on a Ritz basis: ``K = sum_g c_g K_g``.

    Attributes:
        bars: (G, r, r) reduced matrices of each group's bars at unit figure.
        hinges: (G, r, r) the same for its hinges (which scale with the bending figures).
        loads: (r, 4) the four unit loads on the basis.
    """

    bars: np.ndarray
    hinges: np.ndarray
    loads: np.ndarray


def _group_matrices(boom, d1: float, d2: float) -> tuple[list, list, dict, dict]:
    """Each group's bar and hinge stiffness matrices at unit figure (the base design's divided out)."""
    m = _free_model(boom)
    free = free_dofs(m)
    stack = boom.stack
    bar_fig = dict(zip(GROUPS, group_scales(stack, d1, d2)))
    hinge_fig = {"panel": stack.bending_Nmm, "strip_inclined": stack.crease_bending(d1),
                 "strip_horizontal": stack.crease_bending(d2), "web": 1.0, "link": 1.0}
    kb, kh = [], []
    cap = np.arange(len(boom.model.bars), len(m.bars))
    # The groups are bars and hinges only: a model's stops and membranes (none in the default build)
    # would otherwise be counted once in every group's part.
    m = dataclasses.replace(m, stops=None, stop_sign=None, stop_angle=None, stop_k=None, stop_band=None, webs=None,
                            web_pairs=None, web_q=None)
    for g in GROUPS:
        bi, hi = boom.groups[g]
        if g == "link":
            bi = np.r_[bi, cap]
        part = dataclasses.replace(m, bars=m.bars[bi], bar_k=m.bar_k[bi] / bar_fig[g], hinges=m.hinges[:0],
                                   hinge_k=m.hinge_k[:0], hinge_rest=m.hinge_rest[:0])
        kb.append(internal(part, np.zeros(m.n_dofs))[2][free][:, free])
        part = dataclasses.replace(m, bars=m.bars[:0], bar_k=m.bar_k[:0], hinges=m.hinges[hi],
                                   hinge_k=m.hinge_k[hi] / hinge_fig[g], hinge_rest=m.hinge_rest[hi])
        kh.append(internal(part, np.zeros(m.n_dofs))[2][free][:, free])
    return kb, kh, bar_fig, hinge_fig


@lru_cache(maxsize=64)
def reduced(p: Params, state: str, resolution: int = DEFAULT_RESOLUTION):
    """The reduced model of ``p``'s boom in ``state`` (cached per design: the sweep's base design)."""
    states = (state,) * p.modules
    boom = build(p, states, resolution)
    frame = chain(p.beta_deg, states, p.length_mm)[-1]
    m = _free_model(boom)
    free = free_dofs(m)
    kb, kh, bar_fig, hinge_fig = _group_matrices(boom, p.d1_mm, p.d2_mm)
    f = _loads(boom, frame)[free]
    c_bar = np.array([bar_fig[g] for g in GROUPS])
    c_hinge = np.array([hinge_fig[g] for g in GROUPS])
    vecs = []
    # Ritz vectors: the static responses of the base design and of designs with one figure scaled.
    trials = [np.ones(2 * len(GROUPS))]
    for i in range(2 * len(GROUPS)):
        for s in (0.2, 5.0):
            t = np.ones(2 * len(GROUPS))
            t[i] = s
            trials.append(t)
    for t in trials:
        K = sum(c_bar[g] * t[g] * kb[g] + c_hinge[g] * t[len(GROUPS) + g] * kh[g] for g in range(len(GROUPS)))
        vecs.append(splu(sp.csc_array(K)).solve(f))
    V, _ = np.linalg.qr(np.hstack(vecs))
    rb = np.array([V.T @ (k @ V) for k in kb])
    rh = np.array([V.T @ (k @ V) for k in kh])
    return Reduced(rb, rh, V.T @ f), c_bar, c_hinge


def fast_stiffness(p: Params, cases: dict | None = None, state: str = "111",
                   resolution: int = DEFAULT_RESOLUTION) -> dict:
    """Axial and bending stiffness (and per gram) of many designs at once, on ``p``'s geometry.

    Args:
        p: the base design (angle, crease length, modules, materials' Poisson ratios and densities).
        cases: arrays (one entry per design) of any of ``t1_mm``, ``t2_mm``, ``t3_mm``, ``d1_mm``,
            ``d2_mm``, ``tpu.youngs_modulus_MPa``, ``nylon.youngs_modulus_MPa``; None: the base design.
        state: the state of every module.

    Returns:
        Arrays ``axial_N_per_mm``, ``bending_x_N_per_mm``, ``bending_y_N_per_mm``, ``torsion_Nmm_per_rad``,
        ``mass_g``, ``axial_N_per_mm_per_g``, ``bending_y_N_per_mm_per_g``.
    """
    red, c_bar0, c_hinge0 = reduced(p, state, resolution)
    s = _stack_arrays(p, cases or {})
    n = s["n"]
    c_bar = np.stack([s["A"], s["stretch_1"], s["stretch_2"],
                      s["e_t"] * (s["d1"] + s["d2"]) / (p.d1_mm + p.d2_mm), s["A"]], axis=1)
    # The web's bars are a channel wide: they scale with E t3 times the channels' width.
    c_hinge = np.stack([s["D"], s["bend_1"], s["bend_2"], np.ones(n), np.ones(n)], axis=1)
    # hinge figures as the model defines them (with 1 - nu^2): D_s = E t^3 / 12 (1 - nu^2)
    K = np.einsum("ng,gij->nij", c_bar, red.bars) + np.einsum("ng,gij->nij", c_hinge, red.hinges)
    u = np.linalg.solve(K, np.broadcast_to(red.loads, (n,) + red.loads.shape))
    flex = np.einsum("ij,nij->nj", red.loads, u)
    k = 1.0 / flex
    mass = _mass_arrays(p, s)
    return {"axial_N_per_mm": k[:, 0], "bending_x_N_per_mm": k[:, 1], "bending_y_N_per_mm": k[:, 2],
            "torsion_Nmm_per_rad": k[:, 3], "mass_g": mass, "axial_N_per_mm_per_g": k[:, 0] / mass,
            "bending_y_N_per_mm_per_g": k[:, 2] / mass}


def _mass_arrays(p: Params, s: dict) -> np.ndarray:
    """The printed boom's mass for arrays (or scalars) of the channels and thicknesses ``s`` (d1, d2, t1,
    t2, t3) on ``p``'s geometry: the base sheet (less nothing: the relief holes are ~0.1 %), the facet
    bodies (each facet inset by the wall ``d3``, scaled about its incentre by (r - d3) / r), the walls
    round them and the cover."""
    beta = math.radians(p.beta_deg)
    L = p.length_mm
    w = L / 2 * math.tan(beta)
    g1, g2 = s["d1"] + 2 * p.d3_mm, s["d2"] + 2 * p.d3_mm
    period = L + 2 * g1 / math.sin(beta)
    sheet = p.n * period * 2 * p.modules * (w + g2)
    facets = 2 * p.n * 2 * p.modules
    area = L * w / 2
    r_in = 2 * area / (L + 2 * math.hypot(L / 2, w))
    body = area * max(0.0, (r_in - p.d3_mm) / r_in) ** 2
    vol_tpu = sheet * s["t3"] + facets * ((area - body) * s["t1"] + area * s["t2"])
    vol_body = facets * body * s["t1"]
    return (vol_tpu * p.tpu.density_g_cm3 + vol_body * p.nylon.density_g_cm3) / 1000.0


def fast_states(p: Params, resolution: int = DEFAULT_RESOLUTION) -> dict:
    """The linear table of all 8 states of one design by the fast path (reduced models cached per
    geometry): ``{state: {axial_N_per_mm, ...}}``."""
    out = {}
    for s in STATES:
        r = fast_stiffness(p, None, s, resolution)
        out[s] = {k: float(v[0]) for k, v in r.items()}
    return out
