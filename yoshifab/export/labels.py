"""The rhombus names on the drawings: where the print has them, as SVG text.

The pattern SVG and the assembly sheet write each rhombus's name ("3B′") at
the middle of its debossed strokes (``labels.design_labels``), so that a
drawing and the print name the same rhombus at the same place; a name that
fits no facet (the print carries none) is still written, at its facet's middle.
"""

from __future__ import annotations

from ..labels import RhombusLabel, design_labels
from .markup import escape

#: How the names are drawn (a grey that prints light beside the creases).
LABEL_STYLE = 'font-family="sans-serif" font-size="3.5" fill="#555" text-anchor="middle" dominant-baseline="central"'


def region_labels(p, reg) -> tuple[RhombusLabel, ...]:
    """Every rhombus name of a sheet's regions (none when its rhombi are not named)."""
    if reg.sheet is None or not reg.sheet.first_module:
        return ()
    return design_labels(p, reg.sheet, reg.module_step)


def label_texts(p, reg, to_svg) -> list[str]:
    """An SVG ``<text class="label">`` per rhombus; ``to_svg(x, y)`` maps the sheet frame to the drawing's."""
    out = []
    for lb in region_labels(p, reg):
        x, y = to_svg(*lb.centre)
        out.append(f'<text class="label" data-module="{lb.module}" data-rhombus="{lb.letter}" x="{x:.4f}" '
                   f'y="{y:.4f}" {LABEL_STYLE}>{escape(lb.name, quote=False)}</text>')
    return out
