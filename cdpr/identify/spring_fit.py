"""The spring curve k(l) as a fit target: a monotone piecewise-linear force table.

``--fit spring_curve`` replaces the spring's law in the identification's model by a force table
at ``K`` fixed knot extensions ``x_0 < ... < x_{K-1}`` [m] (:mod:`cdpr.spring`: interpolated
piecewise linearly, continued linearly beyond the end knots). Its unknowns are the force at the
first knot and the ``K - 1`` increments,

    F_0,  dF_i = F_i - F_{i-1} >= 0   (i = 1 .. K-1),

so the curve's monotonicity is a *bound* of IPOPT's variables, not a constraint. They are fitted
with the other parameters in the same least squares and reported by their variable names
``spring_curve.F0``, ``spring_curve.dF1``...; the knot forces ``F = T (F_0, dF)`` (``T`` lower
triangular of ones) and their covariance ``T cov T^T`` give the curve's uncertainty band
(:class:`cdpr.identify.results.SpringCurveEstimate`). The
knots are either given or spread evenly over the extensions the lA readings cover (a knot
outside the data has no information and is then named by the identifiability diagnosis).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from cdpr.errors import InvalidInputError
from cdpr.robot import CompliantActuator
from cdpr.spring import curve_force

__all__ = ["FORCE_SCALE", "SPRING_CURVE", "CurveParameters", "check_knots",
           "knots_from_readings"]

#: The fit target's name in ``--fit``.
SPRING_CURVE = "spring_curve"
#: Scale of the curve's force variables [N] (the fit's variable is ``(value - start) / scale``).
FORCE_SCALE = 0.1


def check_knots(knots: Any) -> int | np.ndarray:
    """A knot count ``K >= 2`` (int) or ``K >= 2`` strictly increasing finite extensions [m].

    Raises
    ------
    InvalidInputError
        Otherwise.
    """
    if isinstance(knots, (int, np.integer)) and not isinstance(knots, bool):
        if knots < 2:
            raise InvalidInputError("knots", knots, "a number of knots >= 2")
        return int(knots)
    try:
        a = np.asarray(knots, float)
    except (TypeError, ValueError):
        a = np.array([])
    if a.ndim != 1 or a.size < 2 or not np.all(np.isfinite(a)) or np.any(np.diff(a) <= 0):
        raise InvalidInputError("knots", knots, "an int >= 2 or >= 2 strictly increasing finite"
                                " extensions lA - lA0 [m]")
    return a


def knots_from_readings(lA: np.ndarray, lA0: float, k: int) -> np.ndarray:
    """``k`` knots spread evenly over the extensions ``lA - lA0`` [m] of the readings."""
    x = np.asarray(lA, float) - lA0
    lo, hi = float(np.min(x)), float(np.max(x))
    if not hi > lo:
        raise InvalidInputError("experiments", f"lA from {lo + lA0} to {hi + lA0} m",
                                "lA readings that span a range, to fit a spring curve")
    return np.linspace(lo, hi, k)


@dataclass(frozen=True)
class CurveParameters:
    """The curve's fit variables at fixed knots, started from an actuator's own law.

    Attributes
    ----------
    knots
        Knot extensions ``lA - lA0`` [m].
    start
        Starting values ``[F_0, dF_1, ...]`` [N] (the actuator's law at the knots).
    """

    knots: np.ndarray
    start: np.ndarray

    @classmethod
    def from_actuator(cls, actuator: CompliantActuator, knots: np.ndarray) -> CurveParameters:
        """Start from the actuator's law (``kA x`` or its ``spring_curve``) at ``knots``."""
        f = np.asarray(actuator.spring_force(np.asarray(knots, float)), float)
        return cls(np.asarray(knots, float), np.r_[f[0], np.diff(f)])

    @property
    def names(self) -> tuple[str, ...]:
        """Variable names: ``spring_curve.F0``, ``spring_curve.dF1``, ..."""
        rest = [f"{SPRING_CURVE}.dF{i}" for i in range(1, self.knots.size)]
        return (f"{SPRING_CURVE}.F0", *rest)

    @property
    def lower(self) -> np.ndarray:
        """Lower bounds of the scaled variables: increments ``dF_i >= 0`` (F_0 free)."""
        return np.r_[-np.inf, -self.start[1:] / FORCE_SCALE]

    def law(self, values: Sequence[Any]) -> Any:
        """The force law ``F(x)`` for variable values ``[F_0, dF_1, ...]`` (numbers or SX)."""
        forces = [values[0]]
        for v in values[1:]:
            forces.append(forces[-1] + v)
        return lambda x: curve_force(x, self.knots, forces)

    @property
    def transform(self) -> np.ndarray:
        """``T`` (K, K): knot forces ``F = T [F_0, dF_1, ...]``."""
        return np.tril(np.ones((self.knots.size, self.knots.size)))
