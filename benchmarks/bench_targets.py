"""Issue 21's speed targets, each against an outside baseline, in one process, interleaved.

Every baseline lives in ``benchmarks/baselines/`` and imports no cdpr: minimal numpy or compiled
CasADi written from the equations of docs/model.md, checked against cdpr's answers by
``tests/test_baselines.py``. Each row times cdpr's public path and its baseline in interleaved
rounds (best of ``ROUNDS``) on the same inputs and reports the ratio cdpr / baseline against the
target; absolute targets (``solve_robot`` warm, map rates, the closed loop) are reported with the
baseline that shows the floor. Run from the repository root::

    python benchmarks/bench_targets.py          # writes benchmarks/results/targets.{md,csv}
    CDPR_BENCH_QUICK=1 python benchmarks/bench_targets.py   # a small run, no files written
    python benchmarks/bench_targets.py --only tensions,maps   # some parts only, no files written

Parts: ``actuator``, ``solve_robot``, ``tensions``, ``maps``, ``identify``, ``control``.
"""

from __future__ import annotations

import os
import time
import warnings
from pathlib import Path

import numpy as np
from _common import cpu_label, version
from baselines import actuator as b_act
from baselines import eight_cable_map as b_map
from baselines import qp as b_qp
from baselines import tensions as b_ten
from baselines.common import actuator_params, cable_params, pose_vector

import cdpr
from cdpr.actuator import ActuatorSolver, BufferedSolver
from cdpr.actuator.batch import batch_rows, characteristic_guesses, prepare
from cdpr.actuator.model import MODES
from cdpr.actuator.results import VALIDITY_FLAGS, row_index
from cdpr.kinematics import gravity_wrench, robot_kinematics
from cdpr.statics import external_wrench, solve_robot
from cdpr.statics.loaded import actuator_solvers, actuator_states, loaded_wrenches
from cdpr.tensions import (
    SOLVER_OPTIONS,
    TensionResult,
    capacity_margin,
    distribute,
    distribute_batch,
)
from cdpr.tensions.evaluation import evaluate
from cdpr.tensions.formulas import elimination_function
from cdpr.tensions.line import line_function
from cdpr.tensions.problem import eliminate
from cdpr.tensions.qpcheck import ACTIVE_SET
from cdpr.workspace import PoseGrid, compute_map
from cdpr.workspace.chunks import tension_bounds

QUICK = os.environ.get("CDPR_BENCH_QUICK", "") not in ("", "0")
ROUNDS = 2 if QUICK else 5
#: the actuator's loops take about a millisecond a round: more rounds for a steadier best
ACTUATOR_ROUNDS = 3 if QUICK else 21
OUT = Path(__file__).resolve().parent / "results"
ROWS: list[dict] = []


def best(fns: dict, rounds: int = ROUNDS) -> tuple[dict, dict]:
    """Best-of-``rounds`` seconds of each function, rounds interleaved; the last outputs.

    A baseline returns a dict with its own ``seconds``: the timed loop alone, without building
    (code generation and compilation are a one-off cost outside the timing, on both sides).
    """
    t = dict.fromkeys(fns, np.inf)
    out = {}
    for _ in range(rounds):
        for k, fn in fns.items():
            t0 = time.perf_counter()
            out[k] = fn()
            dt = time.perf_counter() - t0
            if isinstance(out[k], dict) and "seconds" in out[k]:
                dt = out[k]["seconds"]
            t[k] = min(t[k], dt)
    return t, out


def row(target: str, path: str, cdpr_s: float, baseline: str, base_s: float | None,
        goal: str, met: bool | None, unit: str = "us", note: str = "") -> None:
    scale = 1e6 if unit == "us" else 1.0  # seconds to us; rates and seconds as given
    ROWS.append({"target": target, "cdpr path": path, "cdpr": cdpr_s * scale, "baseline": baseline,
                 "baseline time": np.nan if base_s is None else base_s * scale,
                 "ratio": np.nan if not base_s else cdpr_s / base_s, "unit": unit, "goal": goal,
                 "met": "" if met is None else ("yes" if met else "**no**"), "note": note})
    r = ROWS[-1]
    print(f"{target:28s} {path:48s} {r['cdpr']:10.3f} {unit} vs {r['baseline time']:10.3f}"
          f" ratio {r['ratio']:.2f} goal {goal} {r['met']} {note}", flush=True)


# -- the compliant actuator: warm single solves and the buffered loop -----------------------------

def actuator_rows() -> None:
    robot = cdpr.load_example("sensors2018")
    a = robot.actuator()
    params = actuator_params(a, robot.gravity)
    pose = pose_vector(robot.pose.position, robot.pose.rotation)
    n = 100 if QUICK else 400
    lB0 = np.linspace(0.62, 0.70, n)
    solver = ActuatorSolver(robot)
    ref = solver.trajectory(lB0)
    lA = np.asarray(ref.lA)
    b_act.warm_ramp(params, pose, lB0[:2])  # compile outside the timing
    b_act.warm_ramp(params, pose, lB0[:2], lA=lA[:2])
    loop_p, loop_e = BufferedSolver(solver, "predict"), BufferedSolver(solver, "estimate")

    r0 = solver.predict(float(lB0[0]))  # the first guess, solved outside the timing (as the baseline's)
    g_p0 = [*r0.C, r0.lE, r0.tension_B, r0.tension_D, r0.lA]
    e0 = solver.estimate(float(lB0[0]), float(lA[0]))
    g_e0 = [*e0.C, e0.lE, e0.tension_B, e0.tension_D]

    L, LA = lB0.tolist(), lA.tolist()  # Python floats, as the baseline's stores take them

    def predict_warm():  # guess = the previous result (as the baseline's z[:] = out)
        r = r0
        for x in L:
            r = solver.predict(x, guess=r)
        return r

    def estimate_warm():
        r = e0
        for x, y in zip(L, LA, strict=True):
            r = solver.estimate(x, y, guess=r)
        return r

    def predict_fields():  # the guess rebuilt from the previous result's fields by the caller
        g = g_p0
        for x in L:
            r = solver.predict(x, guess=g)
            g = [*r.C, r.lE, r.tension_B, r.tension_D, r.lA]
        return r

    def estimate_fields():
        g = g_e0
        for x, y in zip(L, LA, strict=True):
            r = solver.estimate(x, y, guess=g)
            g = [*r.C, r.lE, r.tension_B, r.tension_D]
        return r

    call_p = solver.judged_call("predict", "fast_newton", True)  # the floor: the judged call
    call_e = solver.judged_call("estimate", "fast_newton", True)

    def judged_floor(call, G):
        """The warm loop on the solver's own compiled judged call, no Python around it."""
        x0, p, x, ev = memoryview(call.x0[0]), memoryview(call.p[0]), memoryview(call.x[0]), \
            call.trigger
        x0[:] = x
        t0 = time.perf_counter()
        for g in G:
            p[12:] = g  # a memoryview of float64: the store a Python loop can do fastest
            ev()
            x0[:] = x
        return {"seconds": time.perf_counter() - t0}

    G_p = [memoryview(np.array([b])) for b in L]
    G_e = [memoryview(np.array([a, b])) for a, b in zip(LA, L, strict=True)]

    def buffered_predict():  # Python floats, as the other cdpr loops and the floor take them
        solve = loop_p.solve
        for x in L:
            solve(x)

    def buffered_estimate():
        solve = loop_e.solve
        for x, y in zip(L, LA, strict=True):
            solve(y, x)

    loop_p.solve(L[0])  # the first solve after construction starts from the curve: untimed
    loop_e.solve(LA[0], L[0])
    starts = (loop_p.n_curve_starts, loop_p.n_cold_starts, loop_e.n_curve_starts,
              loop_e.n_cold_starts)
    t, _ = best({
        "predict": predict_warm, "estimate": estimate_warm,
        "predict_f": predict_fields, "estimate_f": estimate_fields,
        "floor_p": lambda: judged_floor(call_p, G_p), "floor_e": lambda: judged_floor(call_e, G_e),
        "buf_p": buffered_predict, "buf_e": buffered_estimate,
        "base_p": lambda: b_act.warm_ramp(params, pose, lB0),
        "base_e": lambda: b_act.warm_ramp(params, pose, lB0, lA=lA),
    }, rounds=ACTUATOR_ROUNDS)
    restarts = {"predict": (loop_p.n_curve_starts - starts[0], loop_p.n_cold_starts - starts[1]),
                "estimate": (loop_e.n_curve_starts - starts[2], loop_e.n_cold_starts - starts[3])}
    for key, base, what in (("predict", "base_p", "predict"), ("estimate", "base_e", "estimate")):
        r = t[key] / t[base]
        floor = "floor_p" if what == "predict" else "floor_e"
        row("warm single solve <= 2x",
            f"ActuatorSolver.{what}(..., guess=previous result) (default method)",
            t[key] / n, "compiled fast_newton warm loop (baselines.actuator)", t[base] / n, "<= 2x",
            r <= 2.0, note=f"the judged call alone (floor): {t[floor] / t[base]:.2f}x")
    for key, base, what in (("predict_f", "base_p", "predict"),
                            ("estimate_f", "base_e", "estimate")):
        row("warm single solve (info)",
            f"ActuatorSolver.{what}(..., guess=[*r.C, r.lE, ...]) (default method)",
            t[key] / n, "compiled fast_newton warm loop (baselines.actuator)", t[base] / n, "",
            None, note="the caller reads 5 fields and builds a list per sample")
    for key, base, what in (("buf_p", "base_p", "predict"), ("buf_e", "base_e", "estimate")):
        r = t[key] / t[base]
        floor = t["floor_p" if what == "predict" else "floor_e"] / t[base]
        row("BufferedSolver <= 1.2x", f"BufferedSolver(solver, {what!r}).solve", t[key] / n,
            "compiled fast_newton warm loop (baselines.actuator)", t[base] / n, "<= 1.2x", r <= 1.2,
            note=("exact readings; " if what == "estimate" else "")
            + f"the judged call alone (floor): {floor:.2f}x; restarts in the timed rounds:"
            f" {restarts[what][0]} from the curve, {restarts[what][1]} cold")
    # noisy readings (0.1 mm): the exact verdict solves the prediction system at every sample
    # (lA_consistent); the floor of that verdict is the baseline loop plus the same solve
    lA_n = lA + np.random.default_rng(3).normal(0.0, 1e-4, n)
    b_act.warm_ramp_checked(params, pose, lB0[:2], lA_n[:2])

    LA_n = lA_n.tolist()

    def buffered_noisy():
        solve = loop_e.solve
        for x, y in zip(L, LA_n, strict=True):
            solve(y, x)

    t, _ = best({"buf": buffered_noisy,
                 "bare": lambda: b_act.warm_ramp(params, pose, lB0, lA=lA_n),
                 "checked": lambda: b_act.warm_ramp_checked(params, pose, lB0, lA_n)},
                rounds=ACTUATOR_ROUNDS)
    row("BufferedSolver <= 1.2x", "BufferedSolver(solver, 'estimate').solve, 0.1 mm noise",
        t["buf"] / n, "the same warm loop without a verdict (baselines.actuator)", t["bare"] / n,
        "<= 1.2x", t["buf"] / t["bare"] <= 1.2, note="an exact verdict needs a second solve")
    row("BufferedSolver <= 1.2x", "BufferedSolver(solver, 'estimate').solve, 0.1 mm noise",
        t["buf"] / n, "warm loop + the consistency solve: the floor of the same verdict"
        " (baselines.actuator.warm_ramp_checked)", t["checked"] / n, "<= 1.2x",
        t["buf"] / t["checked"] <= 1.2)


# -- solve_robot warm ------------------------------------------------------------------------------

def solve_robot_rows() -> None:
    robot = cdpr.load_example("eight_cable")
    p0 = robot.pose.position
    rng = np.random.default_rng(0)
    poses = [cdpr.Pose.from_euler(p0 + rng.uniform(-0.02, 0.02, 3), rng.uniform(-0.05, 0.05, 3))
             for _ in range(20 if QUICK else 100)]
    t0 = time.perf_counter()
    solve_robot(robot, poses[0], lE=0.21)
    first = time.perf_counter() - t0
    t, _ = best({"warm": lambda: [solve_robot(robot, p, lE=0.21) for p in poses]})
    per = t["warm"] / len(poses)
    row("solve_robot warm <= 1 ms", "solve_robot(robot seen before, lE=0.21)", per, "", None,
        "<= 1000 us", per <= 1e-3, note=f"first call (builds, compiles if not cached) {first:.2f} s")


# -- tension distribution ---------------------------------------------------------------------------

def eight_problems(n: int, seed: int = 0):
    """eight_cable poses with the spring column fixed: one free redundancy (r - k = 1)."""
    robot = cdpr.load_example("eight_cable")
    act = robot.actuator()
    rng = np.random.default_rng(seed)
    C = np.array([0.193, 0.358, 0.642])
    W, w = np.empty((n, 6, 8)), np.empty((n, 6))
    for i in range(n):
        pose = cdpr.Pose.from_euler(robot.pose.position + rng.uniform(-0.03, 0.03, 3),
                                    rng.uniform(-0.1, 0.1, 3))
        A = pose.to_frame(act.A)
        u = (C - A) / np.linalg.norm(C - A)
        W[i, :, :7] = robot_kinematics(robot, pose).W
        W[i, :, 7] = np.concatenate([u, np.cross(A - pose.position, u)])
        w[i] = gravity_wrench(robot.platform.mass, robot.platform.center_of_mass, pose, robot.gravity)
    lo = np.array([c.tension_min for c in robot.cables])
    hi = np.array([c.tension_max for c in robot.cables])
    return W, w, lo, hi, np.full((n, 1), 5.0)


def tension_rows() -> None:
    n = 200 if QUICK else 1000
    W, w, lo, hi, tau = eight_problems(n)
    lo8, hi8 = np.r_[lo, 0.0], np.r_[hi, 9.7]
    b_ten.segment_compiled(W[:2], w[:2], lo, hi, [7], tau[:2])  # compile outside the timing

    def single():
        return [distribute(W[i], w[i], lo8, hi8, {7: 5.0}) for i in range(n)]

    def call_and_result(W, w, tmin, tmax, fixed=None, *, objective="min-norm", reference=None,
                        weights=None, solver="osqp", solver_options=None, tol=1e-7, names=None,
                        strict=False, exact=True, dof=6):
        t = np.zeros(8)
        t.setflags(write=False)
        return TensionResult(t, True, "", 0.0, 0.0, 1.0, "exact", objective, time.perf_counter())

    def python_floor():  # the Python part of the answer alone: the call and the result object
        return [call_and_result(W[i], w[i], lo8, hi8, {7: 5.0}) for i in range(n)]

    t, out = best({
        "single": single,
        "floor": python_floor,
        "base_single": lambda: b_ten.segment_compiled(W, w, lo, hi, [7], tau),
        "batch": lambda: distribute_batch(W, w, lo8, hi8, {7: 5.0}),
        "base_batch": lambda: b_ten.segment_numpy_timed(W, w, lo, hi, [7], tau),
    })
    feas = sum(bool(r.feasible) for r in out["single"])
    base_feas = int(np.sum(out["base_single"]["feasible"]))
    note = f"{feas}/{n} feasible (baseline {base_feas})"
    row("distribute r-k=1 <= 2x", "distribute(W, w, lo, hi, {7: tau}) per call", t["single"] / n,
        "compiled closed form per pose (baselines.tensions)", t["base_single"] / n, "<= 2x",
        t["single"] / t["base_single"] <= 2.0, note=note)
    row("distribute r-k=1 floor", "distribute(W, w, lo, hi, {7: tau}) per call", t["single"] / n,
        "compiled closed form + a Python call with distribute's signature returning a"
        " TensionResult (the floor of a per-call API)", (t["base_single"] + t["floor"]) / n,
        "", None, note=f"the call and the result object alone: {t['floor'] / n * 1e6:.2f} us")
    row("distribute_batch <= 1.3x", "distribute_batch, per pose", t["batch"] / n,
        "numpy-vectorised closed form (baselines.tensions)", t["base_batch"] / n, "<= 1.3x",
        t["batch"] / t["base_batch"] <= 1.3, note=note)
    # the QP path, per backend, on CoGiRo (two free redundancies: no closed form)
    robot = cdpr.load_example("cogiro")
    rng = np.random.default_rng(1)
    m = 60 if QUICK else 200
    poses = [cdpr.Pose(robot.pose.position + rng.uniform(-0.5, 0.5, 3), robot.pose.rotation)
             for _ in range(m)]
    Wc = np.array([robot_kinematics(robot, p).W for p in poses])
    wc = external_wrench(robot, poses)
    lc = np.array([c.tension_min for c in robot.cables])
    hc = np.array([c.tension_max for c in robot.cables])
    none = np.zeros(0, int)

    def margin_alone():
        return [capacity_margin(Wc[i][None], wc[i][None], lc[None], hc[None], none)
                for i in range(m)]

    for solver in ("daqp", "quadprog", "proxqp", "osqp", "clarabel"):
        opts = SOLVER_OPTIONS.get(solver, {})
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                t, out = best({
                    "cdpr": lambda s=solver: [distribute(Wc[i], wc[i], lc, hc, solver=s)
                                              for i in range(m)],
                    "raw": lambda s=solver, o=opts: b_qp.qp_raw(Wc, wc, lc, hc, solver=s, **o),
                    "margin": margin_alone,
                    "read": lambda s=solver: [distribute(Wc[i], wc[i], lc, hc, solver=s).margin
                                              for i in range(m)],
                })
            except Exception as e:  # a backend not installed
                print(f"{solver}: {e}")
                continue
        ok = sum(r.feasible for r in out["cdpr"])
        raw_ok = int(np.isfinite(out["raw"]["t"]).all(axis=1).sum())
        row("QP path <= 1.3x raw", f"distribute(..., solver={solver!r}) on CoGiRo", t["cdpr"] / m,
            f"raw qpsolvers.solve_qp({solver}) (baselines.qp)", t["raw"] / m, "<= 1.3x",
            t["cdpr"] / t["raw"] <= 1.3,
            note=f"{ok}/{m} feasible, checked (the raw call: {raw_ok}/{m} answers, unchecked);"
            f" {'answer checked' if solver in ACTIVE_SET else 'answer polished and checked'}")
        row("QP path, margin read", f"distribute(..., solver={solver!r}).margin on CoGiRo",
            t["read"] / m, "raw qpsolvers call + the exact capacity margin of the pose alone"
            " (capacity_margin, one pose; distribute computes it only when read)",
            (t["raw"] + t["margin"]) / m, "", None,
            note=f"the margin alone: {t['margin'] / m * 1e6:.0f} us")


# -- maps ------------------------------------------------------------------------------------------

def map_rows() -> None:
    robot = cdpr.load_example("eight_cable")
    grid = PoseGrid.box(robot, 0.04 if QUICK else 0.02)
    P = grid.poses()
    n = len(P)
    args = (P, 0.2, actuator_params(robot.actuators[0], robot.gravity), cable_params(robot.cables),
            {"mass": robot.platform.mass, "center_of_mass": robot.platform.center_of_mass})
    b_map.map_compiled(P[:2], *args[1:])  # compile outside the timing
    compute_map(robot, PoseGrid.box(robot, 0.1), lE=0.2, progress=False)
    def actuator_alone():  # the map's actuator equilibria by themselves (the tensions' floor)
        return actuator_states(robot, P, [0.2])

    # the actuator stage's own floor: its compiled judged calls alone (no Python around them),
    # from the map's guesses (the characteristic) and, for comparison, from the previous grid
    # pose's solution moved with EE1 (a warm start the map does not use: it changes verdicts)
    solver = actuator_solvers(robot)[0]
    mode, G, PG = prepare(solver, "inverse", "fast_newton", np.full(n, 0.2), None, P)
    X0 = characteristic_guesses(solver, mode, G, PG)
    rows = batch_rows(solver, mode, G, PG, X0, retry=False)
    X1 = np.roll(rows[:, list(MODES[mode].unknowns)], 1, axis=0)
    X1[:, :3] += PG[:, :3] - np.roll(PG[:, :3], 1, axis=0)
    X1[0] = X0[0]
    seed = np.isfinite(X1).all(axis=1)
    X1[~seed] = X0[~seed]

    def judged(X):
        return lambda: batch_rows(solver, mode, G, PG, X, retry=False)

    # the tensions' own floor: their compiled Functions alone (the elimination of the spring
    # columns and the line margin, cdpr.tensions) on the poses where the actuator is valid,
    # inputs prepared outside the timing as capacity_margin prepares them
    st = actuator_states(robot, P, [0.2])
    ok = np.flatnonzero(st.valid[0])
    W, w, tA = loaded_wrenches(robot, P[ok], st.subset(ok))
    lo, hi = tension_bounds(robot, ok.size, tA)
    idx = np.arange(len(robot.cables), robot.m)
    E = eliminate(W, w, lo, hi, idx, tA)
    d, f = E.WF.shape[1:]
    s = np.zeros((ok.size, 2 + 2 * f))
    s[:, 1], s[:, 2 + f:] = np.inf, 1.0
    sc = E.scale[:, None]
    elim_in = (np.ascontiguousarray(W.reshape(ok.size, -1)), w, lo, hi, tA)
    line_in = (np.ascontiguousarray(E.WF.reshape(ok.size, -1)), E.b / sc, E.loF / sc,
               E.hiF / sc, s)

    def tension_calls():
        evaluate(elimination_function(d, robot.m, tuple(idx.tolist())), *elim_in)
        return evaluate(line_function(d), *line_in)

    t, out = best({
        "cdpr": lambda: compute_map(robot, grid, lE=0.2, progress=False),
        "numpy": lambda: b_map.map_numpy(*args),
        "compiled": lambda: b_map.map_compiled(*args),
        "actuator": actuator_alone,
        "judged": judged(X0),
        "judged_warm": judged(X1),
        "tension_calls": tension_calls,
    }, rounds=max(2, ROUNDS - 2))
    valid = row_index("converged"), row_index("converged") + len(VALIDITY_FLAGS)
    differ = int(np.sum((out["judged"][:, valid[0]:valid[1]] != 0).all(axis=1)
                        != (out["judged_warm"][:, valid[0]:valid[1]] != 0).all(axis=1)))
    same = int(np.sum(out["cdpr"].feasible.reshape(-1) == out["compiled"]["feasible"]))
    rate = n / t["cdpr"]
    row("eight_cable map >= 2.5e5/s", f"compute_map, {n} poses, poses/s", rate, "", None,
        ">= 2.5e5", rate >= 2.5e5, unit="poses/s",
        note=f"numpy pipeline {n / t['numpy']:.3g}/s, compiled per-pose {n / t['compiled']:.3g}/s;"
             f" {same}/{n} verdicts equal to the compiled baseline")
    row("eight_cable map >= 0.65x compiled", "compute_map, seconds per pose", t["cdpr"] / n,
        "fully compiled per-pose pipeline (baselines.eight_cable_map)", t["compiled"] / n,
        "cdpr rate >= 0.65x", t["compiled"] / t["cdpr"] >= 0.65)
    row("eight_cable map floor", "compute_map, seconds per pose", t["cdpr"] / n,
        "the map's actuator equilibria alone (cdpr.statics.loaded.actuator_states, one batch)",
        t["actuator"] / n, "", None,
        note=f"the tensions and the rest: {(t['cdpr'] - t['actuator']) / n * 1e6:.2f} us/pose;"
             f" the actuator alone caps the rate at {n / t['actuator']:.3g}/s, its compiled"
             f" judged calls alone (4 unrolled Newton steps, the reduced fast_newton, the full"
             f" one where the reduced root is not already a root of the full system, the judge)"
             f" at {n / t['judged']:.3g}/s"
             f" ({t['judged'] / n * 1e6:.2f} us/pose from the characteristic's guesses;"
             f" {t['judged_warm'] / n * 1e6:.2f} us/pose from the previous pose's solution,"
             f" which changes {differ}/{n} verdicts, so the map does not warm-start)")
    compiled_s = t["judged"] + t["tension_calls"]
    row("eight_cable map floor (compiled)", "compute_map, seconds per pose", t["cdpr"] / n,
        "the map's compiled calls alone (the actuator's judged calls and the tensions'"
        " elimination and line Functions, inputs ready)", compiled_s / n, "", None,
        note=f"the floor: {n / compiled_s:.3g} poses/s with no numpy or Python around the"
             f" compiled calls (the tensions' {t['tension_calls'] / n * 1e6:.2f} us/pose on the"
             f" {ok.size} poses whose actuator is valid); numpy and Python between them"
             f" {(t['cdpr'] - compiled_s) / n * 1e6:.2f} us/pose")
    cog = cdpr.load_example("cogiro")
    g2 = PoseGrid.box(cog, 0.5 if QUICK else 0.25, bounds=[(-7, 7), (-5, 5), (0.5, 5.5)])
    compute_map(cog, PoseGrid.slice(cog, "z", 2.0, 1.0), progress=False)
    t, out = best({"cdpr": lambda: compute_map(cog, g2, progress=False)}, rounds=max(2, ROUNDS - 2))
    n2 = int(np.prod(g2.shape))
    rate = n2 / t["cdpr"]
    row("CoGiRo map >= 1.5e5/s", f"compute_map, {n2} poses, poses/s", rate, "", None, ">= 1.5e5",
        rate >= 1.5e5, unit="poses/s", note="verdicts vs one HiGHS LP per pose: tests/workspace")


# -- identification refits and the closed loop ------------------------------------------------------

def identify_rows() -> None:
    from importlib.resources import files

    from cdpr import cache
    from cdpr.identify import Identifier
    from cdpr.sensors import Sensors, load_experiment, lx_ep_40, winch_encoder

    data = files("cdpr.identify") / "data"
    exps = [load_experiment(data / f"synthetic_prototype_{d}.csv") for d in ("up", "down")]
    robot = cdpr.load_example("sensors2018_prototype")
    has_lE = any(e.lE is not None for e in exps)
    sensors = Sensors(winch_encoder(), lx_ep_40("lA", noise_sd=2e-4),
                      lx_ep_40("lE", noise_sd=2e-4) if has_lE else None)
    cache.clear("identify.nlp")
    cache.clear("identify.functions")
    t0 = time.perf_counter()
    first = Identifier(robot, "EA_B,kA,lA_offset", sensors).fit(exps)
    t_first = time.perf_counter() - t0
    t, out = best({"refit": lambda: Identifier(robot, "EA_B,kA,lA_offset", sensors).fit(exps)},
                  rounds=3)
    same = max(abs(out["refit"][k].value - first[k].value) for k in ("EA_B", "kA", "lA_offset"))
    row("identification refits without rebuilding", "Identifier(...).fit, a refit on the same"
        " problem (NLP from cdpr.cache)", t["refit"], "the first fit (builds the NLP)", t_first,
        "refit < first", t["refit"] < t_first, unit="s", note=f"same estimates to {same:.1g}")


def control_rows() -> None:
    from cdpr.control import ControlOptions, simulate_control

    eight = cdpr.load_example("eight_cable")

    def path(t: float) -> cdpr.Pose:
        return cdpr.Pose(eight.pose.position + np.array([-0.06 * min(t / 0.3, 1.0), 0, 0]),
                         eight.pose.rotation)

    from cdpr import cache

    cache.clear()
    t0 = time.perf_counter()
    r = simulate_control(eight, 0.21, 0.213, 0.018, ee1_path=path, seed=0,
                         options=ControlOptions(dt=0.02, hold=0.3))
    t_cold = time.perf_counter() - t0
    # the rate per sample over a longer run (EE1 moves for 0.3 s, then 2 s held), so the run's own
    # fixed cost (its reference plan) weighs less than in bench_control's 24-sample case
    t, out = best({"warm": lambda: simulate_control(eight, 0.21, 0.213, 0.018, ee1_path=path, seed=0,
                                                     options=ControlOptions(dt=0.02, hold=2.0))},
                  rounds=2)
    n = out["warm"].t.size
    rate = n / t["warm"]
    # the held-pose plant of before on the same run: its C-D reads slack while EE1 moves
    held = simulate_control(eight, 0.21, 0.213, 0.018, ee1_path=path, seed=0,
                            options=ControlOptions(dt=0.02, hold=0.3), plant_model="actuator")
    row("closed loop >= 200 samples/s", f"simulate_control, eight_cable, EE1 moving ({n} samples),"
        " samples/s", rate, "", None, ">= 200/s after <= 5 s set-up",
        rate >= 200 and t_cold - t["warm"] <= 5, unit="samples/s",
        note=f"plant: the whole robot (RobotDynamics, compiled RK4; EE1 moved by its cables); "
             f"first run {t_cold:.2f} s (set-up {max(t_cold - t['warm'], 0):.2f} s), violations"
             f" {sum(r.violations().values())} (EE1's cables included, smallest clearance "
             f"{np.nanmin(r.cable_margin):.2f} N); the held-pose plant (plant_model='actuator'):"
             f" violations {sum(held.violations().values())}, C-D slack as EE1's pose jumps")


PARTS = {"actuator": actuator_rows, "solve_robot": solve_robot_rows, "tensions": tension_rows,
         "maps": map_rows, "identify": identify_rows, "control": control_rows}


def main(argv: list[str] | None = None) -> None:
    argv = [] if argv is None else argv
    only = None
    if "--only" in argv:
        only = argv[argv.index("--only") + 1].split(",")
        unknown = sorted(set(only) - set(PARTS))
        if unknown:
            raise SystemExit(f"--only: unknown parts {unknown}; parts: {sorted(PARTS)}")
    t0 = time.perf_counter()
    for name, part in PARTS.items():
        if only is None or name in only:
            part()
    load = os.getloadavg()[0]
    lines = [
        "# Issue 21's targets against outside baselines",
        "",
        f"One run of `benchmarks/bench_targets.py` ({time.perf_counter() - t0:.0f} s), CPU "
        f"{cpu_label()}, load average {load:.1f} at the end, cdpr {version('cdpr')}, casadi "
        f"{version('casadi')}. Baselines: `benchmarks/baselines/` (no cdpr import; their answers"
        " equal cdpr's in tests/test_baselines.py). Times are best of interleaved rounds;"
        " *ratio* = cdpr / baseline.",
        "",
        "| target | cdpr path | cdpr | baseline | baseline | ratio | goal | met | note |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in ROWS:
        fmt = (lambda v: f"{v:.3g}") if r["unit"].endswith("/s") else (lambda v: f"{v:.2f}")
        base = "" if np.isnan(r["baseline time"]) else f"{fmt(r['baseline time'])} {r['unit']}"
        ratio = "" if np.isnan(r["ratio"]) else f"{r['ratio']:.2f}"
        lines.append(f"| {r['target']} | {r['cdpr path']} | {fmt(r['cdpr'])} {r['unit']} |"
                     f" {r['baseline']} | {base} | {ratio} | {r['goal']} | {r['met']} | {r['note']} |")
    text = "\n".join(lines) + "\n"
    print(text)
    if not QUICK and only is None:
        OUT.mkdir(exist_ok=True)
        (OUT / "targets.md").write_text(text)
        import csv
        with (OUT / "targets.csv").open("w", newline="") as fh:
            wr = csv.DictWriter(fh, fieldnames=list(ROWS[0]))
            wr.writeheader()
            wr.writerows(ROWS)


if __name__ == "__main__":
    import sys

    main(sys.argv[1:])
