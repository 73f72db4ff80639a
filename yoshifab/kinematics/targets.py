"""Built-in targets for ``yoshifab plan``: an arc, and the paper's letters as stroke data.

Every target is a polyline in mm in ``yoshifab shape``'s frame, starting at
the base (the origin). A planar drawing (an arc, a letter, an SVG path) is
laid in the y-z plane, one of the boom's three bending planes: drawing x
along +y, drawing up along +z. A letter is also turned in that plane so its
stroke leaves the base along the boom's axis (+z), as a boom clamped at the
letter's first point would.
"""

from __future__ import annotations

import math

import numpy as np


def _arc(cx: float, cy: float, r: float, a0_deg: float, a1_deg: float, step_deg: float = 2.0) -> list:
    n = max(2, int(math.ceil(abs(a1_deg - a0_deg) / step_deg)) + 1)
    a = np.radians(np.linspace(a0_deg, a1_deg, n))
    return list(zip(cx + r * np.cos(a), cy + r * np.sin(a)))


#: The paper's letters (Fig. 1a: "VT" and "CU", one boom each letter), height 1,
#: x to the right and y up, each a list of strokes. One boom draws one stroke:
#: T's bar is split at the stem, so a boom draws the stem and the bar's right
#: arm, and the left arm is a second boom's.
LETTERS: dict[str, list[list[tuple[float, float]]]] = {
    "V": [[(-0.35, 1.0), (0.0, 0.0), (0.35, 1.0)]],
    "C": [_arc(0.0, 0.5, 0.5, 50.0, 310.0)],
    "U": [[(-0.35, 1.0), *_arc(0.0, 0.35, 0.35, 180.0, 360.0), (0.35, 1.0)]],
    "T": [[(0.0, 0.0), (0.0, 1.0), (0.4, 1.0)], [(-0.4, 1.0), (0.0, 1.0)]],
}


def planar(points_2d, turn_to_axis: bool) -> np.ndarray:
    """A drawing's polyline (x right, y up) -> (N, 3) mm in the y-z plane, first point at the base.

    With ``turn_to_axis`` the drawing is also turned in its plane so its first
    segment points along +z.
    """
    p = np.asarray(points_2d, float)
    p = p - p[0]
    if turn_to_axis:
        d = p[1] - p[0]
        a = math.atan2(d[0], d[1])  # the turn that takes d to +y (the drawing's up, the boom's +z)
        c, s = math.cos(a), math.sin(a)
        p = p @ np.array([[c, s], [-s, c]])
    return np.column_stack([np.zeros(len(p)), p[:, 0], p[:, 1]])


def letter(name: str, height_mm: float) -> tuple[np.ndarray, list[str]]:
    """The first stroke of a letter as a target, and notes on what one boom cannot draw."""
    strokes = LETTERS[name]
    notes = []
    if len(strokes) > 1:
        notes.append(f"letter {name}: one boom draws one stroke; this plan is the first "
                     f"({len(strokes[0])} points), the other {len(strokes) - 1} stroke(s) need another boom")
    return planar(np.asarray(strokes[0]) * height_mm, turn_to_axis=True), notes


def arc(radius_mm: float, angle_deg: float) -> np.ndarray:
    """An arc of this radius turning through this angle, leaving the base along +z, bending toward +y."""
    n = max(2, int(math.ceil(abs(angle_deg))) + 1)  # a point a degree
    a = np.radians(np.linspace(0.0, angle_deg, n))
    return np.column_stack([np.zeros(n), radius_mm * (1 - np.cos(a)), radius_mm * np.sin(a)])
