"""``cdpr identify``: fit model and encoder parameters to recorded experiments.

``cdpr identify MODEL DATA... --fit EA_B,kA [--out fitted.toml] [--report report.json]
[--plot residuals.png] [--lA-noise SD] [--lE-noise SD | --estimate-noise] --json``; ``--fit spring_curve
[--knots K]`` fits the spring's monotone force table at K knots (written into ``--out``).
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path
from typing import Any

from cdpr.cli.common import add_actuator_argument, command, jsonable, output_file, require_actuator
from cdpr.identify.noise import FitWarning
from cdpr.identify.parameters import FITTABLE
from cdpr.identify.plots import plot_residuals
from cdpr.identify.problem import Identifier
from cdpr.identify.tables import deviation_table
from cdpr.io.examples import load_model
from cdpr.io.model_file import save
from cdpr.sensors.data import load_experiment
from cdpr.sensors.encoder import Sensors, lx_ep_40, winch_encoder


def _identify_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("data", nargs="+",
                   help="experiment files (.csv or .npz; the format: the user guide's page"
                   " https://github.com/cdpr-dev/cdpr/blob/main/docs/guide/estimation-identification.md;"
                   " a synthetic example ships in the folder data/ of cdpr.identify)")
    p.add_argument("--fit", required=True,
                   help="comma-separated parameters among " + ", ".join(FITTABLE)
                   + ", spring_curve (the spring's monotone force table, see --knots)")
    p.add_argument("--knots", type=int, default=5,
                   help="knots of spring_curve, spread over the lA readings' range (default 5)")
    p.add_argument("--out", help="write the fitted model file here (TOML)")
    p.add_argument("--report", help="write the JSON report here")
    p.add_argument("--plot", help="write the residual plot here (PNG/PDF)")
    p.add_argument("--lA-noise", type=float, default=0.0,
                   help="white-noise sd of the lA encoder [m], besides its quantisation")
    p.add_argument("--lE-noise", type=float, default=0.0,
                   help="white-noise sd of the lE encoder [m], besides its quantisation")
    p.add_argument("--estimate-noise", action="store_true",
                   help="estimate the lA and lE readings' noise from the residuals (the intervals"
                   " follow) instead of the declared --lA-noise/--lE-noise")
    p.add_argument("--allow-gaps", action="store_true", help="accept dropped samples")
    add_actuator_argument(p)


@command("identify", "fit model and encoder parameters to experiments (CSV/NPZ)")
def run_identify(args: argparse.Namespace) -> dict[str, Any]:
    """Estimates, 95 % intervals, correlations, identifiability and the deviation tables."""
    for option, suffix in (("out", ".toml"), ("report", None), ("plot", None)):
        if getattr(args, option):  # before the fit: a bad path is not found after the work
            output_file(getattr(args, option), f"--{option}", force=True, suffix=suffix)
    robot = load_model(args.model)
    require_actuator(robot, "identify")
    exps = [load_experiment(d, allow_gaps=args.allow_gaps) for d in args.data]
    has_lE = any(e.lE is not None for e in exps)
    sensors = Sensors(winch_encoder(), lx_ep_40("lA", noise_sd=args.lA_noise),
                      lx_ep_40("lE", noise_sd=args.lE_noise) if has_lE else None)
    with warnings.catch_warnings():  # reported below and in the output, not as a Python warning
        warnings.simplefilter("ignore", FitWarning)
        res = Identifier(robot, args.fit, sensors, args.actuator, knots=args.knots).fit(
            exps, noise="estimate" if args.estimate_noise else "declared")
    for w in res.warnings:
        print(f"cdpr identify: warning: {w}", file=sys.stderr)
    out: dict[str, Any] = {"model": robot.name, "data": list(args.data), **res.as_dict()}
    if res.identifiable:
        tables = {}
        for e, (name, pred) in zip(exps, res.predicted.items(), strict=True):
            tables[name] = {ch: deviation_table(getattr(e, ch), p) for ch, p in pred.items()
                            if ch != "lB0"}
        out["deviation_tables_m"] = tables
        if args.out and res.robot is not None:
            out["model_file"] = str(save(res.robot, args.out))
        if args.plot:
            plot_residuals(res, args.plot)
            out["plot"] = args.plot
    if args.report:
        Path(args.report).write_text(json.dumps(jsonable(out), indent=2), encoding="utf-8")
        out["report"] = args.report
    return out


run_identify.arguments = _identify_arguments  # type: ignore[attr-defined]
