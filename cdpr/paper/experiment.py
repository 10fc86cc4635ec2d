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

The paper's last step takes tD from EE2's balance on the rod (eq. 39, ``tau_C = G_L / cos``);
that is the ``tD`` reported here for every method (for the Newton methods computed from their
own C and D, :func:`rod_balance_tension`), with the force balance at C (eq. 30, the force
triangle) kept as ``tD_triangle``. The tables give what the paper tabulates (Tables 4-6): per
quantity the mean signed error (eq. 40: calculated - simulated), its standard deviation, the
largest absolute error, the mean absolute error (eq. 41) and the mean signed relative error
(eq. 42).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from cdpr.actuator.results import EquilibriumResult, write_csv
from cdpr.actuator.solver import ActuatorSolver
from cdpr.io.examples import load_example
from cdpr.paper.plots import plot_experiment
from cdpr.robot import Robot

__all__ = ["FINDINGS", "QUANTITIES", "STAGES", "ExperimentResult", "error_statistics",
           "paper_experiment", "rod_balance_tension"]

#: The paper's simulated experiment: 400 samples, 0.025 s apart, winch at about 18 mm/s.
SAMPLES, DT, SPEED = 400, 0.025, 0.018
#: Steps reported to ``progress`` by :func:`paper_experiment`, in order.
STAGES = ("simulation", "paper scheme", "fixed point", "Newton estimate", "Newton prediction",
          "files")
#: Tabulated quantities: (key, field of the estimate, unit, scale to that unit).
QUANTITIES = (("lE", "lE", "mm", 1e3), ("tB", "tension_B", "N", 1.0), ("tD", "tension_D", "N", 1.0),
              ("tD_triangle", "tension_D_triangle", "N", 1.0))
#: What cdpr's own computations on ``sensors2018`` at its nominal pose show about the paper's
#: experiment (computed for this release; the tests recompute the first two).
FINDINGS = (
    "The paper's iteration (one geometric + one wrench step, (tB, tD) -> (tB', tD')) has a gain"
    " (spectral radius of its Jacobian at the fixed point) that crosses 1 at lB0 = 0.5440 m with"
    " the massless model's own (consistent) sensor readings: below it the fixed point repels and"
    " the iteration diverges (from the default pre-tension the spheres of eq. 14 stop meeting),"
    " above it the iteration converges, slowly (gain 0.92-0.95 up to 0.548 m). Fed the 0.01 kg"
    " node's readings (inconsistent with the massless model) the estimation equations have two"
    " solutions for lB0 < 0.544 m: the one the iteration converges to (gain about 0.85, down to"
    " lB0 = 0.5395 m; at 0.539 m the spheres stop meeting) and the one Newton warm-starts onto"
    " (lE about 7 mm lower, gain about 1.28). The start of the ramp (0.545 m) is therefore just"
    " above the massless model's divergence.",
    "The paper's sweep to lE = 270 mm is unreachable: the rod is 260 mm long and B-C goes slack"
    " first, at lE = 246.6 mm (lB0 = 0.7276 m) with the simulation's 0.01 kg node and at"
    " lE = 245.1 mm (lB0 = 0.7270 m) with the massless model.",
    "The cables' EA is E pi d^2 / 4 = 3.9 GPa x pi (0.6 mm)^2 / 4 = 1102.699 N; the examples"
    " write it rounded to 1102.7 N.",
)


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
        ``{name: EquilibriumResult}`` of the methods under test (for the paper's scheme,
        ``tension_D`` is the force triangle's value, eq. 30).
    table
        One row per method, the Tables 4-6 analogues (:func:`error_statistics`), plus the time
        per sample [us] and the number of flagged samples.
    estimates
        ``{name: {"lE", "tension_B", "tension_D", "tension_D_triangle", "valid"}}`` (N,) arrays:
        what the tables compare, with the paper's eq. 39 tD as ``tension_D``; ``valid`` marks
        the samples a method answered (a rootfinder converged, the paper's scheme found its
        geometry; the scheme's lag is judged in ``methods[name].converged``, as for Newton).
    mask
        Samples where the truth has both cables taut and EE2 on the rod (the errors' samples).
    """

    lB0: np.ndarray
    reference: EquilibriumResult
    methods: dict[str, EquilibriumResult]
    table: list[dict[str, Any]]
    estimates: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)
    mask: np.ndarray | None = None

    def markdown(self) -> str:
        """The Tables 4-6 analogues as Markdown, one table per quantity (mm, N, %, us)."""
        out = []
        names = {"lE": "Table 4 analogue: lE [mm]", "tB": "Table 5 analogue: tB [N]",
                 "tD": "Table 6 analogue: tD [N] (eq. 39, rod balance)",
                 "tD_triangle": "tD of each method's force balance at C (eq. 30, the force triangle)"
                 " [N]"}
        for key, _, unit, _ in QUANTITIES:
            out.append(f"**{names[key]}**\n\n| method | mean error | std | max abs error | mean abs"
                       " error | mean relative error [%] |\n|---|---|---|---|---|---|\n")
            for r in self.table:
                if not np.isfinite(r.get(f"{key}_mean_{unit}", np.nan)):
                    continue
                out.append(f"| {r['method']} | {r[f'{key}_mean_{unit}']:.4f} | "
                           f"{r[f'{key}_std_{unit}']:.4f} | {r[f'{key}_max_{unit}']:.4f} | "
                           f"{r[f'{key}_abs_{unit}']:.4f} | {r[f'{key}_rel_pct']:.3f} |\n")
            out.append("\n")
        out.append("| method | time/sample [us] | flagged samples |\n|---|---|---|\n")
        out += [f"| {r['method']} | {r['time_us']:.1f} | {r['flagged']} |\n" for r in self.table]
        return "".join(out)


def error_statistics(estimate: np.ndarray, truth: np.ndarray, scale: float = 1.0
                     ) -> dict[str, float]:
    """The paper's error measures of an estimate against the truth over the given samples.

    Parameters
    ----------
    estimate, truth
        (K,) values over the compared samples.
    scale
        Unit factor of the absolute errors (1e3 for mm); the relative error is in %.

    Returns
    -------
    dict
        ``mean`` (signed, eq. 40), ``std``, ``max`` (largest absolute), ``abs`` (mean absolute,
        eq. 41), ``rel_pct`` (mean signed relative error, eq. 42, in %); NaN without samples.
    """
    e = np.asarray(estimate, float) - np.asarray(truth, float)
    if e.size == 0 or not np.all(np.isfinite(e)):
        return dict.fromkeys(("mean", "std", "max", "abs", "rel_pct"), float("nan"))
    return {"mean": float(np.mean(e) * scale), "std": float(np.std(e) * scale),
            "max": float(np.max(np.abs(e)) * scale), "abs": float(np.mean(np.abs(e)) * scale),
            "rel_pct": float(np.mean(e / np.asarray(truth, float)) * 100)}


def _row(name: str, est: dict[str, np.ndarray], res: EquilibriumResult, ref: EquilibriumResult,
         mask: np.ndarray) -> dict[str, Any]:
    ok = mask & est["valid"]
    row: dict[str, Any] = {"method": name}
    for key, fld, unit, scale in QUANTITIES:
        truth_field = "tension_D" if fld == "tension_D_triangle" else fld
        stats = error_statistics(np.asarray(est[fld])[ok],
                                 np.asarray(getattr(ref, truth_field))[ok], scale)
        for stat, v in stats.items():
            row[f"{key}_rel_pct" if stat == "rel_pct" else f"{key}_{stat}_{unit}"] = v
    row["time_us"] = res.time_s / max(res.n_samples, 1) * 1e6
    row["flagged"] = int(np.sum(mask & ~est["valid"]))
    return row


def rod_balance_tension(robot: Robot, res: EquilibriumResult) -> np.ndarray:
    """The tension tD from EE2's balance along the rod (eq. 39) [N], (N,).

    ``tD = -m2 (g . a) / (u_DC . a)``: ``a`` is the rod axis in {F} at the robot's nominal pose
    and ``u_DC`` the unit vector from D to C of each sample.
    """
    act = robot.actuator()
    axis = robot.pose.rotation @ act.rod_axis
    C = np.asarray(res.C, float).reshape(-1, 3)
    D = np.asarray(res.D, float).reshape(-1, 3)
    u = (C - D) / np.linalg.norm(C - D, axis=1, keepdims=True)
    return -act.mass_EE2 * float(robot.gravity @ axis) / (u @ axis)


def _estimates(res: EquilibriumResult, tD_rod: np.ndarray, answered: np.ndarray | None = None
               ) -> dict[str, np.ndarray]:
    """What the tables compare; ``valid``: ``answered``, by default the result's ``converged``."""
    valid = np.asarray(res.converged if answered is None else answered, bool).reshape(-1)
    return {"lE": np.asarray(res.lE, float).reshape(-1),
            "tension_B": np.asarray(res.tension_B, float).reshape(-1),
            "tension_D": np.asarray(tD_rod, float).reshape(-1),
            "tension_D_triangle": np.asarray(res.tension_D, float).reshape(-1),
            "valid": valid}


def paper_experiment(robot: Robot | None = None, *, lB0_start: float = 0.545,
                     samples: int = SAMPLES, dt: float = DT, speed: float = SPEED,
                     mass_C_simulation: float = 0.01, out: str | Path | None = None,
                     progress: Callable[[str], None] | None = None) -> ExperimentResult:
    """Run the paper's simulated experiment and compare the methods against the simulation.

    Parameters
    ----------
    robot
        Default: the built-in ``sensors2018`` prototype (node massless in the model).
    lB0_start
        First winch length [m]; the ramp runs ``samples`` steps of ``speed * dt`` (0.45 mm):
        the default 0.545 m ends at 0.7246 m, just before B-C goes slack, and starts where the
        spring is stretched beyond its 120 mm linear range (as the paper's sweep down to lE =
        100 mm must have been), just above where the paper's iteration diverges
        (:data:`FINDINGS`). Errors are over the samples where the simulation has both cables
        taut and EE2 on the rod; the spring's range is reported apart.
    samples, dt, speed
        Ramp definition: number of samples, sample period [s], winch speed [m/s].
    mass_C_simulation
        Node mass of the "simulation" [kg] (the paper's ADAMS model used 0.01 kg).
    out
        Folder for ``simulation.csv``, ``paper_scheme.csv``, ``methods.csv`` (every method's
        lE, tB, tD and validity per sample, what the tables compare), ``figures_12_15.png`` and
        ``summary.md`` (optional).
    progress
        Called with each stage's name (:data:`STAGES`) when it is done (optional).
    """
    from cdpr.paper.reference import paper_scheme_report

    done = progress if progress is not None else (lambda _stage: None)
    robot = load_example("sensors2018") if robot is None else robot
    lB0 = lB0_start + speed * dt * np.arange(samples)
    sim = ActuatorSolver(robot.replace_actuator(mass_C=mass_C_simulation))
    model = ActuatorSolver(robot.replace_actuator(mass_C=0.0))
    ref = sim.trajectory(lB0)
    done(STAGES[0])
    mask = np.asarray(ref.converged & ref.taut_B & ref.taut_D & ref.on_rod, bool).reshape(-1)
    lA = np.where(np.isfinite(ref.lA), ref.lA, np.nanmean(ref.lA))
    methods: dict[str, EquilibriumResult] = {}
    estimates: dict[str, dict[str, np.ndarray]] = {}
    for name, stage in (("paper", STAGES[1]), ("fixed-point", STAGES[2])):
        report = paper_scheme_report(robot, lB0, lA, method=name)
        methods[name] = report.result
        # the samples the scheme answered (the paper's tables): its judged ``converged`` also
        # holds its one-iteration lag against Newton's tolerance
        estimates[name] = _estimates(report.result, report.tension_C_rod,
                                     np.isfinite(report.result.lE))
        done(stage)
    methods["newton"] = model.trajectory(lB0, mode="estimate", lA=lA)
    done(STAGES[3])
    methods["newton-predict"] = model.trajectory(lB0)
    done(STAGES[4])
    for name in ("newton", "newton-predict"):  # the same eq. 39 from their own geometry
        estimates[name] = _estimates(methods[name], rod_balance_tension(robot, methods[name]))
    table = [_row(name, estimates[name], res, ref, mask) for name, res in methods.items()]
    result = ExperimentResult(lB0, ref, methods, table, estimates, mask)
    if out is not None:
        _write(result, robot, Path(out), lA, samples, dt, speed, mass_C_simulation)
    done(STAGES[5])
    return result


def _write(result: ExperimentResult, robot: Robot, folder: Path, lA: np.ndarray, samples: int,
           dt: float, speed: float, mass_C: float) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    ref, lB0, mask = result.reference, result.lB0, result.mask
    ref.save_csv(folder / "simulation.csv")
    result.methods["paper"].save_csv(folder / "paper_scheme.csv")
    cols: dict[str, np.ndarray] = {"lB0_m": lB0, "lA_input_m": np.asarray(lA, float),
                                   "compared": np.asarray(mask, int)}
    for name, est in result.estimates.items():
        for fld, unit in (("lE", "m"), ("tension_B", "N"), ("tension_D", "N"),
                          ("tension_D_triangle", "N")):
            cols[f"{name}_{fld}_{unit}"] = est[fld]
        cols[f"{name}_valid"] = est["valid"].astype(int)
    write_csv(cols, folder / "methods.csv")
    shown = {k: result.estimates[k] for k in ("paper", "fixed-point", "newton", "newton-predict")}
    plot_experiment(lB0, ref, shown, folder / "figures_12_15.png",
                    title=f"{robot.name}: the paper's simulated experiment, errors against the"
                    f" simulation ({samples} samples at {speed * 1e3:g} mm/s)")
    findings = "".join(f"- {f}\n" for f in FINDINGS)
    (folder / "summary.md").write_text(
        f"# Paper's simulated experiment on {robot.name}\n\n"
        f"{samples} samples, {dt} s apart, winch at {speed * 1e3:g} mm/s, lB0 from "
        f"{lB0[0]:.4f} to {lB0[-1]:.4f} m. Simulation: node mass {mass_C} kg;"
        f" {int(mask.sum())} samples with both cables taut and EE2 on the rod (errors are"
        f" over those), {int(np.sum(mask & ~ref.spring_linear))} of them with the spring"
        f" beyond its linear range. Errors are calculated - simulated (eq. 40); the paper's"
        f" tD is EE2's balance on the rod (eq. 39), the force triangle's (eq. 30) is shown"
        f" apart. Every method is given the simulation's lA.\n\n" + result.markdown()
        + "\n## Where the paper's experiment cannot be reproduced as printed\n\n" + findings,
        encoding="utf-8")
