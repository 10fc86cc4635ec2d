"""Workspace maps: batched pipeline vs a per-pose loop, serial vs 2 processes, 10^6-pose memory.

Run from the repository root::

    python benchmarks/bench_workspace.py [--quick]

Writes ``benchmarks/results/workspace.md`` and ``.csv``. Times are wall-clock on this machine;
compare the ratios. The per-pose loop is what a straightforward implementation does: for each
pose ``ActuatorSolver.inverse`` (cold start at that pose) then ``cdpr.tensions.distribute`` (QP)
with the spring tension fixed; it runs on a small sample only.
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import casadi
import numpy as np
from _common import cpu_name, write_rows_csv

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # run from a checkout without installing

from cdpr import (
    Pose,
    load_example,
)
from cdpr.actuator import ActuatorSolver
from cdpr.statics import actuator_wrench, external_wrench, robot_wrench_matrices
from cdpr.tensions import distribute
from cdpr.workspace import PoseGrid, compute_map

LE = 0.2  # [m]


def _rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _loop(robot, grid: PoseGrid, n: int, seed: int = 0) -> tuple[float, np.ndarray]:
    """Per-pose loop on n random poses of grid: seconds per pose and feasibility."""
    solver = ActuatorSolver(robot)
    rng = np.random.default_rng(seed)
    P = grid.poses()[rng.choice(grid.size, n, replace=False)]
    nc = len(robot.cables)
    span = max(c.tension_max - c.tension_min for c in robot.cables) + 1.0
    feas = np.zeros(n, bool)
    t0 = time.perf_counter()
    for i, p in enumerate(P):
        pose = Pose(p[:3], p[3:].reshape(3, 3, order="F"))
        if robot.actuators:
            try:
                res = solver.inverse(LE, pose=pose, strict=False)
            except Exception:  # unreachable lE, slack...: an infeasible pose
                continue
            if not bool(res.valid):
                continue
            W = robot_wrench_matrices(robot, p[None], np.asarray(res.C)[None])[0]
            w = external_wrench(robot, p[None])[0] + actuator_wrench(
                robot, p[None], _One(res))[0]
            tA = float(res.tension_A)
            lo = [c.tension_min for c in robot.cables] + [tA - span]
            hi = [c.tension_max for c in robot.cables] + [tA + span]
            feas[i] = distribute(W, w, lo, hi, fixed={nc: tA}).feasible
    return (time.perf_counter() - t0) / n, feas


class _One:
    def __init__(self, res) -> None:
        self.C = np.asarray(res.C)[None]
        self.D = np.asarray(res.D)[None]
        self.tension_D = np.asarray(res.tension_D)[None]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smaller grids (CI)")
    args = ap.parse_args()
    rows: list[dict] = []
    robot = load_example("eight_cable")
    rss0 = _rss_mb()

    t0 = time.perf_counter()
    compute_map(robot, PoseGrid.slice(robot, "z", 0.6, 0.1), lE=LE)
    build = time.perf_counter() - t0
    rows.append({"case": "model build + compile/load + characteristic (first map)",
                 "poses": 0, "seconds": build, "poses_per_s": float("nan"), "peak_rss_MB": _rss_mb()})

    step = 0.02 if args.quick else 0.012
    grid = PoseGrid.box(robot, step)
    m = compute_map(robot, grid, lE=LE, progress=False)
    serial = m.stats["poses_per_s"]
    rows.append({"case": f"batched, serial, 3-D box step {step} m", "poses": grid.size,
                 "seconds": m.stats["time_s"], "poses_per_s": serial, "peak_rss_MB": _rss_mb(),
                 "feasible_fraction": m.fraction})
    workers = min(2, os.cpu_count() or 1)
    with ProcessPoolExecutor(workers) as ex:
        compute_map(robot, PoseGrid.slice(robot, "z", 0.6, 0.05), lE=LE, executor=ex, chunk=500)
        mp = compute_map(robot, grid, lE=LE, executor=ex, chunk=4096, progress=False)
    assert np.array_equal(mp.feasible, m.feasible)
    rows.append({"case": f"batched, ProcessPoolExecutor({workers}), chunk 4096, same grid",
                 "poses": grid.size,
                 "seconds": mp.stats["time_s"], "poses_per_s": mp.stats["poses_per_s"],
                 "peak_rss_MB": _rss_mb()})

    n_loop = 20 if args.quick else 60
    per_pose, feas = _loop(robot, grid, n_loop)
    rows.append({"case": f"per-pose loop (inverse + QP), {n_loop} random poses", "poses": n_loop,
                 "seconds": per_pose * n_loop, "poses_per_s": 1.0 / per_pose,
                 "peak_rss_MB": _rss_mb(), "feasible_fraction": float(feas.mean())})

    big_step = 0.02 if args.quick else 0.0088
    big = PoseGrid.box(robot, big_step)
    before = _rss_mb()
    mb = compute_map(robot, big, lE=LE, progress=False)
    rows.append({"case": f"10^6-scale map, serial, step {big_step} m (peak RSS of this process)",
                 "poses": big.size, "seconds": mb.stats["time_s"],
                 "poses_per_s": mb.stats["poses_per_s"], "peak_rss_MB": _rss_mb(),
                 "rss_before_MB": before, "feasible_fraction": mb.fraction})

    cog = load_example("cogiro")
    cg = PoseGrid.slice(cog, "z", 2.0, 0.5 if args.quick else 0.25)
    mc = compute_map(cog, cg)
    rows.append({"case": "CoGiRo (no actuator, r = 2): LP per pose, z = 2 m slice", "poses": cg.size,
                 "seconds": mc.stats["time_s"], "poses_per_s": mc.stats["poses_per_s"],
                 "peak_rss_MB": _rss_mb(), "feasible_fraction": mc.fraction})

    out = ROOT / "benchmarks" / "results"
    keys = ["case", "poses", "seconds", "poses_per_s", "peak_rss_MB", "rss_before_MB",
            "feasible_fraction"]
    write_rows_csv(out / "workspace.csv", rows, fieldnames=keys)
    loop_rate = rows[3]["poses_per_s"]
    lines = [
        "# Workspace maps: batched pipeline vs per-pose loop",
        "",
        f"CPU: {cpu_name()} ({os.cpu_count()} logical cores); Python {platform.python_version()};"
        f" numpy {np.__version__}; CasADi {casadi.__version__}; model eight_cable (7 cables +"
        f" compliant actuator, lE = {LE} m) unless stated. Baseline RSS after imports:"
        f" {rss0:.0f} MB.",
        "",
        "| case | poses | time [s] | poses/s | ratio vs loop | peak RSS [MB] | feasible |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        ratio = r["poses_per_s"] / loop_rate if np.isfinite(r["poses_per_s"]) else float("nan")
        ff = r.get("feasible_fraction")
        lines.append(f"| {r['case']} | {r['poses']} | {r['seconds']:.3g} | {r['poses_per_s']:.4g}"
                     f" | {ratio:.3g} | {r['peak_rss_MB']:.0f} |"
                     f" {'' if ff is None else f'{100 * ff:.1f} %'} |")
    lines += [
        "",
        f"Serial batched / per-pose loop: {serial / loop_rate:.0f}x;"
        f" 2 processes / serial: {mp.stats['poses_per_s'] / serial:.2f}x.",
        "For scale: CASPR's published wrench-feasible workspace of IPAnema 2 took 89-455 s for"
        " 14,823 poses (33-167 poses/s), on other hardware and without a compliant actuator.",
        "",
    ]
    (out / "workspace.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
