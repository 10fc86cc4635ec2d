"""Synthetic experiments whose truth is known: winch sweeps, the quasi-static model, encoders.

The paper's prototype runs (Section 8) drive the winch at about 18 mm/s, sampled every 0.025 s
(0.45 mm per sample), up (EE2 rises: lB0 decreases) and down, over the stretch where the spring
encoder reads 54 to 94 mm. :func:`paper_sweep` gives those winch lengths for
``sensors2018_prototype`` (0.6276 to 0.6742 m, docs/prototype.md). :func:`simulate` solves the
equilibrium of every sample (``ActuatorSolver.trajectory``, quasi-static: no dynamics, no
friction), and :func:`measure` reads the true lengths with the encoders (offsets, scale errors,
white noise, quantisation).

For dynamic data, :func:`measure` also reads a ``cdpr.mujoco`` ramp (the optional ``mujoco``
extra): ``measure(ramp(robot, 0.6742, 0.6276, damping_EE2=2.0), sensors, seed)`` gives an "up"
sweep with EE2's inertia and viscous damping, which the quasi-static identification must then
explain.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from cdpr.actuator.results import EquilibriumResult
from cdpr.actuator.solver import ActuatorSolver
from cdpr.checks import scalar
from cdpr.errors import InvalidInputError, UnreachableError
from cdpr.robot import Robot
from cdpr.sensors.data import Experiment
from cdpr.sensors.encoder import Sensors

__all__ = ["PAPER_DT", "PAPER_SPEED", "SyntheticExperiment", "measure", "paper_sweep",
           "simulate", "synthetic_experiment"]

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


def simulate(robot: Robot, lB0: Any, *, actuator: str | int | None = None) -> EquilibriumResult:
    """The true equilibria along the winch lengths ``lB0`` [m] (a trajectory, warm-started).

    Raises
    ------
    UnreachableError
        If a sample has no equilibrium with both cables taut (nothing is dropped).
    """
    res = ActuatorSolver(robot, actuator).trajectory(np.asarray(lB0, float))
    bad = np.flatnonzero(~np.asarray(res.converged) | ~np.asarray(res.taut_B)
                         | ~np.asarray(res.taut_D))
    if bad.size:
        raise UnreachableError(f"no taut equilibrium at {bad.size} sample(s) of the sweep "
                               f"(first: {bad[0]})", "slack_B", index=int(bad[0]))
    return res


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
    truth: EquilibriumResult
    robot: Robot
    sensors: Sensors


def synthetic_experiment(robot: Robot, lB0: Any, sensors: Sensors | None = None, *,
                         seed: int | None = 0, dt: float = PAPER_DT, name: str = "synthetic",
                         actuator: str | int | None = None) -> SyntheticExperiment:
    """:func:`simulate` then :func:`measure` (default sensors: the prototype's, noise-free)."""
    sensors = Sensors.prototype() if sensors is None else sensors
    truth = simulate(robot, lB0, actuator=actuator)
    return SyntheticExperiment(measure(truth, sensors, seed, dt=dt, name=name), truth, robot,
                               sensors)
