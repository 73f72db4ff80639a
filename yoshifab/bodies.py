"""Regions -> solids. The only module that imports manifold3d.

A material is a stack of slabs, slab ``i`` the plan region ``R_i`` between
heights ``z_i`` and ``z_(i+1)``. Two ways make its solid:

``stack`` (the default) emits the faces directly, with no 3-D boolean. The
boundaries of all ``R_i`` are noded together and polygonized into cells, the
faces of their planar arrangement; each cell is inside or outside each
``R_i``. At every height a cell whose membership changes gets a cap,
triangulated on the cell's own ring points (manifold3d's triangulator adds
none), facing up or down; along every arrangement edge each slab whose
membership differs on the edge's two sides gets a vertical quad facing the
empty side. All vertices are (node, height) pairs shared by caps and quads,
so the mesh is closed and consistently oriented by construction.

``csg`` extrudes each slab and unions them with manifold3d, exact on the
coplanar faces where slabs meet, then simplifies at ``tol.WELD_TOL_MM`` so no
two vertices are closer than a float32 STL keeps apart. Slower; kept as the
reference method the benchmark compares against.

Either result is handed to manifold3d once, whose status check is the
closedness proof of record.

manifold3d 3.x and 4.x both work: 4.0 dropped ``FillRule`` (a CrossSection
of contours is always a Positive-rule union, 3.x's default too) and made the
Manifold constructor raise ``ManifoldError`` on a mesh that is not an oriented
2-manifold where 3.x returned one with an error status. :func:`to_manifold`
is the one place that knows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import manifold3d as m3d
import numpy as np
import shapely

from . import tol
from .errors import GeometryError


@dataclass(frozen=True)
class Solid:
    """A closed triangle mesh of one material, in millimetres.

    Attributes:
        material: ``"tpu"`` or ``"nylon"``.
        vertices: (V, 3) float64.
        triangles: (T, 3) int, counter-clockwise seen from outside.
        volume: enclosed volume, mm^3, as manifold3d computed it.
        manifold: manifold3d's body (None: a mesh not checked yet, see :func:`joined_solid`).
        parts: a joined solid's module solids and how far along y each was
            moved (mm), base first; empty for a solid made in one piece (a
            debossed solid keeps its uncut one's, which no longer hold it).
        uncut: the solid before :func:`deboss` cut marks into its top, which
            is the same below ``cut_from_mm`` (None: nothing was cut).
        cut_from_mm: the lowest height a mark was cut down to (inf: none).
    """

    material: str
    vertices: np.ndarray
    triangles: np.ndarray
    volume: float
    manifold: m3d.Manifold | None
    parts: tuple[tuple["Solid", float], ...] = ()
    uncut: "Solid | None" = None
    cut_from_mm: float = math.inf

    @property
    def bounds(self) -> np.ndarray:
        return np.array([self.vertices.min(0), self.vertices.max(0)])


def cross_section(region: shapely.Geometry) -> m3d.CrossSection:
    """A shapely (multi)polygon as a manifold3d CrossSection.

    Rings are oriented first (outer counter-clockwise, holes clockwise): with
    the Positive fill rule a clockwise outer ring would give an empty section
    without any error.
    """
    contours = []
    for poly in shapely.get_parts(shapely.orient_polygons(region)):
        contours.append(np.asarray(poly.exterior.coords)[:-1])
        contours.extend(np.asarray(r.coords)[:-1] for r in poly.interiors)
    cs = m3d.CrossSection(contours)  # the Positive fill rule (the only one in 4.x, the default in 3.x)
    if not region.is_empty and cs.is_empty():
        raise GeometryError("a non-empty region gave an empty cross-section")
    return cs


#: manifold3d >= 4 raises this on a bad mesh; 3.x never raises (status only).
_MANIFOLD_ERROR = getattr(m3d, "ManifoldError", ())


def to_manifold(vertices: np.ndarray, triangles: np.ndarray) -> tuple[m3d.Manifold | None, m3d.Error]:
    """A triangle mesh as a manifold3d Manifold, and manifold3d's verdict on it.

    Returns ``(None, code)`` when the mesh is not a closed, consistently
    oriented 2-manifold (``code`` is never ``NoError`` then), so callers see
    one behaviour on manifold3d 3.x (an error status) and 4.x (an exception).
    """
    mesh = m3d.Mesh64(vert_properties=np.ascontiguousarray(vertices, np.float64),
                      tri_verts=np.ascontiguousarray(triangles, np.uint64))
    try:
        body = m3d.Manifold(mesh)
    except _MANIFOLD_ERROR as exc:
        return None, exc.code
    status = body.status()
    return (body if status == m3d.Error.NoError else None), status


def slab(region: shapely.Geometry, z0: float, z1: float) -> m3d.Manifold:
    """The prism of a region between two heights."""
    return cross_section(region).extrude(z1 - z0).translate((0.0, 0.0, z0))


METHODS = ("stack", "csg")


def solid(material: str, slabs, method: str = "stack") -> Solid:
    """A material's slabs as one checked solid.

    Args:
        material: the material's key.
        slabs: list of (z0, z1, region), contiguous, bottom to top.
        method: ``"stack"`` (direct faces) or ``"csg"`` (manifold3d union).

    Raises:
        GeometryError: manifold3d reports an error or the solid is empty.
    """
    if method == "stack":
        verts, tris = stack_mesh(slabs)
        body, status = to_manifold(verts, tris)
    elif method == "csg":
        parts = [slab(r, z0, z1) for z0, z1, r in slabs if not r.is_empty]
        body = m3d.Manifold.batch_boolean(parts, m3d.OpType.Add) if len(parts) > 1 else parts[0]
        # The union leaves points a hair apart where slabs meet; collapse
        # edges shorter than the weld tolerance before float32 export.
        body = body.simplify(tol.WELD_TOL_MM)
        status = body.status()
        if status == m3d.Error.NoError:
            mesh = body.to_mesh64()
            verts, tris = np.asarray(mesh.vert_properties[:, :3], float), np.asarray(mesh.tri_verts, np.int64)
        else:
            body = None
    else:
        raise ValueError(f"method {method!r}: use one of {', '.join(METHODS)}")
    if body is None or body.is_empty():
        raise GeometryError(f"{material} solid ({method}): manifold3d status {status.name}")
    return Solid(material, verts, tris, float(body.volume()), body)


def joined_solid(material: str, pieces, check: bool = True) -> Solid:
    """Module meshes, each moved a whole number of grid steps along y, joined.

    Args:
        pieces: (solid, offset in grid steps) per module, base first; each
            module's lower end meets the previous one's upper end at its offset.
        check: hand the mesh to manifold3d (its verdict and volume); False for
            a mesh a caller changes further and checks then (:func:`deboss`):
            no manifold, the volume NaN.

    Faces in the planes where two pieces meet are inside the sheet and
    dropped; the pieces' points there merge. Only a sheet's first and last
    module may differ from the others at their outer ends (a joint, a margin).
    """
    grid = [np.round(s.vertices[:, :2] * tol.GRID_SCALE).astype(np.int64) + (0, off) for s, off in pieces]
    keys = np.concatenate(grid)
    z = np.concatenate([s.vertices[:, 2] for s, _ in pieces])
    start = np.r_[0, np.cumsum([len(g) for g in grid])[:-1]]
    tris = np.concatenate([s.triangles + b for (s, _), b in zip(pieces, start)])
    joints = np.array([off for _, off in pieces[1:]], np.int64)
    on_joint = _member(keys[:, 1], np.sort(joints))
    yk = keys[tris, 1]
    inner = on_joint[tris].all(axis=1) & (yk[:, 0] == yk[:, 1]) & (yk[:, 1] == yk[:, 2])
    tris = tris[~inner]
    # One integer key per point (y, x on the grid; z by level) merges the
    # copies' shared points; a 1-D unique is much faster than a row unique.
    levels, zi = np.unique(z, return_inverse=True)
    kx = keys[:, 0] - keys[:, 0].min()
    ky = keys[:, 1] - keys[:, 1].min()
    key = (ky * (int(kx.max()) + 1) + kx) * len(levels) + zi.reshape(-1)
    uniq, first, inverse = np.unique(key, return_index=True, return_inverse=True)
    verts = np.column_stack([keys[first] / tol.GRID_SCALE, z[first]])
    tris = inverse.reshape(-1)[tris]
    used, tris = _compact(tris, len(uniq))
    verts = verts[used]
    parts = tuple((s, off / tol.GRID_SCALE) for s, off in pieces)
    if not check:
        return Solid(material, verts, tris.astype(np.int64), math.nan, None, parts)
    body, status = to_manifold(verts, tris)
    if body is None or body.is_empty():
        raise GeometryError(f"{material}: {len(pieces)} module copies do not join ({status.name})")
    return Solid(material, verts, tris.astype(np.int64), float(body.volume()), body, parts)


def deboss(s: Solid, z_floor: float, z_top: float, marks) -> Solid:
    """``s`` with marks cut into its top face from ``z_top`` down to ``z_floor``.

    Each mark lies inside one cell of the top face (a facet of the cover,
    whose cap at ``z_top`` the stack triangulated on the cell's own ring): that
    cap is replaced by the cell less the strokes, and each stroke gets its
    floor at ``z_floor`` and its walls. The cell's ring keeps its points, so
    the rest of the mesh is untouched; the result is what the stack makes of
    the same slabs with the strokes cut out of the top one (the same surfaces,
    triangulated apart), at the cost of the marks alone instead of a mesh per
    marked module. ``s`` may be unchecked (:func:`joined_solid` with
    ``check=False``): the result is handed to manifold3d, and the uncut solid
    it keeps gets the result's volume and the strokes' prisms.

    Args:
        marks: (cell, strokes) pairs: the cell a polygon of the top face the
            strokes lie inside, the strokes a (multi)polygon on the grid.

    Raises:
        GeometryError: a mark's cell is not one cap of the top face, or the
            strokes leave it, or the result is not closed.
    """
    v, t = s.vertices, s.triangles
    on_top = np.flatnonzero((v[t, 2] == z_top).all(axis=1))
    centres = shapely.points(v[t[on_top], :2].mean(axis=1))
    cells, strokes = _objects([c for c, _ in marks]), shapely.orient_polygons(_objects([g for _, g in marks]))
    pt, cell = shapely.STRtree(cells).query(centres, predicate="within")
    order = np.argsort(cell, kind="stable")
    caps = np.split(on_top[pt[order]], np.searchsorted(cell[order], np.arange(1, len(marks))))
    rings = [_boundary_ring(t[c]) for c in caps]
    if any(r is None for r in rings) or not np.allclose([_ring_area(v[r, :2]) for r in rings], shapely.area(cells),
                                                         rtol=1e-6, atol=0.0):
        raise GeometryError(f"a mark's cell is not one cap of the {s.material} top face at z = {z_top:g}")
    if not np.all(shapely.contains_properly(_objects([shapely.Polygon(v[r, :2]) for r in rings]), strokes)):
        raise GeometryError(f"a mark reaches the edge of its cell in the {s.material} top face")
    drop = np.zeros(len(t), bool)
    drop[np.concatenate(caps)] = True
    tris, pts = _deboss_faces([v[r, :2] for r in rings], rings, strokes, len(v), z_floor, z_top)
    verts = np.concatenate([v, pts])
    tris = np.concatenate([t[~drop], tris]).astype(np.int64)
    body, status = to_manifold(verts, tris)
    if body is None or body.is_empty():
        raise GeometryError(f"{s.material}: the marks cut into its top do not close ({status.name})")
    volume = float(body.volume())
    uncut = s.uncut or s
    if uncut.manifold is None:  # the prisms cut out are the strokes' areas one cut deep
        uncut = replace(uncut, volume=volume + float(shapely.area(strokes).sum()) * (z_top - z_floor))
    return Solid(s.material, verts, tris, volume, body, s.parts, uncut=uncut, cut_from_mm=min(z_floor, s.cut_from_mm))


def _member(x: np.ndarray, values: np.ndarray) -> np.ndarray:
    """``np.isin(x, values)`` for sorted ``values``, by bisection (np.isin sorts through a plain
    np.unique, whose first call imports numpy.ma: 30 ms of a small build's start-up)."""
    if not len(values):
        return np.zeros(x.shape, bool)
    pos = np.minimum(np.searchsorted(values, x), len(values) - 1)
    return values[pos] == x


def _compact(tris: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The vertex ids (below ``n``) the triangles use, ascending, and the triangles renumbered
    onto them: ``np.unique(tris, return_inverse=True)``'s integers, by a mask, not a sort
    (a tenth of its time: 2 ms at 24 000 triangles)."""
    used = np.zeros(n, bool)
    used[tris] = True
    return np.flatnonzero(used), (np.cumsum(used) - 1)[tris]


def _objects(items: list) -> np.ndarray:
    """A list of geometries as a 1-D object array (never a 2-D one)."""
    out = np.empty(len(items), object)
    out[:] = items
    return out


def _boundary_ring(tris: np.ndarray) -> np.ndarray | None:
    """The vertex ids of the one closed ring that bounds a patch of triangles,
    counter-clockwise as they are (None: no patch, or not one ring)."""
    if not len(tris):
        return None
    a, b = tris.reshape(-1), np.roll(tris, -1, axis=1).reshape(-1)  # directed edges
    span = int(tris.max()) + 1
    key, rev = a * span + b, b * span + a
    edge = ~_member(key, np.sort(rev))  # an edge with no twin in the patch is on its boundary
    nxt = dict(zip(a[edge].tolist(), b[edge].tolist()))
    if len(nxt) != int(edge.sum()):  # a point the boundary passes twice
        return None
    start = next(iter(nxt))
    ring = [start]
    while (q := nxt[ring[-1]]) != start:
        if len(ring) > len(nxt):
            return None
        ring.append(q)
    return np.array(ring) if len(ring) == len(nxt) else None


def _ring_area(xy: np.ndarray) -> float:
    x, y = xy[:, 0], xy[:, 1]
    return float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y)) / 2


def _deboss_faces(cells_xy: list[np.ndarray], cells: list[np.ndarray], strokes: np.ndarray, n: int, z_floor: float,
                  z_top: float) -> tuple[np.ndarray, np.ndarray]:
    """The triangles that replace the cells' caps (ids: the mesh's for the cells'
    rings ``cells``, new points from ``n`` on) and the new points (the strokes'
    rings at ``z_top``, then at ``z_floor``): the cells less the strokes at
    ``z_top``, the strokes' floors at ``z_floor``, their walls between.
    ``strokes`` oriented (outer rings counter-clockwise), one per cell."""
    polys = shapely.get_parts(strokes)
    xy, which = shapely.get_coordinates(shapely.get_rings(polys), return_index=True)
    last = np.r_[which[1:] != which[:-1], True]  # each ring's closing point
    xy, which = xy[~last], which[~last]
    m = len(xy)
    top = n + np.arange(m)  # the strokes' ring points at z_top (+ m: at z_floor)
    ring = np.split(np.arange(m), np.flatnonzero(np.diff(which)) + 1)  # the points of each ring
    # One triangulation for every cap: the cells (counter-clockwise), the strokes' outer
    # rings their holes and the strokes' own holes (a glyph's counter) islands: both reversed.
    caps = _fill([*cells_xy, *(xy[r][::-1] for r in ring)], [*cells, *(top[r][::-1] for r in ring)])
    floors = _fill([xy[r] for r in ring], [top[r] + m for r in ring])  # facing up, as oriented
    # Walls: the material is right of each stroke ring's edge a -> b, the pit left.
    a = np.arange(m)
    b = np.r_[a[1:], 0]
    ends = np.r_[np.flatnonzero(np.diff(which)), m - 1]
    b[ends] = np.r_[0, ends[:-1] + 1]  # each ring's last point joins its first
    a1, b1, a0, b0 = top[a], top[b], top[a] + m, top[b] + m
    walls = np.concatenate([np.stack([b0, a0, a1], 1), np.stack([b0, a1, b1], 1)])
    pts = np.column_stack([np.tile(xy, (2, 1)), np.repeat([z_top, z_floor], m)])
    return np.concatenate([caps, floors, walls]), pts


def _fill(rings_xy: list[np.ndarray], ids: list[np.ndarray]) -> np.ndarray:
    """The triangles of a polygon (outer ring counter-clockwise, holes clockwise) on its ring points."""
    return np.concatenate(ids)[m3d.triangulate(rings_xy, 1e-9)]


def mesh_status(vertices: np.ndarray, triangles: np.ndarray) -> tuple[str, float]:
    """manifold3d's verdict on a triangle mesh, and its volume (0 if not valid).

    ``NoError`` means every edge joins exactly two triangles with opposite
    orientation: closed and consistently oriented.
    """
    body, status = to_manifold(vertices, triangles)
    return status.name, float(body.volume()) if body is not None else 0.0


def mesh_section(vertices: np.ndarray, triangles: np.ndarray, z: float) -> shapely.Geometry:
    """The plan section of a closed mesh at height ``z`` (manifold3d's slice), as shapely."""
    body, status = to_manifold(vertices, triangles)
    if body is None:
        raise GeometryError(f"cannot section a mesh that is not closed ({status.name})")
    outer, inner = [], []
    for c in body.slice(z).to_polygons():
        c = np.asarray(c)
        if len(c) < 3:
            continue
        poly = shapely.Polygon(c)
        (outer if shapely.is_ccw(poly.exterior) else inner).append(shapely.make_valid(poly))
    if not outer:
        return shapely.Polygon()
    return shapely.union_all(outer).difference(shapely.union_all(inner)) if inner else shapely.union_all(outer)


def overlap_volume(a: Solid, b: Solid, levels) -> float:
    """Volume the two solids share, mm^3, measured on their meshes.

    Both solids are prisms between the layer heights ``levels``, so the shared
    volume is the sum over layers of the shared area of their sections at the
    layer's mid-height times its thickness. (A 3-D intersection is not used:
    on solids that touch along coplanar faces manifold3d's symbolic
    perturbation may count whole touching prisms as shared.)

    Two joined solids are measured on their parts (the module solids they
    were joined from): what the two share is at most the sum of what each
    pair of parts shares, and equal to it when a material's parts only touch
    one another, as copies a module apart do; so the sum never hides an
    overlap. Only parts whose boxes overlap can share anything, and each
    distinct pair (the same two module meshes the same distance apart) is
    measured once: a sheet of copies costs what one module costs.

    A solid with marks debossed into its top (:func:`deboss`) is measured as
    it was before, when the other solid lies wholly below the cuts: the two
    are the same there, and above it the other has nothing to share.
    """
    ua = a.uncut if a.uncut is not None and b.bounds[1][2] <= a.cut_from_mm else a
    ub = b.uncut if b.uncut is not None and a.bounds[1][2] <= b.cut_from_mm else b
    if not (_joined_whole(ua) and _joined_whole(ub)):  # the solids themselves, whole
        return sliced_overlap(a.manifold, b.manifold, a.bounds, b.bounds, levels)
    a, b = ua, ub
    box = {id(p): p.bounds for p, _ in (*a.parts, *b.parts)}
    lo_a, hi_a = _placed_boxes(a.parts, box)
    lo_b, hi_b = _placed_boxes(b.parts, box)
    meet = (np.minimum(hi_a[:, None], hi_b[None]) > np.maximum(lo_a[:, None], lo_b[None])).all(axis=2)
    pairs: dict = {}  # (part of a, part of b, b's shift from a), by identity -> [the two, shift, count]
    for i, j in zip(*np.nonzero(meet)):
        (pa, ya), (pb, yb) = a.parts[i], b.parts[j]
        pairs.setdefault((id(pa), id(pb), yb - ya), [pa, pb, yb - ya, 0])[3] += 1
    total = 0.0
    for pa, pb, dy, count in pairs.values():
        moved = pb.manifold.translate((0.0, dy, 0.0))
        total += count * sliced_overlap(pa.manifold, moved, box[id(pa)], box[id(pb)] + (0, dy, 0), levels)
    return float(total)


def _placed_boxes(parts, box: dict) -> tuple[np.ndarray, np.ndarray]:
    """Each part's bounding box where the joined solid has it: (P, 3) lows and highs."""
    shift = np.array([(0.0, y, 0.0) for _, y in parts])
    return (np.array([box[id(p)][k] for p, _ in parts]) + shift for k in (0, 1))


def _joined_whole(s: Solid) -> bool:
    """A joined solid whose parts hold its volume (none lost, none doubled)."""
    return bool(s.parts) and math.isclose(sum(p.volume for p, _ in s.parts), s.volume, rel_tol=1e-9)


def sliced_overlap(a: m3d.Manifold, b: m3d.Manifold, box_a: np.ndarray, box_b: np.ndarray, levels) -> float:
    z = sorted(set(levels))
    lo = max(box_a[0][2], box_b[0][2])  # only where both have material can they share any
    hi = min(box_a[1][2], box_b[1][2])
    total = 0.0
    for z0, z1 in zip(z, z[1:]):
        mid = (z0 + z1) / 2
        if not lo < mid < hi:
            continue
        total += (a.slice(mid) ^ b.slice(mid)).area() * (z1 - z0)
    return float(total)


def stack_mesh(slabs) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (V, 3) and counter-clockwise triangles (T, 3) of a slab stack.

    Args:
        slabs: (z0, z1, region) with contiguous heights, bottom to top.
    """
    slabs = [s for s in slabs if not s[2].is_empty]
    if not slabs:
        raise GeometryError("no region to extrude")
    levels = np.array([slabs[0][0]] + [z1 for _, z1, _ in slabs], float)
    for (_, a, _), (b, _, _) in zip(slabs, slabs[1:]):
        if a != b:
            raise GeometryError("slabs must be contiguous")
    regions = [r for _, _, r in slabs]

    lines = _weld(shapely.union_all([shapely.boundary(r) for r in regions]), tol.WELD_TOL_MM)
    cells = shapely.orient_polygons(np.asarray(shapely.get_parts(shapely.polygonize(shapely.get_parts(lines)))))
    probes = shapely.point_on_surface(cells)
    member = np.zeros((len(cells), len(regions) + 2), bool)  # empty below and above the stack
    for i, r in enumerate(regions):  # (unprepared: as fast for these few probes, and the regions stay as they
        member[:, i + 1] = shapely.contains(r, probes)  # were, read by the plan's checks on another thread)

    # Nodes: every distinct point of every cell ring, indexed by exact coordinates.
    rings = shapely.get_rings(cells)
    ring_cell = np.repeat(np.arange(len(cells)), shapely.get_num_interior_rings(cells) + 1)
    ring_xy, ring_idx = shapely.get_coordinates(rings, return_index=True)
    nodes, node_of = np.unique(ring_xy, axis=0, return_inverse=True)
    node_of = node_of.reshape(-1)
    n_nodes, n_levels = len(nodes), len(levels)

    def vid(node, level):
        return level * n_nodes + node

    tris = []
    # Caps: where a cell's membership changes between slab k-1 and slab k
    # (level k), triangulated on the cell's own ring points.
    change = member[:, 1:] != member[:, :-1]  # (cells, levels)
    ring_first = np.r_[0, np.flatnonzero(np.diff(ring_idx)) + 1]
    ring_stop = np.r_[ring_first[1:], len(ring_idx)] - 1  # drop each ring's closing point
    cell_rings = np.split(np.arange(len(ring_first)), np.flatnonzero(np.diff(ring_cell)) + 1)
    for c in np.flatnonzero(change.any(axis=1)):
        ids = [node_of[ring_first[r]:ring_stop[r]] for r in cell_rings[c]]
        local = m3d.triangulate([nodes[i] for i in ids], 1e-9)
        corner = np.concatenate(ids)[local]
        for k in np.flatnonzero(change[c]):
            if member[c, k]:  # solid below, empty above: the cap faces up
                tris.append(vid(corner, k))
            else:
                tris.append(vid(corner[:, ::-1], k))

    # Side quads: directed ring edges (cell on the left, rings oriented).
    a = node_of
    b = np.empty_like(a)
    b[:-1] = a[1:]
    last = np.r_[np.flatnonzero(np.diff(ring_idx)), len(ring_idx) - 1]
    edge = np.ones(len(a), bool)
    edge[last] = False  # the closing point starts no edge
    a, b, left = a[edge], b[edge], ring_cell[ring_idx[edge]]
    # The cell on the right is the one holding the reversed edge, if any.
    key_fwd = a.astype(np.int64) * n_nodes + b
    key_rev = b.astype(np.int64) * n_nodes + a
    order = np.argsort(key_fwd)
    pos = np.searchsorted(key_fwd[order], key_rev)
    pos = np.minimum(pos, len(order) - 1)
    has_twin = key_fwd[order][pos] == key_rev
    right_member = np.zeros((len(a), member.shape[1]), bool)
    right_member[has_twin] = member[left[order[pos[has_twin]]]]
    outward = member[left] & ~right_member  # (edges, slabs+2): solid left, empty right
    for k in range(len(regions)):
        e = np.flatnonzero(outward[:, k + 1])
        a0, b0, a1, b1 = vid(a[e], k), vid(b[e], k), vid(a[e], k + 1), vid(b[e], k + 1)
        tris.append(np.stack([a0, b0, b1], 1))
        tris.append(np.stack([a0, b1, a1], 1))

    faces = np.concatenate([t.reshape(-1, 3) for t in tris]).astype(np.int64)
    verts = np.column_stack([np.tile(nodes, (n_levels, 1)), np.repeat(levels, n_nodes)])
    used, faces = _compact(faces, len(verts))
    return verts[used], faces


def _weld(lines: shapely.Geometry, distance: float) -> shapely.Geometry:
    """Noded linework in which no point is within ``distance`` of another
    point or of a segment it does not end.

    The same corner or edge computed in two layers (a wall's edge from an
    overlay, the cover's from the pattern) can differ in the last bits, or by
    grid rounding of a point along it; left apart, they make sliver cells and
    points that a float32 STL merges into degenerate triangles. Close points
    take the first one's coordinates; a segment passing close to a point is
    split there; the linework is noded again, until it settles.
    """
    for _ in range(8):
        segs = _segments(lines)
        pts, inverse = np.unique(segs.reshape(-1, 2), axis=0, return_inverse=True)
        ends = inverse.reshape(-1, 2)
        points = shapely.points(pts)
        i, j = shapely.STRtree(points).query(points, predicate="dwithin", distance=distance)
        label = _clusters(len(pts), i[i < j], j[i < j])
        ends = label[ends]
        ends = ends[ends[:, 0] != ends[:, 1]]  # segments collapsed to a point go
        # Points near a segment they do not end: split the segment there.
        lines_s = shapely.linestrings(pts[ends])
        ends_at = np.unique(ends, return_counts=True)[0]  # (counts: a plain np.unique imports numpy.ma, 30 ms)
        pi, si = shapely.STRtree(lines_s).query(shapely.points(pts[ends_at]), predicate="dwithin",
                                                 distance=distance)
        pi = ends_at[pi]
        off = (ends[si, 0] != pi) & (ends[si, 1] != pi)
        if not off.any() and np.array_equal(label, np.arange(len(pts))):
            return lines
        keep = np.ones(len(ends), bool)
        keep[si[off]] = False
        split = np.concatenate([np.stack([ends[si[off], 0], pi[off]], 1), np.stack([pi[off], ends[si[off], 1]], 1)])
        new = np.concatenate([ends[keep], split])
        new = new[new[:, 0] != new[:, 1]]
        lines = shapely.union_all(shapely.linestrings(pts[new]))
    raise GeometryError(f"plan linework does not settle under welding: features finer than {distance} mm")


def _segments(lines: shapely.Geometry) -> np.ndarray:
    """Every two-point segment of a (multi)linestring, (S, 2, 2)."""
    xy, idx = shapely.get_coordinates(shapely.get_parts(lines), return_index=True)
    same = idx[1:] == idx[:-1]
    return np.stack([xy[:-1][same], xy[1:][same]], 1)


def _clusters(n: int, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """Each point's cluster label (its smallest member) from close pairs (i, j)."""
    label = np.arange(n)
    while len(i):
        low = np.minimum(label[i], label[j])
        if np.all(label[i] == low) and np.all(label[j] == low):
            break
        np.minimum.at(label, i, low)
        np.minimum.at(label, j, low)
    return label


def cross_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.cross`` of two (N, 3) arrays, the same floats (numpy's own products and differences,
    in its order) without its axis moves and copies: a fifth of its time (1.3 ms at 24 000 rows)."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape), np.result_type(a, b))
    for k, (i, j) in enumerate(((1, 2), (2, 0), (0, 1))):
        np.multiply(a[:, i], b[:, j], out=out[:, k])
        out[:, k] -= a[:, j] * b[:, i]
    return out


def row_norms(x: np.ndarray) -> np.ndarray:
    """``np.linalg.norm(x, axis=1, keepdims=True)`` of a real (N, 3) array, the same floats (its own sum of squares)."""
    return np.sqrt(np.add.reduce(x * x, axis=1, keepdims=True))
