"""Speed and resolution of the mechanics model of the print (issue 24).

    python benchmarks/bench_mechanics.py            # speed figures, and docs/mechanics-resolution.png
    python benchmarks/bench_mechanics.py --compression-chart   # docs/mechanics-compression.png
    python benchmarks/bench_mechanics.py --whole-stroke        # the whole stroke, both samples; docs/mechanics-stroke.png
    python benchmarks/bench_mechanics.py --stroke-profile [MM] [PROFILE]   # where a stroke's CPU goes
    python benchmarks/bench_mechanics.py --stroke-anatomy [MM] [PROFILE]   # ... by solver call, per jump

Prints: the linear table of all 8 states of one design by the fast path (budget 20 ms), a
metrics-only sweep's stiffness columns (budget >= 1,000 cases/s on one core), and the 3-module
compression to its first peak (budget 2 s), as CPU time (user + sys: the machine may be shared) and
the wall clock's median of 3, the relaxed state made afresh each run; then the resolution study: the
111 boom's linear axial and bending stiffness at resolutions 1..4 against the finest, with the build
+ solve time of each. ``--whole-stroke``: the compression over the whole stroke (70 mm) for both
samples, its CPU time (budget 30 s), pop-ins and folded stroke against the measured ones, and
docs/mechanics-stroke.png (the curves over the authors' seven repeats). ``--stroke-profile``: one
sample's stroke (default nylon + TPU to 20 mm) under cProfile on the CPU clock, its time split into
factorizations, solves with a factor, element assembly (force + tangent), energy alone (line
searches), the strips' floor, GMRES's own work, and the rest (Python per step), with call counts.
``--stroke-anatomy``: the same stroke's CPU by solver call (no profiler): the plate steps' Newton
solves that converged and those that failed (stalled, or converged to an unstable state), the jumps'
first descents and the descents after each active-set correction, with their iterations, per jump.
"""

from __future__ import annotations

import resource
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from yoshifab.mechanics import linear, loadtests  # noqa: E402
from yoshifab.mechanics.model import build, cached_model  # noqa: E402
from yoshifab.params import default_params  # noqa: E402


def cpu_s() -> float:
    """This process's CPU time (user + sys), s."""
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def timed(f, repeat=3):
    """``(median CPU s, median wall s, last result)`` of ``repeat`` runs of ``f``."""
    cpus, walls = [], []
    for _ in range(repeat):
        c, t = cpu_s(), time.perf_counter()
        out = f()
        walls.append(time.perf_counter() - t)
        cpus.append(cpu_s() - c)
    return statistics.median(cpus), statistics.median(walls), out


def best(f, repeat=5):
    out = []
    for _ in range(repeat):
        t = time.perf_counter()
        f()
        out.append(time.perf_counter() - t)
    return min(out)


def speed() -> None:
    p = default_params()
    linear.fast_states(p)  # the reduced models, once per geometry
    q = default_params(t1_mm=0.7, d2_mm=1.3)
    # a new design on the cached geometry: only the figures change
    t = best(lambda: [linear.fast_stiffness(p, {"t1_mm": [q.t1_mm], "d2_mm": [q.d2_mm]}, s) for s in
                      ("000", "001", "010", "011", "100", "101", "110", "111")])
    print(f"linear stiffness, all 8 states of one design (fast path): {t * 1e3:.1f} ms (budget 20 ms)")
    n = 20_000
    rng = np.random.default_rng(1)
    cases = {"t1_mm": rng.uniform(0.4, 1.2, n), "d2_mm": rng.uniform(0.8, 2.5, n)}
    t = best(lambda: linear.fast_stiffness(p, cases), repeat=3)
    print(f"sweep stiffness columns (111, axial/bending and per gram): {n / t:,.0f} cases/s (budget 1,000)")
    from yoshifab.mechanics import prestress
    from yoshifab.mechanics.contact import folded_stack, plate_stroke

    def relax():
        prestress.forget_deployed()  # made afresh: the figure is a first test's, not a memo's
        return prestress.deploy(p, ("111",) * 3)

    def to_peak(dep):
        # As the compression document runs it: the plate a one-sided contact, the folded stack on.
        folded = build(p, ("000",) * 3).height_mm / 3
        return plate_stroke(dep.boom.model, dep.boom.top, dep.u, np.arange(1, 8) * 0.1,
                            stack=folded_stack(dep.boom, folded))

    c_dep, w_dep, dep = timed(relax)
    c_path, w_path, path = timed(lambda: to_peak(dep))
    c_all, w_all, _ = timed(lambda: to_peak(relax()))
    print(f"3-module compression to its first peak ({float(np.max(path.load_N)):.1f} N): relaxation "
          f"{c_dep:.2f} s + path {c_path:.2f} s = {c_all:.2f} s CPU, wall {w_all:.2f} s (median of 3; "
          f"{w_dep:.2f} + {w_path:.2f}) (budget 2 s)")
    c, w, doc = timed(lambda: (prestress.forget_deployed(), loadtests.compression(p, stroke_mm=3.0))[1])
    print(f"compression(default_params(), stroke_mm=3.0), to where the path stops "
          f"({doc['reached_mm']:.2f} mm): {c:.2f} s CPU, wall {w:.2f} s (median of 3)")


def whole_stroke(out: Path, stroke_mm: float = 70.0) -> None:
    """The 3-module compression over the whole stroke (``loadtests.compression``: the plate a
    one-sided contact, each pop-in a jump to the nearest stable state, the folded stack's contact) for
    both samples: CPU time (budget 30 s each), the pop-ins, the last one and the stroke at which the
    sample is folded against the measured ones, or where and why the stroke stopped."""
    from yoshifab.mechanics import prestress
    from yoshifab.params import load_profile, make_params

    import glob

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from yoshifab.mechanics import curves

    root = Path(__file__).resolve().parents[1]
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.4))
    measured = {"table2": (10, 67.9), "table2-tpu": (7, 59.7)}
    names = {"table2": ("Nylon_Full_expand", "nylon + TPU (default)"),
             "table2-tpu": ("TPU_Full_Expand", "TPU only (--profile table2-tpu)")}
    for ax, profile in zip(axes, ("table2", "table2-tpu")):
        prestress.forget_deployed()
        c0 = cpu_s()
        doc = loadtests.compression(make_params(load_profile(profile)), stroke_mm=stroke_mm)
        cpu = cpu_s() - c0
        pops, (n_meas, last_meas) = doc["snap_throughs"], measured[profile]
        F = np.asarray(doc["curve"]["load_N"])
        print(f"{profile}: whole stroke ({stroke_mm:g} mm asked) {cpu:.1f} s CPU (budget 30 s), "
              f"reached {doc['reached_mm']:.2f} mm in {len(F) - 1} states, {len(doc['jumps'])} jumps; "
              f"lowest load {F.min():.3g} N")
        fl = doc["first_limit"]
        print(f"  first limit {fl['load_N']:.2f} N at {fl['displacement_mm']:.3f} mm; "
              f"{len(pops)} pop-ins (measured {n_meas}): "
              + ", ".join(f"{x['load_N']:.1f} N at {x['displacement_mm']:.2f} mm" for x in pops))
        last = doc["last_pop_in_mm"]
        print(f"  last pop-in {last if last is None else round(last, 2)} mm, folded at "
              f"{doc['folded_at_mm']} mm (measured last pop-in {last_meas} mm); module heights at the end "
              f"{', '.join(f'{g:.2f}' for g in doc['module_heights_mm'][-1])} mm (000: "
              f"{doc['model']['folded_height_mm']:.2f}, stacked: {doc['model']['stacked_height_mm']:.2f})")
        print("  stopped:", doc["stopped"])
        name, title = names[profile]
        measured_top = 0.0
        for i, f in enumerate(sorted(glob.glob(str(root / "tests" / "data" / "mechanics" / f"{name}_Test_*.csv")))):
            c = curves.read_curve(f)
            measured_top = max(measured_top, float(np.max(c.load_N)))
            ax.plot(c.displacement_mm, c.load_N, color="0.75", lw=0.8, label="measured (7 repeats)" if i == 0 else None)
        d = np.asarray(doc["curve"]["displacement_mm"])
        ax.plot(d, F, color="#b5352f", lw=1.4, label=f"model: {len(pops)} pop-ins, {cpu:.0f} s CPU")
        if doc["stopped"]:
            ax.plot(d[-1], F[-1], "X", color="#b5352f", ms=10, mec="k",
                    label=f"model stops at {d[-1]:.1f} mm (its descent found no stable state)")
        ax.axvline(last_meas, color="0.4", ls="--", lw=0.8, label=f"measured last pop-in {last_meas} mm")
        top = max(measured_top, float(F.max()))
        if doc["folded_at_mm"] is not None:
            ax.axvline(doc["folded_at_mm"], color="#b5352f", ls=":", lw=1.0,
                       label=f"model folded at {doc['folded_at_mm']:.1f} mm (every module at its 000 height)")
            top = max(measured_top, float(F[d < doc["folded_at_mm"]].max()))
        # past the fold the stack's penalty rises to kN: the scale is the test's, up to the fold
        ax.set_ylim(-2, 1.15 * top)
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("plate travel, mm")
        ax.set_ylabel("load, N")
        ax.set_xlim(0, stroke_mm)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7.5, loc="upper right")
    fig.suptitle("3-module 111 compression over the whole stroke: the model (one-sided plate, pop-ins as "
                 "jumps to the nearest stable state, folded stack) against the authors' data", fontsize=9)
    fig.tight_layout()
    fig.savefig(out)
    print(f"wrote {out}")


#: ``stroke_profile``'s categories: (label, the functions whose *own* time counts in it, as
#: ``module.function`` or a C routine's name); everything else is the rest. Own (tottime) time, so
#: that nothing is counted twice.
PROFILE_PARTS = (
    ("factorizations (SuperLU gstrf, its inertia)", ("gstrf", "newton._factor", "newton.factor")),
    ("solves with a factor (SuperLU)", ("SuperLU.solve", "newton.solve")),
    ("element force + tangent", ("elements.internal", "elements.dihedral_derivatives", "elements._vectors",
                                 "elements._angles", "elements.rows_cross", "elements.rows_dot",
                                 "elements.rows_norm", "elements._stop_terms", "elements._web_terms")),
    ("energy alone (line searches)", ("elements.energy", "elements.dihedral", "elements.bar_lengths",
                                      "contact.energy", "floor.energy")),
    ("the strips' floor (terms, guards)", ("floor.floor_into", "floor.floor_slots", "floor._pressed_terms",
                                           "floor._fold_terms", "floor.triangle_heights",
                                           "floor.height_derivatives", "floor.height_vectors",
                                           "floor.fold_overs", "floor.allows", "floor.heights_mm")),
    ("sparse products (GMRES, assembly)", ("csr_matvec",)),
    ("GMRES's own work", ("newton.krylov_solve",)),
)


def _profile_key(file: str, name: str) -> str:
    """``module.function`` for Python code, the routine's name for C (``SuperLU.solve``, ``gstrf``)."""
    if name.startswith("<method '"):
        method, owner = name.split("'")[1], name.split("'")[3]
        return f"{owner}.{method}"
    if name.startswith("<built-in method "):
        return name[len("<built-in method "):-1].split(".")[-1]
    return f"{Path(file).stem}.{name}"


def stroke_profile(stroke_mm: float = 20.0, profile: str = "table2") -> None:
    """One sample's stroke under cProfile on the CPU clock: where the time goes, by category."""
    import cProfile
    import pstats

    from yoshifab.mechanics import prestress
    from yoshifab.params import load_profile, make_params

    p = make_params(load_profile(profile))
    prestress.forget_deployed()
    prof = cProfile.Profile(timer=time.process_time)
    c0 = cpu_s()
    prof.enable()
    doc = loadtests.compression(p, stroke_mm=stroke_mm)
    prof.disable()
    cpu = cpu_s() - c0
    stats = pstats.Stats(prof).stats
    own, calls, cumulative = {}, {}, {}
    for (file, _, name), (_, ncalls, tottime, cumtime, _) in stats.items():
        key = _profile_key(file, name)
        own[key] = own.get(key, 0.0) + tottime
        calls[key] = calls.get(key, 0) + ncalls
        cumulative[key] = max(cumulative.get(key, 0.0), cumtime)
    total = sum(own.values())
    print(f"{profile} to {stroke_mm:g} mm (reached {doc['reached_mm']:.2f}, {len(doc['jumps'])} jumps): "
          f"{cpu:.1f} s CPU, {total:.1f} s under the profiler")
    left = total
    for label, names in PROFILE_PARTS:
        t = sum(own.get(n, 0.0) for n in names)
        left -= t
        count = ", ".join(f"{n} x{calls[n]}" for n in names if calls.get(n))
        print(f"  {100 * t / total:5.1f} %  {t:6.1f} s  {label}  [{count}]")
    print(f"  {100 * left / total:5.1f} %  {left:6.1f} s  the rest (Python per step, array set-up)")
    named = {n for _, names in PROFILE_PARTS for n in names}
    top = sorted(((t, k) for k, t in own.items() if k not in named), reverse=True)[:8]
    print("  the rest's largest: " + ", ".join(f"{k} {t:.1f} s x{calls[k]}" for t, k in top))
    print(f"  by caller (cumulative): the relaxation (prestress.deploy) {cumulative.get('prestress.deploy', 0):.1f} s, "
          f"plate steps' Newton {cumulative.get('newton.newton_solve', 0):.1f} s, the jumps' descents "
          f"{cumulative.get('contact._jump', 0):.1f} s")
    for n in ("newton.newton_solve", "contact.minimize", "contact._jump", "newton.krylov_solve", "elements.internal",
              "gstrf", "SuperLU.solve"):
        print(f"  {n}: {calls.get(n, 0)} calls")


def stroke_anatomy(stroke_mm: float = 20.0, profile: str = "table2") -> None:
    """One sample's stroke, its CPU split by solver call (``contact.newton_solve`` for the plate steps,
    ``contact.minimize`` for the jumps), wrapped, not profiled: what each kind of call costs a jump."""
    from yoshifab.mechanics import contact, prestress
    from yoshifab.params import load_profile, make_params

    kinds: dict[str, list] = {}
    last = ["step"]

    def tally(kind, seconds, iterations):
        k = kinds.setdefault(kind, [0, 0.0, 0])
        k[0], k[1], k[2] = k[0] + 1, k[1] + seconds, k[2] + iterations

    newton_solve, minimize = contact.newton_solve, contact.minimize

    def timed_newton(*a, **kw):
        c = time.process_time()
        r = newton_solve(*a, **kw)
        kind = ("plate step: converged" if r.converged and not r.end_unstable else
                "plate step: converged unstable" if r.converged else "plate step: stalled")
        tally(kind, time.process_time() - c, r.iterations)
        last[0] = "step"
        return r

    def timed_descent(*a, **kw):
        c = time.process_time()
        r = minimize(*a, **kw)
        kind = "descent: a jump's first" if last[0] == "step" else "descent: after an active-set change"
        tally(kind + ("" if r.converged else " (failed)"), time.process_time() - c, r.iterations)
        last[0] = "descent"
        return r

    p = make_params(load_profile(profile))
    prestress.forget_deployed()
    contact.newton_solve, contact.minimize = timed_newton, timed_descent
    try:
        c0 = cpu_s()
        doc = loadtests.compression(p, stroke_mm=stroke_mm)
        cpu = cpu_s() - c0
    finally:
        contact.newton_solve, contact.minimize = newton_solve, minimize
    jumps = max(len(doc["jumps"]), 1)
    print(f"{profile} to {stroke_mm:g} mm: {cpu:.1f} s CPU, {len(doc['curve']['load_N']) - 1} states, "
          f"{len(doc['jumps'])} jumps, {len(doc['snap_throughs'])} pop-ins")
    for kind, (n, seconds, iterations) in sorted(kinds.items()):
        print(f"  {kind:42s} {n:5d} calls {seconds:7.1f} s ({100 * seconds / cpu:4.1f} %) {iterations:6d} iterations "
              f"({iterations / max(n, 1):4.1f} a call), {seconds / jumps:.3f} s a jump")


def resolution(out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    p = default_params()
    rows = []
    for r in (1, 2, 3, 4):
        cached_model.cache_clear()
        t0 = time.perf_counter()
        res = linear.state_stiffness(p, "111", r)
        t = time.perf_counter() - t0
        rows.append((r, res["axial_N_per_mm"], res["bending_y_N_per_mm"], res["torsion_Nmm_per_rad"], t,
                     len(build(p, ("111",) * 3, r).model.x0)))
        print(f"resolution {r}: axial {res['axial_N_per_mm']:.2f} N/mm, bending {res['bending_y_N_per_mm']:.3f} N/mm, "
              f"torsion {res['torsion_Nmm_per_rad']:.0f} N mm/rad, {rows[-1][5]} nodes, {t:.2f} s")
    a = np.array(rows)
    err = np.abs(a[:, 1:4] / a[-1, 1:4] - 1) * 100
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(9, 3.6), dpi=110)
    for j, name in enumerate(("axial", "bending", "torsion")):
        ax1.plot(a[:-1, 0], np.maximum(err[:-1, j], 1e-3), "o-", label=name)
    ax1.set_yscale("log")
    ax1.set_xlabel("resolution (facet halves subdivided per side)")
    ax1.set_ylabel("error against resolution 4, %")
    ax1.set_xticks([1, 2, 3])
    ax1.grid(alpha=0.3)
    ax1.legend(fontsize=8)
    ax2.plot(a[:, 0], a[:, 4] * 1e3, "s-", color="0.3")
    ax2.set_xlabel("resolution")
    ax2.set_ylabel("build + linear solve, ms")
    ax2.set_xticks([1, 2, 3, 4])
    ax2.grid(alpha=0.3)
    fig.suptitle("3-module 111 boom, linear stiffness: error against the finest model, and time", fontsize=9)
    fig.tight_layout()
    fig.savefig(out)
    print(f"wrote {out}")


def compression_chart(out: Path) -> None:
    """docs/mechanics-compression.png: the model's compression of both samples (3 modules, 111) to where
    displacement control stops, over the authors' seven repeats (tests/data/mechanics/)."""
    import glob

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from yoshifab.mechanics import curves
    from yoshifab.params import load_profile, make_params

    root = Path(__file__).resolve().parents[1]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for ax, (profile, name, title) in zip(axes, (("table2", "Nylon_Full_expand", "nylon + TPU (default)"),
                                                 ("table2-tpu", "TPU_Full_Expand", "TPU only (--profile table2-tpu)"))):
        for i, f in enumerate(sorted(glob.glob(str(root / "tests" / "data" / "mechanics" / f"{name}_Test_*.csv")))):
            c = curves.read_curve(f)
            keep = c.displacement_mm <= 8.0
            ax.plot(c.displacement_mm[keep], c.load_N[keep], color="0.7", lw=1,
                    label="measured (7 repeats)" if i == 0 else None)
        doc = loadtests.compression(make_params(load_profile(profile)), stroke_mm=3.0)
        d, F = doc["curve"]["displacement_mm"], doc["curve"]["load_N"]
        why = (doc["stopped"] or "converged").split(" reached")[0]
        ax.plot(d, F, color="#b5352f", lw=2,
                label=f"model, {doc['initial_stiffness_N_per_mm']:.1f} N/mm (stops: {why})")
        if doc["first_limit"]:
            ax.plot(doc["first_limit"]["displacement_mm"], doc["first_limit"]["load_N"], "o", color="#b5352f")
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("plate travel, mm")
        ax.set_ylabel("load, N")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("3-module 111 compression: model (TPU modulus fitted on the TPU-only initial stiffness; "
                 "creases with their TPU walls) against the authors' data", fontsize=9)
    fig.tight_layout()
    fig.savefig(out)
    print(f"wrote {out}")


if __name__ == "__main__":
    docs = Path(__file__).resolve().parents[1] / "docs"
    if "--compression-chart" in sys.argv:
        compression_chart(docs / "mechanics-compression.png")
    elif "--stroke-profile" in sys.argv:
        rest = sys.argv[sys.argv.index("--stroke-profile") + 1:]
        stroke_profile(float(rest[0]) if rest else 20.0, rest[1] if len(rest) > 1 else "table2")
    elif "--stroke-anatomy" in sys.argv:
        rest = sys.argv[sys.argv.index("--stroke-anatomy") + 1:]
        stroke_anatomy(float(rest[0]) if rest else 20.0, rest[1] if len(rest) > 1 else "table2")
    elif "--whole-stroke" in sys.argv:
        whole_stroke(docs / "mechanics-stroke.png")
    else:
        speed()
        resolution(docs / "mechanics-resolution.png")
