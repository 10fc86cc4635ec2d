"""Benchmark of path planning (cdpr.planning.path, cdpr.planning.optimal), every planner in one run.

Problem: the sensors2018 prototype at its Table 7 pose, EE2 from lE = 0.18 m to 0.235 m (the
upper, usable part of the rod travel; spring in range), 100 samples. Winch limits
``WinchLimits()`` (0.05 m/s, 0.5 m/s^2, tensions >= 0.05 N, tB <= 95 N).

Timed, build apart from solve:

- the inverse path (``plan_path``, continuation in the inverse mode): first call (builds the
  characteristic and the fold structure, cached on the solver) and warm calls;
- each objective of ``plan_optimal`` (track the ramp at 10 mm/s, min-time, smooth acceleration,
  smooth jerk): the ``casadi.Opti`` problem's construction (``OptimalPlanner``, IPOPT included)
  and the solve (IPOPT + the prediction-solver polish), best of repeats; plus the whole call;
- EE1 moving (eight_cable, 2 cm vertical travel, one pose per sample): the smooth plan and the
  whole-robot feasibility check of its 100 samples.

Every plan is checked: fed back into the prediction solver, lE must come back within 1e-6 m.

Run from the repository root::

    python benchmarks/bench_planning.py

Writes ``benchmarks/results/planning.md`` and ``benchmarks/results/planning.csv``.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import casadi as ca
import numpy as np
from _common import best_of, cpu_label, environment_lines, version, write_rows_csv

from cdpr import Pose, load_example
from cdpr.actuator import ActuatorSolver
from cdpr.planning import OptimalPlanner, plan_optimal, plan_path, ramp, robot_feasibility

N = 100
LE_FROM, LE_TO = 0.18, 0.235
REPEATS = 5
OUT = Path(__file__).resolve().parent / "results"


def reproduce_error(solver: ActuatorSolver, lB0: np.ndarray, lE: np.ndarray, poses=None) -> float:
    res = solver.trajectory(lB0, mode="predict", poses=poses)
    return float(np.max(np.abs(np.asarray(res.lE) - lE)))


def main() -> None:
    rows: list[dict[str, object]] = []
    robot = load_example("sensors2018")

    # inverse path
    solver = ActuatorSolver(robot)
    prof = ramp(LE_FROM, LE_TO, speed=0.01, samples=N)
    t0 = time.perf_counter()
    path = plan_path(solver, prof)
    first = time.perf_counter() - t0
    warm, path = best_of(lambda: plan_path(solver, prof), REPEATS)
    rows.append({"planner": "inverse path (plan_path)", "build_s": first - warm,
                 "solve_s": warm, "total_s": first, "iterations": "", "status": "valid"
                 if np.all(path.valid) else "flagged", "objective_value": "",
                 "reproduce_lE_m": reproduce_error(solver, path.lB0, path.lE)})

    cases = [
        ("track", {"profile": prof}, "track (ramp at 10 mm/s)"),
        ("min-time", {"lE_from": LE_FROM, "lE_to": LE_TO}, "min-time"),
        ("smooth", {"lE_from": LE_FROM, "lE_to": LE_TO, "duration": 4.0},
         "smooth (acceleration, 4 s, rest to rest)"),
        ("smooth", {"lE_from": LE_FROM, "lE_to": LE_TO, "duration": 4.0, "smooth": "jerk"},
         "smooth (jerk, 4 s, rest to rest)"),
    ]
    for objective, kwargs, label in cases:
        s = ActuatorSolver(robot)
        plan_path(s, prof)  # the characteristic, not part of the optimal planner's cost
        rest = objective == "smooth"
        t0 = time.perf_counter()
        OptimalPlanner(s, objective, N, smooth=kwargs.get("smooth", "acceleration"), rest=rest)
        build = time.perf_counter() - t0
        plan_optimal(s, objective, samples=N, **kwargs)  # builds and caches
        totals, solves = [], []
        for _ in range(REPEATS):  # total and solve from the same calls
            t0 = time.perf_counter()
            plan = plan_optimal(s, objective, samples=N, **kwargs)
            totals.append(time.perf_counter() - t0)
            solves.append(plan.solve_time_s)
        rows.append({"planner": f"optimal: {label}", "build_s": build, "solve_s": min(solves),
                     "total_s": min(totals), "iterations": plan.iterations, "status": plan.status,
                     "objective_value": plan.objective_value,
                     "reproduce_lE_m": reproduce_error(s, plan.lB0, plan.lE)})

    # EE1 moving, whole-robot feasibility
    big = load_example("eight_cable")
    s = ActuatorSolver(big)
    x0 = big.pose.position
    poses = np.array([Pose.from_euler(x0 + np.array([0.0, 0.0, dz])).as_vector()
                      for dz in np.linspace(0.0, 0.02, N)])
    kwargs = {"lE_from": 0.19, "lE_to": 0.22, "duration": 4.0, "poses": poses}
    t0 = time.perf_counter()
    plan = plan_optimal(s, "smooth", samples=N, **kwargs)
    first = time.perf_counter() - t0
    total, plan = best_of(lambda: plan_optimal(s, "smooth", samples=N, **kwargs), 3)
    rows.append({"planner": "optimal: smooth, EE1 moving (eight_cable; build = first call's"
                 " 100 characteristics + Opti)", "build_s": first - total,
                 "solve_s": plan.solve_time_s, "total_s": total, "iterations": plan.iterations,
                 "status": plan.status, "objective_value": plan.objective_value,
                 "reproduce_lE_m": reproduce_error(s, plan.lB0, plan.lE, poses)})
    # the planned equilibria at the planned winch lengths (public batch, the plan's states as
    # guesses: the same prediction solve the planner's polish does)
    state = s.batch(plan.lB0, mode="predict", poses=poses,
                    guesses=np.column_stack([plan.C, plan.lE, plan.tension_B, plan.tension_D,
                                             plan.lA]))
    feas_t, (feasible, margin) = best_of(lambda: robot_feasibility(big, poses, state), REPEATS)
    rows.append({"planner": "whole-robot feasibility of the 100 samples", "build_s": 0.0,
                 "solve_s": feas_t, "total_s": feas_t, "iterations": "",
                 "status": f"{int(np.sum(feasible))}/{N} feasible, min margin "
                 f"{float(np.nanmin(margin)):.3g} N", "objective_value": "",
                 "reproduce_lE_m": ""})

    write_rows_csv(OUT / "planning.csv", rows, fieldnames=list(rows[0]))
    ref = rows[0]["solve_s"]
    lines = [
        "# Path planning benchmark (`python benchmarks/bench_planning.py`)",
        "",
        f"sensors2018 at its Table 7 pose, EE2 from lE = {LE_FROM} m to {LE_TO} m, {N} samples,"
        " default `WinchLimits()` (0.05 m/s, 0.5 m/s^2, tensions >= 0.05 N, tB <= 95 N). Build"
        " = construction of the `casadi.Opti` problem and its IPOPT Function (once per objective"
        " and N, cached on the solver); for the inverse path, the first call's extra cost"
        " (characteristic + fold structure, cached per pose). Solve = IPOPT + polish by the"
        " prediction solver (best of 5). Total = the whole warm `plan_optimal` / `plan_path` call"
        " (includes the initial inverse path). Each plan's lB0 fed back into the prediction"
        " solver reproduces lE to the value in the last column.",
        "",
        *environment_lines({
            "CPU": cpu_label(),
            "Python": sys.version.split()[0],
            "CasADi": f"{ca.__version__} (IPOPT plugin: {ca.has_nlpsol('ipopt')})",
            "numpy": f"{np.__version__}, scipy: {version('scipy')}",
        }),
        "",
        "| planner | build [ms] | solve [ms] | ratio to inverse path | total [ms] | IPOPT iter |"
        " status | objective value | lE reproduced [m] |",
        "|---|---:|---:|---:|---:|---:|---|---:|---:|",
    ]
    for r in rows:
        ov = r["objective_value"]
        rep = r["reproduce_lE_m"]
        lines.append(
            f"| {r['planner']} | {1e3 * float(r['build_s']):.1f} | {1e3 * float(r['solve_s']):.1f}"
            f" | {float(r['solve_s']) / float(ref):.1f} | {1e3 * float(r['total_s']):.1f} |"
            f" {r['iterations']} | {r['status']} | {ov if ov == '' else f'{ov:.4g}'} |"
            f" {rep if rep == '' else f'{rep:.1e}'} |")
    lines += ["", "Objective values: track RMS lE error [m], min-time duration [s], smooth RMS"
              " winch acceleration [m/s^2] or jerk [m/s^3]. Ratios, not absolute times, carry over"
              " to another machine."]
    (OUT / "planning.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
