"""build(params) -> Build: parameters -> pattern -> regions -> solids -> checks.

Nothing is written here: a Build carries the bytes of every file it would
write, and :func:`write` puts them on disk.
"""

from __future__ import annotations

import math
import threading
import time
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np
import shapely

from . import checks, tol
from .bodies import Solid, joined_solid, mesh_status, overlap_volume, solid
from .bounds import check_design
from .checks import Finding, Severity
from .export.report import report_bytes
from .export.fold import fold_bytes
from .export.stl import read_back, read_stl, signed_volume, stl_bytes
from .export.svg import svg_bytes
from .export.threemf import threemf_set
from .export.write import stale_outputs, write_files
from .kinematics import folded_state
from .kinematics.clearance import clearance
from .kinematics.hinge import ORIENTATIONS, WORSE_TOL_MM, fold_report, printed_report
from .params import GOLDEN_BETA_DEG, Params
from .pattern import Pattern, Sheet, layout
from .regions import Regions, layer_stack, module_tile, plan, segments_for

__version__ = "0.1.0"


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


def _exact_tpu_volume(p: Params, pat: Pattern, r: Regions) -> tuple[float, float]:
    """How much more TPU true circles would leave than the hole polygons do,
    and the chord allowance on it (perimeter x tolerance x depth cut)."""
    holes = np.asarray(r.holes)
    radius = r.hole_sites[:, 2] / 2
    area = shapely.area(holes)
    depth = np.zeros(len(holes))
    for region, thick in ((r.outline, p.t3_mm), (r.walls_full, p.t1_mm + p.t2_mm)):
        shapely.prepare(region)
        inside = shapely.contains_properly(region, holes)  # the usual case, no overlay needed
        some = ~inside & shapely.intersects(region, holes)
        cut = np.zeros(len(holes))
        cut[inside] = area[inside]
        cut[some] = shapely.area(shapely.intersection(holes[some], region))
        depth += cut * thick / area
    shift = -float(np.sum((np.pi * radius**2 - area) * depth))
    allowance = float(np.sum(2 * np.pi * radius * p.chord_tol_mm * depth))
    return shift, allowance


class _Clock:
    """Seconds per stage, in the order the stages ran."""

    def __init__(self):
        self.timings: dict[str, float] = {}
        self._t = time.perf_counter()

    def lap(self, stage: str) -> None:
        now = time.perf_counter()
        self.timings[stage] = round(now - self._t, 6)
        self._t = now


#: What a default build writes: NAME.3mf for PrusaSlicer / Orca and NAME-cura.3mf for Cura
#: (Cura reads the PrusaSlicer flavour as one mesh on extruder 0: all TPU).
DEFAULT_FLAVORS = ("prusa", "cura")


def threemf_names(name: str, flavor: str | None) -> dict[str, str]:
    """File name -> 3MF flavour: both families by default, or just ``flavor`` as NAME.3mf."""
    if flavor is None:
        return {f"{name}.3mf": "prusa", f"{name}-cura.3mf": "cura"}
    return {f"{name}.3mf": flavor}


@dataclass
class Shared:
    """What every sheet of one design has in common, made once and copied:
    the one-module layout, its regions, and each kind of module mesh."""

    module: Pattern
    tile: dict | None = None
    variants: dict = field(default_factory=dict)
    meshes: dict = field(default_factory=dict)
    widths: dict = field(default_factory=dict)

    @classmethod
    def of(cls, p: Params) -> "Shared":
        return cls(layout(replace(p, modules=1)))


#: The regions each material's slabs are made of (which end variants change a mesh).
_MATERIAL_REGIONS = {"tpu": ("base", "walls", "top", "ply_low", "ply_high", "label"), "nylon": ("nylon", "overhang")}


def sheet_solids(p: Params, reg: Regions, method: str, meshes: dict) -> dict[str, Solid]:
    """The sheet's two solids: one mesh per kind of module, copied into place.

    A module whose end variant leaves a material's regions as they are (the
    nylon of a jointed end module, say) reuses the plain module's mesh.
    """
    ends = reg.sheet.module_ends()
    split = not reg.ply_low.is_empty or not reg.ply_high.is_empty  # every module's base in two plies
    split_top = not reg.label.is_empty  # and its cover in two layers
    out = {}
    for material, keys in _MATERIAL_REGIONS.items():
        pieces = []
        for j, e in enumerate(ends):
            v = (reg.variants or {}).get(e, reg.module)
            kind = e if any(v.get(k) is not reg.module.get(k) for k in keys) else ("plain", "plain", 0)
            key = (material, kind, method, split, split_top)
            if key not in meshes:
                meshes[key] = solid(material, layer_stack(p, v, split, split_top)[material], method)
            pieces.append((meshes[key], j * reg.module_step))
        out[material] = pieces[0][0] if len(pieces) == 1 and pieces[0][1] == 0 else joined_solid(material, pieces)
    return out


def default_sheet(p: Params) -> Sheet:
    """The whole boom as one sheet: plain ends, or solid margins."""
    end = "margin" if p.end_margin_mm > 0 else "plain"
    return Sheet(p.modules, end, end)


def build(p: Params, name: str | None = None, method: str = "stack", flavor: str | None = None,
          sheet: Sheet | None = None, shared: Shared | None = None, turned: bool = False,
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
        shared: the design's :class:`Shared` parts, when several sheets of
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
    shared = shared or Shared.of(p)  # every module is the same: checked and modelled once
    check_design(p, shared.module)
    clock.lap("layout")
    if shared.tile is None:
        shared.tile = module_tile(p, shared.module)
    reg = plan(p, pat, shared.module, sheet or default_sheet(p), shared.tile, shared.variants)
    clock.lap("regions")
    solids = sheet_solids(p, reg, method, shared.meshes)
    clock.lap("solids")
    name = name or design_name(p)
    stl = {f"{name}-{k}.stl": stl_bytes(s) for k, s in solids.items()}
    clock.lap("stl")
    sheet_report = {} if reg.sheet.plain else {"sheet": {
        "modules": reg.sheet.count, "ends": {"lower": reg.sheet.lower, "upper": reg.sheet.upper},
        "turned_on_bed": turned}}
    # The 3MF needs the solids and the parameters, not the checks' findings: it
    # is made on another thread while the solids are checked (deflate and most
    # of numpy release the GIL, so the two share the cores), and kept only if
    # the checks pass. Its stage's time is what is left to wait for after them.
    names = threemf_names(name, flavor)
    params = _params_dict(p)
    unchecked = Build(p, name, pat, reg, solids, {}, (), {"yoshifab": __version__, "name": name,
                                                         "params": params, **sheet_report}, turned)
    unwanted = threading.Event()
    threemf = _start(threemf_set, unchecked, list(names.values()), unwanted)
    findings, volumes = validate(p, pat, reg, solids, {k: stl[f"{name}-{k}.stl"] for k in solids}, shared.widths)
    clock.lap("checks")
    report = {
        "yoshifab": __version__,
        "name": name,
        "verdict": checks.verdict(findings).value,
        "params": params,
        "derived": _derived(p, pat, reg, solids, volumes),
        "findings": [f.to_dict() for f in findings],
        **sheet_report,
    }
    draft = Build(p, name, pat, reg, solids, {}, tuple(findings), report, turned)
    if not draft.ok:  # nothing but the report will be written
        unwanted.set()  # the 3MF's thread stops before its next flavour
        return replace(draft, report={**report, "timings_s": clock.timings})
    files = dict(zip(names, threemf.result()))
    files.update(stl)
    clock.lap("3mf")
    if patterns:
        files[f"{name}-pattern.svg"] = svg_bytes(draft)
        files[f"{name}.fold"] = fold_bytes(draft)
        clock.lap("pattern")
    outputs = {"3mf": threemf_names(name, flavor), "files": sorted([*files, "report.json"])}
    return replace(draft, files=files, report={**report, "outputs": outputs, "timings_s": clock.timings})


def _start(fn, *args) -> Future:
    """``fn(*args)`` on a thread of its own; its future."""
    pool = ThreadPoolExecutor(1)
    try:
        return pool.submit(fn, *args)
    finally:
        pool.shutdown(wait=False)  # the thread ends when the call does


def validate(p: Params, pat: Pattern, reg: Regions, solids: dict[str, Solid], stl: dict[str, bytes],
             widths: dict | None = None):
    """Every check of SPEC section 4: on the plan, then on the solids as read
    back from their STL bytes. The findings and the read-back volumes.
    ``widths`` keeps the width checks of shared modules (a boom's segments)."""
    findings: list[Finding] = []
    volumes = {}
    for k, data in stl.items():
        verts, tris, status, volumes[k] = _read_back(data, solids.get(k))
        findings += checks.is_closed_mesh(k, verts, tris, status, volumes[k])
    layers = reg.layers(p)
    planned = {k: sum(region.area * (z1 - z0) for z0, z1, region in v) for k, v in layers.items()}
    shift, allowance = _exact_tpu_volume(p, pat, reg)
    findings += checks.volume_matches("tpu", volumes["tpu"], planned["tpu"], planned["tpu"] + shift, allowance)
    findings += checks.volume_matches("nylon", volumes["nylon"], planned["nylon"], planned["nylon"], 0.0)
    levels = [z for v in layers.values() for z0, z1, _ in v for z in (z0, z1)]
    findings += checks.no_overlap(overlap_volume(solids["tpu"], solids["nylon"], levels))
    return findings + plan_findings(p, reg, widths), volumes


def _read_back(data: bytes, solid: Solid | None):
    """A solid's STL bytes as a slicer reads them: the mesh, manifold3d's verdict
    on it and its volume. When the bytes hold the solid's own mesh
    (``stl.read_back``), the verdict is the one manifold3d gave the solid when it
    was built (the same triangles on the same vertices) and the volume is the
    float32 mesh's; otherwise the bytes are read and handed to manifold3d again."""
    same = None if solid is None or solid.manifold is None else read_back(data, solid)
    if same is not None:
        verts, tris = same
        return verts, tris, solid.manifold.status().name, signed_volume(verts, tris)
    verts, tris = read_stl(data)
    return (verts, tris, *mesh_status(verts, tris))


def plan_findings(p: Params, reg: Regions, widths: dict | None = None) -> list[Finding]:
    """The checks that need no solids: layers, widths, bed, overhang, design, fold clearance."""
    jointed = not reg.ply_low.is_empty or not reg.ply_high.is_empty
    findings = checks.layer_multiples(p, ("joint_step_mm",) if jointed else ())
    nozzle = p.printer.nozzle_mm
    one = reg.module  # widths are checked on one module: the others are its copies
    memo = {} if widths is None else widths

    def thin(layer, region):
        key = (layer, id(region), nozzle)
        if key not in memo:
            memo[key] = (region, checks.thin_features(layer, region, nozzle))  # keeps the region alive
        return memo[key][1]

    for layer in ("base", "walls", "nylon", "top"):
        findings += thin(layer, one[layer])
    for (lo, hi, _), v in (reg.variants or {}).items():  # and on each end module that differs
        for layer in ("base_low", "base_high", "walls", "top_label"):  # what each slab prints
            if layer in v and v[layer] is not one.get(layer) and not v[layer].is_empty:
                findings += thin(f"{layer} ({lo}/{hi} module)", v[layer])
    if ("channels", id(one), nozzle) not in memo:
        channels = shapely.set_precision(one["strip"].difference(shapely.union(one["walls_full"], one["cover"])),
                                         tol.GRID_MM)
        memo[("channels", id(one), nozzle)] = (one, checks.thin_features("channels", channels, nozzle))
    findings += memo[("channels", id(one), nozzle)][1]
    lo, hi = sheet_box(reg)
    findings += checks.bed_fit(p, tuple(hi - lo))
    findings += checks.overhang(reg.overhang.area)
    if jointed:
        findings += joint_findings(p, reg)
    return findings + design_findings(p)


def seam_weld_per_mm(reg: Regions) -> float:
    """The seam's weld area per mm of seam: the fingers beyond the strip
    (both edges), per module height, mm^2/mm."""
    one = reg.module
    height = reg.module_step / tol.GRID_SCALE
    return (one["outline"].area - one["strip"].area) / height


def joint_findings(p: Params, reg: Regions) -> list[Finding]:
    """Each joint end's weld area against the seam's per unit length, and the
    lap's unsupported area (the female end's upper ply, over the bed)."""
    C = reg.module["strip"].bounds[2]
    need = seam_weld_per_mm(reg) * C
    out = []
    for end, ply in (("male end", reg.ply_low), ("female end", reg.ply_high)):
        if ply.is_empty:
            continue
        ok = ply.area >= need
        out.append(Finding("joint.weld_area", end, float(ply.area), float(need), Severity.PASS if ok else Severity.FAIL,
                           f"{ply.area:.1f} mm^2 of lap across the {C:.1f} mm joint; the seam welds "
                           f"{need / C:.3f} mm^2 per mm" + ("" if ok else f": give joint_lap_mm >= "
                                                            f"{p.joint_lap_mm * need / ply.area:.3g}")))
    if not reg.ply_high.is_empty:
        out.append(Finding("printability.overhang", "joint lap", float(reg.ply_high.area), 0.0, Severity.INFO,
                           f"{reg.ply_high.area:.1f} mm^2 of the lap's upper ply (with the walls and facets on it) "
                           f"is printed {p.t3_mm - p.joint_step_mm:g} mm above the bed (unsupported)"))
    return out


def design_findings(p: Params) -> list[Finding]:
    """Meta-stability and fold clearance: what the design itself says."""
    findings = []
    if p.n != 3:
        findings.append(Finding("design.metastable", "beta_deg", p.beta_deg, GOLDEN_BETA_DEG, Severity.INFO,
                                f"the paper proves meta-stability for n = 3 only; n = {p.n} is built as a "
                                "generalized Yoshimura"))
    elif p.beta_deg < GOLDEN_BETA_DEG:
        findings.append(Finding("design.metastable", "beta_deg", p.beta_deg, GOLDEN_BETA_DEG, Severity.WARN,
                                "below the Golden Ratio bound: built on request, not meta-stable"))
    return findings + _fold_findings(p)


def sheet_box(reg: Regions) -> tuple[np.ndarray, np.ndarray]:
    """Plan (x, y) bounding box of the sheet: base, nylon and cover."""
    b = np.array([g.bounds for g in (reg.outline, reg.nylon, reg.cover) if not g.is_empty])
    return b[:, :2].min(0), b[:, 2:].max(0)


def _fold_findings(p: Params) -> list[Finding]:
    """What the strip-hinge model says of the folds (``kinematics/hinge.py``):
    which side faces out, the pop-out states against the printed sample's,
    wall squash and hinge strain."""
    if p.n != 3 or p.beta_deg < GOLDEN_BETA_DEG:
        return [Finding("printability.fold_clearance", "all states", 0.0, 0.0, Severity.INFO,
                        "fold clearance needs the pop-out model: n = 3 and beta at or above the Golden Ratio")]
    r = _fold_report(p)
    printed = printed_report()
    out, (a, b) = [], ORIENTATIONS
    if r.side_out is None:
        worst = {o: min(r.folds[o]["000"].items(), key=lambda kv: kv[1].nylon_clearance_mm) for o in ORIENTATIONS}
        text = "; ".join(f"{o}: {k} creases at {f.fold_deg:.1f} deg overlap by {-f.nylon_clearance_mm:.3f} mm"
                         for o, (k, f) in worst.items())
        return [Finding("printability.fold", "folded state 000", r.margin_mm, 0.0, Severity.FAIL,
                        f"the nylon panels interpenetrate in the folded state either way out ({text}); fix: wider "
                        "d1/d2, thinner t1, or narrower walls d3")]
    other = b if r.side_out == a else a
    side = (f"fold it with the {r.side_out} the tube: in the folded state 000 the nylon clears by "
            f"{r.folded[r.side_out]:.3f} mm; ")
    side += (f"with the {other} it would overlap by {-r.folded[other]:.3f} mm" if r.folded[other] < 0
             else f"with the {other} it clears by {r.folded[other]:.3f} mm too")
    out.append(Finding("printability.fold_side", r.side_out, r.folded[r.side_out], 0.0, Severity.INFO, side))
    worse = []
    for s, kinds in r.folds[r.side_out].items():
        if s == "000":
            continue
        for k, f in kinds.items():
            ref = printed.folds["nylon outside"][s][k].nylon_clearance_mm
            if f.nylon_clearance_mm < min(ref, 0.0) - WORSE_TOL_MM:
                worse.append((s, k, f, ref))
    if worse:
        s, k, f, ref = min(worse, key=lambda w: w[2].nylon_clearance_mm - w[3])
        out.append(Finding("printability.fold_popout", f"states {', '.join(sorted({w[0] for w in worse}))}",
                           f.nylon_clearance_mm, ref, Severity.WARN,
                           f"worse than the printed sample: e.g. state {s} folds its {k} creases to {f.fold_deg:.0f} deg "
                           f"and their nylon overlaps by {-f.nylon_clearance_mm:.3f} mm where the printed sample's "
                           f"overlapped by {max(-ref, 0):.3f} mm (and reached its states: TPU gives); more than "
                           f"{WORSE_TOL_MM:g} mm worse; fix: wider d1/d2 or thinner t1"))
    else:
        out.append(Finding("printability.fold_popout", "pop-out states", 0.0, 0.0, Severity.INFO,
                           "every pop-out fold is no worse than the printed sample's, which reached its states: "
                           "as printed and working"))
    squash = max((f for ks in r.folds[r.side_out].values() for f in ks.values()), key=lambda f: f.wall_squash_fraction)
    out.append(Finding("printability.wall_squash", r.side_out, squash.wall_squash_fraction, 1.0,
                       Severity.INFO if squash.wall_squash_fraction <= 1.0 else Severity.WARN,
                       f"the TPU walls give at most {squash.wall_squash_mm:.3f} mm ({squash.wall_squash_fraction:.0%} "
                       f"of their {2 * p.d3_mm:g} mm)"))
    limit = p.tpu.elongation_at_break / p.hinge_safety_factor
    strain = max(v for ks in r.strain.values() for v in ks.values())
    out.append(Finding("printability.hinge_strain", "base strip", strain, limit,
                       Severity.INFO if strain <= limit else Severity.WARN,
                       f"the bent base strip stretches {strain:.0%} at its surface at most, against "
                       f"{p.tpu.name}'s {p.tpu.elongation_at_break:.0%} elongation at break / safety "
                       f"{p.hinge_safety_factor:g} = {limit:.0%}"))
    return out


def _fold_report(p: Params):
    return fold_report(p.beta_deg, p.d1_mm, p.d2_mm, p.d3_mm, p.t1_mm, p.t2_mm, p.t3_mm)


def _derived(p: Params, pat: Pattern, reg: Regions, solids: dict[str, Solid], volumes: dict[str, float]) -> dict:
    """The report's derived geometry: the numbers a designer reads first."""
    fold = folded_state(p.n, p.beta_deg)
    lo, hi = sheet_box(reg)
    density = {"tpu": p.tpu.density_g_cm3, "nylon": p.nylon.density_g_cm3}
    return {
        "facet_height_w_mm": pat.w, "groove_g1_mm": pat.g1, "groove_g2_mm": pat.g2,
        "row_pitch_mm": pat.pitch, "column_period_mm": pat.period,
        "circumference_mm": pat.circumference, "base_height_mm": pat.height,
        "sheet_size_mm": [float(hi[0] - lo[0]), float(hi[1] - lo[1]), p.top_mm],
        "sheet_origin_mm": [float(lo[0]), float(lo[1]), 0.0],
        "facets": int(len(pat.facets)), **_hole_counts(pat, reg), "hole_pair_spacing_mm": 2 * pat.hole_offset,
        "hole_segments": {"r1": segments_for(p.r1_mm, p.chord_tol_mm), "r2": segments_for(p.r2_mm, p.chord_tol_mm)},
        "folded_theta_deg": math.degrees(fold.theta_rad),
        "folded_height_per_module_mm": fold.height_over_L * p.length_mm,
        "folded_height_per_module_over_L": fold.height_over_L,
        "folded_length_mm": p.modules * fold.height_over_L * p.length_mm,
        "deployed_length_mm": deployed_length_mm(p),
        "plan_area_mm2": {"base": reg.base.area, "walls": reg.walls.area, "nylon": reg.nylon.area,
                          "overhang": reg.overhang.area, "cover": reg.cover.area},
        "volume_mm3": volumes,
        "mass_g": {k: volumes[k] * density[k] / 1000 for k in volumes},
        "triangles": {k: int(len(s.triangles)) for k, s in solids.items()},
        "fold": _fold_table(p),
    }


def _hole_counts(pat: Pattern, reg: Regions) -> dict[str, int]:
    """Relief holes (whole circles in the base) and edge notches (half-round,
    at a plain sheet end): on a sheet with joint or margin ends, counted on
    the base itself."""
    if reg.sheet.plain:
        return {"relief_holes": int(len(pat.holes)), "edge_notches": int(len(pat.edge_holes))}
    interior = int(np.sum(shapely.get_num_interior_rings(shapely.get_parts(reg.base))))
    return {"relief_holes": interior, "edge_notches": int(len(reg.hole_sites)) - interior}


def deployed_length_mm(p: Params) -> float | None:
    """The boom's length with every module in state 111 (all rhombi popped out,
    straight): ``modules x d111 x L`` from Table 1. Only where the pop-out
    model holds (n = 3, beta at or above the Golden Ratio bound)."""
    if p.n != 3 or p.beta_deg < GOLDEN_BETA_DEG:
        return None
    from .kinematics import table1

    return p.modules * table1(p.beta_deg)["111"].d_over_L * p.length_mm


def _fold_table(p: Params) -> dict | None:
    """The strip model's figures (side out, margin, per orientation, state and
    crease kind) beside the old pin figures, which are no longer findings."""
    if p.n != 3 or p.beta_deg < GOLDEN_BETA_DEG:
        return None
    r = _fold_report(p)
    return {"side_out": r.side_out, "fold_margin_mm": r.margin_mm,
            "strip_model": {o: {s: {k: asdict(f) for k, f in ks.items()} for s, ks in r.folds[o].items()}
                            for o in ORIENTATIONS},
            "hinge_strain": r.strain, "pin_model": _clearance_table(p)}


def _clearance_table(p: Params) -> dict | None:
    if p.n != 3 or p.beta_deg < GOLDEN_BETA_DEG:
        return None
    return {c.orientation: {"limit_deg": c.limit_deg, "closing_fold_deg": c.worst_deg,
                            "unreachable": list(c.unreachable)}
            for c in clearance(p.beta_deg, p.d1_mm, p.d2_mm, p.t1_mm + p.t2_mm)}


def _params_dict(p: Params) -> dict:
    d = asdict(p)
    d["beta_is_golden"] = p.beta_deg == GOLDEN_BETA_DEG
    return d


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
        from .export.preview import preview_png

        extra[f"{b.name}-preview.png"] = preview_png(b)
    files = {**b.files, **extra, "report.json": report} if b.ok else {"report.json": report}
    return write_files(target, files, stale=stale_outputs(target, b.name, files))
