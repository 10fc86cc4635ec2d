"""Closed-loop control of EE2 (issue 14, part 3): tracking error, limits, EKF per-update cost.

Problem: ``sensors2018`` (the paper's prototype, massless node), EE2 from lE = 0.19 m to 0.225 m
at 18 mm/s and 90 mm/s, then 0.5 s held; the plant is ``cdpr.dynamics.ActuatorDynamics`` with the
damping of ``cdpr.control.DEFAULT_DYNAMICS``, the readings the prototype's encoders (winch
9.996e-6 m/count; LX-EP-40 0.408 mm/count with 0.4 mm of noise), 5 seeds, loop at 100 Hz.
Closed loop (``simulate_control``, default ``ControlOptions``) and, on the same plant and noise,
the feedforward alone (outer gains zero). Then the same ramps with a plant/model mismatch
(``simulate_control(..., plant=...)``: the plant's winch cable EA_B 30 % lower, EE2 20 % heavier,
the spring's lA0 2 mm longer, F_enc 0.5 N higher; the controller, feedforward and EKF nominal),
feedforward alone vs closed loop, 5 seeds. Then EE1 moving on ``eight_cable`` (0.06 m along -x in
0.3 s while EE2 moves 3 mm): EE1's tension feasibility at every sample, on the whole-robot plant
(the default with EE1 moving) and on the held-pose plant.

EKF per-update cost from Python, one process, interleaved rounds, best of 7: the compiled step
through the ping-pong buffers (``FilterStepper.update``), the same step called with numpy
arguments (CasADi's generic call), ``QuasiStaticEKF.run`` per sample, and the per-sample loop this
replaced (one buffer set, the state copied back and checked after every update), rebuilt here.

Run from the repository root::

    python benchmarks/bench_control.py

Writes ``benchmarks/results/control.md``, ``benchmarks/results/control.csv`` and
``benchmarks/results/control_mismatch.csv``.
"""

from __future__ import annotations

import os
import platform
import time
from pathlib import Path

import casadi
import numpy as np
from _common import cpu_label, write_rows_csv

import cdpr
from cdpr import load_example
from cdpr.actuator import ActuatorSolver
from cdpr.control import ControlOptions, ControlResult, simulate_control
from cdpr.estimation import QuasiStaticEKF

OUT = Path(__file__).resolve().parent / "results"
SEEDS = range(5)
SPEEDS = (0.018, 0.09)
LE_FROM, LE_TO = 0.19, 0.225
ROUNDS, CALLS = 7, 2000
#: Plant/model mismatches: label and the plant's actuator changes from the nominal one.
MISMATCHES = (("EA_B -30 %", lambda a: {"EA_B": 0.7 * a.EA_B}),
              ("mass_EE2 +20 %", lambda a: {"mass_EE2": 1.2 * a.mass_EE2}),
              ("lA0 +2 mm", lambda a: {"lA0": a.lA0 + 0.002}),
              ("F_enc +0.5 N", lambda a: {"F_enc": a.F_enc + 0.5}))


def _old_loop(step: casadi.Function, x0: np.ndarray, P0: np.ndarray, g0: np.ndarray,
              pose: np.ndarray, zB: np.ndarray, zA: np.ndarray) -> None:
    """The per-sample loop before this change: one buffer set, copies and a check per update."""
    x, P, z, guess = x0.copy(), P0.copy(), np.zeros(2), g0.copy()
    xn, Pn, y, sg, gn, nis = (np.zeros_like(x0), np.zeros_like(P0), np.zeros(7), np.zeros(7),
                              np.zeros(7), np.zeros(1))
    buf, ev = step.buffer()
    for i, a in enumerate((x, P, z, guess, pose)):
        buf.set_arg(i, memoryview(a))
    for i, a in enumerate((xn, Pn, y, sg, gn, nis)):
        buf.set_res(i, memoryview(a))
    n = zB.size
    Y, S, X, PP, N = np.zeros((n, 7)), np.zeros((n, 7)), np.zeros((n, x0.size)), \
        np.zeros((n, *P0.shape)), np.zeros(n)
    for k in range(n):
        z[0], z[1] = zB[k], zA[k]
        ev()
        if not np.all(np.isfinite(xn)):
            raise RuntimeError(k)
        X[k], PP[k], Y[k], S[k] = xn, Pn, y, sg
        N[k] = nis[0]
        x[:], P[:], guess[:] = xn, Pn, gn


def ekf_cost() -> dict[str, float]:
    robot = load_example("sensors2018")
    f = QuasiStaticEKF(robot)
    solver = ActuatorSolver(robot)
    lB0 = 0.62 + 0.00045 * (np.arange(CALLS) % 100)
    truth = solver.trajectory(lB0[:100])
    rng = np.random.default_rng(0)
    zB = f.lB0_sensor.read(lB0, rng)
    zA = f.lA_sensor.read(np.tile(np.asarray(truth.lA), CALLS // 100), rng)
    step = f.compiled_step
    x0, P0, g0 = f.initial(float(zB[0]))
    pose = robot.pose.as_vector()
    st = f.stepper(float(zB[0]))
    best = {k: np.inf for k in ("stepper", "generic call", "run", "old loop")}

    def stepper() -> None:
        st.reset(x0, P0, g0, pose)
        for k in range(CALLS):
            st.z[0], st.z[1] = zB[k], zA[k]
            st.update()

    def generic() -> None:
        x, P, g = x0, P0, g0
        for k in range(CALLS):
            out = step(x, P, np.array([zB[k], zA[k]]), g, pose)
            x, P, g = out[0], out[1], out[4]

    def run() -> None:
        f.run(zB, zA)

    def old() -> None:  # as run() did: the filter's initial state, then the loop
        x, P, g = f.initial(float(zB[0]))
        _old_loop(step, x, P, g, pose.copy(), zB, zA)

    fns = {"stepper": stepper, "generic call": generic, "run": run, "old loop": old}
    for fn in fns.values():
        fn()  # warm up (compilation is cached)
    for _ in range(ROUNDS):
        for name, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            best[name] = min(best[name], (time.perf_counter() - t0) / CALLS * 1e6)
    return best


def mismatch_rows(robot: cdpr.Robot) -> list[dict]:
    """Final and RMS lE error of the feedforward alone and the closed loop per mismatch."""
    rows = []
    for label, change in MISMATCHES:
        plant = robot.replace_actuator(**change(robot.actuator()))
        for v in SPEEDS:
            for mode, opts in (("feedforward only", ControlOptions(kp_outer=0.0, ki_outer=0.0)),
                               ("closed loop", ControlOptions())):
                for seed in SEEDS:
                    r = simulate_control(robot, LE_FROM, LE_TO, v, seed=seed, options=opts,
                                         plant=plant)
                    rows.append({"case": f"mismatch {label}, {mode}", "mismatch": label,
                                 "mode": mode, "speed_mm_s": v * 1e3, "seed": seed,
                                 "final_error_mm": float(r.error[-1]) * 1e3,
                                 "rms_error_mm": r.rms_error * 1e3,
                                 "estimate_bias_mm": float(r.lE_est[-1] - r.lE_true[-1]) * 1e3,
                                 "lE_sensor_sd_mm": r.lE_sensor_sd * 1e3,
                                 "violations": sum(r.violations().values())})
    return rows


def mismatch_table(rows: list[dict]) -> list[str]:
    """The markdown table of :func:`mismatch_rows`: mean (max |.|) over seeds."""
    L = ["## Plant/model mismatch: what the feedback buys [mm]\n",
         "The plant (`simulate_control(..., plant=...)`) differs from the model the controller, "
         "its feedforward and the EKF use; same ramps, noise and limits. Final error = lE_true - "
         "lE_ref after the 0.5 s hold, mean over seeds (max |.| in brackets); EKF bias = "
         "lE_est - lE_true at the end.\n",
         "| mismatch | speed [mm/s] | feedforward final | feedforward rms | closed-loop final | "
         "closed-loop rms | EKF bias (closed loop) | lE sd of the lA sensor | violations |",
         "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]

    def agg(rs: list[dict], key: str) -> str:
        a = np.array([r[key] for r in rs])
        return f"{np.mean(a):+.3g} ({np.max(np.abs(a)):.3g})"
    for label, _ in MISMATCHES:
        for v in SPEEDS:
            ff, cl = ([r for r in rows if r["mismatch"] == label and r["mode"] == m
                       and r["speed_mm_s"] == v * 1e3]
                      for m in ("feedforward only", "closed loop"))
            L.append(f"| {label} | {v * 1e3:g} | {agg(ff, 'final_error_mm')} | "
                     f"{np.mean([r['rms_error_mm'] for r in ff]):.3g} | "
                     f"{agg(cl, 'final_error_mm')} | "
                     f"{np.mean([r['rms_error_mm'] for r in cl]):.3g} | "
                     f"{agg(cl, 'estimate_bias_mm')} | "
                     f"{np.mean([r['lE_sensor_sd_mm'] for r in cl]):.3g} | "
                     f"{sum(r['violations'] for r in ff + cl)} |")
    L += ["",
          "The feedback drives the EKF's estimate to the reference, so the closed loop ends at "
          "minus the EKF's bias (within the sensor's sd). A mismatch outside the EKF's measurement "
          "model lA(lB0, lE) (node C's balance and the cables' elasticity, lE given: EE2's mass "
          "does not enter it) leaves the estimate unbiased, and the feedback removes the "
          "feedforward's static error down to the sensor-limited level. A mismatch inside it "
          "(the winch cable's stiffness EA_B, the encoder's pull F_enc, the spring's lA0) biases "
          "the estimate, amplified by |d lE / d lA|; the loop then tracks the wrong lE and can "
          "end further off than the feedforward (lA0's 2 mm shift tA by only kA x 2 mm = "
          "0.13 N, inside the sensor's sd either way). Removing that needs the parameter "
          "identified (`cdpr identify`) or a second sensor on EE2.\n"]
    return L


def _row(case: str, speed: float, seed: int, r: ControlResult) -> dict:
    """One closed-loop run's row of control.csv (errors in mm)."""
    lim, vio = r.limit_counts(), r.violations()
    return {"case": case, "speed_mm_s": speed * 1e3, "seed": seed, "samples": r.t.size,
            "rms_error_mm": r.rms_error * 1e3, "max_error_mm": r.max_error * 1e3,
            "final_error_mm": float(r.error[-1]) * 1e3, "lE_sensor_sd_mm": r.lE_sensor_sd * 1e3,
            "max_tB_N": float(r.tension_B.max()),
            "max_speed_mm_s": float(np.abs(r.u).max()) * 1e3,
            **{f"active_{k}": n for k, n in lim.items()}, "violations": sum(vio.values())}


def main() -> None:
    t_all = time.perf_counter()
    robot = load_example("sensors2018")
    rows = []
    for v in SPEEDS:
        for label, opts in (("closed loop", ControlOptions()),
                            ("feedforward only", ControlOptions(kp_outer=0.0, ki_outer=0.0))):
            for seed in SEEDS:
                r = simulate_control(robot, LE_FROM, LE_TO, v, seed=seed, options=opts)
                rows.append(_row(f"sensors2018 {label}", v, seed, r))
    eight = load_example("eight_cable")

    def path(t: float) -> cdpr.Pose:
        return cdpr.Pose(eight.pose.position + np.array([-0.06 * min(t / 0.3, 1.0), 0, 0]),
                         eight.pose.rotation)

    for case, plant_model in (("eight_cable, EE1 moving, closed loop (whole-robot plant)", "auto"),
                              ("eight_cable, EE1 moving, closed loop (held-pose plant)",
                               "actuator")):
        r = simulate_control(eight, 0.21, 0.213, 0.018, ee1_path=path, seed=0,
                             options=ControlOptions(dt=0.02, hold=0.3), plant_model=plant_model)
        rows.append(_row(case, 0.018, 0, r))
        if plant_model == "auto":
            ee1_min_margin = float(np.nanmin(r.ee1_margin))
            cable_min = float(np.nanmin(r.cable_margin))
    mis = mismatch_rows(robot)
    t_sim = time.perf_counter() - t_all
    cost = ekf_cost()
    total = time.perf_counter() - t_all
    write_rows_csv(OUT / "control.csv", rows, float_format=".6g")
    write_rows_csv(OUT / "control_mismatch.csv", mis, float_format=".6g")
    load = os.getloadavg()
    L = ["# Closed-loop control of EE2 (`python benchmarks/bench_control.py`)\n",
         f"EE2 on `sensors2018` from lE = {LE_FROM} m to {LE_TO} m, then held 0.5 s; plant "
         "`ActuatorDynamics` (damping `DEFAULT_DYNAMICS`), encoders in the loop (winch "
         "9.996e-6 m/count; LX-EP-40 0.408 mm/count + N(0, 0.4 mm)), EKF on the quasi-static "
         "model, loop at 100 Hz, default `ControlOptions` (outer PI 0.3 / 3 1/s, winch PID "
         "40 1/s / 200 1/s^2, v_max 0.25 m/s, a_max 5 m/s^2, tB <= 95 N, back-calculation "
         f"anti-windup); {len(SEEDS)} seeds per row, mean (max) over seeds.\n",
         f"- {cpu_label()}, load average {load[0]:.2f} / {load[1]:.2f} / {load[2]:.2f} "
         f"(shared machine); CasADi {casadi.__version__}, Python {platform.python_version()}; "
         f"simulations {t_sim:.0f} s, whole benchmark {total:.0f} s\n",
         "## Tracking error [mm] and limits\n",
         "| case | speed [mm/s] | samples | rms error | max error | final error | lE sd of the "
         "lA sensor | max tB [N] | max winch speed [mm/s] | samples with a limit active "
         "(tension / speed / accel. / EE1) | violations |",
         "|---|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|"]
    keys = sorted({(r["case"], r["speed_mm_s"]) for r in rows}, key=lambda k: (
        k[0].startswith("eight"), k[1], k[0]))
    for case, v in keys:
        rs = [r for r in rows if r["case"] == case and r["speed_mm_s"] == v]

        def mm(key: str, rs: list = rs) -> str:
            a = np.array([r[key] for r in rs])
            return f"{np.mean(np.abs(a)):.3g} ({np.max(np.abs(a)):.3g})" if len(rs) > 1 else \
                f"{abs(a[0]):.3g}"
        act = " / ".join(str(sum(r[f"active_{k}"] for r in rs)) for k in (
            "tension_limited", "speed_limited", "accel_limited", "ee1_limited"))
        L.append(f"| {case} | {v:g} | {rs[0]['samples']} | {mm('rms_error_mm')} | "
                 f"{mm('max_error_mm')} | {mm('final_error_mm')} | {mm('lE_sensor_sd_mm')} | "
                 f"{max(r['max_tB_N'] for r in rs):.3g} | "
                 f"{max(r['max_speed_mm_s'] for r in rs):.3g} | {act} | "
                 f"{sum(r['violations'] for r in rs)} |")
    L += ["",
          "Violations count every sample where the model's predicted tB at the command exceeds "
          "the limit, |u| > v_max, the acceleration exceeds a_max, or EE1's cables are "
          f"infeasible at the command (`solve_robot`), and the plant's own limits (true tB, "
          "spring range, slack branches, rod ends; with EE1 moving its ordinary cables' bounds)"
          f"; EE1's smallest margin on eight_cable: {ee1_min_margin:.3g} N, its cables' "
          f"smallest clearance in the whole-robot plant {cable_min:.3g} N. With EE1 moving, the "
          "plant is by default the whole robot (`RobotDynamics`, EE1 moved by its cables on "
          "the path's static plan); the held-pose plant (`plant_model='actuator'`) jumps EE1's "
          "pose at every sample under node C, and its C-D reads slack while EE1 moves. The "
          "feedback acts on the EKF's quasi-static estimate: with "
          "the model exact, it cannot beat the exact feedforward (same plant) and adds the "
          "estimate's noise; its errors stay within 3 sd of the sensor's lE uncertainty of the "
          "feedforward's. The lag of EE2 at 90 mm/s (dynamics, ~4 mm) is the plant's, seen by "
          "neither the quasi-static feedforward nor the quasi-static filter.\n",
          *mismatch_table(mis),
          "## EKF per-update cost from Python [us]\n",
          f"Best of {ROUNDS} interleaved rounds of {CALLS} updates on the `sensors2018` ramp, "
          "the step compiled to C (`compiled_step`).\n",
          "| path | us per update |", "|---|---:|"]
    for name, label in (("stepper", "`FilterStepper.update` (one compiled call, ping-pong "
                                    "buffers)"),
                        ("run", "`QuasiStaticEKF.run` per sample (the stepper plus the result rows)"),
                        ("old loop", "the loop before this change (copies and a check per update)"),
                        ("generic call", "the same Function called with numpy arguments")):
        L.append(f"| {label} | {cost[name]:.1f} |")
    L.append("")
    L.append(f"Target <= 50 us per update: {'met' if cost['run'] <= 50 else 'not met'} by `run` "
             f"({cost['run']:.1f} us) on this load; `run` / old loop = "
             f"{cost['run'] / cost['old loop']:.2f}.")
    (OUT / "control.md").write_text("\n".join(L) + "\n")
    print(f"wrote {OUT / 'control.md'} and .csv in {total:.0f} s")


if __name__ == "__main__":
    main()
