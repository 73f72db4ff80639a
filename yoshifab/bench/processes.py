"""Whole commands timed as a user runs them: each in a fresh parent, after one unmeasured run that
writes the bytecode cache, and several commands taken in turn so that they share the machine's moods
(2 noisy cores: one command's runs in a row move with the load; runs in turn are comparable)."""

from __future__ import annotations

import os
import statistics
import subprocess
import sys

_CHILD = """
import resource, subprocess, sys, time
t = time.perf_counter()
rc = subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL).returncode
print(time.perf_counter() - t, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss, rc)
"""

#: Commands run as on a user's install: with Python's bytecode cache (a wheel
#: install compiles it; this machine sets PYTHONDONTWRITEBYTECODE=1, which
#: would have every command compile the package again: ~0.1 s).
ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}


def measured(args: list[str]) -> tuple[float, float]:
    """One run of a command in a fresh parent: wall time (s) and peak RSS (MiB)."""
    out = subprocess.run([sys.executable, "-c", _CHILD, *args], capture_output=True, text=True, check=True, env=ENV)
    dt, kb, rc = out.stdout.split()
    if rc != "0":
        raise RuntimeError(f"{' '.join(args)} exited {rc}")
    return float(dt), int(kb) / 1024


def warm(args: list[str]) -> None:
    """One unmeasured run (writes the bytecode cache)."""
    subprocess.run(args, capture_output=True, env=ENV)


def whole_process(args: list[str], repeat: int) -> tuple[float, float]:
    """Median wall time (s) and peak RSS (MiB) of a command over ``repeat`` runs (after a warm one)."""
    warm(args)
    runs = [measured(args) for _ in range(repeat)]
    return statistics.median(t for t, _ in runs), statistics.median(m for _, m in runs)


def in_turn(commands: dict[str, list[str]], repeat: int) -> dict[str, list[float]]:
    """Each command's wall times (s), the commands taken in turn ``repeat`` times after one warm run each."""
    for args in commands.values():
        warm(args)
    runs: dict[str, list[float]] = {k: [] for k in commands}
    for _ in range(repeat):
        for k, args in commands.items():
            runs[k].append(measured(args)[0])
    return runs


__all__ = ["ENV", "in_turn", "measured", "warm", "whole_process"]
