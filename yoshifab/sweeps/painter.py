"""A sweep's charts drawn by a process of their own, started with the sweep.

matplotlib's import (~0.35 s) and the drawing (~0.35 s for the 798-case beta
sweep's two charts) were most of a small sweep's time. A :class:`Painter` is
a process forked when the sweep starts: it imports matplotlib and makes a
blank figure (``prepare``) on the second core while the rows are computed;
the sweep hands it the rows as soon as it has read them back (``submit``),
and it draws (``draw``, e.g. ``tables.pictures``: the metrics figure there,
the others in a process of their own, :func:`spread`) while the table is
written; the sweep writes the PNGs it sends back (``result``) once the table
is in place, so a kill while drawing never costs the rows. Where processes
are not forked (macOS, Windows: they would import everything again),
:func:`start` gives the same object drawing here instead (:class:`Here`),
with matplotlib imported on a thread meanwhile.
"""

from __future__ import annotations

import os
import sys
import threading


class Painter:
    """Charts drawn in a forked process: :meth:`submit` hands it the rows, :meth:`result` waits
    for its answer, :meth:`close` ends it (unused, or its answer not wanted)."""

    def __init__(self, draw, prepare):
        import multiprocessing

        ctx = multiprocessing.get_context("fork")
        self._conn, child = ctx.Pipe()
        # Not a daemon: it forks a helper of its own (``spread``); the sweep ends it in any case
        # (``close``, in a ``finally``).
        self._proc = ctx.Process(target=_serve, args=(child, draw, prepare, os.getpid()), name="yoshifab charts")
        self._proc.start()
        child.close()
        self._sent = self._answered = False

    def submit(self, *args) -> None:
        """Start ``draw(*args, ready=prepare())`` there (the process takes the rows at once, even
        while it still imports)."""
        self._sent = True
        try:
            self._conn.send(args)
        except OSError:  # it is gone: result() says so
            pass

    def result(self):
        """:meth:`submit`'s answer; its error raised here."""
        try:
            ok, answer = self._conn.recv()
            self._answered = True
        except (EOFError, OSError):  # it died (killed, out of memory) before answering
            self.close()
            raise RuntimeError(f"the charts' process ended without its charts (exit code {self._proc.exitcode})") \
                from None
        self.close()
        if not ok:
            raise answer
        return answer

    def close(self) -> None:
        """End the process: stopped if it has nothing to do (a sweep refused or failed: no waiting
        for its import to end) or its answer is not wanted; it writes nothing, so this is safe."""
        if self._conn.closed:
            return
        if not self._answered:
            self._proc.terminate()
        self._conn.close()
        self._proc.join()


def _serve(conn, draw, prepare, parent: int) -> None:
    """The process: ``prepare()`` while a thread takes the rows from ``conn`` (a sender of many
    rows must not wait for the import), then ``draw(*rows, ready=...)``, its answer sent back;
    it ends unused if the sweep's process is gone (killed: the pipe's other end may live on in
    the sweep's pool workers, so no end of file tells it)."""
    got: list = []

    def take() -> None:
        try:
            while not conn.poll(1.0):
                if os.getppid() != parent:
                    return
            got.append(conn.recv())
        except (EOFError, OSError):
            pass

    reader = threading.Thread(target=take, name="rows", daemon=True)
    reader.start()
    try:
        ready = prepare()
    except Exception:  # the drawing meets the same error and sends it
        ready = None
    reader.join()
    if not got or got[0] is None:
        return
    try:
        answer = (True, draw(*got[0], ready=ready))
    except BaseException as exc:  # noqa: BLE001  (whatever it is, the sweep says it)
        answer = (False, exc)
    try:
        conn.send(answer)
    except Exception as exc:  # an error that does not pickle: its words
        conn.send((False, RuntimeError(f"the charts failed: {type(answer[1]).__name__}: {answer[1]} ({exc})")))


def spread(jobs: list) -> list:
    """Each job's answer (a job: a function of nothing), the first run here and the others,
    in turn, in one process forked for them (the second core; Linux): a charts process that
    has matplotlib imported forks in milliseconds, so the status map is drawn beside the
    metrics figure instead of after it."""
    if len(jobs) < 2 or not sys.platform.startswith("linux"):
        return [job() for job in jobs]
    import multiprocessing

    ctx = multiprocessing.get_context("fork")
    mine, theirs = ctx.Pipe(duplex=False)
    helper = ctx.Process(target=_run, args=(theirs, jobs[1:]), name="yoshifab charts helper", daemon=True)
    helper.start()
    theirs.close()
    try:
        first = jobs[0]()
        try:
            ok, rest = mine.recv()
        except EOFError:
            raise RuntimeError(f"the charts' helper process ended without its charts "
                               f"(exit code {helper.exitcode})") from None
    finally:
        mine.close()
        helper.join()
    if not ok:
        raise rest
    return [first, *rest]


def _run(out, jobs: list) -> None:
    """:func:`spread`'s helper: its jobs' answers, or the first error, down ``out``."""
    try:
        answer = (True, [job() for job in jobs])
    except BaseException as exc:  # noqa: BLE001  (sent to the parent, which raises it)
        answer = (False, exc)
    try:
        out.send(answer)
    except Exception as exc:  # an error that does not pickle: its words
        out.send((False, RuntimeError(f"the charts failed: {type(answer[1]).__name__}: {answer[1]} ({exc})")))


class Here:
    """:class:`Painter`'s stand-in where processes are not forked: ``prepare`` on a thread now,
    the drawing here, in :meth:`result`."""

    def __init__(self, draw, prepare):
        self._draw, self._ready, self._args = draw, [], None
        self._thread = threading.Thread(target=lambda: self._ready.append(prepare()), name="import matplotlib",
                                        daemon=True)
        self._thread.start()

    def submit(self, *args) -> None:
        self._args = args

    def result(self):
        self._thread.join()
        return self._draw(*self._args, ready=self._ready[0] if self._ready else None)

    def close(self) -> None:
        pass


def start(draw, prepare):
    """A :class:`Painter` of ``draw(*args, ready=prepare())`` on Linux (processes forked), else
    a :class:`Here`."""
    return (Painter if sys.platform.startswith("linux") else Here)(draw, prepare)
