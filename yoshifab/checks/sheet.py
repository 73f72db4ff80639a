"""The checks of one sheet (SPEC section 4): on its regions, then on its solids
as a slicer reads them back from their STL bytes.

:func:`validate` composes every finding of a sheet; the single rules are in
``rules.py``, what the design says in ``design.py``.
"""

from __future__ import annotations

import numpy as np
import shapely

from .. import tol
from ..bodies import Solid, mesh_status, overlap_volume
from ..export.stl import read_back, read_stl, signed_volume
from ..params import Params
from ..pattern import Pattern
from ..regions import Regions, sheet_box
from . import rules
from .design import design_findings
from .labels import label_findings
from .rules import Finding, Severity

def exact_tpu_volume(p: Params, pat: Pattern, r: Regions) -> tuple[float, float]:
    """How much more TPU true circles would leave than the hole polygons do,
    and the chord allowance on it (perimeter x tolerance x depth cut)."""
    holes = np.asarray(r.holes)
    radius = r.hole_sites[:, 2] / 2
    area = shapely.area(holes)
    depth = np.zeros(len(holes))
    # (The regions unprepared: 1 ms more at 36 modules, and they stay as they were while the plan's
    # checks read them on another thread: pipeline.build.)
    for region, thick in ((r.outline, p.t3_mm), (r.walls_full, p.t1_mm + p.t2_mm)):
        inside = shapely.contains_properly(region, holes)  # the usual case, no overlay needed
        some = ~inside & shapely.intersects(region, holes)
        cut = np.zeros(len(holes))
        cut[inside] = area[inside]
        cut[some] = shapely.area(shapely.intersection(holes[some], region))
        depth += cut * thick / area
    shift = -float(np.sum((np.pi * radius**2 - area) * depth))
    allowance = float(np.sum(2 * np.pi * radius * p.chord_tol_mm * depth))
    return shift, allowance


def validate(p: Params, pat: Pattern, reg: Regions, solids: dict[str, Solid], stl: dict[str, bytes],
             widths: dict | None = None, plan=None):
    """Every check of SPEC section 4: on the plan, then on the solids as read
    back from their STL bytes. The findings and the read-back volumes.
    ``widths`` keeps the width checks of shared modules (a boom's segments);
    ``plan``: a call that gives :func:`sheet_findings`' list, when the caller
    makes it elsewhere (a thread's result, asked for after the solids' checks)."""
    findings: list[Finding] = []
    volumes = {}
    for k, data in stl.items():
        verts, tris, status, volumes[k] = _read_back(data, solids.get(k))
        findings += rules.is_closed_mesh(k, verts, tris, status, volumes[k])
    layers = reg.layers(p)
    planned = {k: sum(region.area * (z1 - z0) for z0, z1, region in v) for k, v in layers.items()}
    shift, allowance = exact_tpu_volume(p, pat, reg)
    findings += rules.volume_matches("tpu", volumes["tpu"], planned["tpu"], planned["tpu"] + shift, allowance)
    findings += rules.volume_matches("nylon", volumes["nylon"], planned["nylon"], planned["nylon"], 0.0)
    levels = [z for v in layers.values() for z0, z1, _ in v for z in (z0, z1)]
    findings += rules.no_overlap(overlap_volume(solids["tpu"], solids["nylon"], levels))
    return findings + (sheet_findings(p, reg, widths) if plan is None else plan()), volumes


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


def sheet_findings(p: Params, reg: Regions, widths: dict | None = None) -> list[Finding]:
    """The checks that need no solids: layers, widths, bed, overhang, design, fold clearance."""
    jointed = not reg.ply_low.is_empty or not reg.ply_high.is_empty
    findings = rules.layer_multiples(p, ("joint_step_mm",) if jointed else ())
    nozzle = p.printer.nozzle_mm
    one = reg.module  # widths are checked on one module: the others are its copies
    memo = {} if widths is None else widths

    def thin(layer, region):
        key = (layer, id(region), nozzle)
        if key not in memo:
            memo[key] = (region, rules.thin_features(layer, region, nozzle))  # keeps the region alive
        return memo[key][1]

    for layer in ("base", "walls", "nylon", "top"):
        findings += thin(layer, one[layer])
    for (lo, hi, seg, _), v in (reg.variants or {}).items():  # and on each end module that differs
        # A module that differs only by its rhombus labels is checked by label_findings, near its labels.
        layers = ("base_low", "base_high", "walls", "top_label") if (lo, hi, seg) != ("plain", "plain", 0) else ()
        for layer in layers:  # what each slab prints
            if layer in v and v[layer] is not one.get(layer) and not v[layer].is_empty:
                findings += thin(f"{layer} ({lo}/{hi} module)", v[layer])
    findings += label_findings(p, reg)
    if ("channels", id(one), nozzle) not in memo:
        channels = shapely.set_precision(one["strip"].difference(shapely.union(one["walls_full"], one["cover"])),
                                         tol.GRID_MM)
        memo[("channels", id(one), nozzle)] = (one, rules.thin_features("channels", channels, nozzle))
    findings += memo[("channels", id(one), nozzle)][1]
    lo, hi = sheet_box(reg)
    findings += rules.bed_fit(p, tuple(hi - lo))
    findings += rules.overhang(reg.overhang.area)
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
