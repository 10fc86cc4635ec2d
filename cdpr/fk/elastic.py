r"""Elasto-geometric forward kinematics: EE1's pose and every tension from unstretched lengths.

Given each ordinary cable's unstretched length :math:`L_{0,i}` (its winch) and the compliant
actuator's winch length :math:`l_{B0}`, the unknowns are EE1's pose, the ordinary cables'
tensions :math:`t_i` and the actuator's state :math:`[C, l_E, t_B, t_D, l_A]` (EE1, node C and
EE2 together). The square system is

- per ordinary cable, its elastic law (eq. 32): :math:`\lVert a_i - O' - R b_i\rVert -
  L_{0,i}(1 + t_i/EA_i) = 0` (the length is :func:`cdpr.kinematics.cable_kinematics`'s);
- each compliant actuator's 7 equations, exactly :meth:`cdpr.actuator.model.ActuatorModel.residual`
  at the full state ``[C, lE, tB, tD, lA, lB0]`` (not rewritten here);
- EE1's wrench balance (eqs. 33-36): :func:`cdpr.statics.balance.loaded_balance_function`
  (every spring branch at its tension, every EE2's reaction at D, EE1's weight); without an actuator
  :math:`W t + w_{EE1} = 0`.

A reduced motion pattern (:data:`cdpr.robot.MOTION_PATTERNS`) is honoured as in
:func:`cdpr.fk.rigid.rigid_fk`: only the pattern's pose coordinates are unknowns
(:func:`cdpr.fk.common.pattern_pose_symbols`), the fixed ones are the model pose's
(:func:`cdpr.fk.rigid.on_pattern`), and EE1's balance keeps the pattern's n wrench rows ``S w``
(:func:`cdpr.kinematics.motion_selection`; the joint or the plane takes the rest), so the system
stays square.

It is solved by damped Gauss-Newton (:func:`cdpr.fk.common.solve_least_squares`) from starts
built with the rigid forward kinematics (lengths = unstretched lengths) from each of the rigid
FK's default starts, the least-squares tensions at that pose and the actuator's prediction there,
until one gives an equilibrium where every cable pulls (the elastic system may have several
solutions, e.g. a platform flipped above a suspended robot's anchors with pushing cables). These
starts suit cables that stretch by a few per cent; with soft cables under a heavy platform pass
``start`` near the answer.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from cdpr import cache
from cdpr.actuator.results import EquilibriumResult
from cdpr.checks import scalar
from cdpr.errors import (
    CdprError,
    ConvergenceError,
    InvalidInputError,
    SingularGeometryError,
    UnreachableError,
)
from cdpr.fk.common import Iteration, pattern_pose_symbols, solve_least_squares
from cdpr.fk.rigid import default_starts, on_pattern, rigid_fk
from cdpr.kinematics import gravity_wrench, motion_selection, robot_kinematics
from cdpr.passive_wrench import spring_wrenches
from cdpr.pose import Pose
from cdpr.robot import Robot
from cdpr.statics.balance import loaded_balance_function
from cdpr.statics.loaded import actuator_solvers, per_actuator
from cdpr.statics.sag_terms import straight_only
from cdpr.statics.stiffness import elastic_equations

__all__ = ["ElasticFK", "elastic_fk"]


@dataclass(frozen=True)
class ElasticFK:
    """Pose, tensions and the actuator's state from unstretched lengths.

    Attributes
    ----------
    pose
        EE1's pose.
    tensions
        Ordinary cables' tensions [N], model order.
    lengths
        Their stretched lengths at the pose [m].
    actuator
        ``[C_x, C_y, C_z, lE, tB, tD, lA]`` [m, N] of each compliant actuator, stacked in
        model order (7 k; empty without one).
    residual
        Every equation's residual at the solution: elastic laws [m], the actuator's 7
        (:data:`cdpr.actuator.model.EQUATIONS`), EE1's balance [N, N m].
    iterations
        Gauss-Newton iterations taken.
    """

    pose: Pose
    tensions: np.ndarray
    lengths: np.ndarray
    actuator: np.ndarray
    residual: np.ndarray
    iterations: int

    @property
    def max_residual(self) -> float:
        """Largest absolute residual (mixed units: m and N)."""
        return float(np.abs(self.residual).max())


def _function(robot: Robot) -> ca.Function:
    """The residual and its Jacobian: :func:`cdpr.statics.stiffness.elastic_equations`."""
    z, Rk, O, R = pattern_pose_symbols(robot)  # only the motion pattern's coordinates move
    nc, na = len(robot.cables), len(robot.actuators)
    t = ca.SX.sym("t", nc)
    x = ca.SX.sym("x", 7 * na)
    L0 = ca.SX.sym("L0", nc + na)  # the cables' then the winch's unstretched lengths
    zz = ca.vertcat(z, t, x)
    r = elastic_equations(robot, O, R, t, x, L0)
    if robot.motion_pattern != "3R3T":  # the joint takes the rest: EE1's balance rows S w
        # S(R) = S(I) diag(I, R^T) (cdpr.kinematics.motion_selection; R only enters 2R3T's)
        T = ca.diagcat(ca.DM.eye(3), R.T) if robot.motion_pattern == "2R3T" else ca.DM.eye(6)
        S = ca.mtimes(ca.DM(motion_selection(robot.motion_pattern)), T)
        r = ca.vertcat(r[:-6], ca.mtimes(S, r[-6:]))
    return ca.Function("elastic_fk", [zz, Rk, L0], [r, ca.jacobian(r, zz)])


def _cached(robot: Robot) -> ca.Function:
    """The residual Function of ``robot``, built once per robot content (cdpr.cache)."""
    return cache.cached(("fk.elastic", robot.fingerprint), lambda: _function(robot))


def _start(robot: Robot, L0: np.ndarray, lB0: list[float], start: Pose
           ) -> tuple[np.ndarray, np.ndarray]:
    """Tensions (least squares) and the actuators' predicted states at the start pose."""
    nc = len(robot.cables)
    x = np.zeros(0)
    w = gravity_wrench(robot.platform.mass, robot.platform.center_of_mass, start, robot.gravity)
    if robot.springs:  # their known pull at the start (the balance below holds it too)
        w = w + spring_wrenches(robot, start.as_vector()[None])[0]
    if robot.actuators:
        parts = []
        for solver, v in zip(actuator_solvers(robot), lB0, strict=True):
            st: EquilibriumResult = solver.predict(v, pose=start, strict=False)
            parts.append([*np.ravel(st.C), st.lE, st.tension_B, st.tension_D, st.lA])
        x = np.array(parts, dtype=float).ravel()
        balance = cache.cached(("fk.elastic.balance", robot.fingerprint),
                               lambda: loaded_balance_function(robot))
        w = np.asarray(balance(x, start.as_vector(), np.zeros(nc)), dtype=float).ravel()
    W = robot_kinematics(robot, start).W
    t = -np.linalg.lstsq(W, w, rcond=None)[0] if nc else np.zeros(0)
    return t, x


def _start_poses(robot: Robot, L0: np.ndarray, start: Pose | None) -> Iterator[Pose]:
    """The given start, then the rigid FK of the unstretched lengths from each default start."""
    nc = len(robot.cables)
    if start is not None:
        yield on_pattern(robot, start)
    if nc < robot.n:
        if start is None:
            yield robot.pose
        return
    idx = list(range(nc))
    for _, pose in default_starts(robot, idx, L0):
        try:  # the rigid pose nearest this start (no exact pose: the lengths are unstretched)
            yield rigid_fk(robot, L0, start=pose, reach_tol=1e3).pose
        except CdprError:
            continue


def elastic_fk(
    robot: Robot,
    unstretched: Any,
    lB0: float | None = None,
    *,
    start: Pose | None = None,
    tol: float = 1e-11,
    reach_tol: float = 1e-7,
    max_iter: int = 200,
) -> ElasticFK:
    """EE1's pose, the tensions and the actuator's state from unstretched lengths and EA.

    Parameters
    ----------
    robot
        The robot: its ordinary cables (EA from the model) and its compliant actuators.
    unstretched
        Unstretched length of every ordinary cable [m], model order.
    lB0
        The compliant actuators' winch lengths [m] (required when the robot has any): one value
        for all, a sequence in model order or a mapping ``{name: lB0}``.
    start
        Start pose, tried first; then the rigid forward kinematics of the unstretched lengths
        from each of :func:`cdpr.fk.rigid.default_starts`, until one start reaches an
        equilibrium where every ordinary cable pulls (the elastic system may also have
        equilibria with pushing cables, e.g. a platform flipped above suspended anchors; one is
        returned only when no start gives a pulling one).
    tol
        Residual tolerance of the iteration [N]: the length equations are weighted by their
        stiffness (EA / L0, eq. 32; kA for the spring branch) so every row is a force.
    reach_tol
        Largest residual accepted as an equilibrium (unweighted: m for lengths, N for forces).
    max_iter
        Iteration limit.

    Returns
    -------
    ElasticFK
        With a reduced motion pattern, the pose's fixed coordinates are the model pose's and
        ``residual`` ends with the pattern's n balance rows.
        Tensions may come out negative when no start gives an equilibrium with every cable
        pulling: a cable that would have to push is reported, not hidden (check ``tensions``).

    Raises
    ------
    InvalidInputError
        Bad lengths, a missing or superfluous ``lB0``, or one with the wrong number of values
        or unknown actuator names; a robot with catenary cables (named: see
        :func:`cdpr.fk.sagging.sagging_fk`).
    SingularGeometryError
        If the equations do not determine the pattern's coordinates (rank-deficient Jacobian).
    UnreachableError
        ``limit="lengths"``: no equilibrium has these lengths; ``value`` is the residual.
    """
    straight_only(robot, "cdpr.fk.sagging_fk")
    nc, na = len(robot.cables), len(robot.actuators)
    L0 = np.asarray(unstretched, dtype=float) if np.ndim(unstretched) == 1 else None
    if L0 is None or L0.shape != (nc,) or not np.all(np.isfinite(L0)) or np.any(L0 <= 0):
        raise InvalidInputError("unstretched", unstretched,
                                f"{nc} finite lengths > 0 [m], one per ordinary cable")
    if na and lB0 is None:
        raise InvalidInputError("lB0", lB0, "the compliant actuators' winch lengths [m]")
    if not na and lB0 is not None:
        raise InvalidInputError("lB0", lB0, "None: the robot has no compliant actuator")
    winch = [scalar("lB0", v, "m", low=0.0, strict=True)
             for v in per_actuator("lB0", lB0, robot)] if na else []
    if start is not None and not isinstance(start, Pose):
        raise InvalidInputError("start", start, "a cdpr.Pose or None")
    params = np.concatenate([L0, winch])
    # rows as forces [N]: elastic laws times their stiffness EA / L0 (eq. 32)
    scale = [c.EA / L for c, L in zip(robot.cables, L0, strict=True)]
    for a, v in zip(robot.actuators, winch, strict=True):
        scale += [1.0, 1.0, 1.0, a.EA_B / v, a.EA_D / a.lD0, a.kA, 1.0]
    scale += [1.0] * robot.n
    best, pushing = float("inf"), None
    fixed = 6 - robot.n  # the pattern's fixed pose directions: zero Jacobian columns
    rank: list[tuple[int, int]] = []  # (rank, columns) of a rank-deficient stop
    for pose0 in _start_poses(robot, L0, start):
        t0, x0 = _start(robot, L0, winch, pose0)
        rank.clear()
        try:
            it, r, n = solve_least_squares(
                _cached(robot), Iteration(pose0.position, pose0.rotation, np.concatenate([t0, x0])),
                params, tol=tol, max_iter=max_iter, scale=np.array(scale),
                on_rank=(lambda got, cols: rank.append((got, cols))) if fixed else None)
        except ConvergenceError:
            continue
        worst = float(np.abs(r).max())
        if worst > reach_tol:
            best = min(best, worst)
            continue
        if rank and rank[0][0] < rank[0][1] - fixed:
            raise SingularGeometryError(
                f"elasto-geometric forward kinematics: the Jacobian has rank {rank[0][0]} <"
                f" {rank[0][1] - fixed} at the solution: the unstretched lengths do not determine"
                f" EE1's {robot.n} degrees of freedom (motion pattern {robot.motion_pattern})")
        pose = on_pattern(robot, it.pose())
        fk = ElasticFK(pose, it.rest[:nc].copy(), robot_kinematics(robot, pose).lengths,
                       it.rest[nc:].copy(), r, n)
        if np.all(fk.tensions >= 0.0):
            return fk
        pushing = pushing or fk  # an equilibrium where a cable pushes: kept if no start pulls
    if pushing is not None:
        return pushing
    raise UnreachableError(
        f"elasto-geometric forward kinematics: no equilibrium has these lengths: the best"
        f" state found leaves a residual of {best:.3g} (m / N; tolerance {reach_tol:g})",
        limit="lengths", value=best)
