"""A sweep's charts: the metrics against the axis with the most values, the
other axes as a colour scale and line styles; the status over the first two
axes; build time against triangles (full builds). matplotlib on Agg.

What a person reads: one line per value of the other axes, ordered by a
colour scale with its bar (not 27 lines in 10 repeating colours), and a
title that says which slice is drawn when there are more axes than a picture
holds. Each picture is drawn the cheapest way that looks the same: one
``LineCollection`` per panel, a fixed layout (no ``tight_layout``), the dots
rasterized, a modest dpi (``benchmarks/bench_charts.py`` measures each).
"""

from __future__ import annotations

import io
from dataclasses import dataclass

import numpy as np

#: The metrics drawn, and how their axes are labelled.
METRICS = {"w_mm": "facet height w, mm", "folded_height_per_module_mm": "folded height / module, mm",
           "stroke_3_modules_mm": "stroke of 3 modules, mm", "tilt_deg": "tilt, deg",
           "fold_margin_mm": "fold margin, mm", "mass_tpu_g": "TPU mass, g", "mass_nylon_g": "nylon mass, g"}

#: Line styles for a second other axis (more values than this: a slice of it is drawn).
STYLES = ("-", "--", ":", "-.")

#: The pictures are read on a screen: 90 dpi is sharp there and costs half of 130.
DPI = 90

DRAWN = ("pass", "warn", "fail")


def prepare() -> "Blank":
    """Import matplotlib's figure and Agg canvas (~0.35 s) and make the metrics figure's
    :func:`blank`, ahead of the rows: a sweep's charts process (``painter.py``) does this
    while the rows are computed."""
    return blank()


def _canvas():
    """matplotlib's Figure and its Agg canvas, without pyplot (its import and its figure
    manager: a chart here is drawn once and saved, never shown)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    return Figure, FigureCanvasAgg


def _figure(rows: int = 1, cols: int = 1, **kw):
    """A figure on the Agg canvas and its axes (``Figure.subplots``)."""
    figure, canvas = _canvas()
    fig = figure(**kw)
    canvas(fig)
    return fig, fig.subplots(rows, cols)


#: zlib's level for the PNGs: 3 encodes the metrics figure in 0.019 s against level 6's (PIL's
#: default) 0.032 s, for a file 10 % larger (90 kB against 82 kB).
PNG_LEVEL = 3


def _png(fig) -> bytes:
    """A figure's PNG bytes, no software stamp (same input, same bytes)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata={"Software": None}, pil_kwargs={"compress_level": PNG_LEVEL})
    return buf.getvalue()


def drawings(rows: list[dict], varied: list[str], note: str = "", ready: "Blank | None" = None) -> dict:
    """The charts of the table (``note``: what sample of the rows they are; ``ready``: a
    :func:`blank` for the metrics figure), each as the function that draws its PNG: name ->
    function, the costliest first."""
    out = {}
    if varied:
        out["metrics.png"] = lambda: metrics_png(rows, varied, note, ready)
    if len(varied) >= 2:
        out["status-map.png"] = lambda: status_png(rows, varied[:2], note)
    if any(r.get("triangles") for r in rows):
        out["time-vs-triangles.png"] = lambda: time_png(rows)
    return out


def charts(rows: list[dict], varied: list[str], note: str = "") -> dict[str, bytes]:
    """PNG charts from the table (``note``: what sample of the rows they are)."""
    return {name: draw() for name, draw in drawings(rows, varied, note).items()}


def pictures(rows: list[dict], varied: list[str], note: str = "", spread=None, ready: "Blank | None" = None
             ) -> dict[str, bytes]:
    """A sweep's charts as PNG bytes by name: :func:`drawings`, and the stiffness against the
    mass where the rows have the mechanics' columns (``spread``: runs the drawing functions,
    e.g. ``painter.spread`` on two cores; ``ready``: a :func:`blank` for the metrics figure)."""
    jobs = drawings(rows, varied, note, ready)
    if rows and any(k.startswith("k111_") for k in rows[0]):
        from .stiffness import stiffness_chart  # lazy, as the columns are (the mechanics: scipy)

        jobs["stiffness-vs-mass.png"] = lambda: stiffness_chart(rows)
    drawn = spread(list(jobs.values())) if spread else [draw() for draw in jobs.values()]
    return {name: data for name, data in zip(jobs, drawn) if data}


def _fmt(v) -> str:
    return f"{v:g}" if isinstance(v, (int, float)) else str(v)


def _values(rows: list[dict], key: str) -> list:
    return sorted({r[key] for r in rows if r.get(key) is not None}, key=lambda v: (isinstance(v, str), v))


def plan_axes(rows: list[dict], varied: list[str]) -> tuple[str, str | None, str | None, dict]:
    """Which axis is x (the most values), which the colour (the next most),
    which the line style (the next with at most 4 values), and the values the
    rest are held at (each at its middle value: a slice, said in the title)."""
    counts = {k: len(_values(rows, k)) for k in varied}
    order = sorted(varied, key=lambda k: -counts[k])  # stable: ties keep the given order
    x = order[0]
    colour = order[1] if len(order) > 1 and counts[order[1]] > 1 else None
    rest = [k for k in order[2:] if counts[k] > 1]
    style = next((k for k in rest if counts[k] <= len(STYLES)), None)
    held = {k: _values(rows, k)[counts[k] // 2] for k in rest if k != style}
    return x, colour, style, held


#: The metrics figure's text sizes, as rcParams: a tick is made as its axis is drawn (in
#: ``savefig``), with these; set afterwards (``tick_params``), every tick is restyled.
METRICS_STYLE = {"xtick.labelsize": 7, "ytick.labelsize": 7, "axes.titlesize": 9, "axes.labelsize": 8}


@dataclass(frozen=True)
class Blank:
    """The metrics figure before its rows: the figure, its 2 x 4 grid, a panel per metric and
    the colour bar's axes (in the last cell). Its making is ~0.04 s of the figure's ~0.3 s: a
    sweep's charts process makes it while the rows are computed (:func:`prepare`)."""

    fig: object
    grid: object
    panels: tuple
    bar: object


def blank() -> Blank:
    """A new :class:`Blank` (one figure, drawn once)."""
    from matplotlib import rc_context

    figure, canvas = _canvas()
    with rc_context(METRICS_STYLE):
        fig = figure(figsize=(13, 6), dpi=DPI)
        canvas(fig)
        grid = fig.add_gridspec(2, 4, left=0.06, right=0.985, bottom=0.09, top=0.88, wspace=0.42, hspace=0.32)
        panels = tuple(fig.add_subplot(grid[i // 4, i % 4]) for i in range(len(METRICS)))
        spare = grid[1, 3].get_position(fig)
        bar = fig.add_axes((spare.x0 + 0.5 * spare.width, spare.y0, 0.06 * spare.width, spare.height))
    return Blank(fig, grid, panels, bar)


def metrics_png(rows: list[dict], varied: list[str], note: str = "", ready: Blank | None = None) -> bytes:
    """Each metric against the axis with the most values; one line per value of
    the other axes, coloured on a scale (its bar in the eighth panel's place);
    on ``ready`` (a :func:`blank`, used up) if given.

    Drawn the cheap way: seven axes, no eighth to hide (the bar's and the
    legend's place is the grid's last cell), each panel's lines one
    ``LineCollection``, the text sizes set before any tick exists, at most five
    ticks an axis, and the x tick labels once a column (its panels share x).
    """
    from matplotlib import colormaps, rc_context
    from matplotlib.collections import LineCollection
    from matplotlib.colors import ListedColormap, Normalize
    from matplotlib.ticker import MaxNLocator as ticks

    ok = [r for r in rows if r["status"] in DRAWN]
    x, colour, style, held = plan_axes(ok, varied)
    ok = [r for r in ok if all(r.get(k) == v for k, v in held.items()) and r.get(x) is not None]
    cvals = _values(ok, colour) if colour else [None]
    svals = _values(ok, style) if style else [None]
    numeric = colour is not None and all(isinstance(v, (int, float)) for v in cvals)
    cmap = ListedColormap(colormaps["viridis"](np.linspace(0, 0.9, 256)))  # no pale yellow on white
    norm = Normalize(min(cvals), max(cvals) if max(cvals) > min(cvals) else min(cvals) + 1) if numeric else None
    tint = {v: cmap(norm(v)) if numeric else cmap(i / max(len(cvals) - 1, 1)) for i, v in enumerate(cvals)}
    groups: dict[tuple, list[dict]] = {}
    for r in ok:
        groups.setdefault((r.get(colour) if colour else None, r.get(style) if style else None), []).append(r)
    xs = [float(r[x]) for r in ok]
    # One x range for every panel (matplotlib's 5 % margins), so that a column's panels share it.
    span = (min(xs) - 0.05 * (max(xs) - min(xs)), max(xs) + 0.05 * (max(xs) - min(xs))) if xs else None
    with rc_context(METRICS_STYLE):
        ready = ready if ready is not None else blank()
        fig, grid, panels, cax = ready.fig, ready.grid, ready.panels, ready.bar
        for i, (ax, (m, label)) in enumerate(zip(panels, METRICS.items())):
            for s in svals:
                segs, cols = [], []
                for c in cvals:
                    pts = sorted((float(r[x]), r[m]) for r in groups.get((c, s), []) if r.get(m) is not None)
                    if pts:
                        segs.append(np.asarray(pts, float))
                        cols.append(tint[c])
                if segs:
                    ax.add_collection(LineCollection(segs, colors=cols, linewidths=1.1,
                                                     linestyles=STYLES[svals.index(s)] if style else "-"))
            if len(ok) <= 60:  # few cases: the cases themselves as dots
                ax.plot([float(r[x]) for r in ok if r.get(m) is not None],
                        [r[m] for r in ok if r.get(m) is not None], ".", ms=3, color="k", alpha=0.5)
            if span is not None and span[1] > span[0]:
                ax.set_xlim(*span)
                ax.autoscale_view(scalex=False)
            else:
                ax.autoscale_view()
            if i + 4 < len(METRICS):  # the panel below reads the same x: its labels say it
                ax.xaxis.set_tick_params(labelbottom=False)
            else:
                ax.set_xlabel(x)
            # A title at a fixed height: matplotlib otherwise measures every tick
            # label of the axes to place it (a third of the figure's cost).
            ax.set_title(label, y=1.0, pad=3)
            ax.xaxis.set_major_locator(ticks(4))
            ax.yaxis.set_major_locator(ticks(4))
        spare = grid[1, 3].get_position(fig)  # the last cell: the colour bar, the line styles
        if colour is not None:
            from matplotlib.cm import ScalarMappable

            if numeric:
                bar = fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), cax=cax,
                                   ticks=cvals if len(cvals) <= 8 else None)
            else:
                bar = fig.colorbar(ScalarMappable(Normalize(0, max(len(cvals) - 1, 1)), cmap), cax=cax,
                                   ticks=range(len(cvals)))
                bar.ax.set_yticklabels([_fmt(v) for v in cvals])
            bar.set_label(f"line colour: {colour}")
        else:
            fig.delaxes(cax)
        if style is not None:
            from matplotlib.lines import Line2D

            fig.legend([Line2D([], [], color="k", ls=STYLES[i]) for i in range(len(svals))],
                       [f"{style} = {_fmt(v)}" for v in svals], loc="center left", fontsize=7, frameon=False,
                       bbox_to_anchor=(spare.x0, spare.y0 + spare.height / 2))
        head = (f"{len(ok)} cases against {x}" + (f", a line per {colour}" if colour else "")
                + (f" and {style} (line style)" if style else ""))
        if held:
            head += "; held at " + ", ".join(f"{k} = {_fmt(v)}" for k, v in held.items()) + " (all in results.csv)"
        fig.suptitle(head + (f"\n{note}" if note else ""), fontsize=9)
        return _png(fig)


def status_png(rows: list[dict], axes: list[str], note: str = "") -> bytes:
    """The status of every case over the first two axes, a colour and marker per
    status and reasons; the legend says which check, the table says where."""
    a, b = axes
    base = {"pass": "tab:green", "warn": "tab:orange", "fail": "tab:red", "invalid": "lightgrey", "error": "black"}
    markers = "sodv^<>pPX*h"
    fig, ax = _figure(figsize=(8.5, 4.5), dpi=DPI)
    fig.subplots_adjust(left=0.09, right=0.64, bottom=0.12, top=0.9)
    worst: dict[tuple, tuple] = {}  # a point per (a, b): the worst case over the other axes
    rank = {"error": 0, "fail": 1, "invalid": 2, "warn": 3, "pass": 4}
    for r in rows:
        if r.get(a) is not None and r.get(b) is not None:
            reasons = r.get("reasons") or ""
            if r["status"] in ("invalid", "error"):  # a refusal's message: the parameter it names is the kind
                reasons = reasons.split(":")[0]
            else:  # a full build's reasons carry places ("thickness.features walls at ..."): the checks are the kind
                reasons = ";".join(sorted({x.split(" ")[0] for x in reasons.split(";") if x}))
            at, kind = (float(r[a]), float(r[b])), (r["status"], reasons)
            if at not in worst or rank.get(kind[0], 5) < rank.get(worst[at][0], 5):
                worst[at] = kind
    kinds: dict[tuple, list] = {}
    for at, kind in worst.items():
        kinds.setdefault(kind, []).append(at)
    others = len(rows) > len(worst)
    order = sorted(kinds, key=lambda sr: (list(base).index(sr[0]) if sr[0] in base else 9, sr[1]))
    for i, (status, reasons) in enumerate(order):
        pts = np.asarray(kinds[(status, reasons)])
        label = f"{status}: {reasons.replace(';', ', ')}" if reasons else status
        ax.scatter(pts[:, 0], pts[:, 1], c=base.get(status, "tab:blue"), s=18, label=f"{label[:60]} ({len(pts)})",
                   marker=markers[i % len(markers)], edgecolors="k", linewidths=0.2, rasterized=len(pts) > 200)
    for key, set_ticks in ((a, ax.set_xticks), (b, ax.set_yticks)):
        vals = _values(rows, key)
        if 1 < len(vals) <= 8 and all(isinstance(v, (int, float)) for v in vals):
            set_ticks(vals)  # a few values: ticks at them, not between
    ax.set_xlabel(a)
    ax.set_ylabel(b)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), title="status: reasons (points)",
              title_fontsize=7, frameon=False)
    ax.set_title("status over the first two axes" + (" (the worst over the other axes)" if others else "")
                 + (f"\n{note}" if note else ""), fontsize=9, y=1.0, pad=4)
    return _png(fig)


def time_png(rows: list[dict]) -> bytes:
    """A full build's seconds against its triangles, a dot per case."""
    timed = np.asarray([(r["triangles"], r["seconds"]) for r in rows if r.get("triangles")], float)
    fig, ax = _figure(figsize=(6, 4.5), dpi=DPI)
    fig.subplots_adjust(left=0.13, right=0.97, bottom=0.12, top=0.92)
    ax.plot(timed[:, 0], timed[:, 1], "o", ms=4, rasterized=len(timed) > 200)
    ax.set_xlabel("triangles (TPU + nylon)")
    ax.set_ylabel("case seconds")
    ax.set_title("build time against triangle count", fontsize=10, y=1.0, pad=4)
    return _png(fig)
