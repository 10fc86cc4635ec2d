"""Synthetic experiments whose truth is known: winch sweeps, the quasi-static model, encoders.

The paper's prototype runs (Section 8) drive the winch at about 18 mm/s, sampled every 0.025 s
(0.45 mm per sample), up (EE2 rises: lB0 decreases) and down, over the stretch where the spring
encoder reads 54 to 94 mm. :func:`paper_sweep` gives those winch lengths for
``sensors2018_prototype`` (0.6276 to 0.6742 m, docs/prototype.md). :func:`simulate` solves the
equilibrium of every sample (``ActuatorSolver.trajectory``, quasi-static: no dynamics, no
friction; see the options below), and :func:`measure` reads the true lengths with the
encoders (offsets, scale errors, white noise, quantisation).

Options of the generator (:func:`simulate`, :func:`synthetic_experiment`):

- ``dynamics=DynamicsOptions(...)``: the sweep is run through :mod:`cdpr.dynamics` instead (the
  ODE of node C and EE2 from the one symbolic model), from rest at the static equilibrium of the
  first winch length, at the sweep's own winch speed and sampled at its own period, with the
  options' damping and **rod friction** (viscous ``friction_viscous`` [N s/m], Coulomb
  ``friction_coulomb`` [N]). Friction on the rod makes up and down sweeps differ (hysteresis):
  at a slow, steady sweep EE2's rod balance carries ``-F_c sign(vE)`` more, i.e. EE2 weighs
  ``m_EE2 - F_c sign(vE) / (g . V)`` (tests/identify/test_generator_options.py).
- ``spring_curve=[[x, F], ...]``: the truth has a **nonlinear spring** (rows
  ``(lA - lA0 [m], force [N])``, :mod:`cdpr.spring`), set on the actuator so that the
  equilibrium, the dynamics and the identification all see that law.

:func:`measure` also reads a ``cdpr.mujoco`` ramp (the optional ``mujoco`` extra):
``measure(ramp(robot, 0.6742, 0.6276, damping_EE2=2.0), sensors, seed)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from cdpr.actuator.results import EquilibriumResult
from cdpr.actuator.solver import ActuatorSolver
from cdpr.checks import scalar
from cdpr.dynamics.model import ActuatorDynamics, DynamicsOptions
from cdpr.dynamics.simulate import DynamicRamp, simulate_ramp
from cdpr.errors import InvalidInputError, UnreachableError
from cdpr.robot import Robot
from cdpr.sensors.data import Experiment
from cdpr.sensors.encoder import Sensors

__all__ = ["PAPER_DT", "PAPER_SPEED", "SyntheticExperiment", "measure", "paper_sweep",
           "simulate", "synthetic_experiment", "with_spring_curve"]

#: Sampling period of the paper's runs [s] (Section 7).
PAPER_DT = 0.025
#: Winch speed of the paper's runs [m/s] (Sections 7, 9).
PAPER_SPEED = 0.018


def paper_sweep(direction: str = "up", lo: float = 0.6276, hi: float = 0.6742,
                speed: float = PAPER_SPEED, dt: float = PAPER_DT) -> np.ndarray:
    """Winch lengths lB0 [m] of one sweep at constant speed.

    Parameters
    ----------
    direction
        ``"up"`` (EE2 rises: lB0 from ``hi`` down to ``lo``) or ``"down"``.
    lo, hi
        Ends of the sweep [m] (default: the prototype's measured stretch).
    speed, dt
        Winch speed [m/s] and sampling period [s].
    """
    lo = scalar("lo", lo, "m", low=0.0, strict=True)
    hi = scalar("hi", hi, "m", low=lo, strict=True)
    step = scalar("speed", speed, "m/s", low=0.0, strict=True) * scalar(
        "dt", dt, "s", low=0.0, strict=True)
    x = lo + step * np.arange(int(np.floor((hi - lo) / step)) + 1)
    if direction == "up":
        return x[::-1].copy()
    if direction == "down":
        return x
    raise InvalidInputError("direction", direction, "'up' or 'down'")


def with_spring_curve(robot: Robot, spring_curve: Any,
                      actuator: str | int | None = None) -> Robot:
    """``robot`` with the actuator's spring law set to the table ``spring_curve`` (None: as is)."""
    if spring_curve is None:
        return robot
    return robot.replace_actuator(robot.actuator(actuator).name, spring_curve=spring_curve)


def simulate(robot: Robot, lB0: Any, *, actuator: str | int | None = None,
             dynamics: DynamicsOptions | None = None, spring_curve: Any = None,
             dt: float = PAPER_DT) -> EquilibriumResult | DynamicRamp:
    """The true states along the winch lengths ``lB0`` [m].

    Parameters
    ----------
    robot, lB0
        The true model and the winch lengths of the samples [m].
    actuator
        Name or index of the compliant actuator.
    dynamics
        None (default): quasi-static equilibria (a warm-started trajectory). Otherwise the
        damping and rod-friction options of a :mod:`cdpr.dynamics` simulation of the sweep:
        ``lB0`` must then be evenly spaced (a constant winch speed ``|lB0[1] - lB0[0]| / dt``),
        and the result is a :class:`cdpr.dynamics.simulate.DynamicRamp` sampled at those lB0.
    spring_curve
        Rows ``(lA - lA0 [m], force [N])`` of a nonlinear spring for the truth (None: the
        robot's own law).
    dt
        Sampling period [s] (sets the winch speed of a dynamic sweep).

    Raises
    ------
    UnreachableError
        If a sample has no equilibrium with both cables taut, or a cable goes slack in the
        dynamic sweep (nothing is dropped).
    InvalidInputError
        If a dynamic sweep's ``lB0`` is not evenly spaced.
    """
    robot = with_spring_curve(robot, spring_curve, actuator)
    if dynamics is not None:
        return _dynamic_sweep(robot, np.asarray(lB0, float), actuator, dynamics, dt)
    res = ActuatorSolver(robot, actuator).trajectory(np.asarray(lB0, float))
    bad = np.flatnonzero(~np.asarray(res.converged) | ~np.asarray(res.taut_B)
                         | ~np.asarray(res.taut_D))
    if bad.size:
        raise UnreachableError(f"no taut equilibrium at {bad.size} sample(s) of the sweep "
                               f"(first: {bad[0]})", "slack_B", index=int(bad[0]))
    return res


def _dynamic_sweep(robot: Robot, lB0: np.ndarray, actuator: str | int | None,
                   options: DynamicsOptions, dt: float) -> DynamicRamp:
    if not isinstance(options, DynamicsOptions):
        raise InvalidInputError("dynamics", options, "a cdpr.dynamics.DynamicsOptions or None")
    dt = scalar("dt", dt, "s", low=0.0, strict=True)
    step = np.diff(lB0)
    if lB0.ndim != 1 or lB0.size < 2 or not np.allclose(step, step[0], rtol=1e-9, atol=1e-12) \
            or step[0] == 0:
        raise InvalidInputError("lB0", lB0, "two or more evenly spaced winch lengths [m] for a"
                                " dynamic sweep (a constant winch speed)")
    speed = abs(float(step[0])) / dt
    ramp = simulate_ramp(ActuatorDynamics(robot, actuator, options=options), float(lB0[0]),
                         float(lB0[-1]), speed, sample_dt=dt, compare=False)
    if ramp.lB0.shape[0] != lB0.size:  # the ramp's last sample falls short of lB0[-1]
        ramp = DynamicRamp(**{k: (v[:lB0.size] if isinstance(v, np.ndarray) else v)
                              for k, v in vars(ramp).items()})
    slack = np.flatnonzero((ramp.tension_B <= 0) | (ramp.tension_D <= 0))
    if slack.size:
        raise UnreachableError(f"a cable went slack at {slack.size} sample(s) of the dynamic "
                               f"sweep (first: {slack[0]})", "slack_B", index=int(slack[0]))
    return ramp


def measure(truth: EquilibriumResult | Any, sensors: Sensors, seed: int | None, *,
            dt: float = PAPER_DT, name: str = "synthetic") -> Experiment:
    """Read a simulated sweep with the sensors: quantised, noisy readings, seeded.

    Parameters
    ----------
    truth
        True states: anything with arrays ``lB0``, ``lA``, ``lE`` [m] of one length, e.g. a
        :func:`simulate` result or a ``cdpr.mujoco`` ``RampResult``.
    sensors
        The true encoders (their offsets, scale errors and noise are the truth).
    seed
        Seed of the white noise (None: quantisation only).
    dt
        Sampling period [s].
    name
        The experiment's label.
    """
    if not isinstance(sensors, Sensors):
        raise InvalidInputError("sensors", sensors, "a cdpr.sensors.Sensors")
    for key in ("lB0", "lA", "lE"):
        if not hasattr(truth, key):
            raise InvalidInputError("truth", type(truth).__name__, "states with lB0, lA, lE [m]")
    rng = np.random.default_rng(seed)
    lE = None if sensors.lE is None else sensors.lE.read(truth.lE, rng)
    n = np.asarray(truth.lB0).shape[0]
    return Experiment(dt * np.arange(n), sensors.lB0.read(truth.lB0, rng),
                      sensors.lA.read(truth.lA, rng), lE, None, name)


@dataclass(frozen=True, eq=False)
class SyntheticExperiment:
    """An experiment with its truth: ``experiment`` (readings) and ``truth`` (states)."""

    experiment: Experiment
    truth: EquilibriumResult | DynamicRamp
    robot: Robot
    sensors: Sensors


def synthetic_experiment(robot: Robot, lB0: Any, sensors: Sensors | None = None, *,
                         seed: int | None = 0, dt: float = PAPER_DT, name: str = "synthetic",
                         actuator: str | int | None = None,
                         dynamics: DynamicsOptions | None = None,
                         spring_curve: Any = None) -> SyntheticExperiment:
    """:func:`simulate` then :func:`measure` (default sensors: the prototype's, noise-free).

    ``robot`` of the result is the truth (with ``spring_curve`` set when given).
    """
    sensors = Sensors.prototype() if sensors is None else sensors
    robot = with_spring_curve(robot, spring_curve, actuator)
    truth = simulate(robot, lB0, actuator=actuator, dynamics=dynamics, dt=dt)
    return SyntheticExperiment(measure(truth, sensors, seed, dt=dt, name=name), truth, robot,
                               sensors)
