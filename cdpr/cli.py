"""The ``cdpr`` command line.

Every subcommand takes a MODEL (a model file path or a built-in example name) and ``--json`` for
machine-readable output. Subcommands are registered in :data:`COMMANDS`; each is a pair of
functions ``(add_arguments(parser), run(args) -> dict)``, the dict being printed as JSON with
``--json`` or rendered as text otherwise.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from . import __version__
from .errors import CdprError
from .examples import example_names, load_example, load_model
from .kinematics import robot_kinematics
from .model_file import save
from .robot import Pose, Robot

Runner = Callable[[argparse.Namespace], dict[str, Any]]
COMMANDS: dict[str, tuple[str, Callable[[argparse.ArgumentParser], None], Runner]] = {}


def command(name: str, help_text: str) -> Callable:
    """Register a subcommand: decorate its ``run(args)``; ``run.arguments(parser)`` adds options."""

    def wrap(run: Runner) -> Runner:
        COMMANDS[name] = (help_text, lambda p: getattr(run, "arguments", lambda _: None)(p), run)
        return run

    return wrap


def _jsonable(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, (np.floating, float)):
        return None if not np.isfinite(x) else float(x)
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (np.bool_,)):
        return bool(x)
    if isinstance(x, Path):
        return str(x)
    return x


def _text(x: Any, indent: int = 0) -> str:
    pad = "  " * indent
    if isinstance(x, dict):
        lines = []
        for k, v in x.items():
            if isinstance(v, (dict,)) or (isinstance(v, list) and v and isinstance(v[0], dict)):
                lines.append(f"{pad}{k}:")
                lines.append(_text(v, indent + 1))
            else:
                lines.append(f"{pad}{k}: {_scalar_text(v)}")
        return "\n".join(lines)
    if isinstance(x, list):
        return "\n".join(_text(v, indent) + ("\n" if isinstance(v, dict) else "") for v in x)
    return pad + _scalar_text(x)


def _scalar_text(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, list) and v and all(isinstance(e, (int, float)) for e in v):
        return "[" + ", ".join(f"{e:.6g}" for e in v) + "]"
    return str(v)


def add_pose_argument(p: argparse.ArgumentParser, required: bool = False) -> None:
    """``--pose x y z rx ry rz`` [m, rad], Euler R = Rx Ry Rz; default: the model's pose."""
    p.add_argument(
        "--pose", nargs=6, type=float, metavar=("X", "Y", "Z", "RX", "RY", "RZ"),
        required=required,
        help="EE1 pose: O' in {F} [m] and Euler angles [rad], R = Rx Ry Rz (default: model's)",
    )


def add_actuator_argument(p: argparse.ArgumentParser) -> None:
    """``--actuator NAME``: the compliant actuator to solve; default None, the robot's only one."""
    p.add_argument("--actuator", default=None, help="compliant actuator name (default: the only)")


def pose_from_args(robot: Robot, args: argparse.Namespace) -> Pose:
    """The pose given by ``--pose``, or the model's nominal pose."""
    if getattr(args, "pose", None) is None:
        return robot.pose
    return Pose.from_euler(args.pose[:3], args.pose[3:])


# ----------------------------------------------------------------------------------------------
# show / ik / export


def _show_arguments(p: argparse.ArgumentParser) -> None:
    add_pose_argument(p)


@command("show", "readable summary of a model: cables, lengths at the pose, redundancy")
def run_show(args: argparse.Namespace) -> dict[str, Any]:
    """Summary of a robot at its nominal pose (or ``--pose``)."""
    robot = load_model(args.model)
    pose = pose_from_args(robot, args)
    kin = robot_kinematics(robot, pose)
    return {
        "name": robot.name,
        "description": robot.description,
        "source": robot.source,
        "m": robot.m,
        "n": robot.n,
        "redundancy": robot.redundancy,
        "pose": {"position_m": pose.position, "euler_rad": pose.euler},
        "cables": [
            {"name": n, "length_m": float(L), "anchor_m": c.anchor,
             "tension_bounds_N": [c.tension_min, c.tension_max]}
            for n, L, c in zip(kin.names, kin.lengths, robot.cables, strict=True)
        ],
        "actuators": [
            {"name": a.name, "B_m": a.B, "A_F_m": pose.to_frame(a.A), "E_F_m": pose.to_frame(a.E),
             "distance_BA_m": float(np.linalg.norm(a.B - pose.to_frame(a.A))),
             "lD0_m": a.lD0, "kA_N_per_m": a.kA, "mass_EE2_kg": a.mass_EE2,
             "mass_C_kg": a.mass_C, "rod_length_m": a.rod_length}
            for a in robot.actuators
        ],
    }


run_show.arguments = _show_arguments  # type: ignore[attr-defined]


def _ik_arguments(p: argparse.ArgumentParser) -> None:
    add_pose_argument(p, required=True)


@command("ik", "inverse kinematics: cable lengths and unit vectors at a pose")
def run_ik(args: argparse.Namespace) -> dict[str, Any]:
    """Cable lengths [m] and unit vectors at ``--pose``."""
    robot = load_model(args.model)
    pose = pose_from_args(robot, args)
    kin = robot_kinematics(robot, pose)
    return {
        "pose": {"position_m": pose.position, "euler_rad": pose.euler},
        "cables": [
            {"name": n, "length_m": float(L), "unit_vector": u}
            for n, L, u in zip(kin.names, kin.lengths, kin.unit_vectors, strict=True)
        ],
        "actuators": [
            {"name": a.name, "distance_BA_m": float(np.linalg.norm(a.B - pose.to_frame(a.A)))}
            for a in robot.actuators
        ],
    }


run_ik.arguments = _ik_arguments  # type: ignore[attr-defined]


@command("export", "write a built-in example to a model file")
def run_export(args: argparse.Namespace) -> dict[str, Any]:
    """Write the example MODEL to PATH."""
    path = save(load_example(args.model), args.path)
    return {"example": args.model, "path": path}


run_export.arguments = lambda p: p.add_argument("path", help="model file to write (.toml)")  # type: ignore[attr-defined]


@command("examples", "list the built-in examples")
def run_examples(args: argparse.Namespace) -> dict[str, Any]:
    """Names and descriptions of the built-in examples."""
    return {n: load_example(n).description for n in example_names()}


# ----------------------------------------------------------------------------------------------


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every registered subcommand."""
    _load_command_modules()
    parser = argparse.ArgumentParser(prog="cdpr", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"cdpr {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    for name, (help_text, adder, _) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        if name == "demo":
            p.add_argument("model", nargs="?", default="sensors2018",
                           help="model (default: the built-in sensors2018 prototype)")
        elif name != "examples":
            p.add_argument("model", help="model file path or built-in example name "
                           f"({', '.join(example_names())})")
        p.add_argument("--json", action="store_true", help="machine-readable output")
        adder(p)
    return parser


def _load_command_modules() -> None:
    """Import the modules that register further subcommands (solve, sweep, tensions...)."""
    import importlib

    for mod in ("cdpr.cli_solve", "cdpr.cli_tensions", "cdpr.cli_plan", "cdpr.cli_workspace"):
        try:
            importlib.import_module(mod)
        except ModuleNotFoundError as err:
            if err.name != mod:
                raise


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``cdpr`` console script; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    _, _, run = COMMANDS[args.command]
    try:
        out = _jsonable(run(args))
    except CdprError as err:
        msg = {"error": type(err).__name__, "message": str(err)}
        if getattr(args, "json", False):
            print(json.dumps(msg, indent=2))
        else:
            print(f"cdpr {args.command}: {type(err).__name__}: {err}", file=sys.stderr)
        return 2
    try:
        print(json.dumps(out, indent=2) if args.json else _text(out))
    except BrokenPipeError:  # output piped into head & co.
        sys.stderr.close()
    return 0


if __name__ == "__main__":  # pragma: no cover - run as the package's module, one registry
    from cdpr.cli import main as _main

    sys.exit(_main())
