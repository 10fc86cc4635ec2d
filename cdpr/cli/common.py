"""Shared pieces of the ``cdpr`` command line.

The subcommand registry, output rendering, and the arguments several subcommands take
(``--pose``, ``--actuator``).

Subcommands are registered in :data:`COMMANDS` with :func:`command`; each is a function
``run(args) -> dict`` with an optional ``run.arguments(parser)``; the dict is printed as JSON with
``--json`` or rendered as indented text otherwise.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from cdpr.errors import InvalidInputError
from cdpr.passive_wrench import spring_function
from cdpr.pose import Pose
from cdpr.robot import Robot

__all__ = ["COMMANDS", "add_actuator_argument", "add_pose_argument", "command", "jsonable",
           "output_file", "output_folder", "pose_from_args", "progress", "require_actuator", "text"]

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


def _number_text(v: float) -> str:
    text = f"{v:.6g}"
    return text[1:] if text == "-0" else text  # no "-0" for a tiny negative or a signed zero


def _scalar_text(v: Any) -> str:
    if v is None:
        return "n/a"
    if isinstance(v, float):
        return _number_text(v)
    if isinstance(v, list) and v and all(isinstance(e, (int, float)) or e is None for e in v):
        return "[" + ", ".join("n/a" if e is None else _number_text(e) for e in v) + "]"
    return str(v)


def output_folder(path: str | Path, option: str = "--out") -> Path:
    """The folder ``path`` for a command's output files, created if missing.

    Raises
    ------
    InvalidInputError
        Naming ``option``: the path is an existing file, cannot be created, or is not writable.
    """
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise InvalidInputError(option, str(path), "a folder for the output files (this path is an"
                                " existing file)")
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise InvalidInputError(option, str(path), f"a folder that can be created ({err.strerror})"
                                ) from err
    if not os.access(p, os.W_OK | os.X_OK):
        raise InvalidInputError(option, str(path), "a writable folder (permission denied)")
    return p


def output_file(path: str | Path, option: str, *, force: bool = False,
                suffix: str | None = None) -> Path:
    """Check that a single output file can be written at ``path``.

    Raises
    ------
    InvalidInputError
        Naming ``option``: wrong suffix, a folder, a missing or unwritable parent folder, or an
        existing file without ``force``.
    """
    p = Path(path)
    if suffix is not None and p.suffix.lower() != suffix:
        raise InvalidInputError(option, str(path), f"a file name ending in {suffix}")
    if p.is_dir():
        raise InvalidInputError(option, str(path), "a file name (this path is a folder)")
    if not p.parent.is_dir():
        raise InvalidInputError(option, str(path), f"a path in an existing folder ({p.parent} does"
                                " not exist)")
    if p.exists() and not force:
        raise InvalidInputError(option, str(path), "a new file (it exists; --force overwrites it)")
    if not os.access(p.parent, os.W_OK | os.X_OK) or (p.exists() and not os.access(p, os.W_OK)):
        raise InvalidInputError(option, str(path), "a writable path (permission denied)")
    return p


class _NoBar:
    def update(self, n: int = 1) -> None:
        pass

    def set_description(self, desc: str) -> None:
        pass


@contextmanager
def progress(args: argparse.Namespace, total: int, desc: str) -> Iterator[Any]:
    """A tqdm bar on stderr for ``total`` steps, or a silent stand-in.

    The bar is shown only when stderr is a terminal, ``--quiet`` is not given and tqdm (the
    optional ``progress`` extra) is installed; otherwise nothing is printed.
    """
    bar: Any = _NoBar()
    if not getattr(args, "quiet", False) and sys.stderr.isatty():
        try:
            from tqdm import tqdm
        except ImportError:  # the optional extra is missing: no bar
            tqdm = None
        if tqdm is not None:
            bar = tqdm(total=total, desc=desc, file=sys.stderr, leave=False)
    try:
        yield bar
    finally:
        if hasattr(bar, "close"):
            bar.close()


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


def require_actuator(robot: Robot, command_name: str) -> None:
    """Refuse a robot without a compliant actuator, naming what to run on it instead."""
    if not robot.actuators:
        raise InvalidInputError(
            "model", robot.name,
            f"a model with a compliant actuator for `cdpr {command_name}`: this one has none (its"
            " cables' tensions: `cdpr tensions MODEL`; where it can hold EE1: `cdpr workspace MODEL`)")


def pose_from_args(robot: Robot, args: argparse.Namespace) -> Pose:
    """The pose given by ``--pose``, or the model's nominal pose."""
    if getattr(args, "pose", None) is None:
        return robot.pose
    return Pose.from_euler(args.pose[:3], args.pose[3:])


def named_lengths(items: list[str], option: str) -> dict[str, float]:
    """``NAME=LE`` items of a repeated option as ``{actuator name: lE [m]}`` (empty if none).

    Raises
    ------
    InvalidInputError
        An item without ``=``, an empty name or a value that is not a finite number, named
        with ``option``.
    """
    out: dict[str, float] = {}
    for text in items:
        name, sep, value = text.partition("=")
        try:
            out[name] = float(value)
        except ValueError:
            sep = ""
        if not sep or not name or not math.isfinite(out.get(name, math.nan)):
            raise InvalidInputError(option, text, "NAME=LE with an actuator name and a finite"
                                    " lE [m]")
    return out


def spring_rows(robot: Robot, pose: Pose) -> list[dict[str, Any]]:
    """Each passive spring's data, length [m] and force ``K (l - l0)`` [N] at ``pose``.

    Printed by ``cdpr show`` and ``cdpr tensions``; empty without springs.
    """
    if not robot.springs:
        return []
    _, lengths, forces = (np.asarray(v, dtype=float).ravel()
                          for v in spring_function(robot)(pose.as_vector()))
    return [{"name": s.name, "anchor_m": s.anchor, "stiffness_N_per_m": s.stiffness,
             "rest_length_m": s.rest_length, "length_m": float(L), "force_N": float(f)}
            for s, L, f in zip(robot.springs, lengths, forces, strict=True)]
