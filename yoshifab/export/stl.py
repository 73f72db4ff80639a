"""Binary STL, millimetres, the solid's own coordinates."""

from __future__ import annotations

import io

import trimesh

from ..bodies import Solid


def to_mesh(solid: Solid) -> trimesh.Trimesh:
    """The solid as a trimesh, unprocessed (vertex order kept)."""
    return trimesh.Trimesh(solid.vertices, solid.triangles, process=False)


def stl_bytes(solid: Solid) -> bytes:
    """Binary STL of one solid. Deterministic: the header carries no date."""
    return trimesh.exchange.stl.export_stl(to_mesh(solid))


def read_stl(data: bytes) -> trimesh.Trimesh:
    """Read STL bytes back as a reader would: vertices merged by position."""
    return trimesh.Trimesh(**trimesh.exchange.stl.load_stl(io.BytesIO(data)))
