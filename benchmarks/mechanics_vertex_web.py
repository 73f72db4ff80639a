"""The base round each vertex as a membrane (issue 24, fifth round): the figures docs/mechanics.md quotes.

    python benchmarks/mechanics_vertex_web.py            # ~2 min of CPU

For the default design's vertices and the nylon + TPU (``table2``) and pure-TPU (``table2-tpu``)
3-module samples in 111, the bars' web (the default, ``vertex_web="bars"``) against the membrane
(``vertex_web="membrane"``, ``mechanics.web``):

1. the mid vertex's patch: its area, the mesh's convergence (the condensed stiffness's eigenvalues at
   four mesh sizes) and the two webs' stiffness for three motions of its strip ends;
2. the stress-free 111's axial stiffness (base held, top ring moved along the axis) with each web;
3. relaxed under the annealing prestress, and compressed to 3 mm (initial stiffness, first limit,
   where the path stops), each web, with and without the walls' contact.

``loadtests.compression`` takes ``vertex_web`` (sixth round; the fifth round's script stood in for it by
replacing the module's ``deploy`` and ``build``), and ``contact.energy`` counts every element's energy.

Not a test: the model's numbers, to be read against the data (``../shared/mechanics/README.md``).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import scipy.sparse.linalg as sla

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from yoshifab.errors import GeometryError  # noqa: E402
from yoshifab.mechanics import loadtests, model, web  # noqa: E402
from yoshifab.mechanics.elements import internal  # noqa: E402
from yoshifab.params import default_params, load_profile, make_params  # noqa: E402

PROFILES = ("table2", "table2-tpu")
WEBS = ("bars", "membrane")


def _params(profile: str):
    return default_params() if profile == "table2" else make_params(load_profile(profile))


def _old_web(xy: np.ndarray, widths: list[list[float]], E_s: float) -> np.ndarray:
    """The bars' web on the same strip ends: ``E t3 d / gap`` between every two strip ends (a strip end
    position carries one end per strip that starts there, each with its channel's width)."""
    m = len(xy)
    K = np.zeros((2 * m, 2 * m))
    ends = [(i, d) for i in range(m) for d in widths[i]]
    for a in range(len(ends)):
        for b in range(a + 1, len(ends)):
            (i, di), (j, dj) = ends[a], ends[b]
            gap = float(np.linalg.norm(xy[i] - xy[j]))
            if gap < 1e-9:
                continue
            e = (xy[j] - xy[i]) / gap
            v = np.zeros(2 * m)
            v[2 * i:2 * i + 2], v[2 * j:2 * j + 2] = -e, e
            K += E_s * 0.5 * (di + dj) / gap * np.outer(v, v)
    return K


def patch_figures() -> None:
    p = default_params()
    grabbed = []
    make = web.patch

    def keep(*args, **kwargs):
        grabbed.append(args)
        return make(*args, **kwargs)

    web.patch = keep
    try:
        model.build(p, ("111",) * 3, vertex_web="membrane")
    finally:
        web.patch = make
    args = next(a for a in grabbed if len(a[2]) == 8 and a[3][0][2] == p.r1_mm)
    print("1. the mid vertex's patch (r1 holes):")
    for h in (0.3, 0.2, 0.12, 0.08):
        pt = make(*args, h_mm=h)
        ev = np.linalg.eigvalsh(pt.stiffness)[3:]
        print(f"   mesh {h:.2f} mm: area {pt.area_mm2:.3f} mm^2, eigenvalues {ev[0]:.3f} .. {ev[-1]:.3f} N/mm")
    pt = make(*args)
    xy = pt.masters
    # A strip end at a rhombus facet's acute corner starts two strips (horizontal d2, inclined d1).
    widths = [[p.d2_mm, p.d1_mm] if abs(abs(y) - p.d2_mm / 2) < 1e-6 else [p.d1_mm] for _, y in xy]
    tpu = p.tpu
    K_old = _old_web(xy, widths, tpu.youngs_modulus_MPa * p.t3_mm / (1 - tpu.poisson_ratio ** 2))
    for name, u in (("across the horizontal crease (x)", np.c_[np.sign(xy[:, 0]), 0 * xy[:, 0]]),
                    ("along the axis (y)", np.c_[0 * xy[:, 0], np.sign(xy[:, 1])]),
                    ("a dilation", xy)):
        u = u.ravel()
        print(f"   {name}: membrane {u @ pt.stiffness @ u:.1f}, bars {u @ K_old @ u:.1f} N/mm "
              f"(x{(u @ K_old @ u) / (u @ pt.stiffness @ u):.1f})")


def axial(profile: str, vertex_web: str) -> float:
    """The stress-free 111's axial stiffness: base held, top ring moved 1 mm along the axis, N/mm."""
    boom = model.build(_params(profile), ("111",) * 3, vertex_web=vertex_web)
    m = boom.model
    K = internal(m, np.zeros(m.n_dofs))[2].tocsc()
    moved = 3 * boom.top + 2
    held = np.union1d(m.fixed, moved)
    free = np.setdiff1d(np.arange(m.n_dofs), held)
    u = np.zeros(m.n_dofs)
    u[moved] = -1.0
    u[free] = sla.spsolve(K[free][:, free], -(K[free][:, moved] @ u[moved]))
    return -float((K @ u)[moved].sum())


def compression(profile: str, vertex_web: str, **kw) -> str:
    try:
        doc = loadtests.compression(_params(profile), stroke_mm=3.0, vertex_web=vertex_web, **kw)
    except GeometryError as exc:
        return f"does not settle ({exc})"
    k, first = doc["initial_stiffness_N_per_mm"], doc["first_limit"]
    k_txt = "-" if k is None else f"{k:.1f} N/mm"
    lim = "none" if first is None else f"{first['load_N']:.1f} N at {first['displacement_mm']:.2f} mm"
    return f"{k_txt}, first limit {lim}; {doc.get('stopped') or 'reached 3 mm'}"


def main() -> None:
    patch_figures()
    print("2. stress-free 111, axial stiffness:")
    for prof in PROFILES:
        print(f"   {prof}: " + ", ".join(f"{w} {axial(prof, w):.1f} N/mm" for w in WEBS))
    print("3. compression to 3 mm (annealed, default rest):")
    for prof in PROFILES:
        for w in WEBS:
            for walls in (False, True):
                print(f"   {prof}, {w}{', walls' if walls else ''}: {compression(prof, w, wall_contact=walls)}")


if __name__ == "__main__":
    main()
