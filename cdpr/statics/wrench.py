r"""Wrenches on EE1, vectorised over poses: cables, EE1's weight and EE2's push through the rod.

Sign convention of :mod:`cdpr.kinematics`: unit vectors ``u`` from EE1 towards where a cable
pulls, moments about O', and EE1's static equilibrium

.. math:: W t + w_{ext} + \sum_j w_{EE2,j} = 0 \qquad (eqs. 2, 33)

where ``W`` (:func:`robot_wrench_matrices`) holds the ordinary cables' columns followed by one
column per compliant actuator for its spring branch, pulling EE1 at A towards C (tension
``tA = tau*``, fixed by eq. 4); ``w_ext`` (:func:`external_wrench`) is EE1's weight (eq. 34);
``w_EE2`` (:func:`actuator_wrench`) is the force EE2 exerts on EE1 through the rod (eq. 36).

EE2 slides on the rod without friction: its equilibrium is
``tD u_DC + m_2 g + N_rod = 0`` with the rod's reaction ``N_rod`` perpendicular to the rod
(eqs. 35-39), so EE2 pushes on EE1 with ``-N_rod = tD u_DC + m_2 g`` applied at D. The plain cable
C-D therefore does not appear as a column: its pull reaches EE1 only through EE2 and the rod.

The building blocks are vectorised over N poses, given as an (N, 12) array
``[O'(3), R(9, column-major)]`` (:meth:`cdpr.robot.Pose.as_vector`) or a list of
:class:`~cdpr.robot.Pose`; :func:`cdpr.statics.equilibrium.solve_robot` solves one pose end to end.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import casadi as ca
import numpy as np

from cdpr.actuator.results import EquilibriumResult
from cdpr.errors import InvalidInputError
from cdpr.kinematics import motion_selection, pulley_exit
from cdpr.passive_wrench import spring_wrenches
from cdpr.pose import Pose
from cdpr.robot import CompliantActuator, Robot
from cdpr.statics.sag_terms import straight_only

__all__ = [
    "actuator_wrench",
    "ee2_force",
    "ee2_wrench",
    "external_wrench",
    "point_wrench",
    "pose_array",
    "reduce_to_pattern",
    "robot_wrench_matrices",
]


# --------------------------------------------------------------------------------------------
# Inputs


def pose_array(poses: Any, check: bool = True) -> np.ndarray:
    """Poses as an (N, 12) array ``[O'(3), R(9, column-major)]`` [m, -].

    Parameters
    ----------
    poses
        One :class:`~cdpr.robot.Pose`, a sequence of them, a (12,) vector or an (N, 12) array.
    check
        Check an array's entries (finite, proper rotations). False skips the checks for an
        (N, 12) float array known to be valid (e.g. the poses of a
        :class:`~cdpr.workspace.grid.PoseGrid`, whose rotations were checked when it was built).

    Returns
    -------
    numpy.ndarray
        (N, 12) float array (N = 1 for a single pose).

    Raises
    ------
    InvalidInputError
        If an entry is not finite, the shape is wrong, or a rotation is not proper orthonormal
        (to 1e-9, as :class:`~cdpr.robot.Pose`).
    """
    if not check and type(poses) is np.ndarray and poses.ndim == 2 and poses.shape[1] == 12:
        return poses
    if isinstance(poses, Pose):
        return poses.as_vector()[None, :]
    if isinstance(poses, Sequence) and poses and all(isinstance(p, Pose) for p in poses):
        return np.array([p.as_vector() for p in poses])
    try:
        arr = np.array(poses, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError("poses", poses, "Pose objects or an (N, 12) array") from None
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != 12 or arr.shape[0] == 0:
        raise InvalidInputError("poses", getattr(arr, "shape", poses),
                                "Pose objects or an (N, 12) array [O'(3) m, R(9, column-major)]")
    if not np.all(np.isfinite(arr)):
        bad = int(np.flatnonzero(~np.all(np.isfinite(arr), axis=1))[0])
        raise InvalidInputError("poses", arr[bad].tolist(), "finite poses (no NaN / inf)"
                                f" (pose {bad})")
    R = _rotations(arr)
    err = np.abs(R.transpose(0, 2, 1) @ R - np.eye(3)).max(axis=(1, 2))
    bad_R = (err > 1e-9) | (np.linalg.det(R) < 0)
    if np.any(bad_R):
        bad = int(np.flatnonzero(bad_R)[0])
        raise InvalidInputError("poses", arr[bad].tolist(),
                                f"proper rotation matrices (pose {bad} is not)")
    return arr


def _rotations(P: np.ndarray) -> np.ndarray:
    """(N, 3, 3) rotations from (N, 12) pose vectors (column-major R)."""
    return P[:, 3:12].reshape(-1, 3, 3).transpose(0, 2, 1)


def _points(name: str, value: Any, n: int) -> np.ndarray:
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError(name, value, f"points of shape ({n}, 3) [m]") from None
    if a.shape == (3,):
        a = np.broadcast_to(a, (n, 3))
    if a.shape != (n, 3) or not np.all(np.isfinite(a)):
        raise InvalidInputError(name, getattr(a, "shape", value),
                                f"finite points of shape ({n}, 3) or (3,) [m]")
    return a


def _values(name: str, value: Any, n: int, unit: str) -> np.ndarray:
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError(name, value, f"values of shape ({n},) [{unit}]") from None
    if a.shape == ():
        a = np.broadcast_to(a, (n,))
    if a.shape != (n,) or not np.all(np.isfinite(a)):
        raise InvalidInputError(name, getattr(a, "shape", value),
                                f"finite values of shape ({n},) or a scalar [{unit}]")
    return a


def robot_actuator(robot: Robot, actuator: str | int | CompliantActuator | None) -> CompliantActuator:
    """The actuator given by name, index or itself (the robot's only one for None)."""
    if isinstance(actuator, CompliantActuator):
        if not any(actuator is a or actuator == a for a in robot.actuators):
            raise InvalidInputError("actuator", actuator.name,
                                    f"one of {[a.name for a in robot.actuators]}")
        return actuator
    return robot.actuator(actuator)


def point_wrench(point: Any, origin: Any, force: Any) -> Any:
    """Wrench ``[f; (p - O') x f]`` of a force [N] at a point [m], moment about ``origin`` [N m].

    numpy (N, 3) arrays give (N, 6); CasADi 3-vectors give a 6-vector (the planner's balance).
    """
    if any(isinstance(x, (ca.SX, ca.MX, ca.DM)) for x in (point, origin, force)):
        return ca.vertcat(force, ca.cross(point - origin, force))
    return np.concatenate([force, np.cross(point - origin, force)], axis=-1)


def ee2_force(tD: Any, C: Any, D: Any, mass_EE2: float, gravity: Any) -> Any:
    """Force of EE2 on EE1 through the rod [N] (eq. 36): ``tD (C - D)/|C - D| + m_2 g``.

    EE2 is in equilibrium on the frictionless rod under the plain cable and its weight, so the rod
    passes that force on to EE1. numpy: ``tD`` (N,), ``C``, ``D`` (N, 3) [m] give (N, 3); CasADi
    symbols give a 3-vector.
    """
    if any(isinstance(x, (ca.SX, ca.MX, ca.DM)) for x in (tD, C, D)):
        return tD * (C - D) / ca.norm_2(C - D) + mass_EE2 * ca.DM(gravity)
    CD = C - D
    return (np.asarray(tD)[..., None] * CD / np.linalg.norm(CD, axis=-1, keepdims=True)
            + mass_EE2 * np.asarray(gravity))


# --------------------------------------------------------------------------------------------
# Vectorised building blocks


def actuator_wrench(
    robot: Robot,
    poses: Any,
    state: EquilibriumResult,
    actuator: str | int | CompliantActuator | None = None,
    *,
    check: bool = True,
) -> np.ndarray:
    r"""Wrench on EE1 of EE2's reaction on the rod, for N poses (eq. 36) [N, N m].

    EE2 (point D, mass ``m_2``) is in equilibrium under the plain cable's pull ``tD u_DC``, its
    weight and the rod's reaction (perpendicular to the rod: no friction, eqs. 35-38). The force
    it exerts on EE1 and its moment about O' are

    .. math:: f = t_D \frac{C - D}{|C - D|} + m_2 g, \qquad
              w_{EE2} = [f;\ (D - O') \times f] \qquad (eq. 36)

    The spring branch's pull at A is *not* included: it is a cable column of
    :func:`robot_wrench_matrices` with a fixed tension ``tA``.

    Parameters
    ----------
    robot
        The robot (gravity, actuator data).
    poses
        N poses of EE1: an (N, 12) array ``[O'(3), R(9, column-major)]`` or a list of Pose.
    state
        The actuator's equilibrium at those poses (:class:`~cdpr.actuator.results.EquilibriumResult`
        with (N,) fields, or 0-d fields for N = 1): uses ``C``, ``D`` [m] and ``tension_D`` [N].
    actuator
        Name, index or the :class:`~cdpr.robot.CompliantActuator` (default: the only one).
    check
        Check the poses (False: trusted (N, 12) array, see :func:`pose_array`).

    Returns
    -------
    numpy.ndarray
        (N, 6) wrenches ``[f (N); moment about O' (N m)]`` in {F}.

    Raises
    ------
    InvalidInputError
        Bad poses, a state whose sample count differs from the poses', non-finite state entries,
        C coinciding with D, or an unknown actuator.
    """
    P = pose_array(poses, check)
    n = P.shape[0]
    a = robot_actuator(robot, actuator)
    C = _points("state.C", state.C, n)
    D = _points("state.D", state.D, n)
    tD = _values("state.tension_D", state.tension_D, n, "N")
    return ee2_wrench(robot, a, P, C, D, tD)


def ee2_wrench(robot: Robot, a: CompliantActuator, P: np.ndarray, C: np.ndarray, D: np.ndarray,
               tD: np.ndarray) -> np.ndarray:
    """EE2's wrench on EE1 of :func:`actuator_wrench` (eq. 36) from trusted arrays, no copies.

    (N, 12) ``P``, (N, 3) ``C``, ``D`` [m], (N,) ``tD`` [N], finite (an actuator batch's rows);
    C coinciding with D raises :func:`actuator_wrench`'s InvalidInputError.
    """
    if np.any(np.linalg.norm(C - D, axis=1) < 1e-12):
        raise InvalidInputError("state.C", C.tolist(), "C distinct from D (|CD| > 0)")
    return point_wrench(D, P[:, 0:3], ee2_force(tD, C, D, a.mass_EE2, robot.gravity))


def _C_arrays(robot: Robot, C_by_actuator: Any, n: int) -> list[np.ndarray]:
    """One (n, 3) array of node positions per actuator, in model order."""
    k = len(robot.actuators)
    if isinstance(C_by_actuator, EquilibriumResult):
        C_by_actuator = [C_by_actuator.C]
    if isinstance(C_by_actuator, Mapping):
        names = [a.name for a in robot.actuators]
        if set(C_by_actuator) != set(names):
            raise InvalidInputError("C_by_actuator", sorted(C_by_actuator),
                                    f"one entry per actuator, keys {names}")
        seq = [C_by_actuator[nm] for nm in names]
    elif k == 1 and np.ndim(C_by_actuator) in (1, 2) and np.shape(C_by_actuator)[-1:] == (3,):
        seq = [C_by_actuator]
    elif isinstance(C_by_actuator, Sequence) or isinstance(C_by_actuator, np.ndarray):
        seq = list(C_by_actuator)
        if len(seq) != k:
            raise InvalidInputError("C_by_actuator", f"{len(seq)} entries",
                                    f"{k} node positions, one per actuator")
    elif C_by_actuator is None and k == 0:
        seq = []
    else:
        raise InvalidInputError("C_by_actuator", C_by_actuator,
                                "a mapping {actuator name: C (N, 3) [m]} or a sequence of them")
    return [_points(f"C_by_actuator[{a.name!r}]", c, n)
            for a, c in zip(robot.actuators, seq, strict=True)]


def robot_wrench_matrices(robot: Robot, poses: Any, C_by_actuator: Any = None, *,
                          check: bool = True) -> np.ndarray:
    r"""Wrench matrices (N, 6, m) of every cable pulling EE1 (eq. 3), vectorised over poses.

    Columns: the ordinary cables in model order, ``u_i = (a_i - b_i) / |a_i - b_i|`` from the
    attachment ``b_i = O' + R b_i^M`` towards the anchor (its pulley's exit point when the cable
    has a swivel pulley, :func:`cdpr.kinematics.pulley_exit`), then one column per compliant actuator
    (model order) for its spring branch at A pulling towards the node C:

    .. math:: u_A = \frac{C - A}{|C - A|}, \qquad W_{:,j} = [u_j;\ (P_j - O') \times u_j]

    Parameters
    ----------
    robot
        The robot.
    poses
        N poses of EE1 ((N, 12) array or a list of Pose).
    C_by_actuator
        Node positions in {F} [m], (N, 3) per actuator: a mapping ``{name: C}``, a sequence in
        model order, a single array (one actuator) or the actuator's EquilibriumResult. Ignored
        (may be None) for a robot without actuators.

    Returns
    -------
    numpy.ndarray
        (N, 6, m) with ``m = robot.m``: a transposed view of a (6, m, N) C-ordered array (the
        batched solvers read it along the poses).

    Raises
    ------
    InvalidInputError
        Bad poses or node positions, a cable of zero length, or C coinciding with A.
    """
    # the straight wrench matrix of a sagging cable would be a silent wrong answer (its pull is not
    # along the chord): the sagging paths take the catenary's end forces instead
    straight_only(robot, "cdpr.workspace.sag (SagFeasible, sag_margins, robot_hull with "
                  "[SagFeasible()]) or cdpr.statics.sagging.solve_sagging")
    P = pose_array(poses, check)
    n = P.shape[0]
    Cs = _C_arrays(robot, C_by_actuator, n)
    cables, m = robot.cables, robot.m
    names = [c.name for c in cables] + [a.name for a in robot.actuators]
    att = np.array([c.attachment for c in cables] + [a.A for a in robot.actuators],
                   dtype=float).reshape(m, 3)
    ends = np.zeros((m, 3))  # the fixed far ends: anchors of the cables without pulley
    for j, c in enumerate(cables):
        if c.pulley is None:
            ends[j] = c.anchor
    # component-major work arrays (3, m, n): every row below is contiguous along the poses
    Rc = np.ascontiguousarray(P[:, 3:12].T)  # (9, n), R_ik at row 3 k + i (column-major R)
    Ot = np.ascontiguousarray(P[:, 0:3].T)
    W = np.empty((6, m, n))
    arm = np.empty((3, m, n))  # R b^M, about O'
    for i in range(3):
        np.multiply(att[:, 0:1], Rc[i], out=arm[i])
        arm[i] += att[:, 1:2] * Rc[3 + i]
        arm[i] += att[:, 2:3] * Rc[6 + i]
        np.subtract(ends[:, i:i + 1], arm[i], out=W[i])
        W[i] -= Ot[i]  # far end minus the attachment point O' + R b^M
    for j, c in enumerate(cables):
        if c.pulley is not None:  # a swivel pulley: the cable leaves from its exit point
            W[:3, j] += pulley_exit(c.anchor, *c.pulley, arm[:, j].T + P[:, 0:3])[0].T
    for j, C in enumerate(Cs, start=len(cables)):
        W[:3, j] += C.T
    U = W[:3]
    length = np.sqrt(U[0] * U[0] + U[1] * U[1] + U[2] * U[2])  # (m, n)
    if np.any(length < 1e-12):
        j, i = (int(x) for x in np.argwhere(length < 1e-12)[0])
        raise InvalidInputError("poses", P[i].tolist(), f"a pose where cable {names[j]!r} has a"
                                " non-zero length (its two ends coincide)")
    U /= length
    np.multiply(arm[1], U[2], out=W[3])  # arm x u (eq. 3)
    W[3] -= arm[2] * U[1]
    np.multiply(arm[2], U[0], out=W[4])
    W[4] -= arm[0] * U[2]
    np.multiply(arm[0], U[1], out=W[5])
    W[5] -= arm[1] * U[0]
    return W.transpose(2, 0, 1)  # (n, 6, m), a view of the component-major array


def external_wrench(robot: Robot, poses: Any, *, check: bool = True, springs: bool = True
                    ) -> np.ndarray:
    r"""EE1's weight and the passive springs' pull as a wrench about O' for N poses [N, N m].

    .. math:: w_{ext} = [m_1 g;\ (R c) \times m_1 g] + w_s \qquad (eq. 34)

    (:func:`cdpr.kinematics.gravity_wrench`, vectorised; ``c`` the centre of mass in {M}), with
    ``w_s`` the springs' wrench ``sum_j K_j (l_j - l_0j) [u_j; (R b_j) x u_j]``
    (:func:`cdpr.passive_wrench.spring_wrenches`, the CasADi expression EE1's symbolic balance
    holds too); a robot without :attr:`~cdpr.robot.Robot.springs` has EE1's weight only.

    Parameters
    ----------
    robot
        The robot (platform mass and centre of mass, gravity).
    poses
        N poses of EE1 ((N, 12) array or a list of Pose).
    check
        Check the poses (False: trusted (N, 12) array, see :func:`pose_array`).
    springs
        Include the passive springs' wrench (default); False: EE1's weight alone (for a caller
        whose other terms hold the weight, e.g. an inverse dynamics).

    Returns
    -------
    numpy.ndarray
        (N, 6).

    Raises
    ------
    InvalidInputError
        Bad poses.

    """
    P = pose_array(poses, check)
    f = np.broadcast_to(robot.platform.mass * robot.gravity, (P.shape[0], 3))
    arm = _rotations(P) @ robot.platform.center_of_mass
    w = point_wrench(arm, np.zeros(3), f)  # eq. 34, about O' (arm from O')
    return w + spring_wrenches(robot, P) if springs and robot.springs else w


def reduce_to_pattern(robot: Robot, poses: Any, W: np.ndarray, w: np.ndarray
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Wrench matrices (N, 6, m) and wrenches (N, 6) in the robot's motion pattern's rows.

    ``W_r = S W`` and ``w_r = S w`` with S of :func:`cdpr.kinematics.motion_selection`: (N, n, m)
    and (N, n), the structure matrix and the wrench of the reduced space (unchanged for 3R3T).
    """
    if robot.motion_pattern == "3R3T":
        return W, w
    S = motion_selection(robot.motion_pattern, _rotations(pose_array(poses, check=False)))
    return S @ W, np.einsum("nij,nj->ni", S, w)
