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
        True when the tensions are admissible (wrench residual and bound violation <= ``tol``)
        and the solver reported success.
    reason
        ``""`` when feasible, else ``"bound i (name) ..."``, ``"wrench outside the span of the
        cables"`` or ``"solver failed ..."``.
    residual
        ``|W t + w|_inf`` [N, N m] (NaN when no tensions).
    violation
        Largest bound violation ``max(tmin - t, t - tmax, 0)`` [N].
    margin
        Largest, over the tension distributions satisfying the equalities, of the smallest
        distance of any tension (fixed ones included) to its bounds [N]; negative when infeasible
        (minus the smallest achievable worst violation). Given by the exact path (at most one
        free redundancy); on the QP path computed (:func:`cdpr.tensions.margin.capacity_margin`)
        only when the QP gave no admissible answer, NaN otherwise (the whole-robot
        :func:`cdpr.statics.equilibrium.solve_robot` always reports it).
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

    @classmethod
    def _fast(cls, tensions: np.ndarray, feasible: bool, reason: str, residual: float,
              violation: float, margin: float, solver: str, objective: str,
              time: float) -> TensionResult:
        """The same instance as ``cls(...)``, built ~3x cheaper (for the single-call fast path).

        The frozen dataclass's ``__init__`` sets each field through ``object.__setattr__``; this
        fills the instance's ``__dict__`` directly (no ``__post_init__`` or validation is
        skipped: the class has none). Arguments as the fields, in order.
        """
        out = object.__new__(cls)
        d = out.__dict__
        d["tensions"] = tensions
        d["feasible"] = feasible
        d["reason"] = reason
        d["residual"] = residual
        d["violation"] = violation
        d["margin"] = margin
        d["solver"] = solver
        d["objective"] = objective
        d["time"] = time
        return out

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
