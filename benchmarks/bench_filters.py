"""Estimation over time vs per-sample estimation on the same noisy readings (issue 14, part 2).

Problem: the paper's simulated experiment on ``sensors2018`` (massless node): 400 samples, winch
at 18 mm/s from lB0 = 0.545 m. Truth: ``ActuatorSolver.trajectory`` (quasi-static). Readings:
the filters' default ``cdpr.sensors`` encoders: the winch encoder's 9.996e-6 m/count, and lA with
0.4 mm of Gaussian noise rounded to the LX-EP-40's 0.408 mm/count, seeded (5 seeds). Methods:
per-sample Newton estimation from (lB0, lA) (``trajectory(mode="estimate")``), the paper's
one-iteration scheme (``paper_scheme``), and the quasi-static EKF and UKF
(``cdpr.estimation``). Errors against the truth of lE, tA, tB, tD over the samples where a
method returns a value; the per-update cost of both filters from Python.

Run from the repository root::

    python benchmarks/bench_filters.py

Writes ``benchmarks/results/filters.md`` and ``benchmarks/results/filters.csv``.
"""

from __future__ import annotations

import platform
import time
from pathlib import Path

import casadi
import numpy as np
from _common import write_rows_csv

from cdpr import load_example
from cdpr.actuator import ActuatorSolver
from cdpr.estimation.ekf import QuasiStaticEKF
from cdpr.estimation.ukf import QuasiStaticUKF
from cdpr.paper import paper_scheme

OUT = Path(__file__).resolve().parent / "results"
SEEDS = range(5)
LB0 = 0.545 + 0.018 * 0.025 * np.arange(400)
QUANTITIES = ("lE", "tension_A", "tension_B", "tension_D")


def main() -> None:
    robot = load_example("sensors2018")
    solver = ActuatorSolver(robot)
    truth = solver.trajectory(LB0)
    f = QuasiStaticEKF(robot)
    u = QuasiStaticUKF(robot)
    errs: dict[str, dict[str, list[np.ndarray]]] = {}
    t_all = time.perf_counter()
    for seed in SEEDS:
        rng = np.random.default_rng(seed)
        zB = f.lB0_sensor.read(LB0, rng)
        zA = f.lA_sensor.read(np.asarray(truth.lA), rng)
        est = {"Newton per sample": solver.trajectory(zB, mode="estimate", lA=zA),
               "paper (one iteration)": paper_scheme(robot, zB, zA, method="paper"),
               "EKF": f.run(zB, zA), "UKF": u.run(zB, zA)}
        for name, res in est.items():
            for q in QUANTITIES:
                e = np.asarray(getattr(res, q), float) - np.asarray(getattr(truth, q), float)
                errs.setdefault(name, {}).setdefault(q, []).append(e)
    # per-update cost of the EKF from Python: whole runs / samples (buffers, loop included)
    rng = np.random.default_rng(0)
    zB, zA = f.lB0_sensor.read(LB0, rng), f.lA_sensor.read(np.asarray(truth.lA), rng)
    cost = {}
    for name, flt in (("EKF", f), ("UKF", u)):
        for compiled in (True, False):
            flt.run(zB[:5], zA[:5], compiled=compiled)  # build (and compile) first
            t0 = time.perf_counter()
            for _ in range(3):
                flt.run(zB, zA, compiled=compiled)
            cost[name, compiled] = (time.perf_counter() - t0) / (3 * LB0.size) * 1e6
    total = time.perf_counter() - t_all
    rows = []
    for name, d in errs.items():
        for q in QUANTITIES:
            e = np.concatenate(d[q])
            ok = np.isfinite(e)
            a = np.abs(e[ok])
            rows.append({"method": name, "quantity": q, "valid": int(ok.sum()), "of": e.size,
                         "mean_abs": a.mean(), "rms": np.sqrt(np.mean(a**2)), "max_abs": a.max()})
    write_rows_csv(OUT / "filters.csv", rows, float_format=".6g")
    L = ["# Estimation over time vs per sample (`python benchmarks/bench_filters.py`)\n",
         "The paper's experiment on `sensors2018` (400 samples, 18 mm/s from lB0 = 0.545 m), "
         "truth quasi-static (`ActuatorSolver.trajectory`); readings (`cdpr.sensors` encoders): "
         "lB0 rounded to 9.996e-6 m/count, lA + N(0, 0.4 mm) rounded to 0.408 mm/count, "
         f"{len(SEEDS)} seeds; errors pooled over seeds and samples.\n",
         f"- CasADi {casadi.__version__}, Python {platform.python_version()}, "
         f"{platform.machine()}; whole benchmark {total:.1f} s\n",
         f"- Per-update cost from Python (`run`, loop and copies included): EKF "
         f"**{cost['EKF', True]:.0f} us** compiled to C, {cost['EKF', False]:.0f} us interpreted "
         "(one CasADi Function per update through in-place numpy buffers: two warm `fast_newton` "
         "solves and the Jacobians by the implicit function theorem at their solutions); UKF "
         f"{cost['UKF', True]:.0f} us compiled, {cost['UKF', False]:.0f} us interpreted (five "
         "sigma points, ten solves). Target 50 us; this machine's 2 cores are shared, so the "
         "figures vary by about 2x between runs.\n"]
    units = {"lE": ("mm", 1e3), "tension_A": ("N", 1.0), "tension_B": ("N", 1.0),
             "tension_D": ("N", 1.0)}
    for q in QUANTITIES:
        u, s = units[q]
        L += [f"## {q} error [{u}]\n", "| method | valid samples | mean abs | rms | max abs |",
              "|---|---:|---:|---:|---:|"]
        for r in rows:
            if r["quantity"] == q:
                L.append(f"| {r['method']} | {r['valid']}/{r['of']} | {r['mean_abs'] * s:.4g} | "
                         f"{r['rms'] * s:.4g} | {r['max_abs'] * s:.4g} |")
        L.append("")
    L.append("Per-sample methods solve each sample from (lB0, lA) alone and drop EE2's rod "
             "balance, so the 0.4 mm lA noise is amplified by d lE / d lA (up to ~50 near "
             "lB0 = 0.55 m). The EKF keeps the rod balance (the predict model) and carries "
             "information between samples; its state `e` (EE2's departure from the static "
             "model) lets lA correct it where lA is informative. The paper's scheme also lags "
             "(one iteration per sample).")
    (OUT / "filters.md").write_text("\n".join(L) + "\n")
    print(f"wrote {OUT / 'filters.md'} and .csv in {total:.0f} s")


if __name__ == "__main__":
    main()
