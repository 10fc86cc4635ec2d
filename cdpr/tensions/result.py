"""The answer of a tension distribution: tensions, feasibility with its reason, margin."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cdpr.errors import InfeasibleTensionError

__all__ = ["TensionResult"]


@dataclass(frozen=True)
class TensionResult:
    """Outcome of :func:`distribute` at one pose.

    Attributes
    ----------
    tensions
        Tensions (m,) [N] (the solver's answer, NaN when it gave none). Read-only.
    feasible
        True when the tensions are admissible (wrench residual and bound violation at most
        ``tol`` times the problem's force scale) and the solver reported success; never with a
        margin below ``-tol`` times that scale.
    reason
        ``""`` when feasible, else ``"bound i (name) ..."``, ``"wrench outside the span of the
        cables ..."`` (:data:`cdpr.tensions.segment.SEGMENT_REASONS` code 3) or
        ``"solver failed ..."``.
    residual
        ``|W t + w|_inf`` [N, N m] (NaN when no tensions).
    violation
        Largest bound violation ``max(tmin - t, t - tmax, 0)`` [N].
    margin
        The capacity margin (docs/model.md): the largest, over the tension distributions
        satisfying the equalities, of the smallest clearance of a free tension to its bounds [N]
        (a fixed tension's own clearance is not part of it); negative when infeasible (minus the
        smallest achievable worst violation); NaN when the wrench is outside the span of the
        cables. Always computed (:func:`cdpr.tensions.margin.capacity_margin`, the segment's with
        one free redundancy): the same number as every other path.
    solver, objective
        Names used (``solver`` is ``"exact"`` when the exact path answered).
    time
        Wall-clock time of the whole call [s].

    """

    tensions: np.ndarray
    feasible: bool
    reason: str
    residual: float
    violation: float
    margin: float
    solver: str
    objective: str
    time: float

    def require(self) -> TensionResult:
        """Return self if feasible.

        Raises
        ------
        InfeasibleTensionError
            If no admissible tensions were found (``reason`` attached).

        """
        if not self.feasible:
            raise InfeasibleTensionError(
                f"no admissible tension distribution ({self.solver}, {self.objective}):"
                f" {self.reason}", reason=self.reason
            )
        return self
