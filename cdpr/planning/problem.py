"""The optimal planning problem: one casadi.Opti NLP per objective and sample count.

Built once per solver (cached with :meth:`~cdpr.actuator.core.ActuatorCore.cached`), with its IPOPT
options.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np

from cdpr.errors import InvalidInputError
from cdpr.planning.results import WinchLimits
from cdpr.robot import Robot

if TYPE_CHECKING:
    from cdpr.actuator.solver import ActuatorSolver

__all__ = ["IPOPT_OPTIONS", "OBJECTIVES", "WARM_START_OPTIONS", "OptimalPlanner", "optimal_planner"]


OBJECTIVES = ("track", "min-time", "smooth")

#: IPOPT options, set explicitly (print level, tolerances, iteration cap).
IPOPT_OPTIONS: dict[str, Any] = {
    "print_level": 0, "sb": "yes", "tol": 1e-10, "constr_viol_tol": 1e-12,
    "acceptable_tol": 1e-8, "acceptable_constr_viol_tol": 1e-9, "max_iter": 1000,
}

#: IPOPT options of a warm-started solve (:class:`OptimalPlanner` ``warm=True``).
WARM_START_OPTIONS: dict[str, Any] = {
    "mu_init": 1e-9, "warm_start_init_point": "yes", "warm_start_bound_push": 1e-9,
    "warm_start_mult_bound_push": 1e-9, "bound_push": 1e-9, "bound_frac": 1e-9,
}

#: Weight of the acceleration regulariser of "track" and "min-time" (normalised by a_max).
_REG = 1e-6

class OptimalPlanner:
    """One ``casadi.Opti`` problem for an objective and a number of samples (build once).

    Parameters
    ----------
    solver
        The actuator's solver; its model's ``mode_residual("predict")`` is the constraint.
    objective
        One of :data:`OBJECTIVES`.
    samples
        Number of samples N (>= 4).
    smooth
        ``"acceleration"`` or ``"jerk"``: what ``"smooth"`` minimises.
    rest
        Start and end with the winch at rest (first and last speed zero).
    robot
        A whole robot kept tension-feasible (its ordinary cables' tensions become variables);
        its other compliant actuators enter as a wrench per sample (``held_wrench``).
    warm
        Keep IPOPT close to the initial guess (:data:`WARM_START_OPTIONS`): a small initial
        barrier parameter, so a good start on another branch is not pulled to the centre of the
        feasible set (used by "track"'s retries).

    Raises
    ------
    InvalidInputError
        Unknown objective or smooth order, ``samples < 4``.
    """

    def __init__(self, solver: ActuatorSolver, objective: str, samples: int, *,
                 smooth: str = "acceleration", rest: bool = False,
                 robot: Robot | None = None, warm: bool = False) -> None:
        if objective not in OBJECTIVES:
            raise InvalidInputError("objective", objective, f"one of {OBJECTIVES}")
        if smooth not in ("acceleration", "jerk"):
            raise InvalidInputError("smooth", smooth, "'acceleration' or 'jerk'")
        if not isinstance(samples, (int, np.integer)) or samples < 4:
            raise InvalidInputError("samples", samples, "an integer >= 4")
        t0 = time.perf_counter()
        self.solver, self.objective, self.n = solver, objective, int(samples)
        self.smooth, self.rest = smooth, bool(rest)
        a, n = solver.actuator, self.n
        opti = ca.Opti()
        self.opti = opti
        self.lB0 = opti.variable(1, n)
        self.X = opti.variable(7, n)
        self.poses = opti.parameter(12, n)
        self.lE_ref = opti.parameter(1, n)
        self.lE_ends = opti.parameter(2)
        self.limits = opti.parameter(5)  # v_max, a_max, tension_min, tension_max, T (fixed)
        v_max, a_max, t_min, t_max = (self.limits[i] for i in range(4))
        if objective == "min-time":
            self.T = opti.variable()
            opti.subject_to(self.T >= 1e-3)
        else:
            self.T = self.limits[4]
        dt = self.T / (n - 1)
        F = solver.model.mode_residual("predict").map(n)
        opti.subject_to(F(self.X, ca.vertcat(self.poses, self.lB0)) == 0)  # the model, per sample
        lE, tB, tD, lA = self.X[3, :], self.X[4, :], self.X[5, :], self.X[6, :]
        lo, hi = a.lA_range
        opti.subject_to(opti.bounded(t_min, tB, t_max))
        opti.subject_to(tD >= t_min)
        opti.subject_to(opti.bounded(lo, lA, hi))
        opti.subject_to(opti.bounded(0.0, lE, a.rod_length))
        opti.subject_to(self.lB0 > 0)
        d1 = self.lB0[1:] - self.lB0[:-1]
        d2 = d1[1:] - d1[:-1]
        d3 = d2[1:] - d2[:-1]
        opti.subject_to(opti.bounded(-v_max * dt, d1, v_max * dt))
        opti.subject_to(opti.bounded(-a_max * dt**2, d2, a_max * dt**2))
        if self.rest:
            opti.subject_to(d1[0] == 0)
            opti.subject_to(d1[-1] == 0)
        self.robot = robot
        if robot is not None:  # keep the whole robot tension-feasible at every sample
            from dataclasses import replace

            from cdpr.statics.balance import balance_function

            nc = len(robot.cables)
            self.Tc = opti.variable(nc, n)
            self.tc_bounds = opti.parameter(nc, 2)
            self.w_held = opti.parameter(6, n)  # the other actuators' wrench (held lE)
            mine = replace(robot, actuators=(robot.actuator(a.name),))
            balance = balance_function(mine).map(n)
            opti.subject_to(balance(self.X, self.poses, self.Tc) + self.w_held == 0)  # 2-5, 33-36
            opti.subject_to(opti.bounded(ca.repmat(self.tc_bounds[:, 0], 1, n), self.Tc,
                                         ca.repmat(self.tc_bounds[:, 1], 1, n)))
        acc = ca.sumsqr(d2 / (a_max * dt**2)) / (n - 2)
        if objective == "track":
            f = ca.sumsqr((lE - self.lE_ref) / 1e-3) / n + _REG * acc
        else:
            opti.subject_to(lE[0] == self.lE_ends[0])
            opti.subject_to(lE[-1] == self.lE_ends[1])
            if objective == "min-time":
                f = self.T + _REG * acc
            elif smooth == "acceleration":
                f = acc
            else:
                f = ca.sumsqr(d3 / (a_max * dt**3)) / (n - 3)
        if robot is not None:  # a tiny pull to mid-range makes the tensions unique
            mid = ca.repmat(0.5 * (self.tc_bounds[:, 0] + self.tc_bounds[:, 1]), 1, n)
            span = ca.repmat(self.tc_bounds[:, 1] - self.tc_bounds[:, 0] + 1.0, 1, n)
            f += _REG * ca.sumsqr((self.Tc - mid) / span) / n
        opti.minimize(f)
        opti.solver("ipopt", {"print_time": False, "expand": True, "error_on_fail": False},
                    {**IPOPT_OPTIONS, **(WARM_START_OPTIONS if warm else {})})
        # one Function (parameters and initial guesses in, plan out): builds IPOPT here, once
        ins = [self.poses, self.lE_ref, self.lE_ends, self.limits, self.lB0, self.X]
        names = ["poses", "lE_ref", "lE_ends", "limits", "lB0_0", "X_0"]
        outs, out_names = [self.lB0, self.X, self.T], ["lB0", "X", "T"]
        if objective == "min-time":
            ins.append(self.T)
            names.append("T_0")
        if robot is not None:
            ins += [self.tc_bounds, self.Tc, self.w_held]
            names += ["tension_bounds", "Tc_0", "held_wrench"]
            outs.append(self.Tc)
            out_names.append("Tc")
        self.function = opti.to_function("winch_plan_" + objective.replace("-", "_"), ins,
                                         outs, names, out_names)
        self.build_time_s = time.perf_counter() - t0

    def solve(self, poses: np.ndarray, lB0: np.ndarray, X: np.ndarray, *, limits: WinchLimits,
              lE_ref: np.ndarray | None = None, lE_ends: tuple[float, float] | None = None,
              duration: float, tension_bounds: np.ndarray | None = None,
              Tc: np.ndarray | None = None, held_wrench: np.ndarray | None = None
              ) -> tuple[np.ndarray, np.ndarray, float, dict[str, Any]]:
        """Run IPOPT from an initial guess.

        Parameters
        ----------
        poses
            (N, 12) EE1 poses.
        lB0, X
            Initial winch lengths (N,) [m] and prediction unknowns (N, 7).
        limits
            The limits.
        lE_ref
            Reference lE (N,) [m] for "track".
        lE_ends
            End positions [m] for "min-time" and "smooth".
        duration
            Duration [s] (fixed, or the initial guess for "min-time").
        tension_bounds, Tc
            With a robot: (n_cables, 2) bounds [N] of the ordinary cables and their initial
            tensions (N, n_cables) [N].
        held_wrench
            With a robot: (N, 6) wrench [N, N m] of the actuators that are not planned (held
            at their lE), zeros when None.

        Returns
        -------
        lB0, X, T, stats
            Numpy arrays (N,), (N, 7), the duration [s] and IPOPT's statistics (with a robot,
            ``stats["cable_tensions"]`` holds the planned (N, n_cables) tensions [N]).
        """
        n = self.n
        args = [poses.T, np.zeros(n) if lE_ref is None else lE_ref,
                (0.0, 0.0) if lE_ends is None else lE_ends,
                [limits.v_max, limits.a_max, limits.tension_min, limits.winch_max(self.solver),
                 duration], lB0, X.T]
        if self.objective == "min-time":
            args.append(duration)
        if self.robot is not None:
            args += [tension_bounds, Tc.T,
                     np.zeros((6, n)) if held_wrench is None else held_wrench.T]
        out = self.function(*args)
        stats = dict(self.function.stats())
        if self.robot is not None:
            stats["cable_tensions"] = np.asarray(out[3]).T
        return (np.asarray(out[0]).ravel(), np.asarray(out[1]).T, float(out[2]), stats)

def optimal_planner(solver: ActuatorSolver, objective: str, samples: int, *,
                    smooth: str = "acceleration", rest: bool = False,
                    robot: Robot | None = None, warm: bool = False) -> OptimalPlanner:
    """The cached :class:`OptimalPlanner` of a solver (built on first use)."""
    from cdpr.io.model_file import dumps

    key = ("optimal_planner", objective, int(samples), smooth, bool(rest),
           None if robot is None else dumps(robot), bool(warm))
    return solver.cached(key, lambda: OptimalPlanner(solver, objective, samples, smooth=smooth,
                                                     rest=rest, robot=robot, warm=warm))
