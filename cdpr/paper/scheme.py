"""The paper's own resolution scheme for the compliant actuator, kept as a baseline (Sections 4-6).

Per sample the paper does a *geometric resolution* (Section 5, eqs. 9-29: node C on the circle
where the spheres (B, lB) and (A, lA) meet, EE2's point D where the rod crosses the plane of the
three forces, the angle theta fixed by ``|CD| = lD``) and a *wrench resolution* (Section 6,
eqs. 30-39: tA from the sensor, tB and tD from the force triangle at the massless node C). The
tensions give the cable elongations (eqs. 4, 32) used for the next sample (``method="paper"``)
or, here, also iterated to a fixed point per sample (``method="fixed-point"``).

:func:`paper_scheme` runs the fast implementation (:mod:`cdpr.paper.fast`: warm Newton in theta,
closed-form triangle, one compiled CasADi step, the full root search as fallback); the
reference implementation (:mod:`cdpr.paper.reference`, every root on every sample) gives the
same result and the paper's diagnostics (:func:`~cdpr.paper.reference.paper_scheme_report`).

Conventions and readings of the paper
-------------------------------------
- Node C is massless (Hypothesis 2). An actuator with ``mass_C > 0`` is solved as if massless and
  a :class:`UserWarning` says so: this is the paper's model, not the toolkit's.
- The geometric conventions (rod direction, eq. 23, frame {C}) are in :mod:`cdpr.paper.geometry`.
"""

from __future__ import annotations

from typing import Any

from cdpr.actuator.core import ActuatorCore
from cdpr.actuator.results import EquilibriumResult
from cdpr.paper.fast import fast_paper_scheme
from cdpr.pose import Pose
from cdpr.robot import Robot

__all__ = ["paper_scheme"]


def paper_scheme(
    robot: Robot, lB0: Any, lA: Any, *, pose: Pose | None = None,
    actuator: str | int | None = None, method: str = "paper",
    pretension: tuple[float, float] | None = None, tol: float = 1e-12, max_iter: int = 200,
    judge: ActuatorCore | None = None,
) -> EquilibriumResult:
    r"""Estimate EE2's position from the winch and the sensor with the paper's scheme.

    For each sample k, the stretched lengths (eqs. 4, 32)

    .. math:: l_B = l_{B0} (1 + t_B / EA_B), \qquad l_D = l_{D0} (1 + t_D / EA_D)

    feed the geometric resolution (eqs. 9-29) and the wrench resolution (eqs. 30-39) gives new
    tensions. ``method="paper"`` does exactly one such iteration per sample and carries the
    tensions to sample k + 1 (Section 4); ``method="fixed-point"`` repeats it per sample until
    the lengths change by less than ``tol``, starting from the previous sample's tensions.

    Parameters
    ----------
    robot
        The robot (EE1 is held at ``pose``).
    lB0
        Unstretched winch cable lengths set by the winch [m], scalar or (N,).
    lA
        Sensor readings ``|CA|`` [m], same shape as ``lB0``.
    pose
        EE1's pose; the robot's nominal pose when ``None``.
    actuator
        Compliant actuator name or index (the only one when ``None``).
    method
        ``"paper"`` or ``"fixed-point"``.
    pretension
        Tension estimate (tB, tD) [N] for the first sample and for a sample after a flagged
        one. ``None``: ``tD = m2 |g|`` and ``tB = tA(lA_k) + tD`` (upper bound of the
        triangle; the unstretched lengths alone may not even let the spheres meet).
    tol
        Fixed point: largest change of lB and lD between two iterations [m].
    max_iter
        Fixed point: iterations per sample before the sample is flagged.
    judge
        The :class:`~cdpr.actuator.core.ActuatorCore` whose judge checks the answers (its
        ``tol``, ``sensor_sigma``, ``n_sigma``); None: the default tolerances.

    Returns
    -------
    EquilibriumResult
        Mode ``"estimate"``, judged as every estimate is (:mod:`cdpr.actuator.judge`): ``valid``
        means what it means for Newton. A sample where the spheres do not meet, no root of
        eq. 28 is physical, tA <= 0 or the fixed point is not reached has ``converged=False``
        and NaN values (:func:`~cdpr.paper.reference.paper_scheme_report` gives the reason).
        ``residual`` is the largest residual of the estimation's six equations at the answer:
        for ``"paper"`` its one-iteration lag from the elastic laws (eqs. 4, 32), so a lagging
        sample has ``converged=False``; ``rod_balance`` and ``lA_inconsistency`` judge the
        reading against the nearest consistent one, as for Newton.

    Raises
    ------
    InvalidInputError
        Bad ``robot``, ``lB0``, ``lA``, ``pose``, ``actuator``, ``pretension``, ``tol`` or
        ``max_iter``.
    UnknownMethodError
        ``method`` is not one of :data:`~cdpr.paper.reference.METHODS`.

    """
    return fast_paper_scheme(robot, lB0, lA, pose=pose, actuator=actuator, method=method,
                             pretension=pretension, tol=tol, max_iter=max_iter, judge=judge)
