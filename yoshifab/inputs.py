"""The boundary: every file yoshifab reads from a user passes through here.

Each reader checks what it reads and raises :class:`InputError` (a
``ParamError``: the CLI answers exit 2 and one line) naming the file, the
place in it and a fix, so the stages behind it can trust what they are given.

Limits (what a file may cost before it is refused):

* a print file: at most ``MAX_FILE_BYTES`` on disk;
* a 3MF (a zip): at most ``MAX_MEMBERS`` members, none with a path outside
  the archive, none larger than ``MAX_MEMBER_BYTES`` uncompressed (declared
  or actually read) nor more than ``MAX_RATIO`` times its compressed size
  (zip bombs), ``MAX_TOTAL_BYTES`` uncompressed in all;
* XML (lxml, hardened: ``resolve_entities=False``, ``no_network=True``,
  ``load_dtd=False``, no huge trees) with no DTD at all: a document type
  declaration is refused, so no entity is ever expanded;
* meshes: finite coordinates within ``MAX_COORD_MM``, triangle indices in
  range, at least one and at most ``MAX_TRIANGLES`` triangles; an STL's
  triangle count must match its size.
"""

from __future__ import annotations

import io
import math
import re
import struct
import zipfile
import zlib
from pathlib import Path

import numpy as np

from .errors import ParamError

MAX_FILE_BYTES = 512 << 20        # 512 MiB on disk (4M triangles of binary STL are 200 MB)
MAX_MEMBERS = 1000
MAX_MEMBER_BYTES = 1 << 30        # 1 GiB uncompressed per member
MAX_TOTAL_BYTES = 2 << 30         # 2 GiB uncompressed in all
MAX_RATIO = 200                   # uncompressed / compressed, for members over 1 MiB
MAX_COORD_MM = 1e6                # a kilometre: anything larger is not a print
MAX_TRIANGLES = 4_000_000         # per file: a 1M-triangle STL checks in ~10 s at ~0.8 GB

CORE_NS = "http://schemas.microsoft.com/3dmanufacturing/core/2015/02"
UNITS = {"micron": 1e-3, "millimeter": 1.0, "centimeter": 10.0, "inch": 25.4, "foot": 304.8, "meter": 1000.0}


class InputError(ParamError):
    """A file or flag yoshifab cannot read: which one, where in it, and the fix."""


def _fail(path, what: str, fix: str) -> InputError:
    return InputError(str(path), what, fix)


def _read_file(path: Path) -> bytes:
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise _fail(path, f"{size} bytes is more than the {MAX_FILE_BYTES} a print file may have",
                        "give a smaller file")
        return path.read_bytes()
    except OSError as exc:
        raise _fail(path, f"cannot be read ({exc.strerror or exc})", "give a readable file") from None


# ----- 3MF -----

def xml(path, member: str, data: bytes):
    """One XML part, parsed hardened; a DTD or entity declaration is refused."""
    from lxml import etree

    if re.search(rb"<!(DOCTYPE|ENTITY)", data, re.I):
        raise _fail(path, f"{member}: XML with a document type declaration (DTD or entities) is refused",
                    "export the file without a DTD; 3MF needs none")
    parser = etree.XMLParser(resolve_entities=False, no_network=True, load_dtd=False, huge_tree=False)
    try:
        return etree.fromstring(data, parser)
    except etree.XMLSyntaxError as exc:
        raise _fail(path, f"{member} is not well-formed XML ({exc})", "re-export the 3MF") from None


def open_3mf(path) -> tuple[bytes, dict, float]:
    """A 3MF's bytes and its members, read within the limits; the model XML checked.

    Returns the file's bytes, ``{member name: bytes}`` and the model unit in mm.
    """
    data = _read_file(path)
    try:
        z = zipfile.ZipFile(io.BytesIO(data))
    except (zipfile.BadZipFile, zipfile.LargeZipFile, ValueError, EOFError, OSError, NotImplementedError,
            struct.error):
        raise _fail(path, "is not a zip archive (a 3MF is one): truncated, or not a 3MF",
                    "give a complete .3mf, e.g. one yoshifab build wrote") from None
    with z:
        infos = z.infolist()
        if len(infos) > MAX_MEMBERS:
            raise _fail(path, f"has {len(infos)} members, more than {MAX_MEMBERS}", "give a 3MF of one model")
        total = 0
        members = {}
        for info in infos:
            name = info.filename
            if name.startswith(("/", "\\")) or ".." in Path(name).parts or re.match(r"^[A-Za-z]:", name):
                raise _fail(path, f"member {name!r} has a path outside the archive", "give a well-formed 3MF")
            if info.file_size > MAX_MEMBER_BYTES or (
                    info.file_size > 1 << 20 and info.file_size > MAX_RATIO * max(info.compress_size, 1)):
                raise _fail(path, f"member {name!r} would unpack to {info.file_size} bytes from "
                            f"{info.compress_size} (a zip bomb?)", f"members may unpack to {MAX_MEMBER_BYTES} "
                            f"bytes, {MAX_RATIO}x their packed size")
            total += info.file_size
            if total > MAX_TOTAL_BYTES:
                raise _fail(path, f"unpacks to more than {MAX_TOTAL_BYTES} bytes", "give a smaller 3MF")
            if info.is_dir():
                continue
            try:
                with z.open(info) as fh:
                    body = fh.read(info.file_size + 1)
            except (zipfile.BadZipFile, zipfile.LargeZipFile, zlib.error, EOFError, OSError, ValueError,
                    NotImplementedError, RuntimeError) as exc:
                raise _fail(path, f"member {name!r} cannot be unpacked ({type(exc).__name__}: {exc})",
                            "re-export the 3MF") from None
            if len(body) != info.file_size:
                raise _fail(path, f"member {name!r} unpacks to {len(body)} bytes, not the {info.file_size} "
                            "it declares", "re-export the 3MF")
            members[name] = body
    model = next((n for n in members if n.lower() == "3d/3dmodel.model"), None)
    if model is None:
        raise _fail(path, "has no model part 3D/3dmodel.model", "give a 3MF with a model, e.g. one yoshifab wrote")
    root = xml(path, model, members[model])
    check_model(path, model, root)
    for name, body in members.items():  # every other XML part is parsed hardened too
        if name != model and name.lower().endswith((".model", ".config", ".rels", ".xml")):
            xml(path, name, body)
    return data, members, UNITS[root.get("unit", "millimeter")]


def check_model(path, member: str, root) -> None:
    """The model's structure: what a reader of its meshes relies on."""
    ns = {"m": CORE_NS}
    where = f"{member}"
    if root.tag != f"{{{CORE_NS}}}model":
        raise _fail(path, f"{where}: the root is <{root.tag}>, not a 3MF core <model>", "give a 3MF model")
    unit = root.get("unit", "millimeter")
    if unit not in UNITS:
        raise _fail(path, f"{where}: unit {unit!r} is not a 3MF unit", f"use one of {', '.join(UNITS)}")
    objects = {}
    for obj in root.iterfind("m:resources/m:object", ns):
        oid = obj.get("id")
        if oid is None or not oid.isdigit():
            raise _fail(path, f"{where}: an object has id {oid!r}, not a number", "re-export the 3MF")
        if oid in objects:
            raise _fail(path, f"{where}: object id {oid} is used twice", "re-export the 3MF")
        objects[oid] = obj
    if not objects:
        raise _fail(path, f"{where}: has no objects", "give a 3MF with a mesh")
    count = sum(1 for _ in root.iterfind("m:resources/m:object/m:mesh/m:triangles/m:triangle", ns))
    if count > MAX_TRIANGLES:
        raise _fail(path, f"{where}: {count} triangles, more than the {MAX_TRIANGLES} a file may have",
                    "give a coarser mesh")
    for oid, obj in objects.items():
        mesh = obj.find("m:mesh", ns)
        comps = obj.find("m:components", ns)
        if mesh is not None:
            _check_mesh(path, f"{where}: object {oid}", mesh, ns)
        elif comps is not None:
            for c in comps.iterfind("m:component", ns):
                if c.get("objectid") not in objects:
                    raise _fail(path, f"{where}: object {oid} has a component of object {c.get('objectid')!r}, "
                                "which does not exist", "re-export the 3MF")
                _transform(path, f"{where}: object {oid}'s component", c.get("transform"))
        else:
            raise _fail(path, f"{where}: object {oid} has neither a mesh nor components", "re-export the 3MF")
    _no_cycles(path, where, objects, ns)
    items = root.findall("m:build/m:item", ns)
    if not items:
        raise _fail(path, f"{where}: has no build item (nothing to print)", "give a 3MF with a <build> item")
    for it in items:
        if it.get("objectid") not in objects:
            raise _fail(path, f"{where}: a build item names object {it.get('objectid')!r}, which does not exist",
                        "re-export the 3MF")
        _transform(path, f"{where}: build item {it.get('objectid')}", it.get("transform"))


def _transform(path, where: str, text: str | None) -> None:
    if text is None:
        return
    try:
        m = [float(v) for v in text.split()]
    except ValueError:
        m = []
    if len(m) != 12 or not all(math.isfinite(v) and abs(v) <= MAX_COORD_MM for v in m):
        raise _fail(path, f"{where}: transform {text[:60]!r} is not 12 finite numbers", "re-export the 3MF")


def _check_mesh(path, where: str, mesh, ns) -> None:
    verts = mesh.findall("m:vertices/m:vertex", ns)
    tris = mesh.findall("m:triangles/m:triangle", ns)
    if not tris:
        raise _fail(path, f"{where}: the mesh has no triangles", "give a mesh with triangles")
    try:
        v = np.array([[float(e.get("x")), float(e.get("y")), float(e.get("z"))] for e in verts], float).reshape(-1, 3)
    except (TypeError, ValueError):
        raise _fail(path, f"{where}: a vertex has a coordinate that is not a number", "re-export the 3MF") from None
    _finite(path, where, v)
    try:
        t = np.array([[int(e.get("v1")), int(e.get("v2")), int(e.get("v3"))] for e in tris], np.int64)
    except (TypeError, ValueError):
        raise _fail(path, f"{where}: a triangle has an index that is not an integer", "re-export the 3MF") from None
    bad = np.flatnonzero((t < 0).any(1) | (t >= len(v)).any(1))
    if len(bad):
        raise _fail(path, f"{where}: triangle {int(bad[0])} uses vertex {int(t[bad[0]].max())} of {len(v)}",
                    "re-export the 3MF")


def _finite(path, where: str, v: np.ndarray) -> None:
    bad = np.flatnonzero(~np.isfinite(v).all(1) | (np.abs(np.nan_to_num(v, nan=0.0)) > MAX_COORD_MM).any(1))
    if len(bad):
        raise _fail(path, f"{where + ': ' if where else ''}vertex {int(bad[0])} is {v[bad[0]].tolist()} (not a finite coordinate within "
                    f"{MAX_COORD_MM:g} mm)", "repair the mesh in the tool that wrote it")


def _no_cycles(path, where: str, objects: dict, ns) -> None:
    """Refuse an object whose components contain it (a depth-first search)."""
    graph = {oid: [c.get("objectid") for c in obj.iterfind("m:components/m:component", ns)]
             for oid, obj in objects.items()}
    color = dict.fromkeys(graph, 0)  # 0 unseen, 1 on the path, 2 done
    for start in graph:
        if color[start]:
            continue
        color[start] = 1
        stack = [(start, iter(graph[start]))]
        while stack:
            node, kids = stack[-1]
            for kid in kids:
                if color[kid] == 1:
                    raise _fail(path, f"{where}: object {kid}'s components contain itself (a cycle)",
                                "re-export the 3MF")
                if color[kid] == 0:
                    color[kid] = 1
                    stack.append((kid, iter(graph[kid])))
                    break
            else:
                color[node] = 2
                stack.pop()


# ----- STL -----

def read_stl(path) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (3T, 3) and triangles (T, 3) of a binary or ASCII STL, checked."""
    data = _read_file(path)
    if len(data) < 84 and not data.lstrip().lower().startswith(b"solid"):
        raise _fail(path, f"is {len(data)} bytes: too short for an STL (empty or truncated)", "give a complete STL")
    count = int.from_bytes(data[80:84], "little") if len(data) >= 84 else -1
    if count >= 0 and len(data) == 84 + 50 * count:
        if count == 0:
            raise _fail(path, "has no triangles", "give a mesh with triangles")
        if count > MAX_TRIANGLES:
            raise _fail(path, f"has {count} triangles, more than the {MAX_TRIANGLES} a file may have",
                        "give a coarser mesh")
        rec = np.frombuffer(data, np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]), count, 84)
        with np.errstate(invalid="ignore"):  # a signalling NaN: refused just below, not warned about
            v = rec["v"].reshape(-1, 3).astype(np.float64)
    elif data.lstrip()[:5].lower() == b"solid":
        v = _ascii_stl(path, data)
    else:
        raise _fail(path, f"says it holds {count} triangles ({84 + 50 * count} bytes) but is {len(data)} bytes",
                    "give a complete STL (this one is truncated or not an STL)")
    _finite(path, "", v)  # vertex i is corner i % 3 of triangle i // 3
    return v, np.arange(len(v), dtype=np.int64).reshape(-1, 3)


_VERTEX = re.compile(rb"^\s*vertex\s+(\S+)\s+(\S+)\s+(\S+)\s*$", re.M)


def _ascii_stl(path, data: bytes) -> np.ndarray:
    try:
        text = data.decode("ascii")
    except UnicodeDecodeError as exc:
        raise _fail(path, f"starts like an ASCII STL but byte {exc.start} is not ASCII", "give a complete STL") from None
    rows = _VERTEX.findall(data)
    if len(rows) > 3 * MAX_TRIANGLES:
        raise _fail(path, f"has {len(rows) // 3} triangles, more than the {MAX_TRIANGLES} a file may have",
                    "give a coarser mesh")
    facets = len(re.findall(r"^\s*facet\b", text, re.M))
    if not rows:
        raise _fail(path, "is an ASCII STL with no triangles", "give a mesh with triangles")
    if len(rows) != 3 * facets:
        raise _fail(path, f"has {facets} facets but {len(rows)} vertices (3 per facet)", "give a complete STL")
    try:
        return np.array(rows, dtype=np.float64).reshape(-1, 3)
    except ValueError:
        bad = next(i for i, r in enumerate(rows) if not all(_is_float(x) for x in r))
        raise _fail(path, f"facet {bad // 3}: vertex {rows[bad]!r} is not three numbers", "repair the STL") from None


def _is_float(token: bytes) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


# ----- text files: profiles, cases -----

def read_text(path, what: str) -> str:
    """A UTF-8 text file (a profile, a cases table)."""
    data = _read_file(path)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise _fail(path, f"is not UTF-8 text (byte {exc.start}): not a {what}", f"give a {what}") from None


def read_cases_csv(path) -> list[dict]:
    """Rows of a cases CSV: a header of parameter names, one case a row."""
    import csv  # (here: a build reads its profile through this module and no CSV, 0.7 ms)

    text = read_text(path, "CSV of cases")
    try:
        rows = list(csv.DictReader(io.StringIO(text, newline="")))
    except csv.Error as exc:
        raise _fail(path, f"is not a CSV ({exc})", "give a CSV with a header of parameter names") from None
    for i, row in enumerate(rows):
        if None in row or None in row.values():
            raise _fail(path, f"row {i + 2} has {'more' if None in row else 'fewer'} cells than the header",
                        "give every row one cell per header column")
    return rows


# ----- targets for ``yoshifab plan`` -----

MAX_TARGET_POINTS = 100_000


def read_target(path) -> np.ndarray:
    """A target polyline (N, 3) in mm from a CSV (header x,y,z), a JSON list of points or an SVG path."""
    path = Path(path)
    kind = path.suffix.lower()
    if kind == ".csv":
        points = _target_csv(path)
    elif kind == ".json":
        points = _target_json(path)
    elif kind == ".svg":
        points = _target_svg(path)
    else:
        raise _fail(path, f"is a {kind or 'file without an extension'}, not a target",
                    "give a .csv (header x,y,z), a .json list of [x, y, z] points or an .svg with a path")
    return check_target(path, points)


def check_target(where, points) -> np.ndarray:
    """At least two distinct, finite points within reach; (N, 3) float."""
    p = np.asarray(points, float)
    if p.ndim != 2 or p.shape[1] != 3 or len(p) == 0:
        raise _fail(where, "has no points", "give at least two points x, y, z in mm")
    if len(p) > MAX_TARGET_POINTS:
        raise _fail(where, f"has {len(p)} points, more than the {MAX_TARGET_POINTS} a target may have",
                    "resample it (a point a millimetre is plenty)")
    bad = np.flatnonzero(~np.isfinite(p).all(1))
    if bad.size:
        raise _fail(where, f"point {bad[0] + 1} is not finite ({p[bad[0]].tolist()})", "give numbers in mm")
    far = np.flatnonzero(np.abs(p).max(1) > MAX_COORD_MM)
    if far.size:
        raise _fail(where, f"point {far[0] + 1} is more than {MAX_COORD_MM:g} mm away", "give the target in mm")
    if len(p) < 2 or not (np.linalg.norm(np.diff(p, axis=0), axis=1) > 0).any():
        raise _fail(where, f"has {'one point' if len(p) < 2 else 'only one distinct point'}: a target is a curve",
                    "give at least two distinct points")
    return p


def _target_csv(path: Path) -> np.ndarray:
    import csv  # (see read_cases_csv)

    text = read_text(path, "CSV of points")
    rows = list(csv.reader(io.StringIO(text, newline="")))
    rows = [r for r in rows if any(c.strip() for c in r)]
    if not rows or [c.strip().lower() for c in rows[0]] != ["x", "y", "z"]:
        raise _fail(path, f"header is {rows[0] if rows else 'missing'}, not x,y,z",
                    "give a CSV whose first line is x,y,z (mm)")
    out = []
    for i, r in enumerate(rows[1:]):
        if len(r) != 3:
            raise _fail(path, f"row {i + 2} has {len(r)} cells", "give three numbers x,y,z a row")
        try:
            out.append([float(c) for c in r])
        except ValueError:
            raise _fail(path, f"row {i + 2} ({','.join(r)}) is not three numbers", "give x,y,z in mm") from None
    return np.array(out, float).reshape(-1, 3)


def _target_json(path: Path) -> np.ndarray:
    import json

    try:
        doc = json.loads(read_text(path, "JSON list of points"))
    except json.JSONDecodeError as exc:
        raise _fail(path, f"is not JSON ({exc})", "give a JSON list of [x, y, z] points") from None
    if isinstance(doc, dict):
        doc = doc.get("points")
    if not isinstance(doc, list):
        raise _fail(path, "is not a list of points", 'give [[x, y, z], ...] or {"points": [[x, y, z], ...]}')
    for i, q in enumerate(doc):
        if (not isinstance(q, list) or len(q) != 3
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in q)):
            raise _fail(path, f"point {i + 1} ({json.dumps(q)[:40]}) is not three numbers",
                        "give each point as [x, y, z] in mm")
    return np.array(doc, float).reshape(-1, 3)


def _target_svg(path: Path) -> np.ndarray:
    """The first path (or shape) of an SVG, in mm, sampled every 0.5 mm along its first subpath."""
    import svgelements

    data = _read_file(path)
    xml(path, "the SVG", data)  # hardened first: no DTD, no entities, well-formed
    try:
        doc = svgelements.SVG.parse(io.BytesIO(data))
    except Exception as exc:  # noqa: BLE001 - svgelements raises many kinds on a bad file
        raise _fail(path, f"is not an SVG svgelements can read ({type(exc).__name__}: {exc})",
                    "give an SVG with a <path>") from None
    if not isinstance(doc, svgelements.SVG):
        raise _fail(path, "has no <svg> root element", "give an SVG with a <path d=...> (mm)")
    # svgelements works in CSS pixels (96 per inch); user units without a size are taken as mm
    scale = 25.4 / 96 if getattr(doc, "values", {}).get("width") else 1.0
    try:
        xy = _first_subpath(path, doc, scale)
    except InputError:
        raise
    except Exception as exc:  # noqa: BLE001 - a malformed path or shape inside a well-formed file
        raise _fail(path, f"has a path svgelements cannot follow ({type(exc).__name__}: {exc})",
                    "give an SVG with a <path d=...> (mm)") from None
    if xy is None:
        raise _fail(path, "has no path or shape with a length", "give an SVG with a <path d=...> (mm)")
    xy = xy - xy[0]
    # drawing x along +y, drawing up (SVG y is down) along +z
    return np.column_stack([np.zeros(len(xy)), xy[:, 0], -xy[:, 1]])


def _first_subpath(path: Path, doc, scale: float):
    """(N, 2) points of the first subpath with a length, every 0.5 mm, or None."""
    import svgelements

    for element in doc.elements():
        if not isinstance(element, svgelements.Shape) or isinstance(element, svgelements.SVG):
            continue
        for sub in svgelements.Path(element).as_subpaths():
            pts, count = [], 0
            for seg in svgelements.Path(sub):
                if isinstance(seg, svgelements.Move) or seg.start is None:
                    continue
                length = seg.length() * scale
                if not math.isfinite(length) or length > MAX_COORD_MM:
                    raise _fail(path, f"has a path segment {length:g} mm long", "give the drawing in mm")
                n = max(2, int(math.ceil(length / 0.5)) + 1)
                count += n
                if count > MAX_TARGET_POINTS:
                    raise _fail(path, f"its first path is more than {MAX_TARGET_POINTS // 2} mm long (a point each "
                                "0.5 mm)", "give a shorter path, in mm")
                t = np.linspace(0.0, 1.0, n)
                xy = np.array([[q.x, q.y] for q in (seg.point(v) for v in t)], float)
                pts.append(xy if not pts else xy[1:])
            if pts:
                return np.vstack(pts) * scale
    return None
