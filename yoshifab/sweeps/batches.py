"""The batched runner: a metrics-only sweep as columns of cases -> ``arrays.evaluate`` -> Parquet.

A million cases never become a million dicts. The cases are columns
(:class:`Cases`: a grid's axes, or a case file's values, by index); a worker
takes a batch of ``BATCH`` of them by range, evaluates them as arrays
(``arrays.py``; the few it cannot be sure of through ``record.run_case``), and
writes their rows to ``batches/rows-START-STOP.parquet`` at once (temporary
file, then rename). A batch is the unit of resuming: a killed sweep keeps
every batch file it finished, and a resumed one checks each file's keys
against its cases (``cases.case_key``'s, computed from a template of the
canonical case) and runs the rest. The table and charts are made from the
batch files, streamed (bounded memory).
"""

from __future__ import annotations

# pyarrow is imported where a table is made, not at import: a command that
# only parses a sweep's options does not pay for it.

import math
import os
import sys
import time
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from ..errors import ParamError
from ..export.write import write_atomic
from ..params import DESIGN_KEYS, Params, coerce, make_params
from . import arrays
from .cases import CaseKeys, Cases, as_kind, check_definition, definition
from .executors import as_finished, open_executor, progress_bar, wind_down
from .record import METRICS, run_case

#: Cases a worker evaluates at once: big enough that numpy's per-call cost
#: vanishes, small enough that a batch's arrays stay ~100 MB.
BATCH = 16384
#: A smaller sweep is cut into at least this many batches (of ``MIN_BATCH`` cases or more), so
#: that two workers share its work evenly (a beta sweep's batches cost about alike: each holds
#: as many betas, and a beta's rigid-module solve, ~2 ms, is most of a small sweep's work).
MIN_BATCHES = 8
MIN_BATCH = 64


def batch_size(count: int) -> int:
    """Cases per batch: a function of the sweep's size alone, so that a resumed
    sweep cuts its cases where the killed one did, whatever its workers."""
    return min(BATCH, max(MIN_BATCH, math.ceil(count / MIN_BATCHES)))


#: The work of a metrics-only sweep, estimated: per batch (its keys, tables, Parquet), per
#: distinct beta (its eight rigid modules solved, their strip folds modelled) and per case (the
#: array math), CPU seconds on one core (fitted to serial runs of 60-8000 cases: 15 ms, 1.3 ms
#: and 27 us on the loaded 2-core machine, here scaled by its floor's 0.7 to a quiet one).
BATCH_S, BETA_S, CASE_S = 1.0e-2, 1.0e-3, 2.0e-5
#: Less work than this runs here, without worker processes: a pool's start-up and its rows'
#: way back cost about what a second core saves on it (``benchmarks/bench_sweep_small.py``, on
#: the 2-core machine at load ~5: the pool 0.97-1.67x the serial wall time up to an estimated
#: 0.24 s, 0.78x at the 798-case beta sweep's 0.36 s).
POOL_MIN_S = 0.2
#: A sweep of less work than this leaves a core to the sweep's other work (``run``'s ``busy``:
#: the charts' process, which imports matplotlib, ~0.35 s of a core, while the rows are computed):
#: on two cores the rows are then computed here, beside it, not by two workers that share
#: the two cores with it.
BUSY_S = 1.0


#: A progress bar is drawn for a sweep estimated to take longer than this (CPU s; a shorter
#: one would flash), and only on a terminal (``rich.progress``'s import alone is ~40 ms).
PROGRESS_MIN_S = 1.0


def shows_progress(cases: Cases) -> bool:
    """A sweep's progress is drawn: stdout a terminal, the work above :data:`PROGRESS_MIN_S`."""
    return sys.stdout.isatty() and estimated_s(cases) >= PROGRESS_MIN_S


def estimated_s(cases: Cases) -> float:
    """:data:`BATCH_S`, :data:`BETA_S` and :data:`CASE_S` over a sweep's batches, distinct betas and cases."""
    betas = len(cases.values["beta_deg"]) if "beta_deg" in cases.keys else 1
    return math.ceil(cases.count / batch_size(cases.count)) * BATCH_S + betas * BETA_S + cases.count * CASE_S


# ----- keys -----


# ----- one batch -----

def schema():
    """The rows' columns and their types (``record.METRICS``, then every parameter)."""
    import pyarrow as pa

    kinds = {"case": pa.int64(), "key": pa.string(), "status": pa.string(), "reasons": pa.string(),
             "fits_bed": pa.bool_(), "triangles": pa.int64()}
    spec = {f: Params.__dataclass_fields__[f].metadata["spec"].kind for f in DESIGN_KEYS}
    arrow = {int: pa.int64(), float: pa.float64(), bool: pa.bool_(), str: pa.string()}
    return pa.schema([(k, kinds.get(k, pa.float64())) for k in METRICS] + [(f, arrow[spec[f]]) for f in DESIGN_KEYS])


@dataclass(frozen=True)
class _Values:
    """A sweep's raw values, each once: in the design's kind and bounds, and what a refused one says."""

    coerced: dict      # key -> array over value indices (+ the base's at -1)
    valid: dict        # key -> bool array: the value is within its bound
    error: dict        # key -> the ParamError text of each refused value
    as_kind: dict      # key -> the value in its kind, bounds aside (None if it is not one)


def _values(cases: Cases, base: Params, idx: dict) -> _Values:
    """The values the cases ``idx`` (key -> value indices) use; the rest stand in as the base's
    (a batch of a 266-beta grid uses a tenth of them: each is parsed where it is used)."""
    specs = {f.name: f.metadata["spec"] for f in fields(Params) if f.metadata.get("spec")}
    coerced, valid, error, kind = {}, {}, {}, {}
    for k in cases.keys:
        if k not in DESIGN_KEYS:  # a printer or material key: its cases run one by one
            n = len(cases.values[k]) + 1
            coerced[k], valid[k], error[k], kind[k] = None, np.ones(n, bool), [""] * n, [None] * n
            continue
        used = np.zeros(len(cases.values[k]) + 1, bool)
        used[idx[k]] = True
        out, good, text = [], [], []
        for v, on in zip(cases.values[k], used.tolist()):
            if not on:
                out.append(getattr(base, k))
                good.append(True)
                text.append("")
                continue
            try:
                out.append(coerce(k, specs[k], v))
                good.append(True)
                text.append("")
            except ParamError as exc:
                out.append(getattr(base, k))
                good.append(False)
                text.append(str(exc))
        coerced[k] = np.array(out + [getattr(base, k)])
        valid[k], error[k] = np.array(good + [True]), text + [""]
        kind[k] = [as_kind(k, v) if on else None for v, on in zip(cases.values[k], used.tolist())] + [None]
    return _Values(coerced, valid, error, kind)


#: Fields no refusal depends on (``params.validate``, ``bounds.check_design``): cases that differ
#: only in these are refused alike, so one of them is run for the words.
_NOT_IN_BOUNDS = ("t1_mm", "t2_mm", "hinge_safety_factor", "chord_tol_mm", "end_margin_mm", "joint_lap_mm")


def evaluate_rows(merged: dict, cases: Cases, keys: list[str], first: int):
    """The rows of ``cases`` (numbered from ``first``) as a pyarrow Table, and how many ran one by one.

    Three kinds of case: those ``arrays.evaluate`` is sure of (array math);
    refused ones (a value out of its bound: that bound's words; a design
    bound broken: the words of one case run per case for all that share
    every field a bound reads); the rest through ``record.run_case``.
    """
    import pyarrow as pa

    t0 = time.perf_counter()
    base = make_params(merged)
    count = cases.count
    idx = cases.indices(0, count)
    supported = all(k in DESIGN_KEYS for k in cases.keys)
    vals = _values(cases, base, idx)
    # A value out of its bound: make_params names the first such key in the design's order.
    order = [k for k in dict.fromkeys([*merged.get("design", {}), *cases.keys]) if k in cases.keys]
    reasons = np.full(count, None, object)
    for k in reversed(order):
        bad = ~vals.valid[k][idx[k]]
        reasons[bad] = np.array(vals.error[k], object)[idx[k][bad]]
    refused = reasons != None  # noqa: E711  (element-wise)
    status = np.where(refused, "invalid", "").astype(object)
    runs: dict[int, dict] = {}  # case -> its row from run_case, for every case run one by one

    def one_by_one(i: int) -> dict:
        runs[i] = run_case((first + i, keys[i], cases.dicts(i, i + 1)[0], merged, True, None))
        return runs[i]

    metrics: dict = {}
    cols = {k: vals.coerced[k][idx[k]] for k in cases.keys} if supported else {}
    undecided, sure_refused = [], np.zeros(count, bool)
    todo = np.flatnonzero(~refused) if supported else np.zeros(0, np.int64)
    ns = cols["n"][todo] if "n" in cols else np.full(len(todo), base.n)
    for n in np.unique(ns, return_counts=True)[0]:  # the layout's arrays hold one n (counts: a plain
        # np.unique imports numpy.ma, 20-60 ms of every worker's first batch)
        part = todo[ns == n]
        try:
            res = arrays.evaluate(base, {k: v[part] for k, v in cols.items()})
        except Exception:  # a design the arrays break on (a rigid module that does not close): case by case,
            undecided.append(part)  # where run_case makes it an error row, as a sweep does
            continue
        for k, v in res.columns.items():
            if k not in metrics:
                metrics[k] = np.zeros(count, np.asarray(v).dtype)
            metrics[k][part] = v
        status[part], reasons[part] = res.status, res.reasons
        undecided.append(part[res.slow])
        sure_refused[part[res.refused]] = True
    if not supported:
        undecided.append(np.flatnonzero(~refused))
    # Of the undecided, the surely refused share their words by the fields a bound reads.
    built = np.zeros(count, bool)
    groups: dict = {}
    for i in (np.concatenate(undecided).tolist() if undecided else []):
        if sure_refused[i]:
            groups.setdefault(tuple(cols[k][i].item() for k in cols if k not in _NOT_IN_BOUNDS), []).append(i)
        else:
            one_by_one(i)
    for members in groups.values():
        row = one_by_one(members[0])
        if row["status"] == "invalid":
            del runs[members[0]]
            status[members], reasons[members] = "invalid", row["reasons"]
            refused[members] = True
            built[members] = row["n"] is not None  # refused by the layout's bounds: the row has its design
        else:  # not refused after all: each its own
            for i in members[1:]:
                one_by_one(i)
    ran = np.zeros(count, bool)
    ran[list(runs)] = True
    fast, refused_idx = np.flatnonzero(~refused & ~ran), np.flatnonzero(refused & ~ran)
    per_case = (time.perf_counter() - t0) / max(count - len(runs), 1)
    sch = schema()
    parts = [_table(sch, first, fast, keys, status, reasons, metrics, per_case),
             _refused_table(sch, first, refused_idx, keys, reasons, cases, vals, idx, per_case,
                            built, {f: cols[f] if f in cols else np.full(count, getattr(base, f)) for f in DESIGN_KEYS})]
    if runs:
        parts.append(pa.Table.from_pylist([{f: runs[i].get(f) for f in sch.names} for i in sorted(runs)], schema=sch))
    table = pa.concat_tables(parts)
    order = table.column("case").to_numpy()
    if np.any(np.diff(order) < 0):  # a take (pyarrow.compute: ~50 ms to import) only out of case order
        table = table.take(np.argsort(order, kind="stable"))
    return table, len(runs)


def _columns(sch, first, rows, keys, seconds, status, reasons, value):
    """A table of ``rows`` (indices into the batch): the row's number, key, status, reasons
    and time here; every other column from ``value(name, type)``."""
    import pyarrow as pa

    own = {"case": lambda: arrow(first + rows, pa.int64()),
           "key": lambda: pa.array([keys[i] for i in rows.tolist()], pa.string()),
           "status": lambda: pa.array(status[rows].tolist(), pa.string()),
           "reasons": lambda: pa.array(reasons[rows].tolist(), pa.string()),
           "seconds": lambda: arrow(np.full(len(rows), round(seconds, 6)), pa.float64())}
    return pa.table({f.name: own[f.name]() if f.name in own else value(f.name, f.type) for f in sch}, schema=sch)


def _table(sch, first, rows, keys, status, reasons, metrics, seconds):
    """The array-math rows."""
    import pyarrow as pa

    def value(name, kind):
        if name == "triangles" or not len(rows):
            return pa.nulls(len(rows), kind)
        v = metrics[name][rows]
        if kind == pa.float64():
            v = v.astype(float)
            return arrow(v, kind, np.isnan(v))
        return arrow(v, kind)

    return _columns(sch, first, rows, keys, seconds, status, reasons, value)


def arrow(values: np.ndarray, kind, null=None):
    """``pa.array(values, kind, mask=null)`` from the array's memory (``pa.Array.from_buffers``):
    pyarrow's numpy path asks whether the array is masked, and that first question imports
    numpy.ma (~25 ms of a small sweep's every process). Float, integer and bool columns so; any
    other kind (or an array of another dtype) through a list."""
    import pyarrow as pa

    nulls = 0 if null is None else int(np.count_nonzero(null))
    valid = pa.py_buffer(np.packbits(~null, bitorder="little")) if nulls else None
    dtype = {pa.float64(): np.float64, pa.int64(): np.int64, pa.bool_(): np.bool_}.get(kind)
    if dtype is None or values.dtype != dtype:
        listed = values.tolist()
        return pa.array([None if n else v for v, n in zip(listed, null.tolist())] if nulls else listed, kind)
    data = np.packbits(values, bitorder="little") if dtype is np.bool_ else np.ascontiguousarray(values)
    return pa.Array.from_buffers(kind, len(values), [valid, pa.py_buffer(data)], null_count=nulls)


def _refused_table(sch, first, rows, keys, reasons, cases, vals, idx, seconds, built, design):
    """The refused rows: status, the words, and, as ``run_case`` has them, the case's own values
    in their kinds, or (``built``: refused by a bound of the layout, after the parameters were
    made) the whole design."""
    import pyarrow as pa

    def value(name, kind):
        if name not in design:
            return pa.nulls(len(rows), kind)
        own = ([vals.as_kind[name][j] for j in idx[name][rows].tolist()] if name in cases.keys
               else [None] * len(rows))
        whole = design[name][rows].tolist()
        return pa.array([w if b else o for o, w, b in zip(own, whole, built[rows].tolist())], kind)

    status = np.full(len(reasons), "invalid", object)
    return _columns(sch, first, rows, keys, seconds, status, reasons, value)


def warm_up() -> None:
    """What every batch needs, once: pyarrow's Parquet writer (~60 ms to import) and the printed
    sample's fold report (a rigid-module solve). A process pool's workers are forked from the
    process that ran this and have both; otherwise each would import and solve again."""
    import pyarrow.parquet  # noqa: F401

    arrays.warm_up()


def batch_file(folder: Path, start: int, stop: int) -> Path:
    return folder / "batches" / f"rows-{start:09d}-{stop:09d}.parquet"


def run_batch(task: tuple) -> list[dict]:
    """A worker's task: one batch, or a run of consecutive ones, evaluated at once. ``task`` is
    (merged, its cases, first case, with the mechanics' stiffness columns or not, where each batch
    ends within the cases): a few kB to send, whatever the batch; each batch's rows come back as
    Parquet bytes (~40 bytes a case), which the sweep writes, so workers on a cluster need no
    shared folder. Evaluated together, consecutive batches share the per-call cost of the array
    math (~12 ms a batch, a third of a 100-case batch's); their rows are the same, case by case."""
    import io

    import pyarrow.parquet as pq

    merged, cases, first, mechanics, ends = task
    t = time.perf_counter()
    keys = CaseKeys(merged, cases, True).of(cases, 0, cases.count)
    table, slow = evaluate_rows(merged, cases, keys, first)
    if mechanics:
        from .stiffness import with_stiffness  # lazy: the mechanics (scipy) only for --mechanics

        table = with_stiffness(table, merged)
    out, start = [], 0
    for stop in ends:
        part = table.slice(start, stop - start)
        buf = io.BytesIO()
        pq.write_table(part, buf)
        out.append({"first": first + start, "count": stop - start, "counts": _counts(part), "slow": 0,
                    "seconds": 0.0, "parquet": buf.getvalue()})
        start = stop
    out[0].update(slow=slow, seconds=time.perf_counter() - t)  # the task's, once
    return out


def tasks(merged: dict, cases: Cases, todo: list[tuple[int, int]], mechanics: bool, per_task: int) -> list[tuple]:
    """The batches ``todo`` (start, stop) as :func:`run_batch` tasks of up to ``per_task``
    consecutive batches each."""
    runs: list[list[tuple[int, int]]] = []
    for s, e in todo:
        if runs and len(runs[-1]) < per_task and runs[-1][-1][1] == s:
            runs[-1].append((s, e))
        else:
            runs.append([(s, e)])
    return [(merged, cases.slice(run[0][0], run[-1][1]), run[0][0], mechanics, [e - run[0][0] for _, e in run])
            for run in runs]


def batches_per_task(batch: int, todo: int, workers: int) -> int:
    """How many batches a task takes: the sweep's batches shared evenly over the workers while
    a task stays within :data:`BATCH` cases (its arrays' memory); one, once a batch is that big."""
    return max(1, min(BATCH // batch, math.ceil(todo / workers)))


def _counts(table) -> dict:
    counts: dict = {}
    for s in table.column("status").to_pylist():
        counts[s] = counts.get(s, 0) + 1
    return counts


def _finished(folder: Path, start: int, stop: int, keys: list[str]) -> dict | None:
    """A batch file of exactly these cases (its keys, in order), as its counts; else None."""
    import pyarrow.parquet as pq

    path = batch_file(folder, start, stop)
    if not path.exists():
        return None
    try:
        t = pq.ParquetFile(path).read(columns=["key", "status"])
    except Exception:  # a file cut short by a kill is not a batch
        return None
    if t.column("key").to_pylist() != keys:
        return None
    return {"first": start, "count": stop - start, "counts": _counts(t), "slow": 0, "seconds": 0.0}


def run(cases: Cases, merged: dict, folder: Path, jobs: int | None = None, executor: str = "process",
        scheduler: str | None = None, progress: bool = True, stop_after: int | None = None,
        timings: dict | None = None, batch: int | None = None, mechanics: bool = False, meanwhile=None,
        busy: int = 0) -> dict:
    """Run every batch of a metrics-only sweep not yet in ``folder/batches`` (``mechanics``: with the
    linear stiffness columns of ``stiffness.py``; ``meanwhile``: called once the batches are handed
    out, for work of this process's own while they run; ``busy``: cores the sweep's other work
    holds meanwhile, which a sweep below :data:`BUSY_S` leaves to it, e.g. the charts' process).

    Returns:
        ``{"count", "counts" (status -> cases), "slow" (cases run one by one), "batches"}``.

    Raises:
        ParamError: ``folder`` holds another sweep.
    """
    jobs = jobs or os.cpu_count() or 1
    t0 = time.perf_counter()
    want = definition(cases, merged, True, False, mechanics)
    if folder.exists():
        check_definition(folder, want)
    keyer = CaseKeys(merged, cases, True)
    work_s = estimated_s(cases)
    jobs = max(1, jobs - busy) if work_s < BUSY_S else jobs
    kind = "serial" if executor == "process" and (jobs == 1 or work_s < POOL_MIN_S) else executor
    if kind in ("process", "serial"):
        warm_up()  # before the fork: each worker has it from here, and the table below needs it anyway
    pool, cluster = open_executor(kind, jobs, scheduler)
    t1 = time.perf_counter()
    folder.mkdir(parents=True, exist_ok=True)
    check_definition(folder, want)
    batch = batch or batch_size(cases.count)
    ranges = [(s, min(s + batch, cases.count)) for s in range(0, cases.count, batch)]
    results, todo = [], []
    for s, e in ranges:
        done = batch_file(folder, s, e).exists() and _finished(folder, s, e, keyer.of(cases, s, e))
        if done:
            results.append(done)
        else:
            todo.append((s, e))
    # A killed sweep (stop_after) stops batch by batch; a Dask cluster balances its own tasks.
    per_task = 1 if stop_after is not None or kind == "dask" else batches_per_task(
        batch, len(todo), jobs if kind == "process" else 1)
    bar = (progress_bar(cases.count, sum(r["count"] for r in results))
           if progress and shows_progress(cases) else None)
    try:
        for out in as_finished(pool, run_batch, tasks(merged, cases, todo, mechanics, per_task), meanwhile):
            for res in out:
                write_atomic(batch_file(folder, res["first"], res["first"] + res["count"]), res.pop("parquet"))
                results.append(res)
                if bar:
                    bar[0].advance(bar[1], res["count"])
            if stop_after is not None and len(results) >= stop_after:
                break
    finally:
        wind_down(timings, t0, t1, bar, pool, cluster)
    counts: dict = {}
    for r in results:
        for k, v in r["counts"].items():
            counts[k] = counts.get(k, 0) + v
    return {"count": sum(r["count"] for r in results), "counts": counts, "slow": sum(r["slow"] for r in results),
            "batches": len(results)}


def batch_files(folder: Path) -> list[Path]:
    """The finished batches, in case order."""
    return sorted((folder / "batches").glob("rows-*.parquet"))


def table(folder: Path):
    """Every row of a batched sweep, by case, as one pyarrow Table (the Python API's)."""
    import pyarrow as pa

    files = batch_files(folder)
    return pa.concat_tables([read_batch(f) for f in files]) if files else schema().empty_table()


def read_batch(path: Path):
    """A batch file's rows. ``ParquetFile.read``, not ``pq.read_table``: the latter goes through
    pyarrow.dataset, whose import (with pyarrow.compute) costs a small sweep ~80 ms."""
    import pyarrow.parquet as pq

    with pq.ParquetFile(path) as f:
        return f.read()


def rows(folder: Path) -> list[dict]:
    """Every row of a (small) batched sweep, by case, as dicts: for tests and the bench."""
    return table(folder).to_pylist()
