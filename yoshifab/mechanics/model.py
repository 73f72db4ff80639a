"""The printed boom as a bar-and-hinge model: panels from the laminate, creases as compliant TPU strips.

Geometry comes from the rigid kinematics (``kinematics.module.boom``): every printed facet (base ``L``,
height ``w``) in the state sequence asked for. A facet is meshed as the pair of triangles either side of
its altitude (resolution 1) or each half subdivided ``r`` times along each side; a popped rhombus's
facets bend along that altitude (the kinematic model's fold of the rhombus on its vertical diagonal),
so the altitude is always a mesh line. Each facet is shrunk by half a channel on every creased side
(``d1 / 2`` on its legs, ``d2 / 2`` on its base), because in the print the channels widen the sheet
and the facets keep their size.

Elements (after Filipov et al. 2017 for the panels, Zhu & Filipov 2019 for the compliant creases):

* panel bars on every mesh edge, ``k = A_m * area / l^2`` summed over the triangles that share it
  (``A_m`` the laminate's membrane stiffness; exact for an equilateral triangle at nu = 1/3);
* panel bending hinges on every interior mesh edge, ``k = D * l / s`` with ``s`` the mean of the two
  triangles' heights over the edge (``D`` the laminate's bending stiffness);
* a crease strip between the two facets' shrunk edges: per mesh segment two bars across and one
  diagonal, sized so that the strip's across stiffness is ``E t3 l / d (1 - nu^2)`` and its shear
  stiffness ``G t3 l / d``; bending hinges on both long edges (``2 D_s l / d`` each, so that in series
  they bend as the strip, ``D_s l / d``) and one on the diagonal (the strip's warp); each figure is
  the strip's in series with the two TPU walls (``d3`` wide, ``t3 + t1 + t2`` tall) that stand at the
  channel's edges, where the panel's laminate is not printed (``Stack.crease_stretch``, ``crease_shear``,
  ``crease_bending``; zero change in the pure-TPU sample, whose laminate is the wall);
* the strip hangs ``eccentricity`` below the panel's neutral plane on the base side: each strip end is
  a node held to its panel by three stiff bars, so that a force across a crease bends it;
* with ``wall_contact=True`` (off by default), the walls' contact: a one-sided stop on each interior
  crease segment's fold towards its walls, from ``d / h`` on (``Stack.wall_contact``, ``_wall_stops``);
* the base round each vertex: bars ``E t3 d / gap`` between its strip ends (default) or, with
  ``vertex_web="membrane"``, its outline less the relief holes as a condensed plane-stress membrane (``web``).

The two end rings of the boom end in half channels (``d2 / 2``) on ground nodes: the bottom ones
held, the top ones moved together by the compression plate (held in x and y; pinned, free to turn).
The model is built stress free in the state asked for; the anneal's prestress on the crease strips
is ``prestress.deploy``'s (docs/mechanics.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from ..kinematics.module import boom
from ..params import Params
from .elements import Model, bar_lengths, dihedral
from .stack import Stack, layer_stack
from .web import membrane_arrays, vertex_membrane

#: Stiffness of the links that hold a strip's end to its panel, over the stiffest other bar: stiff
#: enough to be rigid (their strain is 1e-3 of the others'), soft enough to keep K well conditioned.
LINK_FACTOR = 30.0

#: The element groups: each group's stiffnesses scale with one figure of the layer stack
#: (``linear.group_scales``), which is what makes a sweep's stiffness a sum of fixed matrices.
GROUPS = ("panel", "strip_inclined", "strip_horizontal", "web", "link")

#: How the base round each vertex is modelled (``build``'s ``vertex_web``).
VERTEX_WEBS = ("bars", "membrane")

#: The default resolution (facet halves subdivided this many times per side); chosen from
#: docs/mechanics-resolution.png (benchmarks/bench_mechanics.py).
DEFAULT_RESOLUTION = 1


@dataclass(frozen=True)
class Boom:
    """A bar-and-hinge model of a printed boom and what its nodes are.

    Attributes:
        model: the elements (``elements.Model``), fixed DOFs = the bottom ground nodes.
        stack: the layer stack its stiffnesses came from.
        states: the state of each module, base first.
        top: (T,) node indices of the top ground nodes (the plate's contact).
        bottom: (G,) node indices of the bottom ground nodes (held).
        facet_of_node: (N,) the facet each panel node belongs to (-1 for strip ends' ground nodes).
        facets: (F, 4, 3) the facets' kinematic corners apex, base end 1, base end 2, base middle.
        height_mm: the boom's height (base to top ring, along z).
        groups: element group (``GROUPS``, and ``strip`` for both strip kinds) -> (bar indices,
            hinge indices).
        resolution: the mesh resolution.
        panel_node: (N,) True for the panels' own nodes (not the strips' ends or ground).
        patches: the base membrane of each vertex (``web.Patch``, one per ``model.webs`` row; empty
            unless built with ``vertex_web="membrane"``).
    """

    model: Model
    stack: Stack
    states: tuple[str, ...]
    top: np.ndarray
    bottom: np.ndarray
    facets: np.ndarray
    height_mm: float
    groups: dict = field(repr=False)
    resolution: int = 1
    panel_node: np.ndarray = field(default=None, repr=False)
    patches: tuple = field(default=(), repr=False)

    def axial_vector(self) -> np.ndarray:
        """(3N,) w with w . u the mean axial (z) motion of the top ring, mm (down is negative)."""
        w = np.zeros(self.model.n_dofs)
        w[3 * self.top + 2] = 1.0 / len(self.top)
        return w

    def energy_by_group(self, u: np.ndarray) -> dict[str, float]:
        """Stored energy of each element group (``GROUPS``) at displacement ``u``, bars and hinges
        apart (``"web.bar"``, ``"panel.hinge"``, ...), N*mm; they sum to ``elements.internal``'s energy.
        What each part of the print stores is what tells which of them sets a limit load."""
        m = self.model
        x = m.x0 + np.asarray(u, float).reshape(-1, 3)
        e_bar = 0.5 * m.bar_k * (bar_lengths(x, m.bars) - m.bar_rest_mm) ** 2
        e_hinge = 0.5 * m.hinge_k * (dihedral(x, m.hinges) - m.hinge_rest) ** 2
        out = {}
        for g in GROUPS:
            bars, hinges = self.groups[g]
            out[f"{g}.bar"] = float(e_bar[bars].sum())
            out[f"{g}.hinge"] = float(e_hinge[hinges].sum())
        if len(m.webs):
            delta = m.web_lengths(x) - m.web_rest_mm
            out["web.membrane"] = 0.5 * float(np.einsum("wp,wpq,wq->", delta, m.web_q, delta))
        return out


def panel_elements(X: np.ndarray, tris: np.ndarray, membrane_N_per_mm: float, bending_Nmm: float):
    """Bars and bending hinges of a triangulated panel (Filipov et al. 2017, for triangles).

    Every edge is a bar, ``k = A_m * area / l^2`` summed over its triangles (exact for an equilateral
    triangle at nu = 1/3); every interior edge a hinge ``k = D * l / s``, ``s`` the mean of the two
    triangles' heights over it (a plate bent to curvature ``theta / s`` between their centres).

    Returns:
        bars (B, 2), bar_k (B,), hinges (H, 4), hinge_k (H,), and edge -> [(triangle, opposite node)].
    """
    tn = np.cross(X[tris[:, 1]] - X[tris[:, 0]], X[tris[:, 2]] - X[tris[:, 0]])
    area = 0.5 * np.linalg.norm(tn, axis=1)
    edge_k: dict = {}
    edge_tris: dict = {}
    for t, (a, b, c) in enumerate(tris):
        for u, v, o in ((a, b, c), (b, c, a), (c, a, b)):
            key = (int(min(u, v)), int(max(u, v)))
            edge_k[key] = edge_k.get(key, 0.0) + membrane_N_per_mm * area[t] / float(np.sum((X[u] - X[v]) ** 2))
            edge_tris.setdefault(key, []).append((t, int(o)))
    hinges, hinge_k = [], []
    for (u, v), lst in edge_tris.items():
        if len(lst) == 2:
            (t1, o1), (t2, o2) = lst
            l = float(np.linalg.norm(X[u] - X[v]))
            hinges.append((o1, u, v, o2))
            hinge_k.append(bending_Nmm * l / ((area[t1] + area[t2]) / l))
    return (np.array(list(edge_k)).reshape(-1, 2), np.array(list(edge_k.values())),
            np.array(hinges).reshape(-1, 4), np.array(hinge_k), edge_tris)


def _kinematic_facets(beta_deg: float, states: tuple[str, ...], length_mm: float):
    """Every printed facet: (F, 4, 3) apex, base end 1, base end 2, base middle (counter-clockwise
    seen from outside), and (F, 4) the same corners' names (which vertex of the pattern each is: in a
    1 or 2 pop-out state two vertices can meet in space, so edges are matched by name, not place)."""
    nodes, _ = boom(beta_deg, states, length_mm)
    out, names = [], []
    for m, s in enumerate(states):
        v = nodes[m]
        B, M, T = v[0:3], v[3:6], v[6:9]
        b = lambda k: ("ring", m, k % 3)  # noqa: E731
        t = lambda k: ("ring", m + 1, k % 3)  # noqa: E731
        mm = lambda k: ("mid", m, k % 3)  # noqa: E731
        for k in range(3):
            out.append((M[k], B[k], B[(k + 1) % 3], (B[k] + B[(k + 1) % 3]) / 2))       # row 0
            names.append((mm(k), b(k), b(k + 1), ("edge", m, k)))
        for j in range(3):
            a, c = M[(j - 1) % 3], M[j]
            mid = (B[j] + T[j]) / 2 if s[j] == "1" else (a + c) / 2  # a popped rhombus bends on B_j T_j
            out.append((B[j], c, a, mid))                                              # rhombus, lower
            names.append((b(j), mm(j), mm(j - 1), ("rhombus", m, j)))
            out.append((T[j], a, c, mid))                                              # rhombus, upper
            names.append((t(j), mm(j - 1), mm(j), ("rhombus", m, j)))
        for k in range(3):
            out.append((M[k], T[(k + 1) % 3], T[k], (T[k] + T[(k + 1) % 3]) / 2))       # row 1
            names.append((mm(k), t(k + 1), t(k), ("edge", m + 1, k)))
    return np.array(out), names


def _sides(r: int) -> dict[str, list[tuple]]:
    """The flat mesh's creased sides as point keys, each from its first kinematic end to its second:
    ``base_r`` base middle -> end 1, ``leg_r`` end 1 -> apex, and the same on the left (end 2)."""
    out = {}
    for side, tag in ((1, "r"), (-1, "l")):
        key = lambda i, j: (0, j) if i == 0 else (side, i, j)  # noqa: E731
        out[f"base_{tag}"] = [key(i, 0) for i in range(r + 1)]
        out[f"leg_{tag}"] = [key(r - j, j) for j in range(r + 1)]
    return out


def _kin_ends(fac, name: str):
    """The two kinematic corners (positions, or names) of a facet's creased side."""
    apex, e1, e2, mid = fac
    return {"base_r": (mid, e1), "base_l": (mid, e2), "leg_r": (e1, apex), "leg_l": (e2, apex)}[name]


def _facet_mesh(L: float, w: float, d1: float, d2: float, r: int):
    """The shrunk facet, flat, in the frame base middle = origin, base along +x to end 1, apex on +y.

    Returns points (P, 2), triangles (T, 3), each point's half (-1, 0 on the altitude, +1) and the
    point keys (for :func:`_sides`). The facet is the kinematic triangle with its base moved in by
    ``d2 / 2`` and its legs by ``d1 / 2``.
    """
    nrm = math.hypot(w, L / 2)
    n = np.array([w, L / 2]) / nrm  # the right leg's outward normal
    c = n @ np.array([L / 2, 0.0]) - d1 / 2
    y0 = d2 / 2
    apex = np.array([0.0, c / n[1]])
    corner = np.array([(c - n[1] * y0) / n[0], y0])
    mid = np.array([0.0, y0])
    pts, index, tris = [], {}, []
    for side in (1, -1):
        cx = corner * np.array([side, 1.0])

        def node(i, j):
            key = (0, j) if i == 0 else (side, i, j)
            if key not in index:
                index[key] = len(pts)
                pts.append(mid + i / r * (cx - mid) + j / r * (apex - mid))
            return index[key]

        for i in range(r):
            for j in range(r - i):
                tris.append((node(i, j), node(i + 1, j), node(i, j + 1)))
                if i + j < r - 1:
                    tris.append((node(i + 1, j), node(i + 1, j + 1), node(i, j + 1)))
    pts = np.array(pts)
    half = np.array([0 if k[0] == 0 else k[0] for k in index])
    return pts, np.array(tris), half, index


def _place(flat: np.ndarray, half: np.ndarray, facet: np.ndarray, L: float, w: float, y0: float) -> np.ndarray:
    """Map flat facet points into 3-D by each half's rigid motion (the halves share the altitude)."""
    apex, e1, e2, mid = facet
    ey = (apex - mid) / w
    ex = np.where(half[:, None] >= 0, (e1 - mid) / (L / 2), (mid - e2) / (L / 2))
    return mid + flat[:, :1] * ex + flat[:, 1:] * ey


def _half_normals(facet: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The outward unit normals of a facet's right (end 1) and left halves."""
    apex, e1, e2, mid = facet
    nr = np.cross(e1 - apex, mid - apex)
    nl = np.cross(mid - apex, e2 - apex)
    return nr / np.linalg.norm(nr), nl / np.linalg.norm(nl)


@lru_cache(maxsize=64)
def cached_model(beta_deg, states, L, d1, d2, stack, side_sign, resolution, imperfection_mm, strip_links,
                 wall_contact=False, holes=None):
    """The model of one geometry and layer stack, made once (a sweep and the benchmarks ask often)."""
    return _build(beta_deg, states, L, d1, d2, stack, side_sign, resolution, imperfection_mm, strip_links,
                  wall_contact, holes)


def strip_side(p: Params) -> float:
    """-1 when the base (and the crease strips) is on the inside of the tube, +1 outside: the side
    the strip model folds the design with (``kinematics.hinge.fold_report``; nylon outside when
    neither clears)."""
    from ..kinematics.hinge import fold_report

    rep = fold_report(p.beta_deg, p.d1_mm, p.d2_mm, p.d3_mm, p.t1_mm, p.t2_mm, p.t3_mm)
    return 1.0 if rep.side_out == "nylon inside" else -1.0


def build(p: Params, states, resolution: int = DEFAULT_RESOLUTION, imperfection_mm: float = 0.0,
          strip_links: int = 1, wall_contact: bool = False, vertex_web: str = "bars") -> Boom:
    """The bar-and-hinge model of ``p`` printed and set in ``states`` (one per module, base first).

    Args:
        p: the design (its layer stack and materials give every stiffness).
        states: the state of each module, e.g. ``("111",) * 3``.
        resolution: facet halves subdivided this many times per side (1: a facet is its two halves).
        imperfection_mm: amplitude of a geometric imperfection, mm (``_imperfection_shape``: a bump
            at mid height on one side); 0 for the perfect kinematic shape.
        strip_links: links across a crease strip, 1 (default) or 2 (see ``_build``'s ``strip``).
        wall_contact: give every interior one-link crease segment its walls' one-sided stop
            (``Stack.wall_contact``; ``elements.Model``'s stops). Off by default: docs/mechanics.md
            says what it changes and why it is not the default.
        vertex_web: the base round each vertex: "bars" (default: a bar ``E t3 d / gap`` between every two
            strip ends there) or "membrane" (``web.vertex_membrane``: the base's outline less its relief
            holes as plane-stress triangles, condensed onto the strip ends).
    """
    from ..errors import ParamError
    from ..kinematics.table1 import check_states

    try:
        states = check_states(states)
    except ValueError as exc:
        raise ParamError("states", str(exc), "give one state per module, e.g. 111,111,111") from None
    if len(states) != p.modules:
        raise ParamError("states", f"{len(states)} states for {p.modules} modules",
                         f"give {p.modules} states, or set modules={len(states)}")
    if strip_links not in (1, 2):
        raise ParamError("strip_links", f"{strip_links!r} must be 1 or 2", "give strip_links=1 (the default) or 2")
    if not 1 <= int(resolution) <= 8:
        raise ParamError("resolution", f"{resolution} must be 1 to 8", "give resolution=1 (the default) .. 8")
    if vertex_web not in VERTEX_WEBS:
        raise ParamError("vertex_web", f"{vertex_web!r} is not one of {', '.join(VERTEX_WEBS)}",
                         'give vertex_web="bars" (the default) or "membrane"')
    holes = None
    if vertex_web == "membrane":
        from ..pattern import layout

        holes = (float(layout(p).hole_offset), float(p.r1_mm), float(p.r2_mm))
    return cached_model(float(p.beta_deg), states, float(p.length_mm), float(p.d1_mm), float(p.d2_mm),
                   layer_stack(p), strip_side(p), int(resolution), float(imperfection_mm), int(strip_links),
                   bool(wall_contact), holes)


def _build(beta_deg, states, L, d1, d2, stack: Stack, side_sign, r, imperfection_mm, strip_links=1,
           wall_contact=False, holes=None) -> Boom:
    w = L / 2 * math.tan(math.radians(beta_deg))
    kin, kin_names = _kinematic_facets(beta_deg, states, L)
    flat, tris, half, keys = _facet_mesh(L, w, d1, d2, r)
    P, n_f = len(flat), len(kin)
    sides = {name: [keys[k] for k in seq] for name, seq in _sides(r).items()}
    X = np.concatenate([_place(flat, half, fac, L, w, d2 / 2) for fac in kin])
    tri_all = (tris[None] + (np.arange(n_f) * P)[:, None, None]).reshape(-1, 3)
    # Outward normals: each triangle takes the sign of its half's.
    halves = np.array([_half_normals(f) for f in kin])                          # (F, 2, 3)
    f_of_tri = np.repeat(np.arange(n_f), len(tris))
    right = (half[tris] >= 0).all(axis=1)
    want = np.where(np.tile(right, n_f)[:, None], halves[f_of_tri, 0], halves[f_of_tri, 1])
    tn = np.cross(X[tri_all[:, 1]] - X[tri_all[:, 0]], X[tri_all[:, 2]] - X[tri_all[:, 0]])
    area = 0.5 * np.linalg.norm(tn, axis=1)
    tn = tn / (2 * area[:, None])
    tn *= np.sign(np.einsum("ij,ij->i", tn, want))[:, None]

    bars: dict = {}
    hinges, hinge_k, h_group = [], [], []

    def add_bar(a, b, k, g):
        key = (min(a, b), max(a, b), g)
        bars[key] = bars.get(key, 0.0) + k

    def add_hinge(i, j, k, l, kk, g):
        hinges.append((i, j, k, l)); hinge_k.append(kk); h_group.append(g)

    # Panels: membrane bars on every mesh edge, bending hinges on every interior one.
    pb, pk, ph, phk, edge_tris = panel_elements(X, tri_all, stack.membrane_N_per_mm, stack.bending_Nmm)
    for (u, v), k in zip(pb, pk):
        add_bar(int(u), int(v), float(k), "panel")
    for h, k in zip(ph, phk):
        add_hinge(*map(int, h), float(k), "panel")
    # Creases: a strip between the two facets' shrunk edges over the stretch they face each other,
    # its ends hanging eccentricity below the panels on the base side, each held to the panel
    # triangle it sits on by three stiff links.
    E_s = stack.strip_stretch_N_per_mm2()
    new_nodes: list = []
    links: list = []
    end_tri: dict = {}   # a strip end node -> the panel triangle it hangs from (one facet half: one plane)
    stops: list = []     # (hinge A, hinge B, d) of every interior one-link strip segment
    flat_of: dict = {}   # a strip end or ground node -> (facet, its point in the facet's flat frame)

    def node(pos):
        new_nodes.append(pos)
        return len(X) + len(new_nodes) - 1

    def edge_points(seq, e0, e1, s_pts):
        """Strip end nodes on a facet's side ``seq`` at crease parameters ``s_pts``: their ids and
        each segment's panel wing."""
        g = np.asarray(seq)
        t = (X[g] - e0) @ (e1 - e0) / ((e1 - e0) @ (e1 - e0))
        order = np.argsort(t)
        g, t = g[order], t[order]
        ids, wings = [], []
        for s_ in s_pts:
            # The segment ending at s_ when s_ falls on a mesh node: chosen with a tolerance, so that
            # round-off in one state's geometry does not pick the next segment (another wing and link
            # triangle) than in another's, and the 000 and deployed models keep the same hinges.
            i = int(np.clip(np.searchsorted(t, s_ - 1e-9) - 1, 0, len(g) - 2))
            a, b = int(g[i]), int(g[i + 1])
            f = (s_ - t[i]) / (t[i + 1] - t[i])
            (tri, o), = edge_tris[(min(a, b), max(a, b))]
            pos = X[a] + f * (X[b] - X[a]) + side_sign * stack.eccentricity_mm * tn[tri]
            k = node(pos)
            flat_of[k] = (a // P, flat[a % P] + f * (flat[b % P] - flat[a % P]))
            links.extend((k, int(v)) for v in tri_all[tri])
            ids.append(k)
            wings.append(int(o))
            end_tri[k] = tri
        return ids, wings[:-1] if len(wings) > 1 else wings

    def quad(p1, q1, p2, q2, l, ks, kg, group):
        """The bars of a strip segment: two across, one diagonal (p1-q2), sized so that the segment's
        across stiffness is ``ks l`` and its shear stiffness ``kg l`` (``ks``, ``kg`` per mm of crease:
        ``Stack.crease_stretch`` / ``crease_shear``, E t3 / d (1 - nu^2) and G t3 / d with the walls in
        series)."""
        xs = np.vstack([X, np.array(new_nodes)])
        s_hat = (xs[q1] - xs[p1]) / np.linalg.norm(xs[q1] - xs[p1])
        ed = (xs[q2] - xs[p1]) / np.linalg.norm(xs[q2] - xs[p1])
        across, shear = ks * l, kg * l
        # The across bars lie across the strip; the diagonal takes the shear (and some across).
        k_d = shear / (ed @ s_hat) ** 2
        k_ab = max(0.5 * (across - k_d * (1 - (ed @ s_hat) ** 2)), 0.05 * across)
        add_bar(p1, p2, k_ab, group)
        add_bar(q1, q2, k_ab, group)
        add_bar(p1, q2, k_d, group)

    def strip(A, B, WA, WB, d, group, walls=2):
        """Strip segments between end rows A and B (the same crease parameters).

        ``strip_links = 1`` (the default): one link across, a hinge 2 D_s l / d on each edge, so that
        it folds as a plate strip (D_s l / d in series) but takes a transverse offset of its two sides
        at a third of a clamped beam's stiffness. ``strip_links = 2``: a middle row of nodes, end hinges
        6 D_s l / d and a middle one 1.5 D_s l / d: it folds as the strip and offsets as the clamped
        beam (12 D_s l / d^3). WB None: B is ground, the half channel is one link, pinned there.
        ``D_s / d`` stands for ``Stack.crease_bending(d, walls)`` (the strip with its ``walls`` wall
        bands in series; a half channel at an end ring has one wall).
        """
        ks, kg, kb = stack.crease_stretch(d, walls), stack.crease_shear(d, walls), stack.crease_bending(d, walls)
        xs = np.vstack([X, np.array(new_nodes)])
        if WB is None or strip_links == 1:
            hinge_b = WB is not None
            for i in range(len(A) - 1):
                p1, q1, p2, q2 = A[i], A[i + 1], B[i], B[i + 1]
                l = 0.5 * (np.linalg.norm(xs[q1] - xs[p1]) + np.linalg.norm(xs[q2] - xs[p2]))
                quad(p1, q1, p2, q2, l, ks, kg, group)
                add_hinge(WA[i], p1, q1, q2, (2.0 if hinge_b else 1.0) * kb * l, group)
                if hinge_b:
                    add_hinge(p1, p2, q2, WB[i], 2.0 * kb * l, group)
                    stops.append(((WA[i], p1, q1, q2), (p1, p2, q2, WB[i]), d, l))
                add_hinge(q1, p1, q2, p2, kb * l, group)
            return
        M = [node(0.5 * (xs[a_] + xs[b_])) for a_, b_ in zip(A, B)]
        for i in range(len(A) - 1):
            p1, q1, p2, q2, mp, mq = A[i], A[i + 1], B[i], B[i + 1], M[i], M[i + 1]
            l = 0.5 * (np.linalg.norm(xs[q1] - xs[p1]) + np.linalg.norm(xs[q2] - xs[p2]))
            quad(p1, q1, mp, mq, l, 2 * ks, 2 * kg, group)
            quad(mp, mq, p2, q2, l, 2 * ks, 2 * kg, group)
            add_bar(mp, mq, E_s * d / l, group)  # the strip's own length
            add_hinge(WA[i], p1, q1, mq, 6 * kb * l, group)
            add_hinge(p1, mp, mq, q2, 1.5 * kb * l, group)
            add_hinge(mp, p2, q2, WB[i], 6 * kb * l, group)
            add_hinge(q1, p1, mq, mp, kb * l, group)
            add_hinge(mq, mp, q2, p2, kb * l, group)

    by_edge: dict = {}
    for f in range(n_f):
        for name, seq in sides.items():
            e0, e1 = _kin_ends(kin[f], name)
            n0, n1 = _kin_ends(kin_names[f], name)
            key = tuple(sorted((n0, n1)))
            by_edge.setdefault(key, []).append((f, name, seq, e0, e1, n0, n1))
    ground: list = []
    ring_of: list = []
    at_vertex: dict = {}
    patches: list = []
    membranes: list = []  # (nodes, pairs, Q) of each vertex's base membrane (``vertex_web="membrane"``)
    grounds: dict = {}   # a vertex of an end ring -> its half channels' ground nodes there
    # The facets' kinematic corners (apex, end 1, end 2, base middle) and shrunk ones in the flat frame.
    kin_flat = {0: np.array([0.0, w]), 1: np.array([L / 2, 0.0]), 2: np.array([-L / 2, 0.0]), 3: np.zeros(2)}
    shrunk = {0: flat[keys[(0, r)]], 1: flat[keys[(1, r, 0)]], 2: flat[keys[(-1, r, 0)]]}
    top_z = float(kin[..., 2].max())
    for lst in by_edge.values():
        f, name, seq, e0, e1, n0, n1 = lst[0]
        kind = "inclined" if name.startswith("leg") else "horizontal"
        d = d1 if kind == "inclined" else d2
        A0 = np.array([f * P + k for k in seq])
        tA = (X[A0] - e0) @ (e1 - e0) / ((e1 - e0) @ (e1 - e0))
        if len(lst) == 2:
            g2, _, seq2, _, _, _, _ = lst[1]
            B0 = np.array([g2 * P + k for k in seq2])
            tB = (X[B0] - e0) @ (e1 - e0) / ((e1 - e0) @ (e1 - e0))
            s_pts = np.linspace(max(tA.min(), tB.min()), min(tA.max(), tB.max()), r + 1)
            A, WA = edge_points(A0, e0, e1, s_pts)
            B, WB = edge_points(B0, e0, e1, s_pts)
            strip(A, B, WA, WB, d, "strip_" + kind)
            for row in (A, B):
                at_vertex.setdefault(n0, []).append((row[0], d))
                at_vertex.setdefault(n1, []).append((row[-1], d))
        elif len(lst) == 1:
            # An end of the boom: a half channel to ground nodes on the kinematic edge.
            s_pts = np.linspace(tA.min(), tA.max(), r + 1)
            A, WA = edge_points(A0, e0, e1, s_pts)
            B = []
            xs = np.vstack([X, np.array(new_nodes)])
            for k, s_ in zip(A, s_pts):
                on_edge = e0 + s_ * (e1 - e0)
                # the ground node sits on the kinematic edge, at the strip's offset from the panel
                B.append(node(on_edge + (xs[k] - _foot(xs[k], X, links, k))))
                ground.append(B[-1])
                fa, q = flat_of[k]
                c0, c1 = (kin_flat[o] for o in _kin_ends((0, 1, 2, 3), name))
                flat_of[B[-1]] = (fa, c0 + (q - c0) @ (c1 - c0) / ((c1 - c0) @ (c1 - c0)) * (c1 - c0))
            grounds.setdefault(n0, []).append(B[0])
            grounds.setdefault(n1, []).append(B[-1])
            strip(A, B, WA, None, d / 2, "strip_" + kind, walls=1)
            at_vertex.setdefault(n0, []).append((A[0], d))
            at_vertex.setdefault(n1, []).append((A[-1], d))
            ring_of.extend([n0[1]] * len(B))
        else:
            raise AssertionError(f"a kinematic edge shared by {len(lst)} facets")
    X = np.vstack([X, np.array(new_nodes)])
    ground = np.array(ground)
    # The web: round a vertex the base is one sheet (less its relief holes), not the strips' loose
    # ends. Every two strip ends at a vertex are joined by a bar of the TPU patch between them, a
    # channel wide (the mean of the two) and as long as they are apart.
    for name, ends_ in at_vertex.items():
        if holes is not None and name[0] in ("ring", "mid"):
            # The base round a real vertex as a membrane less its relief holes (``web``).
            s_off, r1, r2 = holes
            ends_f = [(a, *flat_of[a]) for a, _ in ends_]
            gr = [(g_, *flat_of[g_]) for g_ in dict.fromkeys(grounds.get(name, []))]
            nodes_, pt = vertex_membrane(name, kin_names, kin_flat, shrunk, ends_f, gr, s_off,
                                         r1 if name[0] == "mid" else r2, stack.strip_E_MPa,
                                         stack.strip_poisson, stack.strip_t_mm)
            membranes.append((nodes_, pt.pairs, pt.coupling))
            patches.append(pt)
            continue
        for i in range(len(ends_)):
            for j in range(i + 1, len(ends_)):
                (a, da), (b, db) = ends_[i], ends_[j]
                gap = float(np.linalg.norm(X[a] - X[b]))
                if gap > 1e-9:
                    add_bar(a, b, E_s * 0.5 * (da + db) / gap, "web")
    kmax = max(bars.values())
    for u, v in links:
        add_bar(u, v, LINK_FACTOR * kmax, "link")
    keys_b = list(bars)
    bars_a = np.array([(u, v) for u, v, _ in keys_b])
    bar_k = np.array([bars[k] for k in keys_b])
    b_group = np.array([g for _, _, g in keys_b])
    ring_of = np.array(ring_of)
    bottom = ground[ring_of == 0]
    top = ground[ring_of == len(states)]
    if imperfection_mm:
        X = X + imperfection_mm * _imperfection_shape(X, kin)
    fixed = np.concatenate([(3 * bottom[:, None] + np.arange(3)).ravel(), (3 * top[:, None] + np.arange(2)).ravel()])
    hinges_a = np.array(hinges)
    model = Model(x0=X, bars=bars_a, bar_k=bar_k, hinges=hinges_a, hinge_k=np.array(hinge_k),
                  hinge_rest=dihedral(X, hinges_a), fixed=fixed, **membrane_arrays(membranes),
                  **(_wall_stops(X, stops, stack, tn, end_tri, side_sign) if wall_contact else {}))
    gh = np.array(h_group)
    groups = {g: (np.flatnonzero(b_group == g), np.flatnonzero(gh == g)) for g in GROUPS}
    groups["strip"] = tuple(np.union1d(groups["strip_inclined"][i], groups["strip_horizontal"][i]) for i in (0, 1))
    panel_node = np.zeros(len(X), bool)
    panel_node[:n_f * P] = True
    return Boom(model=model, stack=stack, states=states, top=top, bottom=bottom, facets=kin,
                height_mm=top_z, groups=groups, resolution=r, panel_node=panel_node, patches=tuple(patches))


def _wall_stops(X: np.ndarray, stops: list, stack: Stack, tn: np.ndarray, end_tri: dict, side_sign: float) -> dict:
    """The crease walls' contact (``Stack.wall_contact``) on every interior one-link strip segment, as
    ``elements.Model``'s stop fields: its fold counted positive as it closes on the walls' (the
    nylon's) side, the contact at ``d / h`` or, where the state is built folded further that way
    (000's horizontal creases), at the built fold (the model is stress free as built)."""
    rows = [(a, b, stack.wall_contact(d), l) for a, b, d, l in stops]
    rows = [(a, b, c, l) for a, b, c, l in rows if c is not None]
    if not rows:
        return {}
    ha = np.array([r[0] for r in rows])
    hb = np.array([r[1] for r in rows])
    # The nylon side of a panel is away from its strip, which hangs side_sign * tn off it. A fold
    # closing there lifts panel A's wing off the strip along it (the growth direction m = a x b of
    # hinge A's angle), and moves panel B's wing along it (angle B grows along -n, n = b x c).
    nyl_a = -side_sign * tn[[end_tri[e] for e in ha[:, 1]]]   # p1 hangs from panel A
    nyl_b = -side_sign * tn[[end_tri[e] for e in hb[:, 1]]]   # p2 from panel B
    m = np.cross(X[ha[:, 0]] - X[ha[:, 1]], X[ha[:, 2]] - X[ha[:, 1]])
    n = np.cross(X[hb[:, 2]] - X[hb[:, 1]], X[hb[:, 2]] - X[hb[:, 3]])
    sign = np.stack([np.sign(np.einsum("ij,ij->i", m, nyl_a)), np.sign(-np.einsum("ij,ij->i", n, nyl_b))], 1)
    nodes = np.stack([ha, hb], 1)
    built = np.sum(sign * (dihedral(X, nodes.reshape(-1, 4)).reshape(-1, 2) - np.pi), axis=1)
    contact = np.array([r[2][0] for r in rows])
    return {"stops": nodes, "stop_sign": sign, "stop_angle": np.maximum(contact, built),
            "stop_k": np.array([r[2][1] * r[3] for r in rows])}


def _imperfection_shape(X: np.ndarray, kin: np.ndarray) -> np.ndarray:
    """(N, 3) a unit imperfection: the nodes of the boom's middle ring move radially in by a smooth
    bump (largest 1 at the middle height, on one rhombus), breaking the symmetry a perfect print
    does not have."""
    z = X[:, 2]
    h = float(kin[..., 2].max())
    radial = X[:, :2] - X[:, :2].mean(axis=0)
    rn = np.linalg.norm(radial, axis=1, keepdims=True)
    ang = np.arctan2(X[:, 1], X[:, 0])
    bump = np.exp(-((z - h / 2) / (h / 6)) ** 2) * np.maximum(np.cos(ang - math.pi / 2), 0.0) ** 2
    out = np.zeros_like(X)
    out[:, :2] = -bump[:, None] * radial / np.maximum(rn, 1e-9)
    return out


def _foot(pos, X, links, k):
    """Where the strip end node ``k`` hangs from: its position less the eccentric offset (the point
    on the panel edge it was made from), found as the nearest point of the links' triangle plane."""
    tri = [v for u, v in links if u == k][:3]
    a, b, c = X[tri[0]], X[tri[1]], X[tri[2]]
    n = np.cross(b - a, c - a)
    n /= np.linalg.norm(n)
    return pos - ((pos - a) @ n) * n
