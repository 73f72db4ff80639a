"""A boom longer than the bed: segments that fit it, joined by welded laps.

A stage above the sheet: :func:`build_boom` splits the boom
(``segments.split``), builds each segment as a sheet of its own
(``pipeline.build`` with a :class:`~yoshifab.pattern.Sheet`), sharing one
module's regions and meshes, and adds what belongs to the whole boom: its
crease pattern, FOLD file, assembly sheet and the checks that the segments
put together are the unsegmented sheet.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from . import tol
from .checks.assembly import assembly_findings
from .checks.bounds import check_design
from .errors import ParamError
from .export.assembly import PAPER_MM, assembly_pages, assembly_svg
from .export.fold import fold_bytes
from .export.guide_build import build_guide_html
from .export.report import boom_report, report_bytes
from .export.svg import svg_bytes
from .export.threemf import FLAVORS
from .export.write import stale_outputs, write_files
from .params import Params, load_profile, make_params
from .pattern import layout
from .pipeline import Build, DesignCache, build, default_sheet, design_name, labelled, side_out, write
from .regions import module_tile, sheet_regions
from .segments import SegmentSpec, segment_name, split

@dataclass(frozen=True)
class Boom:
    """A boom: one :class:`Build` per segment, and the whole boom's files.

    A boom that fits the bed is one segment whose build is exactly the
    sheet's (same files, same report).
    """

    params: Params
    name: str
    specs: tuple[SegmentSpec, ...]
    segments: tuple[Build, ...]
    whole: Build | None
    files: dict[str, bytes]
    report: dict

    @property
    def ok(self) -> bool:
        return all(b.ok for b in self.segments)

    @property
    def segmented(self) -> bool:
        return len(self.segments) > 1


def build_boom(p: Params, name: str | None = None, method: str = "stack", flavor: str | None = None,
               paper: str = "A4") -> Boom:
    """Build a boom: one sheet if it fits the bed, else its segments and an assembly
    sheet, at 1:1 and tiled onto ``paper`` pages (A4 or Letter).

    Raises:
        ParamError: a bound is broken or the requested split does not fit.
        GeometryError: a stage could not make a valid value.
    """
    t0 = time.perf_counter()
    if paper not in PAPER_MM:
        raise ParamError("paper", f"{paper!r} is not a paper size", f"use one of {', '.join(PAPER_MM)}")
    name = name or design_name(p)
    shared = DesignCache.of(p)
    check_design(p, shared.module)
    shared.checked = True  # (not again for each segment)
    shared.tile = module_tile(p, shared.module)
    width, module_mm = sheet_width(shared.tile), round(2 * shared.module.pitch * tol.GRID_SCALE) / tol.GRID_SCALE
    specs = split(p, width, module_mm)
    if len(specs) == 1:
        b = build(p, name, method, flavor, shared=shared, turned=specs[0].turned)
        return Boom(p, name, specs, (b,), None, dict(b.files), b.report)
    segments = tuple(build(replace(p, modules=s.count), segment_name(name, s), method, flavor,
                           sheet=labelled(p, s.sheet, s.first),
                           shared=shared, turned=s.turned, patterns=False) for s in specs)
    pat = layout(p)
    whole_reg = sheet_regions(p, pat, shared.module, default_sheet(p), shared.tile, shared.variants)
    whole = Build(p, name, pat, whole_reg, {}, {}, (), {"yoshifab": segments[0].report["yoshifab"]})
    findings = assembly_findings(p, specs, segments, whole_reg)
    files = {}
    for b in segments:
        files.update(b.files)
    files[f"{name}-pattern.svg"] = svg_bytes(whole)
    files[f"{name}.fold"] = fold_bytes(whole)
    files[f"{name}-assembly.svg"] = assembly_svg(p, name, specs, segments, whole_reg)
    pages = assembly_pages(files[f"{name}-assembly.svg"], paper)
    for k, page in enumerate(pages, 1):
        files[f"{name}-assembly-{paper}-{k}of{len(pages)}.svg"] = page
    files[f"{name}-guide.html"] = _guide(p, name, specs, segments, files, width)
    report = boom_report(p, name, specs, segments, whole_reg, findings, files)
    report["timings_s"] = {"total": round(time.perf_counter() - t0, 6)}
    return Boom(p, name, specs, segments, whole, files, report)


def _guide(p: Params, name: str, specs, segments, files: dict, width: float) -> bytes:
    """The boom's build guide: its prints, and the joints in order with one joint's section (every
    joint has the same: the segments' ends are the same kinds)."""
    from .export.assembly import joint_section_png  # lazy: matplotlib, for a segmented boom only

    order = [f"joint {a.index}-{b.index}" for a, b in zip(specs, specs[1:])]
    picture = joint_section_png(Boom(p, name, specs, segments, None, {}, {}), 0)
    joints = [(f"{order[0]}, as welded" + (f" (and {', '.join(order[1:])}: the same section)" if order[1:] else ""),
               picture)]
    prints = [(s.index, f"{b.name}.3mf", s.first + 1, s.last + 1) for s, b in zip(specs, segments)]
    return build_guide_html(p, name, files, side_out(segments[0].report), width, prints, joints)


def sheet_width(tile: dict) -> float:
    b = np.array([tile[k].bounds for k in ("outline", "nylon", "cover")])
    return float(b[:, 2].max() - b[:, 0].min())


def write_boom(boom: Boom, out: Path | str = "out", preview: bool = False) -> list[Path]:
    """Write a boom into ``OUT/NAME/`` (atomically, report.json last); a boom
    of one sheet is written exactly as that sheet's build."""
    if not boom.segmented:
        return write(boom.segments[0], out, preview=preview)
    target = Path(out) / boom.name
    if not boom.ok:
        files = {"report.json": report_bytes(boom.report)}
        return write_files(target, files, stale=stale_outputs(target, boom.name, files))
    extra = {}
    if preview:  # lazy: matplotlib, for --preview only
        from .export.assembly import joint_section_png
        from .export.preview import boom_preview_png

        extra[f"{boom.name}-preview.png"] = boom_preview_png(boom)
        extra[f"{boom.name}-joint.png"] = joint_section_png(boom)
    files = {**boom.files, **extra, "report.json": report_bytes(boom.report)}
    return write_files(target, files, stale=stale_outputs(target, boom.name, files))


def with_mechanics(boom: Boom) -> Boom:
    """The boom with a ``mechanics`` block in its report (and its one sheet's): the linear
    stiffness of every state by the mechanics model (``yoshifab build --mechanics``)."""
    from .mechanics.run import report_block  # lazy: the mechanics (scipy) only when asked

    block = report_block(boom.params)
    segments = boom.segments if boom.segmented else (replace(boom.segments[0], report={
        **boom.segments[0].report, "mechanics": block}),)
    return replace(boom, segments=segments, report={**boom.report, "mechanics": block})


def build_from_profile(profile: str, overrides: dict, *, name: str | None = None, flavor: str | None = None,
                       paper: str = "A4", mechanics: bool = False) -> Boom:
    """What ``yoshifab build`` runs: the profile with its overrides, validated, built as a boom
    (one sheet, or segments), with the mechanics block when asked.

    Raises:
        ParamError: a bad parameter, flavour or name (nothing is built).
    """
    if flavor is not None and flavor not in FLAVORS:
        raise ParamError("3mf-flavor", f"{flavor!r} is not a flavour", f"use one of {', '.join(FLAVORS)}")
    if name is not None and (not name.strip() or "/" in name or name.startswith(".")):
        raise ParamError("name", f"{name!r} is not a plain file name", "give e.g. --name my-boom")
    boom = build_boom(make_params(load_profile(profile), overrides), name=name, flavor=flavor, paper=paper)
    return with_mechanics(boom) if mechanics and boom.ok else boom
