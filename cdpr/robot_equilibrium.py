r"""The whole robot's equilibrium: EE1 + EE2 under every cable, compliant actuators included.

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
:class:`~cdpr.robot.Pose`; :func:`solve_robot` solves one pose end to end.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .equilibrium import ActuatorSolver
from .errors import InfeasibleTensionError, InvalidInputError, UnknownMethodError
from .results import EquilibriumResult
from .robot import CompliantActuator, Pose, Robot
from .tensions import (
    DEFAULT_TOL,
    OBJECTIVES,
    TensionResult,
    TensionSegment,
    distribute,
    feasible_segment,
)
from .tensions._checks import _solver_name

__all__ = [
    "CableTension",
    "RobotEquilibrium",
    "actuator_wrench",
    "external_wrench",
    "pose_array",
    "robot_wrench_matrices",
    "solve_robot",
]


# --------------------------------------------------------------------------------------------
# Inputs


def pose_array(poses: Any) -> np.ndarray:
    """Poses as an (N, 12) array ``[O'(3), R(9, column-major)]`` [m, -].

    Parameters
    ----------
    poses
        One :class:`~cdpr.robot.Pose`, a sequence of them, a (12,) vector or an (N, 12) array.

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


def _to_frame(P: np.ndarray, point_M: np.ndarray) -> np.ndarray:
    """Points given in {M} expressed in {F} for every pose (eq. 8): ``O' + R p`` (N, 3) [m]."""
    return P[:, 0:3] + _rotations(P) @ np.asarray(point_M, dtype=float)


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


def _actuator(robot: Robot, actuator: str | int | CompliantActuator | None) -> CompliantActuator:
    if isinstance(actuator, CompliantActuator):
        if not any(actuator is a or actuator == a for a in robot.actuators):
            raise InvalidInputError("actuator", actuator.name,
                                    f"one of {[a.name for a in robot.actuators]}")
        return actuator
    return robot.actuator(actuator)


def _wrench(points: np.ndarray, origin: np.ndarray, force: np.ndarray) -> np.ndarray:
    """Wrenches (N, 6) of forces (N, 3) [N] applied at points (N, 3) [m], moments about origin."""
    return np.concatenate([force, np.cross(points - origin, force)], axis=1)


# --------------------------------------------------------------------------------------------
# Vectorised building blocks


def actuator_wrench(
    robot: Robot,
    poses: Any,
    state: EquilibriumResult,
    actuator: str | int | CompliantActuator | None = None,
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
        The actuator's equilibrium at those poses (:class:`~cdpr.results.EquilibriumResult`
        with (N,) fields, or 0-d fields for N = 1): uses ``C``, ``D`` [m] and ``tension_D`` [N].
    actuator
        Name, index or the :class:`~cdpr.robot.CompliantActuator` (default: the only one).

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
    P = pose_array(poses)
    n = P.shape[0]
    a = _actuator(robot, actuator)
    C = _points("state.C", state.C, n)
    D = _points("state.D", state.D, n)
    tD = _values("state.tension_D", state.tension_D, n, "N")
    CD = C - D
    lD = np.linalg.norm(CD, axis=1)
    if np.any(lD < 1e-12):
        raise InvalidInputError("state.C", C.tolist(), "C distinct from D (|CD| > 0)")
    f = tD[:, None] * CD / lD[:, None] + a.mass_EE2 * robot.gravity  # eq. 36: G - tau_C seen by EE1
    return _wrench(D, P[:, 0:3], f)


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
    out = [_points(f"C_by_actuator[{a.name!r}]", c, n)
           for a, c in zip(robot.actuators, seq, strict=True)]
    return out


def robot_wrench_matrices(robot: Robot, poses: Any, C_by_actuator: Any = None) -> np.ndarray:
    r"""Wrench matrices (N, 6, m) of every cable pulling EE1 (eq. 3), vectorised over poses.

    Columns: the ordinary cables in model order, ``u_i = (a_i - b_i) / |a_i - b_i|`` from the
    attachment ``b_i = O' + R b_i^M`` towards the anchor, then one column per compliant actuator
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
        (N, 6, m) with ``m = robot.m``.

    Raises
    ------
    InvalidInputError
        Bad poses or node positions, a cable of zero length, or C coinciding with A.

    """
    P = pose_array(poses)
    n = P.shape[0]
    origin = P[:, 0:3]
    Cs = _C_arrays(robot, C_by_actuator, n)
    points, targets, names = [], [], []
    for c in robot.cables:
        points.append(_to_frame(P, c.attachment))
        targets.append(np.broadcast_to(c.anchor, (n, 3)))
        names.append(c.name)
    for a, C in zip(robot.actuators, Cs, strict=True):
        points.append(_to_frame(P, a.A))
        targets.append(C)
        names.append(a.name)
    pts = np.stack(points, axis=1)  # (n, m, 3)
    v = np.stack(targets, axis=1) - pts
    length = np.linalg.norm(v, axis=2)
    if np.any(length < 1e-12):
        i, j = (int(x) for x in np.argwhere(length < 1e-12)[0])
        raise InvalidInputError("poses", P[i].tolist(), f"a pose where cable {names[j]!r} has a"
                                " non-zero length (its two ends coincide)")
    u = v / length[..., None]
    moments = np.cross(pts - origin[:, None, :], u)
    return np.concatenate([u, moments], axis=2).transpose(0, 2, 1)


def external_wrench(robot: Robot, poses: Any) -> np.ndarray:
    r"""EE1's weight as a wrench about O' for N poses (eq. 34) [N, N m].

    .. math:: w_{ext} = [m_1 g;\ (R c) \times m_1 g]

    (:func:`cdpr.kinematics.gravity_wrench`, vectorised; ``c`` the centre of mass in {M}).

    Parameters
    ----------
    robot
        The robot (platform mass and centre of mass, gravity).
    poses
        N poses of EE1 ((N, 12) array or a list of Pose).

    Returns
    -------
    numpy.ndarray
        (N, 6).

    Raises
    ------
    InvalidInputError
        Bad poses.

    """
    P = pose_array(poses)
    f = np.broadcast_to(robot.platform.mass * robot.gravity, (P.shape[0], 3))
    arm = _rotations(P) @ robot.platform.center_of_mass
    return np.concatenate([f, np.cross(arm, f)], axis=1)


# --------------------------------------------------------------------------------------------
# One pose, end to end


#: Kinds of :class:`CableTension`: an ordinary cable, and a compliant actuator's spring branch
#: C-A (a column of W, tension fixed by eq. 4), winch cable B-C and plain cable C-D (internal to
#: the actuator: they reach EE1 through node C's and EE2's equilibria).
CABLE_KINDS = ("cable", "spring", "winch", "plain")


@dataclass(frozen=True)
class CableTension:
    """One cable of the robot at an equilibrium.

    Attributes
    ----------
    name
        Ordinary cable's name, or ``"<actuator>/C-A"``, ``"<actuator>/B-C"``,
        ``"<actuator>/C-D"`` for a compliant actuator's branches.
    kind
        One of :data:`CABLE_KINDS`.
    length
        Length [m]: straight line anchor-attachment for an ordinary cable, ``lA`` for the spring
        branch, the stretched ``lB`` and ``lD`` for B-C and C-D.
    tension
        Tension [N].
    tension_min, tension_max
        Bounds [N]: the model's for an ordinary cable; the spring's linear range
        ``F_enc + kA [low, high]`` for C-A; ``(0, tension_max of the winch]`` for B-C;
        ``(0, inf)`` for C-D (a cable only pulls).
    within_bounds
        True when the tension respects the bounds (to :data:`cdpr.tensions.DEFAULT_TOL`; strictly
        positive for B-C and C-D).
    """

    name: str
    kind: str
    length: float
    tension: float
    tension_min: float
    tension_max: float
    within_bounds: bool

    def as_dict(self) -> dict[str, Any]:
        """Plain dict with SI units in the key names (JSON)."""
        return {
            "name": self.name, "kind": self.kind, "length_m": self.length,
            "tension_N": self.tension, "tension_bounds_N": [self.tension_min, self.tension_max],
            "within_bounds": self.within_bounds,
        }


@dataclass(frozen=True)
class RobotEquilibrium:
    """Static equilibrium of the whole robot (EE1 + EE2) at one pose (:func:`solve_robot`).

    Attributes
    ----------
    pose
        EE1's pose.
    cables
        Every cable: the ordinary ones (model order), then per actuator its spring branch C-A,
        winch cable B-C and plain cable C-D.
    tensions
        Tensions [N] of the columns of ``W``: ordinary cables then the spring branches, (m,).
    W
        Wrench matrix (6, m) of those columns (:func:`robot_wrench_matrices`).
    w
        External wrench on EE1 (6,) [N, N m] about O': EE1's weight plus every EE2's reaction
        (:func:`external_wrench` + :func:`actuator_wrench`).
    actuators
        Each actuator's equilibrium (EE2's state, 0-d fields), model order.
    feasible
        True when every actuator's state is valid (:attr:`EquilibriumResult.valid`), no winch
        exceeds its tension limit, and the tension distribution is admissible.
    reason
        ``""`` when feasible, otherwise every failed condition in words, separated by ``"; "``.
    margin
        Tension margin [N] (:attr:`cdpr.tensions.TensionResult.margin`; exact, the segment's,
        when one redundancy remains). NaN when more remain and the QP found an answer.
    residual
        ``|W t + w|_inf`` [N, N m], recomputed here.
    distribution
        The QP's :class:`~cdpr.tensions.TensionResult`.
    segment
        The exact :class:`~cdpr.tensions.TensionSegment` when ``m - 6 - n_actuators == 1``,
        else None.
    """

    pose: Pose
    cables: tuple[CableTension, ...]
    tensions: np.ndarray
    W: np.ndarray
    w: np.ndarray
    actuators: tuple[EquilibriumResult, ...]
    feasible: bool
    reason: str
    margin: float
    residual: float
    distribution: TensionResult
    segment: TensionSegment | None

    @property
    def state(self) -> EquilibriumResult:
        """EE2's state of the only actuator.

        Raises
        ------
        InvalidInputError
            If the robot has not exactly one actuator.

        """
        if len(self.actuators) != 1:
            raise InvalidInputError("state", len(self.actuators),
                                    "exactly one actuator (use .actuators)")
        return self.actuators[0]

    @property
    def names(self) -> tuple[str, ...]:
        """Names of every cable in :attr:`cables`."""
        return tuple(c.name for c in self.cables)

    def cable(self, name: str) -> CableTension:
        """The cable called ``name``.

        Raises
        ------
        InvalidInputError
            If there is none.

        """
        for c in self.cables:
            if c.name == name:
                return c
        raise InvalidInputError("name", name, f"one of {list(self.names)}")

    def require(self) -> RobotEquilibrium:
        """Return self if feasible.

        Raises
        ------
        InfeasibleTensionError
            With :attr:`reason` attached, if not feasible.

        """
        if not self.feasible:
            raise InfeasibleTensionError(f"no admissible equilibrium of the robot: {self.reason}",
                                         reason=self.reason)
        return self

    def as_dict(self) -> dict[str, Any]:
        """Plain dict for JSON: cables, feasibility, margin, residual, EE2 states, segment."""
        from .cli_solve import summary

        out: dict[str, Any] = {
            "pose": {"position_m": self.pose.position.tolist(),
                     "euler_rad": self.pose.euler.tolist()},
            "feasible": self.feasible, "reason": self.reason, "margin_N": self.margin,
            "residual": self.residual, "solver": self.distribution.solver,
            "objective": self.distribution.objective,
            "cables": [c.as_dict() for c in self.cables],
            "actuators": [summary(s) for s in self.actuators],
        }
        if self.segment is not None:
            seg = self.segment
            out["segment"] = {
                "lambda_min_N": float(seg.lambda_min), "lambda_max_N": float(seg.lambda_max),
                "feasible": bool(seg.feasible), "margin_N": float(seg.margin),
                "tensions_min_N": seg.tensions_min.tolist(),
                "tensions_max_N": seg.tensions_max.tolist(),
            }
        return out


def _per_actuator(name: str, value: Any, robot: Robot) -> list[float | None]:
    """``lE`` / ``lB0`` as one value (or None) per actuator: scalar, sequence or mapping."""
    names = [a.name for a in robot.actuators]
    if value is None:
        return [None] * len(names)
    if isinstance(value, Mapping):
        if set(value) != set(names):
            raise InvalidInputError(name, dict(value), f"one value per actuator, keys {names}")
        return [value[nm] for nm in names]
    if np.ndim(value) == 0:
        return [value] * len(names)
    seq = list(np.asarray(value, dtype=object).ravel())
    if len(seq) != len(names):
        raise InvalidInputError(name, value, f"{len(names)} values, one per actuator {names}")
    return seq


def solve_robot(
    robot: Robot | str,
    pose: Pose | None = None,
    *,
    lE: Any = None,
    lB0: Any = None,
    solver: str = "osqp",
    objective: str = "min-norm",
    reference: Any = None,
    weights: Any = None,
    method: str = "newton",
    tol: float = DEFAULT_TOL,
    strict: bool = False,
) -> RobotEquilibrium:
    r"""The whole robot's static equilibrium at one pose: actuators, then tension distribution.

    1. Each compliant actuator's equilibrium at ``pose`` (:class:`~cdpr.equilibrium.ActuatorSolver`):
       from ``lE`` (inverse: the winch length that puts EE2 there) or from ``lB0`` (prediction).
       It gives node C, EE2's point D and the branch tensions ``tA, tB, tD``.
    2. The spring branch's tension is imposed, ``t_A = \tau^* = F_{enc} + k_A (l_A - l_{A0})``
       (eq. 4), EE2's reaction enters the external wrench (eqs. 33-36), and the remaining
       tensions are distributed (eq. 5) by :func:`cdpr.tensions.distribute`:

       .. math:: W t + w_{EE1} + \sum_j w_{EE2,j} = 0, \quad t_{min} \le t \le t_{max},
                 \quad t_{A,j} = \tau^*_j

    3. When one redundancy remains (``m - 6 - n_actuators == 1``), the exact feasible segment
       (:func:`cdpr.tensions.feasible_segment`) and its margin.

    Parameters
    ----------
    robot
        The robot, a model file path or a built-in example name.
    pose
        EE1's pose (default: the model's nominal pose).
    lE
        EE2's position along the rod [m] (inverse mode): one value for every actuator, a
        sequence in model order or a mapping ``{actuator name: lE}``.
    lB0
        Winch cable unstretched length [m] (prediction), same forms. Exactly one of ``lE`` and
        ``lB0`` must be given (when the robot has actuators).
    solver
        QP solver, a name in :data:`qpsolvers.available_solvers`.
    objective, reference, weights
        Objective of the distribution (see :func:`cdpr.tensions.distribute`).
    method
        Rootfinder of the actuator's equilibrium (``"newton"``, ``"fast_newton"``...).
    tol
        Admissibility tolerance [N] (bounds) and [N, N m] (wrench residual).
    strict
        Raise instead of returning an infeasible answer.

    Returns
    -------
    RobotEquilibrium
        Infeasibility is an answer (``feasible=False`` with a ``reason``) unless ``strict``.

    Raises
    ------
    InvalidInputError
        Bad pose (e.g. NaN, or a rod not pointing down), both or neither of ``lE`` / ``lB0``,
        non-finite or non-positive values, a bad ``tol``.
    UnknownMethodError
        Unknown or uninstalled QP ``solver``, unknown ``objective`` or ``method``.
    UnreachableError
        In inverse mode when ``lE`` is off the rod or no winch length gives it (whatever
        ``strict``: there is no actuator state to report); with ``strict``, also any failed
        validity check of an actuator (:meth:`ActuatorSolver.raise_if_invalid`; its subclass
        :class:`~cdpr.errors.SlackCableError` for a slack branch).
    ConvergenceError
        With ``strict``, when an actuator's equilibrium does not converge.
    InfeasibleTensionError
        With ``strict``, when a winch exceeds its tension limit or no admissible distribution
        exists (``reason`` attached).

    """
    from .examples import load_model

    robot = load_model(robot)
    if pose is None:
        pose = robot.pose
    if not isinstance(pose, Pose):
        raise InvalidInputError("pose", pose, "a cdpr.Pose (or None for the model's pose)")
    if not (isinstance(tol, (int, float)) and np.isfinite(tol) and tol > 0):
        raise InvalidInputError("tol", tol, "a finite tolerance > 0 [N]")
    if robot.actuators and (lE is None) == (lB0 is None):
        raise InvalidInputError(
            "lE" if lE is not None else "lE/lB0", lE if lE is not None else None,
            "exactly one of lE (inverse) and lB0 (prediction) [m]")
    if not robot.actuators and (lE is not None or lB0 is not None):
        raise InvalidInputError("lE" if lE is not None else "lB0", lE if lB0 is None else lB0,
                                "None: the robot has no compliant actuator")
    # validate the QP solver / objective before the actuators' solves
    _solver_name(solver)
    if objective not in OBJECTIVES:
        raise UnknownMethodError("objective", objective, f"one of {list(OBJECTIVES)}")

    # 1. every actuator's equilibrium (EE2's state)
    mode, values = ("inverse", _per_actuator("lE", lE, robot)) if lE is not None else (
        "predict", _per_actuator("lB0", lB0, robot))
    states: list[EquilibriumResult] = []
    reasons: list[str] = []
    for a, value in zip(robot.actuators, values, strict=True):
        act = ActuatorSolver(robot, a.name)
        run = act.inverse if mode == "inverse" else act.predict
        st = run(value, pose=pose, method=method, strict=strict)
        states.append(st)
        if not bool(st.valid):
            reasons.append(f"actuator {a.name!r}: failed checks {st.reasons()}"
                           f" (lE = {float(st.lE):.6g} m, lB0 = {float(st.lB0):.6g} m)")
        if float(st.tension_B) > a.tension_max + tol:
            reasons.append(f"actuator {a.name!r}: winch cable tension {float(st.tension_B):.6g} N"
                           f" above the winch's limit {a.tension_max:g} N")

    # 2. tension distribution with the spring tensions fixed (eqs. 4-5)
    P = pose.as_vector()[None, :]
    C_all = [np.asarray(st.C, dtype=float)[None, :] for st in states]
    W = robot_wrench_matrices(robot, P, C_all)[0]
    w = external_wrench(robot, P)[0]
    for a, st in zip(robot.actuators, states, strict=True):
        w = w + actuator_wrench(robot, P, st, a)[0]
    nc = len(robot.cables)
    tmin = np.array([c.tension_min for c in robot.cables]
                    + [float(a.tension_A(a.lA_range[0])) for a in robot.actuators])
    tmax = np.array([c.tension_max for c in robot.cables]
                    + [float(a.tension_A(a.lA_range[1])) for a in robot.actuators])
    idx = np.arange(nc, robot.m)
    tau = np.array([float(st.tension_A) for st in states])
    columns = [c.name for c in robot.cables] + [f"{a.name}/C-A" for a in robot.actuators]
    if not np.all(np.isfinite(W)) or not np.all(np.isfinite(w)) or not np.all(np.isfinite(tau)):
        # an actuator gave no finite state (flagged, not strict): nothing to distribute
        nan = np.full(robot.m, np.nan)
        dist = TensionResult(nan, False, "no finite actuator state", np.nan, np.nan, np.nan,
                             solver, objective, 0.0)
        W = np.where(np.isfinite(W), W, np.nan)
    else:
        dist = distribute(W, w, tmin, tmax, (idx, tau), objective=objective, reference=reference,
                          weights=weights, solver=solver, tol=tol, names=columns)
    if not dist.feasible:
        reasons.append(f"tension distribution: {dist.reason}")
    segment = None
    margin = dist.margin
    if robot.m - 6 - len(robot.actuators) == 1 and np.all(np.isfinite(W)):
        segment = feasible_segment(W, w, tmin, tmax, (idx, tau), tol=tol)
        margin = float(segment.margin)
    t = np.asarray(dist.tensions, dtype=float)
    residual = float(np.abs(W @ t + w).max()) if np.all(np.isfinite(t)) else float("nan")

    # every cable, with its bounds
    lengths = np.linalg.norm(
        np.array([c.anchor for c in robot.cables]).reshape(-1, 3)
        - (pose.position + (pose.rotation @ np.array(
            [c.attachment for c in robot.cables]).reshape(-1, 3).T).T), axis=1)
    cables = [
        CableTension(c.name, "cable", float(L), float(t[i]), c.tension_min, c.tension_max,
                     _within(t[i], c.tension_min, c.tension_max, tol))
        for i, (c, L) in enumerate(zip(robot.cables, lengths, strict=True))
    ]
    for j, (a, st) in enumerate(zip(robot.actuators, states, strict=True)):
        tA, tB, tD = (float(x) for x in (t[nc + j], st.tension_B, st.tension_D))
        cables += [
            CableTension(f"{a.name}/C-A", "spring", float(st.lA), tA, tmin[nc + j],
                         tmax[nc + j], _within(tA, tmin[nc + j], tmax[nc + j], tol)),
            CableTension(f"{a.name}/B-C", "winch", float(st.lB), tB, 0.0, a.tension_max,
                         bool(tB > 0.0) and _within(tB, 0.0, a.tension_max, tol)),
            CableTension(f"{a.name}/C-D", "plain", float(st.lD), tD, 0.0, float("inf"),
                         bool(tD > 0.0)),
        ]
    t.setflags(write=False)
    W.setflags(write=False)
    w.setflags(write=False)
    out = RobotEquilibrium(
        pose=pose, cables=tuple(cables), tensions=t, W=W, w=w, actuators=tuple(states),
        feasible=not reasons, reason="; ".join(reasons), margin=float(margin),
        residual=residual, distribution=dist, segment=segment,
    )
    return out.require() if strict else out


def _within(t: float, lo: float, hi: float, tol: float) -> bool:
    return bool(np.isfinite(t) and lo - tol <= t <= hi + tol)
