"""``cdpr show``, ``ik``, ``export`` and ``examples``: a model's summary, its inverse kinematics, files."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from cdpr.cli.common import add_pose_argument, command, output_file, pose_from_args
from cdpr.io.examples import example_names, example_text, load_example, load_model
from cdpr.io.model_file import dumps, loads
from cdpr.kinematics import robot_kinematics
from cdpr.robot import Robot

__all__ = ["redundancy_text"]


def redundancy_text(robot: Robot) -> int | str:
    """``r = m - n`` (paper eq. 1), or what it means when EE1 has no ordinary cables."""
    if not robot.cables:
        return "EE1 fixed (no ordinary cables)"
    return robot.redundancy


def _show_arguments(p: argparse.ArgumentParser) -> None:
    add_pose_argument(p)
    p.add_argument("--plot", default=None, metavar="PATH",
                   help="also write a 3-D view of the robot at the pose (PNG/PDF), cables"
                   " coloured by tension")
    p.add_argument("--lE", type=float, default=None,
                   help="EE2's position along each rod for --plot [m] (default: mid-rod)")


@command("show", "readable summary of a model: cables, lengths at the pose, redundancy")
def run_show(args: argparse.Namespace) -> dict[str, Any]:
    """Summary of a robot at its nominal pose (or ``--pose``)."""
    robot = load_model(args.model)
    pose = pose_from_args(robot, args)
    kin = robot_kinematics(robot, pose)
    out = {
        "name": robot.name,
        "description": robot.description,
        "source": robot.source,
        "m": robot.m,
        "n": robot.n,
        "redundancy": redundancy_text(robot),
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
    if getattr(args, "plot", None):
        from cdpr.figures import plt
        from cdpr.view.robot3d import plot_robot

        fig = plot_robot(robot, pose, lE=args.lE if robot.actuators else None, path=args.plot)
        plt.close(fig)
        out["plot"] = args.plot
    return out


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


def _export_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("path", help="model file to write (.toml)")
    p.add_argument("--force", action="store_true", help="overwrite an existing file")


@command("export", "write a model (a built-in example or a model file) to a model file (.toml)")
def run_export(args: argparse.Namespace) -> dict[str, Any]:
    """Write MODEL to PATH: an example's or a file's own text (comments kept), checked first."""
    target = output_file(args.path, "path", force=args.force, suffix=".toml")
    robot = load_model(args.model)  # validates a file, or names the closest example
    is_example = args.model in example_names()
    if is_example:
        text = example_text(args.model)
    else:
        text = Path(args.model).read_text(encoding="utf-8")
    if loads(text) != robot:  # pragma: no cover - the text is the one just loaded
        text = dumps(robot)
    target.write_text(text, encoding="utf-8")
    return {"example" if is_example else "model_file": args.model, "path": target}


run_export.arguments = _export_arguments  # type: ignore[attr-defined]


@command("examples", "list the built-in examples")
def run_examples(args: argparse.Namespace) -> dict[str, Any]:
    """Names and descriptions of the built-in examples."""
    return {n: load_example(n).description for n in example_names()}
