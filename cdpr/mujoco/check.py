"""Independent multibody check of the compliant actuator in MuJoCo (stands in for MSC ADAMS).

The paper (Section 7) checks its kinetostatic model against an MSC ADAMS multibody model. This
module builds the same mechanism in MuJoCo, from a :class:`~cdpr.robot.Robot`, and finds its static
equilibrium with MuJoCo's own force computation, so that cdpr's equations can be checked against a
model that shares none of their code.

The MuJoCo model and how its equilibrium is found are described in :mod:`cdpr.mujoco.model`
(:class:`MujocoActuatorModel`); the settled states and ramps are in :mod:`cdpr.mujoco.results`.
This module runs the checks on it: one winch length (:func:`settle`), a sequence of them continued
from each other (:func:`sweep`), a dynamic winch ramp (:func:`ramp`), and the comparison with
cdpr's results (:func:`to_equilibrium_result`). Everything is re-exported here.

MuJoCo is an optional dependency: ``pip install "cdpr[mujoco]"``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from cdpr.errors import ConvergenceError, InvalidInputError
from cdpr.mujoco.model import (
    DEFAULT_TOLERANCE,
    MujocoActuatorModel,
)
from cdpr.mujoco.results import MujocoEquilibrium, RampResult, branch_tensions
from cdpr.robot import Robot

__all__ = ["ramp", "settle", "sweep"]


# ---------------------------------------------------------------------- public functions
def settle(
    robot: Robot,
    lB0: float,
    *,
    actuator: str | int | None = None,
    initial: MujocoEquilibrium | np.ndarray | None = None,
    tol: float = DEFAULT_TOLERANCE,
    tiny_mass: float = 1e-4,
    compensate_tiny_mass: bool = True,
    strict: bool = True,
) -> MujocoEquilibrium:
    """Settle the MuJoCo model of the compliant actuator at one winch length ``lB0``.

    Parameters
    ----------
    robot
        The robot, EE1 fixed at ``robot.pose``.
    lB0
        Unstretched winch cable length B-C [m].
    actuator
        Name or index of the compliant actuator (the only one when ``None``).
    initial
        Starting state (a previous result or ``q = (C_x, C_y, C_z, lE)`` [m]); default: C on the
        line from B towards D with EE2 at mid-rod, then a damped dynamic settle.
    tol
        Tolerance on the infinity norm of the generalised-force residual [N].
    tiny_mass, compensate_tiny_mass
        See :class:`MujocoActuatorModel`.
    strict
        Raise :class:`~cdpr.errors.ConvergenceError` when the tolerance is not reached.

    Returns
    -------
    MujocoEquilibrium
        The settled state.

    Raises
    ------
    MujocoNotInstalledError
        If MuJoCo is not installed (``pip install "cdpr[mujoco]"``).
    ConvergenceError
        If the residual stays above ``tol`` and ``strict`` is True.

    """
    # a one-value sweep with the dynamic settle (the default of MujocoActuatorModel.solve)
    return sweep(
        robot, [lB0], actuator=actuator, initial=initial, tol=tol, dynamic=True,
        tiny_mass=tiny_mass, compensate_tiny_mass=compensate_tiny_mass, strict=strict,
    )[0]


def sweep(
    robot: Robot,
    lB0_values: Sequence[float] | np.ndarray,
    *,
    actuator: str | int | None = None,
    initial: MujocoEquilibrium | np.ndarray | None = None,
    tol: float = DEFAULT_TOLERANCE,
    dynamic: bool = False,
    tiny_mass: float = 1e-4,
    compensate_tiny_mass: bool = True,
    strict: bool = True,
) -> list[MujocoEquilibrium]:
    """Settle along a sequence of winch lengths, each state continued from the previous one.

    Like the paper's slow winch ramp: the first state is settled dynamically (unless ``initial``
    is given), every following one starts from its predecessor.

    Parameters
    ----------
    robot
        The robot, EE1 fixed at ``robot.pose``.
    lB0_values
        Unstretched winch cable lengths [m], in the order they are visited.
    actuator
        Name or index of the compliant actuator.
    initial
        Starting state for the first value (see :func:`settle`).
    tol
        Tolerance on the generalised-force residual [N].
    dynamic
        Run a damped dynamic settle before every polish (always for the first value without
        ``initial``, and whenever Newton alone fails).
    tiny_mass, compensate_tiny_mass
        See :class:`MujocoActuatorModel`.
    strict
        Raise :class:`~cdpr.errors.ConvergenceError` when the tolerance is not reached.

    Returns
    -------
    list of MujocoEquilibrium
        One state per value of ``lB0_values``.

    """
    model = MujocoActuatorModel(
        robot, actuator, tiny_mass=tiny_mass, compensate_tiny_mass=compensate_tiny_mass
    )
    q: np.ndarray | None = initial.qpos if isinstance(initial, MujocoEquilibrium) else initial
    out: list[MujocoEquilibrium] = []
    for lB0 in np.asarray(lB0_values, dtype=float):
        res = model.solve(float(lB0), q, tol=tol, dynamic=dynamic or q is None, strict=strict)
        out.append(res)
        q = res.qpos
    return out


def ramp(
    robot: Robot,
    lB0_start: float,
    lB0_end: float,
    speed: float = 0.018,
    *,
    actuator: str | int | None = None,
    sample_dt: float = 0.025,
    hold: float = 0.0,
    damping_C: float = 0.0,
    damping_EE2: float = 0.0,
    timestep: float | None = None,
    tiny_mass: float = 1e-4,
    compensate_tiny_mass: bool = True,
    compare: bool = True,
    tol: float = DEFAULT_TOLERANCE,
) -> RampResult:
    """Dynamic winch ramp: lB0 changes at ``speed`` from a settled start; sample lE(t).

    The system starts at rest in static equilibrium at ``lB0_start``; the winch then changes
    ``lB0`` linearly in time (updated every integration step) until ``lB0_end``, then holds it for
    ``hold`` seconds. No damping by default (the paper's EE2 slides without friction).

    Parameters
    ----------
    robot
        The robot, EE1 fixed at ``robot.pose``.
    lB0_start, lB0_end
        Unstretched winch cable length at the start and at the end of the ramp [m].
    speed
        Winch speed ``|d lB0 / dt|`` [m/s] (paper: about 0.018 m/s).
    actuator
        Name or index of the compliant actuator.
    sample_dt
        Sampling period of the output [s] (paper: 0.025 s).
    hold
        Time [s] simulated after the ramp, ``lB0`` held at ``lB0_end``.
    damping_C, damping_EE2
        Viscous damping [N s/m] on C's slide joints and EE2's slide joint during the ramp.
    timestep
        Integration step [s], default as :class:`MujocoActuatorModel`.
    tiny_mass, compensate_tiny_mass
        See :class:`MujocoActuatorModel`.
    compare
        Also compute the settled lE at every sampled lB0 (``lE_quasi_static``).
    tol
        Tolerance of the static solves [N].

    Returns
    -------
    RampResult
        The samples, with the quasi-static reference when ``compare`` is True.

    """
    if not (speed > 0 and math.isfinite(speed)):
        raise InvalidInputError("speed", speed, "a finite number > 0 [m/s]")
    if not (sample_dt > 0 and math.isfinite(sample_dt)):
        raise InvalidInputError("sample_dt", sample_dt, "a finite number > 0 [s]")
    model = MujocoActuatorModel(
        robot,
        actuator,
        tiny_mass=tiny_mass,
        compensate_tiny_mass=compensate_tiny_mass,
        timestep=timestep,
        lB0_min=min(lB0_start, lB0_end),
    )
    if timestep is None:  # a whole number of steps per sample
        model.model.opt.timestep = sample_dt / math.ceil(sample_dt / model.timestep)
    start = model.solve(lB0_start, tol=tol)
    mj, m, d = model._mj, model.model, model.data
    model.set_damping(damping_C, damping_EE2)
    d.qpos[:] = start.qpos
    d.qvel[:] = 0.0
    d.time = 0.0
    mj.mj_forward(m, d)
    direction = 1.0 if lB0_end >= lB0_start else -1.0
    t_ramp = abs(lB0_end - lB0_start) / speed
    t_total = t_ramp + hold
    dt = model.timestep
    n_steps = math.ceil(t_total / dt - 1e-9)
    steps_per_sample = max(1, round(sample_dt / dt))
    EA_B = model.act.EA_B
    stiff, rest = m.tendon_stiffness, m.tendon_lengthspring

    def lB0_at(t: float) -> float:
        return lB0_start + direction * speed * min(t, t_ramp)

    rows: list[tuple[Any, ...]] = []

    def record() -> None:
        rows.append(
            (d.time, lB0_at(d.time), d.qpos[3], *d.ten_length[:3],
             d.site("C").xpos.copy(), d.site("D").xpos.copy())
        )

    record()
    for k in range(1, n_steps + 1):
        # the force at step k is evaluated at time (k - 1) dt
        lB0 = lB0_at((k - 1) * dt)
        stiff[0] = EA_B / lB0
        rest[0, 1] = lB0
        mj.mj_step(m, d)
        if k % steps_per_sample == 0 or k == n_steps:
            record()
        if not np.all(np.isfinite(d.qpos)):
            raise ConvergenceError("MuJoCo ramp diverged (non-finite state)")
    t, lB0s, lE, lB, lD, lA = (np.array([r[i] for r in rows], dtype=float) for i in range(6))
    C = np.array([r[6] for r in rows])
    D = np.array([r[7] for r in rows])
    a = model.act
    tA, tB, tD = branch_tensions(a, lB0s, lA, lB, lD)
    lE_qs = np.full_like(lE, np.nan)
    if compare:
        static = sweep(
            robot, lB0s, actuator=actuator, initial=start, tol=tol, tiny_mass=tiny_mass,
            compensate_tiny_mass=compensate_tiny_mass,
        )
        lE_qs = np.array([s.lE for s in static])
    return RampResult(
        t=t,
        lB0=lB0s,
        lE=lE,
        lA=lA,
        lB=lB,
        lD=lD,
        tension_A=tA,
        tension_B=tB,
        tension_D=tD,
        C=C,
        D=D,
        speed=float(speed),
        lE_quasi_static=lE_qs,
    )
