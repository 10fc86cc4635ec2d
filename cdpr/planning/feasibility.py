"""Whole-robot tension feasibility of a winch plan, and the margins it is reported with.

Two different margins are reported (never under one name): the *cable margin*, the smallest
clearance of the ordinary cables' tensions to their bounds, and the *spring range margin*, the
smallest clearance of the spring's tension ``tA`` to the tensions at the ends of its linear range
(``kA * min(lA - lA_low, lA_high - lA)``). :func:`robot_feasibility`'s *segment margin* is a
third quantity: the best uniform clearance of all those bounds at once over the free redundancy
(not at the planned tensions), so it never exceeds the spring range margin but may exceed the
planned tensions' cable margin.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from cdpr.actuator.core import FORCE_TOL
from cdpr.errors import InvalidInputError
from cdpr.robot import Robot
from cdpr.tensions.inputs import DEFAULT_TOL

if TYPE_CHECKING:
    from cdpr.actuator.results import EquilibriumResult

__all__ = ["cable_margin", "robot_feasibility", "spring_range_margin", "tension_start"]


def cable_margin(robot: Robot, cable_tensions: np.ndarray) -> np.ndarray:
    """Smallest clearance [N] of each sample's ordinary-cable tensions to their bounds, (N,).

    Parameters
    ----------
    robot
        The whole robot.
    cable_tensions
        (N, n_cables) tensions [N], in the order of ``robot.cables``.
    """
    T = np.asarray(cable_tensions, dtype=float)
    lo = np.array([c.tension_min for c in robot.cables])
    hi = np.array([c.tension_max for c in robot.cables])
    return np.min(np.minimum(T - lo, hi - T), axis=1)


def spring_range_margin(robot: Robot, lA: Any, actuator: str | int | None = None) -> np.ndarray:
    """Clearance [N] of the spring's tension to the ends of its linear range, per sample.

    ``kA * min(lA - lA_low, lA_high - lA)`` with ``(lA_low, lA_high) = actuator.lA_range``;
    negative outside the range.
    """
    a = robot.actuator(actuator)
    lo, hi = a.lA_range
    x = np.asarray(lA, dtype=float)
    return a.kA * np.minimum(x - lo, hi - x)


def held_wrench(robot: Robot, P: np.ndarray, planned: str, hold: Any,
                actuator_tol: float = FORCE_TOL) -> np.ndarray:
    """Wrench on EE1 [N, N m] of the compliant actuators that are not planned, (N, 6).

    Each held actuator's inverse equilibrium at every pose for its ``hold`` lE (batched,
    :func:`cdpr.statics.loaded.actuator_states`): its spring branch's pull at the fixed ``tA``
    (eq. 4) and its EE2's rod reaction (eq. 36), summed; zeros when ``planned`` is the robot's
    only actuator.

    Raises
    ------
    InvalidInputError
        ``hold`` missing while other actuators exist, or given with none; an lE that a held
        actuator cannot hold at some sample (named with the samples).
    """
    from cdpr.statics.loaded import actuator_states, loaded_wrenches, ordinary_system
    from cdpr.statics.wrench import external_wrench

    others = [a for a in robot.actuators if a.name != planned]
    if not others:
        if hold is not None:
            raise InvalidInputError("hold", hold, "None: every actuator is planned")
        return np.zeros((len(P), 6))
    if hold is None:
        raise InvalidInputError("hold", None, f"the lE [m] held by the actuators that are not"
                                f" planned: {[a.name for a in others]}")
    sub = dataclasses.replace(robot, actuators=tuple(others))
    st = actuator_states(sub, P, hold, tol=actuator_tol)
    bad = ~st.valid
    if bad.any():
        j, k = np.argwhere(bad)[0]
        raise InvalidInputError("hold", hold, f"an lE every held actuator holds at every sample"
                                f" (actuator {others[j].name!r} has no valid equilibrium at"
                                f" {int(bad[j].sum())} samples, first {int(k)})")
    W, w, tA = loaded_wrenches(sub, P, st)
    return ordinary_system(sub, W, w, tA)[1] - external_wrench(robot, P, check=False)


def tension_start(robot: Robot, P: np.ndarray, state: EquilibriumResult, margin: float,
                  planned: str | None = None, w_held: np.ndarray | None = None
                  ) -> dict[str, np.ndarray]:
    """Bounds and initial ordinary-cable tensions for ``keep_feasible``.

    With one free redundancy, the mid-point of each sample's exact feasible segment; with more,
    the QP closest to mid-range (:func:`cdpr.tensions.qp.distribute`, ``"reference"``); both
    clipped to the bounds (a start, not a promise: IPOPT enforces the balance).

    Parameters
    ----------
    robot
        The whole robot.
    P
        (N, 12) EE1 poses.
    state
        The planned actuator's equilibria at those poses.
    margin
        Clearance [N] from every ordinary cable's bounds.
    planned
        The planned actuator's name (default: the robot's only one).
    w_held
        (N, 6) wrench [N, N m] of the other actuators (:func:`held_wrench`), or None.

    Returns
    -------
    dict
        ``tension_bounds`` (n_cables, 2) [N], ``Tc`` (N, n_cables) [N] and ``held_wrench``
        (N, 6) [N, N m].
    """
    from cdpr.statics.wrench import actuator_wrench, external_wrench, robot_wrench_matrices
    from cdpr.tensions.qp import distribute
    from cdpr.tensions.segment import feasible_segment

    lo = np.array([c.tension_min for c in robot.cables]) + margin
    hi = np.array([c.tension_max for c in robot.cables]) - margin
    if np.any(lo > hi):
        raise InvalidInputError("margin", margin, "a clearance leaving tension_min <= tension_max")
    a = robot.actuator(planned)
    sub = dataclasses.replace(robot, actuators=(a,))
    n, nc = len(P), len(robot.cables)
    w_held = np.zeros((n, 6)) if w_held is None else w_held
    W = robot_wrench_matrices(sub, P, np.asarray(state.C))
    w = external_wrench(sub, P) + actuator_wrench(sub, P, state, a) + w_held
    tA = np.asarray(state.tension_A, dtype=float)
    big = 1e9  # the spring's tension is fixed; its own bounds must not bind here
    lo_s, hi_s = np.r_[lo, -big], np.r_[hi, big]
    if nc - 6 == 1:
        seg = feasible_segment(W, w, lo_s, hi_s, (np.array([nc]), tA.reshape(-1, 1)))
        lam = np.where(np.asarray(seg.feasible),
                       0.5 * (np.asarray(seg.lambda_min) + np.asarray(seg.lambda_max)), 0.0)
        T0 = np.asarray(seg.tensions(lam))[:, :nc]
    else:
        ref = np.r_[0.5 * (lo + hi), 0.0]
        T0 = np.array([distribute(W[k], w[k], lo_s, hi_s, {nc: float(tA[k])},
                                  objective="reference", reference=ref).tensions[:nc]
                       for k in range(n)])
    T0 = np.clip(np.nan_to_num(T0, nan=0.0), lo, hi)
    return {"tension_bounds": np.column_stack([lo, hi]), "Tc": T0, "held_wrench": w_held}


def robot_feasibility(robot: Robot | str, poses: Any, state: Any,
                      actuator: str | int | None = None, *, hold: Any = None,
                      actuator_tol: float = FORCE_TOL) -> tuple[np.ndarray, np.ndarray]:
    """Whole-robot tension feasibility of each planned sample (eqs. 2-5, 33-36).

    EE1's equilibrium with every compliant actuator's state at each sample: each spring
    branch's tension ``tA`` fixed (eq. 4), every EE2's rod reaction and EE1's weight as external
    wrench (:func:`cdpr.statics.loaded.loaded_wrenches`), then the exact feasible segment of
    the one free redundancy (:func:`cdpr.tensions.feasible_segment`, batched over the samples),
    or the exact capacity margin (:func:`cdpr.tensions.capacity_margin`) for any other number.

    Parameters
    ----------
    robot
        The whole robot (model, path or example name, e.g. ``"eight_cable"``).
    poses
        EE1's poses, (N, 12) array or Pose objects.
    state
        The planned actuator's equilibria at those poses ((N,) fields: C, D, tension_A,
        tension_D), or a mapping ``{actuator name: equilibria}`` for several actuators planned
        together.
    actuator
        The planned actuator's name or index (default: the only one) when ``state`` is one.
    hold
        The lE [m] the other actuators hold (one value for all of them or a mapping
        ``{name: lE}``); solved in batch at every pose (inverse mode). Required when the robot
        has actuators that are not planned.
    actuator_tol
        The held actuators' residual tolerance [N, m].

    Returns
    -------
    feasible, margin
        (N,) bool and (N,) margin [N] (largest uniform clearance to the tension bounds; negative
        when infeasible, NaN where singular or where a held actuator has no valid equilibrium).

    Raises
    ------
    InvalidInputError
        Unknown actuator names, a ``hold`` missing for an actuator that is not planned, or given
        when every actuator is planned.
    """
    from cdpr.io.examples import load_model
    from cdpr.pose import Pose
    from cdpr.statics.loaded import actuator_states, loaded_wrenches
    from cdpr.tensions.margin import capacity_margin
    from cdpr.tensions.segment import feasible_segment

    robot = load_model(robot)
    names = [a.name for a in robot.actuators]
    if isinstance(state, Mapping):
        unknown = sorted(set(state) - set(names))
        if unknown or not state:
            raise InvalidInputError("state", sorted(state), f"equilibria of actuators among"
                                    f" {names} (unknown: {unknown})")
        planned = dict(state)
    else:
        planned = {robot.actuator(actuator).name: state}
    others = [a for a in robot.actuators if a.name not in planned]
    if others and hold is None:
        raise InvalidInputError("hold", None, f"the lE [m] held by the actuators that are not"
                                f" planned: {[a.name for a in others]}")
    if not others and hold is not None:
        raise InvalidInputError("hold", hold, "None: every actuator is planned")
    rows = poses if isinstance(poses, np.ndarray) else (
        [p.as_vector() for p in poses] if poses and isinstance(poses[0], Pose) else poses)
    P = np.asarray(rows, dtype=float)
    n = len(P)
    held_ok = np.ones(n, bool)
    parts: dict[str, Any] = dict(planned)
    if others:
        sub = dataclasses.replace(robot, actuators=tuple(others))
        st = actuator_states(sub, P, hold, tol=actuator_tol)
        held_ok = st.valid.all(axis=0)
        for j, a in enumerate(others):
            parts[a.name] = st.state(j)
    W, w, tA = loaded_wrenches(robot, P, [parts[nm] for nm in names])
    tmin = np.array([c.tension_min for c in robot.cables]
                    + [float(a.tension_A(a.lA_range[0])) for a in robot.actuators])
    tmax = np.array([c.tension_max for c in robot.cables]
                    + [float(a.tension_A(a.lA_range[1])) for a in robot.actuators])
    idx = np.arange(len(robot.cables), robot.m)
    feas, margin = np.zeros(n, bool), np.full(n, np.nan)
    ok = np.flatnonzero(held_ok & np.all(np.isfinite(W), axis=(1, 2)) & np.all(np.isfinite(tA), 1))
    if ok.size == 0:
        return feas, margin
    if robot.m - 6 - len(names) == 1:
        seg = feasible_segment(W[ok], w[ok], tmin, tmax, (idx, tA[ok]))
        feas[ok], margin[ok] = np.asarray(seg.feasible, bool), np.asarray(seg.margin, float)
    else:
        cap = capacity_margin(W[ok], w[ok], np.broadcast_to(tmin, (ok.size, robot.m)),
                              np.broadcast_to(tmax, (ok.size, robot.m)), idx, tA[ok])
        margin[ok] = cap["margin"]
        tol = DEFAULT_TOL * cap["scale"]  # relative (cdpr.tensions.problem)
        feas[ok] = (~cap["singular"] & ~cap["failed"] & (cap["margin"] >= -tol)
                    & (cap["fixed_clearance"] >= -tol))  # a spring outside its range
    return feas, margin
