"""NAME-guide.html: from the printer to a boom in the hand, one self-contained page.

What to print and with which slicer, the slicer settings that matter, then
the steps of paper section 4.1 with every figure from the profile's
``[process]`` table (each with its source) or computed from the design: the
mandrel's diameters from the sheet's width, the side that faces out from the
fold model, the joints in order (a segmented boom), and the folded boom's
envelope for the holding frame. Inline CSS and pictures (data URIs): it opens
offline and prints on A4 or Letter.
"""

from __future__ import annotations

import base64
import math
from dataclasses import dataclass, fields

from ..kinematics.folded import folded_state
from ..params import PROCESS_SOURCES, Params, Process
from .markup import escape

#: What each kind of file is for, by the end of its name.
_FILE_ROLES = (
    ("-cura.3mf", "Cura (Ultimaker): one group, each part on its extruder"),
    (".3mf", "PrusaSlicer / OrcaSlicer (or the one --3mf-flavor named): one object, each part on its extruder"),
    ("-tpu.stl", "any slicer: the TPU body, on the TPU extruder"),
    ("-nylon.stl", "any slicer: the nylon facets, on the nylon extruder (the two STLs share one origin)"),
    ("-pattern.svg", "the crease pattern at 1:1 with the rhombus names: print it to find a rhombus, or cut paper"),
    ("-assembly.svg", "which segment joins which, at 1:1"),
    (".fold", "the ideal crease pattern for folding simulators (Origami Simulator)"),
    ("-guide.html", "this guide"),
    ("report.json", "every figure and check of the build"),
)

_CSS = """
body{font-family:system-ui,sans-serif;max-width:190mm;margin:1.5em auto;padding:0 1em;color:#111;line-height:1.4;
overflow-wrap:anywhere}
h1{font-size:1.5em;margin-bottom:.2em} h2{font-size:1.15em;border-bottom:1px solid #bbb;margin-top:1.4em}
table{border-collapse:collapse;width:100%;font-size:.92em} td,th{border:1px solid #ccc;padding:.25em .45em;
text-align:left;vertical-align:top} th{background:#f2f2f2} .fig{font-weight:600;white-space:nowrap}
.src{color:#555;font-size:.9em} ol.steps>li{margin-bottom:.7em} img{max-width:100%} .note{color:#555}
code{font-size:.95em}
@page{size:A4;margin:12mm}
@media print{body{max-width:none;margin:0;padding:0;font-size:10pt} h2{break-after:avoid}
 li,tr,figure,img{break-inside:avoid} a{color:inherit;text-decoration:none}}
"""


@dataclass(frozen=True)
class Envelope:
    """The folded (000) boom's size, for the frame that holds it: per module and in all, and its
    cross-section (the rings of the creases, every other one turned by pi/n: a 2n-gon)."""

    module_mm: float
    length_mm: float
    circumradius_mm: float
    across_flats_mm: float
    thickness_mm: float


def envelope(p: Params) -> Envelope:
    """The folded state's envelope from paper eqs. (2)-(3) (``kinematics.folded``)."""
    h = folded_state(p.n, p.beta_deg).height_over_L * p.length_mm
    r = p.length_mm / (2 * math.sin(math.pi / p.n))
    return Envelope(h, p.modules * h, r, 2 * r * math.cos(math.pi / (2 * p.n)), p.top_mm)


def mandrel_mm(p: Params, sheet_width_mm: float) -> tuple[float, float]:
    """The mandrel's diameter range: wrapped round it, a sheet of this width does not overlap itself
    from ``W / pi`` up; the largest is that times ``process.mandrel_max_ratio``."""
    d = sheet_width_mm / math.pi
    return d, d * p.process.mandrel_max_ratio


def _uri(data: bytes, mime: str) -> str:
    return f"data:{mime};base64,{base64.b64encode(data).decode()}"


def _role(name: str) -> str:
    return next((role for end, role in _FILE_ROLES if name.endswith(end)), "")


def build_guide_html(p: Params, name: str, files, side_out: str | None, sheet_width_mm: float,
                     segments=(), joints=()) -> bytes:
    """The build guide's bytes (pure).

    Args:
        files: file name -> bytes of the build's outputs (the pattern SVG and an assembly SVG are
            shown in the page).
        side_out: the fold model's side that faces out ("nylon outside"), None if neither folds.
        sheet_width_mm: the printed sheet's width across (x), fingers included.
        segments: for a segmented boom, (index, file name, first module, last module) per print.
        joints: (title, PNG bytes) of each joint's section, in the order they are welded.
    """
    pr = p.process
    env = envelope(p)
    d_lo, d_hi = mandrel_mm(p, sheet_width_mm)
    e = escape
    rows = "".join(f"<tr><td><code>{e(n)}</code></td><td>{e(_role(n))}</td></tr>"
                   for n in sorted([*files, f"{name}-guide.html", "report.json"]) if not n.endswith(".png"))
    tpu, nylon = p.tpu, p.nylon
    out = "nylon" if side_out in (None, "nylon outside") else "TPU base"
    side = ("the printed top (the nylon facets under the TPU cover, where the names are) outside the tube"
            if side_out == "nylon outside" else
            "the printed base outside the tube (the names inside)" if side_out == "nylon inside" else
            "neither way folds clear by the fold model (see report.json); the top outside as the paper did")
    paper = '<span class="src">paper §4.1 (the authors\' figure, not measured by yoshifab)</span>'

    def fig(key: str, unit: str) -> str:
        return f'<span class="fig">{getattr(pr, key):g} {unit}</span>'

    seg_html = ""
    if segments:
        seg_rows = "".join(f"<tr><td>{i}</td><td><code>{e(n)}</code></td><td>{a}-{b}</td></tr>"
                           for i, n, a, b in segments)
        seg_html = ("<h2>The prints</h2><table><tr><th>segment</th><th>file</th><th>modules</th></tr>"
                    f"{seg_rows}</table>")
    joint_html = ""
    if joints:
        pics = "".join(f'<figure><img alt="{e(t)}" src="{_uri(png, "image/png")}"><figcaption>{e(t)}</figcaption>'
                       "</figure>" for t, png in joints)
        joint_html = (f"<li><b>Weld the joints first, flat, in order from the base</b> (segment 1 to 2, then 2 to 3, …): "
                      f"each lower segment's tab (the lower {p.t3_mm - p.joint_step_mm:g} mm of its base) under the "
                      f"upper segment's step, iron at {fig('weld_iron_C', '°C')} {paper}.{pics}</li>")
    pictures = "".join(f'<figure><img alt="{e(n)}" src="{_uri(files[n], "image/svg+xml")}"><figcaption>'
                       f"<code>{e(n)}</code></figcaption></figure>"
                       for n in sorted(files) if n.endswith(("-pattern.svg", "-assembly.svg")))
    ratio = PROCESS_SOURCES["mandrel_max_ratio"]
    figures = "".join(
        f"<tr><td>{e(f.metadata['spec'].doc)}</td><td class='fig'>{getattr(pr, f.name):g} "
        f"{e(f.metadata['spec'].unit.replace('degC', '°C'))}</td><td class='src'>{e(PROCESS_SOURCES[f.name])}; "
        f"<code>[process] {f.name}</code></td></tr>" for f in fields(Process))
    html = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{e(name)}: build guide</title>
<meta name="viewport" content="width=device-width, initial-scale=1"><style>{_CSS}</style></head>
<body>
<h1>{e(name)}: from the printer to a boom</h1>
<p class="note">n = {p.n}, β = {p.beta_deg:.4f}°, L = {p.length_mm:g} mm, {p.modules} modules
{f"in {len(segments)} prints" if segments else "in one print"}; {tpu.name} and {nylon.name} on a
{e(p.printer.name)}. Figures marked paper §4.1 are the authors' (Golden Ratio Yoshimura, section 4.1), as the
profile's <code>[process]</code> table gives them; the others are computed from this design.</p>

<h2>1. Files and slicers</h2>
<table><tr><th>file</th><th>what it is for</th></tr>{rows}</table>
{seg_html}

<h2>2. Slicer settings that matter</h2>
<ul>
<li>Layer height <span class="fig">{p.printer.layer_mm:g} mm</span> everywhere (the files' heights are whole layers).</li>
<li>Extruders: <span class="fig">{e(tpu.name)} on extruder {tpu.extruder}</span>,
<span class="fig">{e(nylon.name)} on extruder {nylon.extruder}</span> (the 3MFs say so already).</li>
<li>Cura: set <b>Initial Layer Height</b> to <span class="fig">{p.printer.layer_mm:g} or {2 * p.printer.layer_mm:g}
mm</span>, so that the nylon starts where the file puts it, at {p.t3_mm:g} mm (the S5's default 0.27 mm lifts it).</li>
<li>Nozzle {p.printer.nozzle_mm:g} mm: every feature, the rhombus names included, is at least one nozzle wide.</li>
</ul>

<h2>3. After printing (paper §4.1)</h2>
<ol class="steps">
<li><b>Curl it.</b> Wrap the sheet round a tube (a mandrel) of <span class="fig">{d_lo:.1f} to {d_hi:.1f} mm</span>
diameter, top outside, and cover it with a tight plastic film. The smallest is the sheet's width
{sheet_width_mm:.1f} mm / π, so it does not overlap itself (computed from the design); the largest is
{pr.mandrel_max_ratio:g} times that <span class="src">({e(ratio)})</span>. Anneal at {fig('curl_anneal_C', '°C')} for
{fig('curl_anneal_min', 'min')} {paper}: the curl makes the welding easy.</li>
{joint_html}
<li><b>Weld the seam</b> into a closed tube with a soldering iron at {fig('weld_iron_C', '°C')} {paper}: the nylon
facets that protrude past one edge go onto the exposed base of the other edge (the fingers, hatched green on the
pattern), {p.seam_overlap_mm:g} mm of overlap; welded, the seam is as thick as the sheet.</li>
<li><b>Fold it</b> along the creases into the folded state 000 (every rhombus in), with {side} — the fold model's
side out ({e(side_out or "none")}: the {out} clears in the folded state).</li>
<li><b>Hold it in a frame</b> and anneal at {fig('fold_anneal_C', '°C')} for {fig('fold_anneal_min', 'min')} {paper};
let it cool to room temperature and leave it in the frame {fig('frame_hold_min', 'min')} more {paper}. The frame holds
the folded boom: <span class="fig">{env.module_mm:.2f} mm per module, {env.length_mm:.1f} mm in all</span>
({p.modules} modules; paper eqs. 2-3, the ideal creases); across, the rings of creases lie on a circle of radius
<span class="fig">{env.circumradius_mm:.2f} mm</span> ({2 * env.circumradius_mm:.1f} mm across corners,
{env.across_flats_mm:.1f} mm across flats of the {2 * p.n}-gon the turned rings make), plus the sheet's
{env.thickness_mm:g} mm outside.</li>
<li><b>Pop.</b> Each rhombus carries its name on the cover: the module's number (1 at the base) and A′, B′, C′
in turn round the tube (left to right seen from outside with the base down, as on the pattern). A plan
(<code>yoshifab plan … --out D</code>) lists its pops by these names and steps through them in
<code>D/guide.html</code>.</li>
</ol>

<h2>4. The process figures</h2>
<table><tr><th>figure</th><th>value</th><th>source</th></tr>{figures}
<tr><td>mandrel diameter</td><td class="fig">{d_lo:.1f} to {d_hi:.1f} mm</td><td class="src">computed: sheet width
{sheet_width_mm:.1f} mm / π, × mandrel_max_ratio</td></tr>
<tr><td>folded boom (frame)</td><td class="fig">{env.length_mm:.1f} mm long, R {env.circumradius_mm:.2f} mm</td>
<td class="src">computed: paper eqs. 2-3 for this β and L</td></tr></table>

<h2>5. The pattern</h2>
{pictures}
</body></html>
"""
    return html.encode()
