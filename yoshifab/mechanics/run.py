"""One of the paper's load tests, run as ``yoshifab mechanics`` asks: the document and its files.

The one function the command calls: it checks what the tests need of the
design, dispatches to ``loadtests``, overlays a measured curve when asked,
and returns the document with the bytes of ``mechanics.json``, ``curve.csv``
and ``curve.png`` (nothing is written here).
"""

from __future__ import annotations

from pathlib import Path

from ..errors import ParamError
from ..params import Params
from .loadtests import bending, compare, compression, files, stiffness
from .presets import preset

TESTS = ("compression", "bending", "stiffness")


def run_test(p: Params, test: str, *, states: str | None = None, center: str = "111", load: str = "valley",
             span_mm: float | None = None, stroke_mm: float = 6.0, compare_csv: Path | None = None,
             progress=None, model: str = "bars") -> tuple[dict, dict[str, bytes]]:
    """Run ``test`` on design ``p``: (document, files by name).

    Args:
        states: compression and stiffness: one state per module ("111,111,111"; default all 111 for
            compression, all eight states for stiffness).
        center, load, span_mm: bending: the centre module's state, the load side (valley or vertex),
            the support span (recorded; the ends are held).
        stroke_mm: compression: the plates' travel asked for.
        compare_csv: a measured curve (the authors' export or displacement_mm,load_N) to overlay.
        progress: optional callable(fraction).
        model: the mechanics model (``presets.PRESETS``: ``bars``, the default, or ``membrane``), with
            its own fitted modulus; compression and bending only (stiffness is the linear path's, bars).

    Raises:
        ParamError: an unknown test, a design the model does not cover (n = 3 and beta at or
            above the Golden Ratio bound), bad states, a bad stroke or an unreadable curve.
    """
    if test not in TESTS:
        raise ParamError("test", f"{test!r} is not a test", f"use one of {', '.join(TESTS)}")
    if not p.has_popout_states:
        raise ParamError("beta_deg", f"n = {p.n}, beta = {p.beta_deg:g} deg: the model needs the pop-out states",
                         "use n = 3 and beta >= 31.7175 (the Golden Ratio bound)")
    p, options = preset(p, model, test)
    if test == "stiffness" and options:
        raise ParamError("model", f"{model!r}: the stiffness table is the linear path's, on the bars model",
                         "drop --model, or run --test compression or bending on it")
    if test == "compression":
        doc = compression(p, states, stroke_mm=stroke_mm, progress=progress, **options)
    elif test == "bending":
        doc = bending(p, center, load, span_mm, **options)
    else:
        doc = stiffness(p, states)
    doc = {**doc, "model": {**doc["model"], "name": model}, "fitted": {**doc["fitted"], "on_model": model}}
    measured = compare(doc, compare_csv) if compare_csv is not None else None
    if measured is not None:
        doc = {**doc, "compare": {k: v for k, v in measured.items() if k != "measured_curve"}}
    return doc, files(doc, measured)


def report_block(p: Params) -> dict:
    """What ``yoshifab build --mechanics`` adds to report.json: the linear stiffness of the boom in
    each state (``stiffness``), or why the model does not cover the design."""
    if not p.has_popout_states:
        return {"note": "the mechanics model needs the pop-out states: n = 3 and beta >= 31.7175"}
    doc = stiffness(p)
    return {k: doc[k] for k in ("model", "fitted", "states", "seconds")}
