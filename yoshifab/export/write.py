"""The one place that writes files: atomically, into ``OUT/NAME/``."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_atomic(path: Path, data: bytes) -> None:
    """Write to a temporary file beside ``path``, then rename it over.

    Readers see the old file or the new one, never a part. (No fsync: that
    guards against power loss, not readers, and cost 0.1 s a build here.)
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the usual mode
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_files(directory: Path, files: dict[str, bytes], stale: tuple[str, ...] = ()) -> list[Path]:
    """Write every file atomically (in the given order) and remove stale ones.

    Args:
        directory: target folder, created if missing.
        files: file name -> bytes; report.json should come last so that its
            presence marks a complete set.
        stale: names of earlier outputs that this set replaces by absence
            (a failed build removes the STLs of an earlier good one).
    """
    for name in stale:
        (directory / name).unlink(missing_ok=True)
    written = []
    for name, data in files.items():
        write_atomic(directory / name, data)
        written.append(directory / name)
    return written
