"""Results of the whole robot's equilibrium: every cable's tension and the robot's feasibility."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from cdpr.actuator.results import EquilibriumResult
from cdpr.errors import InfeasibleTensionError, InvalidInputError
from cdpr.pose import Pose
from cdpr.tensions.result import TensionResult
from cdpr.tensions.segment import TensionSegment

__all__ = ["CABLE_KINDS", "CableTension", "RobotEquilibrium"]


#: Kinds of :class:`CableTension`: an ordinary cable, and a compliant actuator's spring branch
#: C-A (a column of W, tension fixed by eq. 4), winch cable B-C and plain cable C-D (internal to
#: the actuator: they reach EE1 through node C's and EE2's equilibria).
CABLE_KINDS = ("cable", "spring", "winch", "plain")

@dataclass(frozen=True)
class CableTension:
    """One cable of the robot at an equilibrium.

    Attributes
    ----------
    name
        Ordinary cable's name, or ``"<actuator>/C-A"``, ``"<actuator>/B-C"``,
        ``"<actuator>/C-D"`` for a compliant actuator's branches.
    kind
        One of :data:`CABLE_KINDS`.
    length
        Length [m]: straight line anchor-attachment for an ordinary cable, ``lA`` for the spring
        branch, the stretched ``lB`` and ``lD`` for B-C and C-D.
    tension
        Tension [N].
    tension_min, tension_max
        Bounds [N]: the model's for an ordinary cable; the spring's linear range
        ``F_enc + kA [low, high]`` for C-A; ``(0, tension_max of the winch]`` for B-C;
        ``(0, inf)`` for C-D (a cable only pulls).
    within_bounds
        True when the tension respects the bounds (to :data:`cdpr.tensions.DEFAULT_TOL`; strictly
        positive for B-C and C-D).
    """

    name: str
    kind: str
    length: float
    tension: float
    tension_min: float
    tension_max: float
    within_bounds: bool

    def as_dict(self) -> dict[str, Any]:
        """Plain dict with SI units in the key names (JSON)."""
        return {
            "name": self.name, "kind": self.kind, "length_m": self.length,
            "tension_N": self.tension, "tension_bounds_N": [self.tension_min, self.tension_max],
            "within_bounds": self.within_bounds,
        }

@dataclass(frozen=True)
class RobotEquilibrium:
    """Static equilibrium of the whole robot (EE1 + EE2) at one pose (:func:`solve_robot`).

    Attributes
    ----------
    pose
        EE1's pose.
    cables
        Every cable: the ordinary ones (model order), then per actuator its spring branch C-A,
        winch cable B-C and plain cable C-D.
    tensions
        Tensions [N] of the columns of ``W``: ordinary cables then the spring branches, (m,).
    W
        Wrench matrix (6, m) of those columns (:func:`robot_wrench_matrices`).
    w
        External wrench on EE1 (6,) [N, N m] about O': EE1's weight, the passive springs' pull
        and every EE2's reaction (:func:`external_wrench` + :func:`actuator_wrench`).
    actuators
        Each actuator's equilibrium (EE2's state, 0-d fields), model order.
    feasible
        True when every actuator's state is valid (:attr:`EquilibriumResult.valid`), no winch
        exceeds its tension limit, and the tension distribution is admissible.
    reason
        ``""`` when feasible, otherwise every failed condition in words, separated by ``"; "``.
    margin
        The capacity margin [N] (docs/model.md): the largest uniform clearance of the ordinary
        cables' tensions to their bounds over the distributions balancing EE1 with each spring
        branch fixed at its ``tau*`` (the segment's when one redundancy remains,
        :func:`cdpr.tensions.margin.capacity_margin` for more): the number of ``compute_map``
        and its colour bar. Negative: minus the least worst violation. NaN when the wrench is
        outside the span of the cables or an actuator gave no finite state. The springs' own
        clearance to their linear range is :attr:`spring_clearance`, not part of it.
    residual
        ``|W t + w|_inf`` [N, N m], recomputed here.
    distribution
        The QP's :class:`~cdpr.tensions.TensionResult`.
    segment
        The exact :class:`~cdpr.tensions.TensionSegment` when ``m - 6 - n_actuators == 1``,
        else None.
    """

    pose: Pose
    cables: tuple[CableTension, ...]
    tensions: np.ndarray
    W: np.ndarray
    w: np.ndarray
    actuators: tuple[EquilibriumResult, ...]
    feasible: bool
    reason: str
    margin: float
    residual: float
    distribution: TensionResult
    segment: TensionSegment | None

    @property
    def state(self) -> EquilibriumResult:
        """EE2's state of the only actuator.

        Raises
        ------
        InvalidInputError
            If the robot has not exactly one actuator.

        """
        if len(self.actuators) != 1:
            raise InvalidInputError("state", len(self.actuators),
                                    "exactly one actuator (use .actuators)")
        return self.actuators[0]

    @property
    def names(self) -> tuple[str, ...]:
        """Names of every cable in :attr:`cables`."""
        return tuple(c.name for c in self.cables)

    def cable(self, name: str) -> CableTension:
        """The cable called ``name``.

        Raises
        ------
        InvalidInputError
            If there is none.

        """
        for c in self.cables:
            if c.name == name:
                return c
        raise InvalidInputError("name", name, f"one of {list(self.names)}")

    def require(self) -> RobotEquilibrium:
        """Return self if feasible.

        Raises
        ------
        InfeasibleTensionError
            With :attr:`reason` attached, if not feasible.

        """
        if not self.feasible:
            raise InfeasibleTensionError(f"no admissible equilibrium of the robot: {self.reason}",
                                         reason=self.reason)
        return self

    @property
    def spring_clearance(self) -> float:
        """Smallest clearance of a spring branch's tension to its linear range [N] (inf: none).

        ``min(tau* - tension_A(lA_min), tension_A(lA_max) - tau*)`` over the actuators; negative
        when a spring is outside its range. Not the capacity margin (:attr:`margin`).
        """
        springs = [c for c in self.cables if c.kind == "spring"]
        if not springs:
            return float("inf")
        tau = [float(st.tension_A) for st in self.actuators]  # tau*, as each actuator gives it
        return float(min(min(t - c.tension_min, c.tension_max - t)
                         for c, t in zip(springs, tau, strict=True)))

    def as_dict(self) -> dict[str, Any]:
        """Plain dict for JSON: cables, feasibility, margin, spring clearance, residual, EE2, segment."""
        out: dict[str, Any] = {
            "pose": {"position_m": self.pose.position.tolist(),
                     "euler_rad": self.pose.euler.tolist()},
            "feasible": self.feasible, "reason": self.reason, "margin_N": self.margin,
            "residual": self.residual, "solver": self.distribution.solver,
            "objective": self.distribution.objective,
            "cables": [c.as_dict() for c in self.cables],
            "actuators": [s.summary() for s in self.actuators],
        }
        if self.actuators:  # the springs' clearance to their range: not the margin
            out["spring_clearance_N"] = self.spring_clearance
        if self.segment is not None:
            seg = self.segment
            out["segment"] = {
                "lambda_min_N": float(seg.lambda_min), "lambda_max_N": float(seg.lambda_max),
                "feasible": bool(seg.feasible), "margin_N": float(seg.margin),
                "tensions_min_N": seg.tensions_min.tolist(),
                "tensions_max_N": seg.tensions_max.tolist(),
            }
        return out
