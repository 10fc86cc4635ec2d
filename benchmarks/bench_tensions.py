"""Benchmark of the tension distribution (cdpr.tensions), every method side by side in one run.

Problem: the eight_cable example at 2,000 random poses near its nominal one (position +-3 cm,
Euler angles +-0.1 rad, seeded), 7 ordinary cables + the compliant actuator's spring branch
towards C = (0.193, 0.358, 0.642) m (paper Table 3), spring tension fixed at 5 N: one redundancy
left (eq. 5). The wrench matrices are built once, before any timing (build apart from solve).

Methods: ``distribute`` (minimum 2-norm QP) with every installed qpsolvers backend, and the exact
segment ``feasible_segment`` per pose and batched (also on 200,000 tiled poses, the workspace-map
use). Reported: time per pose (best of repeats for the fast methods), ratio to the batched segment,
how many poses each method finds feasible and how often it disagrees with the exact segment.

Run from the repository root::

    python benchmarks/bench_tensions.py

Writes ``benchmarks/results/tensions.md`` and ``benchmarks/results/tensions.csv``.
"""

from __future__ import annotations

import csv
import sys
import time
from pathlib import Path

import numpy as np
import qpsolvers
from _common import best_of, cpu_label, environment_lines, version

from cdpr import Pose, load_example
from cdpr.kinematics import gravity_wrench, robot_kinematics
from cdpr.tensions import distribute, feasible_segment

N_POSES = 2000
N_TILED = 200_000
C_NODE = np.array([0.193, 0.358, 0.642])
SPRING, TAU_STAR = 7, 5.0
OUT = Path(__file__).resolve().parent / "results"
PACKAGES = {
    "osqp": "osqp", "clarabel": "clarabel", "daqp": "daqp", "quadprog": "quadprog",
    "proxqp": "proxsuite", "piqp": "piqp", "scs": "scs", "highs": "highspy", "ecos": "ecos",
    "cvxopt": "cvxopt", "qpalm": "qpalm", "gurobi": "gurobipy", "mosek": "mosek",
}


def build(n: int, seed: int = 0):
    robot = load_example("eight_cable")
    act = robot.actuator()
    rng = np.random.default_rng(seed)
    p0 = robot.pose.position
    W = np.empty((n, 6, 8))
    w = np.empty((n, 6))
    for i in range(n):
        pose = Pose.from_euler(p0 + rng.uniform(-0.03, 0.03, 3), rng.uniform(-0.1, 0.1, 3))
        A = pose.to_frame(act.A)
        u = (C_NODE - A) / np.linalg.norm(C_NODE - A)
        W[i, :, :7] = robot_kinematics(robot, pose).W
        W[i, :, 7] = np.concatenate([u, np.cross(A - pose.position, u)])
        w[i] = gravity_wrench(robot.platform.mass, robot.platform.center_of_mass, pose,
                              robot.gravity)
    tmin = np.array([c.tension_min for c in robot.cables] + [0.0])
    tmax = np.array([c.tension_max for c in robot.cables] + [9.7])
    return W, w, tmin, tmax


def tiled_segment(W, w, tmin, tmax, reps: int) -> float:
    Wt, wt = np.tile(W, (reps, 1, 1)), np.tile(w, (reps, 1))
    ft = ([SPRING], np.full((Wt.shape[0], 1), TAU_STAR))
    return best_of(lambda: feasible_segment(Wt, wt, tmin, tmax, ft), 2)[0]


def main() -> None:
    t_build = time.perf_counter()
    W, w, tmin, tmax = build(N_POSES)
    t_build = time.perf_counter() - t_build
    fixed_batch = ([SPRING], np.full((N_POSES, 1), TAU_STAR))
    fixed_one = {SPRING: TAU_STAR}

    ref = feasible_segment(W, w, tmin, tmax, fixed_batch)
    rows = []

    t = best_of(lambda: feasible_segment(W, w, tmin, tmax, fixed_batch), 5)[0]
    rows.append(("segment, batched", t / N_POSES, int(ref.feasible.sum()), 0, 0.0))

    reps = N_TILED // N_POSES
    t = tiled_segment(W, w, tmin, tmax, reps)
    rows.append((f"segment, batched ({N_POSES * reps:,} tiled poses)", t / (N_POSES * reps),
                 int(ref.feasible.sum()) * reps, 0, 0.0))

    t0 = time.perf_counter()
    flags = [bool(feasible_segment(W[i], w[i], tmin, tmax, fixed_one).feasible)
             for i in range(N_POSES)]
    t = time.perf_counter() - t0
    rows.append(("segment, per pose", t / N_POSES, sum(flags),
                 int(np.sum(np.array(flags) != ref.feasible)), 0.0))

    for solver in qpsolvers.available_solvers:
        t0 = time.perf_counter()
        res = [distribute(W[i], w[i], tmin, tmax, fixed_one, solver=solver)
               for i in range(N_POSES)]
        t = time.perf_counter() - t0
        feas = np.array([r.feasible for r in res])
        # the min-norm answer lies on the segment: its lambda must be inside [lambda_min, max]
        lam = np.array([(r.tensions - ref.particular[i]) @ ref.direction[i]
                        for i, r in enumerate(res)])
        out = np.where(feas, np.maximum(ref.lambda_min - lam, lam - ref.lambda_max), 0.0)
        rows.append((f"QP {solver}", t / N_POSES, int(feas.sum()),
                     int(np.sum(feas != ref.feasible)), float(np.max(out, initial=0.0))))

    base = rows[0][1]
    versions = {
        "Python": sys.version.split()[0], "numpy": np.__version__,
        "qpsolvers": qpsolvers.__version__,
        **{f"{s} ({PACKAGES.get(s, s)})": version(PACKAGES.get(s, s), missing="?")
           for s in qpsolvers.available_solvers},
    }
    OUT.mkdir(parents=True, exist_ok=True)
    with open(OUT / "tensions.csv", "w", newline="") as f:
        wr = csv.writer(f)
        wr.writerow(["method", "time_per_pose_us", "ratio_to_batched_segment", "feasible",
                     "disagree_with_segment", "max_lambda_outside_segment_N"])
        for name, tp, nf, nd, lo in rows:
            wr.writerow([name, f"{tp * 1e6:.3f}", f"{tp / base:.1f}", nf, nd, f"{lo:.3g}"])
    lines = [
        "# Tension distribution benchmark (`python benchmarks/bench_tensions.py`)",
        "",
        f"{N_POSES} random poses of `eight_cable` near the nominal one (+-3 cm, +-0.1 rad,"
        " seed 0), 7 cables + spring branch to C (Table 3) fixed at 5 N, bounds [1, 95] N and"
        " [0, 9.7] N for the spring: one free redundancy. Minimum 2-norm QP per pose for each"
        " solver (tolerances of `cdpr.tensions.SOLVER_OPTIONS`, every answer re-checked),"
        " exact segment per pose and batched. Wrench matrices built once beforehand"
        f" ({t_build:.2f} s, not counted).",
        "",
        *environment_lines({"CPU": cpu_label(), **versions}),
        "",
        "| method | time per pose [us] | ratio to batched segment | feasible poses |"
        " disagree with segment | max lambda outside segment [N] |",
        "|---|---:|---:|---:|---:|---:|",
        *[f"| {n} | {tp * 1e6:.2f} | {tp / base:.1f} | {nf} | {nd} | {lo:.3g} |"
          for n, tp, nf, nd, lo in rows],
        "",
        "Fast methods: best of repeated runs; per-pose loops: one run. Ratios, not absolute"
        " times, are what carries over to another machine.",
        "",
    ]
    (OUT / "tensions.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
