"""The command line: thin typer commands over the Python API.

Each command parses its options, calls one library function and prints (the terminal's lines and tables are in
``console.py``); a ``ParamError`` from the library is exit 2 and one line with the fix (:func:`_command`). Modules
are imported inside the commands, and typer sees only the command run (:func:`_app`): each loads what it uses.
"""

# (No postponed annotations: typer would compile each option's annotation text on every run, 3.6 ms of a build.)
import contextlib
import copy
import functools
import gc
import json
import os
import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

# a failed write is a WriteError: exit 1, saying that nothing was changed
from .export.write import out_folder, write_atomic, write_folder as _write, writing as _writing
from .params import parse_overrides
from .version import __version__

app = typer.Typer(add_completion=False, no_args_is_help=True, rich_markup_mode=None,
                  help="Golden Ratio Yoshimura booms as validated two-material print files.")

# Options several commands share, each said once.
Beta = Annotated[Optional[str], typer.Option(help="sector angle beta, degrees, or 'golden' (atan 1/phi)")]
Rhombi = Annotated[Optional[str], typer.Option("--n", help="rhombi around the circumference")]
Length = Annotated[Optional[str], typer.Option(help="valley crease length L, mm")]
Modules = Annotated[Optional[str], typer.Option(help="modules along the boom")]
Profile = Annotated[str, typer.Option(help="design profile: a name in profiles/ or a .toml path")]
Sets = Annotated[list[str], typer.Option("--set", help="override any parameter, KEY=VALUE (repeatable)")]
Json = Annotated[bool, typer.Option("--json", help="print the document as JSON")]

def _show_version(value: bool) -> None:
    if value:
        typer.echo(f"yoshifab {__version__}")
        raise typer.Exit()


@app.callback()
def _root(debug: Annotated[bool, typer.Option("--debug", help="show a Python traceback on an internal error")] = False,
          version: Annotated[bool, typer.Option("--version", callback=_show_version, is_eager=True,
                                                help="print the version and exit")] = False) -> None:
    """Golden Ratio Yoshimura booms as validated two-material print files."""


def main() -> None:
    """``yoshifab``: no traceback unless ``--debug``: bad input is exit 2, an internal error exit 1, each one line.

    Before numpy loads: one BLAS thread unless the user chose (the matrices are small; OpenBLAS's pool costs 50 ms
    to start and spins beside the 3MF's thread); young objects collected every 100 000 allocations, not 700 (a
    build's imports: 60 collections, 10 ms, ~350 objects freed). A build or a sweep ends without the interpreter's
    teardown (30-60 ms; files written and closed, pools and charts' process joined), unless profiled or traced."""
    if not {"OPENBLAS_NUM_THREADS", "GOTO_NUM_THREADS", "OMP_NUM_THREADS"} & set(os.environ):
        os.environ["OPENBLAS_NUM_THREADS"] = "1"
    gc.set_threshold(100_000, 10, 10)
    command = _app(sys.argv)
    try:  # (a command's ParamError is exit 2 already: _command)
        rc = command(standalone_mode=False)  # a command's typer.Exit comes back as its code
    except (typer.Exit, typer.Abort) as exc:  # (a SystemExit is no Exception: it passes)
        sys.exit(getattr(exc, "exit_code", 1))
    except Exception as exc:  # noqa: BLE001 - the one place that keeps tracebacks from users
        if isinstance(exc, _click_exception()):  # a usage error: "No such option", exit 2
            exc.show()
            sys.exit(exc.exit_code)
        if "--debug" in sys.argv:
            raise
        typer.echo(f"error: internal error ({type(exc).__name__}: {exc}); run with --debug for the traceback, "
                   "and please report it", err=True)
        sys.exit(1)
    rc = rc if isinstance(rc, int) else 0
    watched = sys.getprofile() or sys.gettrace() or "coverage" in sys.modules  # (they write their data at exit)
    if command is not app and command.registered_commands[0].name in ("build", "sweep") and not watched:
        with contextlib.suppress(OSError):  # a closed pipe: the usual exit says so
            sys.stdout.flush(), sys.stderr.flush()
            os._exit(rc)
    sys.exit(rc)


def _app(argv: list[str]) -> typer.Typer:
    """Only the command argv runs (typer makes click objects of all it holds: 25 ms); all for --help, a typo, none."""
    one = [c for c in app.registered_commands if c.name == next((a for a in argv[1:] if a[:1] != "-"), None)]
    sub = copy.copy(app)
    sub.registered_commands = one
    return sub if len(one) == 1 else app


def _click_exception() -> type:
    """typer's ClickException: click's own before typer 0.26, since then typer's copy of click (click may be absent)."""
    return next(c for c in typer.BadParameter.__mro__ if c.__name__ == "ClickException")


def _command(fn):
    """A command: a ``ParamError`` is exit 2 in one line (parameter, bound, fix), another ``YoshifabError`` exit 1."""
    from .errors import ParamError, YoshifabError

    @functools.wraps(fn)
    def run(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except YoshifabError as exc:
            typer.echo(f"error: {exc}", err=True)
            raise typer.Exit(2 if isinstance(exc, ParamError) else 1)

    return app.command(fn.__name__.removesuffix("_cmd"))(run)


@_command
def build(
    beta: Beta = None, n: Rhombi = None, modules: Modules = None, length: Length = None,
    segments: Annotated[Optional[str], typer.Option(help="print the boom in this many segments (default: the "
                                                    "fewest that fit the bed; 1 keeps one sheet)")] = None,
    profile: Profile = "table2", set_: Sets = [],
    out: Annotated[Path, typer.Option(help="output folder")] = Path("out"),
    name: Annotated[Optional[str], typer.Option(help="output name (default: from the parameters)")] = None,
    allow_non_metastable: Annotated[bool, typer.Option("--allow-non-metastable",
                                                       help="build a beta below the Golden Ratio bound")] = False,
    preview: Annotated[bool, typer.Option("--preview", help="also write NAME-preview.png (plan and 3-D view)")] = False,
    mechanics: Annotated[bool, typer.Option("--mechanics", help="add the linear stiffness of every state to "
                                            "report.json (yoshifab mechanics)")] = False,
    labels: Annotated[bool, typer.Option("--labels/--no-labels", help="deboss each rhombus's name (3B') into its "
                                         "cover (off: the print as before labels)")] = True,
    paper: Annotated[str, typer.Option(help="a boom's assembly sheet is also tiled onto A4 or Letter pages")] = "A4",
    slice_: Annotated[bool, typer.Option("--slice", help="then slice it with the slicers found (see yoshifab slice)")]
    = False,
    keep_gcode: Annotated[bool, typer.Option("--keep-gcode", help="with --slice: keep each slicer's G-code beside "
                                             "the files")] = False,
    flavor: Annotated[Optional[str], typer.Option("--3mf-flavor", help="write only this 3MF: prusa (also Orca), "
                                                  "cura or bambu (default: NAME.3mf for PrusaSlicer and "
                                                  "NAME-cura.3mf for Cura)")] = None,
) -> None:
    """Build the sheet into OUT/NAME/ (3MFs, STLs, pattern, guide, report.json); a boom longer than the bed
    in segments. Exit 2: bad input (nothing written); 1: a check failed (only report.json, saying why)."""
    from . import console
    from .boom import build_from_profile, write_boom

    over = parse_overrides(set_, beta_deg=beta, n=n, modules=modules, length_mm=length, segments=segments,
                           allow_non_metastable=allow_non_metastable or None, labels=None if labels else False)
    result = build_from_profile(profile, over, name=name, flavor=flavor, paper=paper, mechanics=mechanics)
    with _writing(Path(out) / result.name):
        paths = write_boom(result, out_folder(out), preview=preview)
    (console.boom_summary if result.segmented else console.build_summary)(
        result if result.segmented else result.segments[0], paths)
    if not result.ok:
        raise typer.Exit(1)
    if slice_:
        slice_cmd(Path(out) / result.name, keep_gcode)


@_command
def slice_cmd(
    folder: Annotated[Path, typer.Argument(help="a build's folder, OUT/NAME (holds report.json)")],
    keep_gcode: Annotated[bool, typer.Option("--keep-gcode", help="keep each slicer's G-code beside the files")]
    = False,
) -> None:
    """Slice a build with the slicers found, on the Ultimaker S5: time, filament, mass, into report.json."""
    from . import console
    from .printfiles.slicers import slice_folder

    blocks = slice_folder(folder, keep_gcode)  # a folder without a build's report is a ParamError
    console.slice_table(folder, blocks, json.loads((folder / "report.json").read_text()).get("segments", []))


@_command
def kinematics(
    beta: Beta = None, n: Rhombi = None, length: Length = None, as_json: Json = False,
    workspace: Annotated[Optional[str], typer.Option(help="also write the 1-3 module workspace picture (PNG)")] = None,
) -> None:
    """The kinematic model of a design: folded state, pop-out solutions, Table 1."""
    from . import console
    from .kinematics.summary import kinematic_design, kinematics_document

    p = kinematic_design(beta, n, length)
    doc = kinematics_document(p.beta_deg, p.n, p.length_mm)
    if workspace:
        from .kinematics.space import workspace_png
        write_atomic(Path(workspace), workspace_png(p.beta_deg, doc=doc))
    typer.echo(json.dumps(doc, indent=1)) if as_json else console.kinematics_table(doc)


@_command
def shape(
    states: Annotated[str, typer.Option(help="one state per module, first at the base, e.g. 111,100,011")],
    beta: Beta = None, length: Length = None, profile: Profile = "table2",
    out: Annotated[Optional[Path], typer.Option(help="write the files here (default out/shape-STATES)")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print the JSON to stdout, write nothing")] = False,
) -> None:
    """The folded boom for a state sequence: nodes.json, shape.png, shape.stl, shape.glb, guide.html."""
    from . import console
    from .export.guide_plan import shape_outputs
    from .kinematics.shape import shape_document, shape_states
    from .kinematics.summary import kinematic_design

    p = kinematic_design(beta, None, length, profile)
    seq = shape_states(p.beta_deg, states)
    if as_json:
        typer.echo(json.dumps(shape_document(p.beta_deg, seq, p.length_mm)))
        return
    folder = out_folder(out or Path("out") / f"shape-{'-'.join(seq)}")
    console.wrote(None, _write(folder, shape_outputs(p.beta_deg, seq, p.length_mm)))


@_command
def plan(
    target: Annotated[Optional[Path], typer.Option(help="target curve: .csv (x,y,z mm), .json points or .svg path")]
    = None,
    arc: Annotated[Optional[str], typer.Option(help="built-in arc R:ANGLE (radius mm, turn deg), e.g. 150:180")] = None,
    letter: Annotated[Optional[str], typer.Option(help="built-in letter V, C, U or T, optionally :HEIGHT mm")] = None,
    modules: Annotated[Optional[int], typer.Option(
        help="modules (default: the count the search fits best, from the fewest as long as the target up)")] = None,
    length: Length = None, beta: Beta = None, profile: Profile = "table2",
    align: Annotated[str, typer.Option(help="fixed (as given), spin (turn about the axis) or free (move and turn)")]
    = "fixed",
    beam: Annotated[Optional[int], typer.Option(
        help="beam width (default 96, --quality 256; checked by one 8x as wide)")] = None,
    quality: Annotated[bool, typer.Option("--quality", help="a wider beam: slower, closer")] = False,
    start: Annotated[Optional[str], typer.Option("--from", help="states the pops start from (default all 000)")] = None,
    out: Annotated[Optional[Path], typer.Option(help="write plan.json, plan.png, the shape files and guide.html "
                                                "here")] = None,
    as_json: Json = False,
) -> None:
    """The states of every module for a wanted curve, and the pops that get there."""
    from . import console
    from .export.guide_plan import plan_guide_html
    from .kinematics.plan import make_plan

    out = out_folder(out) if out is not None else None
    with console.delayed_progress("plan", enabled=not as_json) as progress:
        result = make_plan(target, arc, letter, modules, length, beta, align, beam, quality, start, progress, profile)
    doc = result.document()
    written = [] if out is None else _write(out, {**result.files(), "guide.html": plan_guide_html(doc, result.target)})
    if as_json:
        typer.echo(json.dumps(doc))
    else:
        console.plan_summary(doc, written)
    if result.self_contact:  # exit 1: a plan was made, and none is usable
        typer.echo("error: no plan: every plan found passes the boom through itself; fix: a target that does not "
                   "cross or come back within the tube's width of itself", err=True)
        raise typer.Exit(1)


@_command
def check(
    paths: Annotated[list[Path], typer.Argument(help=".3mf files (each checked alone) and/or the .stl files of one "
                                                "print (checked together)")],
    up: Annotated[str, typer.Option(help="the files' thickness axis: x, y or z (the authors' 3MF has y)")] = "z",
    profile: Annotated[str, typer.Option(help="profile whose printer the files are checked against")] = "table2",
    set_: Annotated[list[str], typer.Option("--set", help="override the printer, e.g. printer.nozzle_mm=0.6")] = [],
    as_json: Annotated[bool, typer.Option("--json", help="print JSON: one object, or a list for several prints")]
    = False,
) -> None:
    """Validate print files: bodies, layers, thin features, overlaps, bed fit; a table per print. Exit 1 on failure."""
    from . import console
    from .params import load_profile, make_params
    from .printfiles.check import check_paths

    reports = check_paths(paths, up, make_params(load_profile(profile), parse_overrides(set_)).printer)
    if as_json:
        typer.echo(json.dumps(reports[0] if len(reports) == 1 else reports, indent=1))
    else:
        for report in reports:
            console.check_table(report)
    if any(r["verdict"] == "fail" for r in reports):
        raise typer.Exit(1)


@_command
def sweep(
    vary: Annotated[list[str], typer.Option(help="an axis: KEY=START:STOP:STEP or KEY=V1,V2,... (repeatable)")] = [],
    zip_axes: Annotated[bool, typer.Option("--zip", help="pair the axes in order instead of their product")] = False,
    cases: Annotated[Optional[Path], typer.Option(help="a CSV (header of keys) or TOML ([[case]]) of cases")] = None,
    profile: Annotated[str, typer.Option(help="base design profile")] = "table2",
    set_: Annotated[list[str], typer.Option("--set", help="a fixed override for every case, KEY=VALUE")] = [],
    metrics_only: Annotated[bool, typer.Option("--metrics-only", help="no solids: regions, analytic volumes, "
                                               "kinematics, checks")] = False,
    write_files_: Annotated[bool, typer.Option("--write", help="write each case's files (full builds)")] = False,
    jobs: Annotated[Optional[str], typer.Option(help="worker processes (default: all cores)")] = None,
    executor: Annotated[str, typer.Option(help="process, dask (a LocalCluster) or serial")] = "process",
    scheduler: Annotated[Optional[str], typer.Option(help="a Dask scheduler, tcp://HOST:8786")] = None,
    resume: Annotated[bool, typer.Option("--resume", help="keep the rows of an earlier run and do the rest")] = False,
    mechanics: Annotated[bool, typer.Option("--mechanics", help="with --metrics-only: the linear stiffness of 111, "
                                            "axial and bending, and per gram")] = False,
    out: Annotated[Path, typer.Option(help="output folder")] = Path("out"),
    name: Annotated[str, typer.Option(help="sweep name: OUT/sweep-NAME/")] = "default",
    no_charts: Annotated[bool, typer.Option("--no-charts", help="write the table only (scripts)")] = False,
) -> None:
    """Run a design-parameter sweep: rows.jsonl, results.csv / .parquet and charts in OUT/sweep-NAME/."""
    from . import console
    from .sweeps import run_sweep

    with _writing(out / f"sweep-{name}"):
        result = run_sweep(vary, cases, profile, parse_overrides(set_), zip_axes=zip_axes, metrics_only=metrics_only,
                           write=write_files_, jobs=jobs, executor=executor, scheduler=scheduler, resume=resume,
                           out=out_folder(out), name=name, draw=not no_charts, mechanics=mechanics)
    console.sweep_summary(result)


@_command
def mechanics(
    test: Annotated[str, typer.Option(help="compression (between plates), bending (3-point) or stiffness (linear)")],
    modules: Annotated[Optional[str], typer.Option(help="modules (compression, stiffness; default 3)")] = None,
    states: Annotated[Optional[str], typer.Option(help="one state per module, e.g. 111,111,111")] = None,
    stroke: Annotated[float, typer.Option(help="compression: the plates' travel, mm")] = 6.0,
    center: Annotated[str, typer.Option(help="bending: the centre module's state (the others 111)")] = "111",
    load: Annotated[str, typer.Option(help="bending: load on a valley crease or a vertex")] = "valley",
    span: Annotated[Optional[float], typer.Option(help="bending: support span, mm (recorded)")] = None,
    compare: Annotated[Optional[Path], typer.Option(help="a measured curve to overlay: the authors' CSV or "
                                                    "displacement_mm,load_N")] = None,
    profile: Annotated[str, typer.Option(help="design profile (table2-tpu: facets printed in TPU)")] = "table2",
    set_: Sets = [],
    model: Annotated[str, typer.Option(help="bars (fast) or membrane (both compression peaks; slow)")] = "bars",
    out: Annotated[Optional[Path], typer.Option(help="write here (default out/mechanics-TEST)")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print mechanics.json's document")] = False,
) -> None:
    """The paper's load tests predicted from the printed layers (a bar-and-hinge model)."""
    from . import console
    from .mechanics.run import run_test
    from .params import load_profile, make_params

    folder = out_folder(out or Path("out") / f"mechanics-{test}")
    with console.delayed_progress(f"mechanics: {test}", enabled=not as_json, delay_s=0.0) as progress:
        doc, files = run_test(make_params(load_profile(profile), parse_overrides(set_, modules=modules)), test,
                              states=states, center=center, load=load, span_mm=span, stroke_mm=stroke,
                              compare_csv=compare, progress=progress, model=model)
    written = _write(folder, files)
    if as_json:
        typer.echo(files["mechanics.json"].decode(), nl=False)
    else:
        console.mechanics_summary(doc, written)


@_command
def bench(
    quick: Annotated[bool, typer.Option("--quick", help="a small run (under a minute) that makes every chart")] = False,
    out: Annotated[str, typer.Option(help="output folder for the charts and the table")] = "out/bench",
) -> None:
    """Speed against accuracy: charts and a table, and the budgets beside the measurements."""
    from . import console
    from .bench.suite import run_bench

    console.bench_table(run_bench(out_folder(Path(out)), quick), out)


if __name__ == "__main__":  # python -m yoshifab.cli
    main()
