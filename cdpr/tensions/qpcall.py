"""One qpsolvers call of :func:`cdpr.tensions.qp.distribute` and its default solver options."""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from typing import Any

import numpy as np
import qpsolvers

#: qp_call is distribute's own step (like the checks of cdpr.tensions.inputs)
__all__ = ["SOLVER_OPTIONS"]

SOLVER_OPTIONS: dict[str, dict[str, Any]] = {
    "osqp": {
        "eps_abs": 1e-10, "eps_rel": 1e-10, "eps_prim_inf": 1e-10, "eps_dual_inf": 1e-10,
        "polish": True, "polish_refine_iter": 10, "max_iter": 200_000, "time_limit": 2.0,
        # with OSQP's default rho = 0.1 (adaptive), ADMM stalled at "maximum iterations" on
        # about 1 in 400 feasible eight_cable poses; rho = 1 solves them in a few hundred
        "rho": 1.0,
    },
    "clarabel": {
        "tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10,
        "tol_infeas_abs": 1e-10, "tol_infeas_rel": 1e-10, "max_iter": 500, "time_limit": 2.0,
    },
    # proxqp has no time limit; its outer iterations are not bounded in time either (10,000 of
    # them ran for minutes on an infeasible CoGiRo pose, 1,000 take 0.2 s): keep them few
    "proxqp": {"eps_abs": 1e-10, "eps_rel": 0.0, "max_iter": 1_000},
    "daqp": {"primal_tol": 1e-10, "dual_tol": 1e-12, "iter_limit": 1_000, "time_limit": 2.0},
    "piqp": {"eps_abs": 1e-10, "eps_rel": 1e-10, "max_iter": 500},
    "scs": {"eps_abs": 1e-10, "eps_rel": 1e-10, "max_iters": 200_000, "time_limit_secs": 2.0},
    "highs": {"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10,
              "time_limit": 2.0},
    "quadprog": {},
}
"""Tight default options per qpsolvers backend, each with an iteration and (where the backend has
one) a time budget, so that every call returns (a backend not listed here gets none)."""


#: qpsolvers backends that take dense matrices (no conversion warning to silence per call).
_DENSE = frozenset({"daqp", "quadprog", "proxqp"})


def qp_call(P: np.ndarray, q: np.ndarray, A: np.ndarray, b: np.ndarray, lb: np.ndarray,
            ub: np.ndarray, solver: str, solver_options: Mapping[str, Any] | None
            ) -> tuple[np.ndarray, str]:
    """One qpsolvers call: (x, status) with status "" on success, else what went wrong."""
    nf = q.size
    opts = SOLVER_OPTIONS.get(solver, {})
    if solver_options:
        opts = {**opts, **dict(solver_options)}
    problem = qpsolvers.Problem(P, q, A=A, b=b, lb=lb, ub=ub)
    try:
        if solver in _DENSE:  # dense backends take the arrays as they are: nothing to silence
            sol = qpsolvers.solve_problem(problem, solver=solver, **opts)
        else:  # sparse backends warn about the conversion of the dense matrices
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                sol = qpsolvers.solve_problem(problem, solver=solver, **opts)
    except Exception as err:  # a backend failure is a result, not a crash
        return np.full(nf, np.nan), f"raised {type(err).__name__}: {err}"
    x = sol.x
    if x is not None and type(x) is np.ndarray and x.shape == (nf,) and x.dtype == np.float64:
        pass
    elif x is not None and np.shape(x) == (nf,):
        x = np.asarray(x, dtype=float)
    else:
        return np.full(nf, np.nan), "reported no solution"
    return x, "" if bool(sol.found) else "reported no solution"
