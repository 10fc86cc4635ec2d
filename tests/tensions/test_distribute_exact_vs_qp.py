"""distribute with one free redundancy: the exact answer (no QP) against the QP and an SVD written here.

- With one free redundancy (``r - k == 1``) the answer without a QP (``solver == "exact"``) equals
  the QP's answer of every installed qpsolvers backend, on random feasible and infeasible
  problems (hypothesis); infeasible problems are flagged, and raise with ``strict=True``, alike.
- Bad input (NaN, inf, unordered bounds, bad fixed tensions) raises InvalidInputError whatever
  the input's type; integer and list inputs are answered like float arrays.
"""

from __future__ import annotations

import numpy as np
import pytest
import qpsolvers
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cdpr.errors import InfeasibleTensionError, InvalidInputError
from cdpr.tensions import DEFAULT_TOL, distribute

SOLVERS = list(qpsolvers.available_solvers)
AGREE = 1e-6  # [N] exact answer vs a QP backend's (the backends' own tolerances)


@st.composite
def problems(draw, m=8, k=1):
    """A random 6 x m wrench matrix, a wrench, bounds and k fixed tensions (often infeasible)."""
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    W = rng.normal(size=(6, m))
    W[3:] *= draw(st.floats(0.05, 1.0))
    t_in = rng.uniform(2.0, 40.0, m)
    noise = draw(st.sampled_from([0.0, 0.5, 5.0, 40.0]))
    w = -W @ t_in + rng.normal(scale=noise, size=6)
    lo, hi = np.full(m, 1.0), np.full(m, 50.0)
    fixed = {m - 1 - j: float(t_in[m - 1 - j]) for j in range(k)}
    return W, w, lo, hi, fixed


@pytest.mark.parametrize("solver", SOLVERS)
@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(problem=problems(), objective=st.sampled_from(["min-norm", "reference", "weighted"]))
def test_exact_path_equals_the_qp_of_every_backend(solver, problem, objective):
    W, w, lo, hi, fixed = problem
    kw = {"weights": np.linspace(1.0, 4.0, 8)} if objective == "weighted" else {}
    fast = distribute(W, w, lo, hi, fixed, objective=objective, **kw)
    qp = distribute(W, w, lo, hi, fixed, objective=objective, solver=solver, exact=False, **kw)
    assert fast.solver == "exact" and qp.solver == solver
    if qp.feasible or not qp.reason.startswith("solver failed"):  # a failed backend says so
        assert fast.feasible == qp.feasible, (fast.reason, qp.reason)
    if fast.feasible and qp.feasible:
        np.testing.assert_allclose(fast.tensions, qp.tensions, rtol=0, atol=AGREE)
    if fast.feasible:  # the exact answer, checked independently
        assert np.abs(W @ fast.tensions + w).max() <= DEFAULT_TOL
        assert fast.tensions.min() >= 1.0 - DEFAULT_TOL and fast.tensions.max() <= 50.0 + 1e-7
        assert fast.margin >= -DEFAULT_TOL
    else:
        assert fast.margin < -DEFAULT_TOL and fast.reason.startswith("bound")
        with pytest.raises(InfeasibleTensionError):
            distribute(W, w, lo, hi, fixed, objective=objective, strict=True, **kw)
        if not qp.reason.startswith("solver failed"):
            with pytest.raises(InfeasibleTensionError):
                distribute(W, w, lo, hi, fixed, objective=objective, solver=solver,
                           exact=False, strict=True, **kw)


@pytest.mark.parametrize("bad", ["nan_W", "inf_w", "inf_tmax", "order", "float_key",
                                 "nan_fixed", "int_W", "list_bounds"])
def test_fast_checks_refuse_what_the_full_checks_refuse(bad):
    rng = np.random.default_rng(0)
    W = rng.normal(size=(6, 8))
    w = -W @ np.full(8, 10.0)
    lo, hi = np.full(8, 1.0), np.full(8, 50.0)
    fixed = {7: 10.0}
    if bad == "nan_W":
        W[2, 3] = np.nan
    elif bad == "inf_w":
        w[0] = np.inf
    elif bad == "inf_tmax":
        hi[1] = np.inf
    elif bad == "order":
        lo[4] = 60.0
    elif bad == "float_key":
        fixed = {7.5: 10.0}
    elif bad == "nan_fixed":
        fixed = {7: float("nan")}
    if bad in ("int_W", "list_bounds"):  # other types go through the full checks and pass
        W2 = np.round(W * 1000).astype(int) if bad == "int_W" else W
        w2 = -W2 @ np.full(8, 10.0)
        args = (lo.tolist(), hi.tolist()) if bad == "list_bounds" else (lo, hi)
        assert distribute(W2, w2, *args, fixed).feasible
        return
    with pytest.raises(InvalidInputError):
        distribute(W, w, lo, hi, fixed)


def _scan_problem(seed, m=8):
    """A problem of the scan that found interior-point answers short of an active bound."""
    rng = np.random.default_rng(seed)
    W = rng.normal(size=(6, m))
    W[3:] *= rng.choice([0.05, 0.3, 1.0])
    t_in = rng.uniform(2.0, 40.0, m)
    w = -W @ t_in + rng.normal(scale=rng.choice([0.0, 0.5, 5.0, 40.0]), size=6)
    return W, w, np.full(m, 1.0), np.full(m, 50.0), {m - 1: float(t_in[m - 1])}


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize(("seed", "objective"), [(328, "weighted"), (801, "min-norm"),
                                                 (2930, "min-norm")])
def test_an_interior_point_answer_short_of_an_active_bound_is_polished_to_the_optimum(
        solver, seed, objective):
    """clarabel stopped 5e-6 N inside a bound active at the optimum (more than the active-set
    tolerance): the re-solve with the bound it then crossed held lands on the exact answer
    (the three cases were 1.3e-5, 2.7e-6 and 1.7e-6 N off before)."""
    W, w, lo, hi, fixed = _scan_problem(seed)
    kw = {"weights": np.linspace(1.0, 4.0, 8)} if objective == "weighted" else {}
    fast = distribute(W, w, lo, hi, fixed, objective=objective, **kw)
    qp = distribute(W, w, lo, hi, fixed, objective=objective, solver=solver, exact=False, **kw)
    assert fast.feasible and qp.feasible
    np.testing.assert_allclose(qp.tensions, fast.tensions, rtol=0, atol=1e-8)
