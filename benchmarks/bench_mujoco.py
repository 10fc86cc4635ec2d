"""cdpr's equilibrium against the independent MuJoCo model, along an lB0 sweep and a dynamic ramp.

Problem: the built-in ``sensors2018`` prototype, EE1 at its nominal pose, node mass 0 and 0.01 kg
(the paper's ADAMS model). For each node mass:

- **static sweep**: lB0 over the whole taut range by 2 mm, cdpr's prediction (Newton, trajectory)
  against MuJoCo settled by :func:`cdpr.mujoco.check.sweep` (Newton polish of MuJoCo's
  generalised-force residual to ``tol`` = 1e-9 N; ``lE_tolerance`` is the state uncertainty this
  tolerance implies through the static compliance). Reported: max |difference| of lE, lA, tB, tD
  and where each model finds B-C slack.
- **dynamic ramp**: MuJoCo integrates the mechanism (no damping) while the winch pays out at
  18 mm/s from 0.545 m for 400 samples of 0.025 s (:func:`cdpr.mujoco.check.ramp`), compared with
  the quasi-static states at the same lB0: the error of the quasi-static assumption that the
  paper's scheme and cdpr both make. Also at 9 and 36 mm/s.

Run from the repository root::

    python benchmarks/bench_mujoco.py

Writes ``benchmarks/results/mujoco.md`` and ``benchmarks/results/mujoco.csv``.
"""

from __future__ import annotations

import platform
import time
from pathlib import Path
from typing import Any

import numpy as np
from _common import write_rows_csv

from cdpr import load_example
from cdpr.actuator import ActuatorSolver
from cdpr.mujoco import DEFAULT_TOLERANCE, mujoco_version, ramp, sweep

OUT = Path(__file__).resolve().parent / "results"
MASSES = (0.0, 0.01)
SWEEP = np.round(np.arange(0.480, 0.7401, 0.002), 6)
LB0_START, SAMPLES, DT = 0.545, 400, 0.025
SPEEDS = (0.009, 0.018, 0.036)


def static(robot: Any) -> dict[str, Any]:
    t0 = time.perf_counter()
    mj = sweep(robot, SWEEP[::-1], strict=False)[::-1]  # from the slack end down
    t_mj = time.perf_counter() - t0
    t0 = time.perf_counter()
    res = ActuatorSolver(robot).trajectory(SWEEP)
    t_cdpr = time.perf_counter() - t0
    mj_taut = np.array([s.tension_B > 0 and s.tension_D > 0 and not s.at_rod_end for s in mj])
    both = mj_taut & res.converged & res.taut_B & res.taut_D & res.on_rod
    col = {k: np.array([getattr(s, k) for s in mj]) for k in
           ("lE", "lA", "tension_B", "tension_D", "lE_tolerance", "residual")}
    diff = {k: float(np.max(np.abs(np.asarray(getattr(res, k)) - col[k])[both]))
            for k in ("lE", "lA", "tension_B", "tension_D")}
    return {
        "n": len(SWEEP), "compared": int(both.sum()), **{f"max_d_{k}": v for k, v in diff.items()},
        "mj_taut_max": float(SWEEP[mj_taut].max()) if mj_taut.any() else np.nan,
        "cdpr_taut_max": float(SWEEP[res.taut_B & res.converged].max()),
        "mj_converged": int(sum(s.converged for s in mj)),
        "mj_residual_max": float(col["residual"].max()),
        "mj_lE_tolerance_max": float(col["lE_tolerance"].max()),
        "mj_time_s": t_mj, "cdpr_time_s": t_cdpr, "lE": res.lE, "mj_lE": col["lE"],
        "both": both,
    }


def dynamic(robot: Any, speed: float) -> dict[str, Any]:
    end = LB0_START + 0.018 * DT * (SAMPLES - 1)
    t0 = time.perf_counter()
    r = ramp(robot, LB0_START, end, speed, sample_dt=DT)
    elapsed = time.perf_counter() - t0
    taut = (r.tension_B > 0) & (r.tension_D > 0)
    err = np.abs(r.lE_error)[taut]
    return {"speed_mm_s": speed * 1e3, "samples": len(r.t), "lE_mean_mm": float(err.mean() * 1e3),
            "lE_max_mm": float(err.max() * 1e3),
            "lE_rms_mm": float(np.sqrt(np.mean(err**2)) * 1e3), "time_s": elapsed}


def main() -> None:
    base = load_example("sensors2018")
    rows, stat, dyn = [], {}, {}
    t_all = time.perf_counter()
    for m in MASSES:
        robot = base.replace_actuator(mass_C=m)
        stat[m] = static(robot)
        rows.append({"test": "static sweep", "mass_C": m, **{k: v for k, v in stat[m].items()
                                                             if not isinstance(v, np.ndarray)}})
        for v in SPEEDS:
            dyn[(m, v)] = dynamic(robot, v)
            rows.append({"test": "dynamic ramp", "mass_C": m, **dyn[(m, v)]})
    node = stat[0.01]["lE"] - stat[0.0]["lE"]
    node_mj = stat[0.01]["mj_lE"] - stat[0.0]["mj_lE"]
    total = time.perf_counter() - t_all
    write_rows_csv(OUT / "mujoco.csv", rows, float_format=".6g")
    L = ["# cdpr vs MuJoCo (`python benchmarks/bench_mujoco.py`)\n",
         "Independent multibody model (`cdpr.mujoco.check`, stands in for the paper's ADAMS "
         "model) of the `sensors2018` compliant actuator, EE1 fixed at its nominal pose. "
         f"Settle tolerance: generalised-force residual <= {DEFAULT_TOLERANCE:g} N (Newton "
         "polish of MuJoCo's own forces after a damped dynamic settle for the first state, each "
         "next state continued from the previous one).\n",
         f"- MuJoCo {mujoco_version()}, Python {platform.python_version()}, numpy "
         f"{np.__version__}; whole benchmark {total:.1f} s\n",
         "## Static sweep, lB0 0.480-0.740 m by 2 mm\n",
         "| node mass [kg] | samples compared | max abs d lE [m] | max abs d lA [m] | "
         "max abs d tB [N] | max abs d tD [N] | MuJoCo residual max [N] | implied lE tolerance "
         "[m] | last taut lB0 cdpr / MuJoCo [m] | time cdpr / MuJoCo [s] |",
         "|---:|---:|---:|---:|---:|---:|---:|---:|---|---|"]
    for m in MASSES:
        s = stat[m]
        L.append(f"| {m:g} | {s['compared']} | {s['max_d_lE']:.2e} | {s['max_d_lA']:.2e} | "
                 f"{s['max_d_tension_B']:.2e} | {s['max_d_tension_D']:.2e} | "
                 f"{s['mj_residual_max']:.1e} | {s['mj_lE_tolerance_max']:.1e} | "
                 f"{s['cdpr_taut_max']:.3f} / {s['mj_taut_max']:.3f} | "
                 f"{s['cdpr_time_s']:.2f} / {s['mj_time_s']:.2f} |")
    ok = stat[0.0]["both"] & stat[0.01]["both"]
    L.append("")
    L.append(f"Effect of the 0.01 kg node on lE (same lB0): cdpr max "
             f"{np.max(np.abs(node[ok])) * 1e3:.3f} mm, MuJoCo max "
             f"{np.max(np.abs(node_mj[ok])) * 1e3:.3f} mm (over the {int(ok.sum())} samples "
             "where both node masses are taut): orders of magnitude above any converged solver's "
             "numerical error (see `equilibrium.md`) and about half the paper's reported 2.09 mm "
             "model-vs-simulation error, so the model, not the solver, dominates the error budget "
             "of a massless-node estimate.\n")
    L.append("## Dynamic ramp vs quasi-static (400 samples of 0.025 s from lB0 = 0.545 m, "
             "no damping)\n")
    L.append("| node mass [kg] | winch speed [mm/s] | samples | mean abs lE dyn - static [mm] | "
             "rms [mm] | max [mm] | simulation time [s] |")
    L.append("|---:|---:|---:|---:|---:|---:|---:|")
    for (m, _v), d in dyn.items():
        L.append(f"| {m:g} | {d['speed_mm_s']:g} | {d['samples']} | {d['lE_mean_mm']:.3f} | "
                 f"{d['lE_rms_mm']:.3f} | {d['lE_max_mm']:.3f} | {d['time_s']:.2f} |")
    L.append("")
    L.append("Each ramp covers the distance of the paper's 400 samples at 18 mm/s (0.1796 m); at "
             "other speeds the sample count changes accordingly. The dynamic error is an undamped "
             "oscillation of EE2 and C about the quasi-static state, excited when the winch starts; "
             "its amplitude grows in proportion to the speed. The prototype's friction would "
             "damp it.")
    (OUT / "mujoco.md").write_text("\n".join(L) + "\n")
    print(f"wrote {OUT / 'mujoco.md'} and .csv in {total:.0f} s")


if __name__ == "__main__":
    main()
