r"""Tension distribution as a QP through :mod:`qpsolvers`, every answer re-checked (eqs. 2-5)."""

from __future__ import annotations

import time as _time
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import qpsolvers

from cdpr.errors import InfeasibleTensionError, InvalidInputError, UnknownMethodError
from cdpr.tensions._checks import (
    DEFAULT_TOL,
    _array,
    _bound_text,
    _bounds,
    _fixed,
    _names,
    _solver_name,
    _wrench_matrix,
)
from cdpr.tensions.closed_form import _closed_form
from cdpr.tensions.segment import _segment_single

__all__ = ["OBJECTIVES", "SOLVER_OPTIONS", "TensionResult", "distribute"]

OBJECTIVES = ("min-norm", "reference", "weighted")

SOLVER_OPTIONS: dict[str, dict[str, Any]] = {
    "osqp": {
        "eps_abs": 1e-10, "eps_rel": 1e-10, "eps_prim_inf": 1e-10, "eps_dual_inf": 1e-10,
        "polish": True, "polish_refine_iter": 10, "max_iter": 200_000,
        # with OSQP's default rho = 0.1 (adaptive), ADMM stalled at "maximum iterations" on
        # about 1 in 400 feasible eight_cable poses; rho = 1 solves them in a few hundred
        "rho": 1.0,
    },
    "clarabel": {
        "tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10,
        "tol_infeas_abs": 1e-10, "tol_infeas_rel": 1e-10, "max_iter": 500,
    },
    "proxqp": {"eps_abs": 1e-10, "eps_rel": 0.0, "max_iter": 100_000},
    "daqp": {"primal_tol": 1e-10, "dual_tol": 1e-12},
    "piqp": {"eps_abs": 1e-10, "eps_rel": 1e-10},
    "scs": {"eps_abs": 1e-10, "eps_rel": 1e-10, "max_iters": 200_000},
    "highs": {"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10},
    "quadprog": {},
}
"""Tight default options per qpsolvers backend (a backend not listed here gets none)."""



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
        (minus the smallest achievable worst violation). Exact when at most one redundancy is
        free (see :func:`feasible_segment`); for more, computed by an LP (scipy HiGHS) only when
        the QP gave no admissible answer, NaN otherwise.
    solver, objective
        Names used.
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


def _objective(objective, reference, weights, lo, hi, m):
    if objective not in OBJECTIVES:
        raise UnknownMethodError("objective", objective, f"one of {list(OBJECTIVES)}")
    wts = np.ones(m)
    ref = np.zeros(m)
    if objective == "reference":
        ref = (lo + hi) / 2 if reference is None else _array(
            "reference", reference, (m,), "finite reference tensions [N]")
    elif objective == "weighted":
        if weights is None:
            raise InvalidInputError("weights", None, "positive weights (m,) for 'weighted'")
        wts = _array("weights", weights, (m,), "finite weights > 0")
        if np.any(wts <= 0):
            raise InvalidInputError("weights", weights, "weights > 0 (a positive-definite norm)")
        if reference is not None:
            ref = _array("reference", reference, (m,), "finite reference tensions [N]")
    elif reference is not None or weights is not None:
        raise InvalidInputError(
            "reference" if reference is not None else "weights",
            reference if reference is not None else weights,
            "None with objective='min-norm' (use 'reference' or 'weighted')",
        )
    return ref, wts


def _margin_lp(WF, b, loF, hiF, fixed_margin):
    """Max over t_F of the smallest distance to the bounds (LP, scipy HiGHS); (margin, t_F)."""
    from scipy.optimize import linprog

    nf = WF.shape[1]
    c = np.zeros(nf + 1)
    c[-1] = -1.0
    eye = np.eye(nf)
    A_ub = np.block([[-eye, np.ones((nf, 1))], [eye, np.ones((nf, 1))]])
    b_ub = np.concatenate([-loF, hiF])
    A_eq = np.hstack([WF, np.zeros((6, 1))])
    span = float(np.max(hiF - loF, initial=1.0)) + abs(fixed_margin if np.isfinite(fixed_margin)
                                                       else 0.0)
    bounds = [(None, None)] * nf + [(-1e3 * (span + 1.0), min(fixed_margin, span))]
    res = linprog(c, A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=b, bounds=bounds, method="highs")
    if res.status != 0:
        return float("nan"), None
    return float(res.x[-1]), res.x[:nf]


def distribute(
    W: Any,
    w: Any,
    tmin: Any,
    tmax: Any,
    fixed: Any = None,
    *,
    objective: str = "min-norm",
    reference: Any = None,
    weights: Any = None,
    solver: str = "osqp",
    solver_options: Mapping[str, Any] | None = None,
    tol: float = DEFAULT_TOL,
    names: Sequence[str] | None = None,
    strict: bool = False,
) -> TensionResult:
    r"""Tension distribution as a QP through :func:`qpsolvers.solve_problem` (eqs. 2-5).

    .. math:: \min_t \tfrac12 (t - t_{ref})^T D (t - t_{ref}) \quad \text{s.t.}\quad
              W t + w = 0,\ t_K = \tau^*_K,\ t_{min} \le t \le t_{max}

    The fixed tensions are eliminated (``W_F t_F = -(w + W_K tau*_K)``) and the QP in ``t_F`` is
    sent to the solver with the tight options of :data:`SOLVER_OPTIONS` (overridable). The answer
    is re-checked here: it is admissible only when ``|W t + w|_inf <= tol`` and no bound is violated
    by more than ``tol``. When it is not, the problem is diagnosed independently (exactly when at
    most one redundancy is free, by an LP otherwise) to tell infeasibility from solver failure.

    Parameters
    ----------
    W
        Wrench matrix, 6 x m (eq. 3, :func:`cdpr.kinematics.structure_matrix`).
    w
        External wrench on EE1 (6,) [N, N m] about O' (e.g. gravity).
    tmin, tmax
        Tension bounds (m,) [N], ``tmin <= tmax``. The fixed cables' bounds are checked too.
    fixed
        Fixed tensions (eq. 4, the compliant actuator's spring tension ``tau*``):
        ``{index: tension [N]}`` or ``(indices, values [N])``.
    objective
        ``"min-norm"`` (minimum 2-norm, ``D = I``, ``t_ref = 0``), ``"reference"`` (closest to
        ``reference``, default the mid-range ``(tmin + tmax) / 2``: the QP version of Pott's
        improved closed form), ``"weighted"`` (``D = diag(weights)``, ``t_ref = reference`` or 0).
    reference
        Reference tensions (m,) [N].
    weights
        Positive weights (m,) for ``"weighted"``.
    solver
        A name in :data:`qpsolvers.available_solvers`.
    solver_options
        Options passed to the solver, over :data:`SOLVER_OPTIONS`.
    tol
        Admissibility tolerance [N] (bounds) and [N, N m] (wrench residual).
    names
        Cable names (m,) used in the reasons.
    strict
        Raise :class:`~cdpr.errors.InfeasibleTensionError` instead of returning an infeasible
        result.

    Returns
    -------
    TensionResult

    Raises
    ------
    InvalidInputError
        Wrong shapes, ``tmin > tmax``, NaN / inf entries, fixed index out of range, bad weights.
    UnknownMethodError
        Unknown or uninstalled solver, unknown objective.
    InfeasibleTensionError
        Only with ``strict=True``, when no admissible tensions were found.

    """
    start = _time.perf_counter()
    W = _wrench_matrix(W, batch=False)
    m = W.shape[1]
    w = _array("w", w, (6,), "a finite external wrench [N, N m]")
    lo, hi = _bounds(tmin, tmax, m)
    idx, vals = _fixed(fixed, m)
    solver = _solver_name(solver)
    if not (isinstance(tol, (int, float)) and np.isfinite(tol) and tol > 0):
        raise InvalidInputError("tol", tol, "a finite tolerance > 0 [N]")
    ref, wts = _objective(objective, reference, weights, lo, hi, m)
    nm = _names(names, m)

    def done(t, feasible, reason, margin):
        t = np.asarray(t, dtype=float).copy()
        t.setflags(write=False)
        ok = np.all(np.isfinite(t))
        res = float(np.abs(W @ t + w).max()) if ok else float("nan")
        viol = float(max(np.max(lo - t), np.max(t - hi), 0.0)) if ok else float("nan")
        out = TensionResult(t, bool(feasible), reason, res, viol, float(margin), solver,
                            objective, _time.perf_counter() - start)
        return out.require() if strict else out

    # fixed tensions outside their own bounds: infeasible whatever the others do (eq. 5)
    fixed_dist = np.minimum(vals - lo[idx], hi[idx] - vals)
    cf = _closed_form(W, w, idx, vals, ref if objective != "min-norm" else None)
    free, nf = cf.free, cf.free.size
    if cf.residual > tol:
        return done(cf.particular, False, "wrench outside the span of the cables"
                    f" (least-squares residual {cf.residual:.3g} [N, N m])", float("-inf"))
    rfree = cf.null_space.shape[1]
    if np.any(fixed_dist < -tol):
        j = int(idx[np.argmin(fixed_dist)])
        return done(cf.particular, False, _bound_text(j, "fixed", float(vals[idx == j][0]), nm)
                    + f" outside [{lo[j]:g}, {hi[j]:g}] N", float(np.min(fixed_dist)))
    if rfree <= 1:  # exact answer available: the unique solution or the segment
        seg = _segment_single(lo, hi, idx, vals, cf, tol, nm)
        margin = seg[0]
        if margin < -tol:
            return done(cf.particular, False, seg[1], margin)
    else:
        margin = float("nan")
    if nf == 0 or (rfree == 0):
        return done(cf.particular, True, "", margin)

    # QP in the free tensions: 1/2 x^T P x + q^T x, A x = b, lb <= x <= ub
    WF = W[:, free]
    b = -(w + W[:, idx] @ vals)
    if cf.rank < 6:  # redundant rows would upset active-set solvers: keep an independent set
        U = np.linalg.svd(WF)[0]
        WF_eq, b_eq = U[:, : cf.rank].T @ WF, U[:, : cf.rank].T @ b
    else:
        WF_eq, b_eq = WF, b
    P = np.diag(wts[free])
    q = -wts[free] * ref[free]
    problem = qpsolvers.Problem(P, q, A=WF_eq, b=b_eq, lb=lo[free], ub=hi[free])
    opts = {**SOLVER_OPTIONS.get(solver, {}), **dict(solver_options or {})}
    status = ""
    x = np.full(nf, np.nan)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sol = qpsolvers.solve_problem(problem, solver=solver, **opts)
        found = bool(sol.found) and sol.x is not None
        if sol.x is not None and np.shape(sol.x) == (nf,):
            x = np.asarray(sol.x, dtype=float)
        status = "" if found else "reported no solution"
    except Exception as err:  # a backend failure is a result, not a crash
        found = False
        status = f"raised {type(err).__name__}: {err}"
    t = cf.particular.copy()
    t[free] = x
    admissible = bool(np.all(np.isfinite(x))) and (
        np.abs(W @ t + w).max() <= tol and max(np.max(lo - t), np.max(t - hi)) <= tol
    )
    if found and admissible:
        return done(t, True, "", margin)
    # diagnosis: infeasible problem or solver failure?
    if rfree >= 2:
        margin, tF = _margin_lp(WF, b, lo[free], hi[free],
                                float(np.min(fixed_dist, initial=np.inf)))
        if np.isfinite(margin) and margin < -tol and tF is not None:
            dist = np.minimum(tF - lo[free], hi[free] - tF)
            k = int(np.argmin(dist))
            j = int(free[k])
            side = "lower" if tF[k] - lo[j] <= hi[j] - tF[k] else "upper"
            return done(t, False, f"bound {j} ({nm[j]}): no distribution respects every bound;"
                        f" the least worst violation is {-margin:.3g} N, at the {side} bound"
                        f" {lo[j] if side == 'lower' else hi[j]:g} N of cable {j}", margin)
    if not status:
        if np.all(np.isfinite(t)):
            res = float(np.abs(W @ t + w).max())
            viol = float(max(np.max(lo - t), np.max(t - hi), 0.0))
            status = (f"answer not admissible (residual {res:.3g} [N, N m], bound violation"
                      f" {viol:.3g} N, tol {tol:g})")
        else:
            status = "returned no finite tensions"
    return done(t, False, f"solver failed: {solver} {status}", margin)
