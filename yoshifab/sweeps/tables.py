"""A sweep's table (CSV, Parquet) and where it is put, atomically.

A sweep keeps its rows in a hidden work folder beside the visible one
(:func:`start`); :func:`finish` (per-case rows) and :func:`finish_batches`
(the batched runner's files, streamed in bounded memory) write the table
there and then put the whole folder in place in one step, so a kill at any
moment leaves the previous results whole; the charts are drawn after that
(:func:`draw_charts`), into the folder in place.
"""

from __future__ import annotations

# pyarrow is imported where a table is made (start-up time of the commands that make none).
import csv
import io
import math
import os
import shutil
from pathlib import Path

import numpy as np

from ..export.write import install, write_atomic, write_files
from ..params import DESIGN_KEYS
from .batches import batch_files, read_batch, schema
from .charts import pictures
from .record import METRICS


def columns(rows: list[dict]) -> list[str]:
    return list(METRICS) + [k for k in DESIGN_KEYS if any(r.get(k) is not None for r in rows)]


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


def finish(rows: list[dict], folder: Path, varied: list[str], work: Path | None = None,
           draw: bool = True) -> list[Path]:
    """Write the table (CSV, Parquet), atomically: with ``work``, into the work
    folder, which then replaces ``folder`` in one step (rows, definition, case
    files and results together); then the charts (``draw``), once the rows are safe."""
    files = {"results.csv": csv_bytes(rows), "results.parquet": parquet_bytes(rows)}
    if work is None:
        written = write_files(folder, files)
    else:
        for name, data in files.items():
            write_atomic(work / name, data)
        install(work, folder)
        written = [folder / name for name in files]
    return written + (draw_charts(folder, rows, varied) if draw else [])


def draw_charts(folder: Path, rows: list[dict], varied: list[str], note: str = "") -> list[Path]:
    """The charts of a finished sweep, each written atomically into its folder.

    They are written after the table is in place: a chart is a picture of the
    rows, and a kill while drawing (the slowest part of a small sweep) must
    not cost the rows.
    """
    return write_pictures(folder, pictures(rows, varied, note))


def write_pictures(folder: Path, drawn: dict[str, bytes]) -> list[Path]:
    for name, data in drawn.items():
        write_atomic(folder / name, data)
    return [folder / name for name in drawn]


#: A sweep of at most this many batch files keeps them open while its table is written.
KEEP_OPEN = 64


def _read(f, names: list[str]):
    """A batch file's (a path or an open ``ParquetFile``) columns ``names``, in that order."""
    return (read_batch(f) if isinstance(f, Path) else f.read(columns=names)).select(names)


#: Charts draw at most this many rows (evenly spaced by case): a picture of a
#: million points says no more than one of twenty thousand, and costs minutes.
CHART_ROWS = 20000


def finish_batches(folder: Path, target: Path, varied: list[str], draw: bool = True, artist=None) -> list[Path]:
    """Write the table (Parquet, CSV) from the batch files of the work folder
    ``folder``, streaming, put it at ``target`` in one step, then draw the
    charts (``draw``) from an even sample of the rows: by ``artist`` (a
    ``painter.start``'s, which has matplotlib imported by now) if given."""
    import pyarrow as pa
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    paths = batch_files(folder)
    # A small sweep's files are opened once, for their footers and then their rows (~1 ms a file).
    files = [pq.ParquetFile(f) for f in paths] if len(paths) <= KEEP_OPEN else paths
    total, filled = 0, dict.fromkeys(DESIGN_KEYS, 0)
    for f in files:  # which parameters any row has, from the files' footers (no column read)
        meta = pq.read_metadata(f) if isinstance(f, Path) else f.metadata
        total += meta.num_rows
        where = {meta.schema.column(j).name: j for j in range(meta.num_columns)}
        for g in range(meta.num_row_groups):
            group = meta.row_group(g)
            for name in DESIGN_KEYS:
                stats = group.column(where[name]).statistics
                nulls = stats.null_count if stats is not None and stats.has_null_count else 0
                filled[name] += group.num_rows - nulls
    own = schema()
    extra = [] if not files else [f for f in pq.read_schema(paths[0]) if f.name not in own.names]
    names = list(METRICS) + [k for k in DESIGN_KEYS if filled[k]] + [f.name for f in extra]  # extra: --mechanics
    step = max(1, math.ceil(total / CHART_ROWS))
    early = draw and artist is not None and step == 1
    # Every row a chart's (a small sweep): the rows go to the charts' process first, which draws
    # while the table is written here; the pictures are written once the table is in place.
    held = [_read(f, names) for f in files] if early else None
    if early:
        artist.submit([r for t in held for r in t.to_pylist()], varied, "")
    sample, seen = [], 0
    parquet_tmp, csv_tmp = folder / ".results.parquet.part", folder / ".results.csv.part"
    writer = pq.ParquetWriter(parquet_tmp, pa.schema([own.field(n) for n in names[:len(names) - len(extra)]] + extra))
    try:
        with open(csv_tmp, "wb") as out:
            out.write((",".join(names) + "\n").encode())
            for t in held if early else (_read(f, names) for f in files):
                writer.write_table(t)
                pacsv.write_csv(t, out, pacsv.WriteOptions(include_header=False))
                first = (-seen) % step
                if early or not draw:
                    pass
                elif step == 1:
                    sample.extend(t.to_pylist())
                elif first < t.num_rows:  # (take imports pyarrow.compute: only for a sample)
                    sample.extend(t.take(np.arange(first, t.num_rows, step)).to_pylist())
                seen += t.num_rows
    finally:
        writer.close()
        for f in files:
            if not isinstance(f, Path):
                f.close()
    os.replace(parquet_tmp, folder / "results.parquet")
    os.replace(csv_tmp, folder / "results.csv")
    install(folder, target)
    written = [target / "results.csv", target / "results.parquet"]
    if not draw:
        return written
    if artist is None:
        return written + draw_charts(target, sample, varied, f"every {step}th of {total} cases" if step > 1 else "")
    if not early:
        artist.submit(sample, varied, f"every {step}th of {total} cases")
    return written + write_pictures(target, artist.result())
