"""The QP of one pose (:mod:`cdpr.tensions.qpone`), one free redundancy (``exact=False``) or more.

- Every installed backend's answer equals the optimum found by enumerating active sets in
  numpy (written here from the QP: each set of at most ``r`` cables held at a bound, the others
  the minimum norm on the equalities; the least objective among the admissible ones), on
  random problems with r = 1, 2 and 3 free redundancies and fixed tensions.
- One path whatever the input's type: lists give the float arrays' answer bit for bit.
- The thread's buffers keep no state between calls: another objective in between, a backend
  that fails, or a second thread leave the next answer unchanged; the shared objective matrix
  ``P`` is never written by a backend.
"""

from __future__ import annotations

import functools
import itertools

import numpy as np
import pytest
import qpsolvers
from races import race

from cdpr.tensions import DEFAULT_TOL, capacity_margin, distribute
from cdpr.tensions.qpone import qp_buffers

SOLVERS = list(qpsolvers.available_solvers)
AGREE = 1e-7  # [N] a backend's checked answer vs the enumerated optimum (tensions up to 60 N)


def _problem(seed: int, m: int = 8, k: int = 0):
    rng = np.random.default_rng(seed)
    W = rng.normal(size=(6, m))
    W[3:] *= rng.uniform(0.05, 1.0)
    t_in = rng.uniform(2.0, 40.0, m)
    w = -W @ t_in + rng.normal(scale=rng.choice([0.0, 5.0, 20.0]), size=6)
    lo, hi = np.full(m, 1.0), np.full(m, 45.0)
    fixed = {int(j): float(t_in[j]) for j in range(m - k, m)}
    return W, w, lo, hi, fixed


@functools.cache
def _optimum_of(seed: int, m: int, k: int):
    """:func:`_enumerated_optimum` of :func:`_problem` (computed once for every backend)."""
    return _enumerated_optimum(*_problem(seed, m, k))


def _enumerated_optimum(W, w, lo, hi, fixed, D=None, ref=None):
    """min (t - ref)^T diag(D) (t - ref) s.t. W t + w = 0, lo <= t <= hi, t_K fixed.

    By active-set enumeration (D = 1, ref = 0: the minimum norm).
    """
    m = W.shape[1]
    D = np.ones(m) if D is None else D
    ref = np.zeros(m) if ref is None else ref
    idx = sorted(fixed)
    free = [j for j in range(m) if j not in idx]
    b = -(w + W[:, idx] @ np.array([fixed[j] for j in idx]))
    WF = W[:, free]
    r = len(free) - W.shape[0]
    best, best_obj = None, np.inf
    for n_act in range(r + 1):
        for held in itertools.combinations(range(len(free)), n_act):
            for sides in itertools.product((0, 1), repeat=n_act):
                x = np.zeros(len(free))
                for q, s in zip(held, sides, strict=True):
                    x[q] = (lo if s == 0 else hi)[free[q]]
                mv = [q for q in range(len(free)) if q not in held]
                c = ref[free][mv]
                x[mv] = c
                s = 1.0 / np.sqrt(D[free][mv])  # u = (x - c) / s: the rest's min norm in u
                A = WF[:, mv] * s
                x[mv] = c + s * np.linalg.lstsq(A, b - WF @ x, rcond=None)[0]
                if np.abs(WF @ x - b).max() > 1e-9 * max(1.0, np.abs(b).max()):
                    continue
                if (x < lo[free] - 1e-12).any() or (x > hi[free] + 1e-12).any():
                    continue
                obj = (x - ref[free]) @ (D[free] * (x - ref[free]))
                if obj < best_obj:
                    best, best_obj = x, obj
    if best is None:
        return None
    t = np.empty(m)
    t[free] = best
    for j in idx:
        t[j] = fixed[j]
    return t


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize(("m", "k"), [(8, 1), (8, 0), (9, 1), (9, 0)])
def test_every_backend_equals_the_enumerated_optimum(solver, m, k):
    found = 0
    for seed in range(40):
        W, w, lo, hi, fixed = _problem(seed, m, k)
        ref = _optimum_of(seed, m, k)
        r = distribute(W, w, lo, hi, fixed or None, solver=solver, exact=False)
        if ref is None:  # no distribution: the exact margin says so, no QP is sent
            assert not r.feasible and r.margin < -DEFAULT_TOL * 45.0 and r.solver == solver
            continue
        found += 1
        assert r.feasible and r.solver == solver, r.reason
        np.testing.assert_allclose(r.tensions, ref, rtol=0, atol=AGREE)
        assert r.tensions.flags.writeable is False
        cap = capacity_margin(W[None], w[None], lo[None], hi[None], sorted(fixed),
                              np.array([[fixed[j] for j in sorted(fixed)]]))
        assert r.margin == cap["margin"][0]  # computed when read: the capacity margin
    assert found >= 10  # the draw is not all infeasible


@pytest.mark.parametrize("solver", SOLVERS)
def test_lists_and_arrays_take_one_path(solver):
    for seed in range(10):
        W, w, lo, hi, fixed = _problem(seed, 9, 1)
        a = distribute(W, w, lo, hi, fixed, solver=solver)
        b = distribute(W.tolist(), w.tolist(), lo.tolist(), hi.tolist(),
                       (list(fixed), list(fixed.values())), solver=solver)
        np.testing.assert_array_equal(a.tensions, b.tensions)
        assert (a.feasible, a.reason, a.residual, a.violation) == (b.feasible, b.reason,
                                                                 b.residual, b.violation)


@pytest.mark.parametrize("solver", SOLVERS)
def test_another_objective_or_a_failure_in_between_leaves_no_trace(solver):
    W, w, lo, hi, fixed = _problem(3, 9, 1)
    lo, hi = np.full(9, -1e3), np.full(9, 1e3)  # no bound active: the objective sets the answer
    first = distribute(W, w, lo, hi, fixed, solver=solver)
    distribute(W, w, lo, hi, fixed, solver=solver, objective="reference")
    distribute(W, w, lo, hi, fixed, solver=solver, objective="weighted",
               weights=np.linspace(1.0, 3.0, 9), reference=np.full(9, 20.0))
    if solver == "osqp":  # a budget too small to converge: a failure on the same buffers
        distribute(W, w, lo, hi, fixed, solver=solver, solver_options={"max_iter": 1})
    again = distribute(W, w, lo, hi, fixed, solver=solver)
    np.testing.assert_array_equal(again.tensions, first.tensions)
    b = qp_buffers(6, 9, tuple(fixed))
    np.testing.assert_array_equal(b.P, np.eye(8))  # never written by a backend
    np.testing.assert_array_equal(b.q, np.zeros(8))


@pytest.mark.parametrize("solver", SOLVERS)
def test_the_weighted_objective_equals_its_enumerated_optimum(solver):
    D, ref = np.linspace(1.0, 4.0, 9), np.linspace(30.0, 5.0, 9)
    found = 0
    for seed in range(15):
        W, w, lo, hi, fixed = _problem(seed, 9, 1)
        want = _enumerated_optimum(W, w, lo, hi, fixed, D, ref)
        r = distribute(W, w, lo, hi, fixed, objective="weighted", weights=D, reference=ref,
                       solver=solver)
        assert r.feasible == (want is not None)
        if want is not None:
            found += 1
            np.testing.assert_allclose(r.tensions, want, rtol=0, atol=AGREE)
    assert found >= 5


def test_two_threads_get_the_sequential_answers():
    probs = [_problem(s, 9, 1) for s in range(30)]
    want = [distribute(*p[:4], p[4], solver="daqp").tensions for p in probs]

    def work(_: int) -> list:
        return [[distribute(*p[:4], p[4], solver="daqp").tensions for p in probs]
                for _ in range(20)]

    got = race(work, 2, lambda: None, 1.0)  # no attacker: the two threads against each other
    for q in range(2):
        for answers in got[q]:
            for a, b in zip(answers, want, strict=True):
                np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize(("solver", "options"), [("daqp", {"iter_limit": 1}),
                                                 ("osqp", {"max_iter": 1}),
                                                 ("quadprog", {"no_such_option": 1})])
def test_a_backend_that_fails_on_a_feasible_pose_says_so(solver, options):
    """No answer, or a backend's exception, on a feasible pose: never "feasible", the reason
    names the backend and the (exact, non-negative) margin."""
    W, w, lo, hi, fixed = _problem(2, 9, 1)
    assert distribute(W, w, lo, hi, fixed).feasible
    r = distribute(W, w, lo, hi, fixed, solver=solver, solver_options=options)
    assert not r.feasible
    assert r.reason.startswith(f"solver failed: {solver}") and "the problem is feasible" in r.reason
    assert r.margin > 0.0
    again = distribute(W, w, lo, hi, fixed, solver=solver)  # the buffers unharmed
    assert again.feasible


@pytest.mark.parametrize("solver", SOLVERS)
def test_one_free_redundancy_without_the_exact_path_agrees_with_it(solver):
    """exact=False, one free redundancy: a feasible pose is the QP's (the exact answer to the
    backends' tolerance), an infeasible one is never sent to the backend and is the exact
    segment's answer itself (verdict, reason, tensions, margin), for arrays and lists alike."""
    kinds = set()
    for seed in range(30):
        W, w, lo, hi, fixed = _problem(seed, 8, 1)
        ex = distribute(W, w, lo, hi, fixed)
        for args in ((W, w, lo, hi, fixed),
                     (W.tolist(), w.tolist(), lo.tolist(), hi.tolist(), fixed)):
            r = distribute(*args, solver=solver, exact=False)
            assert r.solver == solver and r.feasible == ex.feasible
            if ex.feasible:
                np.testing.assert_allclose(r.tensions, ex.tensions, rtol=0, atol=AGREE)
            else:
                assert (r.reason, r.margin) == (ex.reason, ex.margin)
                np.testing.assert_array_equal(r.tensions, ex.tensions)
        kinds.add(ex.feasible)
    assert kinds == {True, False}
