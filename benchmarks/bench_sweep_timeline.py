"""Where the 798-case beta sweep's time goes, process by process: a timeline of its stages.

    python benchmarks/bench_sweep_timeline.py [--no-charts] [--jobs N]

Runs ``yoshifab sweep --vary beta=31.72:45:0.05 --vary length=40,50,60 --metrics-only`` in
this process (as ``python -m yoshifab.cli`` would), each stage wrapped to print, when it
starts and ends, the wall time since the start and the CPU time of the process it runs in
(the sweep, a pool worker, the charts process or its helper: each forked process's CPU starts
at 0). On a machine shared with other work the wall times stretch; the CPU times barely move,
and the path through them (the sweep's CPU up to the pool, a worker's, the charts process's
import then its drawing) is what a quiet machine's wall time comes to. Set
PYTHONDONTWRITEBYTECODE unset, as a user has it.
"""

from __future__ import annotations

import functools
import os
import sys
import tempfile
import time

T0 = time.perf_counter()


def log(what: str) -> None:
    print(f"{time.perf_counter() - T0:7.3f} s  CPU {time.process_time():6.3f} s  [{os.getpid()}] {what}",
          file=sys.stderr, flush=True)


def wrap(module, name: str) -> None:
    f = getattr(module, name)

    @functools.wraps(f)  # the same name: a pool pickles the task function by it
    def timed(*a, **k):
        log(f"{name} starts")
        try:
            return f(*a, **k)
        finally:
            log(f"{name} ends")

    setattr(module, name, timed)


#: The stages timed, by module (each wrapped as its module is imported: the sweep imports its
#: stages after it has forked the charts' process, and this keeps that order).
STAGES = {"yoshifab.sweeps.batches": ("warm_up", "open_executor", "run_batch", "evaluate_rows", "wind_down"),
          "yoshifab.sweeps.tables": ("finish_batches", "write_pictures"),
          "yoshifab.sweeps.charts": ("prepare", "metrics_png", "status_png"),
          "yoshifab.sweeps.painter": ("start",)}


class _Wrapping:
    """A finder that loads the :data:`STAGES` modules as usual, then wraps their stages."""

    def find_spec(self, name, path=None, target=None):
        if name not in STAGES:
            return None
        import importlib.machinery

        spec = importlib.machinery.PathFinder.find_spec(name, path)
        run = spec.loader.exec_module

        def exec_module(module):
            run(module)
            for stage in STAGES[name]:
                wrap(module, stage)
            log(f"{name} imported")

        spec.loader.exec_module = exec_module
        return spec


def main() -> None:
    sys.meta_path.insert(0, _Wrapping())
    import yoshifab.cli as cli

    log("yoshifab.cli imported")
    with tempfile.TemporaryDirectory() as out:
        sys.argv = ["yoshifab", "sweep", "--vary", "beta=31.72:45:0.05", "--vary", "length=40,50,60",
                    "--metrics-only", "--out", out, *sys.argv[1:]]
        try:
            cli.main()
        except SystemExit:
            pass
    log("done")


if __name__ == "__main__":
    main()
