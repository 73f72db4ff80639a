"""The command line: thin typer commands over the Python API."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="Golden Ratio Yoshimura booms as validated two-material print files.")


@app.callback()
def _root() -> None:
    """Golden Ratio Yoshimura booms as validated two-material print files."""


def _fail_input(exc) -> None:
    typer.echo(f"error: {exc}", err=True)
    raise typer.Exit(2)


def _overrides(sets: list[str]) -> dict[str, str]:
    out = {}
    for item in sets:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            typer.echo(f"error: --set {item!r}: expected KEY=VALUE; fix: e.g. --set d1=1.2", err=True)
            raise typer.Exit(2)
        out[key.strip()] = value.strip()
    return out


@app.command()
def build(
    beta: Annotated[Optional[str], typer.Option(help="sector angle beta, degrees, or 'golden' (atan 1/phi)")] = None,
    n: Annotated[Optional[str], typer.Option("--n", help="rhombi around the circumference")] = None,
    modules: Annotated[Optional[str], typer.Option(help="modules along the boom")] = None,
    length: Annotated[Optional[str], typer.Option(help="valley crease length L, mm")] = None,
    profile: Annotated[str, typer.Option(help="design profile: a name in profiles/ or a .toml path")] = "table2",
    set_: Annotated[list[str], typer.Option("--set", help="override any parameter, KEY=VALUE (repeatable)")] = [],
    out: Annotated[Path, typer.Option(help="output folder")] = Path("out"),
    name: Annotated[Optional[str], typer.Option(help="output name (default: from the parameters)")] = None,
    allow_non_metastable: Annotated[bool, typer.Option(help="build a beta below the Golden Ratio bound")] = False,
    preview: Annotated[bool, typer.Option(help="also write NAME-preview.png (plan and 3-D view)")] = False,
    flavor: Annotated[str, typer.Option("--3mf-flavor", help="3MF for prusa (also Orca), cura or bambu")] = "prusa",
) -> None:
    """Build the sheet into OUT/NAME/: NAME.3mf, NAME-tpu.stl, NAME-nylon.stl,
    NAME-pattern.svg, NAME.fold and report.json.

    Exit 0 on success, 2 on bad input (nothing written), 1 when validation
    fails (only report.json is written, saying why).
    """
    from .errors import ParamError, YoshifabError
    from .params import load_profile, make_params

    overrides = _overrides(set_)
    for key, value in (("beta_deg", beta), ("n", n), ("modules", modules), ("length_mm", length)):
        if value is not None:
            overrides[key] = value
    if allow_non_metastable:
        overrides["allow_non_metastable"] = True
    from .export.threemf import FLAVORS

    if flavor not in FLAVORS:
        _fail_input(f"3mf-flavor: {flavor!r} is not a flavour; fix: use one of {', '.join(FLAVORS)}")
    if name is not None and (not name.strip() or "/" in name or name.startswith(".")):
        _fail_input(f"name: {name!r} is not a plain file name; fix: give e.g. --name my-boom")
    try:
        params = make_params(load_profile(profile), overrides)
        from .pipeline import build as run_build, write
        result = run_build(params, name=name, flavor=flavor)
    except ParamError as exc:
        _fail_input(exc)
    except YoshifabError as exc:
        typer.echo(f"error: {exc}", err=True)
        raise typer.Exit(1)
    paths = write(result, out, preview=preview)
    _summary(result, paths)
    if not result.ok:
        raise typer.Exit(1)


def _summary(result, paths) -> None:
    from rich.console import Console
    from rich.table import Table

    console = Console(stderr=False)
    d = result.report["derived"]
    table = Table(title=f"{result.name}: {result.report['verdict']}", show_header=True)
    table.add_column("quantity")
    table.add_column("value", justify="right")
    table.add_row("facets / relief holes", f"{d['facets']} / {d['relief_holes']}")
    table.add_row("sheet, mm", " x ".join(f"{v:.2f}" for v in d["sheet_size_mm"]))
    table.add_row("folded height, mm", f"{d['folded_height_mm']:.3f}")
    for k in ("tpu", "nylon"):
        table.add_row(f"{k}: volume mm^3 / mass g / triangles",
                      f"{d['volume_mm3'][k]:.1f} / {d['mass_g'][k]:.2f} / {d['triangles'][k]}")
    console.print(table)
    for f in result.findings:
        if f.severity.value in ("warn", "fail"):
            console.print(f"[{'red' if f.severity.value == 'fail' else 'yellow'}]{f.severity.value}[/] "
                          f"{f.check} {f.where}: {f.message}")
    for p in paths:
        console.print(f"wrote {p}")


def main() -> None:  # pragma: no cover - console entry point
    app()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(app())
