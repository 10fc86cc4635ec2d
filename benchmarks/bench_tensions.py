"""Benchmark of the tension distribution (cdpr.tensions): each public path against its baseline.

Each path is compared with the raw call it wraps, on the same problems, timed the same way, in
one process.

Problems (wrench matrices built once, before any timing):

- **eight_cable**, 1,000 random poses near the nominal one (position +-3 cm, Euler angles
  +-0.1 rad, seed 0): 7 ordinary cables + the compliant actuator's spring branch towards
  C = (0.193, 0.358, 0.642) m (paper Table 3) fixed at 5 N: one free redundancy (eq. 5).
- **cogiro**, 300 random poses around (0, 0, 2) m (+-1 m, +-0.1 rad, seed 0): 8 cables, no
  actuator, two free redundancies.

Pairs compared (same QP, same solver options, same poses):

- raw ``qpsolvers.solve_problem`` on the already-eliminated QP (free tensions, equality rows
  scaled to unit norm, the options of ``cdpr.tensions.SOLVER_OPTIONS``) vs ``distribute(...,
  exact=False)`` (input checks, elimination, the call, the independent admissibility check);
- ``distribute`` default (eight_cable, r - k = 1: the single-call fast path, one buffered
  CasADi Function, no QP) vs the raw call of the fastest installed backend (daqp) on the same
  QP; ``distribute_batch`` (all poses at once) and the segment per pose/batched;
- the floor of a single Python call (per call): an empty buffered CasADi Function evaluation,
  one ``np.isfinite(W).all()``, one ``TensionResult`` construction;
- cogiro's margin: ``capacity_margin`` batched (with two free redundancies ``margin_two``: the
  exact dual vertices) vs one scipy HiGHS LP per pose (the same LP).

Timing: every row is the best of ``ROUNDS`` rounds over the whole set of poses, rounds
interleaved between the two members of a pair. Run from the repository root::

    python benchmarks/bench_tensions.py
    CDPR_BENCH_QUICK=1 python benchmarks/bench_tensions.py   # reduced, prints, writes nothing

Writes ``benchmarks/results/tensions.md`` and ``benchmarks/results/tensions.csv``.
"""

from __future__ import annotations

import csv
import os
import sys
import time
import warnings
from pathlib import Path

import casadi as ca
import numpy as np
import qpsolvers
from _common import cpu_label, environment_lines, version
from scipy.optimize import linprog

from cdpr import Pose, load_example
from cdpr.kinematics import gravity_wrench, robot_kinematics
from cdpr.statics import external_wrench, robot_wrench_matrices
from cdpr.tensions import (
    SOLVER_OPTIONS,
    TensionResult,
    capacity_margin,
    distribute,
    distribute_batch,
    feasible_segment,
)

N_EIGHT, N_COGIRO, ROUNDS = 1000, 300, 3
#: ``CDPR_BENCH_QUICK=1``: a reduced run (fewer poses and rounds) that prints the table and
#: writes no results file (to check the script works).
QUICK = os.environ.get("CDPR_BENCH_QUICK", "") not in ("", "0")
if QUICK:
    N_EIGHT, N_COGIRO, ROUNDS = 100, 40, 2
C_NODE = np.array([0.193, 0.358, 0.642])
SPRING, TAU_STAR = 7, 5.0
OUT = Path(__file__).resolve().parent / "results"
PACKAGES = {
    "osqp": "osqp", "clarabel": "clarabel", "daqp": "daqp", "quadprog": "quadprog",
    "proxqp": "proxsuite", "piqp": "piqp", "scs": "scs", "highs": "highspy", "ecos": "ecos",
}


def eight(n: int, seed: int = 0):
    robot = load_example("eight_cable")
    act = robot.actuator()
    rng = np.random.default_rng(seed)
    p0 = robot.pose.position
    W, w = np.empty((n, 6, 8)), np.empty((n, 6))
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


def cogiro(n: int, seed: int = 0):
    robot = load_example("cogiro")
    rng = np.random.default_rng(seed)
    P = np.array([Pose.from_euler(np.array([0, 0, 2.0]) + rng.uniform(-1, 1, 3),
                                  rng.uniform(-0.1, 0.1, 3)).as_vector() for _ in range(n)])
    W = robot_wrench_matrices(robot, P, None)
    w = external_wrench(robot, P)
    tmin = np.array([c.tension_min for c in robot.cables])
    tmax = np.array([c.tension_max for c in robot.cables])
    return W, w, tmin, tmax


def raw_problems(W, w, tmin, tmax, fixed_idx):
    """The eliminated, row-scaled QPs distribute sends (built here, outside the timing)."""
    m = W.shape[2]
    free = np.setdiff1d(np.arange(m), fixed_idx)
    out = []
    for i in range(len(W)):
        WF = W[i][:, free]
        b = -w[i] - (W[i][:, fixed_idx] @ np.full(len(fixed_idx), TAU_STAR) if len(fixed_idx)
                     else 0.0)
        rows = np.sqrt((WF * WF).sum(axis=1))
        out.append(qpsolvers.Problem(np.eye(free.size), np.zeros(free.size), A=WF / rows[:, None],
                                     b=b / rows, lb=tmin[free], ub=tmax[free]))
    return out


def interleaved(fns: dict, rounds: int = ROUNDS) -> dict:
    """Best-of-``rounds`` seconds of each function, the rounds interleaved."""
    best = dict.fromkeys(fns, np.inf)
    outs = {}
    for _ in range(rounds):
        for k, fn in fns.items():
            t0 = time.perf_counter()
            outs[k] = fn()
            best[k] = min(best[k], time.perf_counter() - t0)
    return best, outs


def floor_rows(W: np.ndarray, calls: int = 20_000) -> list[tuple[str, float]]:
    """Per-call seconds of the pieces no single Python call avoids (best of ``ROUNDS``)."""
    x = ca.SX.sym("x", 1)
    f = ca.Function("empty", [x], [x])
    a, b = np.zeros(1), np.zeros(1)
    buf, ev = f.buffer()
    buf.set_arg(0, memoryview(a))
    buf.set_res(0, memoryview(b))
    t = np.zeros(8)
    pieces = {
        "floor: an empty buffered CasADi Function evaluation": ev,
        "floor: np.isfinite(W).all() on one 6 x 8 W": lambda: np.isfinite(W).all(),
        "floor: one TensionResult construction": lambda: TensionResult(
            t, True, "", 0.0, 0.0, 1.0, "exact", "min-norm", 0.0),
    }
    out = []
    for name, fn in pieces.items():
        def loop(fn=fn):
            for _ in range(calls):
                fn()
        best, _ = interleaved({"x": loop})
        out.append((name, best["x"] / calls))
    return out


def lp_margin(W, w, lo, hi):
    nf = W.shape[1]
    c = np.zeros(nf + 1)
    c[-1] = -1.0
    A_ub = np.block([[-np.eye(nf), np.ones((nf, 1))], [np.eye(nf), np.ones((nf, 1))]])
    res = linprog(c, A_ub=A_ub, b_ub=np.concatenate([-lo, hi]),
                  A_eq=np.hstack([W, np.zeros((6, 1))]), b_eq=-w,
                  bounds=[(None, None)] * (nf + 1), method="highs")
    return res.x[-1] if res.status == 0 else np.nan


def main() -> None:
    rows = []
    load0 = os.getloadavg()

    # ---- eight_cable: one free redundancy
    W, w, tmin, tmax = eight(N_EIGHT)
    n = len(W)
    fixed_one = {SPRING: TAU_STAR}
    fixed_batch = ([SPRING], np.full((n, 1), TAU_STAR))
    ref = feasible_segment(W, w, tmin, tmax, fixed_batch)
    probs = raw_problems(W, w, tmin, tmax, [SPRING])

    def loop_raw(solver):
        def run():
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                return [qpsolvers.solve_problem(p, solver=solver, **SOLVER_OPTIONS[solver])
                        for p in probs]
        return run

    fastest = "daqp" if "daqp" in qpsolvers.available_solvers else \
        qpsolvers.available_solvers[0]
    best, outs = interleaved({
        "raw": loop_raw(fastest),
        "exact": lambda: [distribute(W[i], w[i], tmin, tmax, fixed_one) for i in range(n)],
        "batch": lambda: distribute_batch(W, w, tmin, tmax, fixed_batch),
        "segment_pose": lambda: [feasible_segment(W[i], w[i], tmin, tmax, fixed_one)
                                 for i in range(n)],
        "segment_batch": lambda: feasible_segment(W, w, tmin, tmax, fixed_batch),
    })
    feas = np.array([r.feasible for r in outs["exact"]])
    dev = np.abs(np.array([r.tensions for r in outs["exact"]]) - outs["batch"].tensions).max()
    rows.append(("eight_cable", f"raw qpsolvers call, {fastest} (the fastest backend)",
                 best["raw"] / n, "", int(sum(bool(s.found) for s in outs["raw"])), ""))
    rows.append(("eight_cable", "distribute r-k=1 single call (default: buffered Function, no"
                 " QP)", best["exact"] / n, best["exact"] / best["raw"], int(feas.sum()),
                 int(np.sum(feas != ref.feasible))))
    rows.append(("eight_cable", "distribute_batch r-k=1, all poses at once, per pose",
                 best["batch"] / n, best["batch"] / best["raw"],
                 int(outs["batch"].feasible.sum()),
                 f"{int(np.sum(outs['batch'].feasible != ref.feasible))} (max |t - single call|"
                 f" {dev:.1e} N)"))
    floor = floor_rows(W[0])
    rows.extend(("floor", name, tp, "", "", "") for name, tp in floor)
    rows.append(("eight_cable", "feasible_segment, per pose", best["segment_pose"] / n, "",
                 int(ref.feasible.sum()), 0))
    rows.append(("eight_cable", "feasible_segment, batched", best["segment_batch"] / n, "",
                 int(ref.feasible.sum()), 0))
    for solver in qpsolvers.available_solvers:
        best, outs = interleaved({
            "raw": loop_raw(solver),
            "dist": lambda s=solver: [distribute(W[i], w[i], tmin, tmax, fixed_one, solver=s,
                                                 exact=False) for i in range(n)],
        })
        feas = np.array([r.feasible for r in outs["dist"]])
        exact = [distribute(W[i], w[i], tmin, tmax, fixed_one) for i in range(n)]
        dev = max((np.abs(a.tensions - b.tensions).max() for a, b in zip(exact, outs["dist"],
                                                                          strict=True)
                   if a.feasible and b.feasible), default=0.0)
        rows.append(("eight_cable", f"raw qpsolvers call, {solver}", best["raw"] / n, "",
                     int(sum(bool(s.found) for s in outs["raw"])), ""))
        rows.append(("eight_cable", f"distribute vs raw qpsolvers, {solver} (exact=False)",
                     best["dist"] / n,
                     best["dist"] / best["raw"], int(feas.sum()),
                     f"{int(np.sum(feas != ref.feasible))} (max |t - exact| {dev:.1e} N)"))

    # ---- cogiro: two free redundancies
    W, w, tmin, tmax = cogiro(N_COGIRO)
    n = len(W)
    probs = raw_problems(W, w, tmin, tmax, [])
    lo, hi = np.tile(tmin, (n, 1)), np.tile(tmax, (n, 1))
    best, outs = interleaved({
        "batched": lambda: capacity_margin(W, w, lo, hi),
        "lp": lambda: np.array([lp_margin(W[i], w[i], tmin, tmax) for i in range(n)]),
    })
    mg, lp = outs["batched"]["margin"], outs["lp"]
    rows.append(("cogiro", "margin: per-pose scipy HiGHS LP", best["lp"] / n, "",
                 int(np.sum(lp >= -1e-7)), ""))
    rows.append(("cogiro", "margin: capacity_margin, batched (margin_two: exact dual vertices)",
                 best["batched"] / n,
                 best["batched"] / best["lp"], int(np.sum(mg >= -1e-7)),
                 f"{int(np.sum((mg >= -1e-7) != (lp >= -1e-7)))} (max |margin - LP|"
                 f" {np.nanmax(np.abs(mg - lp)):.1e} N)"))
    for solver in qpsolvers.available_solvers:
        best, outs = interleaved({
            "raw": loop_raw(solver),
            "dist": lambda s=solver: [distribute(W[i], w[i], tmin, tmax, solver=s)
                                      for i in range(n)],
        })
        feas = np.array([r.feasible for r in outs["dist"]])
        rows.append(("cogiro", f"raw qpsolvers call, {solver}", best["raw"] / n, "",
                     int(sum(bool(s.found) for s in outs["raw"])), ""))
        rows.append(("cogiro", f"distribute vs raw qpsolvers, {solver}", best["dist"] / n,
                     best["dist"] / best["raw"], int(feas.sum()),
                     int(np.sum(feas != (lp >= -1e-7)))))
    load1 = os.getloadavg()

    versions = {
        "Python": sys.version.split()[0], "numpy": np.__version__,
        "qpsolvers": qpsolvers.__version__,
        **{f"{s} ({PACKAGES.get(s, s)})": version(PACKAGES.get(s, s), missing="?")
           for s in qpsolvers.available_solvers},
    }
    if QUICK:  # a check of the script: print, write nothing
        for p, name, tp, ratio, nf, nd in rows:
            print(f"| {p} | {name} | {tp * 1e6:.2f} | {'' if ratio == '' else f'{ratio:.2f}'}"
                  f" | {nf} | {nd} |")
        print(f"load average (1 min) before / after: {load0[0]:.2f} / {load1[0]:.2f}")
        return
    OUT.mkdir(parents=True, exist_ok=True)
    with open(OUT / "tensions.csv", "w", newline="") as f:
        wr = csv.writer(f)
        wr.writerow(["problem", "method", "time_per_pose_us", "ratio_to_its_baseline",
                     "feasible", "disagree_with_exact"])
        for p, name, tp, ratio, nf, nd in rows:
            wr.writerow([p, name, f"{tp * 1e6:.3f}", "" if ratio == "" else f"{ratio:.2f}", nf,
                         nd])
    lines = [
        "# Tension distribution benchmark (`python benchmarks/bench_tensions.py`)",
        "",
        f"eight_cable: {N_EIGHT} random poses near the nominal one (+-3 cm, +-0.1 rad, seed 0),"
        " 7 cables + the spring branch to C (Table 3) fixed at 5 N, bounds [1, 95] N and"
        " [0, 9.7] N for the spring: one free redundancy. cogiro: "
        f"{N_COGIRO} random poses around (0, 0, 2) m (+-1 m, +-0.1 rad), 8 cables, bounds"
        " [100, 5000] N: two free redundancies. Wrench matrices built beforehand, not timed.",
        "",
        "Columns: *time per pose*: best of"
        f" {ROUNDS} interleaved rounds over all poses, divided by the number of poses (every row"
        " the same statistic); *ratio*: the row's time over its baseline, the row just above it"
        " (the raw qpsolvers call on the same eliminated, row-scaled QP with the same options,"
        " or the per-pose LP for the margin; for distribute's single call and distribute_batch"
        " the raw daqp call at the top); *feasible*: poses called feasible (for a raw call:"
        " solver reported success); *disagree*: poses whose verdict differs from the exact one"
        " (the segment for eight_cable, the per-pose LP for cogiro). *floor* rows: per call, not"
        " per pose (best of the rounds over 20,000 calls).",
        "",
        *environment_lines({"CPU": cpu_label(), **versions}),
        f"- load average (1 min) before / after: {load0[0]:.2f} / {load1[0]:.2f}"
        f" on {os.cpu_count()} logical cores (other jobs share this machine)",
        "",
        "| problem | method | time per pose [us] | ratio | feasible | disagree |",
        "|---|---|---:|---:|---:|---|",
        *[f"| {p} | {name} | {tp * 1e6:.2f} | {'' if ratio == '' else f'{ratio:.2f}'} | {nf} |"
          f" {nd} |" for p, name, tp, ratio, nf, nd in rows],
        "",
    ]
    (OUT / "tensions.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
