"""The paper's simulated experiment (Section 7) on the built-in prototype, end to end.

The paper fed MSC ADAMS outputs (lB and the sensor's lA, 400 samples every 0.025 s at about
18 mm/s) to its one-iteration scheme and compared LD (cdpr's lE), tB and tD with the simulation
(Tables 4-6). cdpr has no ADAMS; it compares against two references, each named in every table:

- ``quasi-static``: cdpr's full equilibrium of the same mechanism with the simulation's node mass
  (0.01 kg, as the ADAMS model), which :mod:`cdpr.mujoco.check` independently confirms;
- ``dynamic``: the closest analogue of ADAMS cdpr has, :mod:`cdpr.dynamics` (node C of 0.01 kg,
  EE2 on its rod) driven at 18 mm/s from rest, with the prototype's 5 mm swivel pulley at B
  (:data:`PULLEY_AXIS`, vertical as the paper's) and a Coulomb friction of EE2 on the rod
  (:data:`ROD_FRICTION`). What differs from ADAMS is in :data:`DYNAMIC_CAPTION`.

The methods under test are given (lB0, lA) of each reference, as the paper's were, and use its
massless-node model:

- ``paper``: the paper's scheme, one geometric + one wrench iteration per sample;
- ``fixed-point``: the same iterated to convergence per sample;
- ``newton``: the square estimation system (one Newton solve per sample, warm-started);
- ``newton-predict``: prediction from lB0 alone (no sensor).

Both schemes run their compiled fast path (:mod:`cdpr.paper.fast`, tested against the reference
implementation in tests/paper/test_paper_scheme_compiled.py). The paper's last step takes tD from EE2's
balance on the rod (eq. 39, ``tau_C = G_L / cos``); that is the ``tD`` reported for every method
(:func:`rod_balance_tension`, from each method's own C and D), with the force balance at C (eq. 30,
the force triangle) kept as ``tD_triangle``. The tables are the paper's (:mod:`cdpr.paper.tables`).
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
from cdpr.paper.fast import fast_paper_scheme
from cdpr.paper.plots import plot_experiment
from cdpr.paper.references import (
    DYNAMIC_CAPTION,
    RANGE_NOTE,
    Reference,
    dynamic_reference,
    quasi_static_reference,
)
from cdpr.paper.tables import paper_layout
from cdpr.robot import Robot

__all__ = ["DYNAMIC_CAPTION", "FINDINGS", "QUANTITIES", "RANGE_NOTE", "STAGES", "Comparison",
           "ExperimentResult", "Reference", "error_statistics", "paper_experiment",
           "rod_balance_tension"]

#: The paper's simulated experiment: 400 samples, 0.025 s apart, winch at about 18 mm/s.
SAMPLES, DT, SPEED = 400, 0.025, 0.018
#: Steps reported to ``progress`` by :func:`paper_experiment`, in order.
STAGES = ("quasi-static reference", "dynamic reference (cdpr.dynamics)",
          "methods against the quasi-static reference", "methods against the dynamic reference",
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
    " above it the iteration converges, slowly: gain 0.978 at 0.545 m, 0.957 at 0.546 m, 0.916"
    " at 0.548 m. There d lE / d lA is 299 (0.545 m) and 51 (0.55 m), against 2.9 at 0.65 m. Fed"
    " the 0.01 kg node's readings (inconsistent with the massless model) the estimation"
    " equations have two taut solutions that pass the paper's selection rules on both sides of"
    " 0.544 m, from lB0 = 0.522 to 0.567 m (lE = 113.9 and 121.2 mm at 0.545 m): the iteration"
    " converges to the upper one (gain 0.83 at 0.545 m) down to lB0 = 0.5395 m and fails at"
    " 0.539 m; the lower one repels it (gain 1.28 at 0.540 m). The start of the ramp (0.545 m)"
    " is therefore just above the massless model's divergence.",
    "The paper's sweep to lE = 270 mm is unreachable: the rod is 260 mm long and B-C goes slack"
    " first, at lE = 246.6 mm (lB0 = 0.7276 m) with the simulation's 0.01 kg node and at"
    " lE = 245.1 mm (lB0 = 0.7270 m) with the massless model.",
    "The cables' EA is E pi d^2 / 4 = 3.9 GPa x pi (0.6 mm)^2 / 4 = 1102.699 N; the examples"
    " write it rounded to 1102.7 N.",
)


@dataclass(frozen=True)
class Comparison:
    """The methods run on one :class:`Reference`'s inputs, and their error statistics.

    Attributes
    ----------
    reference
        The reference.
    methods
        ``{name: EquilibriumResult}`` of the methods under test.
    estimates
        ``{name: {"lE", "tension_B", "tension_D", "tension_D_triangle", "valid"}}`` (N,) arrays:
        what the tables compare, with the paper's eq. 39 tD as ``tension_D``; ``valid`` marks the
        samples a method answered (a rootfinder converged, the paper's scheme found its geometry).
    table
        One row per method (:func:`error_statistics` per quantity), the time per sample [us] and
        ``unanswered``, the compared samples the method gave no answer for.
    """

    reference: Reference
    methods: dict[str, EquilibriumResult]
    estimates: dict[str, dict[str, np.ndarray]]
    table: list[dict[str, Any]]

    def markdown(self) -> str:
        """Tables 4-6 in the paper's layout against this reference, the triangle's tD, timings."""
        ref = self.reference
        out = [paper_layout(self.table, f"{ref.name} reference {ref.caption[:3]}")]
        out.append("tD of each method's force balance at C (eq. 30, the force triangle) [N]:"
                   " signed mean / std, absolute mean\n\n| method | signed mean | std | abs mean |"
                   "\n|---|---|---|---|\n")
        for r in self.table:
            out.append(f"| {r['method']} | {r['tD_triangle_mean_N']:.4f} | "
                       f"{r['tD_triangle_std_N']:.4f} | {r['tD_triangle_abs_N']:.4f} |\n")
        out.append("\n| method | time/sample [us] | compared samples without an answer |\n"
                   "|---|---|---|\n")
        out += [f"| {r['method']} | {r['time_us']:.1f} | {r['unanswered']} |\n"
                for r in self.table]
        return "".join(out)


@dataclass(frozen=True)
class ExperimentResult:
    """Outcome of :func:`paper_experiment`.

    Attributes
    ----------
    lB0
        Winch ramp [m], (N,).
    simulation
        The quasi-static truth as a full result (node mass as in the paper's simulation).
    comparisons
        ``{"quasi-static": Comparison, "dynamic": Comparison}`` (the second absent with
        ``dynamic=False``).
    """

    lB0: np.ndarray
    simulation: EquilibriumResult
    comparisons: dict[str, Comparison] = field(default_factory=dict)

    @property
    def reference(self) -> EquilibriumResult:
        """The quasi-static truth (:attr:`simulation`)."""
        return self.simulation

    def _qs(self) -> Comparison:
        return self.comparisons["quasi-static"]

    @property
    def methods(self) -> dict[str, EquilibriumResult]:
        """The methods' results against the quasi-static reference."""
        return self._qs().methods

    @property
    def estimates(self) -> dict[str, dict[str, np.ndarray]]:
        """The compared values against the quasi-static reference."""
        return self._qs().estimates

    @property
    def table(self) -> list[dict[str, Any]]:
        """The rows against the quasi-static reference."""
        return self._qs().table

    @property
    def mask(self) -> np.ndarray:
        """The compared samples of the quasi-static reference."""
        return self._qs().reference.compared

    def markdown(self) -> str:
        """Tables 4-6 in the paper's layout, one set per reference, as Markdown."""
        return "\n".join(f"### Against {c.reference.caption}\n\n" + c.markdown()
                         for c in self.comparisons.values())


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
        ``mean`` (signed, eq. 40) and its ``std``; ``abs`` (mean absolute, eq. 41) and its
        standard deviation ``abs_std`` (Table 5); ``max`` (largest absolute); ``rel_pct`` (mean
        signed relative error, eq. 42, in %); NaN without samples.
    """
    e = np.asarray(estimate, float) - np.asarray(truth, float)
    if e.size == 0 or not np.all(np.isfinite(e)):
        return dict.fromkeys(("mean", "std", "max", "abs", "abs_std", "rel_pct"), float("nan"))
    return {"mean": float(np.mean(e) * scale), "std": float(np.std(e) * scale),
            "max": float(np.max(np.abs(e)) * scale), "abs": float(np.mean(np.abs(e)) * scale),
            "abs_std": float(np.std(np.abs(e)) * scale),
            "rel_pct": float(np.mean(e / np.asarray(truth, float)) * 100)}


def _row(name: str, est: dict[str, np.ndarray], res: EquilibriumResult, ref: Reference
         ) -> dict[str, Any]:
    ok = ref.compared & est["valid"]
    row: dict[str, Any] = {"method": name}
    for key, fld, unit, scale in QUANTITIES:
        truth_field = "tension_D" if fld == "tension_D_triangle" else fld
        stats = error_statistics(np.asarray(est[fld])[ok],
                                 np.asarray(getattr(ref, truth_field))[ok], scale)
        for stat, v in stats.items():
            row[f"{key}_rel_pct" if stat == "rel_pct" else f"{key}_{stat}_{unit}"] = v
    row["time_us"] = res.time_s / max(res.n_samples, 1) * 1e6
    row["unanswered"] = int(np.sum(ref.compared & ~est["valid"]))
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


def _estimates(robot: Robot, res: EquilibriumResult, answered: np.ndarray
               ) -> dict[str, np.ndarray]:
    """What the tables compare: eq. 39's tD from the result's own C and D; ``valid``: answered."""
    return {"lE": np.asarray(res.lE, float).reshape(-1),
            "tension_B": np.asarray(res.tension_B, float).reshape(-1),
            "tension_D": np.asarray(rod_balance_tension(robot, res), float).reshape(-1),
            "tension_D_triangle": np.asarray(res.tension_D, float).reshape(-1),
            "valid": np.asarray(answered, bool).reshape(-1)}


def _compare(robot: Robot, model: ActuatorSolver, ref: Reference) -> Comparison:
    """Run the four methods on the reference's inputs and tabulate their errors."""
    lA = np.where(np.isfinite(ref.lA), ref.lA, np.nanmean(ref.lA))
    methods: dict[str, EquilibriumResult] = {}
    estimates: dict[str, dict[str, np.ndarray]] = {}
    for name in ("paper", "fixed-point"):
        res = fast_paper_scheme(robot, ref.lB0, lA, method=name)
        methods[name] = res
        # the samples the scheme answered (the paper's tables): its judged ``converged`` also
        # holds its one-iteration lag against Newton's tolerance
        estimates[name] = _estimates(robot, res, np.isfinite(res.lE))
    methods["newton"] = model.trajectory(ref.lB0, mode="estimate", lA=lA)
    methods["newton-predict"] = model.trajectory(ref.lB0)
    for name in ("newton", "newton-predict"):
        estimates[name] = _estimates(robot, methods[name], methods[name].converged)
    table = [_row(name, estimates[name], res, ref) for name, res in methods.items()]
    return Comparison(ref, methods, estimates, table)


def paper_experiment(robot: Robot | None = None, *, lB0_start: float = 0.545,
                     samples: int = SAMPLES, dt: float = DT, speed: float = SPEED,
                     mass_C_simulation: float = 0.01, dynamic: bool = True,
                     out: str | Path | None = None,
                     progress: Callable[[str], None] | None = None) -> ExperimentResult:
    """Run the paper's simulated experiment and compare the methods against both references.

    Parameters
    ----------
    robot
        Default: the built-in ``sensors2018`` prototype (node massless in the model).
    lB0_start
        First winch length [m]; the ramp runs ``samples`` steps of ``speed * dt`` (0.45 mm):
        the default 0.545 m ends at 0.7246 m, just before B-C goes slack. Why it cannot be the
        paper's lE = 100-270 mm: :data:`RANGE_NOTE`. Errors are over the samples where the
        reference has both cables taut and EE2 on the rod; the spring's range is reported apart.
    samples, dt, speed
        Ramp definition: number of samples, sample period [s], winch speed [m/s].
    mass_C_simulation
        Node mass of both references [kg] (the paper's ADAMS model used 0.01 kg).
    dynamic
        Also compare against the dynamic reference (:data:`DYNAMIC_CAPTION`).
    out
        Folder for ``simulation.csv``, ``dynamic.csv``, ``methods.csv`` (every method's lE, tB,
        tD and validity per sample against each reference), ``figures_12_15.png`` (quasi-static),
        ``figures_12_15_dynamic.png`` and ``summary.md`` (optional).
    progress
        Called with each stage's name (:data:`STAGES`) when it is done (optional).
    """
    done = progress if progress is not None else (lambda _stage: None)
    robot = load_example("sensors2018") if robot is None else robot
    lB0 = lB0_start + speed * dt * np.arange(samples)
    sim = ActuatorSolver(robot.replace_actuator(mass_C=mass_C_simulation)).trajectory(lB0)
    refs = [quasi_static_reference(sim, lB0)]
    done(STAGES[0])
    if dynamic:
        refs.append(dynamic_reference(robot, lB0, dt, speed, mass_C_simulation))
        done(STAGES[1])
    model = ActuatorSolver(robot.replace_actuator(mass_C=0.0))
    comparisons = {}
    for ref, stage in zip(refs, STAGES[2:4], strict=False):
        comparisons[ref.name] = _compare(robot, model, ref)
        done(stage)
    result = ExperimentResult(lB0, sim, comparisons)
    if out is not None:
        _write(result, robot, Path(out), samples, dt, speed, mass_C_simulation)
    done(STAGES[4])
    return result


def _write(result: ExperimentResult, robot: Robot, folder: Path, samples: int, dt: float,
           speed: float, mass_C: float) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    lB0 = result.lB0
    result.simulation.save_csv(folder / "simulation.csv")
    cols: dict[str, np.ndarray] = {"sample": np.arange(len(lB0)), "lB0_m": lB0}
    for ref_name, comp in result.comparisons.items():
        ref, tag = comp.reference, ref_name.replace("-", "_")
        cols[f"{tag}_lA_input_m"] = ref.lA
        cols[f"{tag}_compared"] = ref.compared.astype(int)
        for fld, unit in (("lE", "m"), ("tension_B", "N"), ("tension_D", "N")):
            cols[f"{tag}_truth_{fld}_{unit}"] = getattr(ref, fld)
        for name, est in comp.estimates.items():
            for fld, unit in (("lE", "m"), ("tension_B", "N"), ("tension_D", "N"),
                              ("tension_D_triangle", "N")):
                cols[f"{tag}_{name}_{fld}_{unit}"] = est[fld]
            cols[f"{tag}_{name}_valid"] = est["valid"].astype(int)
        fig = "figures_12_15.png" if ref_name == "quasi-static" else f"figures_12_15_{tag}.png"
        plot_experiment(comp, folder / fig,
                        title=f"{robot.name} against the {ref_name} reference: Figs. 12-15"
                        f" analogues ({samples} samples, {dt} s apart, {speed * 1e3:g} mm/s)")
    write_csv(cols, folder / "methods.csv")
    findings = "".join(f"- {f}\n" for f in FINDINGS)
    qs = result.comparisons["quasi-static"].reference
    (folder / "summary.md").write_text(
        f"# Paper's simulated experiment on {robot.name}\n\n"
        f"{samples} samples, {dt} s apart, winch at {speed * 1e3:g} mm/s, lB0 from "
        f"{lB0[0]:.4f} to {lB0[-1]:.4f} m (lE {np.nanmin(qs.lE) * 1e3:.1f} to"
        f" {np.nanmax(qs.lE) * 1e3:.1f} mm). {RANGE_NOTE}\n\n"
        f"Errors are calculated - simulated (eq. 40) over the samples where the reference has both"
        f" cables taut and EE2 on the rod ({int(qs.compared.sum())} quasi-static, of them"
        f" {int(np.sum(qs.compared & ~qs.spring_linear))} with the spring beyond its linear"
        f" range). The paper's tD is EE2's balance on the rod (eq. 39); the force triangle's"
        f" (eq. 30) is shown apart. Every method is given the reference's lB0 and lA. The paper's"
        f" LD is negative downwards (-100 to -270 mm), cdpr's lE positive: the paper's signed"
        f" Table 4 LD error is minus cdpr's; relative errors (Table 6) have the same sign.\n\n"
        + result.markdown()
        + "\n## Where the paper's experiment cannot be reproduced as printed\n\n" + findings,
        encoding="utf-8")
