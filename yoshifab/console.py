"""What the terminal shows: rich tables and lines for each command's result.

Pure presentation: each function takes a result (a build, a boom, a
document) and prints it; nothing here computes or writes a file.

rich is imported when something is to be printed with it: a build's summary
going to a pipe or a file (no colour, no box) is printed by :class:`Plain`,
the very bytes rich would print, without rich's import (30-60 ms of a small
build's start-up); anything :class:`Plain` cannot match byte for byte goes
to rich.
"""

from __future__ import annotations

import math
import os
import re
import sys
from pathlib import Path

#: The colour of each severity word; the rest of a line is plain.
COLOUR = {"fail": "red", "warn": "yellow", "info": "cyan"}


def Console(**options):  # noqa: N802 - rich's Console, imported on first use
    from rich.console import Console as RichConsole

    return RichConsole(**options)


def Table(*args, **options):  # noqa: N802 - rich's Table, imported on first use
    from rich.table import Table as RichTable

    return RichTable(*args, **options)


def terminal():
    """Where a command prints: :class:`Plain` where rich would print plain text (stdout
    not a terminal, nothing forcing colour), else rich's Console."""
    forced = {"FORCE_COLOR", "TTY_COMPATIBLE", "TTY_INTERACTIVE", "JUPYTER_COLUMNS"} & set(os.environ)
    if sys.platform == "win32" or forced or "IPython" in sys.modules or sys.stdout.isatty():
        return Console(highlight=False)
    return Plain(_width())


def _width() -> int:
    """The width rich gives a console that is not a terminal: COLUMNS, else a terminal's on
    stdin, stdout or stderr, else 80."""
    width = None
    for fd in (0, 1, 2):
        try:
            width = os.get_terminal_size(fd)[0]
            break
        except (AttributeError, ValueError, OSError):
            pass
    columns = os.environ.get("COLUMNS")
    return (int(columns) if columns is not None and columns.isdigit() else width) or 80


#: Text rich prints as it is in a table: printable ASCII without markup ([), escapes or emoji codes (:x:).
_VERBATIM = re.compile(r"[ -~]*")
_MARKUP = re.compile(r"[\\\[]|:\S*:")


def _verbatim(text: str) -> bool:
    return _VERBATIM.fullmatch(text) is not None and not _MARKUP.search(text) and text == text.strip()


class Plain:
    """A console for a pipe or a file: lines and tables as rich prints them there
    (no style, no box), without importing rich; what it cannot match, rich prints."""

    def __init__(self, width: int):
        self.width = width

    def print(self, table: "PlainTable") -> None:
        text = table.render(self.width)
        if text is None:  # rich's folding or markup: rich does it
            Console(highlight=False, width=self.width).print(table.rich())
        else:
            sys.stdout.write(text)

    def line(self, text: str) -> None:
        if any(ord(c) < 32 or ord(c) == 127 for c in text):  # a tab or control code: as rich treats it
            line(Console(highlight=False), text)
        else:
            sys.stdout.write(text + "\n")


class PlainTable:
    """A :func:`table` for :class:`Plain`: the title centred, a header and the rows,
    columns one space apart, each as wide as its widest cell."""

    def __init__(self, title: str, columns, right=(), whole=None):
        self.title, self.columns, self.right, self.whole, self.rows = title, tuple(columns), right, whole, []

    def add_row(self, *cells: str) -> None:
        self.rows.append(cells)

    def render(self, width: int) -> str | None:
        """The table's text, or None where rich would fold a cell or read markup in one."""
        cells = [self.columns, *self.rows]
        if self.whole or not all(_verbatim(c) for c in (self.title, *(c for r in cells for c in r))):
            return None
        last = len(self.columns) - 1
        pads = [(0 if k == 0 else 1) + (0 if k == last else 1) for k in range(last + 1)]
        widths = [max(len(r[k]) for r in cells) or 1 for k in range(last + 1)]
        total = sum(widths) + sum(pads)
        if total > width or len(self.title) > total:
            return None
        out = []
        if self.title:
            left = (total - len(self.title)) // 2
            out.append(" " * left + self.title + " " * (total - len(self.title) - left))
        for r in cells:  # each cell padded by a space on each side but the table's edges
            out.append("".join(" " * (k > 0) + (c.rjust if name in self.right else c.ljust)(w) + " " * (k < last)
                               for k, (c, w, name) in enumerate(zip(r, widths, self.columns))))
        return "\n".join(out) + "\n"

    def rich(self):
        t = table(self.title, self.columns, self.right, self.whole)
        for r in self.rows:
            t.add_row(*r)
        return t


def line(console, text: str, severity: str | None = None) -> None:
    """One line as it is, never wrapped or cut: a terminal folds it for the eye,
    a pipe or ``grep`` gets it whole (rich would wrap it at the console width,
    before a path). ``severity`` colours the leading word."""
    if isinstance(console, Plain):
        console.line(f"{severity} {text}" if severity else text)
        return
    from rich.text import Text

    t = Text(text)
    if severity:
        t = Text.assemble((severity, COLOUR.get(severity, "")), " ", text)
    console.print(t, soft_wrap=True, overflow="ignore", highlight=False)


def wrote(console, paths) -> None:
    """``wrote PATH`` for each path, each on one line, whole."""
    console = console or terminal()
    for p in paths:
        line(console, f"wrote {p}")


def plain() -> dict:
    """A Table's options: a pipe or a file gets plain lines (no box drawing, which
    grep, cut and diff would read as text); a terminal the boxed table."""
    return {} if sys.stdout.isatty() else {"box": None, "pad_edge": False}


def table(title: str, columns, right=(), whole: dict[str, int] | None = None, console=None):
    """A table that folds a long cell onto a second line rather than cutting it
    ("yoshim..."), at any width; ``whole`` columns (name: width) are never
    split (a z range folded in two reads as two numbers). For a :class:`Plain`
    ``console``, a :class:`PlainTable`."""
    if isinstance(console, Plain):
        return PlainTable(title, columns, right, whole)
    t = Table(title=title, show_header=True, **plain())
    whole = whole or {}
    for c in columns:
        t.add_column(c, justify="right" if c in right else "left", overflow="fold", no_wrap=c in whole,
                     min_width=whole.get(c))
    return t


def actions(console: Console, findings, p=None, prefix: str = "") -> None:
    """Every warn and fail and each actionable info in one line, repeated ones
    grouped with the worst place and the fix (``checks/actions.py``)."""
    from .checks.actions import to_act_on

    for a in to_act_on(findings, p):
        line(console, prefix + a.line(), a.severity)


def build_summary(result, paths) -> None:
    """A sheet's build: its figures, the findings to act on, the files, which slicer takes which."""

    console = terminal()
    d = result.report["derived"]
    t = table(f"{result.name}: {result.report['verdict']}", ("quantity", "value"), right=("value",), console=console)
    t.add_row("facets / relief holes", f"{d['facets']} / {d['relief_holes']}")
    t.add_row("sheet, mm", " x ".join(f"{v:.2f}" for v in d["sheet_size_mm"]))
    t.add_row("folded height per module, mm", f"{d['folded_height_per_module_mm']:.3f}")
    t.add_row(f"boom folded (000) / deployed (111), {result.params.modules} modules, mm",
              f"{d['folded_length_mm']:.2f} / " + ("-" if d["deployed_length_mm"] is None
                                                   else f"{d['deployed_length_mm']:.2f}"))
    for k in ("tpu", "nylon"):
        t.add_row(f"{k}: volume mm^3 / mass g / triangles",
                  f"{d['volume_mm3'][k]:.1f} / {d['mass_g'][k]:.2f} / {d['triangles'][k]}")
    console.print(t)
    actions(console, result.findings, result.params)
    wrote(console, paths)
    if result.ok:
        which_slicer(console, result)


def segment_label(name: str) -> str:
    """A segment's short name in a table, ``s1of4`` (the whole name is in its files)."""
    return name.rsplit("-", 1)[-1]


def boom_summary(boom, paths) -> None:
    """A segmented boom's build: a row per segment, the boom's figures and findings, the files."""
    from .checks.actions import to_act_on

    console = terminal()
    d = boom.report["derived"]
    t = table(f"{boom.name}: {boom.report['verdict']}, {d['segments']} segments",
              ("segment", "modules", "sheet, mm", "on the bed", "TPU g", "nylon g", "laps mm^2", "verdict"),
              right=("TPU g", "nylon g"), console=console)
    for s in boom.report["segments"]:
        w = s["weld_area_mm2"]
        t.add_row(segment_label(s["name"]), f"{s['modules'][0] + 1}-{s['modules'][1] + 1}",
                  " x ".join(f"{v:.1f}" for v in s["sheet_size_mm"][:2]),
                  "turned 90" if s["bed_orientation"].startswith("turned") else "as laid",
                  f"{s['mass_g']['tpu']:.2f}", f"{s['mass_g']['nylon']:.2f}",
                  " / ".join(f"{w[k]:.0f}" for k in ("female", "male") if w[k]), s["verdict"])
    console.print(t)
    line(console, f"boom: {d['modules']} modules, {d['sheet_size_mm'][1]:.1f} mm of sheet, folded (000) "
         f"{d['folded_length_mm']:.1f} mm, deployed (111) "
         + ("-" if d["deployed_length_mm"] is None else f"{d['deployed_length_mm']:.1f} mm")
         + f", {d['mass_g']['total']:.1f} g (TPU {d['mass_g']['tpu']:.1f}, nylon {d['mass_g']['nylon']:.1f})")
    seen: dict[tuple, list[int]] = {}  # a line every segment shares is said once
    for s, b in zip(boom.specs, boom.segments):
        for a in to_act_on(b.findings, b.params):
            seen.setdefault((a.severity, a.line()), []).append(s.index)
    for (sev, text), idx in seen.items():
        which = "every segment" if len(idx) == len(boom.segments) else "segment " + ", ".join(map(str, idx))
        line(console, f"{which}: {text}", sev)
    actions(console, boom.report["findings"], boom.params, prefix="boom: ")
    wrote(console, paths)
    if boom.ok:
        line(console, f"{boom.name}-assembly.svg: which edge joins which; weld each joint's lap, then each "
             "segment's seam")
        which_slicer(console, boom)


_SLICER_OF = {
    "prusa": "PrusaSlicer / OrcaSlicer: one object, TPU and nylon parts on extruders {tpu} and {nylon}",
    "cura": "Cura: one group, TPU on extruder {tpu}, nylon on {nylon}; set Initial Layer Height to 0.1 or 0.2 mm "
            "so the nylon starts where the file puts it (the S5's default 0.27 mm lifts it)",
    "bambu": "Bambu Studio: one object, TPU and nylon parts on filaments {tpu} and {nylon}",
}


def which_slicer(console, result) -> None:
    """The closing lines: which 3MF goes to which slicer."""
    p = result.params
    for fname, flavor in result.report["outputs"]["3mf"].items():
        text = _SLICER_OF[flavor].format(tpu=p.tpu.extruder, nylon=p.nylon.extruder)
        line(console, f"{fname} -> {text}")


def plan_summary(doc: dict, written=()) -> None:
    """A plan: the module count and how it was chosen, its states, the tip and the figures,
    self-contact, and the pops as a table (step, module, rhombus, out/in) in the order to make them."""
    console = Console(highlight=False)
    m = doc["modules"]
    picked = doc["modules_compared"]
    how = (f" (the best fit of {picked[0]['modules']} to {picked[-1]['modules']} modules compared; give --modules "
           f"to set it)" if len(picked) > 1 else "")
    proof = "optimal (proven)" if doc["optimal"] else "converged" if doc["converged"] else "NOT converged"
    line(console, f"{doc['target']}: {m} module{'s' if m > 1 else ''}{how}, {doc['method']}"
                  f"{'' if doc['beam'] is None else ' (beam ' + str(doc['beam']) + ')'}, {proof}, "
                  f"search {doc['search_seconds']:.3f} s, {doc['seconds']:.3f} s in all")
    line(console, "states: " + ",".join(doc["states"]))
    line(console, f"tip {doc['tip_mm']:.3f} mm from the target's end (the target is {doc['target_length_mm']:.1f} mm "
                  f"long); objective J = {doc['objective']:.4g} mm^2 (RMS {doc['objective_rms_mm']:.3f} mm); "
                  f"distance RMS {doc['rms_mm']:.3f}, max {doc['max_mm']:.3f}, Hausdorff {doc['hausdorff_mm']:.3f}, "
                  f"Frechet {doc['frechet_mm']:.3f} mm")
    gap = doc["min_clearance_mm"]
    line(console, f"self-contact: {'YES' if doc['self_contact'] else 'none'}"
                  + ("" if gap is None else f" (closest non-neighbouring modules {gap:.2f} mm apart)"))
    if doc["pops"]:
        t = table(f"{len(doc['pops'])} pops from the start, in this order"
                  + ("" if doc["flips_clear"] else " (one step TOUCHES)"), ("step", "module", "rhombus", "out/in"),
                  right=("step", "module"))
        for row in doc["pops"]:
            t.add_row(str(row["step"]), str(row["module"]), row["rhombus"], row["way"])
        console.print(t)
    else:
        line(console, "no pops: the start is the plan")
    for w in doc["warnings"]:
        line(console, f"warning: {w}", "warn")
    wrote(console, written)


def sweep_summary(result) -> None:
    """``yoshifab sweep``: the files, and how the cases came out."""
    console = Console(highlight=False)
    wrote(console, result.written)
    line(console, f"{result.count} cases: " + ", ".join(f"{v} {k}" for k, v in sorted(result.counts.items())))


def check_table(report: dict) -> None:
    """``yoshifab check``: one print's layers, then its findings to act on (grouped,
    with the worst place and the fix) and the checks that passed, in one line each."""
    from .checks.actions import to_act_on

    console = Console(highlight=False)
    line(console, f"{report['file']}: {len(report['bodies'])} bodies, materials: "
         f"{', '.join(report['materials']) or 'none'}; verdict: {report['verdict']}")
    layers = table("layers (areas in mm^2)", ("z, mm", "area", "unsupported", "overlap", "touching pairs",
                                              "openings (sides)"),
                   right=("area", "unsupported", "overlap", "touching pairs"),
                   whole={"z, mm": max((len(f"{lay['z0']:.3f}-{lay['z1']:.3f}") for lay in report["layers"]),
                                       default=5)})
    for lay in report["layers"]:
        kind = lay.get("openings", "holes")
        layers.add_row(f"{lay['z0']:.3f}-{lay['z1']:.3f}", f"{lay['area_mm2']:.1f}", f"{lay['unsupported_mm2']:.1f}",
                       f"{lay['overlap_mm2']:.3f}", str(lay["touching_pairs"]),
                       f"{lay['holes']} {kind} ({lay['hole_segments']})" if lay["holes"] else "0")
    console.print(layers)
    for note in report.get("notes", []):
        line(console, f"note: {note}")
    shown = {f["check"] for f in report["findings"] if f["severity"] != "pass"}
    for a in to_act_on([f for f in report["findings"] if f["severity"] in ("warn", "fail")]):
        line(console, a.line(), a.severity)
    infos: dict[str, list] = {}
    for f in report["findings"]:
        if f["severity"] == "info":
            infos.setdefault(f["check"], []).append(f)
    for chk, fs in infos.items():
        more = f" (and {len(fs) - 1} more)" if len(fs) > 1 else ""
        line(console, f"{chk} {fs[0]['where']}: {fs[0]['message']}{more}", "info")
    bed = [f for f in report["findings"] if f["check"] == "printability.bed" and f["severity"] == "pass"]
    if bed:
        line(console, f"bed: {bed[0]['message']}")
    passed = sorted({f["check"] for f in report["findings"] if f["severity"] == "pass"} - shown)
    if passed:
        line(console, f"passed: {', '.join(passed)}")


def slice_table(folder: Path, blocks: dict, segments: list) -> None:
    """``yoshifab slice``: time, layers, tool changes and filament per slicer (and segment)."""
    console = Console(highlight=False)
    table = Table(title=f"print estimates: {folder.name}", **plain())
    for col in ("slicer", *(("segment",) if segments else ()), "time", "layers", "tool changes",
                "TPU mm / cm^3 / g", "nylon mm / cm^3 / g"):
        table.add_column(col)
    fmt = (lambda x: f"{x['filament_mm']:.0f} / {x['volume_mm3'] / 1000:.2f} / {x['mass_g']:.2f}")
    for key, b in blocks.items():
        if "materials" not in b:
            line(console, f"{key}: {b.get('skipped') or b.get('error')}")
            continue
        rows = [(s["name"].rsplit("-", 1)[-1], s["print"][key]) for s in segments] + [("all", b)] if segments else [(None, b)]
        for seg, r in rows:
            m = r["materials"]
            table.add_row(r["slicer"], *((seg,) if seg else ()), r["time"], str(r["layers"]), str(r["tool_changes"]),
                          fmt(m["tpu"]), fmt(m["nylon"]))
    console.print(table)
    line(console, f"print blocks added to {folder / 'report.json'}")


def kinematics_table(doc: dict) -> None:
    """``yoshifab kinematics``: the folded state, the pop-out solutions, Table 1."""
    console = Console(highlight=False)
    L = doc["length_mm"]
    fold = doc["folded"]
    line(console, f"beta = {doc['beta_deg']:.4f} deg, n = {doc['n']}, L = {L:g} mm")
    line(console, f"folded (0 pop-out): theta = {fold['theta_deg']:.4f} deg, "
                  f"h = {fold['height_over_L']:.4f} L = {fold['height_mm']:.3f} mm")
    if doc["states"] is None:
        line(console, doc["note"])
        return
    for key, label in (("one_popout", "1 pop-out"), ("two_popout", "2 pop-out")):
        sol = doc[key]
        angles = ", ".join(f"{k[:-4]} = {math.degrees(v):.4f} deg" for k, v in sol.items() if k.endswith("_rad"))
        line(console, f"{label}: {angles}, d = {sol['d_over_L']:.4f} L ({sol['iterations']} bisection steps)")
    table = Table(title="Table 1", show_header=True, **plain())
    for col in ("state", "psi, rad", "gamma, rad", "gamma, deg", "d / L", "d, mm"):
        table.add_column(col, justify="right")
    for s, r in doc["states"].items():
        table.add_row(s, f"{r['psi_rad']:.6f}", f"{r['gamma_rad']:.6f}", f"{math.degrees(r['gamma_rad']):.3f}",
                      f"{r['d_over_L']:.6f}", f"{r['d_over_L'] * L:.3f}")
    console.print(table)


def bench_table(res: dict, out: str) -> None:
    """``yoshifab bench``: each budget, its target, what was measured, met or not
    (a quick run's figures are not the budgets' and are said so), and each row's note."""
    console = Console(highlight=False)
    quick = res.get("quick", False)
    t = table(f"budgets (start-up {res['startup_s']:.3f} s)" + (", QUICK RUN" if quick else ""),
              ("budget", "target", "measured", "met"), right=("target", "measured"))
    fmt = (lambda v: "-" if v is None else f"{v:.3g}")
    notes = []
    for r in res["budgets"]:
        met = "-" if r["met"] is None else ("yes" if r["met"] else ("not met (quick)" if quick else "[red]MISSED[/]"))
        t.add_row(r["budget"], fmt(r["target"]), fmt(r["measured"]), met)
        if r.get("note"):  # (a whole command's: its multiple of the floor in its rounds, its CPU time)
            notes.append(f"{r['budget']}: {r['note']}")
    console.print(t)
    if quick:
        line(console, "quick run: fewer cases, one repeat, small sweeps; its figures are not comparable with the "
             "budgets (run yoshifab bench without --quick for those)")
    for n in notes:
        line(console, n)
    line(console, f"charts and bench.json / bench.csv in {out}")


def mechanics_summary(doc: dict, paths) -> None:
    """``yoshifab mechanics``: the test's figures (and a measured curve's beside them), the files."""
    console = Console()
    fl = doc.get("first_limit")
    lines = [f"{doc['test']}: fitted {doc['fitted']['figure']} = {doc['fitted']['value_MPa']:g} MPa "
             f"(fitted on {doc['fitted']['fitted_on']})" if "figure" in doc.get("fitted", {}) else doc["test"]]
    if doc.get("initial_stiffness_N_per_mm") is not None:
        lines.append(f"initial stiffness {doc['initial_stiffness_N_per_mm']:.2f} N/mm")
    if doc.get("load_point_stiffness_N_per_mm") is not None:
        lines.append(f"load-point stiffness {doc['load_point_stiffness_N_per_mm']:.2f} N/mm")
    if "first_limit" in doc:
        lines.append("first limit: none in the stroke" if fl is None else
                     f"first limit {fl['load_N']:.1f} N at {fl['displacement_mm']:.2f} mm")
    if doc.get("snap_throughs"):
        lines.append("snap-throughs at " + ", ".join(f"{s['load_N']:.1f} N / {s['displacement_mm']:.2f} mm"
                                                     for s in doc["snap_throughs"]))
    if doc.get("stopped"):
        lines.append(f"the path stops: {doc['stopped']}")
    for text in lines:
        line(console, text)
    if "states" in doc:
        columns = {"axial_N_per_mm": "axial N/mm", "bending_x_N_per_mm": "bend x N/mm",
                   "bending_y_N_per_mm": "bend y N/mm", "torsion_Nmm_per_rad": "torsion N mm/rad", "mass_g": "g"}
        t = table("linear stiffness by state (mechanics.json has the per-gram figures)",
                  ("state", *columns.values()), right=("state", *columns.values()))
        for s, row in doc["states"].items():
            t.add_row(s, *(f"{row[k]:.4g}" if row.get(k) is not None else "-" for k in columns))
        console.print(t)
    if "compare" in doc:
        rel = doc["compare"]["relative"]
        line(console, "against " + doc["compare"]["measured_file"] + ": " + ", ".join(
            f"{k} {v:+.0%}" for k, v in rel.items() if v is not None))
    wrote(console, paths)



class delayed_progress:
    """A progress bar on stderr for a long command, shown once the work has taken ``delay_s``,
    on a terminal only (never with --json or in a pipe). Use as a context manager; it is the
    ``progress(fraction, what="")`` callable the library takes."""

    def __init__(self, label: str, enabled: bool = True, delay_s: float = 1.0):
        import time

        self.label, self.delay_s, self._clock = label, delay_s, time.perf_counter
        self.err = Console(stderr=True)
        self.enabled = enabled and self.err.is_terminal
        self.t0, self.bar, self.task = self._clock(), None, None

    def __call__(self, fraction: float, what: str = "") -> None:
        if not self.enabled or (self.bar is None and self._clock() - self.t0 < self.delay_s):
            return
        if self.bar is None:
            from rich.progress import Progress

            self.bar = Progress(console=self.err, transient=True)
            self.bar.start()
            self.task = self.bar.add_task(self.label, total=1.0)
        self.bar.update(self.task, completed=fraction, description=f"{self.label}: {what}" if what else self.label)

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        if self.bar is not None:
            self.bar.stop()
