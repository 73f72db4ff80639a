"""build(params) -> Build: parameters -> pattern -> regions -> solids -> checks -> bytes.

Nothing is written here: a Build carries the bytes of every file it would
write, and :func:`write` puts them on disk. The stages are in their own
modules; :func:`build` runs them in order.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

from . import checks
from .bodies import Solid, deboss, joined_solid, solid
from .checks.bounds import check_design
from .checks.sheet import sheet_findings, validate
from .checks.rules import Finding, Severity
from .export.fold import fold_bytes
from .export.guide_build import build_guide_html
from .export.report import report_bytes, report_head, sheet_report
from .export.stl import stl_bytes
from .export.svg import svg_bytes
from .export.threemf import Background, threemf_set
from .export.write import stale_outputs, write_files
from .params import Params
from .pattern import Pattern, Sheet, layout
from .regions import Regions, layer_stack, module_tile, sheet_box, sheet_regions, shift_steps


@dataclass(frozen=True)
class Build:
    """Everything one design produced, in memory.

    Attributes:
        params: the validated design.
        name: the output name (``yoshimura-n3-b31_7175-L50-m3``).
        pattern, regions, solids: the pipeline's stages.
        files: file name -> bytes of every output but the report: the 3MF,
            one binary STL per material, the SVG pattern and the FOLD file.
        findings: every validation result.
        report: the report as a JSON-ready dict.
        turned: place it on the bed turned 90 degrees (a segment that fits
            only that way; the 3MF build transform turns it).
    """

    params: Params
    name: str
    pattern: Pattern
    regions: Regions
    solids: dict[str, Solid]
    files: dict[str, bytes]
    findings: tuple[Finding, ...]
    report: dict
    turned: bool = False

    @property
    def ok(self) -> bool:
        """True unless a validation failed."""
        return checks.verdict(self.findings) != Severity.FAIL


def design_name(p: Params) -> str:
    """``yoshimura-n3-b31_7175-L50-m3``: no dots, since slicers take the text
    after a dot for an extension (PrusaSlicer names the G-code of
    ``...-b31.7175-...`` ``...-b31.gcode``, and builds of other betas would
    overwrite it)."""
    return f"yoshimura-n{p.n}-b{_token(f'{p.beta_deg:.4f}')}-L{_token(f'{p.length_mm:g}')}-m{p.modules}"


def _token(number: str) -> str:
    """A number for a file name: ``31.7200`` -> ``31_72``, ``40.0000`` -> ``40``."""
    if "." in number:
        number = number.rstrip("0").rstrip(".")
    return number.replace(".", "_")


class _Clock:
    """Seconds per stage, in the order the stages first ran (a stage timed in parts: their sum)."""

    def __init__(self):
        self.timings: dict[str, float] = {}
        self._t = time.perf_counter()

    def lap(self, stage: str) -> None:
        now = time.perf_counter()
        self.timings[stage] = round(self.timings.get(stage, 0.0) + now - self._t, 6)
        self._t = now


def threemf_names(name: str, flavor: str | None) -> dict[str, str]:
    """File name -> 3MF flavour: both families by default, or just ``flavor`` as NAME.3mf."""
    if flavor is None:
        return {f"{name}.3mf": "prusa", f"{name}-cura.3mf": "cura"}
    return {f"{name}.3mf": flavor}


@dataclass
class DesignCache:
    """What every sheet of one design has in common, made once and reused (a
    mutable cache, filled as the sheets are built): the one-module layout, its
    regions, each kind of module mesh, and the width checks of each region;
    ``checked``: the design's bounds were checked (``checks.bounds.check_design``)."""

    module: Pattern
    tile: dict | None = None
    variants: dict = field(default_factory=dict)
    meshes: dict = field(default_factory=dict)
    widths: dict = field(default_factory=dict)
    checked: bool = False

    @classmethod
    def of(cls, p: Params) -> "DesignCache":
        return cls(layout(replace(p, modules=1)))


#: The regions each material's slabs are made of (which end variants change a mesh). A label changes
#: none: it is cut into the joined sheet's top afterwards (:func:`bodies.deboss`).
_MATERIAL_REGIONS = {"tpu": ("base", "walls", "top", "ply_low", "ply_high"), "nylon": ("nylon", "overhang")}
_MARKS = ("label", "top_label", "label_cells")


def sheet_solids(p: Params, reg: Regions, method: str, meshes: dict) -> dict[str, Solid]:
    """The sheet's two solids: one mesh per kind of module, copied into place.

    A module whose end variant leaves a material's regions as they are (the
    nylon of a jointed end module, say) reuses the plain module's mesh; so does
    a module with rhombus names: the names (and a segment's number beside
    them) are cut into the joined TPU's top afterwards, a small cut per mark
    instead of a mesh per module. A segment's number alone (no names) stays in
    its module's mesh, and ``csg`` makes each marked module's mesh with its
    marks: the print as it was before the names.
    """
    ends = reg.sheet.module_ends()
    split = not reg.ply_low.is_empty or not reg.ply_high.is_empty  # every module's base in two plies
    marked = not reg.label.is_empty
    cut = method == "stack" and bool(reg.sheet.first_module)
    # Marks cut into the joined sheet afterwards need no split cover: each mark is a pocket one
    # layer deep in its cell's cap. Marks kept in a module's own mesh (``csg``, or a segment's
    # number without names) split every module's cover at that layer, so that the modules meet.
    split_top = marked and not cut
    out = {}
    for material, keys in _MATERIAL_REGIONS.items():
        pieces = []
        for j, e in enumerate(ends):
            v = (reg.variants or {}).get(e, reg.module)
            if not cut and material == "tpu" and v.get("label") is not None:
                kind = e
            else:
                kind = e[:2] if any(v.get(k) is not reg.module.get(k) for k in keys) else ("plain", "plain")
                v = {k: g for k, g in v.items() if k not in _MARKS}
            key = (material, kind, method, split, split_top)
            if key not in meshes:
                meshes[key] = solid(material, layer_stack(p, v, split, split_top)[material], method)
            pieces.append((meshes[key], j * reg.module_step))
        whole = len(pieces) == 1 and pieces[0][1] == 0
        out[material] = pieces[0][0] if whole else joined_solid(material, pieces, check=not (cut and marked
                                                                                            and material == "tpu"))
    if cut and marked:
        marks = [(shift_steps(c, j * reg.module_step), shift_steps(g, j * reg.module_step)) for j, e in enumerate(ends)
                 for c, g in (reg.variants or {}).get(e, reg.module).get("label_cells", ())]
        z_floor, z_top, _ = layer_stack(p, vars(reg), split, True)["tpu"][-1]  # the marked layer's heights
        out["tpu"] = deboss(out["tpu"], z_floor, z_top, marks)
    return out


def default_sheet(p: Params) -> Sheet:
    """The whole boom as one sheet: plain ends, or solid margins; its rhombi named unless ``labels`` is off."""
    end = "margin" if p.end_margin_mm > 0 else "plain"
    return labelled(p, Sheet(p.modules, end, end), 0)


def labelled(p: Params, sheet: Sheet, first: int) -> Sheet:
    """``sheet`` with its rhombi named from boom module ``first + 1`` (``first``: 0 at the base), when
    ``p.labels`` is on; as it is otherwise (a print identical to one made before labels)."""
    return replace(sheet, first_module=first + 1) if p.labels else sheet


def build(p: Params, name: str | None = None, method: str = "stack", flavor: str | None = None,
          sheet: Sheet | None = None, shared: DesignCache | None = None, turned: bool = False,
          patterns: bool = True) -> Build:
    """Build one design: regions, two solids, the bytes of every file, all checks.

    Args:
        p: the validated design.
        name: output name; default from the parameters.
        method: how solids are made, ``"stack"`` (direct faces, default) or
            ``"csg"`` (manifold3d union of extruded slabs); see bodies.py.
        flavor: ``None`` (default) writes ``NAME.3mf`` for PrusaSlicer / Orca
            and ``NAME-cura.3mf`` for Cura; ``prusa``, ``cura`` or ``bambu``
            writes only that flavour, as ``NAME.3mf``; see export/threemf.py.
        sheet: which modules of ``p`` and which end kinds (default: all of
            them, plain ends or the end margins); a segment of a boom is
            built as a sheet of its own modules with its joint ends.
        shared: the design's :class:`DesignCache`, when several sheets of
            one design are built (a boom's segments).
        turned: place the sheet on the bed turned 90 degrees.
        patterns: also make the SVG pattern and the FOLD file (a boom's
            segments leave them to the whole boom).

    Raises:
        ParamError: a design bound is broken (before any solid is made).
        GeometryError: a stage could not make a valid value.
    """
    clock = _Clock()
    pat = layout(p)
    shared = shared or DesignCache.of(p)  # every module is the same: checked and modelled once
    if not shared.checked:
        check_design(p, shared.module)
        shared.checked = True
    clock.lap("layout")
    if shared.tile is None:
        shared.tile = module_tile(p, shared.module)
    reg = sheet_regions(p, pat, shared.module, sheet or default_sheet(p), shared.tile, shared.variants)
    clock.lap("regions")
    # The checks that need no solids (the widths' openings, the labels') are mostly GEOS work, which
    # releases the GIL: on a thread of their own while the solids are made; they read the regions,
    # which nothing changes (the same findings in the same order).
    plan = Background(sheet_findings, p, reg, shared.widths)
    solids = sheet_solids(p, reg, method, shared.meshes)
    clock.lap("solids")
    # The 3MF needs the solids and the parameters, not the checks' findings: it
    # is made on other threads from here on, while the STLs are written and the
    # solids checked (deflate and most of numpy release the GIL, so they share
    # the cores), and kept only if the checks pass.
    name = name or design_name(p)
    names = threemf_names(name, flavor)
    head = report_head(p, name, reg, turned)
    unchecked = Build(p, name, pat, reg, solids, {}, (), head, turned)
    unwanted = threading.Event()
    threemf = Background(threemf_set, unchecked, list(names.values()), unwanted)
    stl = {f"{name}-{k}.stl": stl_bytes(s) for k, s in solids.items()}
    clock.lap("stl")
    findings, volumes = validate(p, pat, reg, solids, {k: stl[f"{name}-{k}.stl"] for k in solids}, shared.widths,
                                 plan.result)
    clock.lap("checks")
    report = sheet_report(head, p, pat, reg, solids, volumes, findings)
    draft = Build(p, name, pat, reg, solids, {}, tuple(findings), report, turned)
    if not draft.ok:  # nothing but the report will be written
        unwanted.set()  # the 3MF's threads stop before their next flavour
        return replace(draft, report={**report, "timings_s": clock.timings})
    drawings = {}
    if patterns:  # the drawings need no 3MF: made while its threads finish (the files as before, in their order)
        drawings = {f"{name}-pattern.svg": svg_bytes(draft), f"{name}.fold": fold_bytes(draft)}
        clock.lap("pattern")
    files = dict(zip(names, threemf.result()))
    files.update(stl)
    clock.lap("3mf")
    if patterns:
        files.update(drawings)
        lo, hi = sheet_box(reg)
        files[f"{name}-guide.html"] = build_guide_html(p, name, files, side_out(report), float(hi[0] - lo[0]))
        clock.lap("pattern")
    outputs = {"3mf": threemf_names(name, flavor), "files": sorted([*files, "report.json"])}
    return replace(draft, files=files, report={**report, "outputs": outputs, "timings_s": clock.timings})


def side_out(report: dict) -> str | None:
    """The fold model's side that faces out, as a sheet's report has it (None without the pop-out model)."""
    return ((report.get("derived") or {}).get("fold") or {}).get("side_out")


def write(b: Build, out: Path | str = "out", preview: bool = False) -> list[Path]:
    """Write a build into ``OUT/NAME/``: the STLs and report.json, atomically.

    Args:
        preview: also write ``NAME-preview.png`` (needs matplotlib).

    A build whose validation failed writes only report.json (and removes the
    files an earlier build of the same name left there).
    """
    target = Path(out) / b.name
    report = report_bytes(b.report)
    extra = {}
    if preview and b.ok:
        from .export.preview import preview_png  # lazy: matplotlib, for --preview only

        extra[f"{b.name}-preview.png"] = preview_png(b)
    files = {**b.files, **extra, "report.json": report} if b.ok else {"report.json": report}
    return write_files(target, files, stale=stale_outputs(target, b.name, files))
