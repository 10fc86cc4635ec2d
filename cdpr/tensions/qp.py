r"""Tension distribution as a QP through :mod:`qpsolvers`, every answer re-checked (eqs. 2-5)."""

from __future__ import annotations

import math
import time as _time
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import qpsolvers

from cdpr.errors import InvalidInputError
from cdpr.tensions.batch import PoseBuffers, exact_one, pose_entry, segment_answer
from cdpr.tensions.evaluation import plain_buffers
from cdpr.tensions.inputs import (
    DEFAULT_TOL,
    OBJECTIVES,
    bound_text,
    checked_array,
    checked_bounds,
    checked_fixed,
    checked_names,
    checked_objective,
    checked_solver,
    checked_wrench_matrix,
)
from cdpr.tensions.margin import margin_of, unit_solutions
from cdpr.tensions.objectives_extra import EXTRA_OBJECTIVES, distribute_extra
from cdpr.tensions.problem import admissible, eliminate, residual_violation, wrench_scale
from cdpr.tensions.qpcall import build_qp, solve_qp
from cdpr.tensions.qpcheck import check_function
from cdpr.tensions.qpone import (
    QP_RANGE,
    check_answer,
    check_buffers,
    qp_buffers,
    qp_entry,
    qp_pose,
)
from cdpr.tensions.result import TensionResult
from cdpr.tensions.segment import SEGMENT_REASONS

__all__ = ["OBJECTIVES", "distribute"]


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

    The fixed tensions are eliminated (``W_F t_F = -(w + W_K tau*_K)``); for the QP a cable whose
    bounds coincide is fixed at that value. With at most one free redundancy the answer is exact
    and needs no solver (``exact=True``, see below). Otherwise the QP in ``t_F``, posed at unit
    force scale, is sent to the solver with the tight options and budgets of
    :data:`SOLVER_OPTIONS` (overridable). The answer is re-checked here, in one compiled Function
    of the pose (:func:`~cdpr.tensions.qpcheck.check_function`): polished first (re-solved on its
    active set, projected onto the equalities) unless the backend is an active-set method
    (:data:`~cdpr.tensions.qpcheck.ACTIVE_SET`: its answer solves its working set's equations
    to rounding), it is admissible only when every bound violation is at most ``tol`` times
    the problem's tension scale and ``|W t + w|_inf`` at most ``tol`` times its wrench scale
    (the rule of :func:`cdpr.tensions.problem.admissible`); otherwise the reason says the solver
    failed on a feasible problem.

    One path for every input type, built on :mod:`cdpr.tensions.problem` (the elimination, the
    free solutions, the span test, admissibility): with one free redundancy the exact answer is
    :func:`~cdpr.tensions.batch.distribute_batch` on one pose. Otherwise a feasible problem is
    solved as a :class:`qpsolvers.Problem` built from the same elimination and an infeasible
    one is never sent to a QP backend: when, on a well-conditioned pose, the minimum-norm
    solution or the mid-range's projection onto the solutions is within every free bound (so
    the margin is >= 0), the QP is sent at once and its checked answer decides
    (:mod:`cdpr.tensions.qpone`: one Function prepares the pose, one checks the answer, both
    through the thread's buffers); the capacity margin
    (:func:`~cdpr.tensions.margin.capacity_margin`) is then computed when ``result.margin`` is
    first read (:class:`~cdpr.tensions.result.LazyMargin`). Otherwise the margin decides
    feasibility first. The margin reported is always the capacity margin (docs/model.md), the
    same number as every other path.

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
        improved closed form), ``"weighted"`` (``D = diag(weights)``, ``t_ref = reference`` or 0);
        without a QP (:mod:`~cdpr.tensions.objectives_extra`): ``"min-inf"`` (minimum
        infinity-norm, an LP), ``"puncture"`` (the puncture method) and ``"barycentre"`` (the
        feasible polytope's centroid, at most two free redundancies).
    reference
        Reference tensions (m,) [N].
    weights
        Positive weights (m,) for ``"weighted"``.
    solver
        A name in :data:`qpsolvers.available_solvers`.
    solver_options
        Options passed to the solver (a mapping, or None), over :data:`SOLVER_OPTIONS`.
    tol
        Relative admissibility tolerance: a fraction of the problem's force scale
        (:func:`cdpr.tensions.problem.force_scale`, the largest of ``|w|``, ``|tmin|``,
        ``|tmax|`` and the fixed tensions) for the bounds [N] and the wrench residual [N, N m].
    names
        Cable names (m,) used in the reasons.
    strict
        Raise :class:`~cdpr.errors.InfeasibleTensionError` instead of returning an infeasible
        result.
    exact
        When at most one redundancy is free (and the free cables' wrench matrix has rank d),
        answer from the exact segment without calling the solver: the QP's minimiser on the
        segment is the objective's minimiser along it, clipped to ``[lambda_min, lambda_max]``
        (``solver`` is then reported as ``"exact"``). False calls the QP solver on every
        feasible pose; an infeasible pose is never sent to it (with one free redundancy the
        answer is then the exact segment's, as with True, reported under ``solver``).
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
    if (objective == "min-norm" and reference is None and weights is None and names is None
            and type(solver) is str and solver in _AVAILABLE
            and (solver_options is None or type(solver_options) is dict)):  # else checked below
        # float64 arrays, fixed a dict or None: the thread's buffers, the pose copied in
        b = plain_buffers(W, w, tmin, tmax, fixed, tol, dof, _ONE_FREE if exact else _MANY_FREE,
                          _MANY_FREE)
        if b is not None:
            one = (exact_one(b, tol, start) if type(b) is PoseBuffers  # one free redundancy
                   else qp_pose(b, solver, solver_options, None, None, tol, "min-norm", start))
            if one is not None:
                return one.require() if strict else one
            if not exact and b.free.size == dof + 1:  # infeasible by the exact segment?
                b = plain_buffers(W, w, tmin, tmax, fixed, tol, dof, _ONE_FREE, None)
                one = exact_one(b, tol, start, solver) if b is not None else None
                if one is not None and not one.feasible:
                    return one.require() if strict else one
    # the general path in its own frame (its closures' cells are not made on the fast path)
    return _distribute(W, w, tmin, tmax, fixed, objective, reference, weights, solver,
                       solver_options, tol, names, strict, exact, dof, start)


def _distribute(W: Any, w: Any, tmin: Any, tmax: Any, fixed: Any, objective: str,
                reference: Any, weights: Any, solver: str,
                solver_options: Mapping[str, Any] | None, tol: float,
                names: Sequence[str] | None, strict: bool, exact: bool, dof: int,
                start: float) -> TensionResult:
    """:func:`distribute` past its exact one-pose path (the same arguments, its start time)."""
    if dof not in range(1, 7):
        raise InvalidInputError("dof", dof, "the wrench's rows, an integer in 1..6")
    W = checked_wrench_matrix(W, batch=False, rows=dof)
    m = W.shape[1]
    w = checked_array("w", w, (dof,), "a finite external wrench [N, N m]")
    lo, hi = checked_bounds(tmin, tmax, m)
    idx, vals = checked_fixed(fixed, m)
    solver = checked_solver(solver)
    if solver_options is not None and not isinstance(solver_options, Mapping):
        raise InvalidInputError("solver_options", solver_options,
                                "None or a mapping of the backend's option names to values")
    if not (isinstance(tol, (int, float)) and math.isfinite(tol) and tol > 0):
        raise InvalidInputError("tol", tol, "a finite relative tolerance > 0")
    extra = objective in EXTRA_OBJECTIVES
    if extra and (reference is not None or weights is not None):
        raise InvalidInputError("reference" if reference is not None else "weights",
                                reference if reference is not None else weights,
                                f"None with objective={objective!r} (it takes no reference or"
                                " weights)")
    ref, wts = checked_objective("min-norm" if extra else objective, reference, weights, lo, hi,
                                 (m,), extra=EXTRA_OBJECTIVES)
    if names is not None:  # checked now; the default names are made when a reason needs them
        names = checked_names(names, m)

    def done(t, feasible, reason, margin, used=solver, res=None, viol=None):
        t = np.asarray(t, dtype=float)
        if t.flags.writeable:  # a read-only answer (the batch's) is kept as it is
            t = t.copy()
            t.setflags(write=False)
        if res is None:
            res, viol = residual_violation(W, w, t, lo, hi)
        out = TensionResult(t, bool(feasible), reason, float(res), float(viol),
                            float(margin), used,
                            objective, _time.perf_counter() - start)
        return out.require() if strict else out

    if extra:  # min-inf, puncture, barycentre: :mod:`cdpr.tensions.objectives_extra`
        return done(*distribute_extra(W, w, lo, hi, idx, vals, objective, tol))
    nf = m - idx.size
    def segment() -> TensionResult | None:
        """The batch's exact answer on one pose (one free redundancy), None without a segment."""
        bt = segment_answer(W[None], w[None], lo[None], hi[None], idx, vals[None], tol,
                            None if ref is None else ref[None], None if wts is None else wts[None])
        seg = bt.segment
        if not np.isnan(seg.lambda_min[0]) or seg.reason[0] == 3:  # a segment, or no solution
            return done(bt.tensions[0], bt.feasible[0],
                        "" if bt.feasible[0] else seg.reason_text(0, names), bt.margin[0],
                        "exact" if exact else solver, bt.residual[0], bt.violation[0])
        return None

    if exact and nf == dof + 1:
        one = segment()
        if one is not None:
            return one
    # the QP, a cable whose bounds coincide fixed at that tension (a QP bound lb == ub upsets
    # active-set solvers such as quadprog)
    pinned = np.flatnonzero(hi - lo <= 0.0)
    if pinned.size:
        pinned = np.setdiff1d(pinned, idx)
    # a free redundancy or more on a well-conditioned pose with a distribution known within
    # every bound: the QP at once, its checked answer decides, the margin computed when read
    # (:mod:`cdpr.tensions.qpone`). Otherwise (ill conditioned, pinned cables, an answer not
    # admissible) the margin first.
    if nf >= dof + 1 and not pinned.size:
        b = qp_buffers(dof, m, tuple(idx.tolist()))
        if b is not None:
            b.mat[...], b.w[...], b.lo[...], b.hi[...], b.vals[...] = W, w, lo, hi, vals
            one = qp_pose(b, solver, solver_options, ref, wts, tol, objective, start)
            if one is not None:
                return one
    if not exact and nf == dof + 1:  # no QP is sent where the exact segment says infeasible
        one = segment()
        if one is not None and not one.feasible:
            return one
    E0 = eliminate(W[None], w[None], lo[None], hi[None], idx, vals[None])  # the margin's
    sol = unit_solutions(E0)
    regular = bool(sol[5][0])
    tol_e, sc = tol * float(E0.scale[0]), float(E0.scale[0]) / QP_RANGE
    memo: list = []

    def qp() -> tuple[np.ndarray, str, tuple | None]:
        """The QP's tensions, status and most accurate admissible candidate (solved once)."""
        if memo:
            return memo[0]
        E = E0
        if pinned.size:
            E = eliminate(W[None], w[None], lo[None], hi[None], np.concatenate([idx, pinned]),
                          np.concatenate([vals, lo[pinned]])[None])
        if E.free.size:
            rf = None if wts is None else ref[E.free]
            wf = None if wts is None else wts[E.free]
            problem = build_qp(E.WF[0], E.b[0], E.loF[0], E.hiF[0], rf, wf, sc,
                               regular and not pinned.size)
            x, status = solve_qp(problem, solver, solver_options)
        else:  # every free cable pinned: their tensions are the answer, checked below
            x, status = np.zeros(0), ""
        t, best = E.embed((x * sc)[None])[0], None
        # the answer checked (polished unless the backend is active-set), independently, in
        # one Function call (:mod:`cdpr.tensions.qpone`); a failure status leaves the polishes
        c = check_buffers(check_function(solver, dof, m, tuple(E.idx.tolist())))
        ins = c.ins
        ins[0][:], ins[1][:], ins[2][:], ins[3][:], ins[4][:] = W.ravel(), w, lo, hi, E.vals[0]
        res, viol, ok = check_answer(c, x, sc, E.free, E.idx, E.vals[0], ref, wts,
                                     float(wrench_scale(W, w, sc * QP_RANGE)), tol, status)
        if ok:
            best = (c.out[:m].copy(), res, viol)
        memo.append((t, status, best))
        return memo[0]

    cap = margin_of(E0, sol, tol=tol)
    nm = checked_names(names, m)
    margin, tc = float(cap["margin"][0]), cap["tensions"][0]
    if cap["singular"][0]:
        return done(np.full(m, np.nan), False, SEGMENT_REASONS[3], margin,
                    "exact" if exact else solver)
    if cap["fixed_clearance"][0] < -tol_e:  # fixed tensions outside their own bounds (eq. 5)
        k = int(np.argmin(np.minimum(vals - lo[idx], hi[idx] - vals)))
        j = int(idx[k])
        return done(tc, False, bound_text(j, "fixed", float(vals[k]), nm)
                    + f" outside [{lo[j]:g}, {hi[j]:g}] N", margin, "exact" if exact else solver)
    if margin < -tol_e:  # infeasible, decided by the exact margin: no QP is sent
        dist = np.minimum(tc - lo, hi - tc)
        dist[idx] = np.inf
        j = int(np.argmin(dist))
        side = "lower" if tc[j] - lo[j] <= hi[j] - tc[j] else "upper"
        return done(tc, False, f"bound {j} ({nm[j]}): no distribution respects every bound;"
                    f" the least worst violation is {-margin:.3g} N, at its {side} bound"
                    f" {lo[j] if side == 'lower' else hi[j]:g} N", margin,
                    "exact" if exact else solver)
    if nf == 0:  # every tension fixed, the wrench balanced: nothing to distribute
        return done(tc, True, "", margin, "exact")
    if exact and nf == dof and regular:  # no redundancy: the unique solution
        return done(tc, True, "", margin, "exact")
    t, status, best = qp()
    if best is not None:  # "exact": every free cable pinned, no backend called
        return done(best[0], True, "", margin, solver if pinned.size < nf else "exact", best[1],
                    best[2])
    if margin < 0.0 and admissible(W, w, tc, lo, hi, tol, sc * QP_RANGE)[2]:  # feasible to tol only
        return done(tc, True, "", margin)
    if not status:
        if np.all(np.isfinite(t)):
            res, viol, _ = admissible(W, w, t, lo, hi, tol, sc * QP_RANGE)
            status = (f"answer not admissible (residual {float(res):.3g} [N, N m], bound"
                      f" violation {float(viol):.3g} N, tol {tol_e:.3g} N)")
        else:
            status = "returned no finite tensions"
    return done(t, False, f"solver failed: {solver} {status} (the problem is feasible:"
                f" margin {margin:.3g} N)", margin)


#: The installed backends (a solver name outside them takes the checked path, which says so).
_AVAILABLE = frozenset(qpsolvers.available_solvers)

#: The plain path's buffers (:func:`~cdpr.tensions.evaluation.plain_buffers`): the exact answer
#: (one free redundancy, ``exact=True``), the QP (otherwise).
_ONE_FREE, _MANY_FREE = ("tensions.pose_call", pose_entry), ("tensions.qp_call", qp_entry)
