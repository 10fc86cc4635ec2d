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

from typing import TYPE_CHECKING, Any

import numpy as np

from cdpr.errors import InvalidInputError
from cdpr.robot import Robot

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


def tension_start(robot: Robot, P: np.ndarray, state: EquilibriumResult, margin: float
                   ) -> dict[str, np.ndarray]:
    """Bounds and initial ordinary-cable tensions for ``keep_feasible`` (segment mid-points).

    Parameters
    ----------
    robot
        The whole robot.
    P
        (N, 12) EE1 poses.
    state
        The actuator's equilibria at those poses.
    margin
        Clearance [N] from every ordinary cable's bounds.

    Returns
    -------
    dict
        ``tension_bounds`` (n_cables, 2) [N] and ``Tc`` (N, n_cables) [N].
    """
    from cdpr.statics.wrench import actuator_wrench, external_wrench, robot_wrench_matrices
    from cdpr.tensions.segment import feasible_segment

    lo = np.array([c.tension_min for c in robot.cables]) + margin
    hi = np.array([c.tension_max for c in robot.cables]) - margin
    if np.any(lo > hi):
        raise InvalidInputError("margin", margin, "a clearance leaving tension_min <= tension_max")
    a = robot.actuator()
    W = robot_wrench_matrices(robot, P, np.asarray(state.C))
    w = external_wrench(robot, P) + actuator_wrench(robot, P, state, a)
    big = 1e9  # the spring's tension is fixed; its own bounds must not bind here
    seg = feasible_segment(W, w, np.r_[lo, -big], np.r_[hi, big],
                           (np.array([robot.m - 1]), np.asarray(state.tension_A).reshape(-1, 1)))
    lam = np.where(np.asarray(seg.feasible),
                   0.5 * (np.asarray(seg.lambda_min) + np.asarray(seg.lambda_max)), 0.0)
    T0 = np.clip(np.asarray(seg.tensions(lam))[:, : len(robot.cables)], lo, hi)
    return {"tension_bounds": np.column_stack([lo, hi]), "Tc": T0}




def robot_feasibility(robot: Robot | str, poses: Any, state: EquilibriumResult,
                      actuator: str | int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Whole-robot tension feasibility of each planned sample (eqs. 2-5, 33-36).

    EE1's equilibrium with the actuator's state of each sample: the spring branch's tension
    ``tA`` fixed (eq. 4), EE2's rod reaction and EE1's weight as external wrench
    (:mod:`cdpr.statics.equilibrium`), and the exact feasible segment of the one free redundancy
    (:func:`cdpr.tensions.feasible_segment`, batched over the samples).

    Parameters
    ----------
    robot
        The whole robot (model, path or example name, e.g. ``"eight_cable"``); its compliant
        actuator must be the planned one.
    poses
        EE1's poses, (N, 12) array or Pose objects.
    state
        The actuator's equilibria at those poses ((N,) fields: C, D, tension_A, tension_D).
    actuator
        The actuator's name or index (default: the only one).

    Returns
    -------
    feasible, margin
        (N,) bool and (N,) margin [N] (largest uniform clearance to the tension bounds; negative
        when infeasible, NaN where singular).

    Raises
    ------
    InvalidInputError
        A robot with more than one remaining redundancy (the segment needs exactly one).
    """
    from cdpr.io.examples import load_model
    from cdpr.statics.wrench import actuator_wrench, external_wrench, robot_wrench_matrices
    from cdpr.tensions.segment import feasible_segment

    robot = load_model(robot)
    a = robot.actuator(actuator)
    if len(robot.actuators) != 1:
        raise InvalidInputError("robot", robot.name, "a robot with one compliant actuator")
    P = np.asarray(poses, dtype=float)
    W = robot_wrench_matrices(robot, P, np.asarray(state.C))
    w = external_wrench(robot, P) + actuator_wrench(robot, P, state, a)
    tmin = np.array([c.tension_min for c in robot.cables] + [float(a.tension_A(a.lA_range[0]))])
    tmax = np.array([c.tension_max for c in robot.cables] + [float(a.tension_A(a.lA_range[1]))])
    tA = np.asarray(state.tension_A, dtype=float).reshape(-1, 1)
    seg = feasible_segment(W, w, tmin, tmax, (np.array([robot.m - 1]), tA))
    return np.asarray(seg.feasible, bool), np.asarray(seg.margin, float)
