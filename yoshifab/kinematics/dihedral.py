"""Signed fold angles of a triangulated surface: valley (toward the front) positive."""

from __future__ import annotations

import numpy as np


def edge_faces(faces: np.ndarray) -> dict[tuple[int, int], list[tuple[int, int, int]]]:
    """Each undirected edge -> its faces as (face, a, b), the face running a -> b."""
    out: dict[tuple[int, int], list] = {}
    for f, tri in enumerate(np.asarray(faces).tolist()):
        for a, b in ((tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0])):
            out.setdefault((min(a, b), max(a, b)), []).append((f, a, b))
    return out


def fold_angles(points: np.ndarray, faces: np.ndarray, adj: list) -> np.ndarray:
    """Signed fold angle per edge, degrees; 0 for boundary edges.

    Faces run counter-clockwise seen from the front. For an edge a -> b run by
    face 1 (so face 1 lies on its left), the fold is a valley -- the front
    faces turn toward each other -- when (n1 x n2) . (b - a) < 0.

    Args:
        points: (V, 3) positions; faces: (F, 3); adj: per edge, its
            (face, a, b) entries as from :func:`edge_faces`.
    """
    tri = points[faces]
    nrm = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    inner = np.array([len(a) == 2 for a in adj])
    out = np.zeros(len(adj))
    if not inner.any():
        return out
    f1, a, b = np.array([e[0] for e, i in zip(adj, inner) if i]).T.reshape(3, -1)
    f2 = np.array([e[1][0] for e, i in zip(adj, inner) if i])
    n1, n2 = nrm[f1], nrm[f2]
    c = np.cross(n1, n2)
    ang = np.degrees(np.arctan2(np.linalg.norm(c, axis=1), np.sum(n1 * n2, 1)))
    valley = np.sum(c * (points[b] - points[a]), 1) < 0
    out[inner] = np.where(valley, ang, -ang)
    return out
