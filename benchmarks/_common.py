"""Helpers shared by the ``benchmarks/bench_*.py`` scripts: environment record, timing, CSV output.

The scripts run as ``python benchmarks/bench_X.py`` from the repository root; Python then puts
``benchmarks/`` first on ``sys.path``, so they import this module as ``_common``.
"""

from __future__ import annotations

import csv
import importlib.metadata as md
import platform
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np


def cpu_name() -> str:
    """Name of this machine's CPU.

    Returns
    -------
    str
        The ``model name`` of ``/proc/cpuinfo`` (Linux), else :func:`platform.processor`, else
        :func:`platform.machine`.
    """
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def cpu_label() -> str:
    """CPU name with the machine type and operating system.

    Returns
    -------
    str
        ``"<cpu_name()> (<machine>, <system>)"``, e.g. ``"Intel(R) Xeon(R) ... (x86_64, Linux)"``.
    """
    return f"{cpu_name()} ({platform.machine()}, {platform.system()})"


def version(dist: str, missing: str = "not installed") -> str:
    """Installed version of a distribution package.

    Parameters
    ----------
    dist : str
        Distribution name as installed (``"scipy"``, ``"proxsuite"``...).
    missing : str, optional
        What to return when the package is not installed.

    Returns
    -------
    str
        The version string, or ``missing``.
    """
    try:
        return md.version(dist)
    except md.PackageNotFoundError:
        return missing


def timed(fn: Callable[[], Any], min_repeats: int = 1, max_repeats: int = 5,
          budget: float = 1.5) -> tuple[Any, float]:
    """Call ``fn`` repeatedly and keep the best wall-clock time.

    ``fn`` runs at least ``min_repeats`` times, then again while the time spent is below
    ``budget``, at most ``max_repeats`` times in all.

    Parameters
    ----------
    fn : callable
        Function of no argument to time.
    min_repeats, max_repeats : int, optional
        Fewest and most calls.
    budget : float, optional
        Time [s] after which no call beyond ``min_repeats`` starts.

    Returns
    -------
    out : object
        The last call's return value.
    best : float
        The fastest call [s].
    """
    best, out, spent, k = np.inf, None, 0.0, 0
    while k < max_repeats and (k < min_repeats or spent < budget):
        t0 = time.perf_counter()
        out = fn()
        dt = time.perf_counter() - t0
        best, spent, k = min(best, dt), spent + dt, k + 1
    return out, best


def best_of(fn: Callable[[], Any], repeats: int) -> tuple[float, Any]:
    """Best wall-clock time of exactly ``repeats`` calls of ``fn``.

    Parameters
    ----------
    fn : callable
        Function of no argument to time.
    repeats : int
        Number of calls (at least 1).

    Returns
    -------
    best : float
        The fastest call [s].
    out : object
        The last call's return value.
    """
    out, best = timed(fn, min_repeats=repeats, max_repeats=repeats)
    return best, out


def environment_lines(env: Mapping[str, str]) -> list[str]:
    """Markdown bullet list of the environment a benchmark ran in.

    Parameters
    ----------
    env : mapping of str to str
        Item (``"CPU"``, ``"Python"``, a package...) to its description or version, in order.

    Returns
    -------
    list of str
        One ``"- item: value"`` line per entry.
    """
    return [f"- {k}: {v}" for k, v in env.items()]


def write_rows_csv(path: Path, rows: Sequence[Mapping[str, Any]],
                   fieldnames: Sequence[str] | None = None,
                   float_format: str | None = None) -> Path:
    """Write a list of row dicts as a CSV file with a header.

    Parameters
    ----------
    path : Path
        File to write (overwritten); its folder is created if needed.
    rows : sequence of mapping
        One dict per row; a row may lack columns (written empty).
    fieldnames : sequence of str, optional
        Columns in order; default: every key of the rows, in order of first appearance.
    float_format : str, optional
        Format spec applied to ``float`` values (e.g. ``".6g"``); default: written as ``str``.

    Returns
    -------
    Path
        ``path``.
    """
    if fieldnames is None:
        keys: list[str] = []
        for r in rows:
            keys += [k for k in r if k not in keys]
        fieldnames = keys
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=fieldnames)
        w.writeheader()
        for r in rows:
            if float_format is not None:
                r = {k: (format(v, float_format) if isinstance(v, float) else v)
                     for k, v in r.items()}
            w.writerow(r)
    return path


def interleaved(fns: Mapping[Any, Callable[[], Any] | tuple[Callable[[], Any], Callable[[], Any]]],
                rounds: int) -> dict[Any, tuple[float, Any]]:
    """Best wall-clock time of each function over interleaved rounds.

    Every round calls each function once, in turn (so a slow-down of the machine hits all of
    them alike); the statistic is the best of ``rounds`` calls for every function.

    Parameters
    ----------
    fns : mapping of a name to callable or (setup, callable)
        Functions of no argument to time; a ``(setup, fn)`` pair runs ``setup()`` untimed
        before each timed call of ``fn``.
    rounds : int
        Number of rounds (calls per function), at least 1.

    Returns
    -------
    dict of name to (float, object)
        Per name: the best time [s] and the last call's return value.
    """
    best = {k: np.inf for k in fns}
    out: dict[str, Any] = {}
    for _ in range(max(int(rounds), 1)):
        for name, item in fns.items():
            setup, fn = item if isinstance(item, tuple) else (None, item)
            if setup is not None:
                setup()
            t0 = time.perf_counter()
            out[name] = fn()
            best[name] = min(best[name], time.perf_counter() - t0)
    return {k: (best[k], out[k]) for k in fns}
