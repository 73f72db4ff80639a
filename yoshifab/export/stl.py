"""Binary STL, millimetres, the solid's own coordinates."""

from __future__ import annotations

import io

import numpy as np
import trimesh

from ..bodies import Solid


def to_mesh(solid: Solid) -> trimesh.Trimesh:
    """The solid as a trimesh, unprocessed (vertex order kept)."""
    return trimesh.Trimesh(solid.vertices, solid.triangles, process=False)


def stl_bytes(solid: Solid) -> bytes:
    """Binary STL of one solid. Deterministic: the header carries no date."""
    return trimesh.exchange.stl.export_stl(to_mesh(solid))


def read_stl(data: bytes) -> trimesh.Trimesh:
    """Read STL bytes back as a slicer does: corners at the same float32
    position are one vertex (exact equality; no tolerance hides near misses)."""
    raw = trimesh.exchange.stl.load_stl(io.BytesIO(data))
    corners = np.ascontiguousarray(raw["vertices"], dtype=np.float64)
    rows = corners.view(np.dtype((np.void, corners.dtype.itemsize * 3))).ravel()
    _, first, inverse = np.unique(rows, return_index=True, return_inverse=True)
    return trimesh.Trimesh(corners[first], inverse.reshape(-1, 3), process=False)
