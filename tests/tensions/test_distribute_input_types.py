"""distribute answers the same whatever the input's type (float64 arrays or nested lists).

One path serves every input type (issue 21 item 1): the same problem given as float64 arrays
and as lists gets the same tensions, verdict, reason, margin, residual and violation, on random
feasible and infeasible problems (one free redundancy, exact path and the QP path of every
installed backend; two free redundancies), and the same verdict and margin as the exact segment
(:func:`feasible_segment`); bad input raises the same typed errors; two threads calling
distribute concurrently on different problems get their own answers.
"""

from __future__ import annotations

import threading

import numpy as np
import pytest
import qpsolvers
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cdpr.errors import InvalidInputError, UnknownMethodError
from cdpr.tensions import distribute, feasible_segment

SOLVERS = list(qpsolvers.available_solvers)
SAME = 1e-9  # [N] two paths through the same formulas


@st.composite
def problems(draw, m=8, k=1):
    """A random 6 x m wrench matrix, a wrench, bounds and k fixed tensions (often infeasible)."""
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    W = rng.normal(size=(6, m))
    W[3:] *= draw(st.floats(0.05, 1.0))
    t_in = rng.uniform(2.0, 40.0, m)
    w = -W @ t_in + rng.normal(scale=draw(st.sampled_from([0.0, 0.5, 5.0, 40.0])), size=6)
    lo = rng.uniform(0.5, 1.5, m)
    hi = rng.uniform(45.0, 60.0, m)
    fixed = {m - 1 - j: float(t_in[m - 1 - j]) for j in range(k)}
    return W, w, lo, hi, fixed


def general(W, w, lo, hi, fixed, **kw):
    """The general numpy path: the same problem given as lists."""
    return distribute(W.tolist(), w.tolist(), lo.tolist(), hi.tolist(), fixed, **kw)


def assert_same(a, b):
    assert a.feasible == b.feasible
    assert a.reason == b.reason
    assert a.solver == b.solver and a.objective == b.objective
    np.testing.assert_allclose(a.tensions, b.tensions, rtol=0, atol=SAME)
    np.testing.assert_allclose(a.margin, b.margin, rtol=1e-9, atol=SAME)
    np.testing.assert_allclose([a.residual, a.violation], [b.residual, b.violation],
                               rtol=1e-9, atol=SAME)
    assert not a.tensions.flags.writeable


def objective_kw(objective):
    if objective == "weighted":
        return {"objective": "weighted", "weights": np.linspace(1.0, 4.0, 8),
                "reference": np.full(8, 10.0)}
    return {"objective": objective}


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(problem=problems(), objective=st.sampled_from(["min-norm", "reference", "weighted"]))
def test_exact_fast_path_equals_the_general_path_and_the_segment(problem, objective):
    W, w, lo, hi, fixed = problem
    kw = objective_kw(objective)
    fast = distribute(W, w, lo, hi, fixed, **kw)
    assert_same(fast, general(W, w, lo, hi, fixed, **kw))
    seg = feasible_segment(W, w, lo, hi, fixed)
    assert fast.feasible == bool(seg.feasible)
    np.testing.assert_allclose(fast.margin, seg.margin, rtol=0, atol=1e-8)
    if not fast.feasible:  # the limiting cables named as the segment names them
        assert fast.reason == seg.reason_text()


@pytest.mark.parametrize("solver", SOLVERS)
@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(problem=problems(), objective=st.sampled_from(["min-norm", "reference", "weighted"]))
def test_qp_fast_path_equals_the_general_path(solver, problem, objective):
    W, w, lo, hi, fixed = problem
    kw = {**objective_kw(objective), "solver": solver, "exact": False}
    fast = distribute(W, w, lo, hi, fixed, **kw)
    slow = general(W, w, lo, hi, fixed, **kw)
    if fast.feasible and slow.feasible:
        assert_same(fast, slow)
    elif not fast.reason.startswith("solver failed") and not slow.reason.startswith("solver"):
        assert fast.feasible == slow.feasible
        assert fast.reason == slow.reason
        np.testing.assert_allclose(fast.margin, slow.margin, rtol=1e-9, atol=SAME)


@pytest.mark.parametrize("solver", SOLVERS)
@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(problem=problems(m=8, k=0))
def test_two_free_redundancies_fast_qp_equals_the_general_path(solver, problem):
    W, w, lo, hi, _ = problem
    fast = distribute(W, w, lo, hi, solver=solver)
    slow = general(W, w, lo, hi, None, solver=solver)
    assert fast.feasible == slow.feasible
    if fast.feasible:
        assert_same(fast, slow)


def test_fixed_tension_outside_its_bounds_is_answered_alike():
    W, w, lo, hi = _problem()
    fixed = {7: 80.0}
    fast = distribute(W, w, lo, hi, fixed)
    assert_same(fast, general(W, w, lo, hi, fixed))
    assert not fast.feasible and fast.reason.startswith("bound 7")


def _problem(seed=3):
    rng = np.random.default_rng(seed)
    W = rng.normal(size=(6, 8))
    return W, -W @ rng.uniform(5, 30, 8), np.ones(8), np.full(8, 50.0)


@pytest.mark.parametrize("exact", [True, False])
@pytest.mark.parametrize("where, value", [("W", np.nan), ("W", np.inf), ("w", np.nan),
                                          ("tmin", np.nan), ("tmax", -np.inf)])
def test_non_finite_input_raises_through_the_fast_path(exact, where, value):
    W, w, lo, hi = _problem()
    args = {"W": W, "w": w, "tmin": lo, "tmax": hi}
    args[where] = args[where].copy()
    args[where].flat[2] = value
    with pytest.raises(InvalidInputError, match=where):
        distribute(args["W"], args["w"], args["tmin"], args["tmax"], {7: 5.0}, exact=exact,
                   solver="daqp" if "daqp" in SOLVERS else SOLVERS[0])


@pytest.mark.parametrize("exact", [True, False])
def test_bad_bounds_fixed_and_shapes_raise_through_the_fast_path(exact):
    W, w, lo, hi = _problem()
    bad_hi = hi.copy()
    bad_hi[4] = 0.5
    with pytest.raises(InvalidInputError, match="tmin <= tmax"):
        distribute(W, w, lo, bad_hi, {7: 5.0}, exact=exact)
    with pytest.raises(InvalidInputError, match="fixed"):
        distribute(W, w, lo, hi, {8: 5.0}, exact=exact)
    with pytest.raises(InvalidInputError, match="fixed"):
        distribute(W, w, lo, hi, {7: float("nan")}, exact=exact)
    with pytest.raises(InvalidInputError, match="w"):
        distribute(W, w[:5], lo, hi, {7: 5.0}, exact=exact)
    with pytest.raises(InvalidInputError, match="tmin"):
        distribute(W, w, lo[:7], hi, {7: 5.0}, exact=exact)
    with pytest.raises(InvalidInputError, match="tol"):
        distribute(W, w, lo, hi, {7: 5.0}, exact=exact, tol=float("nan"))


def test_two_threads_get_their_own_answers():
    """Different structures and the same structure with other data, concurrently."""
    cases = []
    for seed in range(6):
        W, w, lo, hi = _problem(seed)
        cases.append((W, w, lo, hi, {7: 5.0 + seed}, {}))
        cases.append((W, w, lo, hi, None, {"solver": SOLVERS[0]}))
        cases.append((W, w, lo, hi, {6: 4.0, 7: 5.0}, {"exact": False}))
    expected = [general(W, w, lo, hi, fx, **kw) for W, w, lo, hi, fx, kw in cases]
    errors = []

    def work(order):
        try:
            for _ in range(20):
                for i in order:
                    W, w, lo, hi, fx, kw = cases[i]
                    got = distribute(W, w, lo, hi, fx, **kw)
                    if got.feasible != expected[i].feasible or not np.allclose(
                            got.tensions, expected[i].tensions, rtol=0, atol=1e-6,
                            equal_nan=True):
                        errors.append((i, got, expected[i]))
        except Exception as err:  # reported below
            errors.append(err)

    threads = [threading.Thread(target=work, args=(list(range(len(cases))),)),
               threading.Thread(target=work, args=(list(reversed(range(len(cases)))),))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors[:3]


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), dof=st.sampled_from([2, 3, 6]), k=st.integers(0, 2),
       noise=st.sampled_from([0.0, 5.0, 40.0]), data=st.data())
def test_one_pose_call_equals_the_batch_of_one_for_any_fixed_cables(seed, dof, k, noise, data):
    """The per-pose buffered call and the batch of one: any fixed cables, d rows, no fixed."""
    rng = np.random.default_rng(seed)
    m = dof + 1 + k
    idx = sorted(data.draw(st.lists(st.integers(0, m - 1), min_size=k, max_size=k, unique=True)))
    W = rng.normal(size=(dof, m))
    t_in = rng.uniform(2.0, 40.0, m)
    w = -W @ t_in + rng.normal(scale=noise, size=dof)
    lo, hi = rng.uniform(0.5, 1.5, m), rng.uniform(45.0, 60.0, m)
    fixed = {j: float(t_in[j]) for j in idx} if k or data.draw(st.booleans()) else None
    fast = distribute(W, w, lo, hi, fixed, dof=dof)
    slow = general(W, w, lo, hi, fixed, dof=dof)
    assert fast.solver == "exact"
    assert_same(fast, slow)
    np.testing.assert_array_equal(fast.tensions, slow.tensions)  # the same Function
    assert fast.margin == slow.margin
    named = distribute(W, w, lo, hi, fixed, dof=dof, names=[f"cable {i}" for i in range(m)])
    assert named.reason == fast.reason


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), k=st.integers(2, 3), noise=st.sampled_from([0.0, 40.0]),
       data=st.data())
def test_fixed_cables_in_any_order_get_their_own_tensions(seed, k, noise, data):
    """``fixed`` given in any key order: each fixed cable at its own value, as the general path.

    The fast path writes the values in the caller's order into the sorted slots; a mix-up
    would put a tension on the wrong cable (caught by ``t_j == tau_j`` and ``W t + w = 0``).
    """
    rng = np.random.default_rng(seed)
    m = 7 + k
    idx = data.draw(st.permutations(data.draw(
        st.lists(st.integers(0, m - 1), min_size=k, max_size=k, unique=True))))
    W = rng.normal(size=(6, m))
    t_in = rng.uniform(2.0, 40.0, m)
    w = -W @ t_in + rng.normal(scale=noise, size=6)
    lo, hi = rng.uniform(0.5, 1.5, m), rng.uniform(45.0, 60.0, m)
    fixed = {j: float(t_in[j]) for j in idx}  # insertion order: the drawn permutation
    fast = distribute(W, w, lo, hi, fixed)
    slow = distribute(W, w, lo, hi, (np.array(idx), t_in[idx]))  # the checked general path
    assert fast.solver == "exact"
    assert_same(fast, slow)
    np.testing.assert_array_equal(fast.tensions, slow.tensions)
    np.testing.assert_array_equal(fast.tensions[idx], t_in[idx])
    if fast.feasible:
        assert np.abs(W @ fast.tensions + w).max() <= 1e-6 * np.abs(W).max() * 60.0


def test_keys_and_values_equal_to_ints_take_the_general_path():
    """``{7.0: x}`` and ``{True: x}`` are refused as the general path refuses them (the fast
    path's cache keys would otherwise match ``{7: x}`` and ``{1: x}``); an int value is read."""
    W, w, lo, hi = _problem()
    for bad in ({7.0: 5.0}, {True: 5.0}):
        with pytest.raises(InvalidInputError, match="fixed"):
            distribute(W, w, lo, hi, bad)
        with pytest.raises(InvalidInputError, match="fixed"):
            general(W, w, lo, hi, bad)
    distribute(W, w, lo, hi, {7: 5.0})  # the int key's entry exists: still refused after it
    with pytest.raises(InvalidInputError, match="fixed"):
        distribute(W, w, lo, hi, {7.0: 5.0})
    assert_same(distribute(W, w, lo, hi, {7: 5}), general(W, w, lo, hi, {7: 5.0}))


def test_a_non_string_solver_is_a_typed_error():
    """A list as ``solver`` got a bare TypeError (unhashable) on the exact path's test."""
    W, w, lo, hi = _problem()
    with pytest.raises(UnknownMethodError, match="solver"):
        distribute(W, w, lo, hi, {7: 5.0}, solver=["osqp"])


def test_the_answer_does_not_alias_the_callers_arrays():
    """The caller may overwrite its arrays after the call: the answer (and its reason) stay."""
    W, w, lo, hi = _problem()
    hi = hi.copy()
    hi[2] = 2.0  # infeasible: a reason written when first read, from the bounds of the call
    got = distribute(W.copy(), w.copy(), lo.copy(), hi.copy(), {7: 5.0})
    args = [W.copy(), w.copy(), lo.copy(), hi.copy()]
    r = distribute(*args, {7: 5.0})
    t = r.tensions.copy()
    for a in args:
        a[...] = np.nan
    distribute(W, w, lo, np.full(8, 50.0), {7: 5.0})  # the thread's buffers reused
    np.testing.assert_array_equal(r.tensions, t)
    assert not r.feasible and r.reason == got.reason and r.reason.startswith("bound")


def test_the_threads_index_owns_no_buffers():
    """The one-pose path's per-thread index holds weak references only: cdpr.cache owns them.

    Cleared from the cache, the thread's buffers are gone (not kept alive by the index) and
    the next call builds new ones with the same answer.
    """
    import gc

    from cdpr import cache
    from cdpr.tensions import evaluation

    W, w, lo, hi = _problem()
    first = distribute(W, w, lo, hi, {7: 5.0})
    ref = evaluation._INDEX.refs[("tensions.pose_call", 6, 8, (7,))]
    assert ref() is not None
    cache.clear("tensions.pose_call")
    gc.collect()
    assert ref() is None
    again = distribute(W, w, lo, hi, {7: 5.0})
    assert evaluation._INDEX.refs[("tensions.pose_call", 6, 8, (7,))]() is not None
    np.testing.assert_array_equal(again.tensions, first.tensions)
    assert again.margin == first.margin and again.feasible == first.feasible
