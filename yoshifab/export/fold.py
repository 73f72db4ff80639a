"""NAME.fold: the ideal crease pattern in FOLD 1.1, with folded-state angles.

For paper prototypes and folding simulators (Origami Simulator reads
``vertices_coords``, ``edges_vertices``, ``edges_assignment`` and
``faces_vertices``): the kinematic pattern without the print's grooves,
facets of base L and height w, 2n across and two rows per module, the seam
splitting the end facets in half. Horizontal creases are valleys (V),
inclined ones mountains (M), the sheet's edges and the seam boundaries (B).
``edges_foldAngle`` is each crease's fold angle in the folded (0 pop-out)
boom, in degrees, valley positive, measured on the folded geometry.
"""

from __future__ import annotations

import json

import numpy as np

from ..kinematics.dihedral import edge_faces, fold_angles
from ..kinematics.folded import folded_positions


def crease_pattern(n: int, modules: int, length_mm: float, w: float):
    """Vertices (x, y, line), counter-clockwise triangular faces."""
    L = length_mm
    verts: dict[tuple[int, int], int] = {}  # (line, 2x/L) -> index
    coords = []

    def v(line: int, x2: int) -> int:  # x in half-L steps
        key = (line, x2)
        if key not in verts:
            verts[key] = len(coords)
            coords.append((x2 * L / 2, line * w, line))
        return verts[key]

    faces = []
    for r in range(2 * modules):
        lo, up = r, r + 1
        half_lo = r % 2 == 0  # the lower line's ring vertices sit at half steps
        for j in range(n):
            if half_lo:  # bases on the upper line, apexes on the lower
                faces.append((v(up, 2 * j + 2), v(up, 2 * j), v(lo, 2 * j + 1)))
                if j:
                    faces.append((v(lo, 2 * j - 1), v(lo, 2 * j + 1), v(up, 2 * j)))
            else:
                faces.append((v(lo, 2 * j), v(lo, 2 * j + 2), v(up, 2 * j + 1)))
                if j:
                    faces.append((v(up, 2 * j + 1), v(up, 2 * j - 1), v(lo, 2 * j)))
        # The seam's halves of the split facet, at both ends of the sheet.
        if half_lo:
            faces += [(v(lo, 0), v(lo, 1), v(up, 0)), (v(lo, 2 * n - 1), v(lo, 2 * n), v(up, 2 * n))]
        else:
            faces += [(v(lo, 0), v(up, 1), v(up, 0)), (v(lo, 2 * n), v(up, 2 * n), v(up, 2 * n - 1))]
    return np.array(coords, float), np.array(faces, np.int64)


def fold_bytes(build) -> bytes:
    p, pat = build.params, build.pattern
    coords, faces = crease_pattern(p.n, p.modules, p.length_mm, pat.w)
    by_edge = edge_faces(faces)
    edges = np.array(sorted(by_edge), np.int64)
    adj = [by_edge[tuple(e)] for e in edges.tolist()]
    xy = coords[:, :2]
    line = coords[:, 2].astype(int)
    top = 2 * p.modules
    assignment = []
    for (a, b), fs in zip(edges.tolist(), adj):
        if len(fs) == 1:
            assignment.append("B")
        elif line[a] == line[b]:
            assignment.append("V" if 0 < line[a] < top else "B")
        else:
            assignment.append("M")
    p3 = folded_positions(p.n, p.beta_deg, p.length_mm, xy[:, 0], line)
    angles = fold_angles(p3, faces, adj)
    doc = {
        "file_spec": 1.1,
        "file_creator": f"yoshifab {build.report['yoshifab']}",
        "file_classes": ["singleModel"],
        "frame_title": f"{build.name}: ideal crease pattern (no print grooves)",
        "frame_classes": ["creasePattern"],
        "frame_attributes": ["2D", "manifold", "orientable"],
        "frame_unit": "mm",
        "vertices_coords": np.round(xy, 6).tolist(),
        "edges_vertices": edges.tolist(),
        "edges_assignment": assignment,
        "edges_foldAngle": [round(a, 6) if s in "MV" else 0 for a, s in zip(angles.tolist(), assignment)],
        "faces_vertices": faces.tolist(),
    }
    # Compact: with an indent the json module falls back to its slow Python encoder.
    return (json.dumps(doc, separators=(",", ":")) + "\n").encode()
