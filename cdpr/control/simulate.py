"""Closed-loop control of EE2 simulated on the dynamic model with the sensors in the loop.

At every sample ``t_k`` (period ``options.dt``):

1. the encoders (:class:`cdpr.sensors.encoder.Encoder`, seeded noise) read the true lB0 and lA of
   the dynamic state (:class:`cdpr.dynamics.model.ActuatorDynamics`);
2. the EKF (:class:`cdpr.estimation.ekf.QuasiStaticEKF`, one compiled update through its
   :class:`~cdpr.estimation.ekf.FilterStepper`) estimates lE and its sd;
3. the cascade controller (:class:`cdpr.control.controller.CascadeController`) computes the
   winch command: feedforward + outer PI on the estimated lE, limited so that the model's
   predicted tB stays within the tension limit, then (EE1's priority) so that EE1's ordinary
   cables stay tension-feasible (:func:`cdpr.statics.equilibrium.solve_robot` at the command;
   if not, bisection towards the feedforward, which was checked feasible, and the sample is
   flagged); the winch's PID gives the speed within its speed and acceleration limits;
4. the plant is integrated to ``t_{k+1}`` with that speed held: EE1 held at its pose (CVODES,
   :class:`cdpr.control.plant.ActuatorPlant`) or, when EE1 moves, the whole robot in motion
   (:class:`cdpr.control.plant.RobotPlant`, EE1's cables on the path's static plan).

The readings and the EKF's update are :class:`cdpr.control.readings.FilterLoop`'s (its random walk
of lB0 per sample ``max(1 mm, v_max dt)``, its gate and outlier handling ``options.gate`` and
``options.outliers``); gated readings are flagged per sample. The period is
checked before the run (:mod:`cdpr.control.sampling`); the plant's own limits (spring range,
slack, rod ends, winch tension) and a limit cycle are flagged in the result
(:meth:`~cdpr.control.result.ControlResult.violations`, :meth:`~.ControlResult.warnings`).

Plant/model mismatch: with ``plant=`` a second robot, the dynamics, its initial rest state and the
sensors' truths are the plant's, while the planner's feedforward, the sensitivities, the tension
clamp, EE1's feasibility and the EKF use the nominal ``robot`` (the controller's model). The
default (``plant=None``, or the same robot) is the matched case, unchanged.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from cdpr.actuator.solver import ActuatorSolver
from cdpr.control.controller import CascadeController
from cdpr.control.options import ControlOptions
from cdpr.control.plant import DEFAULT_DYNAMICS, DEFAULT_PLANT, ActuatorPlant, RobotPlant
from cdpr.control.readings import FilterLoop, loop_sensors
from cdpr.control.reference import ee1_feasibility, limit_command, plan_reference
from cdpr.control.result import ControlResult
from cdpr.control.sampling import check_modes, plant_modes
from cdpr.dynamics.model import ActuatorDynamics, DynamicsOptions
from cdpr.dynamics.state import RobotDynamicsOptions
from cdpr.errors import ConvergenceError, InvalidInputError
from cdpr.io.examples import load_model
from cdpr.pose import Pose
from cdpr.robot import Robot
from cdpr.sensors.encoder import Encoder, Sensors

__all__ = ["PLANTS", "simulate_control"]

#: The plant models of :func:`simulate_control` (``plant_model=``), ``"auto"`` choosing one.
PLANTS = ("auto", "actuator", "robot")


def simulate_control(robot: Robot | str, lE_from: float, lE_to: float, speed: float, *,
                     options: ControlOptions | None = None,
                     dynamics: DynamicsOptions | RobotDynamicsOptions | None = None,
                     sensors: Sensors | None = None,
                     seed: int | None = 0, ee1_path: Callable[[float], Pose] | None = None,
                     actuator: str | int | None = None, plant: Robot | str | None = None,
                     hold: Any = None, plant_model: str = "auto", reltol: float = 1e-8,
                     abstol: float = 1e-10) -> ControlResult:
    """Track ``lE_from -> lE_to`` at ``speed`` in closed loop (see the module docstring).

    Parameters
    ----------
    robot
        The robot (or a model file / built-in example name). Its ordinary cables, if any, must
        stay tension-feasible for EE1 (checked at every sample, EE1 first).
    lE_from, lE_to
        EE2's start and end along the rod [m].
    speed
        EE2's speed along the rod [m/s].
    options
        Controller options (gains, limits, period, hold, anti-windup).
    dynamics
        Damping and friction of the simulated plant: the actuator's
        (:class:`~cdpr.dynamics.DynamicsOptions`, default :data:`DEFAULT_DYNAMICS`; with
        ``plant_model="robot"`` the whole robot's :data:`~cdpr.control.plant.DEFAULT_PLANT` with
        these actuator options) or, with ``plant_model="robot"``, the whole robot's
        (:class:`~cdpr.dynamics.RobotDynamicsOptions`, its ``inputs`` set to ``"rate"``).
    sensors
        The encoders (winch lB0 and spring branch lA); default the prototype's winch encoder and
        LX-EP-40 with 0.4 mm of noise. The EKF uses the same models.
    seed
        Seed of the readings' noise; None: no noise (quantisation only).
    ee1_path
        EE1's pose as a function of time [s]; None: the model's pose, fixed.
    actuator
        Name or index of the controlled compliant actuator (default: the only one).
    hold
        Robots with several compliant actuators: where the *other* actuators' EE2s stay, lE [m]
        (one value for all, or a mapping ``{name: lE}`` naming each other actuator). Their winches
        are held at the lengths that put them there at EE1's first pose (inverse model), and
        EE1's tension feasibility (``solve_robot``) includes every actuator at every sample.
        Must be None for a robot with one actuator.
    plant
        The simulated robot when it differs from the controller's model ``robot`` (a model file
        or example name, or a Robot, e.g. ``robot.replace_actuator(EA_B=0.7 * EA_B)``): the
        dynamics and the sensors' truths are the plant's, everything the controller computes
        (feedforward, gains, clamps, EKF, EE1's check) the nominal robot's. It must have the
        same actuator (by name). None: the nominal robot (no mismatch).
    plant_model
        ``"actuator"``: the actuator's dynamics with EE1 held at each sample's pose
        (:class:`~cdpr.control.plant.ActuatorPlant`, CVODES); ``"robot"``: the whole robot in
        motion (:class:`~cdpr.control.plant.RobotPlant`: EE1 moved by its cables on the path's
        static plan, EE2 riding on it; compiled RK4); ``"auto"`` (default): ``"robot"`` when
        ``ee1_path`` is given and the robot has ordinary cables, else ``"actuator"`` (whose
        answers with EE1 still are unchanged).
        A held pose that jumps at every sample stretches or slackens the branches by the jump
        (see :mod:`cdpr.control.plant`): the robot plant is the one for a moving EE1.
    reltol, abstol
        The actuator plant's integrator tolerances.

    Returns
    -------
    ControlResult

    Raises
    ------
    InvalidInputError, UnreachableError, InfeasibleTensionError
        Refused before simulating (:func:`cdpr.control.reference.plan_reference`); a period
        ``options.dt`` that does not sample the plant's modes (:mod:`cdpr.control.sampling`,
        rule 2) is refused on ``dt`` before the dynamics are integrated.
    ConvergenceError
        If the integrator or the filter fails.
    """
    robot = load_model(robot)
    plant = robot if plant is None else _load_plant(plant)
    o = options if options is not None else ControlOptions()
    sensors = loop_sensors(sensors)
    kind = _plant_kind(plant_model, ee1_path, robot)
    actuator_dynamics, robot_dynamics = _dynamics_options(dynamics, kind)
    solver = ActuatorSolver(robot, actuator)
    held = _held_winches(robot, solver.actuator.name, hold, ee1_path)
    matched = plant is robot or plant == robot
    plant_solver = solver if matched else _plant_solver(plant, solver.actuator.name)
    ref = plan_reference(solver, lE_from, lE_to, speed, options=o, ee1_path=ee1_path,
                         robot=robot, held=held)
    pose0 = Pose.from_vector(ref.poses[0])
    dyn = ActuatorDynamics(plant, solver.actuator.name, options=actuator_dynamics, pose=pose0)
    # the plant may break its own limits (flagged in the result): only a rest state is needed
    st0 = plant_solver.predict(float(ref.lB0[0]), pose=pose0, strict=False)
    if not bool(st0.converged):
        raise ConvergenceError(f"the plant has no static equilibrium at the plan's first winch "
                               f"length lB0 = {float(ref.lB0[0]):.6g} m to start from")
    _check_period(dyn, plant_solver, ref.lB0, st0, pose0, o.dt)
    if kind == "actuator":
        sim: ActuatorPlant | RobotPlant = ActuatorPlant(
            dyn, dyn.rest_state(float(ref.lB0[0]), float(st0.lE), np.asarray(st0.C)), o.dt,
            reltol, abstol)
    else:
        sim = RobotPlant(plant, robot, solver.actuator.name, held, ref, o.dt, robot_dynamics)
    rng = np.random.default_rng(seed) if seed is not None else None
    enc_B, enc_A = sensors.lB0, sensors.lA
    if seed is None:
        enc_B, enc_A = enc_B.with_errors(noise_sd=0.0), enc_A.with_errors(noise_sd=0.0)
    ekf = FilterLoop(robot, solver.actuator.name, o, pose0, enc_B, enc_A)
    ctrl = CascadeController(o)
    moving = ee1_path is not None
    check_ee1 = bool(robot.cables)
    n = ref.t.size
    rec = {k: np.zeros(n) for k in ("lE_true", "lE_est", "lE_sigma", "lB0_cmd", "lB0_true", "u",
                                    "tension_B", "tension_A", "tension_D", "tB_pred",
                                    "ee1_margin", "lA_true", "cable_margin", "ee1_offset")}
    flags = {k: np.zeros(n, bool) for k in ("tension_limited", "speed_limited", "accel_limited",
                                            "ee1_limited", "lB0_gated", "lA_gated")}
    feasible = np.ones(n, bool)
    for k in range(n):
        pose = ref.poses[k]
        y = sim.outputs(ctrl.u_prev, pose)  # lA (geometry), tA, tB, tD
        zB, stepper = ekf.update(sim.lB0, y[0], rng, pose if moving else None, k,
                                 float(ref.t[k]))
        lE_est = float(stepper.y[0])
        flags["lB0_gated"][k], flags["lA_gated"][k] = stepper.gated > 0.5
        rec["lA_true"][k] = y[0]
        seen: dict[float, tuple[bool, float]] = {}  # EE1's verdicts at this sample's pose

        def feasibility(lB0: float, pose: np.ndarray = pose,
                        seen: dict[float, tuple[bool, float]] = seen) -> tuple[bool, float]:
            if lB0 not in seen:
                seen[lB0] = ee1_feasibility(robot, pose, lB0, actuator=solver.actuator.name,
                                            held=held)
            return seen[lB0]

        def limit(raw: float, k: int = k, pose: np.ndarray = pose,
                  feasibility: Callable[[float], tuple[bool, float]] = feasibility
                  ) -> tuple[float, tuple[str, ...]]:
            return limit_command(raw, float(ref.lB0[k]), bounds=ref.lB0_tension_bound(k),
                                 robot=robot if check_ee1 else None, pose=pose,
                                 actuator=solver.actuator.name, held=held,
                                 feasibility=feasibility)

        step = ctrl.step(float(ref.lE[k]), lE_est, float(ref.lB0[k]), float(ref.gain[k]),
                         float(ref.u[k]), zB, limit)
        flags["tension_limited"][k] = "tension" in step.limits
        flags["ee1_limited"][k] = "ee1" in step.limits
        flags["speed_limited"][k], flags["accel_limited"][k] = (step.speed_limited,
                                                                 step.accel_limited)
        if check_ee1:  # the command's verdict, solved once (limit_command asked it already)
            feasible[k], rec["ee1_margin"][k] = feasibility(step.lB0_cmd)
        else:
            rec["ee1_margin"][k] = np.nan
        rec["tB_pred"][k] = (ref.tension_B[k] + ref.dtB_dlB0[k] * (step.lB0_cmd - ref.lB0[k]))
        y = sim.outputs(step.u, pose)  # tensions with the applied speed
        for name, v in (("lE_true", sim.lE), ("lE_est", lE_est), ("lE_sigma", stepper.sigma[0]),
                        ("lB0_cmd", step.lB0_cmd), ("lB0_true", sim.lB0), ("u", step.u),
                        ("tension_A", y[1]), ("tension_B", y[2]), ("tension_D", y[3])):
            rec[name][k] = v
        if kind == "robot":  # EE1 in the plant: its cables' bounds and its offset from the path
            rec["cable_margin"][k], rec["ee1_offset"][k] = sim.cable_margin(), sim.ee1_offset(pose)
        if k == n - 1:
            break
        sim.advance(step.u, pose, k)
    return ControlResult(
        t=ref.t, lE_ref=ref.lE, lE_true=rec["lE_true"], lE_est=rec["lE_est"],
        lE_sigma=rec["lE_sigma"], lB0_ff=ref.lB0, lB0_cmd=rec["lB0_cmd"],
        lB0_true=rec["lB0_true"], u=rec["u"], tension_B=rec["tension_B"],
        tension_A=rec["tension_A"], tension_D=rec["tension_D"],
        tension_B_predicted=rec["tB_pred"], ee1_feasible=feasible, ee1_margin=rec["ee1_margin"],
        tension_max=ref.tension_max, v_max=o.v_max, a_max=o.a_max,
        lE_sensor_sd=_lE_sensor_sd(solver, float(rec["lB0_true"][-1]), enc_A, pose0),
        lA_true=rec["lA_true"], lA_range=plant_solver.actuator.lA_range,
        rod_length=float(plant_solver.actuator.rod_length), **flags,
        **({"cable_margin": rec["cable_margin"], "ee1_offset": rec["ee1_offset"]}
           if kind == "robot" else {}))


def _check_period(dyn: ActuatorDynamics, solver: ActuatorSolver, lB0: np.ndarray, first: Any,
                  pose: Pose, dt: float) -> None:
    """Rule 2 of :mod:`cdpr.control.sampling` at the plan's first and last winch lengths."""
    for k, st in ((0, first), (-1, None)):
        st = st if st is not None else solver.predict(float(lB0[k]), pose=pose, strict=False)
        if bool(st.converged):
            check_modes(plant_modes(dyn, float(lB0[k]), float(st.lE), np.asarray(st.C),
                                    pose.as_vector()), dt)


def _plant_kind(plant_model: Any, ee1_path: Any, robot: Robot) -> str:
    """``"actuator"`` or ``"robot"`` from :func:`simulate_control`'s ``plant_model``."""
    if not isinstance(plant_model, str) or plant_model not in PLANTS:
        raise InvalidInputError("plant_model", plant_model, f"one of {list(PLANTS)}")
    if plant_model == "auto":
        return "robot" if ee1_path is not None and robot.cables else "actuator"
    if plant_model == "robot" and not robot.cables:
        raise InvalidInputError("plant_model", plant_model, f"'actuator': robot {robot.name!r} "
                                "has no ordinary cables to move EE1")
    return plant_model


def _dynamics_options(dynamics: Any, kind: str) -> tuple[DynamicsOptions, RobotDynamicsOptions]:
    """The actuator's and the whole robot's dynamics options of :func:`simulate_control`."""
    if dynamics is None:
        return DEFAULT_DYNAMICS, DEFAULT_PLANT
    if isinstance(dynamics, DynamicsOptions):
        return dynamics, RobotDynamicsOptions(actuator=dynamics,
                                              damping_cables=DEFAULT_PLANT.damping_cables)
    if isinstance(dynamics, RobotDynamicsOptions) and kind == "robot":
        return dynamics.actuator, dynamics
    raise InvalidInputError("dynamics", dynamics, "a cdpr.dynamics.DynamicsOptions, None, or "
                            "with plant_model='robot' a cdpr.dynamics.RobotDynamicsOptions")


def _held_winches(robot: Robot, name: str, hold: Any,
                  ee1_path: Callable[[float], Pose] | None) -> dict[str, float] | None:
    """The other actuators' winch lengths [m] that hold their EE2s at ``hold`` (lE [m])."""
    others = [a.name for a in robot.actuators if a.name != name]
    if not others:
        if hold is not None:
            raise InvalidInputError("hold", hold, "None: the robot has no other compliant "
                                    "actuator to hold")
        return None
    if hold is None:
        raise InvalidInputError("hold", None, f"the lE [m] at which the other actuators {others} "
                                "stay (one value, or a mapping {name: lE})")
    if isinstance(hold, Mapping):
        if set(map(str, hold)) != set(others):
            raise InvalidInputError("hold", dict(hold), f"one lE [m] per other actuator, keys "
                                    f"{others}")
        values = {k: hold[k] for k in others}
    else:
        values = dict.fromkeys(others, hold)
    pose = robot.pose if ee1_path is None else ee1_path(0.0)
    if not isinstance(pose, Pose):
        raise InvalidInputError("ee1_path", ee1_path, "a function of t [s] returning a cdpr.Pose")
    held = {}
    for k, lE in values.items():
        try:
            lE = float(lE)
        except (TypeError, ValueError):
            raise InvalidInputError("hold", hold, f"a finite lE [m] for actuator {k!r}") from None
        held[k] = float(ActuatorSolver(robot, k).inverse(lE, pose=pose).lB0)
    return held


def _load_plant(plant: object) -> Robot:
    """The plant robot from a Robot, a model file or an example name."""
    if not isinstance(plant, (Robot, str, Path)):
        raise InvalidInputError("plant", plant, "a cdpr.Robot, a model file or example name, "
                                "or None")
    return load_model(plant)


def _plant_solver(plant: Robot, name: str) -> ActuatorSolver:
    """The plant's solver for its initial rest state (its actuator ``name``, as the model's)."""
    if name not in [a.name for a in plant.actuators]:
        raise InvalidInputError("plant", plant.name, f"a robot with the model's actuator {name!r}")
    return ActuatorSolver(plant, name)


def _lE_sensor_sd(solver: ActuatorSolver, lB0: float, enc: Encoder, pose: Pose) -> float:
    """``|d lE / d lA| sd(lA)`` at the static equilibrium of ``lB0`` [m] (NaN if none)."""
    st = solver.predict(lB0, pose=pose, strict=False)
    if not bool(st.valid):
        return float("nan")
    sens = solver.sensitivity(lB0, float(st.lA), pose=pose)
    return float(abs(sens.dlE_dlA) * enc.sd)
