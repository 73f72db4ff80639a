"""A build's fixed cost, held by what it is made of: the imports a build does without, the
plain summary printer against rich's own bytes, the one-command app against the whole one,
and the labels cut into the shared module mesh against the closed form of what they take."""

import html
import io
import os
import random
import subprocess
import sys
import threading

import numpy as np
import pytest
import shapely
from hypothesis import given, strategies as st
from typer.testing import CliRunner

from yoshifab import console
from yoshifab.bench import processes
from yoshifab.cli import _app, app
from yoshifab.export import markup
from yoshifab.bodies import cross_rows, row_norms
from yoshifab.export.threemf import Background
from yoshifab.params import default_params
from yoshifab.pipeline import build


def test_a_build_to_a_pipe_imports_none_of_what_it_does_not_use(tmp_path):
    """rich (the summary goes to a pipe), numpy.ma (np.unique's first plain call), importlib.resources,
    concurrent.futures, html (export.markup escapes), tempfile (export.write makes its folder), csv and the
    sweep machinery are not imported by a one-sheet build."""
    env = {k: v for k, v in os.environ.items() if k not in ("FORCE_COLOR", "TTY_COMPATIBLE", "TTY_INTERACTIVE")}
    # (a build ends with os._exit, skipping the teardown: here it is sys.exit, to list the modules after it)
    code = ("import os, sys, runpy; os._exit = sys.exit; sys.argv = ['yoshifab', 'build', '--modules', '2', "
            f"'--segments', '1', '--out', {str(tmp_path)!r}]\ntry:\n    runpy.run_module('yoshifab.cli', "
            "run_name='__main__')\nexcept SystemExit:\n    pass\nprint(' '.join(sorted(sys.modules)), file=sys.stderr)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    loaded = set(done.stderr.split())
    assert "yoshifab.pipeline" in loaded  # it did build
    # What the libraries import themselves is not ours to spare: at the lowest versions CI runs, typer
    # 0.16 imports rich when it is installed and numpy 1.26 imports numpy.ma on `import numpy`.
    floor = subprocess.run([sys.executable, "-c", "import sys, numpy, shapely, manifold3d, typer; "
                            "print(' '.join(sys.modules))"], capture_output=True, text=True, env=env, check=True)
    theirs = set(floor.stdout.split())
    for name in {"rich", "numpy.ma", "importlib.resources", "concurrent.futures", "yoshifab.sweeps",
                 "matplotlib", "html", "tempfile", "csv"} - theirs:
        assert name not in loaded, name
    assert "wrote " in done.stdout



@given(st.text(alphabet=st.sampled_from("&<>\"'a\u2032 ;#x"), max_size=40) | st.text(max_size=40), st.booleans())
def test_markup_escapes_as_html_does(text, quote):
    assert markup.escape(text, quote) == html.escape(text, quote)


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_the_row_cross_products_and_norms_are_numpys_to_the_bit(dtype):
    """bodies.cross_rows and row_norms (the STL's normals, the volume, the degenerate-triangle check) give
    np.cross's and np.linalg.norm's very floats, on random rows over 16 decades and on a solid's edges."""
    rng = np.random.default_rng(7)
    a = (rng.standard_normal((5000, 3)) * 10.0 ** rng.uniform(-8, 8, (5000, 1))).astype(dtype)
    b = (rng.standard_normal((5000, 3)) * 10.0 ** rng.uniform(-8, 8, (5000, 1))).astype(dtype)
    s = build(default_params(modules=2), patterns=False).solids["tpu"]
    tri = s.vertices[s.triangles].astype(dtype)
    for x, y in ((a, b), (a[:0], b[:0]), (tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])):
        c = cross_rows(x, y)
        assert c.dtype == np.cross(x, y).dtype and np.array_equal(c, np.cross(x, y))
        assert np.array_equal(row_norms(c), np.linalg.norm(c, axis=1, keepdims=True))


def test_a_background_call_gives_its_value_or_its_exception_however_often_asked():
    """threemf.Background (a bare thread, not waited for at its start): result() waits, then gives the
    value or raises the call's exception, and a second call gives the same at once."""
    gate = threading.Event()
    slow = Background(lambda: gate.wait(5) and 42)     # 42 only once the gate is open
    threading.Timer(0.05, gate.set).start()            # opened after result() is asked for
    assert slow.result() == 42 and slow.result() == 42
    failing = Background(lambda: 1 / 0)
    for _ in range(2):
        with pytest.raises(ZeroDivisionError):
            failing.result()


def test_a_build_that_skips_the_teardown_says_and_writes_all_it_would(tmp_path):
    """The process ends with os._exit after a build: what it printed to the pipe is what the same
    build prints in process (nothing lost unflushed), its exit status reaches the shell and its files
    are the in-process build's. And the process is given one BLAS thread unless the user chose."""
    args = ["build", "--modules", "2", "--segments", "1", "--name", "q"]
    done = subprocess.run([sys.executable, "-m", "yoshifab.cli", *args, "--out", str(tmp_path / "a")],
                          capture_output=True, text=True, cwd=tmp_path)
    here = CliRunner().invoke(app, [*args, "--out", str(tmp_path / "b")])
    assert (done.returncode, here.exit_code) == (0, 0)
    assert done.stdout == here.stdout.replace(str(tmp_path / "b"), str(tmp_path / "a")) and "report.json" in done.stdout
    for f in (tmp_path / "b" / "q").iterdir():
        if f.name != "report.json":  # (its timings differ)
            assert (tmp_path / "a" / "q" / f.name).read_bytes() == f.read_bytes(), f.name
    profiled = subprocess.run([sys.executable, "-m", "cProfile", "-o", str(tmp_path / "b.prof"), "-m", "yoshifab.cli",
                               *args, "--out", str(tmp_path / "p")], capture_output=True, text=True)
    assert profiled.returncode == 0 and (tmp_path / "b.prof").stat().st_size > 0  # a profile's exit is the usual one
    bad = subprocess.run([sys.executable, "-m", "yoshifab.cli", "build", "--beta", "29", "--out", str(tmp_path / "c")],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "beta_deg" in bad.stderr  # the ParamError's line, flushed
    code = ("import os, sys; from yoshifab.cli import main; sys.argv = ['yoshifab', '--version']\ntry:\n    main()\n"
            "except SystemExit:\n    print(os.environ.get('OPENBLAS_NUM_THREADS'))")
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS", "GOTO_NUM_THREADS", "OMP_NUM_THREADS")}
    for extra, threads in (({}, "1"), ({"OMP_NUM_THREADS": "3"}, "None"), ({"OPENBLAS_NUM_THREADS": "2"}, "2")):
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env={**env, **extra})
        assert out.stdout.split()[-1] == threads, extra


def test_the_bench_times_the_command_a_user_types_with_its_bytecode_cache(tmp_path):
    """``yoshifab bench`` runs the install's console script (not ``python -m yoshifab.cli``, which
    would put the working folder first on sys.path), with the bytecode cache on, and reads the
    command's own CPU time beside its wall time."""
    cmd = processes.yoshifab("--version")
    script = os.path.join(os.path.dirname(sys.executable), "yoshifab")
    assert cmd == ([script, "--version"] if os.path.isfile(script) else [sys.executable, "-m", "yoshifab.cli",
                                                                         "--version"])
    assert "PYTHONDONTWRITEBYTECODE" not in processes.ENV
    done = subprocess.run(cmd, capture_output=True, text=True, env=processes.ENV, check=True)
    assert done.stdout.split() == ["yoshifab", __import__("yoshifab").__version__]
    wall, peak_mib, cpu = processes.run_once(cmd)
    assert 0 < cpu < 10 * wall and peak_mib > 1
    cpu_s: dict = {}
    runs = processes.in_turn({"a": cmd, "b": [sys.executable, "-c", "pass"]}, 2, cpu_s)
    assert [len(v) for v in runs.values()] == [2, 2] and [len(v) for v in cpu_s.values()] == [2, 2]
    with pytest.raises(RuntimeError, match="exited 2"):
        processes.run_once([*cmd[:-1], "build", "--beta", "29", "--out", str(tmp_path)])


def _rich_text(t: console.PlainTable, width: int) -> str:
    from rich.console import Console

    buf = io.StringIO()
    Console(file=buf, width=width, highlight=False).print(t.rich())
    return buf.getvalue()


WORDS = ["tpu", "nylon", "123.45", "7", "", "a b c", "x" * 30, "yoshimura-n3-b31_7175-L50-m10", "1-4", "as laid",
         "verdict: warn", "-", "0.000 / 9.99"]


def test_the_plain_table_is_the_bytes_rich_prints_to_a_pipe(capsys):
    """Random tables at random widths: what :class:`console.Plain` prints is what rich's
    non-terminal console prints, rendered by itself where it can (most here), else by rich
    (a title or cell rich would fold, markup)."""
    rng, rendered = random.Random(28), 0
    for _ in range(120):
        cols = [f"col{k}" + "x" * rng.randrange(0, 8) for k in range(rng.randrange(1, 6))]
        t = console.PlainTable(rng.choice(WORDS + ["a title", "[bold]markup[/bold]", ":smile: code"]), cols,
                               {c for c in cols if rng.random() < 0.5})
        for _ in range(rng.randrange(0, 8)):
            t.add_row(*(rng.choice(WORDS) for _ in cols))
        width = rng.choice([20, 40, 60, 75, 80, 120, 200])
        rendered += t.render(width) is not None
        console.Plain(width).print(t)
        assert capsys.readouterr().out == _rich_text(t, width)
    assert rendered > 40


def test_the_plain_console_prints_a_line_as_rich_does(capsys):
    from rich.console import Console

    p = console.Plain(80)
    for text, sev in (("wrote out/x/x.stl", None), ("a long line " * 20, "warn"), ("tab\there", None)):
        console.line(p, text, sev)
        mine = capsys.readouterr().out
        buf = io.StringIO()
        console.line(Console(file=buf, width=80, highlight=False), text, sev)
        # rich 13.0 drops the space before a wrap that later versions keep: the same text either way
        assert [x.rstrip() for x in mine.split("\n")] == [x.rstrip() for x in buf.getvalue().split("\n")]


@pytest.mark.parametrize("argv", [["build", "--help"], ["check", "--help"], ["build", "--bogus"], ["--help"],
                                  ["buld"], ["--debug", "plan", "--help"], ["sweep", "--vary"]])
def test_the_one_command_app_says_what_the_whole_app_says(argv):
    runner = CliRunner()
    whole = runner.invoke(app, argv, prog_name="yoshifab")
    one = runner.invoke(_app(["yoshifab", *argv]), argv, prog_name="yoshifab")
    assert (one.output, one.exit_code) == (whole.output, whole.exit_code)
    assert (_app(["yoshifab", *argv]) is app) == (argv in (["--help"], ["buld"]))


def test_the_labels_take_their_strokes_one_layer_deep_out_of_the_shared_mesh():
    """The labelled TPU is the unlabelled one less each name's strokes one layer deep (closed
    form: stroke area x layer), closed, with the unlabelled one's parts, every section the
    same but the top layer's, and there the cover less the strokes."""
    from yoshifab.bodies import mesh_section

    p = default_params(modules=4)
    on, off = build(p, patterns=False), build(default_params(modules=4, labels=False), patterns=False)
    tpu, bare = on.solids["tpu"], off.solids["tpu"]
    strokes = on.regions.label
    layer = p.printer.layer_mm
    # rel 1e-9 (2e-5 mm^3 here): manifold3d 3.2's volumes move at 6e-11 with the triangulation, 4.x's at 1e-13
    assert tpu.volume == pytest.approx(bare.volume - strokes.area * layer, rel=1e-9)
    assert tpu.manifold.status().name == "NoError" and len(tpu.parts) == 4
    assert tpu.uncut.volume == pytest.approx(bare.volume, rel=1e-9)
    top = p.t3_mm + p.t1_mm + p.t2_mm
    for z in (p.t3_mm / 2, p.t3_mm + p.t1_mm / 2, top - 1.5 * layer):
        a, b = mesh_section(tpu.vertices, tpu.triangles, z), mesh_section(bare.vertices, bare.triangles, z)
        # 1e-5 mm^2: manifold3d 3.2 leaves slivers of ~4e-6 mm^2 in a section (4.x none), far below a nozzle's
        assert shapely.symmetric_difference(a, b).area < 1e-5, z
    # the top layer: the cover less the strokes, the glyphs' counters standing (manifold3d's section:
    # mesh_section drops an island inside a hole)
    cut, whole = (s.manifold.slice(top - layer / 2) for s in (tpu, bare))
    # rel 1e-8: manifold3d 3.2's slices are off by 2.3e-9 here (4e-7 mm^2) since the cover is one slab (its
    # side walls cut at mid-height, not at a split), 4.x's by 1e-13
    assert cut.area() == pytest.approx(whole.area() - strokes.area, rel=1e-8)
    assert (whole - cut).area() == pytest.approx(strokes.area, rel=1e-8)
    assert np.all(np.isin(np.round(tpu.vertices[:, 2], 9), np.round([0.0, p.t3_mm, p.t3_mm + p.t1_mm, top - layer,
                                                                      top], 9)))


@pytest.mark.parametrize("width", [0.4, 0.9])
def test_the_label_strokes_are_opened_once_per_glyph_shape_with_the_same_pieces(width):
    """The strokes of every name opened glyph shape by glyph shape (the copies moved) lose the
    very pieces the opening of all of them at once loses: none at the nozzle, the strokes'
    thin parts at 0.9 mm (wider than the 0.6 mm strokes)."""
    from yoshifab.checks import rules
    from yoshifab.checks.labels import _thin_parts

    b = build(default_params(modules=12), patterns=False)
    strokes = b.regions.label
    whole, parts = rules.thin_pieces(strokes, width), _thin_parts(strokes, width)
    assert len(whole) == len(parts)
    if whole:
        assert shapely.symmetric_difference(shapely.union_all(whole), shapely.union_all(parts)).area < 1e-9
        assert shapely.union_all(parts).area > 0.5 * strokes.area
