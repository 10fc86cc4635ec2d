"""``cdpr solve``, ``cdpr sweep`` and ``cdpr demo``: the compliant actuator from the command line."""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

import numpy as np

from cdpr.actuator.plots import plot_sweep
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
from cdpr.robot import Robot
from cdpr.statics.loaded import actuator_solvers


def _solver(robot: Robot, actuator: str | None) -> ActuatorSolver:
    """The shared solver of ``actuator`` (:func:`cdpr.statics.loaded.actuator_solvers`)."""
    a = robot.actuator(actuator)  # a typed error for an unknown or missing name
    j = next(i for i, b in enumerate(robot.actuators) if b is a)
    return actuator_solvers(robot)[j]


def _solve_arguments(p: argparse.ArgumentParser) -> None:
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--lB0", type=float, help="winch cable unstretched length [m] (prediction)")
    g.add_argument("--lE", type=float, help="desired EE2 position along the rod [m] (inverse)")
    p.add_argument("--lA", type=float, help="sensor reading [m] (estimation, with --lB0)")
    p.add_argument("--method", default="newton",
                   help="newton (default), fast_newton, kinsol, ipopt; paper, fixed-point with --lA")
    add_actuator_argument(p)
    add_pose_argument(p)


@command("solve", "equilibrium of the compliant actuator from lB0 (+ lA) or, inverse, from lE")
def run_solve(args: argparse.Namespace) -> dict[str, Any]:
    """One equilibrium: prediction, estimation or inverse."""
    robot = load_model(args.model)
    require_actuator(robot, "solve")
    solver = _solver(robot, args.actuator)
    pose = pose_from_args(robot, args)
    if args.lE is not None:
        if args.lA is not None:
            raise InvalidInputError("--lA", args.lA, "no --lA with --lE (inverse mode)")
        res = solver.inverse(args.lE, pose=pose, method=args.method)
    elif args.lA is not None:
        res = solver.estimate(args.lB0, args.lA, pose=pose, method=args.method)
    else:
        res = solver.predict(args.lB0, pose=pose, method=args.method)
    return res.summary()


run_solve.arguments = _solve_arguments  # type: ignore[attr-defined]


def _sweep_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--lB0-from", type=float, required=True, help="first winch length [m]")
    p.add_argument("--lB0-to", type=float, required=True, help="last winch length [m]")
    p.add_argument("--samples", type=int, default=400, help="number of samples (default 400)")
    p.add_argument("--method", default="newton", help="rootfinder plugin (default newton)")
    p.add_argument("--out", default="cdpr-sweep", help="output folder (CSV, NPZ, PNG)")
    add_actuator_argument(p)
    add_pose_argument(p)


@command("sweep", "lE, lA, tB, tD over a winch ramp: CSV + Figures 12-15 analogues")
def run_sweep(args: argparse.Namespace) -> dict[str, Any]:
    """A warm-started prediction trajectory over an lB0 ramp, written to files."""
    if args.samples < 2:
        raise InvalidInputError("--samples", args.samples, "an integer >= 2")
    robot = load_model(args.model)
    require_actuator(robot, "sweep")
    out = output_folder(args.out)
    with progress(args, 3, "sweep: model") as bar:
        solver = _solver(robot, args.actuator)
        bar.update()
        bar.set_description(f"sweep: {args.samples} samples")
        grid = np.linspace(args.lB0_from, args.lB0_to, args.samples)
        res = solver.trajectory(grid, poses=pose_from_args(robot, args), method=args.method)
        bar.update()
        bar.set_description("sweep: files")
        files = {"csv": res.save_csv(out / "sweep.csv"), "npz": res.save_npz(out / "sweep.npz"),
                 "figure": out / "sweep.png"}
        plot_sweep(res, files["figure"], title=f"{robot.name}: winch sweep")
        bar.update()
    valid = res.valid
    return {
        "samples": res.n_samples, "valid_samples": int(valid.sum()),
        "failed_checks": res.reasons(),
        "lE_range_valid_m": [float(np.min(res.lE[valid])), float(np.max(res.lE[valid]))]
        if valid.any() else None,
        "max_residual": float(np.max(res.residual)), "time_per_sample_s": res.time_s / res.n_samples,
        "files": files,
    }


run_sweep.arguments = _sweep_arguments  # type: ignore[attr-defined]


def _demo_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", default="cdpr-demo", help="output folder (CSV, PNG, summary.md)")
    p.add_argument("--samples", type=int, default=400, help="ramp samples (default 400)")


#: Expected run time of ``cdpr demo`` at 400 samples [s] with the compile cache warm and cold
#: (measured on 2 loaded cores: 5.8 s warm, 7.3 s cold at load 3.3-3.7; printed at the start).
DEMO_SECONDS = (10, 30)


def _say(args: argparse.Namespace, line: str) -> None:
    """One progress line on stderr (not with ``--quiet``)."""
    if not getattr(args, "quiet", False):
        print(line, file=sys.stderr, flush=True)


@command("demo", "the paper's simulated experiment on the built-in sensors2018 model (Figs. 12-15,"
         " Tables 4-6)")
def run_demo(args: argparse.Namespace) -> dict[str, Any]:
    """Run :func:`cdpr.paper.experiment.paper_experiment` on MODEL (default sensors2018) and write files."""
    if args.samples < 2:
        raise InvalidInputError("--samples", args.samples, "an integer >= 2")
    start = time.perf_counter()
    robot = load_model(args.model)
    out = output_folder(args.out)
    warm, cold = (max(round(t * args.samples / 400), 1) for t in DEMO_SECONDS)
    _say(args, f"cdpr demo: the paper's experiment, {args.samples} samples against two references;"
         f" expected about {warm} s (up to {cold} s on the first run, which compiles)")
    from cdpr.paper.experiment import STAGES, paper_experiment

    count = iter(range(1, len(STAGES) + 1))

    def step(stage: str) -> None:
        _say(args, f"  [{next(count)}/{len(STAGES)}] {stage} done"
             f" ({time.perf_counter() - start:.1f} s)")

    res = paper_experiment(robot, samples=args.samples, out=out, progress=step)
    files = {"summary": out / "summary.md", "figure": out / "figures_12_15.png",
             "figure_dynamic": out / "figures_12_15_dynamic.png",
             "simulation_csv": out / "simulation.csv", "methods_csv": out / "methods.csv"}
    static, dynamic = res.table, res.comparisons["dynamic"].table
    if getattr(args, "json", False):
        return {"summary_table": static, "dynamic_table": dynamic, "files": files}
    return _demo_text(static, dynamic, files)


def _demo_text(static: list[dict[str, Any]], dynamic: list[dict[str, Any]],
               files: dict[str, Any]) -> str:
    """The demo's answer in a few lines: Table 5's mean absolute errors and where the files are."""
    dyn = {r["method"]: r for r in dynamic}
    lines = ["mean |error| against the quasi-static reference / the dynamic one (the paper's"
             " Table 5; every table in summary.md):",
             f"  {'method':<16}{'lE [mm]':>18}{'tB [N]':>18}{'tD [N]':>20}"]
    for r in static:
        d = dyn.get(r["method"], {})
        cells = [f"{r[k] * f:{w}} / {d.get(k, float('nan')) * f:{w}}" for k, f, w in
                 (("lE_abs_mm", 1, ".3f"), ("tB_abs_N", 1, ".3f"), ("tD_abs_N", 1, ".4f"))]
        lines.append(f"  {r['method']:<16}{cells[0]:>18}{cells[1]:>18}{cells[2]:>20}")
    lines.append("files:")
    lines += [f"  {k}: {v}" for k, v in files.items()]
    return "\n".join(lines)


run_demo.arguments = _demo_arguments  # type: ignore[attr-defined]
