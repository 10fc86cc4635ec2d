"""The paper's simulated experiment (Section 7) on the built-in prototype, end to end.

The paper fed MSC ADAMS outputs (lB and the sensor's lA, 400 samples every 0.025 s at about
18 mm/s) to its one-iteration scheme and compared lE, tB and tD with the simulation (Tables 4-6).
Here the *simulation* is cdpr's full equilibrium of the same mechanism with the simulation's node
mass (0.01 kg, as the ADAMS model), which :mod:`cdpr.mujoco.check` independently confirms; the
methods under test are given (lB0, lA) as the paper's were, and use its massless-node model:

- ``paper``: the paper's scheme, one geometric + one wrench iteration per sample;
- ``fixed-point``: the same iterated to convergence per sample;
- ``newton``: the square estimation system (one Newton solve per sample, warm-started);
- ``newton-predict``: prediction from lB0 alone (no sensor).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from cdpr.actuator.plots import plot_sweep
from cdpr.actuator.results import EquilibriumResult
from cdpr.actuator.solver import ActuatorSolver
from cdpr.io.examples import load_example
from cdpr.robot import Robot

__all__ = ["ExperimentResult", "paper_experiment"]

#: The paper's simulated experiment: 400 samples, 0.025 s apart, winch at about 18 mm/s.
SAMPLES, DT, SPEED = 400, 0.025, 0.018


@dataclass(frozen=True)
class ExperimentResult:
    """Outcome of :func:`paper_experiment`.

    Attributes
    ----------
    lB0
        Winch ramp [m], (N,).
    reference
        The simulated truth (node mass as in the paper's simulation).
    methods
        ``{name: EquilibriumResult}`` of the methods under test.
    table
        Rows of the Tables 4-6 analogues: method, mean signed and mean absolute error of lE [m],
        tB and tD [N], relative lE error, time per sample [s], failed samples.
    """

    lB0: np.ndarray
    reference: EquilibriumResult
    methods: dict[str, EquilibriumResult]
    table: list[dict[str, Any]]

    def markdown(self) -> str:
        """The summary table as Markdown (mm, N, us)."""
        head = ("| method | mean lE err [mm] | mean abs lE err [mm] | rel. lE err [%] | mean abs tB "
                "err [N] | mean abs tD err [N] | time/sample [us] | flagged samples |\n"
                "|---|---|---|---|---|---|---|---|\n")
        rows = "".join(
            f"| {r['method']} | {r['lE_mean_mm']:.3f} | {r['lE_abs_mm']:.3f} | "
            f"{r['lE_rel_pct']:.3f} | {r['tB_abs_N']:.4f} | {r['tD_abs_N']:.4f} | "
            f"{r['time_us']:.1f} | {r['flagged']} |\n" for r in self.table)
        return head + rows


def _errors(name: str, res: EquilibriumResult, ref: EquilibriumResult, mask: np.ndarray
            ) -> dict[str, Any]:
    ok = mask & res.converged
    d_lE = (res.lE - ref.lE)[ok]
    return {
        "method": name,
        "lE_mean_mm": float(np.mean(d_lE) * 1e3) if ok.any() else np.nan,
        "lE_abs_mm": float(np.mean(np.abs(d_lE)) * 1e3) if ok.any() else np.nan,
        "lE_max_mm": float(np.max(np.abs(d_lE)) * 1e3) if ok.any() else np.nan,
        "lE_rel_pct": float(np.mean(np.abs(d_lE / ref.lE[ok])) * 100) if ok.any() else np.nan,
        "tB_abs_N": float(np.mean(np.abs(res.tension_B - ref.tension_B)[ok])) if ok.any() else np.nan,
        "tD_abs_N": float(np.mean(np.abs(res.tension_D - ref.tension_D)[ok])) if ok.any() else np.nan,
        "time_us": res.time_s / max(res.n_samples, 1) * 1e6,
        "flagged": int(np.sum(mask & ~res.converged)),
    }


def paper_experiment(robot: Robot | None = None, *, lB0_start: float = 0.545,
                     samples: int = SAMPLES, dt: float = DT, speed: float = SPEED,
                     mass_C_simulation: float = 0.01, out: str | Path | None = None
                     ) -> ExperimentResult:
    """Run the paper's simulated experiment and compare the methods against the simulation.

    Parameters
    ----------
    robot
        Default: the built-in ``sensors2018`` prototype (node massless in the model).
    lB0_start
        First winch length [m]; the ramp runs ``samples`` steps of ``speed * dt`` (0.45 mm):
        the default 0.545 m ends at 0.7246 m, just before B-C goes slack, and starts where the
        spring is stretched beyond its 120 mm linear range (as the paper's sweep down to lE =
        100 mm must have been). Errors are averaged over the samples where the simulation has
        both cables taut and EE2 on the rod; the spring's range is reported apart.
    samples, dt, speed
        Ramp definition: number of samples, sample period [s], winch speed [m/s].
    mass_C_simulation
        Node mass of the "simulation" [kg] (the paper's ADAMS model used 0.01 kg).
    out
        Folder for ``experiment.csv``, ``figures_12_15.png`` and ``summary.md`` (optional).
    """
    robot = load_example("sensors2018") if robot is None else robot
    lB0 = lB0_start + speed * dt * np.arange(samples)
    sim = ActuatorSolver(robot.replace_actuator(mass_C=mass_C_simulation))
    model = ActuatorSolver(robot.replace_actuator(mass_C=0.0))
    ref = sim.trajectory(lB0)
    mask = ref.converged & ref.taut_B & ref.taut_D & ref.on_rod
    lA = np.where(np.isfinite(ref.lA), ref.lA, np.nanmean(ref.lA))
    from cdpr.paper.scheme import paper_scheme

    methods: dict[str, EquilibriumResult] = {}
    methods["paper"] = paper_scheme(robot, lB0, lA, method="paper")
    methods["fixed-point"] = paper_scheme(robot, lB0, lA, method="fixed-point")
    methods["newton"] = model.trajectory(lB0, mode="estimate", lA=lA)
    methods["newton-predict"] = model.trajectory(lB0)
    table = [_errors(name, res, ref, mask) for name, res in methods.items()]
    result = ExperimentResult(lB0, ref, methods, table)
    if out is not None:
        folder = Path(out)
        folder.mkdir(parents=True, exist_ok=True)
        ref.save_csv(folder / "simulation.csv")
        methods["paper"].save_csv(folder / "paper_scheme.csv")
        plot_sweep({"simulation (m_C = 0.01 kg)": ref, "paper scheme (1 iteration)":
                    methods["paper"], "Newton estimate": methods["newton"]},
                   folder / "figures_12_15.png",
                   title="Paper's simulated experiment: 400 samples at 18 mm/s")
        (folder / "summary.md").write_text(
            f"# Paper's simulated experiment on {robot.name}\n\n"
            f"{samples} samples, {dt} s apart, winch at {speed * 1e3:g} mm/s, lB0 from "
            f"{lB0[0]:.4f} to {lB0[-1]:.4f} m. Simulation: node mass {mass_C_simulation} kg;"
            f" {int(mask.sum())} samples with both cables taut and EE2 on the rod (errors are"
            f" over those), {int(np.sum(mask & ~ref.spring_linear))} of them with the spring"
            f" beyond its linear range.\n\n" + result.markdown())
    return result
