"""Independent multibody check of the compliant actuator in MuJoCo (stands in for MSC ADAMS).

The paper (Section 7) checks its kinetostatic model against an MSC ADAMS multibody model. This
module builds the same mechanism in MuJoCo, from a :class:`~cdpr.robot.Robot`, and finds its static
equilibrium with MuJoCo's own force computation, so that cdpr's equations can be checked against a
model that shares none of their code.

The MuJoCo model (EE1 fixed at the robot's nominal pose, any pose; SI units):

- node C: a point body on three world-aligned slide joints (``qpos[0:3]`` = C in {F} [m]). A point
  needs no rotational degrees of freedom (every branch attaches at its centre), and a free joint
  would add three rotations with zero generalised force, i.e. a singular static Jacobian. When
  ``mass_C == 0`` the body gets a small mass (``tiny_mass``, default 1e-4 kg, needed for the
  dynamics only) whose weight is cancelled exactly by MuJoCo's gravity compensation
  (``gravcomp="1"``), so the static equilibrium is that of a massless node.
- EE2: a body on a slide joint along the rod, child of the fixed EE1 body at E, axis ``rod_axis``
  (in {M}): ``qpos[3] = lE`` and ``D = E + lE * rod_axis``. The joint is limited to
  ``[0, rod_length]`` (the rod's ends), no friction.
- winch cable B-C: spatial tendon, stiffness ``EA_B / lB0`` with the dead band
  ``springlength = (0, lB0)``: tension ``(EA_B / lB0) (lB - lB0)`` above ``lB0``, none below
  (a cable cannot push; paper eq. 32).
- cable C-D: the same, ``EA_D / lD0`` and ``springlength = (0, lD0)``.
- spring/sensor C-A: spatial tendon, stiffness ``kA``, ``springlength = lA0`` (two-sided linear
  spring, paper eq. 4), plus the linear encoder's constant pull ``F_enc`` as a tendon motor with
  ``ctrl = -F_enc`` (a negative tendon force shortens the tendon, i.e. pulls C towards A).
- gravity: ``robot.gravity``.

The equilibrium is found in two stages: a damped dynamic settle (to land in the physical basin, like
the paper's pre-tension phase) and a Newton polish of MuJoCo's generalised-force residual
``M qacc = qfrc_smooth + qfrc_constraint`` at zero velocity, with a finite-difference Jacobian.
Because the joints are slides along {F}'s axes and along the rod, the residual is in newtons: the
first three components are the net force on C, the fourth is EE2's net force along the rod.

MuJoCo is an optional dependency: ``pip install "cdpr[mujoco]"``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .errors import CdprError, ConvergenceError, InvalidInputError
from .results import EquilibriumResult
from .robot import CompliantActuator, Robot

__all__ = [
    "DEFAULT_TOLERANCE",
    "MujocoActuatorModel",
    "MujocoEquilibrium",
    "MujocoNotInstalledError",
    "RampResult",
    "mujoco_version",
    "ramp",
    "settle",
    "sweep",
    "to_equilibrium_result",
]

#: Default tolerance on the generalised-force residual of the settled state [N].
DEFAULT_TOLERANCE = 1e-9


class MujocoNotInstalledError(CdprError, ImportError):
    """MuJoCo (the optional ``mujoco`` extra) is not installed."""


def _import_mujoco() -> Any:
    try:
        import mujoco
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise MujocoNotInstalledError(
            'cdpr.mujoco_check needs MuJoCo: pip install "cdpr[mujoco]"'
        ) from exc
    return mujoco


def mujoco_version() -> str:
    """Version string of the installed MuJoCo.

    Raises
    ------
    MujocoNotInstalledError
        If MuJoCo is not installed.

    """
    return str(_import_mujoco().__version__)


@dataclass(frozen=True)
class MujocoEquilibrium:
    """A settled (static) state of the MuJoCo model of one compliant actuator.

    Attributes
    ----------
    lB0
        Unstretched winch cable length [m].
    lE
        EE2's position along the rod ``|E D|`` [m].
    lA, lB, lD
        Lengths ``|C A|``, ``|B C|``, ``|C D|`` [m] (MuJoCo's tendon lengths).
    tension_A, tension_B, tension_D
        Branch tensions [N] from the lengths: ``F_enc + kA (lA - lA0)``,
        ``(EA_B / lB0) max(lB - lB0, 0)``, ``(EA_D / lD0) max(lD - lD0, 0)``.
    A, B, C, D, E
        Points in {F} [m].
    rod_axis
        Unit rod direction in {F} (from E towards D).
    residual
        Infinity norm of the generalised-force residual at the answer [N].
    residual_vector
        The residual ``(F_C,x, F_C,y, F_C,z, F_EE2 along the rod)`` [N].
    tolerance
        Tolerance on ``residual`` that was requested [N].
    converged
        ``residual <= tolerance``.
    stable
        The static stiffness ``K = -d(residual)/dq`` is positive definite (a stable equilibrium).
    compliance
        ``1 / sigma_min(K)`` [m/N]: how far a residual force of 1 N can put the state from the
        exact equilibrium.
    lE_tolerance
        Uncertainty on the state [m] implied by the force tolerance:
        ``|q - q_exact|_2 <= compliance * |residual|_2 <= 2 * compliance * tolerance`` (4 dofs).
    at_rod_end
        EE2 rests on an end stop of the rod (the residual then includes the stop's reaction).
    mass_C, mass_EE2
        Masses of the mechanism [kg].
    mass_C_model
        Mass given to C in MuJoCo [kg] (``tiny_mass`` when ``mass_C == 0``).
    weight_compensated
        True when C's (tiny, fictitious) weight is cancelled exactly by gravity compensation.
    newton_iterations
        Newton iterations of the polish.
    settle_time
        Simulated time of the dynamic settle [s] (0 when Newton alone sufficed).

    """

    lB0: float
    lE: float
    lA: float
    lB: float
    lD: float
    tension_A: float
    tension_B: float
    tension_D: float
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    E: np.ndarray
    rod_axis: np.ndarray
    residual: float
    residual_vector: np.ndarray
    tolerance: float
    converged: bool
    stable: bool
    compliance: float
    lE_tolerance: float
    at_rod_end: bool
    mass_C: float
    mass_EE2: float
    mass_C_model: float
    weight_compensated: bool
    newton_iterations: int
    settle_time: float

    @property
    def qpos(self) -> np.ndarray:
        """MuJoCo's generalised coordinates ``(C_x, C_y, C_z, lE)`` [m]."""
        return np.concatenate([self.C, [self.lE]])


@dataclass(frozen=True)
class RampResult:
    """A dynamic winch ramp: samples of the MuJoCo simulation.

    Attributes
    ----------
    t
        Sample times [s], shape (N,).
    lB0
        Unstretched winch cable length at those times [m].
    lE, lA, lB, lD
        Lengths [m] at those times.
    tension_A, tension_B, tension_D
        Branch tensions [N].
    C, D
        Points in {F} [m], shape (N, 3).
    speed
        Winch speed ``|d lB0 / dt|`` [m/s].
    lE_quasi_static
        Settled lE at the same lB0 values [m] (NaN when not computed).

    """

    t: np.ndarray
    lB0: np.ndarray
    lE: np.ndarray
    lA: np.ndarray
    lB: np.ndarray
    lD: np.ndarray
    tension_A: np.ndarray
    tension_B: np.ndarray
    tension_D: np.ndarray
    C: np.ndarray
    D: np.ndarray
    speed: float
    lE_quasi_static: np.ndarray = field(default_factory=lambda: np.array([]))

    @property
    def lE_error(self) -> np.ndarray:
        """Dynamic minus quasi-static lE at the same lB0 [m]."""
        return self.lE - self.lE_quasi_static


def _fmt(x: float) -> str:
    return repr(float(x))


def _vec(v: Iterable[float]) -> str:
    return " ".join(_fmt(x) for x in v)


class MujocoActuatorModel:
    """MuJoCo model of one compliant actuator with EE1 fixed at the robot's nominal pose.

    Parameters
    ----------
    robot
        The robot; EE1 is held at ``robot.pose``.
    actuator
        Name or index of the compliant actuator (the only one when ``None``).
    tiny_mass
        Mass [kg] given to C (and to EE2) in MuJoCo when its mass is 0; its weight is cancelled
        when ``compensate_tiny_mass`` is True.
    compensate_tiny_mass
        Cancel the weight of a fictitious tiny mass exactly (gravity compensation). Set False to
        measure how much the tiny mass alone would bias the equilibrium.
    timestep
        Integration step [s]; ``None`` chooses a quarter of the explicit stability limit of the
        stiffest mode (C between its cables) for the shortest lB0 ``lB0_min``.
    lB0_min
        Shortest lB0 [m] the step is sized for (only with ``timestep=None``).
    damping_C, damping_EE2
        Viscous damping [N s/m] on C's three slide joints and on EE2's slide joint, used by the
        dynamic settle (the ramp sets its own).

    Raises
    ------
    MujocoNotInstalledError
        If MuJoCo is not installed.
    InvalidInputError
        If an argument is out of range.

    """

    def __init__(
        self,
        robot: Robot,
        actuator: str | int | None = None,
        *,
        tiny_mass: float = 1e-4,
        compensate_tiny_mass: bool = True,
        timestep: float | None = None,
        lB0_min: float = 0.3,
        damping_C: float = 2.0,
        damping_EE2: float = 5.0,
    ) -> None:
        self._mj = _import_mujoco()
        if not (tiny_mass > 0 and math.isfinite(tiny_mass)):
            raise InvalidInputError("tiny_mass", tiny_mass, "a finite number > 0 [kg]")
        if not (lB0_min > 0 and math.isfinite(lB0_min)):
            raise InvalidInputError("lB0_min", lB0_min, "a finite number > 0 [m]")
        self.robot = robot
        self.act: CompliantActuator = robot.actuator(actuator)
        a = self.act
        pose = robot.pose
        self.A = pose.to_frame(a.A)
        self.E = pose.to_frame(a.E)
        self.B = np.array(a.B, dtype=float)
        self.rod_axis = pose.rotation @ a.rod_axis
        self.gravity = np.array(robot.gravity, dtype=float)
        self.mass_C_model = a.mass_C if a.mass_C > 0 else tiny_mass
        self.mass_EE2_model = a.mass_EE2 if a.mass_EE2 > 0 else tiny_mass
        self.weight_compensated = a.mass_C == 0 and compensate_tiny_mass
        gc_C = 1.0 if self.weight_compensated else 0.0
        gc_E = 1.0 if (a.mass_EE2 == 0 and compensate_tiny_mass) else 0.0
        k_max = a.EA_B / lB0_min + a.EA_D / a.lD0 + a.kA
        m_min = min(self.mass_C_model, self.mass_EE2_model)
        if timestep is None:
            timestep = 0.25 * 2.0 / math.sqrt(k_max / m_min)
        if not (timestep > 0 and math.isfinite(timestep)):
            raise InvalidInputError("timestep", timestep, "a finite number > 0 [s]")
        quat = np.zeros(4)
        self._mj.mju_mat2Quat(quat, np.ascontiguousarray(pose.rotation).flatten())
        inertia_C = max(self.mass_C_model * 1e-6, 1e-12)
        inertia_E = max(self.mass_EE2_model * 1e-4, 1e-12)
        xml = f"""
<mujoco model="cdpr_compliant_actuator">
  <option gravity="{_vec(self.gravity)}" timestep="{_fmt(timestep)}" integrator="implicitfast"/>
  <worldbody>
    <site name="B" pos="{_vec(self.B)}"/>
    <body name="C" pos="0 0 0" gravcomp="{gc_C}">
      <joint name="Cx" type="slide" axis="1 0 0" damping="{_fmt(damping_C)}"/>
      <joint name="Cy" type="slide" axis="0 1 0" damping="{_fmt(damping_C)}"/>
      <joint name="Cz" type="slide" axis="0 0 1" damping="{_fmt(damping_C)}"/>
      <inertial pos="0 0 0" mass="{_fmt(self.mass_C_model)}"
                diaginertia="{_fmt(inertia_C)} {_fmt(inertia_C)} {_fmt(inertia_C)}"/>
      <site name="C"/>
    </body>
    <body name="EE1" pos="{_vec(pose.position)}" quat="{_vec(quat)}">
      <site name="A" pos="{_vec(a.A)}"/>
      <site name="E" pos="{_vec(a.E)}"/>
      <body name="EE2" pos="{_vec(a.E)}" gravcomp="{gc_E}">
        <joint name="lE" type="slide" axis="{_vec(a.rod_axis)}" limited="true"
               range="0 {_fmt(a.rod_length)}" damping="{_fmt(damping_EE2)}"/>
        <inertial pos="0 0 0" mass="{_fmt(self.mass_EE2_model)}"
                  diaginertia="{_fmt(inertia_E)} {_fmt(inertia_E)} {_fmt(inertia_E)}"/>
        <site name="D"/>
      </body>
    </body>
  </worldbody>
  <tendon>
    <spatial name="BC" stiffness="{_fmt(a.EA_B / 1.0)}" springlength="0 1.0">
      <site site="B"/><site site="C"/>
    </spatial>
    <spatial name="CD" stiffness="{_fmt(a.EA_D / a.lD0)}" springlength="0 {_fmt(a.lD0)}">
      <site site="C"/><site site="D"/>
    </spatial>
    <spatial name="CA" stiffness="{_fmt(a.kA)}" springlength="{_fmt(a.lA0)}">
      <site site="C"/><site site="A"/>
    </spatial>
  </tendon>
  <actuator>
    <motor name="encoder" tendon="CA" gear="1"/>
  </actuator>
</mujoco>
"""
        self.xml = xml
        self.model = self._mj.MjModel.from_xml_string(xml)
        self.data = self._mj.MjData(self.model)
        self.data.ctrl[0] = -a.F_enc
        self.lB0 = float("nan")

    # ------------------------------------------------------------------ state and forces
    @property
    def timestep(self) -> float:
        """Integration step [s]."""
        return float(self.model.opt.timestep)

    def set_lB0(self, lB0: float) -> None:
        """Set the winch cable's unstretched length [m]: stiffness ``EA_B / lB0``, dead band."""
        if not (lB0 > 0 and math.isfinite(lB0)):
            raise InvalidInputError("lB0", lB0, "a finite number > 0 [m]")
        self.model.tendon_stiffness[0] = self.act.EA_B / lB0
        self.model.tendon_lengthspring[0, 0] = 0.0
        self.model.tendon_lengthspring[0, 1] = lB0
        self.lB0 = float(lB0)

    def set_damping(self, damping_C: float, damping_EE2: float) -> None:
        """Set the viscous damping [N s/m] of C's slide joints and of EE2's slide joint."""
        self.model.dof_damping[:3] = damping_C
        self.model.dof_damping[3] = damping_EE2

    def residual(self, q: np.ndarray) -> np.ndarray:
        """Generalised-force residual ``M qacc`` [N] at ``q = (C, lE)`` and zero velocity.

        Leaves ``self.data`` at ``q`` with zero velocity (forward dynamics computed).
        """
        mj, d = self._mj, self.data
        d.qpos[:] = q
        d.qvel[:] = 0.0
        mj.mj_forward(self.model, d)
        return np.array(d.qfrc_smooth + d.qfrc_constraint)

    def jacobian(self, q: np.ndarray, h: float = 1e-7) -> np.ndarray:
        """Central finite-difference Jacobian of :meth:`residual` [N/m], step ``h`` [m]."""
        n = q.size
        J = np.empty((n, n))
        for j in range(n):
            dq = np.zeros(n)
            dq[j] = h
            J[:, j] = (self.residual(q + dq) - self.residual(q - dq)) / (2 * h)
        return J

    def initial_guess(self, lB0: float, lE: float | None = None) -> np.ndarray:
        """Return a starting state ``(C, lE)`` [m]: C on the line B-D, ``lB0`` from B."""
        a = self.act
        if lE is None:
            lE = 0.5 * a.rod_length
        D = self.E + lE * self.rod_axis
        u = D - self.B
        dist = float(np.linalg.norm(u))
        C = self.B + u / dist * min(lB0, dist * lB0 / (lB0 + a.lD0))
        return np.concatenate([C, [lE]])

    # ------------------------------------------------------------------ solvers
    def simulate(self, q0: np.ndarray, duration: float) -> np.ndarray:
        """Integrate from rest at ``q0`` for ``duration`` [s]; return the final ``q``."""
        mj, d = self._mj, self.data
        d.qpos[:] = q0
        d.qvel[:] = 0.0
        d.time = 0.0
        nstep = max(1, round(duration / self.timestep))
        mj.mj_step(self.model, d, nstep=nstep)
        return np.array(d.qpos)

    def dynamic_settle(
        self,
        q0: np.ndarray,
        *,
        velocity_tol: float = 1e-5,
        force_tol: float = 1e-3,
        max_time: float = 20.0,
        chunk: float = 0.05,
    ) -> tuple[np.ndarray, float]:
        """Simulate, damped, from rest at ``q0`` until the state is static.

        Stops when ``|qvel| < velocity_tol`` [m/s] and the residual force ``< force_tol`` [N], or
        after ``max_time`` [s]; returns ``(q, simulated time [s])``.
        """
        mj, d = self._mj, self.data
        d.qpos[:] = q0
        d.qvel[:] = 0.0
        nstep = max(1, round(chunk / self.timestep))
        t = 0.0
        while t < max_time:
            mj.mj_step(self.model, d, nstep=nstep)
            t += nstep * self.timestep
            if not np.all(np.isfinite(d.qpos)):
                raise ConvergenceError("MuJoCo simulation diverged (non-finite state)")
            if np.abs(d.qvel).max() < velocity_tol:
                q = np.array(d.qpos)
                if np.abs(self.residual(q)).max() < force_tol:
                    return q, t
                d.qpos[:] = q
                d.qvel[:] = 0.0
        return np.array(d.qpos), t

    def polish(
        self, q0: np.ndarray, *, tol: float = DEFAULT_TOLERANCE, max_iter: int = 50
    ) -> tuple[np.ndarray, np.ndarray, int]:
        """Newton iterations on :meth:`residual` from ``q0`` until its infinity norm ``<= tol`` [N].

        Returns ``(q, residual, iterations)``; the caller checks the residual.
        """
        q = np.array(q0, dtype=float)
        r = self.residual(q)
        it = 0
        while np.abs(r).max() > tol and it < max_iter:
            it += 1
            J = self.jacobian(q)
            try:
                dq = -np.linalg.solve(J, r)
            except np.linalg.LinAlgError:
                dq = -np.linalg.lstsq(J, r, rcond=None)[0]
            norm0 = float(np.abs(r).max())
            step = 1.0
            for _ in range(30):
                q_try = q + step * dq
                r_try = self.residual(q_try)
                if np.abs(r_try).max() < norm0 or step < 1e-6:
                    break
                step *= 0.5
            q, r = q_try, r_try
        return q, self.residual(q), it

    def state(
        self, q: np.ndarray, *, tol: float, iterations: int = 0, settle_time: float = 0.0
    ) -> MujocoEquilibrium:
        """Describe the static state at ``q`` (lengths from MuJoCo's tendons, tensions)."""
        d, a = self.data, self.act
        K = -self.jacobian(q)
        r = self.residual(q)  # leaves self.data at q
        stable = bool(np.linalg.eigvalsh(0.5 * (K + K.T)).min() > 0)
        compliance = float(1.0 / np.linalg.svd(K, compute_uv=False).min())
        lB, lD, lA = (float(x) for x in d.ten_length[:3])
        C = np.array(d.site("C").xpos)
        D = np.array(d.site("D").xpos)
        lE = float(q[3])
        res = float(np.abs(r).max())
        lB0 = self.lB0
        return MujocoEquilibrium(
            lB0=lB0,
            lE=lE,
            lA=lA,
            lB=lB,
            lD=lD,
            tension_A=a.F_enc + a.kA * (lA - a.lA0),
            tension_B=a.EA_B / lB0 * max(lB - lB0, 0.0),
            tension_D=a.EA_D / a.lD0 * max(lD - a.lD0, 0.0),
            A=self.A.copy(),
            B=self.B.copy(),
            C=C,
            D=D,
            E=self.E.copy(),
            rod_axis=self.rod_axis.copy(),
            residual=res,
            residual_vector=r,
            tolerance=tol,
            converged=res <= tol,
            stable=stable,
            compliance=compliance,
            lE_tolerance=2.0 * compliance * tol,
            at_rod_end=bool(d.nefc > 0),
            mass_C=a.mass_C,
            mass_EE2=a.mass_EE2,
            mass_C_model=self.mass_C_model,
            weight_compensated=self.weight_compensated,
            newton_iterations=iterations,
            settle_time=settle_time,
        )

    def solve(
        self,
        lB0: float,
        q0: np.ndarray | None = None,
        *,
        tol: float = DEFAULT_TOLERANCE,
        dynamic: bool = True,
        max_time: float = 20.0,
        strict: bool = True,
    ) -> MujocoEquilibrium:
        """Find the static equilibrium at ``lB0`` [m] from ``q0`` (or :meth:`initial_guess`).

        With ``dynamic=True`` a damped dynamic settle precedes the Newton polish; with False the
        polish starts from ``q0`` and the dynamic settle is run only if Newton fails.

        Raises
        ------
        ConvergenceError
            If the residual stays above ``tol`` [N] (only with ``strict=True``).

        """
        self.set_lB0(lB0)
        if q0 is None:
            q0 = self.initial_guess(lB0)
        q0 = np.asarray(q0, dtype=float)
        t_settle = 0.0
        q = q0
        if not dynamic:
            q, r, it = self.polish(q0, tol=tol)
        if dynamic or np.abs(r).max() > tol:
            q, t_settle = self.dynamic_settle(q0, max_time=max_time)
            q, r, it = self.polish(q, tol=tol)
        out = self.state(q, tol=tol, iterations=it, settle_time=t_settle)
        if strict and not out.converged:
            raise ConvergenceError(
                f"MuJoCo static equilibrium at lB0 = {lB0:g} m: residual {out.residual:.3g} N"
                f" > tolerance {tol:.3g} N",
                residual=out.residual,
            )
        return out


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
    model = MujocoActuatorModel(
        robot, actuator, tiny_mass=tiny_mass, compensate_tiny_mass=compensate_tiny_mass
    )
    q0 = initial.qpos if isinstance(initial, MujocoEquilibrium) else initial
    return model.solve(lB0, q0, tol=tol, strict=strict)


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
        tension_A=a.F_enc + a.kA * (lA - a.lA0),
        tension_B=EA_B / lB0s * np.maximum(lB - lB0s, 0.0),
        tension_D=a.EA_D / a.lD0 * np.maximum(lD - a.lD0, 0.0),
        C=C,
        D=D,
        speed=float(speed),
        lE_quasi_static=lE_qs,
    )


def to_equilibrium_result(
    states: MujocoEquilibrium | Sequence[MujocoEquilibrium], robot: Robot,
    actuator: str | int | None = None,
) -> EquilibriumResult:
    """Express MuJoCo states as a :class:`~cdpr.results.EquilibriumResult` (``method="mujoco"``).

    ``residual`` is the generalised-force residual [N], ``rod_residual`` its rod component [N].
    """
    single = isinstance(states, MujocoEquilibrium)
    seq = [states] if single else list(states)
    a = robot.actuator(actuator)

    def col(f: Any) -> np.ndarray:
        v = np.array([f(s) for s in seq])
        return v[0] if single else v

    lo, hi = a.spring_range
    return EquilibriumResult(
        lB0=col(lambda s: s.lB0),
        lE=col(lambda s: s.lE),
        lA=col(lambda s: s.lA),
        lB=col(lambda s: s.lB),
        lD=col(lambda s: s.lD),
        C=col(lambda s: s.C),
        D=col(lambda s: s.D),
        A=col(lambda s: s.A),
        tension_A=col(lambda s: s.tension_A),
        tension_B=col(lambda s: s.tension_B),
        tension_D=col(lambda s: s.tension_D),
        residual=col(lambda s: s.residual),
        rod_residual=col(lambda s: s.residual_vector[3]),
        converged=col(lambda s: s.converged),
        taut_B=col(lambda s: s.tension_B > 0),
        taut_D=col(lambda s: s.tension_D > 0),
        spring_linear=col(lambda s: lo <= s.lA - a.lA0 <= hi),
        on_rod=col(lambda s: 0.0 <= s.lE <= a.rod_length and not s.at_rod_end),
        hypothesis_1=col(lambda s: s.D @ (-robot.gravity) < s.C @ (-robot.gravity)),
        eq_29=col(lambda s: (s.D - s.E) @ (s.D - s.C) > 0),
        iterations=col(lambda s: s.newton_iterations),
        method="mujoco",
        mode="predict",
    )
