"""Every file a user opens, read back by a real reader: lib3mf for the 3MF,
XML for the SVG, JSON for the FOLD (PrusaSlicer's own reading is in
test_slicer.py)."""

import json
import math
import xml.etree.ElementTree as ET
import zipfile

import lib3mf
import numpy as np
import pytest

from yoshifab import build, default_params
from yoshifab.export.threemf import FLAVORS, _triangles_xml, _vertices_xml, threemf_bytes, threemf_set
from yoshifab.kinematics.folded import folded_positions


def _read_3mf(path):
    wrapper = lib3mf.get_wrapper()
    model = wrapper.CreateModel()
    reader = model.QueryReader("3mf")
    reader.SetStrictModeActive(True)
    reader.ReadFromFile(str(path))
    return model, [reader.GetWarning(i) for i in range(reader.GetWarningCount())]


def _objects(model):
    it, out = model.GetObjects(), []
    while it.MoveNext():
        out.append(it.GetCurrentObject())
    return out


@pytest.mark.parametrize("flavor", FLAVORS)
def test_3mf_reads_with_lib3mf_strict_and_no_warnings(default_build, tmp_path, flavor):
    path = tmp_path / f"x-{flavor}.3mf"
    path.write_bytes(threemf_bytes(default_build, flavor))
    model, warnings = _read_3mf(path)
    assert warnings == []
    assert model.GetUnit() == lib3mf.ModelUnit.MilliMeter
    objs = _objects(model)
    meshes = [o for o in objs if o.IsMeshObject()]
    tpu, nylon = default_build.solids["tpu"], default_build.solids["nylon"]
    if flavor == "prusa":
        assert len(objs) == 1 and len(meshes) == 1
        m = model.GetMeshObjectByID(meshes[0].GetResourceID())
        assert m.GetTriangleCount() == len(tpu.triangles) + len(nylon.triangles)
        assert m.GetVertexCount() == len(tpu.vertices) + len(nylon.vertices)
        # Each part is one contiguous block with its own base material.
        ids = list(model.GetBaseMaterialGroupByID(m.GetTriangleProperties(0).ResourceID).GetAllPropertyIDs())
        props = [m.GetTriangleProperties(i).PropertyIDs[0] for i in (0, len(tpu.triangles) - 1, len(tpu.triangles),
                                                                     m.GetTriangleCount() - 1)]
        assert props == [ids[0], ids[0], ids[1], ids[1]]
    else:
        comps = [o for o in objs if o.IsComponentsObject()]
        assert len(meshes) == 2 and len(comps) == 1
        counts = sorted(model.GetMeshObjectByID(o.GetResourceID()).GetTriangleCount() for o in meshes)
        assert counts == sorted([len(tpu.triangles), len(nylon.triangles)])
    groups = model.GetBaseMaterialGroups()
    assert groups.MoveNext()
    g = groups.GetCurrentBaseMaterialGroup()
    names = [g.GetName(i) for i in g.GetAllPropertyIDs()]
    assert names == [default_build.params.tpu.name, default_build.params.nylon.name]
    # The design travels with the file.
    meta = model.GetMetaDataGroup()
    found = {meta.GetMetaData(i).GetName(): meta.GetMetaData(i).GetValue() for i in range(meta.GetMetaDataCount())}
    design = json.loads(found["design"])
    assert design["beta_deg"] == pytest.approx(default_build.params.beta_deg)


def test_prusa_model_config_names_parts_and_extruders(default_build, tmp_path):
    data = threemf_bytes(default_build, "prusa")
    with zipfile.ZipFile(__import__("io").BytesIO(data)) as z:
        names = z.namelist()
        cfg = ET.fromstring(z.read("Metadata/Slic3r_PE_model.config"))
        model = z.read("3D/3dmodel.model").decode()
    assert "Metadata/Slic3r_PE.config" not in names  # would replace the user's presets
    assert 'name="slic3rpe:Version3mf">1<' in model
    vols = cfg.findall("./object/volume")
    n_tpu = len(default_build.solids["tpu"].triangles)
    n_all = n_tpu + len(default_build.solids["nylon"].triangles)
    assert [(int(v.get("firstid")), int(v.get("lastid"))) for v in vols] == [(0, n_tpu - 1), (n_tpu, n_all - 1)]
    meta = [{m.get("key"): m.get("value") for m in v.findall("metadata")} for v in vols]
    assert [m["extruder"] for m in meta] == ["1", "2"] and {m["volume_type"] for m in meta} == {"ModelPart"}
    obj_meta = {m.get("key"): m.get("value") for m in cfg.findall("./object/metadata")}
    assert obj_meta["layer_height"] == "0.1"


def test_3mf_is_deterministic_and_centred_on_the_bed(default_build):
    a = threemf_bytes(default_build)
    assert a == threemf_bytes(build(default_params()))
    with zipfile.ZipFile(__import__("io").BytesIO(a)) as z:
        root = ET.fromstring(z.read("3D/3dmodel.model"))
    ns = {"m": "http://schemas.microsoft.com/3dmanufacturing/core/2015/02"}
    t = [float(v) for v in root.find("m:build/m:item", ns).get("transform").split()]
    verts = np.array([[float(v.get(k)) for k in "xyz"] for v in root.iterfind(".//m:vertex", ns)])
    placed = verts[:, :2] + t[9:11]
    centre = (placed.min(0) + placed.max(0)) / 2
    assert centre == pytest.approx([165.0, 120.0], abs=1e-5)


# ----- SVG -----

def test_svg_is_one_to_one_and_creases_measure_true(default_build):
    from yoshifab.export.svg import svg_bytes

    root = ET.fromstring(svg_bytes(default_build))
    ns = {"s": "http://www.w3.org/2000/svg"}
    vb = [float(v) for v in root.get("viewBox").split()]
    assert root.get("width") == f"{vb[2]:.4f}mm" and root.get("height") == f"{vb[3]:.4f}mm"
    pat = default_build.pattern

    def length(el):
        return math.dist((float(el.get("x1")), float(el.get("y1"))), (float(el.get("x2")), float(el.get("y2"))))

    valleys = root.findall("s:line[@class='valley']", ns)
    mountains = root.findall("s:line[@class='mountain']", ns)
    assert len(valleys) == 2 * default_build.params.modules - 1
    assert all(length(v) == pytest.approx(pat.circumference, abs=1e-3) for v in valleys)
    full = pat.pitch / math.sin(math.radians(default_build.params.beta_deg))
    lengths = sorted(length(m) for m in mountains)
    assert lengths[-1] == pytest.approx(full, abs=1e-3)
    # Every inclined groove is there once: 2n per row, split in two where it wraps.
    assert sum(lengths) == pytest.approx(2 * default_build.params.n * 6 * full, rel=1e-6)
    holes = root.findall("s:circle", ns)
    assert len(holes) == len(pat.holes) + len(pat.edge_holes)
    assert {round(2 * float(h.get("r")), 4) for h in holes} == {1.5, 1.0}
    assert root.find("s:line[@class='scale']", ns) is not None


# ----- FOLD -----

@pytest.mark.parametrize("overrides", [{}, {"beta_deg": 45.0}, {"n": 4, "modules": 2}, {"n": 6, "modules": 1}])
def test_fold_file(overrides):
    from yoshifab.export.fold import fold_bytes

    b = build(default_params(**overrides))
    d = json.loads(fold_bytes(b))
    assert d["file_spec"] == 1.1 and d["frame_unit"] == "mm"
    xy = np.array(d["vertices_coords"])
    ev = np.array(d["edges_vertices"])
    fv = np.array(d["faces_vertices"])
    V, E, F = len(xy), len(ev), len(fv)
    assert V - E + F == 1  # a disc
    n, m = b.params.n, b.params.modules
    assert F == 2 * m * (2 * n + 1)
    tri = xy[fv]
    area = 0.5 * ((tri[:, 1, 0] - tri[:, 0, 0]) * (tri[:, 2, 1] - tri[:, 0, 1])
                  - (tri[:, 1, 1] - tri[:, 0, 1]) * (tri[:, 2, 0] - tri[:, 0, 0]))
    assert np.all(area > 0)  # counter-clockwise
    assert area.sum() == pytest.approx(n * b.params.length_mm * 2 * m * b.pattern.w, rel=1e-6)  # 6-decimal coords
    angles = np.array(d["edges_foldAngle"])
    assign = np.array(d["edges_assignment"])
    assert np.all(angles[assign == "V"] > 0) and np.all(angles[assign == "M"] < 0)
    assert np.all(angles[assign == "B"] == 0)
    # Horizontal creases: each facet leans theta off the ring plane, so the
    # valley closes to 2 theta (paper eq. 3).
    theta = b.report["derived"]["folded_theta_deg"]
    assert np.allclose(angles[assign == "V"], 180 - 2 * theta, atol=1e-5)
    # The folded state is rigid: every edge keeps its length.
    line = np.rint(xy[:, 1] / b.pattern.w).astype(int)
    p3 = folded_positions(n, b.params.beta_deg, b.params.length_mm, xy[:, 0], line)
    l2 = np.linalg.norm(xy[ev[:, 1]] - xy[ev[:, 0]], axis=1)
    l3 = np.linalg.norm(p3[ev[:, 1]] - p3[ev[:, 0]], axis=1)
    assert np.allclose(l2, l3, rtol=1e-6)


def test_xml_numbers_are_the_values_to_half_their_last_digit():
    """The 3MF's numbers are formatted as arrays: each coordinate is its value to
    half a micron (as %.6f), no -0; indices are exactly %d."""
    import re

    rng = np.random.default_rng(7)
    v = np.concatenate([rng.uniform(-4000, 4000, (3000, 3)), rng.uniform(-1, 1, (1000, 3)) * 1e-6,
                        rng.integers(-9, 9, (100, 3)).astype(float), [[0.0, -0.0, 999_999.9999996]]])
    text = _vertices_xml(v).decode()
    numbers = re.findall(r'[xyz]="([^"]*)"', text)
    assert len(numbers) == v.size and text.count("<vertex ") == len(v)
    assert all(re.fullmatch(r"-?(0|[1-9][0-9]*)\.[0-9]{6}", n) for n in numbers)
    assert "-0.000000" not in numbers
    back = np.array(numbers, float).reshape(v.shape)
    assert np.abs(back - v).max() <= 5e-7 + 1e-9
    same = np.mean([n == f"{x:.6f}" for n, x in zip(numbers, v.ravel()) if abs(x) >= 5e-7])
    assert same > 0.999  # all but values within a rounding of a tie
    t = rng.integers(0, 10**7, (5000, 3))
    assert _triangles_xml(t, 1).decode() == "".join(
        f'<triangle v1="{a}" v2="{b}" v3="{c}" pid="1" p1="1"/>' for a, b, c in t)


def test_the_flavours_made_side_by_side_are_the_flavours_made_one_by_one(default_build):
    assert threemf_set(default_build, list(FLAVORS)) == [threemf_bytes(default_build, f) for f in FLAVORS]


def test_an_unwanted_3mf_is_not_made(default_build):
    """A build whose checks failed sets the event: the 3MF's thread makes no flavour."""
    import threading

    unwanted = threading.Event()
    unwanted.set()
    assert threemf_set(default_build, list(FLAVORS), unwanted) is None
    assert threemf_set(default_build, ["prusa"], threading.Event()) == [threemf_bytes(default_build, "prusa")]
