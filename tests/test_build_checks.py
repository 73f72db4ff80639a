"""Each check the build runs is fed a case that must trigger it, through the
pipeline's own validation (``pipeline.validate`` / ``pipeline.build``): deleting a
check from the pipeline fails here."""

from dataclasses import replace

import numpy as np
import pytest

from yoshifab import build, default_params
from yoshifab.bodies import Solid
from yoshifab.export.stl import read_stl, stl_bytes
from yoshifab.pipeline import validate


@pytest.fixture(scope="module")
def one():
    """A valid one-module build, and its STL bytes by material."""
    b = build(default_params(modules=1))
    return b, {k: stl_bytes(s) for k, s in b.solids.items()}


def _findings(b, solids=None, stl=None):
    findings, _ = validate(b.params, b.pattern, b.regions, solids or b.solids, stl)
    return findings


def _bad(findings, check):
    return [f for f in findings if f.check == check and f.severity.value in ("warn", "fail")]


def test_the_valid_build_triggers_none_of_them(one):
    b, stl = one
    found = _findings(b, stl=stl)
    checks = {f.check for f in found}
    assert {"manifold.closed", "manifold.volume", "manifold.degenerate", "volume.plan", "volume.analytic",
            "bodies.overlap", "thickness.layers", "thickness.features", "printability.bed",
            "printability.overhang"} <= checks
    assert not [f for f in found if f.severity.value == "fail"]


def test_an_open_mesh_fails_closedness(one):
    b, stl = one
    v, t = read_stl(stl["tpu"])
    broken = stl_bytes(Solid("tpu", v, t[1:], 0.0, None))  # one triangle gone: a hole in the surface
    bad = _bad(_findings(b, stl={**stl, "tpu": broken}), "manifold.closed")
    assert [f.severity.value for f in bad] == ["fail"] and bad[0].where.startswith("tpu at ")


def test_a_scaled_mesh_fails_the_volume_checks(one):
    b, stl = one
    v, t = read_stl(stl["nylon"])
    grown = stl_bytes(Solid("nylon", v * (1.0, 1.0, 1.01), t, 0.0, None))  # 1 % taller than its plan
    assert {f.check for f in _findings(b, stl={**stl, "nylon": grown}) if f.severity.value == "fail"} \
        >= {"volume.plan", "volume.analytic"}


def test_a_zero_area_triangle_is_degenerate(one):
    b, stl = one
    v, t = read_stl(stl["tpu"])
    t = np.vstack([t, [t[0, 0], t[0, 0], t[0, 1]]])
    bad = _bad(_findings(b, stl={**stl, "tpu": stl_bytes(Solid("tpu", v, t, 0.0, None))}), "manifold.degenerate")
    assert bad and bad[0].value == 1


def test_sunk_nylon_fails_the_overlap_check(one):
    b, stl = one
    ny = b.solids["nylon"]
    sunk = replace(ny, vertices=ny.vertices - (0, 0, 0.3), manifold=ny.manifold.translate((0.0, 0.0, -0.3)))
    bad = _bad(_findings(b, solids={**b.solids, "nylon": sunk}, stl=stl), "bodies.overlap")
    assert bad and bad[0].value > 100  # mm^3 shared


@pytest.mark.parametrize("overrides,check,where", [
    ({"d3": 0.25}, "thickness.features", "walls"),            # a wall thinner than the 0.4 mm nozzle
    ({"d2": 0.3}, "thickness.features", "channels"),          # a horizontal channel thinner than it
    ({"t1": 0.65}, "thickness.layers", "t1_mm"),              # not a whole number of 0.1 mm layers
    ({"modules": 12}, "printability.bed", "sheet"),           # longer than the 330 x 240 bed
])
def test_a_design_that_breaks_a_plan_check(overrides, check, where):
    b = build(default_params(modules=overrides.pop("modules", 1), **overrides))
    bad = _bad(b.findings, check)
    assert any(f.where.startswith(where) for f in bad), [f for f in b.findings if f.check == check]
