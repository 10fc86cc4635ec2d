"""``cdpr control``: EE2 tracking an lE ramp in closed loop on the dynamic model (issue 14)."""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

from cdpr.cli.common import (
    add_actuator_argument,
    command,
    named_lengths,
    output_file,
    progress,
    require_actuator,
)
from cdpr.control.options import ANTI_WINDUP, ControlOptions
from cdpr.control.simulate import simulate_control
from cdpr.errors import InvalidInputError
from cdpr.io.examples import load_model
from cdpr.robot import Robot


def _control_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--lE-from", type=float, required=True, help="EE2's start along the rod [m]")
    p.add_argument("--lE-to", type=float, required=True, help="EE2's end along the rod [m]")
    p.add_argument("--speed", type=float, required=True, help="EE2's speed along the rod [m/s]")
    p.add_argument("--seed", type=int, default=0,
                   help="seed of the sensors' noise (default 0); -1: no noise (quantisation only)")
    p.add_argument("--hold", type=float, default=ControlOptions.hold,
                   help=f"time simulated after the ramp [s] (default {ControlOptions.hold})")
    p.add_argument("--dt", type=float, default=ControlOptions.dt,
                   help=f"sample period of the loop [s] (default {ControlOptions.dt})")
    p.add_argument("--v-max", type=float, default=ControlOptions.v_max,
                   help=f"winch speed limit [m/s] (default {ControlOptions.v_max})")
    p.add_argument("--a-max", type=float, default=ControlOptions.a_max,
                   help=f"winch acceleration limit [m/s^2] (default {ControlOptions.a_max})")
    p.add_argument("--tension-max", type=float, default=None,
                   help="winch tension limit [N] (default: the actuator's, 95 N)")
    p.add_argument("--anti-windup", choices=ANTI_WINDUP, default=ControlOptions.anti_windup,
                   help="anti-windup of both integrators")
    p.add_argument("--feedforward-only", action="store_true",
                   help="outer gains zero: the planner's feedforward and the winch's PID alone")
    p.add_argument("--plant", default=None, help="plant/model mismatch: simulate this model "
                   "(file or example) while the controller and the EKF use MODEL")
    p.add_argument("--plant-set", action="append", default=[], metavar="FIELD=VALUE",
                   help="plant/model mismatch: the plant is MODEL (or --plant) with this "
                   "actuator field changed, e.g. mass_EE2=0.36 or EA_B=771.9 (SI; repeatable)")
    p.add_argument("--others-lE", action="append", default=[], metavar="NAME=LE",
                   help="robots with several actuators: the other actuator NAME holds its EE2 at "
                   "LE [m] (winch held; repeatable, one per other actuator) while --actuator "
                   "is controlled")
    p.add_argument("--plot", default=None, help="figure file (PNG/PDF): command, estimate, "
                   "truth and tensions with their limits")
    p.add_argument("--csv", default=None, help="CSV file of every sample")
    p.add_argument("--force", action="store_true", help="overwrite existing output files")
    add_actuator_argument(p)


@command("control", "EE2 tracking --lE-from -> --lE-to at --speed in closed loop "
         "(dynamics, encoders, EKF, limits)")
def run_control(args: argparse.Namespace) -> dict[str, Any]:
    """Closed-loop simulation; the summary, and the figure / CSV when asked."""
    plot = output_file(args.plot, "--plot", force=args.force) if args.plot else None
    csv = output_file(args.csv, "--csv", force=args.force, suffix=".csv") if args.csv else None
    gains = {"kp_outer": 0.0, "ki_outer": 0.0} if args.feedforward_only else {}
    opts = ControlOptions(dt=args.dt, hold=args.hold, v_max=args.v_max, a_max=args.a_max,
                          tension_max=args.tension_max, anti_windup=args.anti_windup, **gains)
    robot = load_model(args.model)
    require_actuator(robot, "control")
    plant = _plant(robot, args)
    with progress(args, 1, "control: closed loop") as bar:
        res = simulate_control(robot, args.lE_from, args.lE_to, args.speed, options=opts,
                               seed=None if args.seed < 0 else args.seed,
                               actuator=args.actuator, plant=plant,
                               hold=_others(args.others_lE))
        bar.update()
    out: dict[str, Any] = {"model": robot.name, "lE_from_m": args.lE_from,
                           "lE_to_m": args.lE_to, "speed_m_s": args.speed}
    if plant is not None:
        out["plant"] = {"model": plant.name, **dict(_assignment(t) for t in args.plant_set)}
    out.update(res.summary())
    for warning in out["warnings"]:  # what the run could not do, also on stderr
        print(f"cdpr control: warning: {warning}", file=sys.stderr)
    files = {}
    if csv is not None:
        files["csv"] = res.save_csv(csv)
    if plot is not None:
        res.plot(plot, title=f"{robot.name}: lE {args.lE_from} -> {args.lE_to} m at "
                 f"{args.speed} m/s")
        files["figure"] = plot
    if files:
        out["files"] = files
    return out


def _others(items: list[str]) -> dict[str, float] | None:
    """``--others-lE NAME=LE`` as ``{name: lE}`` (None when not given)."""
    return named_lengths(items, "--others-lE") or None


def _assignment(text: str) -> tuple[str, float]:
    """``FIELD=VALUE`` of ``--plant-set`` as (field, float)."""
    name, sep, value = text.partition("=")
    try:
        number = float(value)
    except ValueError:
        number = math.nan
    if not sep or name not in _PLANT_FIELDS or not math.isfinite(number):
        raise InvalidInputError("--plant-set", text, f"FIELD=VALUE with FIELD one of "
                                f"{list(_PLANT_FIELDS)} and a finite number (SI)")
    return name, number


#: Actuator fields ``--plant-set`` may change (the scalar physical parameters).
_PLANT_FIELDS = ("mass_EE2", "mass_C", "EA_B", "EA_D", "lD0", "kA", "lA0", "F_enc",
                 "rod_length", "pulley_radius")


def _plant(robot: Robot, args: argparse.Namespace) -> Robot | None:
    """The plant of ``--plant`` / ``--plant-set`` (None: no mismatch)."""
    if args.plant is None and not args.plant_set:
        return None
    plant = robot if args.plant is None else load_model(args.plant)
    changes = dict(_assignment(t) for t in args.plant_set)
    return plant.replace_actuator(args.actuator, **changes) if changes else plant


run_control.arguments = _control_arguments  # type: ignore[attr-defined]
