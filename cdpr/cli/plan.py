"""``cdpr plan``: a winch plan lB0(t) for EE2 moving from one lE to another, written to files."""

from __future__ import annotations

import argparse
from typing import Any

from cdpr.actuator.solver import ActuatorSolver
from cdpr.cli.common import (
    add_actuator_argument,
    add_pose_argument,
    command,
    output_folder,
    pose_from_args,
    progress,
    require_actuator,
)
from cdpr.errors import InvalidInputError
from cdpr.io.examples import load_model
from cdpr.planning.optimal import plan_optimal
from cdpr.planning.plots import plot_plan
from cdpr.planning.problem import OBJECTIVES
from cdpr.planning.profiles import ramp
from cdpr.planning.results import WinchLimits, WinchPlan
from cdpr.robot import Robot


def _plan_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--lE-from", type=float, required=True, help="EE2's start along the rod [m]")
    p.add_argument("--lE-to", type=float, required=True, help="EE2's end along the rod [m]")
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--speed", type=float, help="EE2's speed along the rod [m/s]")
    g.add_argument("--time", type=float, help="duration of the motion [s]")
    p.add_argument("--objective", choices=OBJECTIVES, default="track",
                   help="track (the lE ramp, default), min-time (free duration; --speed/--time"
                   " give the initial guess) or smooth (minimum winch acceleration)")
    p.add_argument("--samples", type=int, default=100, help="number of samples (default 100)")
    p.add_argument("--v-max", type=float, default=WinchLimits.v_max,
                   help=f"winch speed limit [m/s] (default {WinchLimits.v_max})")
    p.add_argument("--a-max", type=float, default=WinchLimits.a_max,
                   help=f"winch acceleration limit [m/s^2] (default {WinchLimits.a_max})")
    p.add_argument("--jerk", action="store_true", help="smooth: minimise the jerk instead")
    p.add_argument("--robot", default=None,
                   help="whole robot model whose tension feasibility is checked per sample")
    p.add_argument("--keep-feasible", action="store_true",
                   help="with --robot: constrain the plan to keep every cable within its bounds")
    p.add_argument("--margin", type=float, default=0.0,
                   help="with --keep-feasible: clearance kept from the cable bounds [N]")
    p.add_argument("--out", default="cdpr-plan", help="output folder (CSV, PNG)")
    add_actuator_argument(p)
    add_pose_argument(p)


@command("plan", "winch plan lB0(t) moving EE2 from --lE-from to --lE-to: CSV + plot")
def run_plan(args: argparse.Namespace) -> dict[str, Any]:
    """An optimal winch plan (IPOPT on the model), written to ``--out``."""
    if args.samples < 4:
        raise InvalidInputError("--samples", args.samples, "an integer >= 4")
    robot = load_model(args.model)
    require_actuator(robot, "plan")
    out = output_folder(args.out)
    with progress(args, 3, "plan: model") as bar:
        solver = ActuatorSolver(robot, args.actuator)
        bar.update()
        bar.set_description(f"plan: {args.objective} (IPOPT)")
        plan = _solve(solver, robot, args)
        bar.update()
        bar.set_description("plan: files")
        files = {"csv": plan.save_csv(out / "plan.csv"), "figure": out / "plan.png"}
        if plan.initial is not None:
            files["inverse_path_csv"] = plan.initial.result.save_csv(out / "inverse_path.csv")
        plot_plan(plan, files["figure"], title=f"{robot.name}: {args.objective} plan")
        bar.update()
    return {**plan.summary(), "files": files}


def _solve(solver: ActuatorSolver, robot: Robot, args: argparse.Namespace) -> WinchPlan:
    """The plan of the command line's arguments."""
    pose = pose_from_args(robot, args)
    profile = ramp(args.lE_from, args.lE_to, speed=args.speed, duration=args.time,
                   samples=args.samples)
    limits = WinchLimits(v_max=args.v_max, a_max=args.a_max)
    kwargs: dict[str, Any] = {"samples": args.samples, "limits": limits, "poses": pose,
                              "robot": args.robot, "keep_feasible": args.keep_feasible,
                              "margin": args.margin}
    if args.objective == "track":
        kwargs["profile"] = profile
    else:
        kwargs.update(lE_from=args.lE_from, lE_to=args.lE_to, duration=profile.duration,
                      smooth="jerk" if args.jerk else "acceleration")
        if args.objective == "min-time" and args.speed is not None:
            kwargs["duration"] = None  # the naive constant-speed plan seeds the duration
    return plan_optimal(solver, args.objective, **kwargs)


run_plan.arguments = _plan_arguments  # type: ignore[attr-defined]
