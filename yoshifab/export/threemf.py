"""NAME.3mf: one two-material object that slicers import in place.

Slicers ignore the 3MF core material data and read their own metadata, so
each flavour writes what its slicer reads (and all of them write the core
``basematerials`` too, which is right by the spec and harmless):

* ``prusa`` (PrusaSlicer, OrcaSlicer; the default): one mesh object holding
  both parts, each part's triangles one contiguous block;
  ``slic3rpe:Version3mf`` in the model (without it the build transform reaches
  only the first part); ``Metadata/Slic3r_PE_model.config`` with one
  ``<volume firstid lastid>`` per part (0-based inclusive triangle ranges),
  its name, ``volume_type = ModelPart`` and 1-based ``extruder``; the layer
  height as object metadata. No ``Slic3r_PE.config``: it would replace the
  user's presets.
* ``cura``: a components object over one mesh object per part, each with
  ``cura:extruder_nr`` (0-based).
* ``bambu``: the same components, plus ``Metadata/model_settings.config``
  naming each part's extruder (1-based).

Bytes are deterministic: fixed zip dates, fixed order, fixed number format.
"""

from __future__ import annotations

import _thread
import io
import json
import zipfile

import numpy as np

from ..params import BOOM_KEYS
from .markup import escape as _html_escape

FLAVORS = ("prusa", "cura", "bambu")

_CORE = "http://schemas.microsoft.com/3dmanufacturing/core/2015/02"
_SLIC3R = "http://schemas.slic3r.org/3mf/2017/06"
_CURA = "http://software.ultimaker.com/xml/cura/3mf/2015/10"
_BAMBU = "http://schemas.bambulab.com/package/2021"
_YOSHIFAB = "http://yoshifab.org/3mf/2026"

_CONTENT_TYPES = """<?xml version="1.0" encoding="UTF-8"?>
<Types xmlns="http://schemas.openxmlformats.org/package/2006/content-types">
 <Default Extension="rels" ContentType="application/vnd.openxmlformats-package.relationships+xml"/>
 <Default Extension="model" ContentType="application/vnd.ms-package.3dmanufacturing-3dmodel+xml"/>
 <Default Extension="config" ContentType="text/xml"/>
</Types>
"""

_RELS = """<?xml version="1.0" encoding="UTF-8"?>
<Relationships xmlns="http://schemas.openxmlformats.org/package/2006/relationships">
 <Relationship Target="/3D/3dmodel.model" Id="rel0" Type="http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel"/>
</Relationships>
"""


def _rgba(hex_rgb: str) -> str:
    return hex_rgb.upper() + "FF" if len(hex_rgb) == 7 else hex_rgb.upper()


def _words(text: str) -> np.ndarray:
    """Text as 4-byte words, the last padded with NULs."""
    data = text.encode()
    return np.frombuffer(data + b"\0" * (-len(data) % 4), np.uint32)


#: The 4-byte words numbers are written from (NUL: no character): 0-999 the
#: digits of k then NULs, 1000-1999 k with leading zeros, then no character,
#: a minus and a point.
_TABLE = np.concatenate([_words("".join(f"{k:<4d}".replace(" ", "\0") for k in range(1000))),
                         _words("".join(f"{k:03d}\0" for k in range(1000))), _words("\0\0\0\0-\0\0\0.\0\0\0")])
_NUL, _MINUS, _POINT = 2000, 2001, 2002


def _integer_rows(x: np.ndarray) -> list[np.ndarray]:
    """Non-negative integers below 10^9 as three words of :data:`_TABLE` each."""
    x = x.astype(np.int32)
    high, mid, low = x // 1_000_000, x // 1000 % 1000, x % 1000
    big, over = x >= 1_000_000, x >= 1000
    return [np.where(big, high, _NUL), np.where(big, 1000 + mid, np.where(over, mid, _NUL)),
            np.where(over, 1000 + low, low)]


def _number_rows(values: np.ndarray, decimals: int) -> list[np.ndarray | int]:
    """Each value as words of :data:`_TABLE`: fixed-point text with ``decimals``
    (0 or 6) digits after the point. The digits are those of
    ``rint(|value| * 10^decimals)``: a value is written to half a unit of its
    last digit, as ``%.6f`` writes it (but for a value within a float's
    rounding of a tie, which may round either way), and never as ``-0``."""
    if decimals == 0:
        if len(values) and (values.min() < 0 or values.max() >= 1_000_000_000):
            raise ValueError("integers from 0 to 10^9 are written")
        return _integer_rows(values)
    if decimals != 6:
        raise ValueError("decimals: 0 or 6")
    scaled = np.rint(np.abs(values) * 1e6)
    if len(values) and scaled.max() >= 1e15:
        raise ValueError("a coordinate beyond 10^9 mm")
    scaled = scaled.astype(np.int64)
    whole = scaled // 1_000_000
    frac = (scaled - whole * 1_000_000).astype(np.int32)
    minus = np.where((values < 0) & (scaled != 0), _MINUS, _NUL)
    return [minus, *_integer_rows(whole), _POINT, 1000 + frac // 1000, 1000 + frac % 1000]


def _rows(template: str, values: np.ndarray, decimals: int) -> bytes:
    """``template`` (its fields ``{}``) filled from each row of ``values``, all
    rows at once: every row's characters gathered from one table of 4-byte
    words (the numbers' digits, the template's text), the NULs dropped."""
    consts = template.split("{}")
    if len(consts) != values.shape[1] + 1:
        raise ValueError(f"template {template!r} has not {values.shape[1]} fields")
    table, columns = [_TABLE], []
    start = len(_TABLE)
    for k, const in enumerate(consts):
        words = _words(const)
        table.append(words)
        columns += range(start, start + len(words))
        start += len(words)
        if k < values.shape[1]:
            columns += _number_rows(values[:, k], decimals)
    index = np.empty((len(values), len(columns)), np.uint16)  # the table has < 2^16 words
    for j, column in enumerate(columns):
        index[:, j] = column
    return np.concatenate(table).take(index).tobytes().translate(None, b"\0")


def _vertices_xml(vertices: np.ndarray) -> bytes:
    return _rows('<vertex x="{}" y="{}" z="{}"/>', vertices, 6)


def _triangles_xml(triangles: np.ndarray, material: int | None = None) -> bytes:
    """Triangles; ``material`` sets each one's base-material index."""
    if material is None:
        return _rows('<triangle v1="{}" v2="{}" v3="{}"/>', triangles, 0)
    return _rows(f'<triangle v1="{{}}" v2="{{}}" v3="{{}}" pid="1" p1="{material}"/>', triangles, 0)


def _join(*parts: str | bytes) -> bytes:
    """Text and bytes (UTF-8) joined as bytes."""
    return b"".join(p.encode() if isinstance(p, str) else p for p in parts)


def _zip(files: dict[str, str | bytes]) -> bytes:
    buf = io.BytesIO()
    # Deflate level 1: four times faster than the default for 1.3x the size.
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED, compresslevel=1) as z:
        for name, text in files.items():
            info = zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            z.writestr(info, text.encode() if isinstance(text, str) else text, compresslevel=1)
    return buf.getvalue()


def threemf_bytes(build, flavor: str = "prusa", text: dict | None = None) -> bytes:
    """The build's two solids as one two-material 3MF object, centred on the bed.

    ``text`` keeps each solid's vertex XML between calls, so the flavours of
    one build format their vertices once.
    """
    text = {} if text is None else text

    def vertices_xml(s) -> bytes:
        if id(s) not in text:
            text[id(s)] = (s, _vertices_xml(s.vertices))
        return text[id(s)][1]

    if flavor not in FLAVORS:
        raise ValueError(f"3MF flavour {flavor!r}: use one of {', '.join(FLAVORS)}")
    p = build.params
    parts = [("tpu", build.solids["tpu"], p.tpu), ("nylon", build.solids["nylon"], p.nylon)]
    lo = np.minimum(*(s.bounds[0] for _, s, _ in parts))
    hi = np.maximum(*(s.bounds[1] for _, s, _ in parts))
    place = _placement(p.printer, lo, hi, build.turned)
    meta = {"Title": build.name, "Application": f"yoshifab {build.report['yoshifab']}",
            "Description": "Golden Ratio Yoshimura sheet: TPU body and nylon facets; print flat, weld into a tube"}
    design = {k: v for k, v in build.report["params"].items() if not isinstance(v, dict)}
    if "sheet" not in build.report:  # a whole sheet: only the parameters that shaped it
        design = {k: v for k, v in design.items() if k not in BOOM_KEYS}
        if not design.get("end_margin_mm"):
            design.pop("end_margin_mm", None)
    meta_xml = "".join(f"<metadata name={quoteattr(k)}>{_esc(v)}</metadata>" for k, v in meta.items())
    meta_xml += f'<metadata name="yoshifab:design">{_esc(json.dumps(design, sort_keys=True))}</metadata>'
    mats = "".join(f"<base name={quoteattr(m.name)} displaycolor={quoteattr(_rgba(m.color))}/>" for _, _, m in parts)
    resources = f'<basematerials id="1">{mats}</basematerials>'
    files = {"[Content_Types].xml": _CONTENT_TYPES, "_rels/.rels": _RELS}
    ns = f'xmlns="{_CORE}" xmlns:yoshifab="{_YOSHIFAB}"'

    if flavor == "prusa":
        offset = len(parts[0][1].vertices)
        tri_xml = []
        ranges = []
        first = 0
        for k, (key, s, _) in enumerate(parts):
            tris = s.triangles + (offset if k else 0)
            tri_xml.append(_triangles_xml(tris, k))
            ranges.append((first, first + len(tris) - 1))
            first += len(tris)
        model = _join(f'<?xml version="1.0" encoding="UTF-8"?>\n<model unit="millimeter" xml:lang="en-US" {ns} '
                      f'xmlns:slic3rpe="{_SLIC3R}"><metadata name="slic3rpe:Version3mf">1</metadata>{meta_xml}'
                      f'<resources>{resources}'
                      f'<object id="2" type="model" name={quoteattr(build.name)} pid="1" pindex="0"><mesh><vertices>',
                      *(vertices_xml(s) for _, s, _ in parts), "</vertices><triangles>", *tri_xml,
                      f'</triangles></mesh></object></resources><build><item objectid="2" transform="{place}"/>'
                      "</build></model>\n")
        vols = "".join(
            f'  <volume firstid="{a}" lastid="{b}">\n'
            f'   <metadata type="volume" key="name" value={quoteattr(f"{key} ({m.name})")}/>\n'
            f'   <metadata type="volume" key="volume_type" value="ModelPart"/>\n'
            f'   <metadata type="volume" key="extruder" value="{m.extruder}"/>\n'
            f'   <mesh edges_fixed="0" degenerate_facets="0" facets_removed="0" facets_reversed="0" backwards_edges="0"/>\n'
            f"  </volume>\n"
            for (a, b), (key, _, m) in zip(ranges, parts))
        files["Metadata/Slic3r_PE_model.config"] = (
            '<?xml version="1.0" encoding="UTF-8"?>\n<config>\n <object id="2" instances_count="1">\n'
            f'  <metadata type="object" key="name" value={quoteattr(build.name)}/>\n'
            f'  <metadata type="object" key="layer_height" value="{p.printer.layer_mm:g}"/>\n'
            f"{vols} </object>\n</config>\n")
    else:
        objs = []
        for k, (key, s, m) in enumerate(parts):
            extra = ""
            if flavor == "cura":
                extra = (f'<metadatagroup><metadata name="cura:extruder_nr" preserve="true" type="xs:string">'
                         f"{m.extruder - 1}</metadata></metadatagroup>")
            objs += [f'<object id="{k + 2}" type="model" name={quoteattr(f"{key} ({m.name})")} pid="1" pindex="{k}">'
                     f"{extra}<mesh><vertices>", vertices_xml(s), "</vertices><triangles>",
                     _triangles_xml(s.triangles), "</triangles></mesh></object>"]
        comps = "".join(f'<component objectid="{k + 2}"/>' for k in range(len(parts)))
        objs.append(f'<object id="4" type="model" name={quoteattr(build.name)}><components>{comps}</components></object>')
        extra_ns = f'xmlns:cura="{_CURA}"' if flavor == "cura" else f'xmlns:BambuStudio="{_BAMBU}"'
        bambu_meta = '<metadata name="BambuStudio:3mfVersion">1</metadata>' if flavor == "bambu" else ""
        model = _join(f'<?xml version="1.0" encoding="UTF-8"?>\n<model unit="millimeter" xml:lang="en-US" {ns} {extra_ns}>'
                      f'{bambu_meta}{meta_xml}<resources>{resources}', *objs,
                      f'</resources><build><item objectid="4" transform="{place}"/></build></model>\n')
        if flavor == "bambu":
            part_xml = "".join(
                f'  <part id="{k + 2}" subtype="normal_part">\n'
                f'   <metadata key="name" value={quoteattr(f"{key} ({m.name})")}/>\n'
                f'   <metadata key="extruder" value="{m.extruder}"/>\n  </part>\n'
                for k, (key, _, m) in enumerate(parts))
            files["Metadata/model_settings.config"] = (
                '<?xml version="1.0" encoding="UTF-8"?>\n<config>\n <object id="4">\n'
                f'  <metadata key="name" value={quoteattr(build.name)}/>\n'
                f'  <metadata key="extruder" value="{parts[0][2].extruder}"/>\n{part_xml} </object>\n</config>\n')
    files["3D/3dmodel.model"] = model
    return _zip(dict(sorted(files.items(), key=lambda kv: kv[0] != "[Content_Types].xml")))


def threemf_set(build, flavors, unwanted=None) -> list[bytes] | None:
    """One build's 3MF in each of ``flavors``: its vertices formatted once, the
    flavours made side by side (deflate and numpy's formatting release the GIL,
    so two cores share the work; the bytes are the same as one by one).

    ``unwanted``: a ``threading.Event``; once it is set, no flavour not yet
    begun is made and the call returns None (a build whose checks failed).
    """
    text = {id(s): (s, _vertices_xml(s.vertices)) for s in build.solids.values()}

    def one(flavor: str) -> bytes | None:
        return None if unwanted is not None and unwanted.is_set() else threemf_bytes(build, flavor, text)

    others = [Background(one, f) for f in flavors[1:]]
    made = [one(flavors[0]), *(t.result() for t in others)]
    return None if any(m is None for m in made) else made


class Background:
    """``fn(*args)`` on a thread of its own, started at once; :meth:`result` waits for its
    value or raises its exception. A bare thread (``_thread``, documented as the low-level
    API): ``threading.Thread.start`` waits until the new thread runs, which needs the GIL its
    caller holds (1-25 ms of a 10-module build, the 3MF's own flavour waiting for the other's
    thread), and ``concurrent.futures`` adds its own import and ``logging``'s (13 ms). Like a
    daemon thread it is not joined at exit."""

    def __init__(self, fn, *args):
        self._call, self._value, self._error = (fn, args), None, None
        self._done = _thread.allocate_lock()
        self._done.acquire()  # released when fn has returned or raised
        _thread.start_new_thread(self._run, ())

    def _run(self) -> None:
        fn, args = self._call
        try:
            self._value = fn(*args)
        except BaseException as exc:  # noqa: BLE001 - handed to the caller by result()
            self._error = exc
        finally:
            self._done.release()

    def result(self):
        with self._done:  # (and released again: a second call returns at once)
            pass
        if self._error is not None:
            raise self._error
        return self._value


def _placement(printer, lo, hi, turned: bool) -> str:
    """The build item's transform: the sheet centred on the bed, turned 90
    degrees about z when ``turned`` (3MF's row-vector matrix: a point
    ``[x y z 1]`` times the 4x3 matrix ``m00 m01 m02 m10 ... m32``)."""
    cx, cy = (lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2
    bx, by = printer.bed_x_mm / 2, printer.bed_y_mm / 2
    if not turned:
        return f"1 0 0 0 1 0 0 0 1 {bx - cx:.6f} {by - cy:.6f} 0"
    # (x, y) -> (-y, x): the centre lands at (-cy, cx)
    return f"0 1 0 -1 0 0 0 0 1 {bx + cy:.6f} {by - cx:.6f} 0"


def _esc(value) -> str:
    """XML text: ``&``, ``<`` and ``>`` escaped (as xml.sax.saxutils.escape does;
    that module imports urllib, http and email, 44 ms of every start-up)."""
    return _html_escape(str(value), quote=False)


def quoteattr(value: str) -> str:
    """An XML attribute value with its double quotes (quotes inside escaped)."""
    return f'"{_html_escape(value, quote=True)}"'
