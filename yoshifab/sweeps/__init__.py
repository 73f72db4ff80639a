"""Design-parameter sweeps: cases -> rows, in parallel, resumable, to a table.

The stages, each a module: ``cases`` (axes, case files, keys, the sweep's
definition), ``record`` (one case, the row of record), ``metrics`` (its
closed-form areas), ``arrays`` (the same row for many cases in numpy),
``executors`` (serial, processes or Dask: one dispatcher), the two runners
``percase`` (full builds, a JSON line per case) and ``batches`` (metrics-only
cases in Parquet batches), ``tables`` / ``charts`` (the outputs) and ``painter``
(the charts' own process). :func:`run_sweep` chooses the runner; :func:`sweep` is
the Python API.

The stages are imported where they are used, not with the package: a sweep
that draws its charts forks the charts' process first thing, and that process
(numpy and matplotlib, ~0.45 s) is then under way while this one imports the
rest (numpy, pyarrow, the kinematics, ~0.2 s) and computes the rows.
"""

from __future__ import annotations

import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable

from ..errors import ParamError
from ..params import ALIASES
from . import painter

__all__ = ["SweepResult", "run_sweep", "sweep"]


@dataclass(frozen=True)
class SweepResult:
    """What a sweep wrote and how its cases came out."""

    written: list[Path]
    count: int
    counts: dict[str, int]   # status -> cases


def run_sweep(vary: list[str], cases_file: Path | None, profile: str, overrides: dict, *, zip_axes: bool = False,
              metrics_only: bool = False, write: bool = False, jobs: int | str | None = None, executor: str = "process",
              scheduler: str | None = None, resume: bool = False, out: Path = Path("out"),
              name: str = "default", draw: bool = True, mechanics: bool = False) -> SweepResult:
    """Run a sweep into ``OUT/sweep-NAME/``: the rows, the table and the charts.

    Metrics-only sweeps run as array math in batches (``batches.py``); full
    ones case by case (``percase.py``). Nothing is written until the cases
    are known to parse; the visible folder changes only when all is done;
    the charts are drawn after (``draw=False``: none, for scripts).

    Raises:
        ParamError: a bad axis, case file, override, executor or resume.
    """
    artist = painter.start(_pictures, _prepare) if draw and metrics_only else None
    try:
        count, counts, written = _run(vary, cases_file, profile, overrides, zip_axes, metrics_only, write, jobs,
                                      executor, scheduler, resume, out, name, draw, mechanics, artist)
    finally:
        if artist is not None:
            artist.close()
    return SweepResult(written, count, counts)


def _run(vary, cases_file, profile, overrides, zip_axes, metrics_only, write, jobs, executor, scheduler, resume,
         out, name, draw, mechanics, artist) -> tuple[int, dict, list[Path]]:
    """:func:`run_sweep`'s work (``artist``: the charts' process, or None): the case count,
    the counts by status and the files written."""
    from . import batches, percase, tables
    from .cases import Cases, base_profile, cases_from_file, check_kind, parse_axis

    if isinstance(jobs, str):  # as the command line gives it
        if not jobs.strip().isdigit() or not int(jobs):
            raise ParamError("jobs", f"{jobs!r} is not a positive integer", "give --jobs 2")
        jobs = int(jobs)
    axes = dict(parse_axis(v) for v in vary)
    if cases_file is not None and vary:
        raise ParamError("vary", "give --vary axes or --cases FILE, not both", "drop one")
    case_set = Cases.listed(cases_from_file(Path(cases_file))) if cases_file is not None else Cases.grid(axes, zip_axes)
    if not case_set.count:
        raise ParamError("vary", "no cases", "give --vary KEY=... or --cases FILE")
    for key, values in axes.items():  # a number where a number goes, before any case runs
        for value in values:
            check_kind("vary", "", key, value)
    merged = base_profile(profile, overrides)
    if write and metrics_only:
        raise ParamError("write", "--write needs full builds", "drop --metrics-only")
    if mechanics and not metrics_only:
        raise ParamError("mechanics", "the stiffness columns come with metrics-only sweeps", "add --metrics-only")
    if executor not in ("process", "dask", "serial"):
        raise ParamError("executor", f"{executor!r}", "use process, dask or serial")
    folder = Path(out) / f"sweep-{name}"
    copied = resume and not tables.work_folder(folder).exists()
    work = tables.start(folder, resume)  # the rows go there; the folder changes only when all is done
    try:
        if metrics_only:
            done = batches.run(case_set, merged, work, jobs, executor, scheduler, mechanics=mechanics,
                               busy=0 if artist is None else 1)
            count, counts = done["count"], done["counts"]
        else:
            rows = percase.run(case_set.dicts(0, case_set.count), merged, work, metrics_only, write, jobs,
                               executor, scheduler)
            count, counts = len(rows), {}
            for r in rows:
                counts[r["status"]] = counts.get(r["status"], 0) + 1
    except ParamError:
        if copied:
            shutil.rmtree(work, ignore_errors=True)
        raise
    varied = list(axes) or list(case_set.keys)
    written = (tables.finish_batches(work, folder, varied, draw, artist) if metrics_only
               else tables.finish(rows, folder, varied, work, draw))
    return count, counts, written


def _prepare():
    """The charts' process's first work (``charts.prepare``), imported there."""
    from .charts import prepare

    return prepare()


def _pictures(*args, ready=None) -> dict[str, bytes]:
    """The charts' process's drawing (``charts.pictures``, two cores), imported there."""
    from .charts import pictures

    return pictures(*args, spread=painter.spread, ready=ready)


def sweep(axes: dict[str, Iterable], params: dict | None = None, profile: str = "table2", zip_axes: bool = False,
          metrics_only: bool = True, jobs: int | None = 1, executor: str = "process", folder: Path | None = None,
          mechanics: bool = False):
    """The Python API: a sweep to a pyarrow Table (nothing written unless ``folder``); ``mechanics``
    adds the linear stiffness columns of state 111 (metrics-only)."""
    from . import batches, percase, tables
    from .cases import Cases, base_profile, grid

    merged = base_profile(profile, params or {})
    resolved = {ALIASES.get(k, k): list(v) for k, v in axes.items()}

    def go(where: Path):
        if metrics_only:
            batches.run(Cases.grid(resolved, zip_axes), merged, where, jobs, executor, progress=False,
                        mechanics=mechanics)
            return batches.table(where)
        return tables.table(percase.run(grid(resolved, zip_axes), merged, where, False, False, jobs, executor,
                                        progress=False))

    if folder is None:
        with tempfile.TemporaryDirectory() as tmp:
            return go(Path(tmp))
    return go(Path(folder))
