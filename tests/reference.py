"""The authors' print file, read with trimesh and sectioned into plan regions.

``../shared/reference/Assem_N3.3MF`` has no materials; its parts are named.
Its thickness axis is y; it is turned onto our frame by the proper rotation
(x, y, z) -> (x, -z, y), then translated so its nylon centroid meets ours.
"""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import numpy as np
import shapely
import trimesh

REFERENCE = Path(__file__).resolve().parents[1].parent / "shared" / "reference" / "Assem_N3.3MF"

# (x, y, z) -> (x, -z, y): the file's +y (up through the layers) becomes our +z.
_TURN = np.array([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]], float)

PART_KIND = {
    "flat triangle": "nylon", "R_U triangle": "nylon", "R_D triangle": "nylon",
    "tpu triangle cover": "cover", "tpu base support N3": "base+walls",
}


def load_parts(path: Path = REFERENCE) -> dict[str, list[trimesh.Trimesh]]:
    """Meshes of the reference by kind (nylon, cover, base+walls), turned."""
    scene = trimesh.load(path)
    parts: dict[str, list[trimesh.Trimesh]] = defaultdict(list)
    for node in scene.graph.nodes_geometry:
        transform, name = scene.graph[node]
        mesh = scene.geometry[name].copy()
        mesh.apply_transform(_TURN @ transform)
        parts[PART_KIND[name]].append(mesh)
    return dict(parts)


def section(meshes, z: float) -> shapely.Geometry:
    """The union of the meshes' sections by the plane at height ``z``."""
    out = []
    for mesh in meshes:
        path = mesh.section(plane_origin=[0, 0, z], plane_normal=[0, 0, 1])
        if path is None:
            continue
        planar, _ = path.to_2D(to_2D=np.eye(4))
        out.extend(planar.polygons_full)
    return shapely.union_all(out)
