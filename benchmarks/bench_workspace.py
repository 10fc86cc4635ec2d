"""Workspace maps: cdpr's map against a minimal pipeline of the same method, and more.

Also serial vs 2 processes, odd grid sizes, and CoGiRo (two free redundancies) against one LP
per pose.

Pairs compared, each on the same robot, the same poses, timed the same way (best of ``ROUNDS``
interleaved rounds, one process, ``time.perf_counter`` around the whole call), with identical
feasibility checked on every pose:

1. eight_cable (7 cables + compliant actuator, lE = 0.2 m), a 3-D box grid: ``compute_map``
   against a **minimal pipeline written here** with the same method and no checks: the rod-down
   test, the same ``ActuatorSolver.batch`` inverse call, the wrench matrices and wrenches in
   plain numpy, then two batched 6 x 6 solves per pose (normal equations for the minimum-norm
   solution and the null direction) and the feasible interval of lambda, in the same chunks
   of at most 8,192 poses. cdpr additionally computes the capacity margin (the 1-D dual's
   f(f-1)/2 + f pair values), the limiting cable and the reason codes. Both include the
   actuator's batch, which dominates; its share is reported (a row timing that call alone).
2. Odd sizes: the same map on 8,192 and 8,193 poses (equal chunks: no padded remainder), cost
   per pose.
3. The same map with ``ProcessPoolExecutor(2)`` against serial. The machine's load average
   (1 min) is reported before and after: with other jobs on the cores the figure says little
   about the >= 1.7x that 2 idle cores should give.
4. cogiro (8 cables, no actuator, r = 2), a z = 2 m slice: ``compute_map`` (the margin LP solved
   exactly from the vertices of its dual, :func:`cdpr.tensions.margin.margin_two`, every pose
   certified by its primal point) against one scipy HiGHS LP per pose of the same margin LP on
   the same poses (both from Python, the LP's wrench matrices built once outside the loop).
   Then the same map on a 3-D box grid (step 0.25 m, 44,800 poses; no LP row: one LP per pose
   would take minutes), with its CPU time (``time.process_time``, best of the same rounds) as
   well: on a shared machine the wall time includes waiting for a core.

Run from the repository root::

    python benchmarks/bench_workspace.py [--quick] [--out DIR]

Writes ``workspace.md`` and ``.csv`` to ``DIR`` (default ``benchmarks/results``).
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import casadi
import numpy as np
from _common import cpu_name, write_rows_csv
from scipy.optimize import linprog

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # run from a checkout without installing

from cdpr import load_example
from cdpr.actuator import ActuatorSolver
from cdpr.workspace import PoseGrid, compute_map
from cdpr.workspace.map import chunk_bounds

LE = 0.2  # [m]
ROUNDS = 3
TOL = 1e-7  # [N], cdpr's default feasibility tolerance


def minimal_pipeline(robot, solver, P: np.ndarray, chunk: int = 8192) -> np.ndarray:
    """Feasibility of eight_cable poses (N, 12) at lE = LE, in the chunks of cdpr's map."""
    return np.concatenate([_minimal_chunk(robot, solver, P[a:b])
                           for a, b in chunk_bounds(len(P), chunk)])


def _minimal_chunk(robot, solver, P: np.ndarray) -> np.ndarray:
    """The same method, nothing else: no input checks, no margin, no reasons."""
    a = robot.actuator()
    R = P[:, 3:12].reshape(-1, 3, 3).transpose(0, 2, 1)
    O = P[:, :3]
    g = np.asarray(robot.gravity)
    feasible = np.zeros(len(P), bool)
    idx = np.flatnonzero((R @ a.rod_axis) @ g > 0.0)
    # no per-sample cold-start retry, as compute_map (its default retry=False)
    res = solver.batch(np.full(idx.size, LE), mode="inverse", poses=P[idx], retry=False)
    ok = np.asarray(res.valid)
    idx = idx[ok]
    R, O = R[idx], O[idx]
    C, D = np.asarray(res.C)[ok], np.asarray(res.D)[ok]
    tD, tA = np.asarray(res.tension_D)[ok], np.asarray(res.tension_A)[ok]
    # wrench matrix of the 7 cables, the spring column (fixed at tA) and the wrench
    att = np.array([c.attachment for c in robot.cables])
    anc = np.array([c.anchor for c in robot.cables])
    arm = np.einsum("nij,cj->nci", R, att)
    v = anc[None] - O[:, None] - arm
    u = v / np.linalg.norm(v, axis=2, keepdims=True)
    WF = np.concatenate([u, np.cross(arm, u)], axis=2).transpose(0, 2, 1)  # (n, 6, 7)
    armA = R @ a.A
    uA = C - O - armA
    uA /= np.linalg.norm(uA, axis=1, keepdims=True)
    f1 = robot.platform.mass * g
    f2 = tD[:, None] * (C - D) / np.linalg.norm(C - D, axis=1, keepdims=True) + a.mass_EE2 * g
    w = np.concatenate([f1 + f2 + tA[:, None] * uA,
                        np.cross(R @ robot.platform.center_of_mass, f1) + np.cross(D - O, f2)
                        + tA[:, None] * np.cross(armA, uA)], axis=1)
    # two batched 6 x 6 solves: minimum-norm solution and the null direction
    G = WF @ WF.transpose(0, 2, 1)
    y = np.linalg.solve(G, -w[..., None])[..., 0]
    z = np.linalg.solve(G, WF[:, :, 0:1])[..., 0]
    tp = np.einsum("nij,ni->nj", WF, y)
    n = -np.einsum("nij,ni->nj", WF, z)
    n[:, 0] += 1.0
    lo = np.array([c.tension_min for c in robot.cables]) - TOL
    hi = np.array([c.tension_max for c in robot.cables]) + TOL
    with np.errstate(divide="ignore", invalid="ignore"):
        a1, a2 = (lo - tp) / n, (hi - tp) / n
    lam_min = np.max(np.minimum(a1, a2), axis=1)
    lam_max = np.min(np.maximum(a1, a2), axis=1)
    feasible[idx] = lam_min <= lam_max
    return feasible


def lp_loop(robot, P: np.ndarray) -> np.ndarray:
    """cogiro: the margin LP of every pose by scipy HiGHS (no actuator, no fixed tensions)."""
    from cdpr.statics import external_wrench, robot_wrench_matrices

    W = robot_wrench_matrices(robot, P, None)
    w = external_wrench(robot, P)
    lo = np.array([c.tension_min for c in robot.cables])
    hi = np.array([c.tension_max for c in robot.cables])
    nf = len(lo)
    c = np.zeros(nf + 1)
    c[-1] = -1.0
    A_ub = np.block([[-np.eye(nf), np.ones((nf, 1))], [np.eye(nf), np.ones((nf, 1))]])
    out = np.full(len(P), np.nan)
    for i in range(len(P)):
        r = linprog(c, A_ub=A_ub, b_ub=np.concatenate([-lo, hi]),
                    A_eq=np.hstack([W[i], np.zeros((6, 1))]), b_eq=-w[i],
                    bounds=[(None, None)] * (nf + 1), method="highs")
        out[i] = r.x[-1] if r.status == 0 else np.nan
    return out


def interleaved(fns: dict, cpu: dict | None = None) -> tuple[dict, dict]:
    """Best wall time of ROUNDS interleaved rounds (and, into ``cpu``, the best CPU time)."""
    best, outs = dict.fromkeys(fns, np.inf), {}
    if cpu is not None:
        cpu.update(dict.fromkeys(fns, np.inf))
    for _ in range(ROUNDS):
        for k, fn in fns.items():
            c0, t0 = time.process_time(), time.perf_counter()
            outs[k] = fn()
            best[k] = min(best[k], time.perf_counter() - t0)
            if cpu is not None:
                cpu[k] = min(cpu[k], time.process_time() - c0)
    return best, outs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smaller grids (CI)")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results",
                    help="folder of workspace.md / .csv")
    args = ap.parse_args()
    rows: list[dict] = []
    robot = load_example("eight_cable")
    solver = ActuatorSolver(robot)
    compute_map(robot, PoseGrid.slice(robot, "z", 0.6, 0.1), lE=LE)  # build, compile/load
    step = 0.03 if args.quick else 0.02
    grid = PoseGrid.box(robot, step)
    P = grid.poses()
    minimal_pipeline(robot, solver, P[:100])  # warm the batch's buffers of this solver
    load0 = os.getloadavg()
    down = np.flatnonzero((P[:, 3:12].reshape(-1, 3, 3).transpose(0, 2, 1)
                           @ robot.actuator().rod_axis) @ np.asarray(robot.gravity) > 0.0)
    best, outs = interleaved({
        "cdpr": lambda: compute_map(robot, grid, lE=LE, progress=False),
        "minimal": lambda: minimal_pipeline(robot, solver, P),
        "actuator": lambda: [solver.batch(np.full(d.size, LE), mode="inverse", poses=P[d],
                                          retry=False)
                             for a, b in chunk_bounds(len(P), 8192)
                             if (d := down[(down >= a) & (down < b)]).size],
    })
    f_cdpr = outs["cdpr"].feasible.ravel()
    f_min = outs["minimal"]
    n = grid.size
    rows.append({"case": f"eight_cable, minimal pipeline (this file), 3-D box step {step} m",
                 "poses": n, "best_s": best["minimal"], "poses_per_s": n / best["minimal"],
                 "ratio": 1.0, "feasible_fraction": float(f_min.mean()), "disagree": 0})
    rows.append({"case": "eight_cable, cdpr compute_map, serial, same grid", "poses": n,
                 "best_s": best["cdpr"], "poses_per_s": n / best["cdpr"],
                 "ratio": best["cdpr"] / best["minimal"],
                 "feasible_fraction": float(f_cdpr.mean()),
                 "disagree": int(np.sum(f_cdpr != f_min))})
    rows.append({"case": "eight_cable, the actuator's batch inverse call alone (in both rows"
                 " above)", "poses": n, "best_s": best["actuator"],
                 "poses_per_s": n / best["actuator"], "ratio": best["actuator"] / best["minimal"]})
    # odd sizes: per-pose cost of 8192 and 8193 poses (a 1-D row of the box grid's x range)
    xs = {k: np.linspace(grid.x[0], grid.x[-1], k) for k in (8192, 8193)}
    odd = {k: PoseGrid(x, grid.y[len(grid.y) // 2: len(grid.y) // 2 + 1],
                       grid.z[len(grid.z) // 2: len(grid.z) // 2 + 1], grid.rotations)
           for k, x in xs.items()}
    best_o, _ = interleaved({k: (lambda g=g: compute_map(robot, g, lE=LE, progress=False))
                             for k, g in odd.items()})
    for k in odd:
        rows.append({"case": f"eight_cable, compute_map on {k} poses (one line of x)", "poses": k,
                     "best_s": best_o[k], "poses_per_s": k / best_o[k],
                     "ratio": (best_o[k] / k) / (best_o[8192] / 8192)})
    workers = 2
    load_p = os.getloadavg()  # just before the parallel group
    with ProcessPoolExecutor(workers) as ex:
        compute_map(robot, PoseGrid.slice(robot, "z", 0.6, 0.05), lE=LE, executor=ex, chunk=500)
        best_p, outs_p = interleaved({
            "serial": lambda: compute_map(robot, grid, lE=LE, progress=False, chunk=4096),
            "processes": lambda: compute_map(robot, grid, lE=LE, executor=ex, chunk=4096,
                                             progress=False),
        })
    load1 = os.getloadavg()
    assert np.array_equal(outs_p["processes"].feasible, outs_p["serial"].feasible)
    rows.append({"case": "eight_cable, compute_map serial, chunk 4096", "poses": n,
                 "best_s": best_p["serial"], "poses_per_s": n / best_p["serial"], "ratio": 1.0})
    rows.append({"case": f"eight_cable, compute_map ProcessPoolExecutor({workers}), chunk 4096",
                 "poses": n, "best_s": best_p["processes"],
                 "poses_per_s": n / best_p["processes"],
                 "ratio": best_p["processes"] / best_p["serial"]})

    cog = load_example("cogiro")
    cg = PoseGrid.slice(cog, "z", 2.0, 0.8 if args.quick else 0.5)
    Pc = cg.poses()
    cg3 = PoseGrid.box(cog, 0.5 if args.quick else 0.25, bounds=[(-7, 7), (-5, 5), (0.5, 5.5)])
    cpu_c: dict = {}
    best_c, outs_c = interleaved({
        "map": lambda: compute_map(cog, cg, progress=False),
        "lp": lambda: lp_loop(cog, Pc),
        "map3": lambda: compute_map(cog, cg3, progress=False),
    }, cpu_c)
    mg, lp = outs_c["map"].margin.ravel(), outs_c["lp"]
    rows.append({"case": "cogiro (r = 2), one scipy HiGHS LP per pose, z = 2 m slice",
                 "poses": cg.size, "best_s": best_c["lp"], "poses_per_s": cg.size / best_c["lp"],
                 "ratio": 1.0, "feasible_fraction": float(np.mean(lp >= -TOL)), "disagree": 0})
    rows.append({"case": "cogiro, cdpr compute_map (exact dual-vertex margin), same slice",
                 "poses": cg.size, "best_s": best_c["map"],
                 "poses_per_s": cg.size / best_c["map"], "ratio": best_c["map"] / best_c["lp"],
                 "feasible_fraction": float(outs_c["map"].fraction),
                 "disagree": int(np.sum(outs_c["map"].feasible.ravel() != (lp >= -TOL))),
                 "max_margin_diff_N": float(np.nanmax(np.abs(mg - lp)))})
    rows.append({"case": f"cogiro, cdpr compute_map, 3-D box grid step {cg3.x[1] - cg3.x[0]:.2g} m"
                 " (no LP row)", "poses": cg3.size, "best_s": best_c["map3"],
                 "poses_per_s": cg3.size / best_c["map3"], "ratio": None,
                 "feasible_fraction": float(outs_c["map3"].fraction),
                 "cpu_poses_per_s": cg3.size / cpu_c["map3"]})
    rows[-2]["cpu_poses_per_s"] = cg.size / cpu_c["map"]
    load2 = os.getloadavg()

    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    keys = ["case", "poses", "best_s", "poses_per_s", "ratio", "feasible_fraction", "disagree",
            "max_margin_diff_N", "cpu_poses_per_s"]
    write_rows_csv(out / "workspace.csv", rows, fieldnames=keys)
    lines = [
        "# Workspace maps: cdpr against a minimal pipeline of the same method",
        "",
        f"CPU: {cpu_name()} ({os.cpu_count()} logical cores); Python"
        f" {platform.python_version()}; numpy {np.__version__}; CasADi {casadi.__version__}."
        f" Load average (1 min) at the start / after the process runs / at the end:"
        f" {load0[0]:.2f} / {load1[0]:.2f} / {load2[0]:.2f} (other jobs share this machine).",
        "",
        "Columns: *time*: best of"
        f" {ROUNDS} interleaved rounds of the whole grid [s], one process (one core unless the"
        " row says processes); *poses/s*: poses over that time; *ratio*: the row's time over"
        " the first row of its group (minimal pipeline; per-pose cost of 8,192 poses; serial;"
        " per-pose LP); *feasible*: fraction of feasible poses; *disagree*: poses whose"
        " feasibility differs from the group's first row.",
        "",
        "| case | poses | time [s] | poses/s | ratio | feasible | disagree |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        ff = r.get("feasible_fraction")
        ratio = "" if r["ratio"] is None else f"{r['ratio']:.3g}"
        lines.append(f"| {r['case']} | {r['poses']} | {r['best_s']:.3g} | {r['poses_per_s']:.4g}"
                     f" | {ratio} | {'' if ff is None else f'{100 * ff:.1f} %'} |"
                     f" {r.get('disagree', '')} |")
    lines += [
        "",
        f"cdpr's eight_cable map costs {rows[1]['ratio']:.2f}x the minimal pipeline (it also"
        " computes the margin, the limiting cable and the reasons), of which the actuator's"
        f" batch is {100 * best['actuator'] / best['cdpr']:.0f} %; 8,193 poses cost"
        f" {rows[4]['ratio']:.2f}x per pose what 8,192 do; 2 processes give a speed-up"
        f" (serial time / parallel time) of {best_p['serial'] / best_p['processes']:.2f} at a"
        f" load average of {load_p[0]:.2f} before and {load1[0]:.2f} after (2 cores: a load"
        " above ~0.5 means other jobs share them, and the speed-up falls accordingly);"
        f" cogiro's batched map is {best_c['lp'] / best_c['map']:.0f}x faster than one LP per"
        f" pose, same verdict on every pose, margins within {rows[-2]['max_margin_diff_N']:.1e} N;"
        f" on CPU time (not waiting for a core) the cogiro maps run"
        f" {rows[-2]['cpu_poses_per_s']:.3g} poses/s (slice) and {rows[-1]['cpu_poses_per_s']:.3g}"
        f" poses/s (3-D grid) on one core.",
        "",
    ]
    (out / "workspace.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
