"""The authors' print file, read with trimesh and sectioned into plan regions.

``tests/data/reference/Assem_N3.3MF`` (a copy of ``../shared/reference/``,
carried with its MIT notice so that a fresh clone runs these tests) has no
materials; its parts are named.
Its thickness axis is y; it is turned onto our frame by the proper rotation
(x, y, z) -> (x, -z, y), then translated so its nylon centroid meets ours.
"""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import numpy as np
import trimesh

REFERENCE = Path(__file__).resolve().parent / "data" / "reference" / "Assem_N3.3MF"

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


def on_bed(parts: dict[str, list[trimesh.Trimesh]]) -> dict[str, list[trimesh.Trimesh]]:
    """Translate every part so the reference's base bottom is at z = 0."""
    z0 = min(m.bounds[0, 2] for m in parts["base+walls"])
    for meshes in parts.values():
        for m in meshes:
            m.apply_translation([0, 0, -z0])
    return parts
