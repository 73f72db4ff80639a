"""docs/mechanics-solvers.png: where load control, displacement control and arc length stop.

Panel 1 is the von Mises two-bar truss with a soft spring in series above its apex (half span 10 mm,
rise 2 mm, bars 100 N/mm, spring 1 N/mm, 20 mm long), loaded and measured at the spring's top. Its
closed form is d = w + F(w) / ks with F(w) = 2 k (L0 - L) (h - w) / L: the load has a maximum (load
control stops there) and the displacement turns back (a snap-back: displacement control stops there);
arc length follows the whole curve; the dashed line is what a displacement-controlled machine records
along it (``controlled_response``: the load drops at constant d where the path snaps back); the plate
(``contact.plate_stroke``: the spring's top pressed by a one-sided plate, moved in steps) jumps there
to the far branch (dotted: the drop), where the closed form puts it, and never pulls. Panel 2 is
the same three solvers on the 3-module compression test of the printed boom (``prestress.deploy``:
111, annealing prestress, the top ring on one rigid plate; the one-sided plate as the compression
document runs it), minutes rather than seconds (``--no-boom``
skips it).

Run: ``python benchmarks/mechanics_solvers_chart.py [--out docs/mechanics-solvers.png]``.
"""

from __future__ import annotations

import argparse
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from yoshifab.mechanics.contact import folded_stack, plate_stroke  # noqa: E402
from yoshifab.mechanics.elements import Model  # noqa: E402
from yoshifab.mechanics.solvers import (arc_length, controlled_response, displacement_control,  # noqa: E402
                                        load_control)

A_MM, H_MM, K_BAR, KS, SPRING_MM = 10.0, 2.0, 100.0, 1.0, 20.0
COLOURS = {"load control": "#d62728", "displacement control": "#1f77b4", "arc length": "#2ca02c",
           "plate (one-sided)": "#9467bd"}


def as_path(stroke):
    """A ``contact.Stroke`` in the shape ``draw`` reads (its jumps drawn as the drops they are)."""
    from types import SimpleNamespace

    return SimpleNamespace(displacement_mm=stroke.displacement_mm, load_N=stroke.load_N, stopped=stroke.stopped,
                           converged=stroke.converged, snap_backs=[], limits=[], stable_held=None,
                           jumps=stroke.jumps)


def snap_back_truss() -> Model:
    x = np.array([[-A_MM, 0, 0], [A_MM, 0, 0], [0, 0, H_MM], [0, 0, H_MM + SPRING_MM]])
    return Model(x, [[0, 2], [1, 2], [2, 3]], [K_BAR, K_BAR, KS], np.zeros((0, 4), int), [], [],
                 [0, 1, 2, 3, 4, 5, 7, 9, 10])


def closed_form(w_mm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    L0 = np.hypot(A_MM, H_MM)
    L = np.sqrt(A_MM**2 + (H_MM - w_mm) ** 2)
    F = 2 * K_BAR * (L0 - L) * (H_MM - w_mm) / L
    return w_mm + F / KS, F


def solve_truss():
    m = snap_back_truss()
    f = np.zeros(m.n_dofs)
    f[11] = -1.0
    stroke = 8.0
    out = {}
    for name, fn in (
        ("arc length", lambda: arc_length(m, f, f, d_max_mm=stroke, steps=120, plate=[11])),
        ("displacement control", lambda: displacement_control(m, [11], -stroke, steps=40)),
        ("load control", lambda: load_control(m, f, f, lam_max=10.0, steps=20)),
        ("plate (one-sided)", lambda: as_path(plate_stroke(m, [3], np.zeros(m.n_dofs), np.arange(1, 41) * 0.2,
                                                           cutbacks=10))),
    ):
        t = time.perf_counter()
        p = fn()
        out[name] = (p, time.perf_counter() - t)
    w = np.linspace(0, 2.6 * H_MM, 2000)
    d, F = closed_form(w)
    keep = d <= stroke + 0.3
    return out, (d[keep], F[keep])


def compression_paths(stroke_mm: float = 3.0):
    """The three solvers on the 3-module compression test of the printed boom (the model helper's
    ``prestress.deploy``: the paper's nylon + TPU sample in 111, relaxed under its annealing prestress),
    all with the top ring on one rigid plate and from the same relaxed state; None if it is missing."""
    try:
        from yoshifab.mechanics.model import build
        from yoshifab.mechanics.prestress import deploy
        from yoshifab.params import default_params
    except ImportError:
        return None
    dep = deploy(default_params(modules=3), ("111",) * 3)
    boom, m = dep.boom, dep.boom.model
    plate = 3 * boom.top + 2
    f = np.zeros(m.n_dofs)
    f[plate] = -1.0 / len(plate)          # 1 N on the plate, pushing down
    w = -boom.axial_vector()              # the plate's travel, down positive
    steps = int(round(stroke_mm / 0.1))   # the compression document's 0.1 mm a step
    out = {}
    for name, fn in (
        ("arc length", lambda: arc_length(m, f, w, d_max_mm=stroke_mm, steps=steps, max_steps=1500,
                                          u0=dep.u, plate=plate)),
        ("displacement control", lambda: displacement_control(m, plate, -stroke_mm, steps, u0=dep.u)),
        ("load control", lambda: load_control(m, f, w, lam_max=150.0, steps=steps, u0=dep.u, plate=plate)),
        ("plate (one-sided)", lambda: as_path(plate_stroke(
            m, boom.top, dep.u, np.arange(1, steps + 1) * 0.1,
            stack=folded_stack(boom, build(default_params(modules=3), ("000",) * 3).height_mm / 3)))),
    ):
        t = time.perf_counter()
        p = fn()
        out[name] = (p, time.perf_counter() - t)
        print(f"  compression, {name}: {len(p.load_N) - 1} steps, {out[name][1]:.1f} s, stopped={p.stopped}", flush=True)
    return out


def draw(ax, paths, reference=None, title="", zoom=None):
    """Load against displacement for each solver, where each stops marked (X) and turns back (o)."""
    axes = [ax]
    if zoom is not None:
        inset = ax.inset_axes([0.56, 0.08, 0.41, 0.42])
        inset.set_xlim(*zoom[0]), inset.set_ylim(*zoom[1])
        ax.indicate_inset_zoom(inset, edgecolor="0.4")
        axes.append(inset)
    for a in axes:
        if reference is not None:
            a.plot(*reference, color="0.8", lw=5, label="closed form", zorder=1)
        for name, (p, seconds) in paths.items():
            c = COLOURS[name]
            style = (dict(lw=2.0, marker=".", ms=3) if name == "arc length"
                     else dict(lw=1.2, marker="s", ms=2.5) if name.startswith("plate") else dict(lw=0, marker="o", ms=3.5))
            a.plot(p.displacement_mm, p.load_N, color=c, label=f"{name} ({len(p.load_N) - 1} steps, "
                   f"{seconds:.2f} s)", zorder=3, **style)
            if p.stopped:
                a.plot(p.displacement_mm[-1], p.load_N[-1], "X", color=c, ms=11, mec="k", zorder=5)
            for s in p.snap_backs:
                a.plot(s["displacement_mm"], s["load_N"], "o", mfc="none", mec=c, ms=11, mew=1.5, zorder=4)
            for j in getattr(p, "jumps", []):
                a.plot([j["displacement_mm"]] * 2, [j["load_N"], j["to_load_N"]], color=c, lw=1.2, ls=":", zorder=4)
            for s in p.limits:
                a.plot(s["displacement_mm"], s["load_N"], "^", mfc="none", mec=c, ms=10, mew=1.2, zorder=4)
            if p.stable_held is not None:
                r = controlled_response(p)
                a.plot(r.displacement_mm, r.load_N, color="k", lw=1.0, ls="--", zorder=6,
                       label="what a displacement-controlled test records "
                       f"({len(r.jumps)} drop{'s' if len(r.jumps) != 1 else ''} at constant d)")
        a.axhline(0, color="0.5", lw=0.6)
        a.grid(alpha=0.3)
    y = 0.97
    for name, (p, _) in paths.items():
        if p.stopped:
            ax.text(0.02, y, f"{name}: {p.stopped.split(':')[0]}", transform=ax.transAxes, fontsize=8,
                    color=COLOURS[name], va="top")
            y -= 0.055
    ax.set_xlabel("displacement of the loaded point, d (mm)")
    ax.set_ylabel("load, F (N)")
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(0.0, y))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="docs/mechanics-solvers.png")
    ap.add_argument("--no-boom", action="store_true", help="only the truss panel (seconds, not minutes)")
    args = ap.parse_args()
    truss, reference = solve_truss()
    comp = None if args.no_boom else compression_paths()
    fig, axes = plt.subplots(1, 2 if comp else 1, figsize=(13 if comp else 7.5, 5.2), squeeze=False)
    draw(axes[0, 0], truss, reference, "von Mises truss with a soft spring in series (a snap-back)\n"
         "at the spring's top; X: where a solver stops, triangle: load maximum, o: d turns back",
         zoom=((3.55, 4.05), (2.6, 3.1)))
    if comp:
        draw(axes[0, 1], comp, None, "the printed boom, 3 modules in 111, between plates (annealing\n"
             "prestress; top ring on one rigid plate, or on the one-sided plate; X: where a solver stops)")
    fig.tight_layout()
    fig.savefig(args.out, dpi=130)
    for name, (p, s) in list(truss.items()) + [(f"boom {k}", v) for k, v in (comp or {}).items()]:
        print(f"{name:22s} steps={len(p.load_N) - 1:3d}  {s:.2f} s  converged={p.converged}  stopped={p.stopped}")
        for j in getattr(p, "jumps", []):
            print(f"    jump     d = {j['displacement_mm']:.4f} mm, F {j['load_N']:.4f} -> {j['to_load_N']:.4f} N")
        for lim in p.limits:
            print(f"    limit    F = {lim['load_N']:.4f} N at d = {lim['displacement_mm']:.4f} mm")
        for sb in p.snap_backs:
            print(f"    snap-back d = {sb['displacement_mm']:.4f} mm at F = {sb['load_N']:.4f} N")
    d, F = reference
    first = slice(0, int(np.argmin(F)))   # the rising branch up to the minimum load
    print(f"closed form: peak F = {F[first].max():.4f} N, snap-back d = {d[first].max():.4f} mm")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
