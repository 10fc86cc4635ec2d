"""``cdpr tensions``: the whole robot's equilibrium (actuators + tension distribution) at a pose.

Registered with :func:`cdpr.cli.main.command`; :func:`cdpr.cli.main._load_command_modules` imports this
module when the parser is built.
"""

from __future__ import annotations

import argparse
import warnings
from typing import Any

from cdpr.cli.common import add_pose_argument, command, pose_from_args, spring_rows
from cdpr.errors import InvalidInputError
from cdpr.io.examples import load_model
from cdpr.statics.equilibrium import solve_robot
from cdpr.tensions.inputs import OBJECTIVES
from cdpr.workspace.grid import outside_frame


def _tensions_arguments(p: argparse.ArgumentParser) -> None:
    add_pose_argument(p)
    g = p.add_mutually_exclusive_group()
    g.add_argument("--lE", type=float, help="EE2's position along the rod [m] (inverse mode)")
    g.add_argument("--lB0", type=float, help="winch cable unstretched length [m] (prediction)")
    p.add_argument("--solver", default="osqp",
                   help="QP solver, one of qpsolvers.available_solvers (default osqp)")
    p.add_argument("--objective", default="min-norm", choices=OBJECTIVES,
                   help="tension distribution objective (default min-norm); weighted needs"
                   " --weights")
    p.add_argument("--weights", nargs="+", type=float, metavar="W",
                   help="with --objective weighted: one positive weight per cable of EE1 (the"
                   " ordinary cables in model order, then each actuator's spring branch)")
    p.add_argument("--method", default="newton",
                   help="rootfinder of the actuator's equilibrium (default newton)")


@command("tensions", "whole robot's equilibrium: compliant actuators + every cable's tension")
def run_tensions(args: argparse.Namespace) -> dict[str, Any]:
    """Every cable's name, length, tension and bounds, feasibility, margin and EE2's state.

    Raises
    ------
    InvalidInputError, UnknownMethodError, UnreachableError
        As :func:`cdpr.statics.equilibrium.solve_robot` (reported by :func:`cdpr.cli.main`).

    """
    robot = load_model(args.model)
    pose = pose_from_args(robot, args)
    if args.weights is not None and args.objective != "weighted":
        raise InvalidInputError("--weights", args.weights, "no --weights without --objective"
                                " weighted")
    if args.objective == "weighted":
        if args.weights is None or len(args.weights) != robot.m:
            raise InvalidInputError("--weights", args.weights, f"{robot.m} positive weights for"
                                    f" --objective weighted (one per cable of EE1, m = {robot.m})")
    outside = outside_frame(robot, *pose.position)
    if outside:
        warnings.warn(f"pose {outside}", UserWarning, stacklevel=2)
    eq = solve_robot(robot, pose, lE=args.lE, lB0=args.lB0, solver=args.solver,
                     objective=args.objective, method=args.method, weights=args.weights)
    out = {"model": robot.name, **eq.as_dict()}
    if robot.springs:  # the passive springs' known pull, part of EE1's external wrench
        out["springs"] = spring_rows(robot, pose)
    return out


run_tensions.arguments = _tensions_arguments  # type: ignore[attr-defined]
