"""The base round a vertex as a plane-stress membrane: constant-strain triangles, condensed onto the strip ends.

Where the channels of a vertex meet, the print is the TPU base alone (``t3`` thick), less the two relief
holes on its horizontal crease line (``pattern.layout``: diameter ``r1`` at a module's mid-line, ``r2``
at an interface or an end ring, centred ``s`` either side of the vertex). The model's crease strips stop
where both of their panels begin, so the patch between them is what ``model._build`` calls the web. Here
it is meshed in the flat (the print's shape) as constant-strain triangles (CST, the closed-form plane
stress triangle: ``K = t A B^T D B``), tied where it meets the rest of the model:

* along a strip's end line (the strip's first across link) it moves as the strip's two end nodes do,
  linearly between them (the strip's one link is uniform across the channel);
* along a panel's edges it moves with the panel: rigidly, as the panel's two strip ends on that patch
  carry it (a 2-D similarity map from their motion, exact for a rigid motion of the panel edge);
* on the holes' rims and, at an end ring, along the sheet's free edge it is free.

Everything not a strip end is condensed out (static condensation, exact for the linear membrane), which
leaves the patch's in-plane stiffness on its strip ends. The model carries it as a coupled pair network
on them (``pair_coupling``, ``elements.Model``'s membranes): exact at the flat reference, invariant to
rigid motion in 3-D. (Independent bars cannot carry it: a non-negative least-squares fit of bars between
every two strip ends misses the condensed matrix by 48-52 % (Frobenius), the membrane's Poisson
coupling being what bars lack.)
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import shapely
from scipy.spatial import Delaunay

from .elements import WEB_NODES

#: Target edge length of the patch's triangles, mm (about a fifth of the default design's hole diameter).
MESH_MM = 0.12

#: Segments of a relief hole's rim.
HOLE_SEGMENTS = 32


@dataclass(frozen=True)
class Patch:
    """A vertex's base membrane condensed onto its strip ends.

    Attributes:
        masters: (M, 2) the strip ends' flat positions, mm.
        stiffness: (2M, 2M) the condensed in-plane stiffness, N/mm (x, y of each master in turn).
        pairs: (P, 2) every two masters (indices into ``masters``).
        coupling: (P, P) the pair network's ``Q`` that carries ``stiffness`` (``pair_coupling``), N/mm.
        area_mm2: the membrane's area (holes cut out).
    """

    masters: np.ndarray
    stiffness: np.ndarray
    pairs: np.ndarray
    coupling: np.ndarray
    area_mm2: float


def plane_stress(E_MPa: float, nu: float) -> np.ndarray:
    """(3, 3) the plane-stress elasticity matrix, MPa (strains xx, yy, engineering xy)."""
    return E_MPa / (1 - nu * nu) * np.array([[1, nu, 0], [nu, 1, 0], [0, 0, (1 - nu) / 2]])


def cst_stiffness(xy: np.ndarray, D: np.ndarray, t_mm: float) -> np.ndarray:
    """(6, 6) the constant-strain triangle's stiffness ``t A B^T D B`` (x1, y1, x2, y2, x3, y3), N/mm.

    Args:
        xy: (3, 2) the corners, mm (either orientation).
        D: (3, 3) the elasticity matrix (``plane_stress``), MPa.
        t_mm: the thickness, mm.
    """
    (x1, y1), (x2, y2), (x3, y3) = np.asarray(xy, float)
    two_a = (x2 - x1) * (y3 - y1) - (x3 - x1) * (y2 - y1)
    b = np.array([y2 - y3, y3 - y1, y1 - y2]) / two_a
    c = np.array([x3 - x2, x1 - x3, x2 - x1]) / two_a
    B = np.zeros((3, 6))
    B[0, 0::2], B[1, 1::2] = b, c
    B[2, 0::2], B[2, 1::2] = c, b
    return t_mm * abs(two_a) / 2 * B.T @ D @ B


def assemble(nodes: np.ndarray, tris: np.ndarray, D: np.ndarray, t_mm: float) -> np.ndarray:
    """(2N, 2N) the dense in-plane stiffness of a CST mesh, N/mm."""
    K = np.zeros((2 * len(nodes), 2 * len(nodes)))
    for tri in tris:
        dofs = (2 * tri[:, None] + np.arange(2)).ravel()
        K[np.ix_(dofs, dofs)] += cst_stiffness(nodes[tri], D, t_mm)
    return K


def mesh(region: shapely.Geometry, h_mm: float = MESH_MM) -> tuple[np.ndarray, np.ndarray]:
    """A triangle mesh of a polygon (with holes, or several): its rims cut into pieces ``<= h_mm``, a grid of
    interior points, Delaunay, and the triangles whose centres are inside kept.

    Returns:
        nodes (N, 2), triangles (T, 3) (every node used).

    Raises:
        ValueError: the triangles do not cover the region (within 0.5 % of its area).
    """
    rims = shapely.segmentize(shapely.boundary(region), h_mm)
    pts = [np.asarray(shapely.get_coordinates(rims))]
    x0, y0, x1, y1 = region.bounds
    gx, gy = np.meshgrid(np.arange(x0, x1, h_mm), np.arange(y0, y1, h_mm * math.sqrt(3) / 2))
    gx = gx + (np.arange(gx.shape[0])[:, None] % 2) * h_mm / 2
    grid = np.column_stack([gx.ravel(), gy.ravel()])
    inner = shapely.buffer(region, -0.4 * h_mm)
    if not inner.is_empty:
        pts.append(grid[shapely.contains_xy(inner, grid[:, 0], grid[:, 1])])
    pts = np.unique(np.round(np.vstack(pts), 9), axis=0)
    tri = Delaunay(pts).simplices
    cen = pts[tri].mean(axis=1)
    keep = shapely.contains_xy(region, cen[:, 0], cen[:, 1])
    tri = tri[keep]
    d = pts[tri]
    area = 0.5 * np.abs((d[:, 1, 0] - d[:, 0, 0]) * (d[:, 2, 1] - d[:, 0, 1])
                        - (d[:, 2, 0] - d[:, 0, 0]) * (d[:, 1, 1] - d[:, 0, 1]))
    tri = tri[area > 1e-12 * h_mm * h_mm]
    if abs(area.sum() - region.area) > 5e-3 * region.area:
        raise ValueError(f"the patch mesh covers {area.sum():.4f} mm^2 of {region.area:.4f}")
    used = np.unique(tri)
    renum = -np.ones(len(pts), dtype=np.int64)
    renum[used] = np.arange(len(used))
    return pts[used], renum[tri]


def condense(K: np.ndarray, T: np.ndarray, kept: int) -> np.ndarray:
    """The stiffness on the first ``kept`` reduced DOFs of ``u = T v``, the rest condensed out:
    ``K_mm - K_mi K_ii^-1 K_im`` of ``T^T K T``."""
    R = T.T @ K @ T
    mm, mi, ii = R[:kept, :kept], R[:kept, kept:], R[kept:, kept:]
    if ii.size == 0:
        return mm
    return mm - mi @ np.linalg.solve(ii, mi.T)


def pair_coupling(masters: np.ndarray, K: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The pair network that carries an in-plane stiffness ``K`` exactly: ``(pairs (P, 2), Q (P, P))``.

    Every two of ``masters`` (M points, not all on a line) form a pair; ``B`` (P, 2M) takes the points'
    motion to the pairs' length changes (the unit vectors between them). Its rows span every motion but
    the three rigid ones, so ``Q = B^+T K B^+`` gives ``B^T Q B = K`` for any ``K`` that rigid motions
    do not load (the least-norm such ``Q``; positive semi-definite when ``K`` is).
    """
    m = len(masters)
    pairs = np.array([(i, j) for i in range(m) for j in range(i + 1, m)], dtype=np.int64).reshape(-1, 2)
    B = np.zeros((len(pairs), 2 * m))
    for r, (i, j) in enumerate(pairs):
        e = masters[j] - masters[i]
        e = e / np.linalg.norm(e)
        B[r, 2 * i:2 * i + 2], B[r, 2 * j:2 * j + 2] = -e, e
    Bp = np.linalg.pinv(B)
    Q = Bp.T @ K @ Bp
    return pairs, 0.5 * (Q + Q.T)


def _similarity(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(2, 4) the map from the motion of a, b to that of p under the 2-D similarity a, b -> p
    (a rigid body's motion is one: exact for a rigid panel)."""
    z = complex(*(p - a)) / complex(*(b - a))
    S = np.array([[z.real, -z.imag], [z.imag, z.real]])
    return np.hstack([np.eye(2) - S, S])


def patch(polygon: np.ndarray, owner: list, masters: list[int], holes: list[tuple[float, float, float]],
          E_MPa: float, nu: float, t_mm: float, h_mm: float = MESH_MM) -> Patch:
    """The condensed membrane of one vertex's base.

    Args:
        polygon: (V, 2) the patch's outline, mm, in order round it.
        owner: (V,) what each outline point belongs to: a panel's id, or ``"ground"`` (an end ring's
            ground node on the sheet's edge). The outline's edge from point i to i + 1 is a panel's
            edge when both are one panel's, the sheet's free edge when both are ground, and a strip's
            end line otherwise (both must then be strip ends).
        masters: the outline points that are strip ends (indices into ``polygon``), in the order
            the result's ``masters`` keeps; a panel with outline points that are not strip ends has
            two strip ends on the patch.
        holes: (x, y, diameter) of the relief holes (cut out of the outline).
        E_MPa, nu, t_mm: the base's modulus, Poisson ratio and thickness.
        h_mm: the mesh's edge length.
    """
    polygon = np.asarray(polygon, float)
    region = shapely.Polygon(polygon)
    for x, y, dia in holes:
        region = region.difference(shapely.Point(x, y).buffer(dia / 2, quad_segs=HOLE_SEGMENTS // 4))
    # Holes that cut the outline in pieces leave a MultiPolygon: each piece is meshed, held by its own
    # strip ends and panel edges.
    nodes, tris = mesh(region, h_mm)
    K = assemble(nodes, tris, plane_stress(E_MPa, nu), t_mm)
    n, m = len(nodes), len(masters)
    # Each node's motion from the masters' and its own (free) DOFs: T (2n, 2m + 2 free).
    rows = [None] * n
    tol = 1e-6 + 1e-3 * h_mm
    v = len(polygon)
    mpos = {pi: k for k, pi in enumerate(masters)}
    panel_masters: dict = {}
    for pi in masters:
        panel_masters.setdefault(owner[pi], []).append(pi)
    for q in range(n):
        x = nodes[q]
        at = [k for k, pi in enumerate(masters) if np.linalg.norm(polygon[pi] - x) <= tol]
        if at:
            rows[q] = [(at[0], np.eye(2))]
            continue
        for i in range(v):
            a, b = polygon[i], polygon[(i + 1) % v]
            ab = b - a
            s = float(np.dot(x - a, ab) / np.dot(ab, ab))
            if not (-1e-9 <= s <= 1 + 1e-9) or np.linalg.norm(a + s * ab - x) > tol:
                continue
            oa, ob = owner[i], owner[(i + 1) % v]
            if oa == ob == "ground":
                pass  # the sheet's free edge
            elif oa == ob:
                pm = panel_masters[oa]  # a panel's edge: moves with the panel
                if len(pm) == 1:
                    rows[q] = [(mpos[pm[0]], np.eye(2))]
                else:
                    S = _similarity(x, polygon[pm[0]], polygon[pm[1]])
                    rows[q] = [(mpos[pm[0]], S[:, :2]), (mpos[pm[1]], S[:, 2:])]
            else:
                # A strip's end line: linear between its two end nodes.
                rows[q] = [(mpos[i], (1 - s) * np.eye(2)), (mpos[(i + 1) % v], s * np.eye(2))]
            break
    free = [q for q in range(n) if rows[q] is None]
    T = np.zeros((2 * n, 2 * m + 2 * len(free)))
    for q in range(n):
        if rows[q] is not None:
            for k, blk in rows[q]:
                T[2 * q:2 * q + 2, 2 * k:2 * k + 2] = blk
    for j, q in enumerate(free):
        T[2 * q:2 * q + 2, 2 * m + 2 * j:2 * m + 2 * j + 2] = np.eye(2)
    Kc = condense(K, T, 2 * m)
    Kc = 0.5 * (Kc + Kc.T)
    xy = polygon[masters]
    pairs, Q = pair_coupling(xy, Kc)
    return Patch(masters=xy, stiffness=Kc, pairs=pairs, coupling=Q, area_mm2=float(region.area))


def _rot(theta: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


def _angle(v: np.ndarray) -> float:
    return math.atan2(v[1], v[0])


def vertex_frames(vertex, names: list, kin_flat: dict) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """Each facet at ``vertex`` as a rigid map of its flat frame into one flat frame round the vertex
    (the print's sheet there): ``facet -> (R, c)``, a point p of the facet at ``R (p - c)``.

    Facets that share a crease at the vertex are unfolded onto each other across it (every facet
    frame has the same orientation, ``model._facet_mesh``'s); the first facet's frame is turned so
    that the vertex's horizontal crease runs along +x.

    Args:
        vertex: the vertex's name (``model._kinematic_facets``).
        names: every facet's corner names (apex, end 1, end 2, base middle).
        kin_flat: corner slot (0..3) -> its kinematic position in a facet's flat frame.
    """
    at = [f for f, nm in enumerate(names) if vertex in nm[:3]]
    slot = {f: names[f].index(vertex) for f in at}
    # The creases a facet has at the vertex: apex -> both ends; an end -> apex and base middle.
    nbrs = {0: (1, 2), 1: (0, 3), 2: (0, 3)}
    theta = {at[0]: 0.0}
    todo = [at[0]]
    while todo:
        f = todo.pop()
        for o in nbrs[slot[f]]:
            other = names[f][o]
            d_f = kin_flat[o] - kin_flat[slot[f]]
            for g in at:
                if g in theta or other not in names[g]:
                    continue
                d_g = kin_flat[names[g].index(other)] - kin_flat[slot[g]]
                theta[g] = theta[f] + _angle(d_f) - _angle(d_g)
                todo.append(g)
    # Horizontal: the base of a facet with the vertex at one of its base ends.
    f = next(g for g in at if slot[g] in (1, 2))
    turn = -(theta[f] + _angle(kin_flat[3] - kin_flat[slot[f]]))
    return {g: (_rot(theta[g] + turn), kin_flat[slot[g]]) for g in at}


def vertex_membrane(vertex, names: list, kin_flat: dict, shrunk: dict, ends: list, grounds: list,
                hole_offset_mm: float, hole_mm: float, E_MPa: float, nu: float, t_mm: float):
    """The base membrane round one vertex on its strip ends: ``(model nodes (M,), Patch)``.

    Args:
        vertex: the vertex's name; names, kin_flat: as ``vertex_frames``.
        shrunk: corner slot -> the shrunk facet's corner there, in a facet's flat frame.
        ends: (node, facet, flat point) of each crease strip's end at the vertex.
        grounds: the same for the ground nodes of an end ring's half channels at the vertex.
        hole_offset_mm, hole_mm: the relief holes' centres either side of the vertex along its
            horizontal crease, and their diameter.
        E_MPa, nu, t_mm: the base (the crease strips' TPU, ``t3``).
    """
    frames = vertex_frames(vertex, names, kin_flat)
    pts, owner, node = [], [], []

    def add(xy, own, nd):
        for i, q in enumerate(pts):
            if np.linalg.norm(q - xy) < 1e-6:
                return i
        pts.append(xy); owner.append(own); node.append(nd)
        return len(pts) - 1

    for nd, f, p in ends:
        R, c = frames[f]
        add(R @ (p - c), f, nd)
    for nd, f, p in grounds:
        R, c = frames[f]
        add(R @ (p - c), "ground", nd)
    for f, (R, c) in frames.items():
        add(R @ (shrunk[names[f].index(vertex)] - c), f, None)
    pts = np.array(pts)
    # Round the vertex, from a point just inside the patch (an end ring's vertex is on its edge).
    u = pts / np.linalg.norm(pts, axis=1, keepdims=True)
    ref = 0.1 * u.sum(axis=0) / np.linalg.norm(u.sum(axis=0)) if np.linalg.norm(u.sum(axis=0)) > 0.5 else np.zeros(2)
    order = np.argsort(np.arctan2(pts[:, 1] - ref[1], pts[:, 0] - ref[0]), kind="stable")
    pts = pts[order]
    owner = [owner[i] for i in order]
    node = [node[i] for i in order]
    masters = [i for i, nd in enumerate(node) if nd is not None]
    holes = [(sx * hole_offset_mm, 0.0, hole_mm) for sx in (-1.0, 1.0)] if hole_mm > 0 else []
    label: dict = {}
    own = tuple(o if o == "ground" else label.setdefault(o, len(label)) for o in owner)
    pt = _cached_patch(tuple(np.round(pts, 9).ravel()), own, tuple(masters), tuple(holes), E_MPa, nu, t_mm)
    return [node[i] for i in masters], pt


@functools.lru_cache(maxsize=64)
def _cached_patch(pts: tuple, owner: tuple, masters: tuple, holes: tuple, E_MPa: float, nu: float, t_mm: float) -> Patch:
    # Every mid vertex (and every interface vertex) of a design has the same patch: mesh it once.
    return patch(np.array(pts).reshape(-1, 2), list(owner), list(masters), list(holes), E_MPa, nu, t_mm)


def membrane_arrays(membranes: list) -> dict:
    """``elements.Model``'s membrane fields from ``[(nodes (M,), pairs (P, 2), Q (P, P))]``, each padded
    to ``WEB_NODES`` nodes (its first node repeated) and to the largest P (pair (0, 1), zero in Q)."""
    if not membranes:
        return {}
    n_pairs = max(len(p) for _, p, _ in membranes)
    webs, pairs, qs = [], [], []
    for nodes, p, q in membranes:
        webs.append(list(nodes) + [nodes[0]] * (WEB_NODES - len(nodes)))
        pairs.append(np.vstack([p, np.tile([0, 1], (n_pairs - len(p), 1))]))
        qq = np.zeros((n_pairs, n_pairs))
        qq[:len(p), :len(p)] = q
        qs.append(qq)
    return {"webs": np.array(webs), "web_pairs": np.array(pairs), "web_q": np.array(qs)}
