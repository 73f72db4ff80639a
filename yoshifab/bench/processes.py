"""Whole commands timed as a user runs them: each in a fresh parent, after one unmeasured run that
writes the bytecode cache, and several commands taken in turn so that they share the machine's moods
(2 noisy cores: one command's runs in a row move with the load; runs in turn are comparable).

What a user runs is the console script ``yoshifab`` of the install (:func:`yoshifab`), not ``python -m
yoshifab.cli``, which puts the working folder first on ``sys.path`` (run from a checkout, it times the
checkout's code, not the install's). The children get the parent's environment less
``PYTHONDONTWRITEBYTECODE`` (:data:`ENV`). Nothing of the parent is in a child's time: the clock runs
in a small Python of its own (``_CHILD``) around the command alone, and the parent waits, idle (a
``yoshifab bench`` process used 0.005 s of CPU in the 9 s of a sweep's rounds after its Dask runs).
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
from pathlib import Path

_CHILD = """
import resource, subprocess, sys, time
t = time.perf_counter()
rc = subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL).returncode
dt = time.perf_counter() - t
r = resource.getrusage(resource.RUSAGE_CHILDREN)
print(dt, r.ru_maxrss, r.ru_utime + r.ru_stime, rc)
"""

#: Commands run as on a user's install: with Python's bytecode cache (a wheel
#: install compiles it; this machine sets PYTHONDONTWRITEBYTECODE=1, which
#: would have every command compile the package again: ~0.1 s).
ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}


def yoshifab(*args: str) -> list[str]:
    """The ``yoshifab`` command with ``args`` as the install beside this Python has it: its console
    script (what a user types), else ``python -m yoshifab.cli``."""
    script = Path(sys.executable).with_name("yoshifab")
    return [str(script), *args] if script.is_file() else [sys.executable, "-m", "yoshifab.cli", *args]


def run_once(args: list[str]) -> tuple[float, float, float]:
    """One run of a command in a fresh parent: wall time (s), peak RSS (MiB) and CPU time (s, user +
    system of the command and its children)."""
    out = subprocess.run([sys.executable, "-c", _CHILD, *args], capture_output=True, text=True, check=True, env=ENV)
    dt, kb, cpu, rc = out.stdout.split()
    if rc != "0":
        raise RuntimeError(f"{' '.join(args)} exited {rc}")
    return float(dt), int(kb) / 1024, float(cpu)


def measured(args: list[str]) -> tuple[float, float]:
    """One run of a command in a fresh parent: wall time (s) and peak RSS (MiB)."""
    return run_once(args)[:2]


def warm(args: list[str]) -> None:
    """One unmeasured run (writes the bytecode cache)."""
    subprocess.run(args, capture_output=True, env=ENV)


def whole_process(args: list[str], repeat: int) -> tuple[float, float]:
    """Median wall time (s) and peak RSS (MiB) of a command over ``repeat`` runs (after a warm one)."""
    warm(args)
    runs = [measured(args) for _ in range(repeat)]
    return statistics.median(t for t, _ in runs), statistics.median(m for _, m in runs)


def in_turn(commands: dict[str, list[str]], repeat: int, cpu_s: dict | None = None) -> dict[str, list[float]]:
    """Each command's wall times (s), the commands taken in turn ``repeat`` times after one warm run each
    (and their CPU times into ``cpu_s``, if given: name -> list)."""
    for args in commands.values():
        warm(args)
    runs: dict[str, list[float]] = {k: [] for k in commands}
    for _ in range(repeat):
        for k, args in commands.items():
            wall, _, cpu = run_once(args)
            runs[k].append(wall)
            if cpu_s is not None:
                cpu_s.setdefault(k, []).append(cpu)
    return runs


__all__ = ["ENV", "in_turn", "measured", "run_once", "warm", "whole_process", "yoshifab"]
