"""Rigid forward kinematics: EE1's pose from measured cable lengths (all cables or a subset).

The lengths are the inverse kinematics of :func:`cdpr.kinematics.cable_kinematics` (the same
CasADi expression, straight cables, no stretch, swivel pulleys included where modelled).
The pose solves the least-squares problem
``min sum_i (L_i(pose) - L_i^meas)^2`` by Levenberg-Marquardt from a good start: the given pose,
or the model's nominal rotation with the position from the linearised sphere intersection
(``|a_i - R b_i - O'|^2 = L_i^2`` differenced pairwise, linear in O').
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from cdpr import cache
from cdpr.errors import InvalidInputError, SingularGeometryError, UnreachableError
from cdpr.fk.common import Iteration, pose_symbols, solve_least_squares
from cdpr.kinematics import cable_kinematics
from cdpr.pose import Pose
from cdpr.robot import Robot

__all__ = ["RigidFK", "rigid_fk", "select_cables"]


@dataclass(frozen=True)
class RigidFK:
    """A pose found from cable lengths.

    Attributes
    ----------
    pose
        EE1's pose.
    cables
        Names of the cables used, in the order of ``lengths``.
    lengths
        The measured lengths [m].
    residual
        ``L(pose) - lengths`` [m] per cable.
    iterations
        Gauss-Newton iterations taken.
    """

    pose: Pose
    cables: tuple[str, ...]
    lengths: np.ndarray
    residual: np.ndarray
    iterations: int

    @property
    def max_residual(self) -> float:
        """``|L(pose) - lengths|_inf`` [m]."""
        return float(np.abs(self.residual).max())


def select_cables(robot: Robot, cables: Sequence[str | int] | None) -> list[int]:
    """Indices of the ordinary cables named (or indexed) in ``cables`` (default: all).

    Raises
    ------
    InvalidInputError
        For an unknown or repeated name or index.
    """
    if cables is None:
        return list(range(len(robot.cables)))
    names = [c.name for c in robot.cables]
    out: list[int] = []
    for c in cables:
        if isinstance(c, (int, np.integer)) and not isinstance(c, bool) and 0 <= c < len(names):
            i = int(c)
        elif isinstance(c, str) and c in names:
            i = names.index(c)
        else:
            raise InvalidInputError("cables", list(cables), f"names or indices among {names}")
        if i in out:
            raise InvalidInputError("cables", list(cables), "each cable at most once")
        out.append(i)
    return out


def _function(robot: Robot, idx: tuple[int, ...]) -> ca.Function:
    z, Rk, O, R = pose_symbols()
    L = ca.SX.sym("L", len(idx))
    cables = [robot.cables[i] for i in idx]
    lengths = [cable_kinematics(ca.DM(c.anchor), ca.DM(c.attachment), O, R, c.pulley)[1]
               for c in cables]  # with the swivel pulleys' exit points and arcs
    r = ca.vertcat(*lengths) - L
    return ca.Function("rigid_fk", [z, Rk, L], [r, ca.jacobian(r, z)])


def _cached(robot: Robot, idx: tuple[int, ...]) -> ca.Function:
    """The residual Function of the cables ``idx``, built once per robot content (cdpr.cache)."""
    return cache.cached(("fk.rigid", robot.fingerprint, idx), lambda: _function(robot, idx))


def start_position(robot: Robot, idx: Sequence[int], lengths: np.ndarray,
                   rotation: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """O' from the pairwise-differenced spheres at a fixed rotation [m] (``fallback`` if singular).

    With ``c_i = a_i - R b_i``: ``|c_i - O'|^2 = L_i^2``; subtracting the first sphere gives
    ``2 (c_i - c_0) . O' = |c_i|^2 - |c_0|^2 - L_i^2 + L_0^2``, linear least squares in O'.
    """
    c = np.array([robot.cables[i].anchor - rotation @ robot.cables[i].attachment for i in idx])
    if len(c) < 4:
        return fallback
    M = 2 * (c[1:] - c[0])
    rhs = (c[1:] ** 2).sum(1) - c[0] @ c[0] - lengths[1:] ** 2 + lengths[0] ** 2
    if np.linalg.matrix_rank(M) < 3:
        return fallback
    return np.linalg.lstsq(M, rhs, rcond=None)[0]


def rigid_fk(
    robot: Robot,
    lengths: Any,
    *,
    cables: Sequence[str | int] | None = None,
    start: Pose | None = None,
    tol: float = 1e-12,
    reach_tol: float = 1e-7,
    max_iter: int = 100,
) -> RigidFK:
    """EE1's pose from straight-line cable lengths (rigid forward kinematics).

    Parameters
    ----------
    robot
        The robot (its ordinary cables; compliant actuators are not used).
    lengths
        Measured lengths [m], one per selected cable, in the order of ``cables``.
    cables
        Names or indices of the cables measured (default: all, model order). At least 6.
    start
        Start pose (default: the model's rotation, position from the linearised spheres). The
        lengths of a CDPR may have several poses (assembly modes): the one nearest the start is
        found.
    tol
        Residual tolerance of the iteration [m].
    reach_tol
        Largest residual [m] accepted as "these lengths are reached".
    max_iter
        Iteration limit.

    Returns
    -------
    RigidFK

    Raises
    ------
    InvalidInputError
        Bad ``lengths`` (not finite, not > 0, wrong count), bad ``cables``, or fewer than 6 cables
        (the pose is then not determined).
    SingularGeometryError
        If the selected cables do not determine the pose at the solution (rank-deficient).
    UnreachableError
        ``limit="lengths"``: no pose has these lengths; ``value`` is the best residual [m].
    """
    idx = select_cables(robot, cables)
    names = tuple(robot.cables[i].name for i in idx)
    if len(idx) < 6:
        raise InvalidInputError("cables", list(names), "at least 6 cables: fewer leave the pose of"
                                " EE1 (6 degrees of freedom) ambiguous")
    L = np.asarray(lengths, dtype=float) if np.ndim(lengths) == 1 else None
    if L is None or L.shape != (len(idx),) or not np.all(np.isfinite(L)) or np.any(L <= 0):
        raise InvalidInputError("lengths", lengths, f"{len(idx)} finite lengths > 0 [m], one per"
                                f" cable of {list(names)}")
    for key, val in (("tol", tol), ("reach_tol", reach_tol)):
        if not (isinstance(val, (int, float)) and np.isfinite(val) and val > 0):
            raise InvalidInputError(key, val, "a finite tolerance > 0 [m]")
    if start is None:
        R0 = robot.pose.rotation
        start = Pose(start_position(robot, idx, L, R0, robot.pose.position), R0)
    elif not isinstance(start, Pose):
        raise InvalidInputError("start", start, "a cdpr.Pose or None")
    fun = _cached(robot, tuple(idx))

    def rank_error(rank: int, cols: int) -> None:
        raise SingularGeometryError(
            f"rigid forward kinematics: the cables {list(names)} determine only {rank} of EE1's"
            f" {cols} degrees of freedom at the solution: the pose is ambiguous")

    it, r, n = solve_least_squares(fun, Iteration(start.position, start.rotation, np.zeros(0)),
                                   L, tol=tol, max_iter=max_iter, on_rank=rank_error)
    worst = float(np.abs(r).max())
    if worst > reach_tol:
        raise UnreachableError(
            f"rigid forward kinematics: no pose of EE1 has these lengths: the best pose found"
            f" leaves a residual of {worst:.3g} m (cables {list(names)}; tolerance"
            f" {reach_tol:g} m)", limit="lengths", value=worst)
    return RigidFK(it.pose(), names, L, r, n)
