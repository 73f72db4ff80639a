"""Design-parameter sweeps: cases -> rows, in parallel, resumable, to a table.

A sweep is a list of cases (each a dict of parameter overrides) over a base
profile. Each case becomes one row: its parameters, a status (pass, warn,
fail, or invalid / error with the reason), and the numbers a designer
compares. ``metrics_only`` skips the solids and the sheet's overlays: closed-form
areas, volumes and masses (``metrics.py``), kinematics, and every check that
needs no solid; a full case is a
whole build, optionally written to ``OUT/sweep-NAME/case-XXXX/``.

Rows are appended, one JSON line each, to ``rows.jsonl`` as cases finish, so
an interrupted sweep resumes where it stopped and a finished one re-runs
nothing. Each row carries its ``key``, a hash of the whole case (the base
profile with the case's overrides, and the depth), and ``sweep.json`` beside
the rows holds the sweep's definition: a resume into a folder whose sweep
was another one is refused, and a row is only ever taken for the very case
it was computed for. The table (CSV and Parquet) and the charts are made from those rows.
Cases run in worker processes (``concurrent.futures``) or on Dask
distributed (a ``LocalCluster`` or a scheduler address).
"""

from __future__ import annotations

import csv
import hashlib
import io
import itertools
import json
import math
import os
import shutil
import time
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any, Iterable


from .export.png import figure_png

import numpy as np

from .errors import ParamError
from .params import ALIASES, GOLDEN_BETA_DEG, Params, _set, load_profile, load_toml, make_params

#: Columns every row has, in this order (parameters follow).
METRICS = ("case", "key", "status", "reasons", "w_mm", "folded_height_per_module_mm", "folded_length_mm", "stroke_3_modules_mm", "tilt_deg", "fold_margin_mm",
           "mass_tpu_g", "mass_nylon_g", "sheet_x_mm", "sheet_y_mm", "fits_bed", "triangles", "seconds")
PARAMS = tuple(f for f in Params.__dataclass_fields__ if f not in ("printer", "tpu", "nylon"))
TIMING = ("seconds",)


# ----- defining a sweep -----

def parse_axis(spec: str) -> tuple[str, list]:
    """``beta=31.72:45:0.5`` (start:stop:step, stop included) or ``length=40,50,60``."""
    key, sep, values = spec.partition("=")
    key = ALIASES.get(key.strip(), key.strip())
    if not sep or not key or not values.strip():
        raise ParamError("vary", f"{spec!r} is not KEY=START:STOP:STEP or KEY=V1,V2,...",
                         "give e.g. --vary beta=31.72:45:0.5 or --vary length=40,50,60")
    if key not in PARAMS:
        raise ParamError(f"vary {key}", "unknown parameter", f"use one of: {', '.join(PARAMS)}")
    if ":" in values:
        try:
            start, stop, step = (float(v) for v in values.split(":"))
        except ValueError:
            raise ParamError(f"vary {key}", f"{values!r} is not START:STOP:STEP",
                             f"give e.g. {key}=31.72:45:0.5") from None
        if not step > 0 or stop < start:
            raise ParamError(f"vary {key}", "needs STEP > 0 and STOP >= START", f"give e.g. {key}=31.72:45:0.5")
        count = int(math.floor((stop - start) / step + 1e-9)) + 1
        return key, [round(start + i * step, 12) for i in range(count)]
    return key, [v.strip() for v in values.split(",") if v.strip()]


def grid(axes: dict[str, list], zip_axes: bool = False) -> list[dict]:
    """The cases of some axes: their product, or (``zip_axes``) paired in order."""
    keys = list(axes)
    if zip_axes:
        lengths = {len(v) for v in axes.values()}
        if len(lengths) > 1:
            raise ParamError("zip", f"axes of different lengths {sorted(lengths)}", "give axes of one length")
        combos = zip(*axes.values())
    else:
        combos = itertools.product(*axes.values())
    return [dict(zip(keys, c)) for c in combos]


def cases_from_file(path: Path) -> list[dict]:
    """Cases from a CSV (a header of parameter names) or a TOML file ([[case]] tables).

    Every key must be a parameter and every value of its kind (a number where
    a number goes) before a single case runs; out-of-bound values are fine
    here (a sweep records refused designs as rows).
    """
    from .inputs import InputError, read_cases_csv

    path = Path(path)
    if path.suffix.lower() == ".csv":
        rows = [{ALIASES.get(k, k): v for k, v in row.items() if v != ""} for row in read_cases_csv(path)]
        first_row = 2
    else:
        data = load_toml(path)
        if set(data) - {"case"} or not isinstance(data.get("case", []), list):
            raise InputError(str(path), "has tables other than [[case]]", "list the cases as [[case]] tables")
        rows = [{ALIASES.get(k, k): v for k, v in c.items()} if isinstance(c, dict) else c for c in data.get("case", [])]
        first_row = 1
    for i, row in enumerate(rows):
        where = f"{'row' if first_row == 2 else 'case'} {i + first_row}"
        if not isinstance(row, dict):
            raise InputError(str(path), f"{where} is not a table", "give each case as a [[case]] table")
        for key, value in row.items():
            check_kind(path, where, key, value)
    return rows


def check_kind(path, where: str, key: str, value) -> None:
    """A case value parses as its parameter's kind: the parameter model's own
    coercion without its bounds (bounds are the case's own business: a sweep
    records refused designs as rows)."""
    from dataclasses import fields, replace

    from .inputs import InputError
    from .params import Material, Printer, _coerce

    head, _, tail = key.partition(".")
    cls = {"printer": Printer, "tpu": Material, "nylon": Material}.get(head) if tail else Params
    name = tail or key
    spec = next((f.metadata.get("spec") for f in fields(cls) if f.name == name), None) if cls else None
    prefix = f"{where}: " if where else ""
    if spec is None:
        raise InputError(str(path), f"{prefix}{key!r} is not a parameter", "use the keys of the parameter table")
    try:
        _coerce(key, replace(spec, lo=None, hi=None), value)
    except ParamError as exc:
        raise InputError(str(path), f"{prefix}{key}: {exc.message}", exc.fix) from None


# ----- one case -----

def _status(findings) -> tuple[str, str]:
    from .checks import verdict

    v = verdict(findings).value
    reasons = sorted({f.check for f in findings if f.severity.value in ("warn", "fail")})
    return ("pass" if v in ("pass", "info") else v), ";".join(reasons)


def _kinematics(p: Params) -> dict:
    from .kinematics import folded_state, one_popout

    from .kinematics.hinge import fold_report

    fold = folded_state(p.n, p.beta_deg)
    tan_b = math.tan(math.radians(p.beta_deg))
    tilt = margin = None
    if p.n == 3 and p.beta_deg >= GOLDEN_BETA_DEG:
        tilt = math.degrees(one_popout(p.beta_deg)["gamma"])
        margin = fold_report(p.beta_deg, p.d1_mm, p.d2_mm, p.d3_mm, p.t1_mm, p.t2_mm, p.t3_mm).margin_mm
    return {"folded_height_per_module_mm": fold.height_over_L * p.length_mm,
            "folded_length_mm": p.modules * fold.height_over_L * p.length_mm,
            "stroke_3_modules_mm": 3 * p.length_mm * (tan_b - fold.height_over_L), "tilt_deg": tilt,
            "fold_margin_mm": margin}


def _as_kind(key: str, value: Any) -> Any:
    """An override as its parameter's kind, bounds aside (an invalid case's row keeps
    ``length_mm=-1`` a number, so a column holds one type); None if it is not one."""
    if value is None:
        return None
    from dataclasses import replace

    from .params import _coerce

    spec = Params.__dataclass_fields__[key].metadata["spec"]
    try:
        return _coerce(key, replace(spec, lo=None, hi=None), value)
    except ParamError:
        return None


def run_case(job: tuple) -> dict:
    """One row. ``job`` is (index, key, overrides, profile mapping, metrics_only, write_dir or None)."""
    index, key, overrides, merged, metrics_only, write_dir = job
    t = time.perf_counter()
    row: dict[str, Any] = {k: None for k in METRICS}
    row.update({"case": index, "key": key, **{k: _as_kind(k, overrides.get(k)) for k in PARAMS}})
    try:
        p = make_params(merged, overrides)
        row.update({k: v for k, v in asdict(p).items() if k in PARAMS})
        if metrics_only:
            row.update(_metrics_only(p))
        else:
            row.update(_full(p, write_dir, index))
        row.update(_kinematics(p))
    except ParamError as exc:
        row.update(status="invalid", reasons=str(exc))
    except Exception as exc:  # a case that breaks is a row, and the sweep goes on
        row.update(status="error", reasons=f"{type(exc).__name__}: {exc}")
    row["seconds"] = round(time.perf_counter() - t, 6)
    return row


def _masses(p: Params, volumes: dict) -> dict:
    return {"mass_tpu_g": volumes["tpu"] * p.tpu.density_g_cm3 / 1000,
            "mass_nylon_g": volumes["nylon"] * p.nylon.density_g_cm3 / 1000}


def _sheet(p: Params, lo, hi) -> dict:
    sx, sy = float(hi[0] - lo[0]), float(hi[1] - lo[1])
    bx, by = p.printer.bed_x_mm, p.printer.bed_y_mm
    return {"sheet_x_mm": sx, "sheet_y_mm": sy, "fits_bed": bool((sx <= bx and sy <= by) or (sx <= by and sy <= bx))}


def _metrics_only(p: Params) -> dict:
    """Closed-form areas and checks (``metrics.py``): no overlay of the sheet, no solid."""
    from .bounds import check_design
    from .metrics import metrics_findings, plan_metrics, volumes
    from .pattern import layout

    pat = layout(p)
    module = layout(replace(p, modules=1))
    check_design(p, module)
    a = plan_metrics(p, module, pat)
    status, reasons = _status(metrics_findings(p, pat, a))
    return {"status": status, "reasons": reasons, "w_mm": pat.w, **_masses(p, volumes(p, a)),
            **_sheet(p, np.array(a["sheet_lo"]), np.array(a["sheet_hi"]))}


def _full(p: Params, write_dir, index: int) -> dict:
    from .pipeline import build, sheet_box, write

    b = build(p, name=f"case-{index:04d}")
    if write_dir is not None:
        write(b, write_dir)
    status, reasons = _status(b.findings)
    d = b.report["derived"]
    return {"status": status, "reasons": reasons, "w_mm": b.pattern.w, **_masses(p, d["volume_mm3"]),
            **_sheet(p, *sheet_box(b.regions)), "triangles": sum(d["triangles"].values())}


# ----- running -----

def _canonical(value: Any) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"), default=str)


def case_key(merged: dict, overrides: dict, metrics_only: bool) -> str:
    """A hash of everything a row depends on: the base profile with the case's
    overrides applied, and whether it is a metrics-only or a full case."""
    m = {"design": dict(merged.get("design", {})), "printer": dict(merged.get("printer", {})),
         "materials": {k: dict(v) for k, v in merged.get("materials", {}).items()}}
    for k, v in overrides.items():
        try:
            _set(m, k, v)
        except ParamError:  # an unknown key is the case's own error; keep it in the hash as given
            m.setdefault("unknown", {})[k] = v
    blob = _canonical({"case": m, "metrics_only": bool(metrics_only)})
    return hashlib.sha256(blob.encode()).hexdigest()[:20]


def definition(cases: list[dict], merged: dict, metrics_only: bool, write: bool) -> dict:
    """What a sweep is, as stored in ``sweep.json`` (JSON-ready, canonical)."""
    listed = cases.definition() if hasattr(cases, "definition") else cases  # a grid by its axes
    return json.loads(_canonical({"base": merged, "cases": listed, "metrics_only": bool(metrics_only),
                                  "write": bool(write)}))


def _difference(old: dict, new: dict) -> str:
    """The first thing two sweep definitions disagree on, in words."""
    for key in ("metrics_only", "write"):
        if old.get(key) != new.get(key):
            return f"{key} was {old.get(key)}, now {new.get(key)}"
    if old.get("base") != new.get("base"):
        for table in sorted(set(old.get("base", {})) | set(new.get("base", {}))):
            a, b = old.get("base", {}).get(table, {}), new.get("base", {}).get(table, {})
            for k in sorted(set(a) | set(b)):
                if a.get(k) != b.get(k):
                    return f"the base {table}.{k} was {a.get(k)!r}, now {b.get(k)!r}"
        return "the base profile differs"
    a, b = old.get("cases", []), new.get("cases", [])
    if isinstance(a, dict) or isinstance(b, dict):  # grids, by their axes
        a = a.get("axes", a) if isinstance(a, dict) else a
        b = b.get("axes", b) if isinstance(b, dict) else b
        if isinstance(a, dict) and isinstance(b, dict):
            for k in sorted(set(a) | set(b)):
                if a.get(k) != b.get(k):
                    return f"its axis {k} was {a.get(k)}, now {b.get(k)}"
        return "its cases were another set"
    for i, (x, y) in enumerate(zip(a, b)):
        if x != y:
            return f"case {i} was {x}, now {y}"
    return f"it had {len(a)} cases, now {len(b)}"


def _check_definition(folder: Path, want: dict) -> None:
    """Store the sweep's definition, or refuse a folder that holds another sweep."""
    from .export.write import write_atomic

    path, rows = folder / "sweep.json", folder / "rows.jsonl"
    if path.exists():
        try:
            have = json.loads(path.read_text())
        except (OSError, ValueError):
            have = None
        if have != want:
            why = _difference(have, want) if isinstance(have, dict) else "its sweep.json is unreadable"
            raise ParamError("resume", f"{folder} holds another sweep ({why})",
                             "drop --resume to start it over, or give a new --name")
        return
    if rows.exists() and rows.stat().st_size:
        raise ParamError("resume", f"{folder} has rows but no sweep.json, so what they are of is unknown",
                         "drop --resume to start it over, or give a new --name")
    write_atomic(path, (json.dumps(want, indent=1, sort_keys=True) + "\n").encode())


def _done(rows_path: Path) -> dict[str, dict]:
    """Rows already finished, by case key (a torn last line from a kill is ignored)."""
    out = {}
    if rows_path.exists():
        for line in rows_path.read_text().splitlines():
            try:
                row = json.loads(line)
            except json.JSONDecodeError:
                continue
            if isinstance(row, dict) and isinstance(row.get("key"), str):
                out[row["key"]] = row
    return out


def warm_up() -> None:
    """Import what a case needs (a Dask worker starts empty; a forked pool worker has it already)."""
    import shapely  # noqa: F401

    from . import bounds, metrics, pattern, pipeline  # noqa: F401
    from .kinematics import hinge, popout  # noqa: F401


def _executor(kind: str, jobs: int, scheduler: str | None):
    if kind == "dask" or scheduler:
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError:
            raise ParamError("executor", "dask needs Dask distributed, which is not installed",
                             "pip install 'yoshifab[sweep]', or use --executor process") from None

        if scheduler:
            client, cluster = Client(scheduler), None
        else:
            import dask

            # A worker's statistical profiler samples its threads every 10 ms (GIL time taken
            # from the cases), and Dask's MALLOC_TRIM_THRESHOLD_ makes glibc map and unmap
            # every numpy temporary: both cost a batch of array math ~10-20 % here. Its
            # event-loop health tick (every 20 ms), system monitor (psutil, every 0.5 s)
            # and memory monitor (every 0.1 s, in each worker and nanny) wake every process
            # to take the GIL or a core from the cases; slowed to 1-2 s (they drive the
            # dashboard and memory limits, which a sweep of bounded batches does not need
            # at that pace), Dask / pool on array math measured 1.01-1.08 against 0.92
            # (bench.dask_ratio, three interleaved pairs each, README).
            with dask.config.set({"distributed.worker.profile.enabled": False,
                                  "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
                                  "distributed.admin.tick.interval": "1s",
                                  "distributed.admin.system-monitor.interval": "2s",
                                  "distributed.worker.memory.monitor-interval": "2s"}):
                cluster = LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True, dashboard_address=None)
            client = Client(cluster)
        client.run(warm_up)  # every worker imports what a case needs now, not inside the first chunk
        return client, cluster
    if kind == "process":
        from concurrent.futures import ProcessPoolExecutor

        return ProcessPoolExecutor(max_workers=jobs), None
    if kind == "serial":
        return None, None
    raise ParamError("executor", f"{kind!r} is not an executor", "use serial, process or dask")


def run(cases: list[dict], merged: dict, folder: Path, metrics_only: bool = True, write: bool = False,
        jobs: int | None = None, executor: str = "process", scheduler: str | None = None,
        progress: bool = True, stop_after: int | None = None, timings: dict | None = None,
        chunk: int | None = None) -> list[dict]:
    """Run every case not yet in ``folder/rows.jsonl``; return all rows by case.

    Rows are matched to cases by their key (:func:`case_key`), never by
    position; a folder that holds another sweep (``sweep.json``) is refused.

    Args:
        stop_after: stop once this many new rows are in (tests use it to
            interrupt a sweep as a kill would).
        chunk: cases per worker task (default: sized from the first cases' measured cost).
        timings: filled with ``startup_s`` (the executor) and ``run_s`` (the
            cases, once it is up), for the benchmarks.

    Raises:
        ParamError: ``folder`` holds the rows of a different sweep.
    """
    jobs = jobs or os.cpu_count() or 1
    t0 = time.perf_counter()
    want = definition(cases, merged, metrics_only, write)
    keys = [case_key(merged, c, metrics_only) for c in cases]
    if folder.exists():
        _check_definition(folder, want)  # before any worker starts: a refused resume costs nothing
    pool, cluster = _executor("serial" if jobs == 1 and executor == "process" else executor, jobs, scheduler)
    t1 = time.perf_counter()
    folder.mkdir(parents=True, exist_ok=True)  # only once the executor exists: a refused run writes nothing
    _check_definition(folder, want)
    rows_path = folder / "rows.jsonl"
    done = _done(rows_path)
    todo = [(i, keys[i], c, merged, metrics_only, (folder if write else None))
            for i, c in enumerate(cases) if keys[i] not in done]
    new = 0
    bar = _progress(len(cases), len(done)) if progress else None
    try:
        with open(rows_path, "a") as out:
            if rows_path.stat().st_size and not rows_path.read_bytes().endswith(b"\n"):
                out.write("\n")  # end a line torn by a kill, so the next row starts clean
            for row in _results(pool, todo, jobs, chunk):
                out.write(json.dumps(row, sort_keys=True) + "\n")  # one line, one write: a kill tears at most it
                out.flush()
                done[row["key"]] = row
                new += 1
                if bar:
                    bar[0].advance(bar[1])
                if stop_after is not None and new >= stop_after:
                    break
    finally:
        wind_down(timings, t0, t1, bar, pool, cluster)
    return [{**done[k], "case": i} for i, k in enumerate(keys) if k in done]


def wind_down(timings: dict | None, t0: float, t1: float, bar, pool, cluster) -> None:
    """The end of a run, however it ends: its timings (start-up ``t0..t1``, the run since),
    the progress bar stopped, the executor closed (pending work is dropped)."""
    if timings is not None:
        timings.update(startup_s=t1 - t0, run_s=time.perf_counter() - t1)
    if bar:
        bar[0].stop()
    if pool is not None:
        (pool.close() if hasattr(pool, "gather") else pool.shutdown(cancel_futures=True))
    if cluster is not None:
        cluster.close()


#: A worker's task runs cases for about this long: scheduler and pickling costs
#: (a Dask round trip is milliseconds) stay a few per cent of it.
TASK_SECONDS = 0.5
#: Chunks per worker at least, so the last ones balance.
CHUNKS_PER_WORKER = 4


def run_chunk(jobs: list[tuple]) -> list[dict]:
    """A worker's task: a partition of cases, run in turn."""
    return [run_case(job) for job in jobs]


def chunk_size(seconds_per_case: float, cases: int, workers: int) -> int:
    """Cases per task from the measured per-case cost: about TASK_SECONDS of work, and at least
    CHUNKS_PER_WORKER tasks a worker while there are cases enough."""
    by_cost = max(1, int(TASK_SECONDS / max(seconds_per_case, 1e-6)))
    by_balance = max(1, math.ceil(cases / (CHUNKS_PER_WORKER * max(workers, 1))))
    return min(by_cost, by_balance)


def _results(pool, todo, workers: int = 1, chunk: int | None = None):
    """Rows as they finish, in chunks of ``chunk`` cases, or: the first two cases run here, timed
    (the first also pays for warming up), and the faster sizes the chunks sent out."""
    if pool is None or not todo:
        yield from map(run_case, todo)
        return
    rest, size = todo, chunk
    if size is None:  # measure the cost here, on the first two cases
        cost = math.inf
        for job in todo[:2]:
            t = time.perf_counter()
            yield run_case(job)
            cost = min(cost, time.perf_counter() - t)
        rest = todo[2:]
        size = chunk_size(cost, len(rest), workers)
    chunks = [rest[i:i + size] for i in range(0, len(rest), size)]
    if hasattr(pool, "gather"):  # dask
        from dask.distributed import as_completed

        for fut in as_completed(pool.map(run_chunk, chunks, pure=False)):
            yield from fut.result()
    else:
        from concurrent.futures import as_completed

        for fut in as_completed([pool.submit(run_chunk, c) for c in chunks]):
            yield from fut.result()


def _progress(total: int, already: int):
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, ProgressColumn, TextColumn, TimeRemainingColumn
    from rich.text import Text

    class Rate(ProgressColumn):
        def render(self, task):
            return Text(f"{task.speed:.1f} cases/s" if task.speed else "- cases/s")

    prog = Progress(TextColumn("sweep"), BarColumn(), MofNCompleteColumn(), Rate(), TimeRemainingColumn())
    task = prog.add_task("sweep", total=total, completed=already)
    prog.start()
    return prog, task


# ----- the table and charts -----

def columns(rows: list[dict]) -> list[str]:
    return list(METRICS) + [k for k in PARAMS if any(r.get(k) is not None for r in rows)]


def csv_bytes(rows: list[dict]) -> bytes:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=columns(rows), extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow(r)
    return buf.getvalue().encode()


def table(rows: list[dict]):
    """The rows as a pyarrow Table."""
    import pyarrow as pa

    return pa.Table.from_pylist([{k: r.get(k) for k in columns(rows)} for r in rows])


def parquet_bytes(rows: list[dict]) -> bytes:
    import pyarrow.parquet as pq

    buf = io.BytesIO()
    pq.write_table(table(rows), buf)
    return buf.getvalue()


def charts(rows: list[dict], varied: list[str], note: str = "") -> dict[str, bytes]:
    """PNG charts from the table: each metric against each varied parameter,
    a pass/fail map over the first two axes, build time against triangles
    (``note``: what sample of the rows they are, for a figure's title)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = {}
    metrics = ("w_mm", "folded_height_per_module_mm", "stroke_3_modules_mm", "tilt_deg", "fold_margin_mm",
               "mass_tpu_g", "mass_nylon_g")
    ok = [r for r in rows if r["status"] in ("pass", "warn", "fail")]
    for key in varied:
        others = [k for k in varied if k != key]
        groups: dict[tuple, list] = {}
        for r in ok:
            if r.get(key) is not None:
                groups.setdefault(tuple(r.get(k) for k in others), []).append(r)
        fig, axes = plt.subplots(2, 4, figsize=(15, 6.5), dpi=100)
        for ax, m in zip(axes.ravel(), metrics):
            if len(groups) > 40:  # too many lines to follow: every case a dot
                pts = [(float(r[key]), r[m]) for r in ok if r.get(key) is not None and r.get(m) is not None]
                if pts:
                    ax.plot(*zip(*pts), ".", ms=1.5, alpha=0.3, rasterized=True)
                ax.set_xlabel(key)
                ax.set_ylabel(m)
                continue
            for g, members in sorted(groups.items(), key=lambda kv: str(kv[0])):
                pts = sorted((float(r[key]), r[m]) for r in members if r.get(m) is not None)
                if pts:
                    label = ", ".join(f"{k}={v:g}" if isinstance(v, (int, float)) else f"{k}={v}"
                                      for k, v in zip(others, g)) or None
                    ax.plot(*zip(*pts), ".-", ms=4, lw=0.8, label=label)
            ax.set_xlabel(key)
            ax.set_ylabel(m)
        spare = axes.ravel()[-1]
        spare.axis("off")
        handles, labels = next((a.get_legend_handles_labels() for a in axes.ravel() if a.get_legend_handles_labels()[0]),
                               ([], []))
        if 1 < len(groups) <= 40 and handles:  # one legend for the figure, in its spare panel
            spare.legend(handles, labels, loc="center", fontsize=7, ncol=2 if len(groups) > 10 else 1,
                         title=f"one line per {', '.join(others)}", title_fontsize=8)
        elif len(groups) > 40:  # too many series for a legend: say what the lines are
            axes.ravel()[-1].text(0, 0.5, f"a dot per case: {len(groups)} values of\n{', '.join(others)}", fontsize=9)
        if note:
            fig.suptitle(note, fontsize=9)
        fig.tight_layout()
        out[f"metrics-vs-{key}.png"] = figure_png(fig)
    if len(varied) >= 2:
        a, b = varied[:2]
        base = {"pass": "tab:green", "warn": "tab:orange", "fail": "tab:red", "invalid": "lightgrey", "error": "black"}
        markers = "sodv^<>pPX*h"
        fig, ax = plt.subplots(figsize=(7.5, 5.5), dpi=100)
        kinds = sorted({(r["status"], r.get("reasons") or "") for r in rows}, key=lambda sr: (list(base).index(sr[0])
                                                                                         if sr[0] in base else 9, sr[1]))
        for i, (status, reasons) in enumerate(kinds):
            pts = [(float(r[a]), float(r[b])) for r in rows if r["status"] == status and (r.get("reasons") or "") == reasons
                   and r.get(a) is not None and r.get(b) is not None]
            if pts:
                label = f"{status}: {reasons.replace(';', ', ')}" if reasons else status
                ax.scatter(*zip(*pts), c=base.get(status, "tab:blue"), s=22, label=label[:70],
                           marker=markers[i % len(markers)], edgecolors="k", linewidths=0.2)
        ax.set_xlabel(a)
        ax.set_ylabel(b)
        ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.01, 1.0))
        ax.set_title("status over the first two axes (one entry per status and reasons)"
                     + (f"\n{note}" if note else ""), fontsize=9)
        fig.tight_layout()
        out["status-map.png"] = figure_png(fig)
    timed = [(r["triangles"], r["seconds"]) for r in rows if r.get("triangles")]
    if timed:
        fig, ax = plt.subplots(figsize=(6, 4.5), dpi=100)
        ax.plot(*zip(*timed), "o", ms=4)
        ax.set_xlabel("triangles (TPU + nylon)")
        ax.set_ylabel("case seconds")
        ax.set_title("build time against triangle count")
        out["time-vs-triangles.png"] = figure_png(fig)
    return out


def work_folder(folder: Path) -> Path:
    """Where a sweep into ``folder`` keeps its rows until it is complete: hidden beside it."""
    return folder.with_name(f".{folder.name}.work")


def start(folder: Path, resume: bool) -> Path:
    """The work folder of a sweep into ``folder``.

    A fresh sweep starts an empty one; ``resume`` continues the one a killed
    sweep left, or copies the folder's finished rows to go on from. The
    visible folder is not touched until :func:`finish` puts the complete set
    in its place, so a kill at any moment leaves the previous results whole.
    """
    work = work_folder(folder)
    if not resume:
        shutil.rmtree(work, ignore_errors=True)
    elif not work.exists() and folder.is_dir():
        shutil.copytree(folder, work)  # copies: the rows journal is appended to
    return work


def finish(rows: list[dict], folder: Path, varied: list[str], work: Path | None = None) -> list[Path]:
    """Write the table (CSV, Parquet) and the charts, atomically: with ``work``,
    into the work folder, which then replaces ``folder`` in one step (rows,
    definition, case files and results together)."""
    from .export.write import install, write_atomic, write_files

    files = {"results.csv": csv_bytes(rows), "results.parquet": parquet_bytes(rows), **charts(rows, varied)}
    if work is None:
        return write_files(folder, files)
    for name, data in files.items():
        write_atomic(work / name, data)
    install(work, folder)
    return [folder / name for name in files]


def sweep(axes: dict[str, Iterable], params: dict | None = None, profile: str = "table2", zip_axes: bool = False,
          metrics_only: bool = True, jobs: int | None = 1, executor: str = "process", folder: Path | None = None):
    """The Python API: a sweep to a pyarrow Table (nothing written unless ``folder``);
    metrics-only sweeps run as array math in batches (``sweep_batches.py``)."""
    import tempfile

    from . import sweep_batches as sb

    merged = make_params_profile(profile, params or {})
    resolved = {ALIASES.get(k, k): list(v) for k, v in axes.items()}

    def go(where: Path):
        if metrics_only:
            sb.run(sb.Cases.grid(resolved, zip_axes), merged, where, jobs, executor, progress=False)
            return sb.table(where)
        return table(run(grid(resolved, zip_axes), merged, where, False, False, jobs, executor, progress=False))

    if folder is None:
        with tempfile.TemporaryDirectory() as tmp:
            return go(Path(tmp))
    return go(Path(folder))


def make_params_profile(profile: str, overrides: dict) -> dict:
    """A profile mapping with fixed overrides applied (the sweep's base), checked once:
    a bad ``--set`` is an input error (exit 2), not a sweep of invalid rows."""
    merged = load_profile(profile)
    for k, v in overrides.items():
        _set(merged, k, v)
    make_params(merged)
    return merged
