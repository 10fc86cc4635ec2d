"""Typed results of the optimal planner: :class:`WinchLimits` in, :class:`WinchPlan` out.

Frozen dataclasses of numpy arrays (never CasADi objects), written by
:func:`cdpr.planning.optimal.plan_optimal`, with CSV output and a plot of the winch command, EE2's
position and the tensions with their limits.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from cdpr.actuator.results import write_csv
from cdpr.errors import InvalidInputError
from cdpr.planning.path import PathPlan

if TYPE_CHECKING:
    from cdpr.actuator.solver import ActuatorSolver

__all__ = ["IPOPT_STATUS_MEANINGS", "WinchLimits", "WinchPlan", "ipopt_status_meaning"]

#: What IPOPT's return statuses mean for a plan (``success`` is decided by cdpr's own checks of
#: the polished plan, so a converged IPOPT status alone does not make a plan successful).
IPOPT_STATUS_MEANINGS = {
    "Solve_Succeeded": "IPOPT converged to its tolerances",
    "Solved_To_Acceptable_Level": "IPOPT stopped at its looser 'acceptable' tolerances",
    "Search_Direction_Becomes_Too_Small": "IPOPT's step fell below machine precision (a flat"
    " optimum; accepted when the polished plan passes every check)",
    "Infeasible_Problem_Detected": "IPOPT found the constraints locally infeasible",
    "Maximum_Iterations_Exceeded": "IPOPT hit its iteration cap",
    "Restoration_Failed": "IPOPT could not recover feasibility",
    "Error_In_Step_Computation": "IPOPT's linear solver failed",
    "Invalid_Number_Detected": "the model returned NaN or inf during IPOPT's iterations",
}


def ipopt_status_meaning(status: str) -> str:
    """One line explaining IPOPT's return ``status`` (``"unknown IPOPT status"`` otherwise)."""
    return IPOPT_STATUS_MEANINGS.get(status, "unknown IPOPT status")


@dataclass(frozen=True)
class WinchLimits:
    """Limits of the winch and of the actuator imposed by the planner.

    Attributes
    ----------
    v_max
        Winch speed limit ``|d lB0 / dt|`` [m/s]. The default 0.05 m/s (and ``a_max``
        0.5 m/s^2) is a planning envelope for the paper's slow experiment (18 mm/s of EE2 needs
        ~34 mm/s of winch), not the motor's limit; it differs on purpose from the closed loop's
        :class:`cdpr.control.options.ControlOptions` (0.25 m/s, 5 m/s^2), which must also pass
        the issue's 5x speed (90 mm/s of EE2 needs ~170 mm/s of winch) plus the feedback's
        corrections. Neither is a datasheet value; give the real motor's limits to both.
    a_max
        Winch acceleration limit ``|d^2 lB0 / dt^2|`` [m/s^2].
    tension_min
        Smallest tension of B-C and C-D [N] (cables kept taut with a margin).
    tension_max
        Largest winch tension tB [N]; None: the actuator's ``tension_max`` (95 N in the paper).
    """

    v_max: float = 0.05
    a_max: float = 0.5
    tension_min: float = 0.05
    tension_max: float | None = None

    def __post_init__(self) -> None:
        for name in ("v_max", "a_max", "tension_min"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
                raise InvalidInputError(name, v, "a finite number > 0")
        if self.tension_max is not None and not (np.isfinite(self.tension_max)
                                                 and self.tension_max > self.tension_min):
            raise InvalidInputError("tension_max", self.tension_max, "> tension_min [N] or None")

    def winch_max(self, solver: ActuatorSolver) -> float:
        """The tB limit [N] in force for this actuator."""
        return float(self.tension_max if self.tension_max is not None
                     else solver.actuator.tension_max)


@dataclass(frozen=True)
class WinchPlan:
    """An executable winch command and the equilibria it produces.

    Attributes
    ----------
    t
        Time stamps [s], (N,).
    lB0
        Winch command: unstretched winch cable length [m], (N,).
    winch_speed, winch_acceleration
        Forward differences [m/s], [m/s^2], padded with NaN to (N,).
    lE, lA
        EE2's position along the rod and the spring branch length [m] predicted by the model at
        ``lB0`` (prediction solver, polished).
    lE_ref
        Desired lE [m] ("track"), or NaN.
    C
        Node C in {F} [m], (N, 3).
    tension_A, tension_B, tension_D
        Branch tensions [N].
    residual
        Equilibrium residual per sample [N, m].
    objective
        One of :data:`OBJECTIVES`.
    objective_value
        "track": RMS of ``lE - lE_ref`` [m]; "min-time": duration [s]; "smooth": RMS winch
        acceleration [m/s^2] (or jerk [m/s^3]).
    status
        IPOPT's return status.
    success
        IPOPT ended with a status of :data:`cdpr.planning.optimal.IPOPT_OK`, every sample is a
        valid equilibrium and every violation is within :data:`cdpr.planning.optimal.CONSTRAINT_TOL`.
    violations
        Largest violation per constraint [its unit] (0 when satisfied).
    limits
        The limits imposed.
    iterations
        IPOPT iterations.
    build_time_s, solve_time_s
        Problem construction time (0 when cached) and IPOPT + polish time [s].
    rod_length, tension_B_max
        The rod's length [m] and the winch tension limit [N] in force (drawn by :meth:`plot`).
    robot_feasible, robot_margin
        Whole-robot tension feasibility per sample and its segment margin [N]: the best uniform
        clearance to every bound, the spring's range included, over the free redundancy
        (:func:`robot_feasibility`; ``robot_segment_margin_N`` in the CSV and summary), None when
        not checked.
    cable_tensions
        Planned tensions of the robot's ordinary cables (N, n_cables) [N] when the plan was kept
        feasible (``keep_feasible``), else None; written to the CSV as ``tension_<name>_N``.
    cable_names
        Names of the robot's ordinary cables (columns of ``cable_tensions``), when checked.
    cable_margin
        (N,) smallest clearance [N] of the planned ordinary-cable tensions to their bounds
        (:func:`cdpr.planning.feasibility.cable_margin`), with ``cable_tensions``.
    spring_range_margin
        (N,) clearance [N] of the spring's tension to the ends of its linear range
        (:func:`cdpr.planning.feasibility.spring_range_margin`), when a robot was checked.
    initial
        The inverse path used as initial guess.
    """

    t: np.ndarray
    lB0: np.ndarray
    winch_speed: np.ndarray
    winch_acceleration: np.ndarray
    lE: np.ndarray
    lE_ref: np.ndarray
    lA: np.ndarray
    C: np.ndarray
    tension_A: np.ndarray
    tension_B: np.ndarray
    tension_D: np.ndarray
    residual: np.ndarray
    objective: str
    objective_value: float
    status: str
    success: bool
    violations: dict[str, float]
    limits: WinchLimits
    iterations: int = -1
    build_time_s: float = 0.0
    solve_time_s: float = 0.0
    robot_feasible: np.ndarray | None = None
    robot_margin: np.ndarray | None = None
    cable_tensions: np.ndarray | None = None
    cable_names: tuple[str, ...] | None = None
    cable_margin: np.ndarray | None = None
    spring_range_margin: np.ndarray | None = None
    rod_length: float = float("nan")
    tension_B_max: float = float("nan")
    initial: PathPlan | None = field(default=None, repr=False, compare=False)

    @property
    def duration(self) -> float:
        """``t[-1] - t[0]`` [s]."""
        return float(self.t[-1] - self.t[0])

    def columns(self) -> dict[str, np.ndarray]:
        """Per-sample columns, SI units in the names."""
        n = self.t.size
        cols = {
            "t_s": self.t, "lB0_m": self.lB0, "winch_speed_m_per_s": self.winch_speed,
            "winch_acceleration_m_per_s2": self.winch_acceleration, "lE_m": self.lE,
            "lE_ref_m": self.lE_ref, "lA_m": self.lA, "C_x_m": self.C[:, 0],
            "C_y_m": self.C[:, 1], "C_z_m": self.C[:, 2], "tension_A_N": self.tension_A,
            "tension_B_N": self.tension_B, "tension_D_N": self.tension_D,
            "residual": self.residual,
        }
        if self.robot_feasible is not None:
            cols["robot_feasible"] = np.asarray(self.robot_feasible, dtype=int)
            cols["robot_segment_margin_N"] = np.asarray(self.robot_margin)
        if self.spring_range_margin is not None:
            cols["spring_range_margin_N"] = np.asarray(self.spring_range_margin)
        if self.cable_margin is not None:
            cols["cable_margin_N"] = np.asarray(self.cable_margin)
        if self.cable_tensions is not None:
            names = self.cable_names or tuple(f"cable{i}" for i in range(self.cable_tensions.shape[1]))
            for i, name in enumerate(names):
                cols[f"tension_{name}_N"] = np.asarray(self.cable_tensions)[:, i]
        return {k: np.asarray(v).reshape(n) for k, v in cols.items()}

    def save_csv(self, path: str | Path) -> Path:
        """Write one row per sample (the time-stamped winch command first); returns the path."""
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        return write_csv(self.columns(), p)

    def summary(self) -> dict[str, Any]:
        """Scalars for reports and ``--json``."""
        out: dict[str, Any] = {
            "objective": self.objective, "objective_value": self.objective_value,
            "success": self.success, "status": self.status,
            "status_meaning": ipopt_status_meaning(self.status), "samples": int(self.t.size),
            "duration_s": self.duration,
            "iterations": self.iterations if self.iterations >= 0 else "not reported",
            "lB0_range_m": [float(self.lB0.min()), float(self.lB0.max())],
            "lE_range_m": [float(self.lE.min()), float(self.lE.max())],
            "max_winch_speed_m_per_s": float(np.nanmax(np.abs(self.winch_speed))),
            "max_winch_acceleration_m_per_s2": float(np.nanmax(np.abs(self.winch_acceleration)))
            if self.t.size > 2 else 0.0,
            "tension_B_range_N": [float(self.tension_B.min()), float(self.tension_B.max())],
            "violations": self.violations, "build_time_s": self.build_time_s,
            "solve_time_s": self.solve_time_s,
        }
        if self.robot_feasible is not None:
            out["robot_infeasible_samples"] = int(np.sum(~self.robot_feasible))
            out["robot_segment_margin_N"] = float(np.nanmin(self.robot_margin))
        if self.cable_margin is not None:
            out["cable_min_margin_N"] = float(np.nanmin(self.cable_margin))
        if self.spring_range_margin is not None:
            out["spring_range_min_margin_N"] = float(np.nanmin(self.spring_range_margin))
        if self.initial is not None:
            out["fold_crossings_of_initial_path"] = [c.describe() for c in self.initial.crossings]
        return out
