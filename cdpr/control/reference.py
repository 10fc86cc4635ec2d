"""The reference of the closed loop: a desired lE ramp, its feedforward, and the refusals.

:func:`plan_reference` turns ``lE_from -> lE_to`` at ``speed`` (then a hold) into the feedforward
winch command ``lB0_ff(t)`` with the planner (:func:`cdpr.planning.path.plan_path`, the inverse
model sample by sample), the feedforward speed ``u_ff = d lB0_ff / dt``, the local sensitivities
``d lB0 / d lE`` and ``d tB / d lB0`` (AD through the rootfinder,
:meth:`ActuatorSolver.sensitivity`, on a few winch lengths at EE1's first pose, interpolated) and
the planned tB (at every sample's pose).
It refuses, before anything is simulated, with a typed error naming the argument and its value:

- an lE range that is unreachable, needs a slack cable or a spring beyond its linear range, or a
  winch tension above the limit (:class:`~cdpr.errors.UnreachableError`, ``limit`` from the
  planner: ``"rod_end"``, ``"slack_B"``, ``"slack_D"``, ``"spring_range"``, ``"winch_tension"``...);
- a speed whose feedforward winch speed exceeds ``v_max`` (:class:`~cdpr.errors.InvalidInputError`
  on ``speed``);
- an EE1 trajectory on which the ordinary cables are not tension-feasible with EE2 on its plan
  (:class:`~cdpr.errors.InfeasibleTensionError`, naming ``ee1_path``, the sample and the reason).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from cdpr.actuator.model import MODES
from cdpr.actuator.solver import ActuatorSolver
from cdpr.checks import scalar
from cdpr.control.options import ControlOptions
from cdpr.errors import InfeasibleTensionError, InvalidInputError, UnreachableError
from cdpr.planning.path import plan_path
from cdpr.pose import Pose
from cdpr.robot import Robot
from cdpr.statics.equilibrium import solve_robot

__all__ = ["Reference", "ee1_feasibility", "limit_command", "plan_reference", "winch_lengths"]

#: Winch lengths at which the sensitivities are evaluated (then interpolated).
_SENSITIVITY_POINTS = 9
#: Bisection steps of EE1's feasibility limit (the interval shrinks by 2^-8).
_BISECTIONS = 8


@dataclass(frozen=True)
class Reference:
    """The planned reference, one row per sample (SI units).

    Attributes
    ----------
    t
        Sample times [s].
    lE
        Desired lE [m].
    lB0
        Feedforward winch length (inverse model) [m].
    u
        Feedforward winch speed [m/s].
    gain
        ``d lB0 / d lE`` at the feedforward [-].
    tension_B
        Planned winch cable tension [N].
    dtB_dlB0
        ``d tB / d lB0`` at the feedforward [N/m].
    poses
        EE1's pose per sample, (n, 12).
    tension_max
        The winch tension limit in force [N].
    """

    t: np.ndarray
    lE: np.ndarray
    lB0: np.ndarray
    u: np.ndarray
    gain: np.ndarray
    tension_B: np.ndarray
    dtB_dlB0: np.ndarray
    poses: np.ndarray
    tension_max: float

    def lB0_tension_bound(self, k: int, tension_max: float | None = None) -> tuple[float, float]:
        """The winch lengths [m] between which the predicted tB of sample ``k`` is within limit.

        ``tB(lB0) ~ tB_ff + (d tB / d lB0)(lB0 - lB0_ff)`` <= ``tension_max``.
        """
        tmax = self.tension_max if tension_max is None else tension_max
        s = float(self.dtB_dlB0[k])
        if s == 0.0:
            return -math.inf, math.inf
        edge = float(self.lB0[k]) + (tmax - float(self.tension_B[k])) / s
        return (edge, math.inf) if s < 0 else (-math.inf, edge)


def _grid(lE_from: float, lE_to: float, speed: float, options: ControlOptions
          ) -> tuple[np.ndarray, np.ndarray]:
    T = abs(lE_to - lE_from) / speed if lE_to != lE_from else 0.0
    n = math.floor((T + options.hold) / options.dt + 1e-9) + 1
    t = np.arange(max(n, 2)) * options.dt
    lE = lE_from + np.sign(lE_to - lE_from) * speed * np.minimum(t, T)
    return t, lE


def plan_reference(solver: ActuatorSolver, lE_from: float, lE_to: float, speed: float, *,
                   options: ControlOptions | None = None,
                   ee1_path: Callable[[float], Pose] | None = None,
                   robot: Robot | None = None,
                   held: Mapping[str, float] | None = None) -> Reference:
    """Feedforward, sensitivities and refusals of an lE ramp (see the module docstring).

    Parameters
    ----------
    solver
        The actuator's solver.
    lE_from, lE_to
        EE2's start and end along the rod [m].
    speed
        EE2's speed along the rod [m/s] (> 0; any value >= 0 when ``lE_from == lE_to``).
    options
        Sample period, hold and limits.
    ee1_path
        EE1's pose as a function of time [s]; None: the solver's robot pose, fixed.
    robot
        The whole robot whose ordinary cables must stay tension-feasible along ``ee1_path``
        (checked at every sample with :func:`cdpr.statics.equilibrium.solve_robot`); None or a
        robot without ordinary cables: no check.
    held
        The winch lengths lB0 [m] of the robot's other compliant actuators, held fixed while
        this one is controlled (:func:`winch_lengths`); None: the robot has one actuator.

    Raises
    ------
    InvalidInputError, UnreachableError, InfeasibleTensionError
        The refusals of the module docstring.
    """
    o = options if options is not None else ControlOptions()
    lE_from = scalar("lE_from", lE_from, "m")
    lE_to = scalar("lE_to", lE_to, "m")
    speed = scalar("speed", speed, "m/s", low=0.0, strict=lE_from != lE_to)
    t, lE = _grid(lE_from, lE_to, speed, o)
    if ee1_path is None:
        poses = np.tile(solver.robot.pose.as_vector(), (t.size, 1))
    else:
        try:
            poses = np.array([ee1_path(float(tk)).as_vector() for tk in t])
        except AttributeError:
            raise InvalidInputError("ee1_path", ee1_path, "a function of t [s] returning a "
                                    "cdpr.Pose") from None
    a = solver.actuator
    tmax = a.tension_max if o.tension_max is None else min(o.tension_max, a.tension_max)
    lo, hi = min(lE_from, lE_to), max(lE_from, lE_to)
    try:
        plan = plan_path(solver, lE, t, poses=poses, strict=True)
    except UnreachableError as exc:
        raise UnreachableError(
            f"lE_from = {lE_from!r} m, lE_to = {lE_to!r} m: the range [{lo}, {hi}] m is refused "
            f"({exc})", limit=exc.limit, value=(lE_from, lE_to), index=exc.index,
            time=exc.time) from exc
    res = plan.result
    tB = np.asarray(res.tension_B, float)
    if np.any(tB > tmax):
        k = int(np.argmax(tB))
        raise UnreachableError(
            f"lE_from = {lE_from!r} m, lE_to = {lE_to!r} m: the winch tension reaches "
            f"{tB[k]:.4g} N at lE = {lE[k]:.6g} m, above the limit {tmax:g} N",
            limit="winch_tension", value=(lE_from, lE_to), index=k, time=float(t[k]))
    lB0 = np.asarray(plan.lB0, float)
    u = np.gradient(lB0, t)
    if t.size > 1 and np.max(np.abs(u)) > o.v_max:
        k = int(np.argmax(np.abs(u)))
        raise InvalidInputError(
            "speed", speed, f"an EE2 speed whose winch speed stays within v_max = {o.v_max} m/s "
            f"(it needs {abs(u[k]):.4g} m/s at lE = {lE[k]:.6g} m)")
    gain, dtB = _sensitivities(solver, lB0, Pose.from_vector(poses[0]))
    if robot is not None and robot.cables:
        seen = set()  # a sample equal to one checked (EE1 and EE2 held) is not solved again
        for k in range(t.size):
            key = (poses[k].tobytes(), float(lB0[k]))
            if key in seen:
                continue
            seen.add(key)
            eq = solve_robot(robot, Pose.from_vector(poses[k]),
                             lB0=winch_lengths(solver.actuator.name, float(lB0[k]), held))
            if not eq.feasible:
                raise InfeasibleTensionError(
                    f"ee1_path = {ee1_path!r}: EE1's cables are not tension-feasible at sample "
                    f"{k} (t = {t[k]:.4g} s, position {poses[k][:3]}) with EE2 on its plan "
                    f"(lB0 = {lB0[k]:.6g} m): {eq.reason}", reason=eq.reason)
    return Reference(t=t, lE=lE, lB0=lB0, u=u, gain=gain, tension_B=tB, dtB_dlB0=dtB,
                     poses=poses, tension_max=float(tmax))


def _sensitivities(solver: ActuatorSolver, lB0: np.ndarray, pose: Pose
                   ) -> tuple[np.ndarray, np.ndarray]:
    """``d lB0 / d lE`` and ``d tB / d lB0`` along ``lB0`` at EE1's first ``pose``.

    Evaluated on a few winch lengths and interpolated: a feedback gain and the tension clamp's
    local slope.
    """
    lo, hi = float(lB0.min()), float(lB0.max())
    pts = np.linspace(lo, hi, _SENSITIVITY_POINTS) if hi > lo else np.array([lo])
    g, s = [], []
    for p in pts:
        sens = solver.sensitivity(float(p), pose=pose)
        g.append(1.0 / sens.dlE_dlB0)
        s.append(float(sens.jacobian[MODES["predict"].x("tB"), 0]))
    if pts.size == 1:
        return np.full(lB0.size, g[0]), np.full(lB0.size, s[0])
    return np.interp(lB0, pts, g), np.interp(lB0, pts, s)


def winch_lengths(actuator: str, lB0: float, held: Mapping[str, float] | None
                  ) -> float | dict[str, float]:
    """The ``lB0`` argument of :func:`~cdpr.statics.equilibrium.solve_robot` for one controlled winch.

    Parameters
    ----------
    actuator
        The controlled actuator's name.
    lB0
        Its winch length [m].
    held
        The other actuators' winch lengths [m] by name, held fixed; None or empty: the robot has
        no other actuator.

    Returns
    -------
    float or dict
        ``lB0`` itself, or ``{actuator: lB0, **held}``.
    """
    if not held:
        return float(lB0)
    return {**{k: float(v) for k, v in held.items()}, actuator: float(lB0)}


def ee1_feasibility(robot: Robot, pose: np.ndarray, lB0: float, *, actuator: str | None = None,
                    held: Mapping[str, float] | None = None) -> tuple[bool, float]:
    """EE1's tension feasibility and margin [N] with the winch at ``lB0`` [m] (``solve_robot``).

    ``actuator`` and ``held``: the controlled actuator's name and the other actuators' held winch
    lengths [m] (:func:`winch_lengths`), for robots with several compliant actuators.
    """
    arg = winch_lengths(actuator or "", lB0, held) if held else float(lB0)
    eq = solve_robot(robot, Pose.from_vector(pose), lB0=arg)
    return bool(eq.feasible), float(eq.margin)


def limit_command(raw: float, lB0_ff: float, *, bounds: tuple[float, float] = (-math.inf, math.inf),
                  robot: Robot | None = None, pose: np.ndarray | None = None,
                  actuator: str | None = None, held: Mapping[str, float] | None = None,
                  feasibility: Callable[[float], tuple[bool, float]] | None = None
                  ) -> tuple[float, tuple[str, ...]]:
    """A winch command [m] within the tension bounds, then (EE1 first) within EE1's feasibility.

    Parameters
    ----------
    raw
        The controller's command [m].
    lB0_ff
        The feedforward at this sample [m], EE1-feasible (checked by :func:`plan_reference`).
    bounds
        Winch lengths within which the predicted tB is within its limit [m]
        (:meth:`Reference.lB0_tension_bound`).
    robot, pose
        The whole robot and EE1's pose (12,): if the command makes EE1's cables infeasible
        (:func:`ee1_feasibility`), it is moved towards ``lB0_ff`` by bisection to the last
        feasible length (within ``2^-8`` of the interval).
    actuator, held
        The controlled actuator's name and the other actuators' held winch lengths [m]
        (:func:`winch_lengths`; robots with several compliant actuators).
    feasibility
        EE1's ``(feasible, margin)`` at a winch length [m]; default :func:`ee1_feasibility` at
        ``robot``, ``pose``, ``actuator`` and ``held`` (a caller that needs the command's verdict
        afterwards passes a memo, so that it is solved once).

    Returns
    -------
    tuple
        The command [m] and the names of the limits that changed it (``"tension"``, ``"ee1"``).
    """
    names: list[str] = []
    cmd = min(max(raw, bounds[0]), bounds[1])
    if cmd != raw:
        names.append("tension")
    def ok(lB0: float) -> bool:
        if feasibility is not None:
            return feasibility(lB0)[0]
        return ee1_feasibility(robot, pose, lB0, actuator=actuator, held=held)[0]

    if robot is not None and pose is not None and not ok(cmd):
        good, bad = float(lB0_ff), cmd
        for _ in range(_BISECTIONS):
            mid = 0.5 * (good + bad)
            if ok(mid):
                good = mid
            else:
                bad = mid
        cmd = good
        names.append("ee1")
    return cmd, tuple(names)
