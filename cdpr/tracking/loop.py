r"""EE1 tracking a trajectory in closed loop on the whole robot's dynamics, EE2 moving meanwhile.

At every sample ``t_k = k dt`` (:attr:`TrackingOptions.dt`):

1. the plant (:class:`cdpr.dynamics.robot.RobotDynamics` of the *plant* robot, a compiled RK4
   step) is read: EE1's pose with seeded white noise (``position_noise``, ``angle_noise``; its
   rates by a first-order filter of the differences), each winch's lB0 and spring branch's lA
   through the prototype's encoders (:mod:`cdpr.sensors`: the winch's motor encoder, the
   LX-EP-40, 0.4 mm of noise, the same seed);
2. each compliant actuator's EKF (:class:`cdpr.estimation.ekf.QuasiStaticEKF`, at the measured
   pose) estimates its state (C, lE, tB, tD); EE2's existing cascade
   (:class:`cdpr.control.controller.CascadeController` on the reference of
   :func:`cdpr.control.reference.plan_reference` along the desired path, its winch-tension
   limit) gives the winch speed, integrated into the winch length lB0;
3. EE1's controller (:class:`~cdpr.tracking.ctc.ComputedTorque` or
   :class:`~cdpr.tracking.mpc.ModelPredictive`, on the *model* robot and the estimated actuator
   states) gives the ordinary cables' unstretched lengths L0;
4. the plant is integrated over ``dt`` with ``[L0, lB0]`` held.

The plant's tensions are recorded at every sample on both sides of the command's step (with the
last and with the new lengths) and checked against the bounds
(:meth:`~cdpr.tracking.result.TrackingResult.violations`). With ``plant=`` a robot that differs
from the controller's (:func:`mismatched`: mass, inertia, EA, anchors), the run shows what each
controller tolerates.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import replace
from typing import Any

import numpy as np

from cdpr.actuator.solver import ActuatorSolver
from cdpr.codegen import compile_function
from cdpr.control.controller import CascadeController
from cdpr.control.options import ControlOptions
from cdpr.control.plant import DEFAULT_PLANT
from cdpr.control.readings import FilterLoop, loop_sensors
from cdpr.control.reference import Reference, limit_command
from cdpr.dynamics.robot import RobotDynamics
from cdpr.dynamics.state import RobotDynamicsOptions
from cdpr.errors import ConvergenceError, InvalidInputError, UnreachableError
from cdpr.io.examples import load_model
from cdpr.robot import Robot
from cdpr.rotations import matrix_to_euler, quaternion_to_matrix
from cdpr.sensors.encoder import Sensors
from cdpr.tracking.ctc import ComputedTorque
from cdpr.tracking.model import BufferedCall, pose_vector
from cdpr.tracking.mpc import ModelPredictive
from cdpr.tracking.options import CONTROLLERS, TrackingOptions
from cdpr.tracking.result import TrackingResult
from cdpr.trajectory.core import Trajectory

__all__ = ["mismatched", "track"]


def mismatched(robot: Robot, *, mass: float = 1.0, inertia: float = 1.0, EA: float = 1.0,
               anchor_error: float = 0.0, seed: int = 0) -> Robot:
    """A plant that differs from the model ``robot``: scaled mass, inertia, EA; moved anchors.

    Parameters
    ----------
    robot
        The controller's model.
    mass, inertia
        Factors on EE1's mass and inertia tensor [-].
    EA
        Factor on every ordinary cable's axial stiffness [-].
    anchor_error
        Each ordinary cable's anchor moved by a seeded random vector of this length [m].
    seed
        Seed of the anchors' directions.

    Raises
    ------
    InvalidInputError
        Factors not finite and > 0, a negative anchor error.
    """
    for name, v in (("mass", mass), ("inertia", inertia), ("EA", EA)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise InvalidInputError(name, v, "a finite factor > 0")
    if not (isinstance(anchor_error, (int, float)) and math.isfinite(anchor_error)
            and anchor_error >= 0):
        raise InvalidInputError("anchor_error", anchor_error, "a finite length >= 0 [m]")
    rng = np.random.default_rng(seed)
    cables = []
    for c in robot.cables:
        d = rng.normal(size=3)
        cables.append(replace(c, EA=c.EA * EA,
                              anchor=c.anchor + anchor_error * d / np.linalg.norm(d)))
    p = robot.platform
    platform = replace(p, mass=p.mass * mass, inertia=p.inertia * inertia)
    return replace(robot, cables=tuple(cables), platform=platform)


def track(robot: Robot | str, trajectory: Trajectory, *, controller: str = "ctc",
          options: TrackingOptions | None = None, lE: Any = (0.19, 0.21),
          plant: Robot | str | None = None, dynamics: RobotDynamicsOptions | None = None,
          sensors: Sensors | None = None, seed: int | None = 0, hold: float = 0.2,
          ee2: ControlOptions | None = None) -> TrackingResult:
    """Track ``trajectory`` with EE1 in closed loop, each EE2 following its lE ramp.

    Parameters
    ----------
    robot
        The controller's model (a Robot, a model file or a built-in example name).
    trajectory
        EE1's trajectory (:class:`cdpr.trajectory.Trajectory`, e.g. from a CASPR file).
    controller
        ``"ctc"`` (computed-torque), ``"mpc"`` or ``"mpc-nlpsol"`` (the same MPC posed to
        ``nlpsol``).
    options
        :class:`TrackingOptions` (period, gains, horizon, margins, noise).
    lE
        Each EE2's ramp ``(from, to)`` [m] over the trajectory's duration: one pair for every
        actuator or a mapping ``{actuator name: (from, to)}``.
    plant
        The simulated robot when it differs from the model (:func:`mismatched`); None: the model.
    dynamics
        The plant's damping and friction (default :data:`cdpr.control.plant.DEFAULT_PLANT`).
    sensors
        The winch and spring-branch encoders (default: the prototype's, 0.4 mm on lA).
    seed
        Seed of every reading's noise; None: no noise (the encoders' quantisation only).
    hold
        Time simulated after the trajectory's end [s].
    ee2
        EE2's cascade options (gains, limits; its ``dt`` and ``hold`` are set from ``options``
        and the trajectory).

    Returns
    -------
    TrackingResult

    Raises
    ------
    InvalidInputError
        Bad arguments (an unknown controller, a trajectory that is not one, lE pairs that do not
        match the actuators, a plant with other cables or actuators).
    UnreachableError, InfeasibleTensionError
        EE2's ramp refused by its planner along the desired path.
    ConvergenceError
        The plant's integration or an EKF update failed.
    """
    o = options if options is not None else TrackingOptions()
    if not isinstance(o, TrackingOptions):
        raise InvalidInputError("options", options, "a cdpr.tracking.TrackingOptions or None")
    if controller not in CONTROLLERS:
        raise InvalidInputError("controller", controller, f"one of {list(CONTROLLERS)}")
    if not isinstance(trajectory, Trajectory):
        raise InvalidInputError("trajectory", trajectory, "a cdpr.trajectory.Trajectory")
    if not (isinstance(hold, (int, float)) and math.isfinite(hold) and hold >= 0):
        raise InvalidInputError("hold", hold, "a time >= 0 [s]")
    model = load_model(robot)
    truth = model if plant is None else load_model(plant)
    if ([c.name for c in truth.cables] != [c.name for c in model.cables]
            or [a.name for a in truth.actuators] != [a.name for a in model.actuators]):
        raise InvalidInputError("plant", truth.name, "a robot with the model's cables and "
                                "actuators (same names, same order)")
    ramps = _ramps(model, lE)
    sensors = loop_sensors(sensors)
    dt, N = o.dt, o.horizon
    n = math.floor((trajectory.duration + hold) / dt + 1e-9) + 1
    t0 = float(trajectory.times[0])
    ref = trajectory.sample(t0 + dt * np.arange(n + N + 1))
    pose0 = ref.pose(0)

    # EE2's cascades (one per actuator) on the desired path
    e2 = replace(ee2 if ee2 is not None else ControlOptions(), dt=dt)
    rng = np.random.default_rng(seed) if seed is not None else None
    enc_B, enc_A = sensors.lB0, sensors.lA
    if seed is None:
        enc_B, enc_A = enc_B.with_errors(noise_sd=0.0), enc_A.with_errors(noise_sd=0.0)
    cascades = []
    for a, (lo, hi) in zip(model.actuators, ramps, strict=True):
        r = _ee2_reference(ActuatorSolver(model, a.name), lo, hi, trajectory.duration, ref, n, e2)
        ekf = FilterLoop(model, a.name, e2, pose0, sensors.lB0, sensors.lA,
                         readers=(enc_B, enc_A))
        cascades.append((a, r, ekf, CascadeController(e2)))

    # the plant at rest on the path's first pose, each EE2 at its ramp's start
    dyn = RobotDynamics(truth, dynamics if dynamics is not None else DEFAULT_PLANT)
    if dyn.options.inputs != "length":
        raise InvalidInputError("dynamics.inputs", dyn.options.inputs, "'length'")
    lay = dyn.layout
    lE0 = {a.name: lo for a, (lo, _) in zip(model.actuators, ramps, strict=True)}
    x, u = dyn.rest_state(pose0, lE=lE0 if lE0 else None, objective=o.objective)
    plant = BufferedCall(dyn.step(dt, method="rk4", substeps=dyn.rk4_substeps(dt, x, u)))
    outputs = BufferedCall(compile_function(dyn.outputs) or dyn.outputs)
    ctrl: ComputedTorque | ModelPredictive = (
        ComputedTorque(model, o) if controller == "ctc" else
        ModelPredictive(model, o, solver="nlpsol" if controller == "mpc-nlpsol" else "conic"))
    nc, k = len(model.cables), len(model.actuators)
    rec_q, rec_t = np.zeros((n, 6)), np.zeros((n, nc + 3 * k))
    rec_b = np.full((n, nc + 3 * k), np.nan)  # before each command (none at the first)
    rec_cmd = np.zeros((n, nc + k))
    rec_lE, rec_lEr, rec_lEe = np.zeros((n, k)), np.zeros((n, k)), np.zeros((n, k))
    feasible, cost = np.ones(n, bool), np.zeros(n)
    reasons: list[str] = []
    lB0 = np.array(u[nc:], dtype=float)
    q_prev, qd_est = None, np.zeros(6)
    t_prev = None
    start = time.perf_counter()
    for i in range(n):
        O, R = x[lay.slice("position")], quaternion_to_matrix(x[lay.slice("quaternion")])
        q_true = np.concatenate([O, matrix_to_euler(R)])
        rec_q[i] = q_true
        if i:
            rec_b[i] = outputs(x, u)[1]
        # 1. readings
        q_meas = q_true.copy()
        if rng is not None:
            q_meas[:3] += rng.normal(0.0, o.position_noise, 3) if o.position_noise else 0.0
            q_meas[3:] += rng.normal(0.0, o.angle_noise, 3) if o.angle_noise else 0.0
        if q_prev is not None:
            g = o.velocity_filter
            qd_est = (1 - g) * qd_est + g * (q_meas - q_prev) / dt
        q_prev = q_meas
        pose_meas = pose_vector(q_meas)
        # 2. EE2: the EKF and the cascade per actuator
        xa = np.zeros(7 * k)
        for j, (a, r, ekf, cas) in enumerate(cascades):
            C_true = x[lay.slice(f"C/{a.name}")]
            lA_true = float(np.linalg.norm(C_true - O - R @ a.A))
            zB, st = ekf.update(float(lB0[j]), lA_true, rng, pose_meas, i, i * dt)
            y = np.array(st.y, dtype=float)
            kr = min(i, r.t.size - 1)
            C_est = y[1:4]
            A_meas = pose_meas[:3] + pose_meas[3:12].reshape(3, 3, order="F") @ a.A
            xa[7 * j:7 * j + 3] = C_est
            xa[7 * j + 3:7 * j + 6] = y[0], y[5], y[6]
            xa[7 * j + 6] = np.linalg.norm(C_est - A_meas)
            bounds = r.lB0_tension_bound(kr)
            stp = cas.step(float(r.lE[kr]), float(y[0]), float(r.lB0[kr]), float(r.gain[kr]),
                           float(r.u[kr]), zB,
                           lambda raw, kr=kr, b=bounds, r=r: limit_command(
                               raw, float(r.lB0[kr]), bounds=b))
            lB0[j] += stp.u * dt
            rec_lE[i, j] = x[lay.index(f"lE/{a.name}")]
            rec_lEr[i, j], rec_lEe[i, j] = r.lE[kr], y[0]
        # 3. EE1's controller
        c0 = time.perf_counter()
        if isinstance(ctrl, ComputedTorque):
            cmd = ctrl.step(q_meas, qd_est, ref.q[i], ref.q_dot[i], ref.q_ddot[i], xa)
        else:
            cmd = ctrl.step(q_meas, qd_est, ref.q[i + 1:i + N + 1], ref.q_dot[i + 1:i + N + 1],
                            xa, tensions_prev=t_prev, L0_prev=None if t_prev is None else u[:nc])
        cost[i] = time.perf_counter() - c0
        t_prev = cmd.tensions[:nc]
        rec_cmd[i] = cmd.tensions
        u = np.concatenate([cmd.L0, lB0])
        rec_t[i] = outputs(x, u)[1]
        if not cmd.feasible:
            feasible[i] = False
            if cmd.reason not in reasons:
                reasons.append(cmd.reason)
        if i == n - 1:
            break
        # 4. the plant over dt
        try:
            x = plant(x, u)[0]
        except RuntimeError as exc:  # pragma: no cover - the compiled RK4 does not raise
            raise ConvergenceError(f"the plant's step failed after sample {i}: {exc}") from exc
        if not np.all(np.isfinite(x)):
            raise ConvergenceError(f"the plant's state is not finite after sample {i} "
                                   f"(t = {(i + 1) * dt:.4g} s): the loop went unstable")
        x[lay.slice("quaternion")] /= np.linalg.norm(x[lay.slice("quaternion")])
    wall = time.perf_counter() - start
    return TrackingResult(
        controller=controller, t=ref.t[:n] - t0, q=rec_q, q_ref=ref.q[:n], tensions=rec_t,
        tensions_before=rec_b,
        tensions_cmd=rec_cmd, tmin=np.array([c.tension_min for c in truth.cables]),
        tmax=np.array([c.tension_max for c in truth.cables]),
        winch_max=np.array([a.tension_max for a in truth.actuators]), lE=rec_lE,
        lE_ref=rec_lEr, lE_est=rec_lEe, feasible=feasible, reasons=tuple(reasons),
        compute_time=cost, wall_time=wall)


def _ee2_reference(solver: ActuatorSolver, lo: float, hi: float, duration: float,
                   ref: Any, n: int, o: ControlOptions) -> Reference:
    r"""EE2's reference along EE1's desired path: the lE ramp and its feedforward per sample.

    The feedforward ``lB0_ff`` is the inverse model at each sample's desired pose (one
    warm-started sweep, :meth:`ActuatorSolver.trajectory`); ``d lB0 / d lE`` and
    ``d tB / d lB0`` (the cascade's gain and tension bound) by a forward difference of
    ``h = 1e-5`` m in lE along the same poses. (:func:`cdpr.control.reference.plan_reference`
    plans the same reference with the folds of every pose, ~0.1 s per pose: too slow for a
    moving EE1 at every sample.)

    Raises
    ------
    UnreachableError
        A sample where the actuator has no valid equilibrium at its lE.
    """
    t = ref.t[:n] - ref.t[0]
    lE = lo + (hi - lo) * np.clip(t / duration, 0.0, 1.0)
    poses = [ref.pose(i) for i in range(n)]
    h = 1e-5 if hi >= lo else -1e-5
    st = solver.trajectory(lE, mode="inverse", poses=poses)
    st2 = solver.trajectory(lE + h, mode="inverse", poses=poses)
    bad = ~(np.asarray(st.valid, bool) & np.asarray(st2.valid, bool))
    if np.any(bad):
        i = int(np.flatnonzero(bad)[0])
        raise UnreachableError(f"lE = ({lo}, {hi}) m: actuator {solver.actuator.name!r} has no "
                               f"valid equilibrium at lE = {lE[i]:.6g} m at t = {t[i]:.4g} s "
                               f"(failed checks: {st.reasons()})",
                               limit="actuator", value=float(lE[i]), index=i, time=float(t[i]))
    lB0, lB0h = np.asarray(st.lB0, float), np.asarray(st2.lB0, float)
    tB, tBh = np.asarray(st.tension_B, float), np.asarray(st2.tension_B, float)
    a = solver.actuator
    tmax = a.tension_max if o.tension_max is None else min(o.tension_max, a.tension_max)
    return Reference(t=t, lE=lE, lB0=lB0, u=np.gradient(lB0, t), gain=(lB0h - lB0) / h,
                     tension_B=tB, dtB_dlB0=(tBh - tB) / (lB0h - lB0),
                     poses=np.array([p.as_vector() for p in poses]), tension_max=float(tmax))


def _ramps(robot: Robot, lE: Any) -> list[tuple[float, float]]:
    """One ``(from, to)`` lE pair [m] per actuator, in model order."""
    names = [a.name for a in robot.actuators]
    if isinstance(lE, Mapping):
        if set(lE) != set(names):
            raise InvalidInputError("lE", dict(lE), f"one (from, to) pair per actuator, keys "
                                    f"{names}")
        pairs = [lE[nm] for nm in names]
    else:
        pairs = [lE] * len(names)
    out = []
    for nm, p in zip(names, pairs, strict=True):
        try:
            lo, hi = (float(v) for v in p)
        except (TypeError, ValueError):
            raise InvalidInputError("lE", p, f"a pair (from, to) [m] for actuator {nm!r}") from None
        if not (math.isfinite(lo) and math.isfinite(hi) and lo > 0 and hi > 0):
            raise InvalidInputError("lE", p, f"finite lengths > 0 [m] for actuator {nm!r}")
        out.append((lo, hi))
    return out
