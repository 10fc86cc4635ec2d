"""``cdpr show``, ``ik``, ``export``, ``examples``, ``help``: a summary, the IK, files, the reference."""

from __future__ import annotations

import argparse
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from cdpr.cli.common import add_pose_argument, command, output_file, pose_from_args
from cdpr.errors import InvalidInputError
from cdpr.io.examples import example_names, example_text, load_example, load_model
from cdpr.io.model_file import dumps, loads
from cdpr.io.schema import reference_markdown
from cdpr.kinematics import motion_selection, robot_kinematics, structure_matrix
from cdpr.passive_wrench import spring_function
from cdpr.pose import Pose
from cdpr.robot import Robot

__all__ = ["DOCS_URL", "HELP_TOPICS", "redundancy_text", "structure_rank"]


def redundancy_text(robot: Robot) -> int | str:
    """``r = m - n`` (paper eq. 1), or what it means when EE1 has no ordinary cables."""
    if not robot.cables:
        return "EE1 fixed (no ordinary cables)"
    return robot.redundancy


def structure_rank(robot: Robot, pose: Pose, n_poses: int = 6, seed: int = 0) -> dict[str, Any]:
    """Rank of the structure matrix ``S W`` (eq. 3 in the motion pattern's rows) at several poses.

    The poses are ``pose`` and ``n_poses - 1`` seeded perturbations of it (+-2 cm, +-0.05 rad).
    W's columns: the ordinary cables (:func:`cdpr.kinematics.structure_matrix`) and, for each
    compliant actuator, its spring branch at A along A -> B (where C lies when the spring is
    taut and the rod's pull small; the true A -> C needs the actuator's equilibrium). A rank
    below ``n`` at every pose means the cables can never hold EE1 in its motion pattern: the
    layout, not the pose, is at fault.

    Returns
    -------
    dict
        ``motion_pattern``, ``n``, ``rank`` (per pose), ``poses``, ``reachable`` (max rank == n),
        or ``{"reachable": None, ...}`` for a robot whose EE1 is fixed (no ordinary cables).
    """
    out: dict[str, Any] = {"motion_pattern": robot.motion_pattern, "n": robot.n}
    if not robot.cables:
        return {**out, "rank": [], "poses": 0, "reachable": None}
    rng = np.random.default_rng(seed)
    poses = [pose] + [Pose.from_euler(pose.position + rng.uniform(-0.02, 0.02, 3),
                                      pose.euler + rng.uniform(-0.05, 0.05, 3))
                      for _ in range(n_poses - 1)]
    ranks = []
    for q in poses:
        kin = robot_kinematics(robot, q)
        P, U = list(kin.moment_arms), list(kin.unit_vectors)
        for a in robot.actuators:
            A = q.to_frame(a.A)
            P.append(A - q.position)
            U.append((a.B - A) / np.linalg.norm(a.B - A))
        W = motion_selection(robot.motion_pattern, q.rotation) @ structure_matrix(np.array(P),
                                                                                 np.array(U))
        ranks.append(int(np.linalg.matrix_rank(W)))
    return {**out, "rank": ranks, "poses": len(poses), "reachable": max(ranks) == robot.n}


def _show_arguments(p: argparse.ArgumentParser) -> None:
    add_pose_argument(p)
    p.add_argument("--plot", default=None, metavar="PATH",
                   help="also write a 3-D view of the robot at the pose (PNG/PDF), cables"
                   " coloured by tension")
    p.add_argument("--html", default=None, metavar="PATH",
                   help="also write an interactive 3-D view (a self-contained .html file, needs"
                   ' the view extra: pip install "cdpr[view]"), cables coloured by tension')
    p.add_argument("--hull", default=None, metavar="HULL.npz",
                   help="with --html: a hull's surface (a `cdpr hull --out` file)")
    p.add_argument("--map", default=None, metavar="WORKSPACE.npz",
                   help="with --html: a map's feasible poses (a `cdpr workspace` workspace.npz)")
    p.add_argument("--lE", type=float, default=None,
                   help="EE2's position along each rod for --plot and --html [m] (default:"
                   " mid-rod)")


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
        "structure_rank": structure_rank(robot, pose),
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
    if robot.springs:  # passive springs: their length and force K (l - l0) at the pose
        _, lengths, forces = (np.asarray(v, dtype=float).ravel()
                              for v in spring_function(robot)(pose.as_vector()))
        out["springs"] = [
            {"name": s.name, "anchor_m": s.anchor, "stiffness_N_per_m": s.stiffness,
             "rest_length_m": s.rest_length, "length_m": float(L), "force_N": float(f)}
            for s, L, f in zip(robot.springs, lengths, forces, strict=True)
        ]
    rank = out["structure_rank"]
    if rank["reachable"] is False:
        warnings.warn(
            f"the structure matrix has rank {max(rank['rank'])} < n = {rank['n']} at each of"
            f" {rank['poses']} poses near the pose: the cable layout can never hold EE1 in its"
            f" motion pattern {rank['motion_pattern']} (change the anchors/attachments, add"
            " cables, or declare a smaller motion_pattern)", UserWarning, stacklevel=2)
    if getattr(args, "plot", None):
        from cdpr.figures import plt
        from cdpr.view.robot3d import plot_robot

        fig = plot_robot(robot, pose, lE=args.lE if robot.actuators else None, path=args.plot)
        plt.close(fig)
        out["plot"] = args.plot
    if getattr(args, "html", None):
        out["html"] = _html(robot, pose, args)
    elif getattr(args, "hull", None) or getattr(args, "map", None):
        raise InvalidInputError("--hull/--map", args.hull or args.map, "--html PATH as well"
                                " (they are drawn on the interactive view)")
    return out


def _html(robot: Robot, pose: Pose, args: argparse.Namespace) -> Path:
    """``cdpr show --html``: the interactive view, with ``--hull`` and ``--map`` drawn on it."""
    from cdpr.cli.workspace import read_hull
    from cdpr.view.html import html_view
    from cdpr.workspace.result import WorkspaceMap

    target = output_file(args.html, "--html", force=True, suffix=".html")
    hull = None if args.hull is None else read_hull(args.hull)
    wmap = None
    if args.map is not None:
        try:
            wmap = WorkspaceMap.load(args.map)
        except (OSError, KeyError, ValueError) as err:
            raise InvalidInputError("--map", args.map, "a workspace.npz written by `cdpr"
                                    f" workspace` ({type(err).__name__})") from None
    return html_view(robot, pose, lE=args.lE if robot.actuators else None, hull=hull,
                     wmap=wmap, path=target)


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


#: Topics of ``cdpr help``: name -> (one-line description, function returning the text).
HELP_TOPICS: dict[str, tuple[str, Any]] = {
    "model-file": ("every table and key of a model file (TOML), with units, defaults and ranges",
                   lambda: reference_markdown()),
}
#: Where the documentation lives for a reader without the repository (an installed wheel).
DOCS_URL = "https://github.com/cdpr-dev/cdpr/tree/main/docs"


def _help_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("topic", nargs="?", default=None,
                   help=f"one of {', '.join(HELP_TOPICS)} (default: list the topics)")


@command("help", "print a reference page, e.g. `cdpr help model-file` (the model file's keys)")
def run_help(args: argparse.Namespace) -> dict[str, Any] | str:
    """The text of a help topic (Markdown), or the list of topics."""
    if args.topic is None:
        return {"topics": {k: v[0] for k, v in HELP_TOPICS.items()}, "documentation": DOCS_URL}
    if args.topic not in HELP_TOPICS:
        raise InvalidInputError("topic", args.topic, f"one of {sorted(HELP_TOPICS)}")
    return HELP_TOPICS[args.topic][1]()


run_help.arguments = _help_arguments  # type: ignore[attr-defined]
