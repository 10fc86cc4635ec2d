r"""The check of a trajectory along its path: dynamic wrench, tension feasibility, interference.

At every sample (``q, q_dot, q_ddot`` of :meth:`Trajectory.arrays`):

1. EE1's inverse dynamics (:class:`cdpr.dynamics.platform.PlatformDynamics`,
   ``inverse_euler_function``): the wrench the cables and the actuators must supply,
   :math:`w_{dyn} = M \dot\nu + b - w_g`.
2. Each compliant actuator at its target ``lE``, solved at the sample's pose as in the statics
   (:func:`cdpr.statics.loaded.actuator_states`; a sample where one has no valid equilibrium
   fails with reason ``"actuator"``): its spring column with the fixed tension tau* and EE2's rod
   reaction (eq. 36, :func:`cdpr.statics.loaded.loaded_wrenches`). With ``ee2_inertia``, EE2
   rides on EE1 as a point mass at D: the rod (frictionless) passes on the part of its inertia
   :math:`-m_2 a_D` normal to the rod, :math:`a_D = a + \alpha \times r + \omega \times (\omega
   \times r)`, ``r = D - O'`` (the axial part would change the actuator's own balance, which
   stays quasi-static).
3. The ordinary cables' system :math:`W_c t + w' = 0` with
   :math:`w' = w_{EE2} + W_A \tau^* - w_{dyn}` (the statics' ``w_ext`` replaced by the dynamic
   wrench), reduced to the motion pattern, and its capacity margin
   (:func:`cdpr.tensions.wrench_set.wrench_feasible`, the maps' exact batched margin): a
   sample with a margin below ``-tol`` fails with reason ``"tension"``.
4. The interference criteria of :mod:`cdpr.workspace` (default: cable-cable with diameter 0, and
   the robot's obstacles if it has any); a failing sample gets the criterion's name.

The result names the first failing time and its reason.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from cdpr import cache
from cdpr.actuator.core import FORCE_TOL
from cdpr.dynamics.ee2 import ee2_inertia_function
from cdpr.dynamics.platform import PlatformDynamics
from cdpr.errors import InvalidInputError
from cdpr.robot import Robot
from cdpr.statics.loaded import actuator_states, loaded_wrenches, ordinary_system
from cdpr.statics.wrench import external_wrench, reduce_to_pattern
from cdpr.tensions.inputs import DEFAULT_TOL
from cdpr.tensions.wrench_set import wrench_feasible
from cdpr.trajectory.core import Trajectory, TrajectorySample
from cdpr.workspace.criteria import CableInterference, check_criteria, with_lE
from cdpr.workspace.obstacles import ObstacleInterference

__all__ = ["TrajectoryCheck", "check_trajectory", "dynamic_wrench"]


@dataclass(frozen=True, eq=False)
class TrajectoryCheck:
    """Per-sample answers of :func:`check_trajectory` (n samples).

    Attributes
    ----------
    sample
        The :class:`~cdpr.trajectory.core.TrajectorySample` checked.
    wrench
        (n, 6) the wrench the ordinary cables must supply, ``-w'`` [N, N m] (in {F}, about O').
    dynamic_wrench
        (n, 6) EE1's inverse dynamics ``M nu_dot + b - w_g`` [N, N m].
    tension_margin
        (n,) capacity margin [N] of the ordinary cables (NaN where not computed: an actuator
        without equilibrium, or a wrench outside the cables' span).
    actuator_valid
        (n,) bool: every actuator has a valid equilibrium (True without actuators).
    interference
        ``{criterion name: (n,) bool}``: True where the sample passes.
    clearance
        ``{criterion name: (n,) [m]}``: the smallest distance less the criterion's own bound
        (cable-cable: less the diameter; obstacles: less the clearance), where it has one.
    reason
        (n,) str: ``""`` (passes), ``"actuator"``, ``"tension"`` or the first failing
        criterion's name.
    """

    sample: TrajectorySample
    wrench: np.ndarray
    dynamic_wrench: np.ndarray
    tension_margin: np.ndarray
    actuator_valid: np.ndarray
    interference: dict[str, np.ndarray]
    clearance: dict[str, np.ndarray]
    reason: np.ndarray

    @property
    def ok(self) -> np.ndarray:
        """(n,) bool: the sample passes every check."""
        return self.reason == ""

    @property
    def passed(self) -> bool:
        """Every sample passes."""
        return bool(np.all(self.ok))

    @property
    def first_failure(self) -> tuple[float, str] | None:
        """``(time [s], reason)`` of the first failing sample, or None."""
        bad = np.flatnonzero(~self.ok)
        return None if bad.size == 0 else (float(self.sample.t[bad[0]]), str(self.reason[bad[0]]))

    def summary(self) -> dict[str, Any]:
        """A JSON-ready summary: verdict, first failure, smallest margins, sample count."""
        first = self.first_failure
        finite = self.tension_margin[np.isfinite(self.tension_margin)]
        return {
            "passed": self.passed,
            "samples": len(self.reason),
            "first_failure": None if first is None else {"time": first[0], "reason": first[1]},
            "failing_samples": int(np.count_nonzero(~self.ok)),
            "min_tension_margin": float(finite.min()) if finite.size else None,
            "min_clearance": {k: float(np.nanmin(v)) for k, v in self.clearance.items()},
            "max_dynamic_force": float(np.abs(self.dynamic_wrench[:, :3]).max()),
        }


def dynamic_wrench(robot: Robot, sample: TrajectorySample) -> tuple[np.ndarray, np.ndarray,
                                                                     np.ndarray]:
    """EE1's inverse dynamics at the samples: ``w`` (n, 6) [N, N m], ``nu`` and ``nu_dot`` (n, 6).

    :class:`cdpr.dynamics.platform.PlatformDynamics`'s ``inverse_euler_function`` (built once per
    robot content, in :mod:`cdpr.cache`) evaluated on every sample at once.
    """
    n = len(sample.t)
    if n == 0:
        return np.zeros((0, 6)), np.zeros((0, 6)), np.zeros((0, 6))
    f = cache.cached(("trajectory.platform", robot.fingerprint),
                     lambda: PlatformDynamics(robot).inverse_euler_function)
    w, nu, nud = (np.asarray(x, dtype=float).T for x in f(sample.q.T, sample.q_dot.T,
                                                          sample.q_ddot.T))
    return w, nu, nud


def _ee2_inertia(robot: Robot, P: np.ndarray, states: Any, nu: np.ndarray,
                 nud: np.ndarray) -> np.ndarray:
    """(n, 6) the rod's share (normal to it) of EE2's inertia -m2 a_D, as a wrench about O'.

    :func:`cdpr.dynamics.ee2.ee2_inertia_function` of each actuator mapped over the samples.
    """
    out = np.zeros((len(P), 6))
    if len(P) == 0:
        return out
    for j, a in enumerate(robot.actuators):
        f = ee2_inertia_function(a).map(len(P))
        out += np.asarray(f(P[:, 3:12].T, (states.D[j] - P[:, :3]).T, nu.T, nud.T)).T
    return out


def _default_criteria(robot: Robot) -> tuple[Any, ...]:
    crit: list[Any] = [CableInterference(0.0)] if len(robot.cables) >= 2 else []
    if robot.obstacles:
        crit.append(ObstacleInterference())
    return tuple(crit)


def _clearance(robot: Robot, P: np.ndarray, c: Any) -> np.ndarray | None:
    if isinstance(c, CableInterference) and len(robot.cables) >= 2:
        return c.distances(robot, P).min(axis=(1, 2)) - c.diameter
    if isinstance(c, ObstacleInterference) and c.cables:
        return c.cable_distances(robot, P).min(axis=(1, 2)) - c.clearance
    return None


def check_trajectory(robot: Robot, trajectory: Trajectory, *, lE: Any = None,
                     time_step: float | None = None, criteria: Any = None,
                     ee2_inertia: bool = True, tol: float = DEFAULT_TOL,
                     actuator_tol: float = FORCE_TOL) -> TrajectoryCheck:
    """Check a trajectory of EE1 sample by sample (see the module's docstring).

    Parameters
    ----------
    robot
        The robot.
    trajectory
        EE1's :class:`~cdpr.trajectory.core.Trajectory`.
    lE
        Robots with compliant actuators: EE2's target on each rod [m] (one value for all, a
        sequence in model order, or ``{name: lE}``; each a number or one per sample).
    time_step
        Sample period [s] (default the trajectory's).
    criteria
        Interference criteria of :mod:`cdpr.workspace` (objects with ``name`` and
        ``evaluate``); None: cable-cable (diameter 0) and the robot's obstacles; ``()``: none.
    ee2_inertia
        Add the rod's share of EE2's inertia (False: the statics' EE2 reaction only).
    tol
        Feasibility tolerance on the capacity margin [N].
    actuator_tol
        The actuators' residual tolerance [N, m].

    Returns
    -------
    TrajectoryCheck

    Raises
    ------
    InvalidInputError
        Not a robot or a trajectory, bad criteria, no ``lE`` on a robot with actuators.
    """
    if not isinstance(robot, Robot):
        raise InvalidInputError("robot", robot, "a cdpr.Robot")
    if not isinstance(trajectory, Trajectory):
        raise InvalidInputError("trajectory", trajectory, "a cdpr.trajectory.Trajectory")
    if not robot.cables:
        raise InvalidInputError("robot", robot.name, "a robot with ordinary cables")
    if robot.actuators and lE is None:
        raise InvalidInputError("lE", None, "each compliant actuator's target lE [m] on"
                                f" {robot.name!r}")
    crit = _default_criteria(robot) if criteria is None else check_criteria(criteria)
    crit = with_lE(crit, lE if robot.actuators else None)
    s = trajectory.arrays(time_step)
    P = s.poses
    n = len(P)
    w_dyn, nu, nud = dynamic_wrench(robot, s)
    valid = np.ones(n, bool)
    margin = np.full(n, np.nan)
    wrench = np.full((n, 6), np.nan)
    rows = np.arange(n)
    if robot.actuators:
        states = actuator_states(robot, P, lE, tol=actuator_tol)
        valid = states.valid.all(axis=0)
        rows = np.flatnonzero(valid)
        states = states.subset(rows)
    if rows.size:
        Pr = P[rows]
        W, w, tA = loaded_wrenches(robot, Pr, states if robot.actuators else None)
        # EE1's weight is in w_dyn (the passive springs' pull stays in w)
        w = w - external_wrench(robot, Pr, check=False, springs=False) - w_dyn[rows]
        if robot.actuators and ee2_inertia:
            w = w + _ee2_inertia(robot, Pr, states, nu[rows], nud[rows])
        Wc, wc = ordinary_system(robot, W, w, tA)
        wrench[rows] = -wc
        Wc, wc = reduce_to_pattern(robot, Pr, Wc, wc)
        lo = np.array([c.tension_min for c in robot.cables])
        hi = np.array([c.tension_max for c in robot.cables])
        margin[rows] = wrench_feasible(Wc, wc, lo, hi, tol=tol)["margin"]
    reason = np.where(valid, "", "actuator").astype(object)
    reason[(reason == "") & ~(margin >= -tol)] = "tension"
    passes, clear = {}, {}
    for c in crit:
        ok = np.asarray(c.evaluate(robot, P), bool)
        passes[c.name] = ok
        cl = _clearance(robot, P, c)
        if cl is not None:
            clear[c.name] = cl
        reason[(reason == "") & ~ok] = c.name
    return TrajectoryCheck(s, wrench, w_dyn, margin, valid, passes, clear,
                           reason.astype(str))
