"""The answer object of distribute: frozen, light, its derived text written when read, per thread.

- :class:`TensionResult` is frozen (slots, no ``__dict__``), pickles, deep-copies and
  ``dataclasses.replace``-s with its lazy fields resolved to their values;
- an infeasible answer's reason (a :class:`~cdpr.tensions.result.LazyText` on the exact fast
  path) is the text of the general path (the same problem given as lists, which writes it at
  once), and stays so when the caller changes its bound arrays after the call;
- two threads calling the one-pose exact path, or the QP path, on problems of different shapes
  (different compiled Functions and per-thread buffers) get, bit for bit, the answers of one
  thread.
"""

from __future__ import annotations

import copy
import dataclasses
import pickle
import threading

import numpy as np
import pytest
import qpsolvers

from cdpr.tensions import TensionResult, distribute
from cdpr.tensions.result import LazyMargin, LazyText

SOLVERS = sorted(set(qpsolvers.available_solvers) & {"daqp", "quadprog", "osqp", "clarabel"})


def _problem(seed, d, m, k, feasible):
    """A random d x m problem with k fixed tensions; infeasible ones have a narrow band."""
    rng = np.random.default_rng(seed)
    W = rng.normal(size=(d, m))
    t_in = rng.uniform(5.0, 30.0, m)
    w = -W @ t_in
    lo, hi = np.full(m, 1.0), np.full(m, 50.0)
    if not feasible:  # the bounds of the free cables away from t_in: an empty segment
        lo[: m - k] = t_in[: m - k] + rng.uniform(1.0, 3.0, m - k)
        hi[: m - k] = lo[: m - k] + 0.5
    fixed = {m - 1 - j: float(t_in[m - 1 - j]) for j in range(k)}
    return W, w, lo, hi, fixed


def _same(a, b):
    """Bit-identical answers (tensions, verdict, reason, margin, residual, violation)."""
    assert a.feasible == b.feasible and a.reason == b.reason and a.solver == b.solver
    assert np.array_equal(a.tensions, b.tensions, equal_nan=True)
    assert [a.margin, a.residual, a.violation] == [b.margin, b.residual, b.violation]


def _two_threads(one, n, rounds):
    """``one(i)`` for every case, ``rounds`` times, in two threads (opposite orders) at once."""
    errors: list = []

    def work(order):
        try:
            for _ in range(rounds):
                for i in order:
                    one(i)
        except BaseException as err:  # reported in the test's thread
            errors.append(err)

    threads = [threading.Thread(target=work, args=(list(range(n)),)),
               threading.Thread(target=work, args=(list(reversed(range(n))),))]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert not errors, errors[:3]


def test_result_is_frozen_without_a_dict_and_copies_with_its_values():
    r = TensionResult(np.zeros(3), False, LazyText("{} {}".format, "bound", 2), 0.0, 0.0,
                      LazyMargin(lambda: -1.5), "exact", "min-norm", 0.0)
    assert not hasattr(r, "__dict__")
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.feasible = True
    for c in (pickle.loads(pickle.dumps(r)), copy.deepcopy(r)):
        assert type(c.reason_value) is str and c.reason == "bound 2" and c.margin == -1.5
    s = dataclasses.replace(r, feasible=True)
    assert s.feasible and s.reason == "bound 2" and s.margin == -1.5
    assert "reason='bound 2'" in repr(r) and "margin=-1.5" in repr(r)


def test_lazy_text_is_written_once():
    calls = []

    def write(x):
        calls.append(x)
        return f"text {x}"

    t = LazyText(write, 7)
    assert calls == []
    assert t.value() == "text 7" and t.value() == "text 7" and calls == [7]


@pytest.mark.parametrize("seed", range(4))
def test_fast_reason_is_the_general_paths_and_survives_changed_bounds(seed):
    W, w, lo, hi, fixed = _problem(seed, 6, 8, 1, feasible=False)
    fast = distribute(W, w, lo, hi, fixed)
    assert not fast.feasible and fast.solver == "exact"
    assert type(fast.reason_value) is LazyText  # not written yet
    lo[:], hi[:] = -1.0, 1e3  # the caller reuses its arrays before reading the reason
    W2, w2, lo2, hi2, _ = _problem(seed, 6, 8, 1, feasible=False)
    slow = distribute(W2.tolist(), w2.tolist(), lo2.tolist(), hi2.tolist(), fixed)
    assert type(slow.reason_value) is str and slow.reason.startswith("bound ")
    assert fast.reason == slow.reason
    with pytest.raises(Exception, match="no admissible tension distribution"):
        fast.require()


#: (d, m, k): one free redundancy each, three compiled Functions
SHAPES = [(6, 8, 1), (6, 9, 2), (3, 4, 0), (2, 4, 1)]


def test_two_threads_on_different_shapes_get_the_single_thread_answers():
    cases = [_problem(s, d, m, k, feasible=bool(s % 2)) for s in range(6)
             for d, m, k in SHAPES]
    expected = [distribute(W, w, lo, hi, fx, dof=W.shape[0]) for W, w, lo, hi, fx in cases]
    assert {r.solver for r in expected} == {"exact"}
    assert {r.feasible for r in expected} == {True, False}
    expected_text = [r.reason for r in expected]

    def one(i):
        W, w, lo, hi, fx = cases[i]
        got = distribute(W, w, lo, hi, fx, dof=W.shape[0])
        _same(got, expected[i])
        assert got.reason == expected_text[i]

    _two_threads(one, len(cases), 15)


def test_lazy_qp_margin_is_the_problems_after_the_caller_reuses_its_arrays():
    """A feasible QP answer's margin, read after W, w and the bounds were overwritten in place,
    is still the capacity margin of the problem that was solved (scipy HiGHS LP oracle)."""
    from scipy.optimize import linprog

    rng = np.random.default_rng(11)
    W = rng.normal(size=(6, 8))
    t_in = rng.uniform(10.0, 40.0, 8)
    w, lo, hi = -W @ t_in, np.full(8, 1.0), np.full(8, 50.0)
    # the oracle: max s s.t. W t = -w, lo + s <= t <= hi - s (variables t, s)
    c = np.r_[np.zeros(8), -1.0]
    A_ub = np.block([[-np.eye(8), np.ones((8, 1))], [np.eye(8), np.ones((8, 1))]])
    lp = linprog(c, A_ub=A_ub, b_ub=np.r_[-lo, hi], A_eq=np.c_[W, np.zeros(6)], b_eq=-w,
                 bounds=[(None, None)] * 9, method="highs")
    r = distribute(W, w, lo, hi, solver="daqp")
    assert r.feasible and type(r.margin_value) is LazyMargin and not r.margin_value.computed
    W[:], w[:], lo[:], hi[:] = 0.0, 1.0, 5.0, 6.0  # the caller's arrays reused
    assert abs(r.margin - lp.x[-1]) <= 1e-7 * 50.0


def test_two_threads_on_the_qp_path_get_the_single_thread_answers():
    """The QP path's per-shape Functions (preparation, candidates) through per-thread buffers."""
    solver = SOLVERS[0]
    cases = [_problem(s, 6, m, k, feasible=True) for s in range(4) for m, k in ((8, 0), (10, 1))]
    expected = [distribute(W, w, lo, hi, fx, solver=solver, exact=False)
                for W, w, lo, hi, fx in cases]
    assert all(r.solver == solver for r in expected)

    def one(i):
        W, w, lo, hi, fx = cases[i]
        _same(distribute(W, w, lo, hi, fx, solver=solver, exact=False), expected[i])

    _two_threads(one, len(cases), 10)


def test_osqp_gets_the_setting_names_of_the_installed_osqp(monkeypatch):
    """OSQP 1.x renamed ``polish`` to ``polishing`` (the old name is deprecated, and cdpr's QP
    call hides solver warnings): the settings OSQP receives use the installed version's names."""
    from importlib.metadata import version

    osqp = pytest.importorskip("osqp")
    got: list[dict] = []
    original = osqp.OSQP.update_settings

    def spy(self, **settings):
        got.append(settings)
        return original(self, **settings)

    monkeypatch.setattr(osqp.OSQP, "update_settings", spy)
    rng = np.random.default_rng(0)
    W = rng.normal(size=(6, 9))
    w = -W @ np.full(9, 10.0)
    r = distribute(W, w, np.full(9, 1.0), np.full(9, 50.0), solver="osqp", exact=False)
    assert r.feasible and r.solver == "osqp" and got
    new = int(version("osqp").split(".")[0]) >= 1
    assert all(("polishing" if new else "polish") in k for k in got)
    assert not any(("polish" if new else "polishing") in k for k in got)
