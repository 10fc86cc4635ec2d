"""Winch ramps simulated on :class:`cdpr.dynamics.model.ActuatorDynamics` (issue 14, part 1).

:func:`simulate_ramp` starts at rest in the static equilibrium of ``lB0_start``
(:meth:`cdpr.actuator.solver.ActuatorSolver.predict`), moves the winch at a constant speed to
``lB0_end`` and optionally holds it; it samples lE, C, lA and the tensions, and the quasi-static
lE at the same winch lengths (the paper's kinetostatic assumption) for the comparison.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cdpr.actuator.solver import ActuatorSolver
from cdpr.checks import scalar
from cdpr.dynamics.model import ActuatorDynamics
from cdpr.errors import ConvergenceError, InvalidInputError

__all__ = ["DynamicRamp", "simulate_ramp"]


@dataclass(frozen=True)
class DynamicRamp:
    """Samples of a simulated winch ramp (SI units; one row per sample time).

    Attributes
    ----------
    t
        Sample times [s].
    lB0, lE, lA
        Winch unstretched length, EE2's position on the rod, spring branch length [m].
    vE
        EE2's speed along the rod [m/s].
    C
        Node C in {F} [m], shape (n, 3).
    tension_A, tension_B, tension_D
        Branch tensions [N] (damping included).
    lE_quasi_static
        The static lE at the same lB0 (NaN when not computed) [m].
    speed
        Winch speed [m/s].
    """

    t: np.ndarray
    lB0: np.ndarray
    lE: np.ndarray
    lA: np.ndarray
    vE: np.ndarray
    C: np.ndarray
    tension_A: np.ndarray
    tension_B: np.ndarray
    tension_D: np.ndarray
    lE_quasi_static: np.ndarray
    speed: float

    @property
    def lE_error(self) -> np.ndarray:
        """Dynamic minus quasi-static lE [m]."""
        return self.lE - self.lE_quasi_static


def _grid(t_ramp: float, t_total: float, sample_dt: float) -> np.ndarray:
    n = math.floor(t_total / sample_dt + 1e-9)
    return np.arange(n + 1) * sample_dt


def simulate_ramp(dynamics: ActuatorDynamics, lB0_start: float, lB0_end: float,
                  speed: float = 0.018, *, sample_dt: float = 0.025, hold: float = 0.0,
                  compare: bool = True, reltol: float = 1e-10, abstol: float = 1e-12,
                  plugin: str = "cvodes") -> DynamicRamp:
    """Integrate a winch ramp from rest at the static equilibrium of ``lB0_start``.

    Parameters
    ----------
    dynamics
        The ODE (its robot, pose and options).
    lB0_start, lB0_end
        Winch unstretched length at the start and end of the ramp [m].
    speed
        Winch speed ``|d lB0/dt|`` [m/s].
    sample_dt
        Output period [s]; the ramp's end is an extra integration break (not a sample unless it
        falls on one).
    hold
        Time [s] simulated after the ramp with the winch held.
    compare
        Also compute the quasi-static lE at every sampled lB0 (``ActuatorSolver.trajectory``).
    reltol, abstol, plugin
        Integrator tolerances and CasADi plugin (``"cvodes"`` or ``"idas"``).

    Returns
    -------
    DynamicRamp
        The samples.

    Raises
    ------
    InvalidInputError
        For a non-positive speed, sample period or a negative hold.
    ConvergenceError
        If the integrator fails.
    """
    lB0_start = scalar("lB0_start", lB0_start, "m", low=0.0, strict=True)
    lB0_end = scalar("lB0_end", lB0_end, "m", low=0.0, strict=True)
    speed = scalar("speed", speed, "m/s", low=0.0, strict=True)
    sample_dt = scalar("sample_dt", sample_dt, "s", low=0.0, strict=True)
    hold = scalar("hold", hold, "s", low=0.0)
    solver = ActuatorSolver(dynamics.robot, dynamics.actuator.name)
    st = solver.predict(lB0_start, pose=dynamics.pose, strict=False)
    if not bool(st.converged):
        raise ConvergenceError(f"no static equilibrium to start from at lB0 = {lB0_start} m")
    x = dynamics.rest_state(lB0_start, float(st.lE), np.asarray(st.C))
    direction = 1.0 if lB0_end >= lB0_start else -1.0
    t_ramp = abs(lB0_end - lB0_start) / speed
    t_total = t_ramp + hold
    if t_total <= 0:
        raise InvalidInputError("lB0_end", lB0_end, "different from lB0_start or hold > 0")
    samples = _grid(t_ramp, t_total, sample_dt)
    pose = dynamics.pose.as_vector()
    states = [x]
    phases = [(0.0, min(t_ramp, t_total), direction * speed), (t_ramp, t_total, 0.0)]
    for t0, t1, u in phases:
        if t1 <= t0 + 1e-12:
            continue
        inside = samples[(samples > t0 + 1e-12) & (samples < t1 - 1e-12)]
        grid = np.concatenate([[t0], inside, [t1]])
        F = dynamics.integrator(grid, plugin=plugin, reltol=reltol, abstol=abstol)
        try:
            out = np.array(F(x0=x, p=np.concatenate([[u], pose]))["xf"])
        except RuntimeError as exc:
            raise ConvergenceError(f"the {plugin} integrator failed: {exc}") from exc
        x = out[:, -1]
        on_samples = np.isclose(grid[1:], samples[:, None], atol=1e-9).any(axis=0)
        states.extend(out[:, k] for k in np.flatnonzero(on_samples))
    X = np.array(states)
    t = samples[: len(X)]
    speeds = np.where(t < t_ramp, direction * speed, 0.0)
    Y = np.array([np.array(dynamics.outputs(X[k], speeds[k], pose)).ravel()
                  for k in range(len(X))])
    lE_qs = np.full(len(X), np.nan)
    if compare:
        res = solver.trajectory(X[:, 8], poses=dynamics.pose)
        lE_qs = np.where(res.converged, np.asarray(res.lE), np.nan)
    return DynamicRamp(t=t, lB0=X[:, 8], lE=X[:, 3], lA=Y[:, 0], vE=X[:, 7], C=X[:, 0:3],
                       tension_A=Y[:, 1], tension_B=Y[:, 2], tension_D=Y[:, 3],
                       lE_quasi_static=lE_qs, speed=speed)
