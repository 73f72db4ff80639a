"""Binary STL, millimetres, the solid's own coordinates.

Binary STL is an 80-byte header, a triangle count, and 50 bytes a triangle
(normal, three corners, all float32, and a 16-bit attribute): one numpy
record array each way. Written here rather than through trimesh so that a
build does not pay trimesh's import (0.1 s of a 0.6 s command); the tests
read every file back with trimesh, an independent reader.

A build checks its STL bytes as a slicer reads them (:func:`read_stl`: corners
merged by float32 position). :func:`read_back` gets the same mesh without the
sort of every corner when the bytes hold the solid's own triangles and no two
of its vertices share a float32 position: then merging by position merges
exactly the solid's shared vertices, and the mesh read back is the solid's.
"""

from __future__ import annotations

import numpy as np

from ..bodies import Solid, cross_rows, row_norms

_RECORD = np.dtype([("normal", "<f4", 3), ("corners", "<f4", (3, 3)), ("attr", "<u2")])
_HEADER = b"binary STL written by yoshifab; units: millimetres".ljust(80, b" ")


def stl_bytes(solid: Solid) -> bytes:
    """Binary STL of one solid. Deterministic: the header carries no date."""
    tri = solid.vertices[solid.triangles]
    n = cross_rows(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    n /= np.maximum(row_norms(n), 1e-300)
    rec = np.zeros(len(tri), _RECORD)
    rec["normal"] = n
    rec["corners"] = tri
    return _HEADER + np.uint32(len(tri)).tobytes() + rec.tobytes()


def read_stl(data: bytes) -> tuple[np.ndarray, np.ndarray]:
    """Read binary STL bytes as a slicer does: corners at the same float32
    position are one vertex (exact equality; no tolerance hides a near miss).

    Returns:
        vertices (V, 3) float64 (the stored float32 values), triangles (T, 3).
    """
    count = int(np.frombuffer(data, "<u4", 1, 80)[0])
    if len(data) != 84 + count * _RECORD.itemsize:
        raise ValueError(f"not a binary STL: {len(data)} bytes for {count} triangles")
    corners = np.frombuffer(data, _RECORD, count, 84)["corners"].reshape(-1, 3)
    rows = np.ascontiguousarray(corners).view(np.dtype((np.void, 12))).ravel()
    _, first, inverse = np.unique(rows, return_index=True, return_inverse=True)
    return corners[first].astype(np.float64), inverse.reshape(-1, 3).astype(np.int64)


def read_back(data: bytes, solid: Solid) -> tuple[np.ndarray, np.ndarray] | None:
    """The mesh :func:`read_stl` reads from ``data``, up to the order of its
    vertices, when that is ``solid``'s own: the bytes' corners are, bit for bit,
    the solid's triangles at float32, and its vertices stay distinct at float32.
    Then the read-back mesh is ``solid.triangles`` on its float32 vertices, and
    closed if the solid is. ``None`` when either test fails (read the bytes).
    """
    count = int(np.frombuffer(data, "<u4", 1, 80)[0]) if len(data) >= 84 else -1
    if count != len(solid.triangles) or len(data) != 84 + count * _RECORD.itemsize:
        return None
    f32 = np.ascontiguousarray(solid.vertices, "<f4")
    corners = np.frombuffer(data, _RECORD, count, 84)["corners"]
    if not np.array_equal(corners.view("<u4"), f32[solid.triangles].view("<u4")):
        return None
    words = f32.view("<u4")  # a point's three float32s as bits: one position, one triple
    order = np.lexsort(words.T[::-1])
    if len(f32) > 1 and (words[order[1:]] == words[order[:-1]]).all(axis=1).any():
        return None  # two vertices at one float32 position: a reader merges them
    return f32.astype(np.float64), solid.triangles


def signed_volume(vertices: np.ndarray, triangles: np.ndarray) -> float:
    """Enclosed volume of a closed, outward-oriented mesh (the divergence theorem)."""
    o = vertices.mean(axis=0)  # about its centre: less cancellation far from the origin
    a, b, c = (vertices[triangles[:, k]] - o for k in range(3))
    return float(np.einsum("ij,ij->", a, cross_rows(b, c)) / 6.0)
