"""The one place that writes files: a folder's set of files at once, atomically.

:func:`write_files` writes every file of a set into a hidden folder beside
``OUT/NAME/`` and then puts that folder in its place in one step (Linux's
``renameat2(RENAME_EXCHANGE)``; where the file system lacks it, two renames
with a moment in between in which the old set sits beside it as
``.NAME.tmp-*``). So a reader, a second build of the same name, a kill at any
moment or a full disk sees the previous complete set or the new complete
set, never a mix and never a part of a file. Files in the folder that are
not part of the set, and not named stale, are carried over (hard links).
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import functools
import os
import shutil
from pathlib import Path

from ..errors import ParamError, YoshifabError

_AT_FDCWD = -100
_RENAME_EXCHANGE = 2


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _put(path: Path, data: bytes) -> None:
    """Write one file's bytes (the one call that writes: tests make it fail)."""
    with open(path, "wb") as fh:
        fh.write(data)


class WriteError(YoshifabError):
    """Files could not be written (a full disk, no permission); nothing of the set was left."""


@contextlib.contextmanager
def writing(folder: Path):
    """A write that fails (a full disk) left nothing of it (writes are atomic): a :class:`WriteError` saying so."""
    try:
        yield
    except OSError as exc:
        raise WriteError(f"cannot write {folder}: {exc.strerror or exc}; nothing was changed there (the previous "
                         "outputs are whole); fix: free space or give --out elsewhere") from exc


def write_folder(folder: Path, files: dict[str, bytes]) -> list[Path]:
    """:func:`write_files` (nothing stale) with a failure said as a :class:`WriteError`."""
    with writing(folder):
        return write_files(folder, files)


def write_atomic(path: Path, data: bytes) -> None:
    """Write one file: to a temporary file beside ``path``, then rename it over.

    Readers see the old file or the new one, never a part. (No fsync: that
    guards against power loss, not readers, and cost 0.1 s a build here.)
    """
    import tempfile  # (here: a build writes folders, :func:`write_files`, and does not pay its import)

    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    os.close(fd)
    try:
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the usual mode
        _put(Path(tmp), data)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


@functools.cache
def _renameat2():
    """libc's renameat2, or None where there is none."""
    try:
        return ctypes.CDLL(None, use_errno=True).renameat2
    except (OSError, AttributeError):
        return None


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths in one step; False where the system cannot."""
    renameat2 = _renameat2()
    if renameat2 is None:
        return False
    if renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP):
        return False
    raise OSError(err, os.strerror(err), str(b))


def _swap_in(new: Path, target: Path) -> None:
    """Put folder ``new`` at ``target``; afterwards ``new`` holds the old set (or nothing)."""
    try:
        os.rename(new, target)  # no folder there yet (or an empty one)
        return
    except OSError as exc:
        if exc.errno not in (errno.EEXIST, errno.ENOTEMPTY, errno.EISDIR, errno.ENOTDIR):
            raise
    if _exchange(new, target):
        return
    old = new.with_name(new.name + "-old")
    os.rename(target, old)
    os.rename(new, target)
    os.rename(old, new)


def _carry(old: Path, new: Path, names) -> None:
    """Hard-link what the old folder has and the new set does not (copy where links fail)."""
    for item in old.iterdir():
        if item.name in names or item.name.startswith(f".{old.name}.tmp-"):
            continue
        dest = new / item.name
        if item.is_dir():
            shutil.copytree(item, dest, copy_function=_link_or_copy, symlinks=True)
        else:
            _link_or_copy(item, dest)


def _link_or_copy(src, dst) -> None:
    try:
        os.link(src, dst)
    except OSError:
        shutil.copy2(src, dst)


def _leftovers(parent: Path, name: str) -> None:
    """Remove hidden folders a killed writer of this name left behind."""
    for d in parent.glob(f".{name}.tmp-*"):
        try:
            pid = int(d.name[len(f".{name}.tmp-"):].split("-")[0])
        except ValueError:
            continue
        if pid == os.getpid():
            continue
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            shutil.rmtree(d, ignore_errors=True)
        except PermissionError:
            pass


def install(folder: Path, target: Path) -> None:
    """Put a complete folder (a sweep's work folder) at ``target`` in one step;
    the folder that was there goes."""
    if target.exists() and not target.is_dir():
        raise NotADirectoryError(errno.ENOTDIR, "is a file, not a folder", str(target))
    target.parent.mkdir(parents=True, exist_ok=True)
    _swap_in(folder, target)
    shutil.rmtree(folder, ignore_errors=True)


def stale_outputs(directory: Path, name: str, files) -> tuple[str, ...]:
    """Files in ``directory`` named after the design ``name`` that this set does
    not write again: a build's own earlier outputs, which go with it."""
    if not directory.is_dir():
        return ()
    return tuple(f.name for f in directory.glob(f"{name}*") if f.name not in files)


def write_files(directory: Path, files: dict[str, bytes], stale: tuple[str, ...] = ()) -> list[Path]:
    """Write a set of files into ``directory`` at once (see the module notes).

    Args:
        directory: target folder, created if missing.
        files: file name -> bytes.
        stale: names of earlier outputs that this set replaces by absence
            (a failed build drops the STLs of an earlier good one).

    Raises:
        OSError: a file could not be written (a full disk): nothing changed.
    """
    directory = Path(directory)
    if directory.exists() and not directory.is_dir():
        raise NotADirectoryError(errno.ENOTDIR, "is a file, not a folder", str(directory))
    parent = directory.parent
    parent.mkdir(parents=True, exist_ok=True)
    _leftovers(parent, directory.name)
    tmp = _new_folder(parent, f".{directory.name}.tmp-{os.getpid()}-")
    try:
        os.chmod(tmp, 0o777 & ~_umask())
        for name, data in files.items():
            _put(tmp / name, data)
            os.chmod(tmp / name, 0o666 & ~_umask())
        if directory.is_dir():
            _carry(directory, tmp, set(files) | set(stale))
        _swap_in(tmp, directory)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)  # the old set, or the new one if it never got in
    return [directory / name for name in files]


def _new_folder(parent: Path, prefix: str) -> Path:
    """A new empty folder in ``parent``, its name ``prefix`` and 16 random hex digits, only its
    owner's (``tempfile.mkdtemp``'s job without its import: ``random``, 2 ms of a build's start-up)."""
    while True:
        path = parent / f"{prefix}{os.urandom(8).hex()}"
        try:
            os.mkdir(path, 0o700)
            return path
        except FileExistsError:  # (1 in 2^64)
            continue


def out_folder(out: Path | str) -> Path:
    """An output folder as given (``--out``): it must be a folder, or not exist yet.

    Raises:
        ParamError: a file stands where the folder (or one of its parents) would be.
    """
    out = Path(out)
    for p in (out, *out.parents):
        if p.exists():
            if not p.is_dir():
                raise ParamError("out", f"{p} is a file, not a folder", "give --out a folder")
            break
    return out
