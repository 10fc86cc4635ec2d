r"""``cdpr workspace``: tension-feasibility maps of a slice from the command line.

Example::

    cdpr workspace eight_cable --slice z=0.6 --step 0.01 --lE 0.2 --out ws
    cdpr workspace two_actuators --slice z=0.6 --lE left=0.15 --lE right=0.2
    cdpr workspace eight_cable --slice z=0.6 --lE-range 0.15 0.25 --samples 6 \\
        --executor dask://127.0.0.1:8786
"""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path
from typing import Any

from cdpr.cli.common import command, named_lengths
from cdpr.errors import InvalidInputError
from cdpr.io.examples import load_model
from cdpr.workspace.grid import PoseGrid
from cdpr.workspace.map import compute_map
from cdpr.workspace.plots import plot_map


def _parse_slice(text: str) -> tuple[str, float]:
    axis, sep, value = text.partition("=")
    try:
        v = float(value)
    except ValueError:
        v = float("nan")
    if not sep or axis.strip() not in ("x", "y", "z") or v != v:
        raise InvalidInputError("--slice", text, "AXIS=VALUE with AXIS in x, y, z, e.g. z=0.6 [m]")
    return axis.strip(), v


def _lE(items: list[str] | None) -> float | dict[str, float] | None:
    """``--lE``: one value (every actuator) or ``NAME=LE`` items (one per actuator)."""
    if not items:
        return None
    if len(items) == 1 and "=" not in items[0]:
        try:
            v = float(items[0])
        except ValueError:
            v = math.nan
        if not math.isfinite(v):
            raise InvalidInputError("--lE", items[0], "a finite lE [m] or NAME=LE")
        return v
    if any("=" not in t for t in items):
        raise InvalidInputError("--lE", items, "one value for every actuator, or NAME=LE once"
                                " per actuator")
    return named_lengths(items, "--lE")


def _executor(spec: str | None) -> tuple[Any, Any]:
    """(executor, closer) from ``dask://HOST:PORT``, ``processes[:N]``, ``threads[:N]``.

    Raises
    ------
    InvalidInputError
        An unknown kind, a worker count that is not a positive integer, a missing
        dask.distributed or a scheduler that cannot be reached.
    """
    if spec is None:
        return None, None
    expected = "dask://HOST:PORT, processes[:N] or threads[:N] with N a positive integer"
    if spec.startswith("dask://"):
        try:
            from distributed import Client
        except ImportError as err:
            raise InvalidInputError("--executor", spec, "an installed dask.distributed"
                                    ' (pip install "dask[distributed]")') from err
        try:
            client = Client(spec[len("dask://"):], timeout="5s")
        except (OSError, TimeoutError, ValueError) as err:
            raise InvalidInputError("--executor", spec, "the address of a running dask"
                                    f" scheduler (could not connect: {type(err).__name__})"
                                    ) from None
        return client, client.close
    from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

    name, sep, count = spec.partition(":")
    if name not in ("processes", "threads"):
        raise InvalidInputError("--executor", spec, expected)
    if sep:
        if not (count.isdigit() and int(count) > 0):
            raise InvalidInputError("--executor", spec, expected)
        workers = int(count)
    else:
        workers = os.cpu_count() or 1
    ex = ProcessPoolExecutor(workers) if name == "processes" else ThreadPoolExecutor(workers)
    return ex, ex.shutdown


def _arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--slice", required=True, help="fixed coordinate AXIS=VALUE [m], e.g. z=0.6:"
                   " the other two run over the frame's bounding box at the model's orientation")
    p.add_argument("--step", type=float, default=0.01, help="grid step [m] (default 0.01)")
    group = p.add_mutually_exclusive_group()
    group.add_argument("--lE", action="append", default=None, metavar="[NAME=]LE",
                       help="target position of EE2 along the rod [m]: one value for every"
                       " compliant actuator, or NAME=LE once per actuator (repeat the option)")
    group.add_argument("--lE-range", nargs=2, type=float, metavar=("LOW", "HIGH"),
                       help="range of lE [m], sampled at --samples values")
    p.add_argument("--samples", type=int, default=8, help="lE samples of --lE-range (default 8)")
    p.add_argument("--chunk", type=int, default=8192, help="poses per chunk (default 8192)")
    p.add_argument("--executor", default=None,
                   help="dask://HOST:PORT (a dask.distributed scheduler), processes[:N] or"
                   " threads[:N] (default: serial)")
    p.add_argument("--out", default="cdpr-workspace", help="output folder (PNG + NPZ)")
    # One spelling: --quiet (every subcommand's). --no-progress is kept as a hidden, deprecated alias.
    p.add_argument("--no-progress", dest="quiet", action="store_true", help=argparse.SUPPRESS)


@command("workspace", "tension-feasibility map of a slice: figure (PNG) and data (NPZ)")
def run_workspace(args: argparse.Namespace) -> dict[str, Any]:
    """Compute, plot and save the map of one slice."""
    robot = load_model(args.model)
    axis, value = _parse_slice(args.slice)
    if robot.actuators and args.lE is None and args.lE_range is None:
        raise InvalidInputError("--lE", None, "--lE V or --lE-range A B for a robot with a"
                                " compliant actuator")
    lE = _lE(args.lE)
    grid = PoseGrid.slice(robot, axis, value, args.step)
    executor, close = _executor(args.executor)
    try:
        wmap = compute_map(robot, grid, lE=lE, lE_range=args.lE_range, samples=args.samples,
                           chunk=args.chunk, executor=executor,
                           progress=False if args.quiet else None)
    finally:
        if close is not None:
            close()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    files = {"npz": wmap.save(out / "workspace.npz"), "figure": out / "workspace.png"}
    plot_map(wmap, files["figure"])
    return {**wmap.summary(), "slice": {axis: value}, "step_m": args.step, "files": files}


run_workspace.arguments = _arguments  # type: ignore[attr-defined]
