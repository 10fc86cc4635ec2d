r"""Tension distribution as a QP through :mod:`qpsolvers`, every answer re-checked (eqs. 2-5)."""

from __future__ import annotations

import math
import time as _time
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import qpsolvers

from cdpr.errors import CdprError, InvalidInputError, UnknownMethodError
from cdpr.tensions.closed_form import closed_form_solution
from cdpr.tensions.exact import exact_answer, fast_inputs, free_cables
from cdpr.tensions.fastpath import fast_distribute
from cdpr.tensions.inputs import (
    DEFAULT_TOL,
    bound_text,
    checked_array,
    checked_bounds,
    checked_fixed,
    checked_names,
    checked_solver,
    checked_wrench_matrix,
)
from cdpr.tensions.margin import capacity_margin
from cdpr.tensions.qpcall import qp_call
from cdpr.tensions.result import TensionResult

__all__ = ["OBJECTIVES", "distribute"]

OBJECTIVES = ("min-norm", "reference", "weighted")

def _objective(objective, reference, weights, lo, hi, m):
    if objective not in OBJECTIVES:
        raise UnknownMethodError("objective", objective, f"one of {list(OBJECTIVES)}")
    wts = np.ones(m)
    ref = np.zeros(m)
    if objective == "reference":
        ref = (lo + hi) / 2 if reference is None else checked_array(
            "reference", reference, (m,), "finite reference tensions [N]")
    elif objective == "weighted":
        if weights is None:
            raise InvalidInputError("weights", None, "positive weights (m,) for 'weighted'")
        wts = checked_array("weights", weights, (m,), "finite weights > 0")
        if np.any(wts <= 0):
            raise InvalidInputError("weights", weights, "weights > 0 (a positive-definite norm)")
        if reference is not None:
            ref = checked_array("reference", reference, (m,), "finite reference tensions [N]")
    elif reference is not None or weights is not None:
        raise InvalidInputError(
            "reference" if reference is not None else "weights",
            reference if reference is not None else weights,
            "None with objective='min-norm' (use 'reference' or 'weighted')",
        )
    return ref, wts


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
    exact: bool = True,
    dof: int = 6,
) -> TensionResult:
    r"""Tension distribution as a QP through :func:`qpsolvers.solve_problem` (eqs. 2-5).

    .. math:: \min_t \tfrac12 (t - t_{ref})^T D (t - t_{ref}) \quad \text{s.t.}\quad
              W t + w = 0,\ t_K = \tau^*_K,\ t_{min} \le t \le t_{max}

    The fixed tensions are eliminated (``W_F t_F = -(w + W_K tau*_K)``); a cable whose bounds
    coincide is fixed at that value. With at most one free redundancy the answer is exact and
    needs no solver (``exact=True``, see below). Otherwise the QP in ``t_F``, its equality rows
    scaled to unit norm, is sent to the solver with the tight options and budgets of
    :data:`SOLVER_OPTIONS` (overridable). The answer is re-checked here: it is admissible only when
    ``|W t + w|_inf <= tol`` and no bound is violated by more than ``tol`` (an answer off the
    equalities by the solver's tolerance is projected back onto them first). When it is not, the
    exact margin (:mod:`cdpr.tensions.margin`) tells infeasibility from solver failure.

    float64 arrays with fixed tensions given as a mapping (or None) take a fast path
    (:mod:`cdpr.tensions.fastpath`): one buffered CasADi Function per problem structure does the
    checks, the elimination and, with one free redundancy, the whole exact answer; on the QP path
    one Function builds the QP and another re-checks the answer. Whatever it cannot decide (bad
    input, coinciding bounds, a nearly singular ``W_F``, a failed QP) goes through the general
    numpy path below, with the same answers and errors. Many poses at once:
    :func:`cdpr.tensions.batch.distribute_batch`.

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
    exact
        When at most one redundancy is free (and the free cables' wrench matrix has rank 6),
        answer from the exact segment without calling the solver: the QP's minimiser on the
        segment is the objective's minimiser along it, clipped to ``[lambda_min, lambda_max]``
        (``solver`` is then reported as ``"exact"``). False always calls the QP solver.
    dof
        Rows of ``W`` and ``w``: 6, or a reduced motion pattern's n
        (:func:`cdpr.kinematics.motion_selection`; e.g. 2 for a planar point robot).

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
    if dof not in range(1, 7):
        raise InvalidInputError("dof", dof, "the wrench's rows, an integer in 1..6")
    fast = None
    if objective == "min-norm" and reference is None and weights is None:
        fast = fast_distribute(W, w, tmin, tmax, fixed, objective, None, None, solver,
                               solver_options, tol, names, strict, exact, dof, start)
    elif (type(tmin) is np.ndarray and type(tmax) is np.ndarray and tmin.ndim == 1
          and tmin.shape == tmax.shape):
        try:  # bad weights or reference: the general path raises, in its order of checks
            ref, wts = _objective(objective, reference, weights, tmin, tmax, tmin.size)
        except CdprError:
            pass
        else:
            fast = fast_distribute(W, w, tmin, tmax, fixed, objective, ref, wts, solver,
                                   solver_options, tol, names, strict, exact, dof, start)
    if fast is not None:
        return fast
    fast = fast_inputs(W, w, tmin, tmax, fixed, dof)
    if fast is None:  # the full checks: they name the bad argument
        W = checked_wrench_matrix(W, batch=False, rows=dof)
        m = W.shape[1]
        w = checked_array("w", w, (dof,), "a finite external wrench [N, N m]")
        lo, hi = checked_bounds(tmin, tmax, m)
        idx, vals = checked_fixed(fixed, m)
    else:
        W, w, lo, hi, idx, vals = fast
        m = W.shape[1]
    if solver not in qpsolvers.available_solvers:
        solver = checked_solver(solver)  # raises
    if not (isinstance(tol, (int, float)) and math.isfinite(tol) and tol > 0):
        raise InvalidInputError("tol", tol, "a finite tolerance > 0 [N]")
    if objective == "min-norm" and reference is None and weights is None:
        ref = wts = None  # D = I, t_ref = 0: no arrays needed
    else:
        ref, wts = _objective(objective, reference, weights, lo, hi, m)
    if names is not None and len(names) != m:
        checked_names(names, m)  # raises

    def nm() -> tuple[str, ...]:
        return checked_names(names, m)

    def done(t, feasible, reason, margin, used=solver, res=None, viol=None):
        t = np.array(t, dtype=float)
        t.setflags(write=False)
        if res is None:
            res, viol = _errors(W, w, t, lo, hi)
        out = TensionResult(t, bool(feasible), reason, res, viol, float(margin), used,
                            objective, _time.perf_counter() - start)
        return out.require() if strict else out

    # fixed tensions outside their own bounds: infeasible whatever the others do (eq. 5)
    t0 = np.zeros(m)
    if idx.size:
        fixed_dist = np.minimum(vals - lo[idx], hi[idx] - vals)
        t0[idx] = vals
        if fixed_dist.min() < -tol:
            k = int(np.argmin(fixed_dist))
            j = int(idx[k])
            return done(t0, False, bound_text(j, "fixed", float(vals[k]), nm())
                        + f" outside [{lo[j]:g}, {hi[j]:g}] N", float(fixed_dist[k]))
    else:
        fixed_dist = _NO_FIXED
    # a cable whose bounds coincide is fixed at that tension (a QP bound lb == ub upsets
    # active-set solvers such as quadprog)
    if (hi - lo).min() <= 0.0:
        pinned = np.setdiff1d(np.flatnonzero(hi - lo <= 0.0), idx)
        if pinned.size:
            idx = np.concatenate([idx, pinned])
            vals = np.concatenate([vals, lo[pinned]])
            t0[pinned] = lo[pinned]
    if idx.size:
        free = free_cables(m, idx)
        WF = W[:, free]
        b = -w - W[:, idx] @ vals
    else:
        free, WF, b = np.arange(m), W, -w
    nf = free.size
    if exact and nf in (dof, dof + 1):
        out = exact_answer(W, w, WF, b, lo, hi, t0, free, ref, wts, tol, fixed_dist, nm)
        if out is not None:
            return done(*out, used="exact")
    # QP in the free tensions, equality rows equilibrated:
    # 1/2 x^T P x + q^T x, A x = b, lb <= x <= ub
    rows = np.sqrt(np.einsum("ij,ij->i", WF, WF))
    if rows.min() == 0.0:
        rows[rows == 0.0] = 1.0
    P, q = _quadratic(ref, wts, free)
    x, status = qp_call(P, q, WF / rows[:, None], b / rows, lo[free], hi[free], solver,
                    solver_options)
    t = t0.copy()
    t[free] = x
    res, viol = _errors(W, w, t, lo, hi)
    if res <= tol and viol <= tol and not status:  # the independent check
        return done(t, True, "", float("nan"), res=res, viol=viol)
    # diagnosis: with at most one free redundancy the exact segment decides at once
    ex = exact_answer(W, w, WF, b, lo, hi, t0, free, ref, wts, tol, fixed_dist, nm) \
        if nf in (dof, dof + 1) else None
    if ex is not None and not ex[1]:
        return done(t, False, ex[2], ex[3])
    # otherwise the exact decomposition (span, rank), then the exact margin
    cf = closed_form_solution(W, w, idx, vals, None)
    if cf.residual > tol:
        return done(cf.particular, False, "wrench outside the span of the cables"
                    f" (least-squares residual {cf.residual:.3g} [N, N m])", float("-inf"))
    if np.all(np.isfinite(x)):  # polish: back onto the equalities (solver tolerances)
        tp = t.copy()
        tp[free] = x + np.linalg.lstsq(WF, b - WF @ x, rcond=None)[0]
        if _admissible(W, w, tp, lo, hi, tol):
            return done(tp, True, "", float("nan"))
    if cf.rank < dof:  # redundant rows upset active-set solvers: keep an independent set
        U = np.linalg.svd(WF)[0][:, : cf.rank]
        x2, status2 = qp_call(*_quadratic(ref, wts, free), U.T @ WF, U.T @ b,
                          lo[free], hi[free], solver, solver_options)
        t2 = t0.copy()
        t2[free] = x2
        if _admissible(W, w, t2, lo, hi, tol) and not status2:
            return done(t2, True, "", float("nan"))
    margin = float("nan") if ex is None else float(ex[3])
    if not np.isfinite(margin):
        cap = capacity_margin(W[None], w[None], lo[None], hi[None], idx, vals[None])
        margin = float(cap["margin"][0])
    if np.isfinite(margin) and margin < -tol:
        tF = cap["tensions"][0]
        dist = np.minimum(tF - lo, hi - tF)
        j = int(np.argmin(dist))
        side = "lower" if tF[j] - lo[j] <= hi[j] - tF[j] else "upper"
        return done(t, False, f"bound {j} ({nm()[j]}): no distribution respects every bound;"
                    f" the least worst violation is {-margin:.3g} N, at its {side} bound"
                    f" {lo[j] if side == 'lower' else hi[j]:g} N", margin)
    if not status:
        if np.all(np.isfinite(t)):
            res = float(np.abs(W @ t + w).max())
            viol = float(max(np.max(lo - t), np.max(t - hi), 0.0))
            status = (f"answer not admissible (residual {res:.3g} [N, N m], bound violation"
                      f" {viol:.3g} N, tol {tol:g})")
        else:
            status = "returned no finite tensions"
    return done(t, False, f"solver failed: {solver} {status} (the problem is feasible:"
                f" margin {margin:.3g} N)", margin)


_NO_FIXED = np.zeros(0)
_NO_FIXED.setflags(write=False)


def _errors(W, w, t, lo, hi) -> tuple[float, float]:
    """``|W t + w|_inf`` [N, N m] and the largest bound violation [N] (NaN for NaN tensions)."""
    res = float(np.abs(W @ t + w).max())
    viol = float(max(np.maximum(lo - t, t - hi).max(), 0.0))
    return res, viol


def _quadratic(ref, wts, free) -> tuple[np.ndarray, np.ndarray]:
    """``P, q`` of the QP in the free tensions (``D = I``, ``t_ref = 0`` when both are None)."""
    if wts is None:
        return np.eye(free.size), np.zeros(free.size)
    return np.diag(wts[free]), -wts[free] * ref[free]


def _admissible(W, w, t, lo, hi, tol) -> bool:
    """The independent check: finite, ``|W t + w|_inf <= tol`` and bounds to ``tol``."""
    if not np.all(np.isfinite(t)):
        return False
    return bool(np.abs(W @ t + w).max() <= tol and (lo - t).max() <= tol
                and (t - hi).max() <= tol)
