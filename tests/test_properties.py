"""Property-based: the build refuses exactly the designs the stated bounds
refuse (predicted on their own in ``oracle.py``), by the predicted name; every
design it accepts is valid. Bounded here; ``YOSHIFAB_HYPOTHESIS_EXAMPLES`` raises it
(the slow, nightly-style run: ``pytest -m slow``)."""

import math
import os

import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from yoshifab import ParamError, build, default_params
from yoshifab.export.stl import read_stl
from yoshifab.params import ALIASES, Params

from oracle import near_a_bound, predicted_refusal

KEYS = {f for f in Params.__dataclass_fields__} | set(ALIASES) | {"extruder", "seam_overlap_mm"}
tenths = st.integers(1, 10).map(lambda k: k / 10)

design = st.fixed_dictionaries({
    "n": st.integers(3, 6),
    "beta_deg": st.floats(20.0, 70.0),
    "length_mm": st.floats(5.0, 150.0),
    "modules": st.integers(1, 3),
    "d1_mm": st.floats(0.005, 4.0), "d2_mm": st.floats(0.005, 4.0), "d3_mm": st.floats(0.005, 2.0),
    "r1_mm": st.floats(0.005, 4.0), "r2_mm": st.floats(0.005, 4.0),
    "t1_mm": tenths, "t2_mm": tenths, "t3_mm": tenths.filter(lambda t: t > 0.2),
    "chord_tol_mm": st.floats(1e-3, 0.2),
    "allow_non_metastable": st.booleans(),
})


def _check(overrides):
    predicted = predicted_refusal(overrides)
    try:
        b = build(default_params(**overrides))
    except ParamError as exc:
        assert exc.name.split(".")[-1] in KEYS, exc.name
        assert "fix:" in str(exc)
        assert predicted is not None or near_a_bound(overrides), f"refused for {exc.name}, no bound says so: {exc}"
        return "refused"
    assert predicted is None or near_a_bound(overrides), f"built, but {predicted} breaks a stated bound"
    fails = [f for f in b.findings if f.severity.value == "fail"]
    if fails and all(f.check == "printability.fold" for f in fails):
        # The design's nylon interpenetrates in the folded state (the strip-hinge model): built and
        # checked, refused by its fold check with the fix, and no files; the stated bounds do not say this.
        assert all("fix:" in f.message for f in fails) and not any(n.endswith((".stl", ".3mf")) for n in b.files)
        return "folds clash"
    assert b.ok, fails
    p = b.params
    for k in ("tpu", "nylon"):
        v, t = read_stl(b.files[f"{b.name}-{k}.stl"])
        mesh = trimesh.Trimesh(v, t, process=False)
        assert mesh.is_watertight and mesh.is_winding_consistent
        assert mesh.volume == pytest.approx(b.solids[k].volume, rel=1e-6)
    # The design's widths survive: facets at kinematic size, and grooves between them.
    w = p.length_mm / 2 * math.tan(math.radians(p.beta_deg))
    assert b.pattern.w == pytest.approx(w)
    facets = [g for g in b.regions.module["nylon"].geoms if len(g.exterior.coords) == 4] \
        if b.regions.module["nylon"].geom_type == "MultiPolygon" else []
    for g in facets:
        assert g.area == pytest.approx(p.length_mm * w / 2, rel=1e-6)
    gaps = [np.min([a.distance(c) for c in facets if c is not a]) for a in facets[:4]] if len(facets) > 1 else []
    for gap in gaps:
        assert gap == pytest.approx(min(b.pattern.g1, b.pattern.g2), abs=1e-5) or gap >= min(b.pattern.g1, b.pattern.g2)
    return "built"


@settings(max_examples=int(os.environ.get("YOSHIFAB_HYPOTHESIS_EXAMPLES", "25")), deadline=None,
          suppress_health_check=[HealthCheck.too_slow], derandomize=True)
@given(design)
@example({"n": 3, "beta_deg": 32.0, "length_mm": 7.0, "modules": 1, "d1_mm": 1.0, "d2_mm": 1.0, "d3_mm": 0.5,
          "r1_mm": 1.0, "r2_mm": 1.0, "t1_mm": 0.4, "t2_mm": 0.1, "t3_mm": 0.5, "chord_tol_mm": 0.125,
          "allow_non_metastable": False})  # the nightly run's find: a design whose folds clash
def test_accepted_designs_are_valid_and_refused_ones_are_named(overrides):
    _check(overrides)


@pytest.mark.slow
@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(design)
def test_property_sweep_nightly(overrides):
    _check(overrides)
