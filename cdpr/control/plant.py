r"""The plants :func:`cdpr.control.simulate.simulate_control` closes its loop on.

- :class:`ActuatorPlant`: the compliant actuator alone (:class:`cdpr.dynamics.model.ActuatorDynamics`,
  CVODES), EE1 *held* at each sample's pose over the step. Exact when EE1 stays still; when EE1
  moves, its pose jumps at every sample while node C and EE2 stay where the last step left them
  (C at rest in {F}), so the branches are stretched or slackened by the jump: on eight_cable,
  EE1 at 0.2 m/s along -x with ``dt = 0.02`` s, the plain cable C-D reads slack at every sample
  of the motion (15 of 24), an artefact of the held pose, not of the mechanism.
- :class:`RobotPlant`: the whole robot in motion (:class:`cdpr.dynamics.robot.RobotDynamics`,
  length rates as inputs, a compiled RK4 step): EE1 is moved by its ordinary cables, each EE2
  rides on it (its inertia and the rod's reaction on EE1), node C moves with EE1. EE1's winches
  follow the *static plan* of the path, open loop: at each sample ``k`` the ordinary cables'
  unstretched lengths ``L0_k`` of the controller's model at the path's pose (the tensions of
  :func:`cdpr.statics.equilibrium.solve_robot` with the planned winch length at the tension
  segment's capacity-margin point, the most room for the dynamic tensions; each elastic law,
  eq. 32, solved for L0), ramped linearly over the step (rates ``(L0_{k+1} - L0_k) / dt``); the
  controlled winch's rate is the cascade's speed, the other actuators' winches are held. EE1
  then follows the path up to its own dynamics (the step to the motion's start and stop).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace

import numpy as np

from cdpr import cache
from cdpr.checks import content_key
from cdpr.control.reference import Reference, winch_lengths
from cdpr.dynamics.model import ActuatorDynamics, DynamicsOptions
from cdpr.dynamics.robot import RobotDynamics
from cdpr.dynamics.state import RobotDynamicsOptions
from cdpr.errors import ConvergenceError, InvalidInputError
from cdpr.pose import Pose
from cdpr.robot import Robot
from cdpr.statics.equilibrium import solve_robot

__all__ = ["DEFAULT_DYNAMICS", "DEFAULT_PLANT", "ActuatorPlant", "RobotPlant"]

#: Damping of the simulated prototype (as the damped case of benchmarks/bench_dynamics.py).
DEFAULT_DYNAMICS = DynamicsOptions(damping_C=0.5, friction_viscous=5.0, damping_B=0.5,
                                   damping_D=0.5)
#: The whole robot's damping: the actuator's :data:`DEFAULT_DYNAMICS` and 2 N s/m per cable.
DEFAULT_PLANT = RobotDynamicsOptions(actuator=DEFAULT_DYNAMICS, damping_cables=2.0)


class ActuatorPlant:
    """The actuator's dynamics with EE1 held at a pose over each step (see the module docstring).

    Parameters
    ----------
    dyn
        The plant's actuator dynamics.
    x0
        Its initial state ``[C(3), lE, vC(3), vE, lB0]``.
    dt
        Sample period [s].
    reltol, abstol
        CVODES tolerances.
    """

    def __init__(self, dyn: ActuatorDynamics, x0: np.ndarray, dt: float, reltol: float,
                 abstol: float) -> None:
        self.x = x0
        self._F = dyn.integrator(np.array([0.0, dt]), reltol=reltol, abstol=abstol)
        self._p = np.zeros(13)
        self._xb, self._ub, self._pose, self._y = np.zeros(9), np.zeros(1), np.zeros(12), \
            np.zeros(4)
        self._buf, self._eval = dyn.outputs.buffer()
        for i, a in enumerate((self._xb, self._ub, self._pose)):
            self._buf.set_arg(i, memoryview(a))
        self._buf.set_res(0, memoryview(self._y))

    @property
    def lE(self) -> float:
        """EE2's true position on the rod [m]."""
        return self.x[3]

    @property
    def lB0(self) -> float:
        """The true winch length [m]."""
        return self.x[8]

    def outputs(self, u: float, pose: np.ndarray) -> np.ndarray:
        """``[lA, tA, tB, tD]`` [m, N] at the state with winch speed ``u`` [m/s], EE1 at ``pose``.

        A buffer: overwritten by the next call.
        """
        self._xb[:], self._ub[0], self._pose[:] = self.x, u, pose
        self._eval()
        return self._y

    def advance(self, u: float, pose: np.ndarray, k: int) -> None:
        """Integrate over one period with speed ``u`` [m/s] held, EE1 at ``pose`` (12,)."""
        self._p[0], self._p[1:] = u, pose
        try:
            self.x = np.array(self._F(x0=self.x, p=self._p)["xf"]).ravel()
        except RuntimeError as exc:
            raise ConvergenceError(f"the integrator failed after sample {k}: {exc}") from exc


def _lengths(dyn: RobotDynamics, pose: Pose, lB0: float | dict[str, float],
             objective: str) -> np.ndarray:
    """The ordinary cables' unstretched lengths [m] of EE1's static plan at ``pose``.

    The tensions of :func:`cdpr.statics.equilibrium.solve_robot` at the winch lengths ``lB0``:
    with one redundancy its segment's capacity-margin point (the largest uniform clearance to
    the bounds, the most room for the dynamic tensions), else the ``objective``'s distribution;
    each elastic law (eq. 32) solved for L0 (:meth:`RobotDynamics.unstretched_lengths`).

    Raises
    ------
    InfeasibleTensionError, UnreachableError
        If EE1 has no feasible static equilibrium there.
    """
    eq = solve_robot(dyn.robot, pose, lB0=lB0, objective=objective, strict=True)
    nc = len(dyn.robot.cables)
    seg = eq.segment
    t = eq.tensions[:nc] if seg is None else seg.tensions(seg.lambda_margin)[:nc]
    return dyn.unstretched_lengths(pose, t)


class RobotPlant:
    """The whole robot in motion, EE1's winches on the path's static plan (module docstring).

    Parameters
    ----------
    plant
        The simulated robot (its dynamics and rest state).
    model
        The controller's robot (EE1's planned cable lengths).
    name
        The controlled actuator.
    held
        The other actuators' winch lengths [m] (held), or None.
    ref
        The cascade's reference (its poses and planned winch lengths per sample).
    dt
        Sample period [s].
    options
        The plant's :class:`RobotDynamicsOptions` (used with ``inputs="rate"``).
    objective
        The tension distribution's objective of EE1's plan and rest state
        (:func:`cdpr.statics.equilibrium.solve_robot`).

    Raises
    ------
    InvalidInputError
        If the plant's ordinary cables are not the model's.
    InfeasibleTensionError, UnreachableError
        If EE1 has no static equilibrium on a sample of the plan.
    """

    def __init__(self, plant: Robot, model: Robot, name: str, held: Mapping[str, float] | None,
                 ref: Reference, dt: float, options: RobotDynamicsOptions,
                 objective: str = "reference") -> None:
        if [c.name for c in plant.cables] != [c.name for c in model.cables]:
            raise InvalidInputError("plant", plant.name, "a robot with the model's ordinary cables"
                                    " (same names, same order) for the whole-robot plant")
        self.dyn = RobotDynamics(plant, replace(options, inputs="rate"))
        lay = self.dyn.layout
        self._nc = nc = len(plant.cables)
        self._j = nc + [a.name for a in plant.actuators].index(name)
        self._A = plant.actuators[self._j - nc].A
        self._lo = np.array([c.tension_min for c in plant.cables])
        self._hi = np.array([c.tension_max for c in plant.cables])
        self._t = np.zeros(lay.nu + 2 * len(plant.actuators))
        self._iC, self._iE = lay.slice(f"C/{name}"), lay.index(f"lE/{name}")
        self._iL, self._iq = lay.slice("lengths").start, lay.slice("quaternion")
        nominal = self.dyn if model == plant else RobotDynamics(model, self.dyn.options)
        plans: dict[tuple[bytes, float], np.ndarray] = {}
        L0 = np.zeros((ref.t.size, nc))
        for k in range(ref.t.size):
            key = (ref.poses[k].tobytes(), float(ref.lB0[k]))
            if key not in plans:
                plans[key] = _lengths(nominal, Pose.from_vector(ref.poses[k]),
                                      winch_lengths(name, key[1], held), objective)
            L0[k] = plans[key]
        self._rates = np.diff(L0, axis=0) / dt
        pose0, lB0 = Pose.from_vector(ref.poses[0]), winch_lengths(name, float(ref.lB0[0]), held)
        self.x, self._u = self.dyn.rest_state(pose0, lB0=lB0, objective=objective)
        # the plant at rest on its own lengths of the plan's rule (any distribution balances EE1
        # at the pose with the same actuator state)
        self.x[self._iL:self._iL + nc] = L0[0] if nominal is self.dyn else \
            _lengths(self.dyn, pose0, lB0, objective)
        # RK4 substeps for the rest state's fastest mode (its Jacobian's eigenvalues), kept per
        # robot, options, period and rest state: a repeated run reuses them
        key = ("control.rk4_substeps", plant.fingerprint, content_key(self.dyn.options), dt,
               self.x.tobytes())
        n = cache.cached(key, lambda: self.dyn.rk4_substeps(dt, self.x, self._u))
        self._F = self.dyn.step(dt, method="rk4", substeps=n)
        self._dt = dt

    @property
    def lE(self) -> float:
        """EE2's true position on the rod [m]."""
        return self.x[self._iE]

    @property
    def lB0(self) -> float:
        """The controlled winch's true length [m]."""
        return self.x[self._iL + self._j]

    def outputs(self, u: float, pose: np.ndarray | None = None) -> np.ndarray:
        """``[lA, tA, tB, tD]`` [m, N] at the state with winch speed ``u`` [m/s] (EE1's own pose).

        ``pose`` is unused (EE1's pose is the state's), for the same call as
        :meth:`ActuatorPlant.outputs`.
        """
        self._u[self._j] = u
        x = self.x
        O, R = x[0:3], Pose.from_quaternion(x[0:3], x[self._iq]).rotation
        lA = float(np.linalg.norm(x[self._iC] - O - R @ self._A))
        t = self._t = np.asarray(self.dyn.outputs(x, self._u)[1], dtype=float).ravel()
        i = self._nc + 3 * (self._j - self._nc)
        return np.array([lA, t[i], t[i + 1], t[i + 2]])

    def cable_margin(self) -> float:
        """The ordinary cables' smallest distance to their bounds [N] at the last :meth:`outputs`.

        ``min_i min(t_i - tmin_i, tmax_i - t_i)`` of the plant's tensions (damping included):
        negative when a cable is out of its bounds; NaN for a robot without ordinary cables.
        """
        t = self._t[:self._nc]
        return float(np.min(np.minimum(t - self._lo, self._hi - t))) if self._nc else np.nan

    def ee1_offset(self, pose: np.ndarray) -> float:
        """EE1's distance [m] from the position of ``pose`` (12,), the path's."""
        return float(np.linalg.norm(self.x[0:3] - pose[0:3]))

    def advance(self, u: float, pose: np.ndarray | None, k: int) -> None:
        """One RK4 period: EE1's cables ramp to the plan's sample ``k + 1``, the winch at ``u``."""
        self._u[:self._nc] = self._rates[k]
        self._u[self._j] = u
        x = np.asarray(self._F(self.x, self._u), dtype=float).ravel()
        if not np.all(np.isfinite(x)):
            raise ConvergenceError(f"the plant's state is not finite after sample {k} "
                                   f"(t = {(k + 1) * self._dt:.4g} s): the loop went unstable")
        x[self._iq] /= np.linalg.norm(x[self._iq])
        self.x = x
