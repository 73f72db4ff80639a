"""NAME-assembly.svg: how the segments of a boom go together, at 1:1.

The assembled sheet in the unsegmented sheet's frame (base end at the
bottom): every segment's cut outline in its own colour and numbered, the
weld zones hatched (the joints' laps and the seam's fingers), each joint
labelled with the two segments it joins, and a table of the prints; and the
same sheet tiled onto A4 or Letter pages with registration crosses
(:func:`assembly_pages`), since few people print 1 m long sheets.
"""

from __future__ import annotations

import math
import re

import numpy as np
import shapely

from ..segments import placed
from ..regions import shift_steps
from .labels import label_texts
from .markup import escape as _html_escape
from .png import figure_png, pyplot

SEGMENT_COLORS = ("#1b6ac9", "#c9411b", "#2a9d4b", "#8a3fc9", "#c98f1b", "#1bb3c9")


def assembly_svg(p, name: str, specs, segments, whole) -> bytes:

    parts = []
    for s, b in zip(specs, segments):
        foot = shapely.union_all([placed(b, s, k) for k in ("base", "ply_low", "ply_high", "overhang")])
        parts.append(shapely.union_all([foot, placed(b, s, "outline")]))
    x0, y0, x1, y1 = shapely.union_all(parts).bounds
    margin, side = 14.0, 150.0  # room on the right for labels
    X0, Y0, W, H = x0 - margin, -(y1 + margin), (x1 - x0) + 2 * margin + side, (y1 - y0) + 2 * margin + 30.0

    def path(geom) -> str:
        out = []
        for poly in shapely.get_parts(geom):
            if poly.geom_type != "Polygon" or poly.is_empty:
                continue
            for ring in [poly.exterior, *poly.interiors]:
                c = np.asarray(ring.coords)[:-1]
                out.append("M" + " L".join(f"{x:.4f},{-y:.4f}" for x, y in c) + " Z")
        return " ".join(out)

    def text(x, y, s, size=4.0, anchor="start", weight="normal", fill="#000"):
        return (f'<text x="{x:.3f}" y="{-y:.3f}" font-family="sans-serif" font-size="{size:g}" '
                f'text-anchor="{anchor}" font-weight="{weight}" fill="{fill}">{_html_escape(s, quote=False)}</text>')

    C = whole.module["strip"].bounds[2]
    body = []
    # The seam's weld zones: where the wrapped base overlaps itself.
    seam = shapely.difference(whole.outline, shapely.box(0.0, -1e6, C, 1e6))
    body.append(f'<path class="weld seam" d="{path(seam)}" fill="url(#hatch)" stroke="#555" stroke-width="0.15"/>')
    for i, (s, b, outline) in enumerate(zip(specs, segments, parts)):
        color = SEGMENT_COLORS[i % len(SEGMENT_COLORS)]
        body.append(f'<path class="segment" id="s{s.index}" d="{path(outline)}" fill="{color}" fill-opacity="0.10" '
                    f'stroke="{color}" stroke-width="0.5"/>')
        lap = placed(b, s, "ply_low")
        if not lap.is_empty:
            body.append(f'<path class="weld lap" d="{path(lap)}" fill="url(#hatch)" stroke="#000" stroke-width="0.2"/>')
        _, ly0, _, ly1 = placed(b, s, "base").bounds
        mid = (ly0 + ly1) / 2
        body.append(text(C / 2, mid - 8, str(s.index), size=24, anchor="middle", weight="bold", fill=color))
        body.append(text(C / 2, mid - 16, f"{b.name}.3mf", size=4.5, anchor="middle", fill=color))
        body.append(text(x1 + 6, mid + 6, f"segment {s.index} of {s.of}", size=5, weight="bold", fill=color))
        body.append(text(x1 + 6, mid, f"modules {s.first + 1}-{s.last + 1} ({s.count})", size=4))
        body.append(text(x1 + 6, mid - 5, f"{s.size_mm[0]:.1f} x {s.size_mm[1]:.1f} mm, "
                         f"{'turned 90 deg on the bed' if s.turned else 'as laid out on the bed'}", size=3.5))
        if not lap.is_empty:
            _, a, _, c = lap.bounds
            body.append(f'<line x1="{x1 + 2:.3f}" y1="{-(a + c) / 2:.3f}" x2="{x1 + 5:.3f}" y2="{-(a + c) / 2:.3f}" '
                        'stroke="#000" stroke-width="0.3"/>')
            body.append(text(x1 + 6, (a + c) / 2 + 1.5, f"joint {s.index}-{s.index + 1}: {p.joint_lap_mm:g} mm lap, "
                             f"{lap.area:.0f} mm^2 of weld", size=3.2, weight="bold"))
            body.append(text(x1 + 6, (a + c) / 2 - 2.5, f"{s.index}'s tab (lower {p.t3_mm - p.joint_step_mm:g} mm of "
                             f"base) under {s.index + 1}'s step (upper {p.joint_step_mm:g} mm)", size=3.2))
    body += label_texts(p, whole, lambda x, y: (x, -y))  # the rhombus names, where the prints have them
    body.append(text(C / 2, y0 - 8, "BASE END (module 1)", size=5, anchor="middle", weight="bold"))
    body.append(text(C / 2, y1 + 4, f"TIP (module {p.modules})", size=5, anchor="middle", weight="bold"))
    body.append(text(x0, y0 - 16, f"{name}: {len(specs)} segments, assembled at 1:1 (mm); hatched: weld zones "
                     "(joint laps and seam fingers). Weld each joint flat first, then each seam.", size=3.5))
    bar = f'<path d="M{x0:.3f},{-(y0 - 22):.3f} h10" stroke="#000" stroke-width="0.6"/>' + text(x0 + 12, y0 - 23, "10 mm", 3)
    svg = (f'<?xml version="1.0" encoding="UTF-8"?>\n'
           f'<svg xmlns="http://www.w3.org/2000/svg" width="{W:.4f}mm" height="{H:.4f}mm" '
           f'viewBox="{X0:.4f} {Y0:.4f} {W:.4f} {H:.4f}">\n<title>{_html_escape(name, quote=False)} assembly</title>\n'
           '<defs><pattern id="hatch" width="1.5" height="1.5" patternUnits="userSpaceOnUse" '
           'patternTransform="rotate(45)"><line x1="0" y1="0" x2="0" y2="1.5" stroke="#000" stroke-width="0.3"/>'
           '</pattern></defs>\n' + "\n".join(body) + "\n" + bar + "\n</svg>\n")
    return svg.encode()


def joint_section_png(boom, joint: int = 0, dpi: int = 130) -> bytes:
    """A section through a joint (the plane x = const through the middle of a
    facet of the upper segment's first row), from the segments' own layer
    stacks: above, the two segments as printed; below, welded."""
    plt = pyplot()
    from matplotlib.patches import Rectangle


    p = boom.params
    a, b = boom.specs[joint], boom.specs[joint + 1]
    sa, sb = boom.segments[joint], boom.segments[joint + 1]
    y_k = b.first * sb.regions.module_step / 1e6
    facet = min(shapely.get_parts(placed(sb, b, "nylon")), key=lambda f: (f.bounds[1], -f.area))
    x = (facet.bounds[0] + facet.bounds[2]) / 2  # through a facet whose base is on the interface
    line = shapely.LineString([(x, y_k - 1e3), (x, y_k + 1e3)])
    lo, hi = y_k - 3.0, y_k + p.joint_lap_mm + 4.0
    fig, axes = plt.subplots(2, 1, figsize=(9, 4.6), dpi=dpi, sharex=True)
    colors = {(0, "tpu"): "#2f6fb5", (0, "nylon"): "#f2d9a0", (1, "tpu"): "#c9411b", (1, "nylon"): "#f5c6b0"}
    for ax, lift in ((axes[0], 0.5), (axes[1], 0.0)):
        for k, (seg, spec) in enumerate(((sa, a), (sb, b))):
            for material, slabs in seg.regions.layers(p).items():
                for z0, z1, region in slabs:
                    cut = shapely.intersection(shift_steps(region, spec.first * seg.regions.module_step), line)
                    for part in shapely.get_parts(cut):
                        if part.is_empty or part.geom_type != "LineString":
                            continue
                        ys = np.asarray(part.coords)[:, 1]
                        y0, y1 = max(ys.min(), lo), min(ys.max(), hi)
                        if y1 > y0:
                            ax.add_patch(Rectangle((y0, z0 + lift * k), y1 - y0, z1 - z0,
                                                   facecolor=colors[(k, material)], edgecolor="k", linewidth=0.3))
        ax.axvline(y_k, color="k", linestyle=":", linewidth=0.8)
        ax.set_ylim(-0.1, p.top_mm + 0.7)
        ax.set_aspect(2.0)
        ax.set_ylabel("z, mm")
    axes[0].set_title(f"joint {a.index}-{b.index} at x = {x:.1f} mm: segment {a.index} (blue) and {b.index} (red) "
                      f"as printed, {b.index} lifted", fontsize=9)
    axes[1].set_title(f"welded: the {p.joint_lap_mm:g} mm lap, {p.t3_mm - p.joint_step_mm:g} mm tab under a "
                      f"{p.joint_step_mm:g} mm step; everywhere {p.top_mm:g} mm, the sheet's stack", fontsize=9)
    axes[1].set_xlim(lo, hi)
    axes[1].set_xlabel("y along the boom, mm (dotted: the module interface)")
    # Which fill is which material of which segment: the title says blue and red,
    # only a legend says the pale ones are the nylon.
    keys = [Rectangle((0, 0), 1, 1, facecolor=colors[(k, m)], edgecolor="k", linewidth=0.3)
            for k in (0, 1) for m in ("tpu", "nylon")]
    names = [f"segment {s.index}: {getattr(p, m).name}" for s in (a, b) for m in ("tpu", "nylon")]
    fig.legend(keys, names, loc="lower center", ncol=4, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.07, 1, 1))

    return figure_png(fig)


#: Paper sizes (portrait, mm) the 1:1 assembly sheet is tiled onto.
PAPER_MM = {"A4": (210.0, 297.0), "Letter": (215.9, 279.4)}

#: The margin a home printer leaves unprinted, and the band two pages share, mm.
PAGE_MARGIN_MM, OVERLAP_MM = 10.0, 10.0


def page_grid(width_mm: float, height_mm: float, paper: str = "A4") -> tuple[int, int, float, float]:
    """Columns and rows of pages that cover a ``width x height`` drawing at 1:1,
    and the step between pages (the printable area less the shared band)."""
    pw, ph = (s - 2 * PAGE_MARGIN_MM for s in PAPER_MM[paper])
    sx, sy = pw - OVERLAP_MM, ph - OVERLAP_MM
    cols = max(1, math.ceil((width_mm - (pw - OVERLAP_MM / 2)) / sx) + 1)
    rows = max(1, math.ceil((height_mm - (ph - OVERLAP_MM / 2)) / sy) + 1)
    return cols, rows, sx, sy


def assembly_pages(svg: bytes, paper: str = "A4") -> list[bytes]:
    """The assembly sheet tiled onto pages of ``paper`` at 1:1, one SVG per page.

    Each page shows a window of the sheet inside the printer's margin; windows
    of neighbouring pages share a 10 mm band, and registration crosses on a
    lattice one step apart fall in those bands, so two pages are aligned by
    laying one's crosses over the other's. Every page says its row, column and
    the grid, and carries a 10 mm bar to check the printer kept 1:1.
    """
    text = svg.decode()
    x0, y0, w, h = (float(v) for v in re.search(r'viewBox="([^"]+)"', text).group(1).split())
    inner = text[text.index(">", text.index("<svg")) + 1:text.rindex("</svg>")]
    width, height = PAPER_MM[paper]
    pw, ph = width - 2 * PAGE_MARGIN_MM, height - 2 * PAGE_MARGIN_MM
    cols, rows, sx, sy = page_grid(w, h, paper)
    half = OVERLAP_MM / 2
    crosses = []
    for i in range(cols + 1):
        for j in range(rows + 1):
            cx, cy = x0 + i * sx, y0 + j * sy
            crosses.append(f'<path class="registration" d="M{cx - 4:.3f},{cy:.3f} h8 M{cx:.3f},{cy - 4:.3f} v8" '
                           f'stroke="#000" stroke-width="0.2"/><circle cx="{cx:.3f}" cy="{cy:.3f}" r="2" '
                           'fill="none" stroke="#000" stroke-width="0.2"/>')
    marks = "\n".join(crosses)
    pages = []
    for r in range(rows):
        for c in range(cols):
            wx, wy = x0 + c * sx - half, y0 + r * sy - half
            label = (f"page {r * cols + c + 1} of {rows * cols}: row {r + 1} of {rows} (from the top), column "
                     f"{c + 1} of {cols}; {paper} at 100% (no fit to page); lay the crosses over the neighbours'")
            pages.append((
                f'<?xml version="1.0" encoding="UTF-8"?>\n<svg xmlns="http://www.w3.org/2000/svg" '
                f'width="{width:g}mm" height="{height:g}mm" viewBox="0 0 {width:g} {height:g}">\n'
                f'<svg x="{PAGE_MARGIN_MM:g}" y="{PAGE_MARGIN_MM:g}" width="{pw:g}" height="{ph:g}" '
                f'viewBox="{wx:.3f} {wy:.3f} {pw:g} {ph:g}">{inner}\n{marks}\n</svg>\n'
                f'<rect x="{PAGE_MARGIN_MM:g}" y="{PAGE_MARGIN_MM:g}" width="{pw:g}" height="{ph:g}" fill="none" '
                'stroke="#999" stroke-width="0.1"/>\n'
                f'<text x="{PAGE_MARGIN_MM:g}" y="{height - PAGE_MARGIN_MM / 2:g}" font-family="sans-serif" '
                f'font-size="2.6">{_html_escape(label, quote=False)}</text>\n'
                f'<path d="M{width - PAGE_MARGIN_MM - 10:g},{height - PAGE_MARGIN_MM / 2 - 1:g} h10" stroke="#000" '
                'stroke-width="0.4"/>\n</svg>\n').encode())
    return pages
