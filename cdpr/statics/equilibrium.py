"""The whole robot's equilibrium: EE1 + EE2 under every cable, compliant actuators included.

:func:`solve_robot` takes one EE1 pose and each compliant actuator's target (lE or lB0), solves the
actuators' equilibria (:class:`~cdpr.actuator.solver.ActuatorSolver`), then distributes the tensions of
all m cables with each spring branch fixed at its tension tau* (eqs. 2-5, 33-39), EE1's wrench
system at the pose coming from one call of
:func:`~cdpr.statics.balance.loaded_wrench_function` (the symbolic terms of EE1's balance).

What it builds lives in :mod:`cdpr.cache`, keyed by the robot's content: the actuator solvers
(:func:`cdpr.statics.loaded.actuator_solvers`), the bounds, and per thread the wrench Function's
buffered call and the last valid actuator states, from which a prediction near the last one
warm-starts (:func:`_actuator_state`: the answer is the cold call's). A robot seen before is solved
without building anything.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from cdpr import cache
from cdpr.actuator.model import ROOTFINDERS
from cdpr.actuator.results import EquilibriumResult
from cdpr.actuator.solver import ActuatorSolver
from cdpr.errors import InvalidInputError, UnknownMethodError
from cdpr.kinematics import robot_kinematics
from cdpr.passive_wrench import spring_wrenches
from cdpr.pose import Pose
from cdpr.robot import Robot
from cdpr.statics.balance import loaded_wrench_function
from cdpr.statics.loaded import actuator_solvers, per_actuator
from cdpr.statics.results import CableTension, RobotEquilibrium
from cdpr.statics.sag_terms import straight_only
from cdpr.statics.wrench import (
    actuator_wrench,
    external_wrench,
    reduce_to_pattern,
    robot_wrench_matrices,
)
from cdpr.tensions.inputs import DEFAULT_TOL, checked_solver
from cdpr.tensions.margin import capacity_margin
from cdpr.tensions.qp import OBJECTIVES, distribute
from cdpr.tensions.result import TensionResult
from cdpr.tensions.segment import feasible_segment

__all__ = ["solve_robot", "state_vector"]


# --------------------------------------------------------------------------------------------
# One pose, end to end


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

    1. Each compliant actuator's equilibrium at ``pose`` (:class:`~cdpr.actuator.solver.ActuatorSolver`):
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
    from cdpr.io.examples import load_model

    robot = load_model(robot)
    straight_only(robot, "cdpr.statics.sagging.solve_sagging")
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
    checked_solver(solver)
    if objective not in OBJECTIVES:
        raise UnknownMethodError("objective", objective, f"one of {list(OBJECTIVES)}")

    # 1. every actuator's equilibrium (EE2's state)
    mode, values = ("inverse", per_actuator("lE", lE, robot)) if lE is not None else (
        "predict", per_actuator("lB0", lB0, robot))
    tables = _tables(robot)
    states: list[EquilibriumResult] = []
    reasons: list[str] = []
    if robot.actuators:
        solvers = actuator_solvers(robot)  # built once per robot (cdpr.cache)
        last = cache.cached(cache.thread_key("statics.last_state", robot.fingerprint), dict)
        for a, act, value in zip(robot.actuators, solvers, values, strict=True):
            st = _actuator_state(act, mode, value, pose, method, strict, last)
            states.append(st)
            if not bool(st.valid):
                reasons.append(f"actuator {a.name!r}: failed checks {st.reasons()}"
                               f" (lE = {float(st.lE):.6g} m, lB0 = {float(st.lB0):.6g} m)")
            if float(st.tension_B) > a.tension_max + tol:
                reasons.append(f"actuator {a.name!r}: winch cable tension"
                               f" {float(st.tension_B):.6g} N above the winch's limit"
                               f" {a.tension_max:g} N")

    # 2. tension distribution with the spring tensions fixed (eqs. 4-5)
    P = pose.as_vector()[None, :]  # a Pose is checked when built: trusted below
    W, w, lengths = _wrench_system(robot, P, states)
    Wr, wr = reduce_to_pattern(robot, P, W[None], w[None])  # the motion pattern's n rows
    W, w = np.ascontiguousarray(Wr[0]), np.ascontiguousarray(wr[0])
    nc = len(robot.cables)
    tmin, tmax, columns = tables.tmin, tables.tmax, tables.columns
    idx = tables.fixed
    tau = np.array([float(st.tension_A) for st in states])
    if not np.all(np.isfinite(W)) or not np.all(np.isfinite(w)) or not np.all(np.isfinite(tau)):
        # an actuator gave no finite state (flagged, not strict): nothing to distribute
        nan = np.full(robot.m, np.nan)
        dist = TensionResult(nan, False, "no finite actuator state", np.nan, np.nan, np.nan,
                             solver, objective, 0.0)
        W = np.where(np.isfinite(W), W, np.nan)
    else:
        fixed = dict(zip(idx.tolist(), tau.tolist(), strict=True)) if idx.size else None
        dist = distribute(W, w, tmin, tmax, fixed, objective=objective, reference=reference,
                          weights=weights, solver=solver, tol=float(tol), names=columns,
                          dof=robot.n)
    if not dist.feasible:
        reasons.append(f"tension distribution: {dist.reason}")
    segment = None
    margin = dist.margin
    free_r = robot.m - robot.n - len(robot.actuators)
    if robot.n == 6 and free_r == 1 and np.all(np.isfinite(W)):
        segment = feasible_segment(W, w, tmin, tmax, (idx, tau), tol=tol)
        margin = float(segment.margin)
    elif free_r >= (2 if robot.n == 6 else 1) and np.all(np.isfinite(W)):
        # two or more free redundancies: the exact capacity margin (batched active-set LP)
        margin = float(capacity_margin(W[None], w[None], tmin[None], tmax[None], idx,
                                       tau[None])["margin"][0])
    t = np.array(dist.tensions, dtype=float)
    residual = float(np.abs(W @ t + w).max()) if np.all(np.isfinite(t)) else float("nan")

    # every cable, with its bounds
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


class _WrenchCall:
    """:func:`~cdpr.statics.balance.loaded_wrench_function` evaluated through numpy buffers.

    Owned by one thread (:func:`cdpr.cache.thread_key`): the buffers are overwritten per call.
    """

    def __init__(self, robot: Robot) -> None:
        f = loaded_wrench_function(robot)
        self.x = np.zeros(7 * len(robot.actuators))
        self.pose = np.zeros(12)
        self.WT = np.zeros((robot.m, 6))  # W column-major: its transpose C-ordered
        self.w = np.zeros(6)
        self.L = np.zeros(robot.m)
        self._buf, self._eval = f.buffer()
        for i, a in enumerate((self.x, self.pose)):
            self._buf.set_arg(i, memoryview(a))
        for i, a in enumerate((self.WT, self.w, self.L)):
            self._buf.set_res(i, memoryview(a))

    def __call__(self, x: np.ndarray, pose: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        self.x[:] = x
        self.pose[:] = pose
        self._eval()
        return self.WT.T.copy(), self.w.copy(), self.L.copy()


def _wrench_system(robot: Robot, P: np.ndarray, states: list[EquilibriumResult]
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``W`` (6, m), ``w`` (6,) and the ordinary cables' lengths [m] at one pose ``P`` (1, 12).

    One call of the robot's wrench Function (:func:`loaded_wrench_function`, built once per robot
    and thread). Where it gives non-finite values with finite states (a cable of zero length, a
    free end inside its pulley, C on A), the vectorised numpy functions decide and raise their
    typed errors; a passive spring of zero length is refused by
    :func:`~cdpr.passive_wrench.spring_wrenches`.
    """
    call = cache.cached(cache.thread_key("statics.wrench_call", robot.fingerprint),
                        lambda: _WrenchCall(robot))
    x = np.concatenate([state_vector(st) for st in states]) if states else call.x
    W, w, L = call(x, P[0])
    nc = len(robot.cables)
    if robot.springs:  # a spring whose ends meet has no direction: a typed error, not a wrench
        spring_wrenches(robot, P)  # of rounding noise (its length is not among L's columns)
    if (np.isfinite(x).all() and not (np.isfinite(W).all() and np.isfinite(w).all()
                                      and np.isfinite(L).all() and L.min(initial=1.0) >= 1e-12)):
        C_all = [np.asarray(st.C, dtype=float)[None, :] for st in states]
        W = robot_wrench_matrices(robot, P, C_all, check=False)[0]  # raises for a zero length
        w = external_wrench(robot, P, check=False)[0]
        for a, st in zip(robot.actuators, states, strict=True):
            w = w + actuator_wrench(robot, P, st, a, check=False)[0]
        return W, w, robot_kinematics(robot, Pose.from_vector(P[0])).lengths
    return W, w, L[:nc]


@dataclass(frozen=True)
class _Tables:
    """What :func:`solve_robot` reads of a robot at every call, built once per robot."""

    tmin: np.ndarray  # (m,) bounds [N]: cables, then each spring's linear range (eq. 4)
    tmax: np.ndarray
    fixed: np.ndarray  # the spring columns, tension fixed at tau*
    columns: tuple[str, ...]  # names of W's columns


def _tables(robot: Robot) -> _Tables:
    def build() -> _Tables:
        lo = np.array([c.tension_min for c in robot.cables]
                      + [float(a.tension_A(a.lA_range[0])) for a in robot.actuators], float)
        hi = np.array([c.tension_max for c in robot.cables]
                      + [float(a.tension_A(a.lA_range[1])) for a in robot.actuators], float)
        fixed = np.arange(len(robot.cables), robot.m)
        for x in (lo, hi, fixed):
            x.setflags(write=False)
        return _Tables(lo, hi, fixed, tuple([c.name for c in robot.cables]
                                            + [f"{a.name}/C-A" for a in robot.actuators]))

    return cache.cached(("statics.tables", robot.fingerprint), build)


def state_vector(st: EquilibriumResult) -> np.ndarray:
    """The prediction unknowns ``[C(3), lE, tB, tD, lA]`` of a solved state."""
    return np.r_[np.asarray(st.C, dtype=float), float(st.lE), float(st.tension_B),
                 float(st.tension_D), float(st.lA)]


def _actuator_state(act: ActuatorSolver, mode: str, value: Any, pose: Pose, method: str,
                    strict: bool, last: dict[Any, Any]) -> EquilibriumResult:
    """One actuator's equilibrium at ``pose``, warm-started from the thread's last answer.

    Prediction (``lB0`` given) by a rootfinder starts from the last valid state of the same robot,
    actuator and method in this thread when the pose and ``lB0`` are near (within
    :data:`WARM_RADIUS` of ``lB0``), and keeps the answer only if it passes every validity check;
    otherwise (and in inverse mode) it is the cold solve. Sound because a valid state (taut
    cables, the spring in its linear range, EE2 on its rod) is a stationary point of the
    potential energy, which is convex there: it is the one minimum the cold start finds, so the
    warm answer is the cold one (tests hold them equal to 1e-12).
    """
    name = act.actuator.name
    if mode == "inverse":
        return act.inverse(value, pose=pose, method=method, strict=strict)
    key = (name, method)
    memo = last.get(key)
    x = pose.as_vector()
    if method in ROOTFINDERS and memo is not None and _near(memo, x, value):
        st = act.predict(value, pose=pose, method=method, guess=memo[2], strict=False)
        if bool(st.valid):
            last[key] = (x, float(value), state_vector(st))
            return st
    st = act.predict(value, pose=pose, method=method, strict=strict)
    if bool(st.valid):
        last[key] = (x, float(value), state_vector(st))
    else:
        last.pop(key, None)
    return st


#: Largest change of the pose (position [m], rotation entries) and of ``lB0`` [m] from the last
#: answer, relative to ``lB0``, for a warm start of the prediction (a speed heuristic: the warm
#: answer is kept only if valid, see :func:`_actuator_state`).
WARM_RADIUS = 0.1


def _near(memo: tuple[np.ndarray, float, np.ndarray], x: np.ndarray, value: Any) -> bool:
    if not isinstance(value, (int, float)) or not 0.0 < value < float("inf"):
        return False
    radius = WARM_RADIUS * value
    return (abs(value - memo[1]) <= radius and float(np.abs(x[:3] - memo[0][:3]).max()) <= radius
            and float(np.abs(x[3:] - memo[0][3:]).max()) <= WARM_RADIUS)


def _within(t: float, lo: float, hi: float, tol: float) -> bool:
    return bool(np.isfinite(t) and lo - tol <= t <= hi + tol)
