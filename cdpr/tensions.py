r"""Tension distribution of a redundant CDPR with imposed (compliant actuator) tensions (eqs. 2-5).

Sign convention of :mod:`cdpr.kinematics`: the wrench matrix ``W`` (6 x m) has columns
``[u_i; p_i x u_i]`` with ``u_i`` from EE1 towards the frame and moments about O', and the static
equilibrium of EE1 under tensions ``t`` [N] and an external wrench ``w`` [N, N m] is

.. math:: W t + w = 0, \qquad t_{min} \le t \le t_{max}, \qquad t_K = \tau^*_K \quad (eqs. 2, 4, 5)

where ``K`` are the *fixed* tensions: the compliant actuator's spring tension ``tau* = k (l - l0)``
(eq. 4) is imposed as an equality, so that of the ``r = m - 6`` redundancies ``r - k`` remain free
(eq. 5). The fixed tensions are eliminated before solving: with ``F`` the free cables,

.. math:: W_F t_F = b, \qquad b = -(w + W_K t_K).

Three tools, one convention:

- :func:`closed_form`: the particular + null-space solution ``t_F = -W_F^+ b' + N \lambda`` of
  eqs. 2/5 (or the projection of a reference tension onto the solution set, Pott's *improved closed
  form*).
- :func:`distribute`: a QP through :mod:`qpsolvers` (minimum 2-norm, closest to a reference
  tension, or weighted 2-norm), every answer re-checked here (wrench residual, bounds).
- :func:`feasible_segment`: when one redundancy remains (``m - 6 - k == 1``, the paper's 8-cable
  robot with the spring tension fixed) the exact feasible interval of ``lambda``, vectorised over
  many poses.

Feasibility is decided everywhere by the same criterion: a tension vector is *admissible* when
``|W t + w|_inf <= tol`` and no bound is violated by more than ``tol`` [N] (default
:data:`DEFAULT_TOL`). Infeasibility is an answer (``feasible=False`` with a reason), not an
exception, unless the caller asks for one (``strict=True`` / :meth:`TensionResult.require`).
"""

from __future__ import annotations

import time as _time
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import qpsolvers

from .errors import InfeasibleTensionError, InvalidInputError, UnknownMethodError

__all__ = [
    "DEFAULT_TOL",
    "OBJECTIVES",
    "SEGMENT_REASONS",
    "SOLVER_OPTIONS",
    "ClosedForm",
    "TensionResult",
    "TensionSegment",
    "closed_form",
    "distribute",
    "feasible_segment",
]

DEFAULT_TOL = 1e-7
"""Admissibility tolerance [N] (bounds) and [N, N m] (wrench residual)."""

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

SEGMENT_REASONS = (
    "feasible",
    "bounds",
    "fixed tension outside its bounds",
    "singular: the free cables' wrench matrix has rank < 6 (the wrench may be outside their span)",
    "non-finite input",
)
"""Meaning of :attr:`TensionSegment.reason` codes."""

_CHUNK = 32_768


# --------------------------------------------------------------------------------------------
# Input checks


def _array(name: str, value: Any, shape: tuple[int, ...] | None, what: str) -> np.ndarray:
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError(name, value, what) from None
    if shape is not None and a.shape != shape:
        raise InvalidInputError(name, value, f"{what} of shape {shape} (got {a.shape})")
    if not np.all(np.isfinite(a)):
        raise InvalidInputError(name, value, f"{what} with finite entries (no NaN / inf)")
    return a


def _wrench_matrix(W: Any, batch: bool) -> np.ndarray:
    what = "a finite wrench matrix W, 6 x m" + (" or N x 6 x m" if batch else "")
    try:
        a = np.asarray(W, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError("W", W, what) from None
    ok_dims = (2, 3) if batch else (2,)
    if a.ndim not in ok_dims or a.shape[-2] != 6 or a.shape[-1] < 1:
        raise InvalidInputError("W", W, f"{what} (got shape {a.shape})")
    if not np.all(np.isfinite(a)):
        raise InvalidInputError("W", W, f"{what} with finite entries (no NaN / inf)")
    return a


def _bounds(tmin: Any, tmax: Any, m: int, lead: tuple[int, ...] = ()) -> tuple:
    shapes = ((m,), (*lead, m)) if lead else ((m,),)
    lo = _array("tmin", tmin, None, "finite lower tension bounds [N]")
    hi = _array("tmax", tmax, None, "finite upper tension bounds [N]")
    for name, a, raw in (("tmin", lo, tmin), ("tmax", hi, tmax)):
        if a.shape not in shapes:
            raise InvalidInputError(
                name, raw, f"tension bounds [N] of shape {' or '.join(map(str, shapes))}"
                f" (got {a.shape})"
            )
    bad = np.broadcast_to(lo > hi, np.broadcast_shapes(lo.shape, hi.shape))
    if np.any(bad):
        at = tuple(np.argwhere(bad)[0])
        raise InvalidInputError(
            "tmin", tmin, f"tmin <= tmax for every cable (cable {at[-1]}: tmin ="
            f" {np.broadcast_to(lo, bad.shape)[at]:g} > tmax ="
            f" {np.broadcast_to(hi, bad.shape)[at]:g} [N])"
        )
    return lo, hi


def _fixed(fixed: Any, m: int, lead: tuple[int, ...] = ()) -> tuple[np.ndarray, np.ndarray]:
    """Parse ``fixed`` into indices (k,) and values (k,) or (N, k) [N]."""
    expected = (
        "None, a mapping {cable index: tension [N]} or a tuple (indices, values [N])"
        + (" with values of shape (k,) or (N, k)" if lead else "")
    )
    if fixed is None:
        return np.zeros(0, dtype=int), np.zeros((*lead, 0))
    if isinstance(fixed, Mapping):
        items = sorted(fixed.items())
        idx_raw, val_raw = [k for k, _ in items], [v for _, v in items]
    elif isinstance(fixed, tuple) and len(fixed) == 2:
        idx_raw, val_raw = fixed
    else:
        raise InvalidInputError("fixed", fixed, expected)
    try:
        idx = np.asarray(idx_raw).reshape(-1)
    except (TypeError, ValueError):
        raise InvalidInputError("fixed", fixed, expected) from None
    if idx.size and not np.issubdtype(idx.dtype, np.integer):
        raise InvalidInputError("fixed", fixed, f"integer cable indices in 0..{m - 1}")
    idx = idx.astype(int)
    if np.any((idx < 0) | (idx >= m)):
        raise InvalidInputError("fixed", idx.tolist(), f"cable indices in 0..{m - 1}")
    if len(set(idx.tolist())) != idx.size:
        raise InvalidInputError("fixed", idx.tolist(), "distinct cable indices")
    k = idx.size
    vals = _array("fixed", val_raw, None, "finite fixed tensions [N]")
    if vals.shape == (k,) or (k == 1 and vals.shape == ()):
        vals = np.broadcast_to(vals.reshape(k), (*lead, k))
    elif not (lead and vals.shape == (*lead, k)):
        raise InvalidInputError(
            "fixed", val_raw, f"{k} fixed tensions [N] of shape ({k},)"
            + (f" or {(*lead, k)}" if lead else "") + f" (got {vals.shape})"
        )
    order = np.argsort(idx)
    return idx[order], vals[..., order]


def _names(names: Sequence[str] | None, m: int) -> tuple[str, ...]:
    if names is None:
        return tuple(f"cable {i}" for i in range(m))
    names = tuple(str(n) for n in names)
    if len(names) != m:
        raise InvalidInputError("names", names, f"{m} cable names, one per column of W")
    return names


def _solver_name(solver: Any) -> str:
    installed = list(qpsolvers.available_solvers)
    if not isinstance(solver, str) or solver not in installed:
        raise UnknownMethodError(
            "solver", solver,
            f"one of the installed QP solvers {installed}; a solver listed in"
            " https://github.com/qpsolvers/qpsolvers#solvers can be installed with"
            f" `pip install qpsolvers[{solver if isinstance(solver, str) else '<name>'}]`",
        )
    return solver


def _bound_text(j: int, side: str, value: float, names: Sequence[str]) -> str:
    return f"bound {j} ({names[j]}): {side} tension {value:.6g} N"


# --------------------------------------------------------------------------------------------
# Closed form (eqs. 2 and 5)


@dataclass(frozen=True)
class ClosedForm:
    r"""Particular + null-space solution ``t = t_p + N lambda`` of eqs. 2 / 5 at one pose.

    Attributes
    ----------
    particular
        Particular solution ``t_p`` [N], shape (m,): the fixed tensions at their values and, on
        the free cables, ``-W_F^+ b'`` (minimum 2-norm, eq. 2) or the reference projected onto
        the solution set (``t_ref - W_F^+ (W_F t_ref - b)``, improved closed form).
    null_space
        Orthonormal basis N of what remains free, shape (m, r_free), zero on the fixed rows.
    free, fixed
        Indices of the free and fixed cables.
    rank
        Rank of the free cables' wrench matrix ``W_F``.
    residual
        ``|W t_p + w|_inf`` [N, N m]: above tolerance when the wrench is outside the span of the
        free cables (then ``t_p`` is the least-squares compromise).

    """

    particular: np.ndarray
    null_space: np.ndarray
    free: np.ndarray
    fixed: np.ndarray
    rank: int
    residual: float

    def tensions(self, lam: Any) -> np.ndarray:
        """Tensions ``t_p + N lambda`` [N] for a null-space coordinate ``lambda`` (r_free,)."""
        return self.particular + self.null_space @ np.asarray(lam, dtype=float)


def _closed_form(W, w, idx, vals, reference, rtol=1e-10) -> ClosedForm:
    m = W.shape[1]
    free = np.setdiff1d(np.arange(m), idx)
    WF = W[:, free]
    b = -(w + W[:, idx] @ vals)
    t = np.zeros(m)
    t[idx] = vals
    if free.size == 0:
        return ClosedForm(t, np.zeros((m, 0)), free, idx, 0, float(np.abs(W @ t + w).max()))
    U, s, Vt = np.linalg.svd(WF)
    rank = int(np.sum(s > rtol * max(s.max(initial=0.0), 1.0)))
    # t_F = t_ref - W_F^+ (W_F t_ref - b)  (t_ref = 0: the minimum-norm -W^+ w of eq. 2)
    ref = np.zeros(free.size) if reference is None else reference[free]
    rhs = U[:, :rank].T @ (b - WF @ ref)
    t[free] = ref + Vt[:rank].T @ (rhs / s[:rank])
    N = np.zeros((m, free.size - rank))
    N[free] = Vt[rank:].T
    return ClosedForm(t, N, free, idx, rank, float(np.abs(W @ t + w).max()))


def closed_form(
    W: Any, w: Any, fixed: Any = None, reference: Any = None
) -> ClosedForm:
    r"""Particular + null-space solution of ``W t + w = 0`` with fixed tensions (eqs. 2, 5).

    .. math:: t_F = t_{ref,F} - W_F^{+} (W_F t_{ref,F} - b) + N \lambda, \qquad
              b = -(w + W_K \tau^*_K), \qquad t_K = \tau^*_K

    With ``reference=None`` (``t_ref = 0``) this is the paper's eq. 2 restricted to the free cables
    (eq. 5): ``-W_F^+ b'`` is the free tensions' minimum 2-norm solution. With a reference (e.g.
    the mid-range ``(tmin + tmax) / 2``) the particular solution is Pott's *improved closed form*,
    the point of the solution set closest to the reference. Bounds are not considered.

    Parameters
    ----------
    W
        Wrench matrix, 6 x m (columns ``[u_i; p_i x u_i]``, eq. 3).
    w
        External wrench on EE1 (6,) [N, N m] about O'.
    fixed
        Fixed tensions (eq. 4): ``{index: tension [N]}`` or ``(indices, values [N])``.
    reference
        Reference tensions (m,) [N], or None.

    Returns
    -------
    ClosedForm
        Particular solution, null-space basis of the free cables, rank and wrench residual.

    Raises
    ------
    InvalidInputError
        Wrong shapes, non-finite entries, fixed index out of range.

    """
    W = _wrench_matrix(W, batch=False)
    m = W.shape[1]
    w = _array("w", w, (6,), "a finite external wrench [N, N m]")
    idx, vals = _fixed(fixed, m)
    ref = None if reference is None else _array("reference", reference, (m,), "tensions [N]")
    return _closed_form(W, w, idx, vals, ref)


# --------------------------------------------------------------------------------------------
# QP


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


# --------------------------------------------------------------------------------------------
# Exact segment (one free redundancy), vectorised


@dataclass(frozen=True)
class TensionSegment:
    r"""Exact feasible segment ``t(lambda) = t_p + lambda n`` of :func:`feasible_segment`.

    Shapes are given for a batch of N poses; a single pose (W of shape 6 x m) gives the same
    fields without the leading N.

    Attributes
    ----------
    lambda_min, lambda_max
        Ends of the feasible interval of ``lambda`` [N] (``lambda_min > lambda_max`` when
        infeasible; ``n`` is a unit vector, so ``lambda`` is in newtons).
    feasible
        ``margin >= -tol`` and the pose is regular (bool).
    margin
        :math:`\max_\lambda \min_j \min(t_j(\lambda) - t_{min,j},\ t_{max,j} - t_j(\lambda))` [N]
        over every cable, fixed ones included: the largest uniform clearance to the bounds; when
        negative, minus the smallest achievable worst violation. NaN on singular poses.
    lambda_margin
        A ``lambda`` achieving the margin [N].
    particular
        ``t_p`` (N, m) [N]: fixed tensions and the free cables' minimum-norm solution (eq. 5).
    direction
        Unit null-space direction ``n`` (N, m) of the free cables, zero on the fixed ones, signed
        so that its components sum to a non-negative value.
    reason
        Codes (N,) int8 indexing :data:`SEGMENT_REASONS`.
    limit_low, limit_high
        Cable whose bound sets ``lambda_min`` / ``lambda_max`` (N,) int (-1 when none).
    tmin, tmax
        The bounds used, broadcastable to (N, m) [N].

    """

    lambda_min: np.ndarray
    lambda_max: np.ndarray
    feasible: np.ndarray
    margin: np.ndarray
    lambda_margin: np.ndarray
    particular: np.ndarray
    direction: np.ndarray
    reason: np.ndarray
    limit_low: np.ndarray
    limit_high: np.ndarray
    tmin: np.ndarray
    tmax: np.ndarray

    def tensions(self, lam: Any) -> np.ndarray:
        """Tensions ``t_p + lambda n`` [N] at ``lambda`` [N] (scalar or shape (N,))."""
        lam = np.asarray(lam, dtype=float)
        return self.particular + lam[..., None] * self.direction

    @property
    def tensions_min(self) -> np.ndarray:
        """Tensions at ``lambda_min`` [N], (N, m)."""
        return self.tensions(self.lambda_min)

    @property
    def tensions_max(self) -> np.ndarray:
        """Tensions at ``lambda_max`` [N], (N, m)."""
        return self.tensions(self.lambda_max)

    def reason_text(self, i: int | None = None, names: Sequence[str] | None = None) -> str:
        """Reason in words for pose ``i`` (None for a single pose): ``"bound j (name) ..."``."""
        sel = () if i is None else (i,)
        code = int(self.reason[sel])
        m = self.particular.shape[-1]
        nm = _names(names, m)
        tmin = np.broadcast_to(self.tmin, self.particular.shape)[sel]
        tmax = np.broadcast_to(self.tmax, self.particular.shape)[sel]
        if code == 2:  # the fixed cables are those off the null direction
            t = self.particular[sel]
            viol = np.where(self.direction[sel] == 0, np.maximum(tmin - t, t - tmax), -np.inf)
            j = int(np.argmax(viol))
            return _bound_text(j, "fixed", float(t[j]), nm) + (
                f" outside [{tmin[j]:g}, {tmax[j]:g}] N")
        if code != 1:
            return "" if code == 0 else SEGMENT_REASONS[code]
        lo_j, hi_j = int(self.limit_low[sel]), int(self.limit_high[sel])
        n = self.direction[sel]
        side = {True: ("lower", tmin), False: ("upper", tmax)}
        s_lo = side[bool(n[lo_j] > 0)]
        s_hi = side[bool(n[hi_j] < 0)]
        return (
            f"bound {lo_j} ({nm[lo_j]}): its {s_lo[0]} bound {s_lo[1][lo_j]:g} N and the"
            f" {s_hi[0]} bound {s_hi[1][hi_j]:g} N of cable {hi_j} ({nm[hi_j]}) cannot both hold"
            f" (lambda_min {float(self.lambda_min[sel]):.6g} > lambda_max"
            f" {float(self.lambda_max[sel]):.6g} N, margin {float(self.margin[sel]):.3g} N)"
        )


def _segment_chunk(W, w, lo, hi, idx, vals, tol, rtol):
    """Core of the exact segment for a chunk: W (n,6,m), w (n,6), lo/hi (n|1,m), vals (n,k)."""
    n_pose, _, m = W.shape
    free = np.setdiff1d(np.arange(m), idx)
    WF = W[:, :, free]
    b = -w
    if idx.size:
        b = b - np.einsum("nij,nj->ni", W[:, :, idx], vals)
    # W_F^T = Q R (complete QR): the first 6 columns of Q span the rows of W_F, the 7th is the
    # null direction; the minimum-norm solution of W_F t = b is Q_1 R^-T b (eq. 2).
    Q, R = np.linalg.qr(WF.transpose(0, 2, 1), mode="complete")
    R6 = R[:, :6, :]
    d = np.abs(np.diagonal(R6, axis1=1, axis2=2))
    regular = d.min(axis=1) > rtol * np.maximum(d.max(axis=1), 1.0)
    R6 = np.where(regular[:, None, None], R6, np.eye(6))
    y = np.linalg.solve(R6.transpose(0, 2, 1), b[..., None])
    tF = (Q[:, :, :6] @ y)[..., 0]
    nF = Q[:, :, 6]
    sign = np.where(nF.sum(axis=1) < 0, -1.0, 1.0)
    nF *= sign[:, None]
    lam_min, lam_max, j_lo, j_hi, margin, lam_margin = _line_interval(
        tF, nF, lo[:, free], hi[:, free]
    )
    reason = np.where(lam_min <= lam_max, 0, 1).astype(np.int8)
    if idx.size:
        fdist = np.minimum(vals - lo[:, idx], hi[:, idx] - vals)
        fmin = fdist.min(axis=1)
        margin = np.minimum(margin, fmin)
        reason = np.where(fmin < -tol, np.int8(2), reason)
    feasible = regular & (margin >= -tol)
    reason = np.where(feasible, np.int8(0), reason)
    reason = np.where((reason == 0) & ~feasible, np.int8(1), reason)
    reason = np.where(regular, reason, np.int8(3))
    margin = np.where(regular, margin, np.nan)
    t_p = np.zeros((n_pose, m))
    t_p[:, free] = tF
    direction = np.zeros((n_pose, m))
    direction[:, free] = nF
    if idx.size:
        t_p[:, idx] = vals
    return (lam_min, lam_max, feasible, margin, lam_margin, t_p, direction, reason,
            free[j_lo], free[j_hi])


def _line_interval(tF, nF, loF, hiF):
    """Feasible interval and margin along lines ``tF + lambda nF`` (n, f), bounds (n|1, f).

    Returns ``lambda_min, lambda_max`` [N], the (local) indices of the cables setting them, the
    margin [N] and a ``lambda`` achieving it.
    """
    n_pose, f = tF.shape
    # one increasing and one decreasing line of lambda per cable:
    # t_j - tmin_j = (tF_j - tmin_j) + n_j lambda,  tmax_j - t_j = (tmax_j - tF_j) - n_j lambda
    pos = nF > 0
    b_abs = np.abs(nF)
    a_inc = np.where(pos, tF - loF, hiF - tF)
    a_dec = np.where(pos, hiF - tF, tF - loF)
    ar = np.arange(n_pose)
    with np.errstate(divide="ignore", invalid="ignore"):
        low = np.where(b_abs > 0, -a_inc / b_abs, np.where(a_inc >= 0, -np.inf, np.inf))
        high = np.where(b_abs > 0, a_dec / b_abs, np.where(a_dec >= 0, np.inf, -np.inf))
        j_lo = np.argmax(low, axis=1)
        j_hi = np.argmin(high, axis=1)
        lam_min = low[ar, j_lo]
        lam_max = high[ar, j_hi]
        # margin = max over lambda of the min of the lines = min over (increasing i, decreasing
        # k) pairs of the value where they cross, (a_i b_k + a_k b_i) / (b_i + b_k)
        bi, bk = b_abs[:, :, None], b_abs[:, None, :]
        den = (bi + bk).reshape(n_pose, -1)
        val = (a_inc[:, :, None] * bk + a_dec[:, None, :] * bi).reshape(n_pose, -1) / den
        val = np.where(den > 0, val, np.inf)
        p = np.argmin(val, axis=1)
        margin = val[ar, p]
        pi, pk = np.divmod(p, f)
        lam_margin = (a_dec[ar, pk] - a_inc[ar, pi]) / den[ar, p]
    return lam_min, lam_max, j_lo, j_hi, margin, lam_margin


def feasible_segment(
    W: Any,
    w: Any,
    tmin: Any,
    tmax: Any,
    fixed: Any = None,
    *,
    tol: float = DEFAULT_TOL,
    rtol: float = 1e-10,
    chunk: int = _CHUNK,
) -> TensionSegment:
    r"""Exact feasible interval of ``lambda`` when one redundancy remains (eq. 5), vectorised.

    With ``k`` fixed tensions and ``m - 6 - k == 1`` (the paper's 8-cable robot with the spring
    tension ``tau*`` fixed), the solutions of eq. 5 form the line ``t(lambda) = t_p + lambda n``
    (``t_p`` the minimum-norm solution of the free cables, ``n`` the unit null direction of their
    wrench matrix ``W_F``). The bounds give one interval per cable; their intersection is

    .. math:: \lambda_{min} = \max_j \frac{t_{b,j} - t_{p,j}}{n_j}, \qquad
              \lambda_{max} = \min_j \frac{t_{b',j} - t_{p,j}}{n_j}

    (``t_b`` the lower bound where ``n_j > 0``, the upper one where ``n_j < 0``), and the margin
    (see :class:`TensionSegment`) is the exact 1-D max-min of the clearances. Everything is
    computed in numpy over all poses at once (a batched complete QR of ``W_F^T`` gives both
    ``t_p`` and ``n``), in chunks of ``chunk`` poses to bound the memory.

    Parameters
    ----------
    W
        Wrench matrices, N x 6 x m, or one 6 x m.
    w
        External wrenches, N x 6 (or 6,) [N, N m] about O'.
    tmin, tmax
        Tension bounds, (m,) or (N, m) [N].
    fixed
        ``(indices, values)`` with values (k,) or (N, k) [N], or ``{index: tension}``.
    tol
        Feasibility tolerance on the margin [N].
    rtol
        Relative threshold on the diagonal of R below which a pose is singular.
    chunk
        Poses per chunk.

    Returns
    -------
    TensionSegment

    Raises
    ------
    InvalidInputError
        Wrong shapes, NaN / inf, ``tmin > tmax``, fixed index out of range, or
        ``m - 6 - k != 1``.

    """
    W = _wrench_matrix(W, batch=True)
    single = W.ndim == 2
    Wb = W[None] if single else W
    n_pose, _, m = Wb.shape
    w = _array("w", w, None, "finite external wrenches [N, N m]")
    if w.shape not in ((6,), (n_pose, 6)) or (single and w.shape != (6,)):
        raise InvalidInputError("w", w, f"wrenches of shape (6,) or ({n_pose}, 6) [N, N m]"
                                f" (got {w.shape})")
    wb = np.broadcast_to(w, (n_pose, 6))
    lead = () if single else (n_pose,)
    lo, hi = _bounds(tmin, tmax, m, lead)
    idx, vals = _fixed(fixed, m, lead)
    if m - 6 - idx.size != 1:
        raise InvalidInputError(
            "fixed", idx.tolist(), f"m - 6 - k == 1 free redundancy (m = {m}, k = {idx.size});"
            " use closed_form or distribute otherwise"
        )
    if not (isinstance(chunk, int) and chunk > 0):
        raise InvalidInputError("chunk", chunk, "a positive integer number of poses")
    lo2, hi2 = np.broadcast_to(lo, (n_pose, m)), np.broadcast_to(hi, (n_pose, m))
    vals2 = np.broadcast_to(vals, (n_pose, idx.size))
    outs = [np.empty(n_pose), np.empty(n_pose), np.empty(n_pose, bool), np.empty(n_pose),
            np.empty(n_pose), np.empty((n_pose, m)), np.empty((n_pose, m)),
            np.empty(n_pose, np.int8), np.empty(n_pose, np.intp), np.empty(n_pose, np.intp)]
    for s in range(0, n_pose, chunk):
        sl = slice(s, min(s + chunk, n_pose))
        part = _segment_chunk(Wb[sl], wb[sl], lo2[sl], hi2[sl], idx, vals2[sl], tol, rtol)
        for o, p in zip(outs, part, strict=True):
            o[sl] = p
    if single:
        outs = [o[0] for o in outs]
    return TensionSegment(*outs, tmin=lo, tmax=hi)


def _segment_single(lo, hi, idx, vals, cf, tol, nm):
    """Margin [N] and reason text for one pose with r_free <= 1 (used by :func:`distribute`)."""
    t = cf.particular
    fdist = np.minimum(vals - lo[idx], hi[idx] - vals)
    fmin = float(np.min(fdist, initial=np.inf))
    if cf.null_space.shape[1] == 0:  # unique solution: check it
        dist = np.minimum(t - lo, hi - t)
        j = int(np.argmin(dist))
        side = "lower" if t[j] - lo[j] <= hi[j] - t[j] else "upper"
        return float(dist[j]), (
            _bound_text(j, "unique", float(t[j]), nm)
            + f" violates its {side} bound {lo[j] if side == 'lower' else hi[j]:g} N"
        )
    free = cf.free
    n = cf.null_space[:, 0]
    n = -n if n.sum() < 0 else n
    lam_min, lam_max, j_lo, j_hi, margin, lam_margin = _line_interval(
        t[None, free], n[None, free], lo[None, free], hi[None, free]
    )
    margin = min(float(margin[0]), fmin)
    code = 0 if margin >= -tol else (2 if fmin < -tol else 1)
    segment = TensionSegment(
        lam_min[0], lam_max[0], np.bool_(code == 0), np.float64(margin), lam_margin[0], t, n,
        np.int8(code), free[j_lo[0]], free[j_hi[0]], lo, hi,
    )
    return margin, segment.reason_text(names=nm)
