"""The QP of :func:`cdpr.tensions.qp.distribute`: built (:func:`build_qp`), solved (:func:`solve_qp`).

The build/solve split of pink's ``build_ik``: :func:`build_qp` turns one eliminated pose
(:func:`cdpr.tensions.problem.eliminate`) into a :class:`qpsolvers.Problem`, :func:`solve_qp`
sends it to a backend with the budgets of :data:`SOLVER_OPTIONS`.
"""

from __future__ import annotations

import threading
import warnings
from collections.abc import Mapping
from importlib.metadata import PackageNotFoundError, version
from typing import Any

import numpy as np
import qpsolvers

from cdpr.tensions.evaluation import evaluate_one
from cdpr.tensions.problem import svd_solutions
from cdpr.tensions.qpcheck import rows_function

__all__ = ["SOLVER_OPTIONS", "build_qp", "qp_problem", "solve_qp"]

def _osqp_polish_key() -> str:
    """OSQP's name of its polishing setting.

    ``polishing`` from OSQP 1.0; ``polish`` before (1.x still takes it, with a DeprecationWarning).
    """
    try:
        major = int(version("osqp").split(".")[0])
    except (PackageNotFoundError, ValueError):
        return "polish"
    return "polishing" if major >= 1 else "polish"


_OSQP_POLISH = _osqp_polish_key()

SOLVER_OPTIONS: dict[str, dict[str, Any]] = {
    "osqp": {
        "eps_abs": 1e-10, "eps_rel": 1e-10, "eps_prim_inf": 1e-10, "eps_dual_inf": 1e-10,
        _OSQP_POLISH: True, "polish_refine_iter": 10, "max_iter": 200_000, "time_limit": 2.0,
        # with OSQP's default rho = 0.1 (adaptive), ADMM stalled at "maximum iterations" on
        # about 1 in 400 feasible eight_cable poses; rho = 1 solves them in a few hundred
        "rho": 1.0,
    },
    "clarabel": {
        "tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10,
        "tol_infeas_abs": 1e-10, "tol_infeas_rel": 1e-10, "max_iter": 500, "time_limit": 2.0,
    },
    # proxqp has no time limit: its budget is its outer iterations (10,000 of them
    # ran for minutes on an infeasible CoGiRo pose, 1,000 take 0.2 s); distribute never sends it
    # an infeasible QP (the exact margin decides infeasibility first)
    "proxqp": {"eps_abs": 1e-10, "eps_rel": 0.0, "max_iter": 1_000},
    "daqp": {"primal_tol": 1e-10, "dual_tol": 1e-12, "iter_limit": 1_000, "time_limit": 2.0},
    # piqp (no time limit either): interior point, bounded by its iterations
    "piqp": {"eps_abs": 1e-10, "eps_rel": 1e-10, "max_iter": 500},
    "scs": {"eps_abs": 1e-10, "eps_rel": 1e-10, "max_iters": 200_000, "time_limit_secs": 2.0},
    "highs": {"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10,
              "time_limit": 2.0},
    # quadprog: a finite dual active-set method (no option); never sent an infeasible QP
    "quadprog": {},
}
"""Tight default options per qpsolvers backend, each with an iteration and (where the backend has
one) a time budget, so that every call returns (a backend not listed here gets none)."""


#: qpsolvers backends that take dense matrices (no conversion warning to silence per call).
_DENSE = frozenset({"daqp", "quadprog", "proxqp"})

#: Held while a sparse backend runs with the warnings silenced: :class:`warnings.catch_warnings`
#: saves and restores the process's one filter list, so two threads inside it at once would
#: restore each other's "ignore" and leave it for good (every later warning of the process lost).
_WARNINGS_LOCK = threading.Lock()


def build_qp(WF: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray,
             ref: np.ndarray | None, wts: np.ndarray | None, scale: float, regular: bool
             ) -> qpsolvers.Problem:
    r"""The QP of one eliminated pose, as a :class:`qpsolvers.Problem` in ``x = t_F / scale``.

    .. math:: \min_x \tfrac12 x^T D x - (D t_{ref} / s)^T x \quad\text{s.t.}\quad
              A x = b / s, \quad t_{min} / s \le x \le t_{max} / s

    ``WF`` (d, f), ``b`` (d,) [N, N m] and the free cables' bounds (f,) [N] from
    :func:`cdpr.tensions.problem.eliminate`; ``ref``/``wts`` (f,) or None (min-norm,
    ``D = I``); ``scale`` the force scale [N] (the backends' tolerances are absolute: the QP is
    posed at unit scale). The equality rows are scaled to unit norm, or, when ``W_F`` is rank
    deficient (``regular`` False), replaced by an independent set (its left singular vectors).
    """
    f = WF.shape[1]
    if regular:  # rows_function: the rows of W_F scaled to unit norm, at unit scale
        d = WF.shape[0]
        out = evaluate_one(rows_function(d, f), WF, b, lo, hi, np.array([scale])).copy()
        e = d * f
        return qp_problem(out[:e].reshape(d, f), out[e:e + d], out[e + d:e + d + f],
                          out[e + d + f:e + d + 2 * f], ref, wts, scale)
    rows = svd_solutions(WF, b)[3]
    return qp_problem(rows @ WF, rows @ b / scale, lo / scale, hi / scale, ref, wts, scale)


def qp_problem(A: np.ndarray, b: np.ndarray, lb: np.ndarray, ub: np.ndarray,
               ref: np.ndarray | None, wts: np.ndarray | None, scale: float
               ) -> qpsolvers.Problem:
    """The :class:`qpsolvers.Problem` of :func:`build_qp` from its data at unit scale (kept)."""
    f = A.shape[1]
    if wts is None:
        P, q = np.eye(f), np.zeros(f)
    else:
        P, q = np.diag(wts), -wts * ref / scale
    return qpsolvers.Problem(P, q, A=A, b=b, lb=lb, ub=ub)


def solve_qp(problem: qpsolvers.Problem, solver: str, solver_options: Mapping[str, Any] | None
             ) -> tuple[np.ndarray, str]:
    """One qpsolvers call: ``(x, status)``, status ``""`` on success, else what went wrong.

    The options are :data:`SOLVER_OPTIONS` for ``solver`` updated by ``solver_options`` (None
    or a mapping, checked by the caller). A sparse backend's conversion warnings are silenced,
    one thread at a time (:data:`_WARNINGS_LOCK`).
    """
    nf = problem.q.size
    opts = SOLVER_OPTIONS.get(solver, {})
    if solver_options:
        opts = {**opts, **dict(solver_options)}
    try:
        if solver in _DENSE:  # dense backends take the arrays as they are: nothing to silence
            sol = qpsolvers.solve_problem(problem, solver=solver, **opts)
        else:  # sparse backends warn about the conversion of the dense matrices
            with _WARNINGS_LOCK, warnings.catch_warnings():
                warnings.simplefilter("ignore")
                sol = qpsolvers.solve_problem(problem, solver=solver, **opts)
    except Exception as err:  # a backend failure is a result, not a crash
        return np.full(nf, np.nan), f"raised {type(err).__name__}: {err}"
    x = sol.x
    if x is None or np.shape(x) != (nf,):
        return np.full(nf, np.nan), "reported no solution"
    x = np.asarray(x, dtype=float)
    return x, "" if bool(sol.found) else "reported no solution"
