"""A sweep's charts drawn by the charts process (sweeps/painter.py): the same PNG bytes as drawn
here, its errors raised in the sweep, the rows in place first; the cheap metrics figure."""

import os

import numpy as np
import pyarrow.parquet as pq
import pytest

from yoshifab.sweeps import charts, painter, run_sweep


def _rows(folder):
    return pq.read_table(folder / "results.parquet").to_pylist()


@pytest.mark.parametrize("vary", [["beta=32:36:1", "length=40,50,60"],
                                  ["beta=32:36:2", "length=40,60", "d1=0.8,1.0"],  # a line style: its legend
                                  ["length=40:60:5"]])  # one axis: no colour bar
def test_the_charts_process_draws_the_bytes_drawn_here(tmp_path, vary):
    done = run_sweep(vary, None, "table2", {}, metrics_only=True, jobs=1, out=tmp_path, name="s")
    folder = tmp_path / "sweep-s"
    varied = [v.split("=")[0].replace("beta", "beta_deg").replace("length", "length_mm").replace("d1", "d1_mm")
              for v in vary]
    here = charts.pictures(_rows(folder), varied)
    assert sorted(p.name for p in done.written if p.suffix == ".png") == sorted(here)
    assert here and all((folder / name).read_bytes() == data for name, data in here.items())
    if len(vary) == 1:
        assert "status-map.png" not in here


def test_a_blank_made_ahead_draws_the_same_figure(tmp_path):
    run_sweep(["beta=32:44:0.5", "length=40,50,60"], None, "table2", {}, metrics_only=True, jobs=1,
              out=tmp_path, name="s", draw=False)
    rows = _rows(tmp_path / "sweep-s")
    varied = ["beta_deg", "length_mm"]
    fresh = charts.metrics_png(rows, varied)
    assert charts.metrics_png(rows, varied, ready=charts.blank()) == fresh
    import io

    from matplotlib.image import imread

    img = (imread(io.BytesIO(fresh))[..., :3] * 255).astype(int).reshape(-1, 3)
    assert len(np.unique(img, axis=0)) > 10  # lines, a colour scale, text: not a blank picture


def test_spread_answers_in_order_and_raises_a_helper_error():
    assert painter.spread([lambda: os.getpid(), lambda: 2, lambda: 3])[1:] == [2, 3]
    pids = painter.spread([lambda: os.getpid(), lambda: os.getpid()])
    assert pids[0] == os.getpid() and (pids[1] != pids[0]) == os.sys.platform.startswith("linux")

    def bad():
        raise ValueError("a chart that does not draw")

    with pytest.raises(ValueError, match="does not draw"):
        painter.spread([lambda: 1, bad])


def test_a_painter_ends_unused_and_says_a_drawing_error():
    import multiprocessing

    unused = painter.start(lambda *a, ready: a, lambda: "ready")
    unused.close()
    assert multiprocessing.active_children() == []  # it ended, stopped at once
    used = painter.start(lambda x, ready: (x, ready), lambda: "ready")
    used.submit(7)
    assert used.result() == (7, "ready")

    def fails(*a, ready):
        raise OSError("disk full while drawing")

    broken = painter.start(fails, lambda: None)
    broken.submit(1)
    with pytest.raises(OSError, match="disk full"):
        broken.result()


def test_where_processes_are_not_forked_the_charts_are_drawn_here(tmp_path, monkeypatch):
    """macOS and Windows: the same object, ``prepare`` on a thread, the drawing in ``result``."""
    here = painter.Here(lambda x, ready: (x, ready), lambda: "ready")
    here.submit(3)
    assert here.result() == (3, "ready")
    monkeypatch.setattr(painter.sys, "platform", "darwin")
    assert isinstance(painter.start(lambda *a, ready: a, lambda: None), painter.Here)
    assert painter.spread([lambda: os.getpid(), lambda: os.getpid()]) == [os.getpid()] * 2
    done = run_sweep(["beta=32:36:2", "length=40,60"], None, "table2", {}, metrics_only=True, jobs=1, out=tmp_path,
                     name="h")
    here_png = {p.name: p.read_bytes() for p in done.written if p.suffix == ".png"}
    assert here_png == charts.pictures(_rows(tmp_path / "sweep-h"), ["beta_deg", "length_mm"])
