"""Shared pieces of the ``cdpr`` command line.

The subcommand registry, output rendering, and the arguments several subcommands take
(``--pose``, ``--actuator``).

Subcommands are registered in :data:`COMMANDS` with :func:`command`; each is a function
``run(args) -> dict`` with an optional ``run.arguments(parser)``; the dict is printed as JSON with
``--json`` or rendered as indented text otherwise.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from cdpr.pose import Pose
from cdpr.robot import Robot

__all__ = ["COMMANDS", "add_actuator_argument", "add_pose_argument", "command", "jsonable", "pose_from_args",
           "text"]

Runner = Callable[[argparse.Namespace], dict[str, Any]]
COMMANDS: dict[str, tuple[str, Callable[[argparse.ArgumentParser], None], Runner]] = {}


def command(name: str, help_text: str) -> Callable:
    """Register a subcommand: decorate its ``run(args)``; ``run.arguments(parser)`` adds options."""

    def wrap(run: Runner) -> Runner:
        COMMANDS[name] = (help_text, lambda p: getattr(run, "arguments", lambda _: None)(p), run)
        return run

    return wrap


def jsonable(x: Any) -> Any:
    """``x`` with numpy arrays and scalars as plain Python (non-finite floats as None) for JSON."""
    if isinstance(x, dict):
        return {k: jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, (np.floating, float)):
        return None if not np.isfinite(x) else float(x)
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (np.bool_,)):
        return bool(x)
    if isinstance(x, Path):
        return str(x)
    return x


def text(x: Any, indent: int = 0) -> str:
    """``x`` (dicts, lists, numbers) as indented ``key: value`` lines for the terminal."""
    pad = "  " * indent
    if isinstance(x, dict):
        lines = []
        for k, v in x.items():
            if isinstance(v, (dict,)) or (isinstance(v, list) and v and isinstance(v[0], dict)):
                lines.append(f"{pad}{k}:")
                lines.append(text(v, indent + 1))
            else:
                lines.append(f"{pad}{k}: {_scalar_text(v)}")
        return "\n".join(lines)
    if isinstance(x, list):
        return "\n".join(text(v, indent) + ("\n" if isinstance(v, dict) else "") for v in x)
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
