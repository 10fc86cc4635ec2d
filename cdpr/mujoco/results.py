"""Results of the MuJoCo check: settled states, winch ramps, and their typed-result form.

:class:`MujocoEquilibrium` is one settled (static) state of :class:`~cdpr.mujoco.model.MujocoActuatorModel`,
:class:`RampResult` the samples of a dynamic winch ramp (:func:`cdpr.mujoco.check.ramp`), and
:func:`to_equilibrium_result` expresses settled states as a :class:`~cdpr.actuator.results.EquilibriumResult`
to compare them with cdpr's solvers. Plain numpy: needs no MuJoCo. Re-exported by
:mod:`cdpr.mujoco.check`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from cdpr.actuator.results import EquilibriumResult
from cdpr.robot import CompliantActuator, Robot

__all__ = ["MujocoEquilibrium", "RampResult", "to_equilibrium_result"]


def branch_tensions(act: CompliantActuator, lB0: Any, lA: Any, lB: Any, lD: Any) -> tuple[Any, Any, Any]:
    """Tensions of the spring, winch cable and C-D cable from their lengths (MuJoCo's tendons).

    Parameters
    ----------
    act : CompliantActuator
        The actuator (spring law, cable stiffnesses ``EA_B``, ``EA_D``, ``lD0``).
    lB0 : float or ndarray
        Unstretched winch cable length(s) [m].
    lA, lB, lD : float or ndarray
        Lengths ``|C A|``, ``|B C|``, ``|C D|`` [m], scalars or arrays of one shape.

    Returns
    -------
    tension_A, tension_B, tension_D : float or ndarray
        ``F_enc + kA (lA - lA0)``, ``(EA_B / lB0) max(lB - lB0, 0)`` and
        ``(EA_D / lD0) max(lD - lD0, 0)`` [N] (the cables push nothing when slack).
    """
    return (act.tension_A(lA),
            act.EA_B / lB0 * np.maximum(lB - lB0, 0.0),
            act.EA_D / act.lD0 * np.maximum(lD - act.lD0, 0.0))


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



def to_equilibrium_result(
    states: MujocoEquilibrium | Sequence[MujocoEquilibrium], robot: Robot,
    actuator: str | int | None = None,
) -> EquilibriumResult:
    """Express MuJoCo states as a :class:`~cdpr.actuator.results.EquilibriumResult` (``method="mujoco"``).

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
