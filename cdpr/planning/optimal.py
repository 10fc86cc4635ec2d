r"""Optimal winch plans with ``casadi.Opti`` on the one symbolic model of the compliant actuator.

Decision variables at N samples: the winch length ``lB0_k`` and the prediction unknowns
``x_k = [C(3), lE, tB, tD, lA]`` of the model (:mod:`cdpr.actuator.model`). The equilibrium is a
constraint at every sample, the model's own ``mode_residual("predict")`` mapped over the samples
(the physics is not rewritten here), with EE1's pose per sample as a parameter:

.. math::

    r(x_k, [\text{pose}_k, l_{B0,k}]) = 0, \qquad
    t_{min} \le t_{B,k} \le t_{B,max}, \quad t_{D,k} \ge t_{min}, \quad
    0 \le l_{A,k} - l_{A0} \le 0.12, \quad 0 \le l_{E,k} \le l_{rod},

    |l_{B0,k+1} - l_{B0,k}| \le v_{max} \Delta t, \qquad
    |l_{B0,k+2} - 2 l_{B0,k+1} + l_{B0,k}| \le a_{max} \Delta t^2.

Objectives (:data:`OBJECTIVES`): ``"track"`` (least squares to a desired lE profile),
``"min-time"`` (between two lE values, free final time with N fixed samples) and ``"smooth"``
(between two lE values in a given time, minimum winch acceleration or jerk). IPOPT starts from the
inverse path of :func:`cdpr.planning.path.plan_path`; its answer is then *polished*: every sample is
re-solved by the prediction rootfinder at the planned lB0, so the returned equilibria satisfy the
model to the solver's tolerance, and every constraint is re-checked on those arrays.

The problem is built once per (objective, N, options) and cached on the solver; profiles, poses,
limits and durations are parameters.
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import TYPE_CHECKING, Any

import numpy as np

from cdpr.actuator.batch import pose_rows
from cdpr.actuator.start import solve_one
from cdpr.errors import CdprError, InvalidInputError, UnreachableError
from cdpr.planning.feasibility import (
    cable_margin,
    held_wrench,
    robot_feasibility,
    spring_range_margin,
    tension_start,
)
from cdpr.planning.path import PathPlan, plan_path
from cdpr.planning.problem import (
    OBJECTIVES,
    OptimalPlanner,
    optimal_planner,
)
from cdpr.planning.profiles import LEProfile
from cdpr.planning.results import WinchLimits, WinchPlan
from cdpr.robot import Robot

if TYPE_CHECKING:
    from cdpr.actuator.results import EquilibriumResult
    from cdpr.actuator.solver import ActuatorSolver

__all__ = ["CONSTRAINT_TOL", "IPOPT_OK", "TRACK_TOL", "naive_duration", "plan_optimal"]


#: Largest accepted constraint violation of a returned plan, in each constraint's unit
#: [m, m/s, m/s^2, N]; the equilibrium residual must meet the solver's ``tol``.
CONSTRAINT_TOL = 1e-7
#: Largest accepted tracking error ``max |lE - lE_ref|`` [m] of a successful "track" plan.
TRACK_TOL = 1e-4
#: IPOPT statuses accepted when the polished plan passes every check: at a flat optimum (the
#: jerk objective) IPOPT may stop on a step below machine precision at a converged iterate.
IPOPT_OK = ("Solve_Succeeded", "Solved_To_Acceptable_Level", "Search_Direction_Becomes_Too_Small")


# ----------------------------------------------------------------------------------------------
# The Opti problem, built once


# ----------------------------------------------------------------------------------------------
# Entry point


def naive_duration(path: PathPlan, v_max: float) -> float:
    """Duration [s] of the constant-EE2-speed plan along ``path`` slowed to ``|dlB0/dt| <= v_max``.

    The naive plan keeps lE(t) a straight ramp; its winch speed is largest where lB0(lE) is
    steepest, which sets the duration.
    """
    s = np.linspace(0.0, 1.0, path.t.size)
    return float(np.max(np.abs(np.diff(path.lB0)) / np.diff(s)) / v_max)


def plan_optimal(solver: ActuatorSolver, objective: str = "track", *,
                 profile: LEProfile | None = None, lE_from: float | None = None,
                 lE_to: float | None = None, duration: float | None = None,
                 samples: int = 100, limits: WinchLimits | None = None, poses: Any = None,
                 smooth: str = "acceleration", rest: bool | None = None,
                 robot: Robot | str | None = None, keep_feasible: bool = False,
                 margin: float = 0.0, strict: bool = True, hold: Any = None) -> WinchPlan:
    """Optimal winch plan lB0(t) on the model's equilibrium (IPOPT through ``casadi.Opti``).

    Parameters
    ----------
    solver
        The actuator's solver.
    objective
        ``"track"`` (``profile``: least squares to its lE, resampled to ``samples``),
        ``"min-time"`` (``lE_from`` -> ``lE_to`` as fast as the limits allow; ``duration`` is only
        the initial guess, default :func:`naive_duration`), or ``"smooth"`` (``lE_from`` ->
        ``lE_to`` in ``duration`` [s], minimum winch acceleration or jerk).
    profile
        Desired EE2 motion for "track" (e.g. :func:`cdpr.planning.path.ramp`).
    lE_from, lE_to
        End positions of EE2 along the rod [m] ("min-time", "smooth").
    duration
        Duration [s] ("smooth"; initial guess for "min-time").
    samples
        Number of samples N (the problem is built once per N and cached).
    limits
        :class:`WinchLimits` (default ``WinchLimits()``).
    poses
        EE1's pose per sample (Pose objects or an (N, 12) array), default: the model's.
    smooth
        ``"acceleration"`` or ``"jerk"`` for "smooth".
    rest
        Winch at rest at both ends (default: True for "smooth" and "min-time", which then
        accelerate within a_max from and to standstill; False for "track").
    robot
        A whole robot (e.g. ``"eight_cable"``) whose tension feasibility is checked at every
        sample with the planned actuator state (:func:`robot_feasibility`); infeasible samples
        are flagged (``robot_feasible``), unless ``keep_feasible``.
    keep_feasible
        With ``robot``: constrain the plan so the whole robot stays tension-feasible at every
        sample: the ordinary cables' tensions become decision variables, bounded to
        ``[tension_min + margin, tension_max - margin]``, and EE1's wrench balance with the
        actuator's planned state (:func:`cdpr.statics.wrench.balance_function`) is a constraint.
    margin
        Clearance [N] kept from every ordinary cable's bounds with ``keep_feasible``.
    hold
        With a ``robot`` carrying several compliant actuators: the lE [m] the other actuators
        hold while this one follows the plan (one value for all or a mapping ``{name: lE}``);
        every actuator's wrench enters the feasibility check (:func:`robot_feasibility`).
    strict
        Raise when a target of the reference ("track") or of the straight lE ramp between the
        ends cannot be reached; with False a "track" reference may be partly unreachable (its
        unreachable samples start from the nearest reachable one and are approached in least
        squares).

    Returns
    -------
    WinchPlan

    Raises
    ------
    InvalidInputError
        Missing or bad arguments for the objective.
    UnreachableError
        An end position (or, for "track", every target) cannot be reached: from
        :func:`cdpr.planning.path.plan_path`, naming the limit.
    """
    limits = WinchLimits() if limits is None else limits
    if objective not in OBJECTIVES:
        raise InvalidInputError("objective", objective, f"one of {OBJECTIVES}")
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 4:
        raise InvalidInputError("samples", samples, "an integer >= 4 (samples of the plan)")
    rest = (objective in ("smooth", "min-time")) if rest is None else bool(rest)
    if objective == "track":
        if profile is None:
            raise InvalidInputError("profile", None, "an LEProfile to track")
        t = np.linspace(profile.t[0], profile.t[-1], samples)
        ref = np.interp(t, profile.t, profile.lE)
        T = profile.duration
    else:
        if lE_from is None or lE_to is None:
            raise InvalidInputError("lE_from", lE_from, f"lE_from and lE_to [m] for {objective}")
        if objective == "smooth" and duration is None:
            raise InvalidInputError("duration", None, "a duration [s] for 'smooth'")
        ref = np.linspace(lE_from, lE_to, samples)
        T = duration if duration is not None else 1.0
        t = np.linspace(0.0, T, samples)
    P = pose_rows(solver, poses, samples)
    init = _initial_path(solver, t, ref, P, strict=strict or objective != "track")
    if objective == "min-time" and duration is None:
        T = max(naive_duration(init, limits.v_max), 1e-2)
    from cdpr.io.examples import load_model

    robot = None if robot is None else load_model(robot)
    if keep_feasible and robot is None:
        raise InvalidInputError("keep_feasible", keep_feasible, "a robot= to keep feasible")
    constrained = robot if keep_feasible else None
    planned = None if robot is None or len(robot.actuators) <= 1 else solver.actuator.name
    # the held actuators' wrench at every sample (constant during the optimisation)
    w_held = None if constrained is None else held_wrench(constrained, P, solver.actuator.name,
                                                          hold)
    n_before = solver.cache_size()
    planner = optimal_planner(solver, objective, samples, smooth=smooth, rest=rest,
                              robot=constrained)
    fresh = solver.cache_size() > n_before
    t_start = t[0] if objective == "track" else 0.0
    lE_ends = None if objective == "track" else (lE_from, lE_to)

    def attempt(init: PathPlan, planner: OptimalPlanner = planner
                ) -> tuple[WinchPlan, dict[str, Any], EquilibriumResult]:
        X0 = np.column_stack([init.result.C, init.result.lE, init.result.tension_B,
                              init.result.tension_D, init.result.lA])
        extra = {} if constrained is None else tension_start(
            constrained, P, init.result, margin, solver.actuator.name, w_held)
        t0 = time.perf_counter()
        lB0, X, T_out, stats = planner.solve(P, init.lB0, X0, limits=limits,
                                             lE_ref=ref if objective == "track" else None,
                                             lE_ends=lE_ends, duration=float(T), **extra)
        t_out = np.linspace(0.0, T_out, samples) + t_start
        res = _polish(solver, lB0, X, P)
        return _plan(solver, objective, smooth, t_out, res, ref, limits, stats, init,
                     lE_ends=lE_ends, build=planner.build_time_s if fresh else 0.0,
                     solve=time.perf_counter() - t0), stats, res

    plan, stats, res = attempt(init)
    if objective == "track" and plan.violations["tracking"] > TRACK_TOL:
        # IPOPT may stop where lE(lB0) is flat near a fold (its barrier pulls the start away
        # from a low-tension branch): retry warm-started from the inverse paths that start on
        # each branch of the first sample, and keep the best plan
        warm = optimal_planner(solver, objective, samples, smooth=smooth, rest=rest,
                               robot=constrained, warm=True)
        for branch in (0, 1, 2):
            try:
                other = init if branch == 0 else _initial_path(solver, t, ref, P, strict=False,
                                                               start_branch=branch)
            except CdprError:
                continue
            cand = attempt(other, warm)
            if cand[0].violations["tracking"] < plan.violations["tracking"]:
                plan, stats, res = cand
            if plan.violations["tracking"] <= TRACK_TOL:
                break
    if robot is not None:
        feas, robot_margin = robot_feasibility(robot, P, res, planned, hold=hold)
        tensions = stats.get("cable_tensions")
        plan = replace(plan, robot_feasible=feas, robot_margin=robot_margin,
                       cable_tensions=tensions, cable_names=tuple(c.name for c in robot.cables),
                       spring_range_margin=spring_range_margin(robot, plan.lA, planned),
                       cable_margin=None if tensions is None else cable_margin(robot, tensions))
        if keep_feasible:
            plan = replace(plan, success=plan.success and bool(np.all(feas)))
    return plan


def _initial_path(solver: ActuatorSolver, t: np.ndarray, ref: np.ndarray, P: np.ndarray,
                  strict: bool, start_branch: int = 0) -> PathPlan:
    """Inverse path of item 1 as IPOPT's start; unreachable samples take the nearest good one."""
    path = plan_path(solver, ref, t, poses=P, branch="stay", strict=strict,
                     start_branch=start_branch)
    good = np.asarray(path.valid)
    if good.all():
        return path
    if not good.any():
        raise UnreachableError("no sample of the reference can be reached; nothing to track",
                               limit="geometry", value=float(ref[0]))
    idx = np.flatnonzero(good)
    near = idx[np.argmin(np.abs(np.arange(t.size)[:, None] - idx[None, :]), axis=1)]
    r = path.result
    fields = {k: np.asarray(getattr(r, k))[near] for k in ("lB0", "lE", "C", "lA", "tension_B",
                                                           "tension_D")}
    X = np.column_stack([fields["C"], fields["tension_B"], fields["tension_D"], fields["lA"],
                         fields["lB0"]])
    res = solver.assemble("inverse", X, np.column_stack([P, fields["lE"]]), np.ones(t.size, bool),
                          np.full(t.size, -1), method="newton", time_s=0.0)
    return PathPlan(path.t, path.lE_target, res, path.branch, path.n_candidates, path.crossings,
                    path.folds, path.branch_policy, path.time_s, path.extra)


def _polish(solver: ActuatorSolver, lB0: np.ndarray, X: np.ndarray, P: np.ndarray
            ) -> EquilibriumResult:
    """Re-solve every sample with the prediction rootfinder at the planned winch length."""
    call = solver.call("predict", "newton")
    n = lB0.size
    Xp = np.zeros((n, 7))
    ok = np.zeros(n, bool)
    for k in range(n):
        Xp[k], _, _, ok[k] = solve_one(call, solver.tol, X[k], np.r_[P[k], lB0[k]])
    return solver.assemble("predict", np.nan_to_num(Xp), np.column_stack([P, lB0]), ok,
                           np.full(n, -1), method="ipopt+newton", time_s=0.0)


def _plan(solver: ActuatorSolver, objective: str, smooth: str, t: np.ndarray,
          res: EquilibriumResult, ref: np.ndarray, limits: WinchLimits, stats: dict[str, Any],
          init: PathPlan, lE_ends: tuple[float, float] | None, build: float, solve: float
          ) -> WinchPlan:
    a = solver.actuator
    n = t.size
    dt = float(t[1] - t[0])
    lB0 = np.asarray(res.lB0)
    v = np.diff(lB0) / dt
    acc = np.diff(lB0, 2) / dt**2
    jerk = np.diff(lB0, 3) / dt**3
    lE, lA, tB, tD = (np.asarray(getattr(res, k)) for k in ("lE", "lA", "tension_B", "tension_D"))
    tmax = limits.winch_max(solver)
    lo, hi = a.lA_range
    viol = {
        "equilibrium": float(np.max(res.residual)),
        "speed": float(max(np.max(np.abs(v)) - limits.v_max, 0.0)),
        "acceleration": float(max(np.max(np.abs(acc), initial=0.0) - limits.a_max, 0.0)),
        "tension_B_min": float(max(np.max(limits.tension_min - tB), 0.0)),
        "tension_B_max": float(max(np.max(tB - tmax), 0.0)),
        "tension_D_min": float(max(np.max(limits.tension_min - tD), 0.0)),
        "spring_range": float(max(np.max(lo - lA), np.max(lA - hi), 0.0)),
        "rod": float(max(np.max(-lE), np.max(lE - a.rod_length), 0.0)),
    }
    if objective == "track":
        viol["tracking"] = float(np.max(np.abs(lE - ref)))
    if lE_ends is not None:
        viol["end_positions"] = float(max(abs(lE[0] - lE_ends[0]), abs(lE[-1] - lE_ends[1])))
    tols = {"equilibrium": solver.tol, "tracking": TRACK_TOL}
    ok_viol = all(val <= tols.get(k, CONSTRAINT_TOL) for k, val in viol.items())
    value = {"track": float(np.sqrt(np.mean((lE - ref) ** 2))), "min-time": float(t[-1] - t[0]),
             "smooth": float(np.sqrt(np.mean(acc**2))) if smooth == "acceleration"
             else float(np.sqrt(np.mean(jerk**2)))}[objective]
    pad = np.full(n, np.nan)
    plan = WinchPlan(
        t=t, lB0=lB0, winch_speed=np.r_[v, pad[:1]], winch_acceleration=np.r_[acc, pad[:2]],
        lE=lE, lE_ref=ref if objective == "track" else np.full(n, np.nan), lA=lA,
        C=np.asarray(res.C), tension_A=np.asarray(res.tension_A), tension_B=tB, tension_D=tD,
        residual=np.asarray(res.residual), objective=objective, objective_value=value,
        status=str(stats.get("return_status", "")),
        success=str(stats.get("return_status", "")) in IPOPT_OK and bool(np.all(res.valid))
        and ok_viol,
        violations=viol, limits=limits, iterations=int(stats.get("iter_count", -1)),
        build_time_s=build, solve_time_s=solve, rod_length=a.rod_length, tension_B_max=tmax,
        initial=init,
    )
    return plan
