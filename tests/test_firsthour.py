"""A new user's first hour (issue 27): what the terminal shows at 80 columns or
in a pipe, every help text as written, several files checked at once, the
messages that name what was changed, and the findings to act on, grouped with
a fix that works when it is applied."""

import json
import re

import click
import pytest
import typer
from typer.testing import CliRunner

from yoshifab import build, default_params
from yoshifab.checks.actions import to_act_on
from yoshifab.cli import app

runner = CliRunner()
NARROW = {"COLUMNS": "80", "TERM": "dumb"}


def _commands():
    group = typer.main.get_command(app)
    return {name: cmd for name, cmd in group.commands.items()}


@pytest.mark.parametrize("name", sorted(_commands()))
def test_every_help_text_is_shown_as_written(name):
    """Each option's help and each command's first line appear word for word in
    --help at 80 columns: nothing eaten as markup ("[[case]]"), no option name cut."""
    cmd = _commands()[name]
    r = runner.invoke(app, [name, "--help"], env=NARROW)
    assert r.exit_code == 0, r.output
    flat = " ".join(r.output.split())
    assert "…" not in r.output
    assert max(len(ln) for ln in r.output.splitlines()) <= 80
    for p in cmd.params:
        if isinstance(p, click.Option) and p.help:
            assert " ".join(p.help.split()) in flat, (name, p.name, p.help)
            assert all(o in r.output for o in p.opts), (name, p.opts)
    assert "[[case]]" in flat or name != "sweep"


@pytest.fixture(scope="module")
def boom_folder(tmp_path_factory):
    """A 28-module boom built as a user builds it, with its terminal output at 80 columns."""
    out = tmp_path_factory.mktemp("boom")
    r = runner.invoke(app, ["build", "--modules", "28", "--out", str(out)], env=NARROW)
    assert r.exit_code == 0, r.output
    return out / "yoshimura-n3-b31_7175-L50-m28", r.stdout


def test_boom_summary_at_80_columns_keeps_every_path_and_name_whole(boom_folder):
    folder, stdout = boom_folder
    lines = stdout.splitlines()
    written = [ln[len("wrote "):] for ln in lines if ln.startswith("wrote ")]
    assert sorted(p.split("/")[-1] for p in written) == sorted(p.name for p in folder.iterdir())
    assert all(folder.joinpath(p.split("/")[-1]).is_file() and p.endswith(p.split("/")[-1]) for p in written)
    assert not any(ln.strip() == "wrote" for ln in lines)  # no path wrapped onto the next line
    assert "…" not in stdout
    assert all(f"s{i}of4" in stdout for i in range(1, 5))  # segment names whole in the table
    table = lines[:lines.index(next(ln for ln in lines if ln.startswith("boom: ")))]
    assert len(table) >= 6 and max(len(ln) for ln in table) <= 80
    assert not any(c in stdout for c in "┃│┏┡└━")  # a pipe gets plain lines, no box drawing
    # the actionable info a user must not miss, in one line
    assert any(ln.startswith("info every segment: printability.fold_side") and "nylon outside the tube" in ln
               for ln in lines)
    assert any("PrusaSlicer / OrcaSlicer" in ln and ln.endswith("extruders 1 and 2") for ln in lines)


def test_check_takes_the_glob_of_a_folder(boom_folder):
    """``yoshifab check out/NAME/*.3mf``: every 3MF checked, one table each, one JSON object each."""
    folder, _ = boom_folder
    files = sorted(str(p) for p in folder.glob("*s1of4*.3mf"))
    assert len(files) == 2
    r = runner.invoke(app, ["check", *files], env=NARROW)
    assert r.exit_code == 0, r.output
    assert all(r.stdout.count(f"{f}: 2 bodies") == 1 for f in files)
    assert r.stdout.count("layers (areas in mm^2)") == 2 and "…" not in r.stdout
    reports = json.loads(runner.invoke(app, ["check", *files, "--json"]).stdout)
    assert [rep["file"] for rep in reports] == files and all(rep["verdict"] != "fail" for rep in reports)
    # a 3MF and a segment's STLs together: the 3MF alone, the STLs as one print
    stls = sorted(str(p) for p in folder.glob("*s1of4*.stl"))
    reports = json.loads(runner.invoke(app, ["check", files[0], *stls, "--json"]).stdout)
    assert [len(rep["bodies"]) for rep in reports] == [2, 2]


def test_a_booms_stls_are_checked_segment_by_segment(boom_folder):
    """``out/NAME/*.stl`` of a boom: 8 STLs, a print per segment (laid on one bed
    together, the segments would overlap and fail)."""
    folder, _ = boom_folder
    stls = sorted(str(p) for p in folder.glob("*.stl"))
    r = runner.invoke(app, ["check", *stls, "--json"])
    assert r.exit_code == 0, r.output
    reports = json.loads(r.stdout)
    assert len(reports) == 4 and all(len(rep["bodies"]) == 2 and rep["verdict"] != "fail" for rep in reports)


def test_check_on_stls_says_only_what_applies_to_stls(boom_folder):
    folder, _ = boom_folder
    stls = sorted(str(p) for p in folder.glob("*s1of4*.stl"))
    r = runner.invoke(app, ["check", *stls, "--json"])
    report = json.loads(r.stdout)
    checks = {f["check"] for f in report["findings"]}
    assert "mesh.vertices" not in checks and "file.materials" not in checks
    bed = next(f for f in report["findings"] if f["check"] == "printability.bed")
    assert "only turned 90 deg" in bed["message"]  # 198 x 254 mm fits the 320 x 230 mm area turned only
    assert [lay["openings"] for lay in report["layers"]][:2] == ["relief holes", "windows"]
    # the printer it is judged against can be changed, and the fix then follows
    r = runner.invoke(app, ["check", *stls, "--set", "printer.nozzle_mm=0.6"], env=NARROW)
    assert r.exit_code == 0 and "narrower than 0.6 mm" in r.stdout and "fix: widen the features" in r.stdout


def test_a_bad_suffix_among_files_is_named_with_the_fix(tmp_path):
    a, b = tmp_path / "a.3mf", tmp_path / "b.obj"
    a.write_bytes(b"x")
    b.write_text("v 0 0 0\n")
    r = runner.invoke(app, ["check", str(a), str(b)])
    assert r.exit_code == 2 and "b.obj" in r.stderr and "neither a .3mf nor an .stl" in r.stderr
    assert "a.3mf" not in r.stderr.split("fix:")[0].replace(str(b), "")


def test_d3_that_narrows_the_groove_is_named_and_its_fix_works(tmp_path):
    r = runner.invoke(app, ["build", "--set", "d3=0.05", "--out", str(tmp_path)])
    assert r.exit_code == 2
    msg = r.stderr.strip()
    assert "d3_mm" in msg and "0.05" in msg, msg
    d3 = float(re.search(r"d3_mm > ([0-9.]+)", msg).group(1))
    d1 = float(re.search(r"d1_mm > ([0-9.]+)", msg).group(1))
    from yoshifab.checks.bounds import check_design
    from yoshifab.pattern import layout

    for fix in ({"d3": d3}, {"d3": 0.05, "d1": d1}):
        p = default_params(**fix)
        check_design(p, layout(p))  # the fix the message gives is enough: no ParamError
    p = default_params(d3=d3 - 0.01)
    with pytest.raises(Exception, match="seam_overlap_mm"):
        check_design(p, layout(p))


def test_a_printer_key_given_as_a_design_key_is_told_its_name(tmp_path):
    r = runner.invoke(app, ["build", "--set", "nozzle_mm=0.6", "--out", str(tmp_path)])
    assert r.exit_code == 2 and "printer.nozzle_mm" in r.stderr


def _warns(b):
    return [f for f in b.findings if f.severity.value == "warn" and f.check == "thickness.features"]


@pytest.mark.parametrize("change,fixed", [
    # labels off: at a 0.6 mm nozzle the label glyphs' own gaps are a second group (labels.inside and
    # their thin-feature check are test_labels.py's), and this test is about the walls' slivers
    ({"printer.nozzle_mm": 0.6, "labels": False}, {"printer.nozzle_mm": 0.6, "d3": 0.6, "labels": False}),
    ({"beta": 45}, {"beta": 45}),
])
def test_repeated_slivers_are_one_line_with_a_fix_that_works(change, fixed):
    """nozzle 0.6 mm: 16 slivers in the walls and top, one line, "d3_mm >= 0.6";
    beta 45: 6 slivers between relief-hole pairs, "r1_mm <= ..."; applying the fix
    leaves no sliver."""
    from yoshifab.params import load_profile, make_params

    p = make_params(load_profile(), {("beta_deg" if k == "beta" else k): v for k, v in change.items()})
    b = build(p)
    slivers = _warns(b)
    assert len(slivers) >= 6
    acts = [a for a in to_act_on(b.findings, b.params) if a.check == "thickness.features"]
    assert len(acts) == 1 and acts[0].count == len(slivers)
    assert acts[0].value == min(f.value for f in slivers)
    assert acts[0].where in {f.where for f in slivers} and acts[0].fix
    assert b.report["to_act_on"][0]["fix"] == acts[0].fix
    m = re.match(r"(\w+) (>=|<=) ([0-9.]+)", acts[0].fix)
    key, value = m.group(1), float(m.group(3))
    over = {("beta_deg" if k == "beta" else k): v for k, v in fixed.items()} | {key: value}
    assert not _warns(build(make_params(load_profile(), over)))


def test_actionable_infos_are_lines_and_the_rest_stay_in_the_report(tmp_path):
    r = runner.invoke(app, ["build", "--n", "4", "--out", str(tmp_path)], env=NARROW)
    lines = r.stdout.splitlines()
    assert any(ln.startswith("info design.metastable") and "n = 3 only" in ln for ln in lines)
    assert any(ln.startswith("info printability.fold_clearance") and "pop-out model" in ln for ln in lines)
    assert not any("overhangs the base edge" in ln for ln in lines)  # an info with nothing to do


def test_every_subpackage_is_in_the_wheel():
    """pyproject lists packages by name: a subpackage missing there is missing from
    a plain ``pip install .`` (checks/, printfiles/, sweeps/, bench/ were)."""
    import tomllib
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    listed = set(tomllib.loads((root / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {"yoshifab." + ".".join(p.parent.relative_to(root / "yoshifab").parts) if p.parent != root / "yoshifab"
             else "yoshifab" for p in (root / "yoshifab").rglob("__init__.py")}
    assert found <= listed, sorted(found - listed)


def test_sweep_charts_are_drawn_after_the_rows_and_can_be_left_out(tmp_path, monkeypatch):
    """--no-charts writes the table only; with charts, a chart that fails to draw
    (a kill, a full disk) finds the rows already in place."""
    from yoshifab.sweeps import charts, run_sweep

    r = runner.invoke(app, ["sweep", "--vary", "beta=32:36:2", "--vary", "length=40,50", "--metrics-only",
                            "--jobs", "1", "--no-charts", "--out", str(tmp_path), "--name", "n"])
    assert r.exit_code == 0, r.output
    assert sorted(p.name for p in (tmp_path / "sweep-n").glob("*.png")) == []

    def broken(*a, **k):
        raise OSError("disk full while drawing")

    monkeypatch.setattr(charts, "drawings", broken)  # in the charts process too: it is forked from here
    with pytest.raises(OSError):
        run_sweep(["beta=32:36:2", "length=40,50"], None, "table2", {}, metrics_only=True, jobs=1,
                  out=tmp_path, name="k")
    assert (tmp_path / "sweep-k" / "results.parquet").is_file() and (tmp_path / "sweep-k" / "results.csv").is_file()


def test_sweep_metrics_chart_draws_a_line_per_other_value_on_a_colour_scale():
    from yoshifab.sweeps.charts import plan_axes

    rows = [{"status": "pass", "beta_deg": b, "length_mm": L, "d1_mm": d, "n": 3}
            for b in range(30, 40) for L in (40, 50, 60) for d in (0.8, 1.0, 1.2, 1.4, 1.6)]
    # x: the axis with most values; colour: the next; d1 (5 values > 4 styles): held at its middle value
    assert plan_axes(rows, ["length_mm", "beta_deg", "d1_mm"]) == ("beta_deg", "d1_mm", "length_mm", {})
    assert plan_axes(rows, ["length_mm", "beta_deg", "d1_mm", "n"]) == ("beta_deg", "d1_mm", "length_mm", {})
    rows = [r | {"t1_mm": t} for r in rows for t in (0.2, 0.4, 0.6, 0.8, 1.0)]
    assert plan_axes(rows, ["beta_deg", "length_mm", "d1_mm", "t1_mm"]) == ("beta_deg", "d1_mm", "length_mm",
                                                                            {"t1_mm": 0.6})


def test_pattern_svg_colours_apart_and_every_style_in_the_legend(default_build):
    from yoshifab.export.svg import LEGEND, _STYLE, svg_bytes  # noqa: F401 - the style table is the module's own

    text = svg_bytes(default_build).decode()

    def rgb(style):
        h = re.search(r'(?:stroke|fill)="#([0-9a-f]{6})"', _STYLE[style]).group(1)
        return [int(h[i:i + 2], 16) for i in (0, 2, 4)]

    colours = {k: rgb(k) for k in ("cut", "valley", "mountain", "seam")}
    for a in colours:
        for b in colours:
            if a < b:
                assert sum((x - y) ** 2 for x, y in zip(colours[a], colours[b])) ** 0.5 > 120, (a, b)
    drawn = set(re.findall(r'class="(\w+)', text)) - {"legend", "scale"}
    assert drawn <= {s for s, _ in LEGEND} | {"hole", "label"}  # a label is text that names itself
    for style, label in LEGEND:
        assert f'class="legend"' in text and label in text
        assert text.count(_STYLE[style]) >= 2  # drawn, and its swatch in the legend


def test_assembly_pages_cover_the_sheet_with_shared_crosses():
    from yoshifab.export.assembly import OVERLAP_MM, PAGE_MARGIN_MM, PAPER_MM, assembly_pages, page_grid

    svg = ('<?xml version="1.0"?>\n<svg xmlns="http://www.w3.org/2000/svg" width="376mm" height="1063mm" '
           'viewBox="-14 -1049 376 1063"><path d="M0,0 L1,1"/></svg>\n').encode()
    for paper in ("A4", "Letter"):
        pages = [p.decode() for p in assembly_pages(svg, paper)]
        cols, rows, sx, sy = page_grid(376, 1063, paper)
        assert len(pages) == cols * rows
        w, h = PAPER_MM[paper]
        pw, ph = w - 2 * PAGE_MARGIN_MM, h - 2 * PAGE_MARGIN_MM
        windows = [tuple(map(float, re.findall(r'viewBox="([^"]+)"', p)[1].split())) for p in pages]
        assert all(abs(ww - pw) < 1e-9 and abs(wh - ph) < 1e-9 for _, _, ww, wh in windows)
        assert min(x for x, *_ in windows) <= -14 and max(x + ww for x, _, ww, _ in windows) >= 362
        assert min(y for _, y, *_ in windows) <= -1049 and max(y + wh for _, y, _, wh in windows) >= 14
        xs = sorted({x for x, *_ in windows})
        assert all(abs((b - a) - (pw - OVERLAP_MM)) < 1e-9 for a, b in zip(xs, xs[1:]))  # a 10 mm shared band
        assert all(f'width="{w:g}mm"' in p and "registration" in p and f"of {len(pages)}" in p for p in pages)


def test_a_paper_that_is_not_a_size_is_refused(tmp_path):
    r = runner.invoke(app, ["build", "--modules", "28", "--paper", "A3", "--out", str(tmp_path)])
    assert r.exit_code == 2 and "paper" in r.stderr and "A4, Letter" in r.stderr and not any(tmp_path.iterdir())


def test_a_full_build_rows_reasons_say_where_and_how_much():
    from yoshifab.sweeps.cases import base_profile
    from yoshifab.sweeps.record import run_case

    row = run_case((0, "k", {"beta_deg": 44.0, "modules": 1}, base_profile("table2", {}), False, None))
    assert row["status"] == "warn"
    m = re.fullmatch(r"thickness\.features base at \(([0-9.]+), ([0-9.]+)\): ([0-9.]+) \(limit 0\.4\), (\d+) in all",
                     row["reasons"])
    assert m and float(m.group(3)) < 0.4 and int(m.group(4)) >= 2, row["reasons"]
