"""``cdpr calibrate``: anchors, attachments and length offsets from measured poses and lengths.

``cdpr calibrate MODEL DATA.csv [--fit anchors,attachments,offsets] [--noise SD]
[--out calibrated.toml] [--json]``; DATA.csv holds the pose columns ``x, y, z, rx, ry, rz`` and
one length column per measured cable (:mod:`cdpr.calibrate.data`).
"""

from __future__ import annotations

import argparse
import sys
import warnings
from typing import Any

from cdpr.calibrate.data import load_calibration_data
from cdpr.calibrate.problem import GROUPS, calibrate
from cdpr.cli.common import command, output_file
from cdpr.identify.noise import FitWarning
from cdpr.io.examples import load_model
from cdpr.io.model_file import save


def _calibrate_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("data", help="calibration file (CSV: x,y,z,rx,ry,rz and one length column per"
                   " cable, named as the cable)")
    p.add_argument("--fit", default=",".join(GROUPS),
                   help=f"comma-separated groups among {', '.join(GROUPS)} (default: all)")
    p.add_argument("--noise", type=float, default=None,
                   help="sd of the length readings [m] (default: estimated from the residuals)")
    p.add_argument("--out", help="write the calibrated model file here (TOML; the offsets are"
                   " reported, not written)")


@command("calibrate", "fit anchors, attachments and length offsets to measured poses (CSV)")
def run_calibrate(args: argparse.Namespace) -> dict[str, Any]:
    """Estimates, 95 % intervals, identifiability and residuals; the calibrated model file."""
    if args.out:  # before the fit: a bad path is not found after the work
        output_file(args.out, "--out", force=True, suffix=".toml")
    robot = load_model(args.model)
    data = load_calibration_data(args.data)
    with warnings.catch_warnings():  # reported below and in the output, not as a Python warning
        warnings.simplefilter("ignore", FitWarning)
        res = calibrate(robot, data, args.fit, noise_sd=args.noise)
    for w in res.warnings:
        print(f"cdpr calibrate: warning: {w}", file=sys.stderr)
    out: dict[str, Any] = {"model": robot.name, "data": args.data, "poses": data.n_poses,
                           "cables": list(data.cables), **res.as_dict()}
    if args.out and res.robot is not None:
        out["model_file"] = str(save(res.robot, args.out))
    return out


run_calibrate.arguments = _calibrate_arguments  # type: ignore[attr-defined]
