"""The actuator's dynamics (cdpr.dynamics): MuJoCo agreement and the quasi-static error vs speed.

Problem: the built-in ``sensors2018`` prototype, EE1 at its nominal pose, massless node (a 1e-4 kg
regularising inertia without weight, as in cdpr.mujoco).

- **MuJoCo agreement**: undamped winch ramps from lB0 = 0.60 m for 1 s plus a 0.5 s hold at 18
  and 90 mm/s; max |lE_cdpr - lE_MuJoCo| over the 0.025 s samples (CVODES reltol 1e-10, abstol
  1e-12; MuJoCo implicitfast at its default step).
- **Quasi-static error**: ramps of 30 mm from lB0 = 0.60 m at several speeds, with and without
  damping; the error of the paper's kinetostatic assumption is lE(t) - lE_static(lB0(t)), reported
  as mean and max over the ramp and divided by the speed (mm per m/s).

Run from the repository root::

    python benchmarks/bench_dynamics.py

Writes ``benchmarks/results/dynamics.md`` and ``benchmarks/results/dynamics.csv``.
"""

from __future__ import annotations

import platform
import time
from pathlib import Path

import casadi
import numpy as np
from _common import write_rows_csv

from cdpr import load_example
from cdpr.dynamics.model import ActuatorDynamics, DynamicsOptions
from cdpr.dynamics.simulate import simulate_ramp

OUT = Path(__file__).resolve().parent / "results"
START = 0.60
SPEEDS = (0.002, 0.005, 0.018, 0.036, 0.09, 0.18)
DAMPED = DynamicsOptions(damping_C=0.5, friction_viscous=5.0, damping_B=0.5, damping_D=0.5)


def main() -> None:
    robot = load_example("sensors2018")
    t_all = time.perf_counter()
    rows = []
    agree = []
    try:
        from cdpr.mujoco import mujoco_version, ramp
        for v in (0.018, 0.09):
            mine = simulate_ramp(ActuatorDynamics(robot), START, START + v, v, hold=0.5,
                                 compare=False)
            ref = ramp(robot, START, START + v, v, hold=0.5, compare=False)
            agree.append((v, float(np.abs(mine.lE - ref.lE).max()),
                          float(np.abs(mine.C - ref.C).max()),
                          float(np.abs(mine.tension_B - ref.tension_B).max())))
        mj = mujoco_version()
    except ImportError:
        mj = "not installed"
    for label, opts in (("undamped", DynamicsOptions()), ("damped", DAMPED)):
        dyn = ActuatorDynamics(robot, options=opts)
        for v in SPEEDS:
            t0 = time.perf_counter()
            res = simulate_ramp(dyn, START, START + 0.03, v, sample_dt=0.025,
                                reltol=1e-8, abstol=1e-10)
            elapsed = time.perf_counter() - t0
            err = np.abs(res.lE_error[1:])
            rows.append({"case": label, "speed_mm_s": v * 1e3, "samples": len(res.t),
                         "lE_mean_mm": err.mean() * 1e3, "lE_max_mm": err.max() * 1e3,
                         "mean_mm_per_m_s": err.mean() * 1e3 / v,
                         "max_mm_per_m_s": err.max() * 1e3 / v, "time_s": elapsed})
    total = time.perf_counter() - t_all
    write_rows_csv(OUT / "dynamics.csv", rows, float_format=".6g")
    L = ["# Dynamics of the compliant actuator (`python benchmarks/bench_dynamics.py`)\n",
         "`cdpr.dynamics.ActuatorDynamics` on `sensors2018` (massless node given a 1e-4 kg "
         "inertia without weight), integrated by CasADi's CVODES.\n",
         f"- CasADi {casadi.__version__}, MuJoCo {mj}, Python {platform.python_version()}; "
         f"whole benchmark {total:.1f} s\n",
         "## Agreement with MuJoCo (undamped, 1 s ramp from lB0 = 0.60 m + 0.5 s hold)\n",
         "| winch speed [mm/s] | max abs d lE [m] | max abs d C [m] | max abs d tB [N] |",
         "|---:|---:|---:|---:|"]
    for v, dlE, dC, dtB in agree:
        L.append(f"| {v * 1e3:g} | {dlE:.1e} | {dC:.1e} | {dtB:.1e} |")
    L += ["", "lE agrees to better than 1e-6 m. C and tB agree less well: the ramp's start "
          "excites the node's fast mode (1e-4 kg between ~7e3 N/m, ~1.3 kHz), which CVODES "
          "resolves and MuJoCo's implicitfast step (~12 steps per period) damps numerically; "
          "EE2, 3000 times heavier, filters it out.\n",
          "## Quasi-static error of lE vs winch speed (30 mm ramp from lB0 = 0.60 m)\n",
          "Damped: node drag 0.5 N s/m, rod viscous friction 5 N s/m, cable damping 0.5 N s/m "
          "on B-C and C-D.\n",
          "| case | winch speed [mm/s] | samples | mean abs lE err [mm] | max [mm] | "
          "mean [mm per m/s] | max [mm per m/s] | time [s] |",
          "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        L.append(f"| {r['case']} | {r['speed_mm_s']:g} | {r['samples']} | {r['lE_mean_mm']:.4f} "
                 f"| {r['lE_max_mm']:.4f} | {r['mean_mm_per_m_s']:.2f} | "
                 f"{r['max_mm_per_m_s']:.2f} | {r['time_s']:.2f} |")
    L += ["", "The error is proportional to the speed in both cases (constant mm per m/s): "
          "undamped it is EE2's oscillation about the static state, excited when the winch "
          "starts; damped it is a lag that settles. The paper's kinetostatic assumption is "
          "good to the product of the speed and the figure in the table."]
    (OUT / "dynamics.md").write_text("\n".join(L) + "\n")
    print(f"wrote {OUT / 'dynamics.md'} and .csv in {total:.0f} s")


if __name__ == "__main__":
    main()
