"""A metrics-only sweep in batches: columns of cases -> ``batch.evaluate`` -> Parquet.

A million cases never become a million dicts. The cases are columns
(:class:`Cases`: a grid's axes, or a case file's values, by index); a worker
takes a batch of ``BATCH`` of them by range, evaluates them as arrays
(``batch.py``; the few it cannot be sure of through ``sweeps.run_case``), and
writes their rows to ``batches/rows-START-STOP.parquet`` at once (temporary
file, then rename). A batch is the unit of resuming: a killed sweep keeps
every batch file it finished, and a resumed one checks each file's keys
against its cases (``sweeps.case_key``'s, computed from a template of the
canonical case) and runs the rest. The table and charts are made from the
batch files, streamed (bounded memory).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import ParamError
from .params import Params, _set

#: Cases a worker evaluates at once: big enough that numpy's per-call cost
#: vanishes, small enough that a batch's arrays stay ~100 MB.
BATCH = 16384
#: A smaller sweep is cut into at least this many batches (of 256 cases or
#: more), so that its workers share the per-beta fold solves (12 ms each).
MIN_BATCHES = 8


def batch_size(count: int) -> int:
    """Cases per batch: a function of the sweep's size alone, so that a resumed
    sweep cuts its cases where the killed one did, whatever its workers."""
    return min(BATCH, max(256, math.ceil(count / MIN_BATCHES)))


@dataclass(frozen=True)
class Cases:
    """Cases as columns: per key the raw values and, per case, which (-1: the base's).

    Attributes:
        keys: the varied keys (resolved aliases), in order.
        values: key -> the raw values a case may take.
        count: how many cases.
        shape: a grid's axis lengths (its cases are their product, last axis
            fastest, as ``itertools.product``), or None.
        index: for a list of cases: key -> (count,) indices into ``values``.
        zipped: a grid whose axes are paired in order.
        start: a grid's first case (a worker's share of it is a range of cases).
    """

    keys: tuple
    values: dict
    count: int
    shape: tuple | None = None
    index: dict | None = None
    zipped: bool = False
    start: int = 0

    @classmethod
    def grid(cls, axes: dict[str, list], zip_axes: bool = False) -> "Cases":
        keys = tuple(axes)
        if zip_axes:
            lengths = {len(v) for v in axes.values()}
            if len(lengths) > 1:
                raise ParamError("zip", f"axes of different lengths {sorted(lengths)}", "give axes of one length")
            count = lengths.pop() if lengths else 0
        else:
            count = math.prod(len(v) for v in axes.values()) if axes else 0
        return cls(keys, {k: list(v) for k, v in axes.items()}, count, tuple(len(v) for v in axes.values()),
                   zipped=zip_axes)

    @classmethod
    def listed(cls, cases: list[dict]) -> "Cases":
        keys = tuple(dict.fromkeys(k for c in cases for k in c))
        values, index = {}, {}
        for k in keys:
            seen: dict = {}
            idx = np.full(len(cases), -1, np.int64)
            for i, c in enumerate(cases):
                if k in c:
                    token = json.dumps(c[k], sort_keys=True, default=str)  # 40 and 40.0 stay apart
                    idx[i] = seen.setdefault(token, len(seen))
                    if idx[i] == len(values.setdefault(k, [])):
                        values[k].append(c[k])
            values.setdefault(k, [])
            index[k] = idx
        return cls(keys, values, len(cases), None, index)

    def indices(self, start: int, stop: int) -> dict[str, np.ndarray]:
        """Per key, the value index of cases ``start .. stop - 1`` (-1: not overridden)."""
        if self.index is not None:
            return {k: self.index[k][start:stop] for k in self.keys}
        i = np.arange(self.start + start, self.start + stop)
        if self.zipped:
            return {k: i for k in self.keys}
        return dict(zip(self.keys, np.unravel_index(i, self.shape))) if self.keys else {}

    def dicts(self, start: int, stop: int) -> list[dict]:
        """The cases ``start .. stop - 1`` as override dicts (what ``sweeps.run_case`` takes)."""
        idx = self.indices(start, stop)
        return [{k: self.values[k][idx[k][j]] for k in self.keys if idx[k][j] >= 0} for j in range(stop - start)]

    def definition(self):
        """What ``sweep.json`` records of the cases: a grid by its axes, a list case by case."""
        if self.shape is not None:
            return {"axes": {k: self.values[k] for k in self.keys}, "zip": self.zipped}
        return self.dicts(0, self.count)

    def slice(self, start: int, stop: int) -> "Cases":
        """Cases ``start .. stop - 1`` (a worker's share: a grid's range, or a list's part)."""
        if self.shape is not None:
            return Cases(self.keys, self.values, stop - start, self.shape, None, self.zipped, self.start + start)
        idx = self.indices(start, stop)
        return Cases(self.keys, self.values, stop - start, None, {k: np.asarray(v) for k, v in idx.items()})


# ----- keys -----

class _Keys:
    """``sweeps.case_key`` for many cases: the canonical JSON of the base case
    with a slot per varied key, each filled with the value's own canonical JSON."""

    def __init__(self, merged: dict, cases: Cases, metrics_only: bool):
        from .sweeps import _canonical

        m = {"design": dict(merged.get("design", {})), "printer": dict(merged.get("printer", {})),
             "materials": {k: dict(v) for k, v in merged.get("materials", {}).items()}}
        base = json.loads(_canonical(m))
        self.merged, self.metrics_only = merged, metrics_only
        for j, k in enumerate(cases.keys):
            try:
                _set(m, k, f"@@yoshifab-slot-{j}@@")
            except ParamError:
                self.parts = None  # an unknown key: case by case (its hash keeps the key as given)
                return
        blob = _canonical({"case": m, "metrics_only": bool(metrics_only)})
        pieces = blob.split('"@@yoshifab-slot-')
        self.parts = [pieces[0]]
        self.order = []
        for piece in pieces[1:]:
            j, rest = piece.split('@@"', 1)
            self.order.append(cases.keys[int(j)])
            self.parts.append(rest)
        self.json = {}
        for k in cases.keys:
            default = _base_value(base, k)
            self.json[k] = [_canonical(v) for v in cases.values[k]] + [  # index -1: the base's
                None if default is _MISSING else _canonical(default)]

    def of(self, cases: Cases, start: int, stop: int) -> list[str]:
        """The keys of cases ``start .. stop - 1``."""
        idx = cases.indices(start, stop)
        if self.parts is None or any(j[-1] is None and np.any(idx[k] < 0) for k, j in self.json.items()):
            from .sweeps import case_key  # a key the base lacks, left out by a case: its own canonical form

            return [case_key(self.merged, c, self.metrics_only) for c in cases.dicts(start, stop)]
        cols = [[self.json[k][i] for i in idx[k].tolist()] for k in self.order]
        head, tail = self.parts[0], self.parts[1:]
        out = []
        for vals in zip(*cols) if cols else itertools.repeat((), stop - start):
            text = head + "".join(v + t for v, t in zip(vals, tail))
            out.append(hashlib.sha256(text.encode()).hexdigest()[:20])
        return out


_MISSING = object()


def _base_value(base: dict, key: str):
    """The base profile's value of an override key (as ``params._set`` reads it), or _MISSING."""
    from .params import ALIASES

    head, _, tail = key.partition(".")
    path = (("design", ALIASES.get(key, key)) if not tail else ("printer", tail) if head == "printer"
            else ("materials", head, tail))
    node = base
    for part in path:
        if not isinstance(node, dict) or part not in node:
            return _MISSING
        node = node[part]
    return node


# ----- one batch -----

def schema():
    """The rows' columns and their types (``sweeps.METRICS``, then every parameter)."""
    import pyarrow as pa

    from .sweeps import METRICS, PARAMS

    kinds = {"case": pa.int64(), "key": pa.string(), "status": pa.string(), "reasons": pa.string(),
             "fits_bed": pa.bool_(), "triangles": pa.int64()}
    spec = {f: Params.__dataclass_fields__[f].metadata["spec"].kind for f in PARAMS}
    arrow = {int: pa.int64(), float: pa.float64(), bool: pa.bool_(), str: pa.string()}
    return pa.schema([(k, kinds.get(k, pa.float64())) for k in METRICS] + [(f, arrow[spec[f]]) for f in PARAMS])


@dataclass(frozen=True)
class _Values:
    """A sweep's raw values, each once: in the design's kind and bounds, and what a refused one says."""

    coerced: dict      # key -> array over value indices (+ the base's at -1)
    valid: dict        # key -> bool array: the value is within its bound
    error: dict        # key -> the ParamError text of each refused value
    as_kind: dict      # key -> the value in its kind, bounds aside (None if it is not one)


def _values(cases: Cases, base: Params) -> _Values:
    from dataclasses import fields

    from .batch import FIELDS
    from .params import _coerce
    from .sweeps import _as_kind

    specs = {f.name: f.metadata["spec"] for f in fields(Params) if f.metadata.get("spec")}
    coerced, valid, error, kind = {}, {}, {}, {}
    for k in cases.keys:
        if k not in FIELDS:  # a printer or material key: its cases run one by one
            n = len(cases.values[k]) + 1
            coerced[k], valid[k], error[k], kind[k] = None, np.ones(n, bool), [""] * n, [None] * n
            continue
        out, good, text = [], [], []
        for v in cases.values[k]:
            try:
                out.append(_coerce(k, specs[k], v))
                good.append(True)
                text.append("")
            except ParamError as exc:
                out.append(getattr(base, k))
                good.append(False)
                text.append(str(exc))
        coerced[k] = np.array(out + [getattr(base, k)])
        valid[k], error[k] = np.array(good + [True]), text + [""]
        kind[k] = [_as_kind(k, v) for v in cases.values[k]] + [None]
    return _Values(coerced, valid, error, kind)


#: Fields no refusal depends on (``params.validate``, ``bounds.check_design``): cases that differ
#: only in these are refused alike, so one of them is run for the words.
_NOT_IN_BOUNDS = ("t1_mm", "t2_mm", "hinge_safety_factor", "chord_tol_mm", "end_margin_mm", "joint_lap_mm")


def evaluate_rows(merged: dict, cases: Cases, keys: list[str], first: int):
    """The rows of ``cases`` (numbered from ``first``) as a pyarrow Table, and how many ran one by one.

    Three kinds of case: those ``batch.evaluate`` is sure of (array math);
    refused ones (a value out of its bound: that bound's words; a design
    bound broken: the words of one case run per case for all that share
    every field a bound reads); the rest through ``sweeps.run_case``.
    """
    import pyarrow as pa

    from . import batch
    from .params import make_params
    from .sweeps import PARAMS, run_case

    t0 = time.perf_counter()
    base = make_params(merged)
    count = cases.count
    idx = cases.indices(0, count)
    supported = all(k in batch.FIELDS for k in cases.keys)
    vals = _values(cases, base)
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
    for n in np.unique(ns):  # the layout's arrays hold one n
        part = todo[ns == n]
        try:
            res = batch.evaluate(base, {k: v[part] for k, v in cols.items()})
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
                            built, {f: cols[f] if f in cols else np.full(count, getattr(base, f)) for f in PARAMS})]
    if runs:
        parts.append(pa.Table.from_pylist([{f: runs[i].get(f) for f in sch.names} for i in sorted(runs)], schema=sch))
    table = pa.concat_tables(parts)
    table = table.take(np.argsort(table.column("case").to_numpy(), kind="stable"))
    return table, len(runs)


def _columns(sch, first, rows, keys, seconds, status, reasons, value):
    """A table of ``rows`` (indices into the batch): the row's number, key, status, reasons
    and time here; every other column from ``value(name, type)``."""
    import pyarrow as pa

    own = {"case": lambda: pa.array(first + rows, pa.int64()),
           "key": lambda: pa.array([keys[i] for i in rows.tolist()], pa.string()),
           "status": lambda: pa.array(status[rows].tolist(), pa.string()),
           "reasons": lambda: pa.array(reasons[rows].tolist(), pa.string()),
           "seconds": lambda: pa.array(np.full(len(rows), round(seconds, 6)), pa.float64())}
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
            return pa.array(v, kind, mask=np.isnan(v))
        return pa.array(v, kind)

    return _columns(sch, first, rows, keys, seconds, status, reasons, value)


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


def batch_file(folder: Path, start: int, stop: int) -> Path:
    return folder / "batches" / f"rows-{start:09d}-{stop:09d}.parquet"


def run_batch(task: tuple) -> dict:
    """A worker's task: one batch, evaluated. ``task`` is (merged, its cases, first case): a few kB
    to send, whatever the batch; the rows come back as Parquet bytes (~40 bytes a case), which
    the sweep writes, so workers on a cluster need no shared folder."""
    import io

    import pyarrow.parquet as pq

    merged, cases, first = task
    t = time.perf_counter()
    keys = _Keys(merged, cases, True).of(cases, 0, cases.count)
    table, slow = evaluate_rows(merged, cases, keys, first)
    buf = io.BytesIO()
    pq.write_table(table, buf)
    return {"first": first, "count": cases.count, "counts": _counts(table), "slow": slow,
            "seconds": time.perf_counter() - t, "parquet": buf.getvalue()}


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
        t = pq.read_table(path, columns=["key", "status"])
    except Exception:  # a file cut short by a kill is not a batch
        return None
    if t.column("key").to_pylist() != keys:
        return None
    return {"first": start, "count": stop - start, "counts": _counts(t), "slow": 0, "seconds": 0.0}


def run(cases: Cases, merged: dict, folder: Path, jobs: int | None = None, executor: str = "process",
        scheduler: str | None = None, progress: bool = True, stop_after: int | None = None,
        timings: dict | None = None, batch: int | None = None) -> dict:
    """Run every batch of a metrics-only sweep not yet in ``folder/batches``.

    Returns:
        ``{"count", "counts" (status -> cases), "slow" (cases run one by one), "batches"}``.

    Raises:
        ParamError: ``folder`` holds another sweep.
    """
    from .export.write import write_atomic
    from .sweeps import _check_definition, _executor, _progress, definition, wind_down

    jobs = jobs or os.cpu_count() or 1
    t0 = time.perf_counter()
    want = definition(cases, merged, True, False)
    if folder.exists():
        _check_definition(folder, want)
    keyer = _Keys(merged, cases, True)
    pool, cluster = _executor("serial" if jobs == 1 and executor == "process" else executor, jobs, scheduler)
    t1 = time.perf_counter()
    folder.mkdir(parents=True, exist_ok=True)
    _check_definition(folder, want)
    batch = batch or batch_size(cases.count)
    ranges = [(s, min(s + batch, cases.count)) for s in range(0, cases.count, batch)]
    results, tasks = [], []
    for s, e in ranges:
        done = batch_file(folder, s, e).exists() and _finished(folder, s, e, keyer.of(cases, s, e))
        if done:
            results.append(done)
        else:
            tasks.append((merged, cases.slice(s, e), s))
    bar = _progress(cases.count, sum(r["count"] for r in results)) if progress else None
    try:
        for res in _results(pool, tasks):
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


def _results(pool, tasks):
    if pool is None:
        yield from map(run_batch, tasks)
    elif hasattr(pool, "gather"):  # dask
        from dask.distributed import as_completed

        for fut in as_completed(pool.map(run_batch, tasks, pure=False)):
            yield fut.result()
    else:
        from concurrent.futures import as_completed

        for fut in as_completed([pool.submit(run_batch, t) for t in tasks]):
            yield fut.result()


def batch_files(folder: Path) -> list[Path]:
    """The finished batches, in case order."""
    return sorted((folder / "batches").glob("rows-*.parquet"))


#: Charts draw at most this many rows (evenly spaced by case): a picture of a
#: million points says no more than one of twenty thousand, and costs minutes.
CHART_ROWS = 20000


def finish(folder: Path, target: Path, varied: list[str]) -> list[Path]:
    """Write the table (Parquet, CSV) and the charts from the batch files of the work
    folder ``folder``, streaming, then put it at ``target`` in one step."""
    import pyarrow as pa
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    from .export.write import install, write_atomic
    from .sweeps import METRICS, PARAMS, charts

    files = batch_files(folder)
    total, filled = 0, dict.fromkeys(PARAMS, 0)
    for f in files:  # which parameters any row has, from the files' footers (no column read)
        meta = pq.ParquetFile(f).metadata
        total += meta.num_rows
        where = {meta.schema.column(j).name: j for j in range(meta.num_columns)}
        for g in range(meta.num_row_groups):
            group = meta.row_group(g)
            for name in PARAMS:
                stats = group.column(where[name]).statistics
                nulls = stats.null_count if stats is not None and stats.has_null_count else 0
                filled[name] += group.num_rows - nulls
    names = list(METRICS) + [k for k in PARAMS if filled[k]]
    step = max(1, math.ceil(total / CHART_ROWS))
    sample, seen = [], 0
    parquet_tmp, csv_tmp = folder / ".results.parquet.part", folder / ".results.csv.part"
    writer = pq.ParquetWriter(parquet_tmp, pa.schema([schema().field(n) for n in names]))
    try:
        with open(csv_tmp, "wb") as out:
            out.write((",".join(names) + "\n").encode())
            for f in files:
                t = pq.read_table(f).select(names)
                writer.write_table(t)
                pacsv.write_csv(t, out, pacsv.WriteOptions(include_header=False))
                first = (-seen) % step
                if first < t.num_rows:
                    sample.extend(t.take(np.arange(first, t.num_rows, step)).to_pylist())
                seen += t.num_rows
    finally:
        writer.close()
    os.replace(parquet_tmp, folder / "results.parquet")
    os.replace(csv_tmp, folder / "results.csv")
    note = f"every {step}th of {total} cases" if step > 1 else ""
    pictures = charts(sample, varied, note)
    for name, data in pictures.items():
        write_atomic(folder / name, data)
    install(folder, target)
    return [target / name for name in ("results.csv", "results.parquet", *pictures)]


def table(folder: Path):
    """Every row of a batched sweep, by case, as one pyarrow Table (the Python API's)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    files = batch_files(folder)
    return pa.concat_tables([pq.read_table(f) for f in files]) if files else schema().empty_table()


def rows(folder: Path) -> list[dict]:
    """Every row of a (small) batched sweep, by case, as dicts: for tests and the bench."""
    return table(folder).to_pylist()
