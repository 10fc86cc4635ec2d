r"""``cdpr workspace`` and ``cdpr hull``: feasibility maps of a slice and hulls by ray bisection.

Example::

    cdpr workspace eight_cable --slice z=0.6 --step 0.01 --lE 0.2 --out ws
    cdpr hull cogiro --centre 0 0 2 --criterion wrench --directions 258 --out hull.npz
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

import numpy as np

from cdpr.cli.common import command, named_lengths, output_file
from cdpr.errors import InvalidInputError
from cdpr.io.examples import load_model
from cdpr.pose import Pose
from cdpr.workspace.criteria import CableInterference, WrenchClosure, WrenchFeasible
from cdpr.workspace.grid import PoseGrid
from cdpr.workspace.hull import Hull, robot_hull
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


#: ``cdpr hull --criterion`` names -> the criterion built from the parsed arguments.
HULL_CRITERIA = {
    "wrench": lambda args: WrenchFeasible(),
    "closure": lambda args: WrenchClosure(),
    "cable-interference": lambda args: CableInterference(args.diameter),
}


def _depth(directions: int) -> int:
    """Smallest subdivision depth whose ``4 * 4^depth + 2`` rays are at least ``directions``."""
    if isinstance(directions, bool) or not isinstance(directions, int) or not (
            1 <= directions <= 4 * 4**8 + 2):
        raise InvalidInputError("--directions", directions, f"a ray count in 1..{4 * 4**8 + 2}")
    return next(d for d in range(9) if 4 * 4**d + 2 >= directions)


def _hull_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--centre", nargs=3, type=float, required=True, metavar=("X", "Y", "Z"),
                   help="the rays' origin O' [m]: a position that passes every criterion")
    p.add_argument("--euler", nargs=3, type=float, default=None, metavar=("RX", "RY", "RZ"),
                   help="EE1's constant orientation, Euler angles [rad], R = Rx Ry Rz (default:"
                   " the model's)")
    p.add_argument("--lE", action="append", default=None, metavar="[NAME=]LE",
                   help="target position of EE2 along the rod [m]: one value for every"
                   " compliant actuator, or NAME=LE once per actuator (repeat the option)")
    p.add_argument("--criterion", action="append", choices=sorted(HULL_CRITERIA), default=None,
                   help="criterion every vertex passes (repeat for several; default: wrench,"
                   " gravity held within the tension bounds)")
    p.add_argument("--diameter", type=float, default=0.0,
                   help="cable diameter [m] of --criterion cable-interference (default 0)")
    p.add_argument("--directions", type=int, default=258,
                   help="number of rays, rounded up to a subdivided octahedron's 4 * 4^d + 2"
                   " (6, 18, 66, 258, 1026, ...; default 258)")
    p.add_argument("--tol", type=float, default=1e-3,
                   help="bisection bracket width [m] (default 1e-3)")
    p.add_argument("--length", type=float, default=None,
                   help="search length along each ray [m] (default: the distance from the centre"
                   " to the farthest corner of the anchors' bounding box)")
    p.add_argument("--out", default=None, metavar="PATH.npz",
                   help="also write the hull (centre, directions, radius, faces, vertices,"
                   " clipped, decided, criteria) to an NPZ file")


@command("hull", "constant-orientation workspace hull by ray bisection: volume, vertices (NPZ)")
def run_hull(args: argparse.Namespace) -> dict[str, Any]:
    """Hull of MODEL around ``--centre`` (:func:`cdpr.workspace.hull.robot_hull`).

    Raises
    ------
    InvalidInputError
        A bad option, a centre outside the workspace, a robot with compliant actuators without
        ``--lE`` (reported by :func:`cdpr.cli.main.main`).
    """
    robot = load_model(args.model)
    if robot.actuators and not args.lE and "wrench" in (args.criterion or ["wrench"]):
        raise InvalidInputError("--lE", None, "--lE V (or NAME=LE per actuator) for a robot with"
                                " a compliant actuator")
    depth = _depth(args.directions)
    target = None if args.out is None else output_file(args.out, "--out", force=True,
                                                        suffix=".npz")
    centre = np.asarray(args.centre, dtype=float)
    rotation = None if args.euler is None else Pose.from_euler(centre, args.euler).rotation
    if args.length is None:
        pts = np.array([c.anchor for c in robot.cables] + [a.B for a in robot.actuators])
        far = np.maximum(np.abs(pts.min(axis=0) - centre), np.abs(pts.max(axis=0) - centre))
        length = float(np.linalg.norm(far))  # to the box's farthest corner
    else:
        length = args.length
    names = args.criterion or ["wrench"]
    criteria = [HULL_CRITERIA[n](args) for n in dict.fromkeys(names)]
    hull = robot_hull(robot, centre, criteria, rotation=rotation, depth=depth, tol=args.tol,
                      length=length, lE=_lE(args.lE))
    decided = {n: int(np.sum(hull.decided == i)) for i, n in enumerate(hull.criteria_names)}
    out: dict[str, Any] = {
        "model": robot.name, "centre_m": centre, "criteria": list(hull.criteria_names),
        "volume_m3": hull.volume, "surface_m2": hull.surface, "centroid_m": hull.centroid,
        "vertices": len(hull.directions), "faces": len(hull.faces), "depth": depth,
        "tol_m": args.tol, "length_m": length, "clipped": int(hull.clipped.sum()),
        "decided_by": decided,
    }
    if target is not None:
        np.savez(target, centre=hull.centre, directions=hull.directions, radius=hull.radius,
                 faces=hull.faces, vertices=hull.vertices, clipped=hull.clipped,
                 decided=hull.decided, criteria_names=np.array(hull.criteria_names),
                 volume=hull.volume)
        out["files"] = {"npz": target}
    return out


def read_hull(path: str | Path, option: str = "--hull") -> Hull:
    """The :class:`~cdpr.workspace.hull.Hull` of a ``cdpr hull --out`` NPZ file.

    Raises
    ------
    InvalidInputError
        Naming ``option``: a missing file, or an NPZ without a hull's arrays.
    """
    keys = ("centre", "directions", "radius", "faces", "clipped", "decided", "criteria_names")
    try:
        with np.load(path, allow_pickle=False) as f:
            a = {k: f[k] for k in keys}
    except (OSError, KeyError, ValueError) as err:
        raise InvalidInputError(option, str(path), "an NPZ file written by `cdpr hull --out`"
                                f" ({type(err).__name__}: {err})") from None
    return Hull(a["centre"], a["directions"], a["radius"], a["faces"], a["clipped"],
                a["decided"], tuple(str(n) for n in a["criteria_names"]))


run_hull.arguments = _hull_arguments  # type: ignore[attr-defined]
