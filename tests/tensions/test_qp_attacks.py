"""Attacks on the one-pose QP path of :func:`cdpr.tensions.distribute` (:mod:`cdpr.tensions.qpone`).

- Threads on different poses, objectives and fixed sets while another clears the cache or
  fills it past its bound: every answer equals the single-thread one bit for bit, and the
  process's warnings filters are left as they were.
- The caller's arrays mutated or reused after the call, odd layouts and dtypes, numpy scalars
  in ``fixed``, negative zero, scales 1e-6 N .. 1e7 N; the result read-only, its margin read
  twice, from two threads, pickled and deep-copied.
- A backend that raises, returns None, a wrong shape, NaN / inf or a non-admissible answer;
  bad ``solver_options``: a typed error or an infeasible answer naming the solver, never a
  feasible non-admissible one, and the next call correct.
- Degenerate poses (pinned cables, a fixed tension outside its bounds, rank-deficient W, a
  zero row, every cable pinned, m = d + 1 with ``exact=False``): the float path's verdict,
  reason and margin equal the list path's and :func:`capacity_margin`'s, the verdict one
  scipy HiGHS LP's.
- Results keep no thread buffers alive; a lazy margin is of its own pose.

Oracles: the single-thread answer, numpy's residual and bound violation written from eq. 3,
scipy HiGHS (feasibility LP), :func:`capacity_margin`, scale invariance of the QP.
"""

from __future__ import annotations

import copy
import gc
import itertools
import pickle
import threading
import types
import warnings
import weakref

import numpy as np
import pytest
import qpsolvers
from races import race
from scipy.optimize import linprog

import cdpr.cache
from cdpr.errors import InvalidInputError
from cdpr.tensions import DEFAULT_TOL, capacity_margin, distribute
from cdpr.tensions.evaluation import COMPILE_AFTER
from cdpr.tensions.qpone import qp_buffers

SOLVERS = [s for s in ("osqp", "daqp", "clarabel", "proxqp") if s in qpsolvers.available_solvers]


def _pose(seed: int, m: int = 8, k: int = 0, d: int = 6):
    rng = np.random.default_rng(seed)
    W = rng.normal(size=(d, m))
    t_in = rng.uniform(5.0, 40.0, m)
    w = -W @ t_in + rng.normal(scale=2.0, size=d)
    lo, hi = np.full(m, 1.0), np.full(m, 45.0)
    fixed = {int(j): float(t_in[j]) for j in range(m - k, m)} or None
    return W, w, lo, hi, fixed


def _admissible(W, w, t, lo, hi, fixed, tol=DEFAULT_TOL):
    """eq. 3 and the bounds in numpy, to ``tol`` of the force and wrench scales."""
    vals = [] if not fixed else list(fixed.values())
    fs = max(np.abs(w).max(), np.abs(lo).max(), np.abs(hi).max(), *np.abs(vals), 1e-300)
    ws = max(np.abs(w).max(), np.abs(W).max() * fs)
    res = np.abs(W @ t + w).max()
    viol = max(0.0, (lo - t).max(), (t - hi).max())
    at = all(t[j] == v for j, v in (fixed or {}).items())
    return bool(np.all(np.isfinite(t)) and res <= tol * ws and viol <= tol * fs and at)


def _lp_feasible(W, w, lo, hi, fixed):
    """One scipy HiGHS LP: is there t with W t + w = 0, lo <= t <= hi, t_K = fixed?"""
    lo, hi = lo.astype(float), hi.astype(float)
    bounds = list(zip(lo, hi, strict=True))
    for j, v in (fixed or {}).items():
        if not lo[j] <= v <= hi[j]:  # a fixed tension outside its own bounds (eq. 5)
            return False
        bounds[j] = (v, v)
    r = linprog(np.zeros(W.shape[1]), A_eq=W, b_eq=-w, bounds=bounds, method="highs")
    return r.status == 0


def _same(a, b):
    """Two results equal bit for bit (tensions, verdict, reason, residual, violation, margin)."""
    return (a.tensions.tobytes() == b.tensions.tobytes() and a.feasible == b.feasible
            and a.reason == b.reason and a.solver == b.solver
            and np.array_equal([a.residual, a.violation, a.margin],
                               [b.residual, b.violation, b.margin], equal_nan=True))


# ---------------------------------------------------------------------------------------------
# 1. threads and the cache

_CASES = [
    (0, 8, 0, {}, "osqp"),
    (1, 8, 1, {}, "daqp"),
    (2, 9, 1, {"objective": "reference"}, "osqp"),
    (3, 8, 0, {"objective": "weighted", "weights": np.linspace(1.0, 3.0, 8)}, SOLVERS[-1]),
    (4, 9, 2, {}, "daqp"),
    (5, 8, 0, {"objective": "reference"}, "daqp"),
]


def _case(i):
    seed, m, k, kw, solver = _CASES[i]
    W, w, lo, hi, fixed = _pose(seed, m, k)
    return distribute(W, w, lo, hi, fixed, solver=solver, **kw)


REPEATS = 3


def test_threads_with_cache_churn_give_the_single_thread_answers():
    cdpr.cache.clear()
    expected = [_case(i) for i in range(len(_CASES))]
    for r in expected:
        r.margin  # noqa: B018 (computed now: the threads' results are compared after)
    n = len(_CASES)
    orders = (range(n), range(n - 1, -1, -1), [*range(1, n, 2), *range(0, n, 2)])
    attacks = itertools.count()

    def churn():  # every other time, the cache cleared, else filled past its bound
        a = next(attacks)
        if a % 2:
            cdpr.cache.clear()
        else:  # every entry evicted, least recently used first
            for j in range(cdpr.cache.MAX_ENTRIES + 1):
                cdpr.cache.cached(("test.churn", a, j), object)

    got = race(lambda k: [(i, _case(i)) for _ in range(REPEATS) for i in orders[k]], 3,
               churn, 0.01)
    assert next(attacks) > 2  # the cache was attacked while the threads ran
    for k in range(3):
        assert len(got[k]) == REPEATS * n
        for i, r in got[k]:
            assert _same(r, expected[i]), (i, r, expected[i])


def test_the_compiled_buffers_give_the_interpreted_answers():
    # a thread's buffers are interpreted for their first COMPILE_AFTER calls, then compiled:
    # the answers before and after the switch (and after the cache drops them) are the same bits
    cases = [i for i, c in enumerate(_CASES) if c[1:3] == (8, 0)]  # one shape, three objectives
    cdpr.cache.clear()
    first = {i: _case(i) for i in cases}
    for _ in range(COMPILE_AFTER + 1):
        for i in cases:
            r = _case(i)
    b = qp_buffers(6, 8, ())
    assert [x._left for x in (b.prep, *b.checks)] == [0, 0, 0]  # all three switched
    for i in cases:
        assert _same(_case(i), first[i])
    assert _same(r, first[cases[-1]])


def test_concurrent_backend_calls_leave_the_warnings_filters_as_they_were(monkeypatch):
    # thread a's backend call still running when thread b's starts, and ending first: the
    # interleaving where a save-and-restore of the process's filters per call goes wrong
    real = qpsolvers.solve_problem
    a_in, b_in, a_done = threading.Event(), threading.Event(), threading.Event()

    def solve(*args, **kwargs):
        name = threading.current_thread().name
        if name == "a":
            a_in.set()
            b_in.wait(0.5)
        elif name == "b":
            b_in.set()
            a_done.wait(0.5)
        return real(*args, **kwargs)

    W, w, lo, hi, _ = _pose(7)
    out = {}

    def run(name):
        out[name] = distribute(W, w, lo, hi, solver="osqp")
        if name == "a":
            a_done.set()

    monkeypatch.setattr(qpsolvers, "solve_problem", solve)
    with warnings.catch_warnings():
        warnings.simplefilter("default")  # a first filter that an "ignore" left behind changes
        before = list(warnings.filters)
        ta = threading.Thread(target=run, args=("a",), name="a")
        tb = threading.Thread(target=run, args=("b",), name="b")
        ta.start()
        a_in.wait(5.0)
        tb.start()
        ta.join()
        tb.join()
        after = list(warnings.filters)
    assert after == before
    assert out["a"].feasible and _same(out["a"], out["b"])


# ---------------------------------------------------------------------------------------------
# 2. the caller's arrays, layouts, dtypes, scales; the result


def test_the_callers_arrays_changed_after_the_call_change_nothing():
    W, w, lo, hi, fixed = _pose(11, 9, 1)
    keep = [a.copy() for a in (W, w, lo, hi)], dict(fixed)
    r = distribute(W, w, lo, hi, fixed, solver="osqp")
    t = r.tensions.copy()
    W *= 3.0
    w[:] = 0.0
    lo[:] = 30.0
    hi[:] = 31.0
    fixed[8] = 1e3
    assert np.array_equal(r.tensions, t)
    (W0, w0, lo0, hi0), f0 = keep
    cap = capacity_margin(W0[None], w0[None], lo0[None], hi0[None], [8], [[f0[8]]])
    assert r.margin == pytest.approx(float(cap["margin"][0]), rel=1e-9, abs=1e-9)
    assert _same(r, distribute(W0, w0, lo0, hi0, f0, solver="osqp"))


def test_layouts_dtypes_and_scalars_give_the_float_arrays_answer():
    W, w, lo, hi, fixed = _pose(12, 8, 1)
    base = distribute(W, w, lo, hi, fixed, solver="daqp")
    ro = [a.copy() for a in (W, w, lo, hi)]
    for a in ro:
        a.setflags(write=False)
    big = np.zeros((12, 16))
    big[::2, ::2] = W
    variants = [
        (*ro, fixed),
        (np.asfortranarray(W), w, lo, hi, fixed),
        (big[::2, ::2], np.concatenate([w, w])[:6], lo, hi, fixed),
        (W, w, np.broadcast_to(1.0, (8,)), np.broadcast_to(45.0, (8,)), fixed),
        (W, w, lo, hi, {np.int64(7): np.float64(fixed[7])}),
        (W, w, lo, hi, {7: np.float64(fixed[7])}),
        (W, w, lo, hi, {np.int32(7): fixed[7]}),
        (W.tolist(), w.tolist(), lo.tolist(), hi.tolist(), fixed),
        (W, w + 0.0 * -1.0, lo, hi, fixed),
    ]
    for v in variants:
        assert _same(distribute(*v, solver="daqp"), base)
    # float32 / int: the float64 values of those entries, the same answer
    W32, lo_i, hi_i = W.astype(np.float32), lo.astype(int), hi.astype(int)
    assert _same(distribute(W32, w, lo_i, hi_i, fixed, solver="daqp"),
                 distribute(W32.astype(float), w, lo_i.astype(float), hi_i.astype(float), fixed,
                            solver="daqp"))
    # negative zero in the wrench: the answer of +0
    w0 = w.copy()
    w0[0] = 0.0
    wn = w0.copy()
    wn[0] = -0.0
    assert _same(distribute(W, wn, lo, hi, fixed, solver="daqp"),
                 distribute(W, w0, lo, hi, fixed, solver="daqp"))


@pytest.mark.parametrize("kw", [{}, {"objective": "reference"}])
def test_the_fixed_dicts_order_does_not_matter(kw):
    W, w, lo, hi, fixed = _pose(23, 10, 3)
    back = dict(reversed(fixed.items()))
    mixed = {j: fixed[j] for j in (8, 7, 9)}
    base = distribute(W, w, lo, hi, fixed, solver="daqp", **kw)
    assert base.feasible and _admissible(W, w, base.tensions, lo, hi, fixed)
    for f in (back, mixed, back):  # the buffers of each order, twice
        assert _same(distribute(W, w, lo, hi, f, solver="daqp", **kw), base)
        assert _same(distribute(W.tolist(), w, lo, hi, f, solver="daqp", **kw), base)


@pytest.mark.parametrize("solver", ["osqp", "daqp"])
@pytest.mark.parametrize("s", [1e-6, 1e-3, 1e4, 1e7])
def test_the_answer_scales_with_the_problem(solver, s):
    W, w, lo, hi, fixed = _pose(13, 8, 1)
    ref = distribute(W, w, lo, hi, fixed, solver=solver)
    fs = {j: v * s for j, v in fixed.items()}
    r = distribute(W, w * s, lo * s, hi * s, fs, solver=solver)
    assert r.feasible == ref.feasible is True
    assert _admissible(W, w * s, r.tensions, lo * s, hi * s, fs)
    np.testing.assert_allclose(r.tensions, ref.tensions * s, rtol=1e-7, atol=1e-9 * 45.0 * s)
    assert r.margin == pytest.approx(ref.margin * s, rel=1e-9)


def test_the_result_is_read_only_and_its_margin_one_number_everywhere():
    W, w, lo, hi, _ = _pose(14)
    cap = float(capacity_margin(W[None], w[None], lo[None], hi[None])["margin"][0])
    r = distribute(W, w, lo, hi, solver="osqp")
    with pytest.raises(ValueError):
        r.tensions[0] = 0.0
    before = [pickle.loads(pickle.dumps(r)), copy.deepcopy(r)]
    got = []
    r2 = distribute(W, w, lo, hi, solver="osqp")
    barrier = threading.Barrier(2)

    def read():
        barrier.wait()
        got.append(r2.margin)

    ts = [threading.Thread(target=read) for _ in range(2)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    after = [pickle.loads(pickle.dumps(r)), copy.deepcopy(r)]
    values = [r.margin, r.margin, *got, *(x.margin for x in before + after)]
    assert values == [values[0]] * len(values)
    assert values[0] == pytest.approx(cap, rel=1e-9, abs=1e-9)
    for x in before + after:
        assert _same(x, r)
        with pytest.raises(ValueError):
            x.tensions[0] = 0.0


# ---------------------------------------------------------------------------------------------
# 3. failing backends, bad options


def _solution(x, found=True):
    sol = qpsolvers.Solution(qpsolvers.Problem(np.eye(1), np.zeros(1)))
    sol.x, sol.found = x, found
    return sol


@pytest.mark.parametrize("fake", ["raise", "none", "shape", "nan", "inf", "zeros", "unfound"])
def test_a_broken_backend_gives_an_infeasible_answer_naming_it(monkeypatch, fake):
    W, w, lo, hi, fixed = _pose(15, 9, 1)
    base = distribute(W, w, lo, hi, fixed, solver="osqp")
    base.margin  # noqa: B018
    real = qpsolvers.solve_problem

    def broken(problem, solver=None, **kw):
        n = problem.q.size
        if fake == "raise":
            raise RuntimeError("backend exploded")
        x = {"none": None, "shape": np.ones(n + 1), "nan": np.full(n, np.nan),
             "inf": np.full(n, np.inf), "zeros": np.zeros(n),
             "unfound": real(problem, solver=solver, **kw).x}[fake]
        return _solution(x, found=fake != "unfound")

    monkeypatch.setattr(qpsolvers, "solve_problem", broken)
    r = distribute(W, w, lo, hi, fixed, solver="osqp")
    if r.feasible:  # only an answer the checks polished into an admissible one
        assert _admissible(W, w, r.tensions, lo, hi, fixed)
    else:
        assert r.reason.startswith("solver failed: osqp")
    monkeypatch.setattr(qpsolvers, "solve_problem", real)
    assert _same(distribute(W, w, lo, hi, fixed, solver="osqp"), base)


@pytest.mark.parametrize("options", [5, "max_iter", [("max_iter", 1)], np.array([1.0])])
def test_solver_options_not_a_mapping_is_a_typed_error(options):
    for m in (9, 8):  # the QP; one free redundancy (the exact answer, no QP sent)
        W, w, lo, hi, fixed = _pose(16, m, 1)
        base = distribute(W, w, lo, hi, fixed, solver="osqp")
        for kw in ({}, {"objective": "reference"}, {"exact": False}, {"objective": "min-inf"}):
            with pytest.raises(InvalidInputError, match="solver_options"):
                distribute(W, w, lo, hi, fixed, solver="osqp", solver_options=options, **kw)
        assert _same(distribute(W, w, lo, hi, fixed, solver="osqp"), base)
    # a mapping that is not a dict (the checked path): the dict's answer
    opts = {"max_iter": 50_000}
    assert _same(distribute(W, w, lo, hi, fixed, solver="osqp",
                            solver_options=types.MappingProxyType(opts)),
                 distribute(W, w, lo, hi, fixed, solver="osqp", solver_options=opts))


@pytest.mark.parametrize("options", [{"max_iter": 1}, {"solver": "daqp"}, {1: 2},
                                     {"max_iter": -3}])
def test_bad_solver_options_give_an_admissible_or_a_failed_answer(options):
    W, w, lo, hi, fixed = _pose(17, 9, 1)
    base = distribute(W, w, lo, hi, fixed, solver="osqp")
    r = distribute(W, w, lo, hi, fixed, solver="osqp", solver_options=options)
    if r.feasible:
        assert _admissible(W, w, r.tensions, lo, hi, fixed)
    else:
        assert r.reason.startswith("solver failed: osqp")
    assert _same(distribute(W, w, lo, hi, fixed, solver="osqp"), base)


# ---------------------------------------------------------------------------------------------
# 4. degenerate poses: the float path, the list path, capacity_margin and an LP agree


def _degenerate():
    W, _, lo, hi, _ = _pose(18, 9)
    out = []
    t_in = np.linspace(6.0, 40.0, 9)
    lo2, hi2 = lo.copy(), hi.copy()
    lo2[2] = hi2[2] = t_in[2]  # a free cable pinned
    out.append(("pinned", W, -W @ t_in, lo2, hi2, None, {}))
    out.append(("fixed out of bounds", W, -W @ t_in, lo, hi, {8: 50.0}, {}))
    W5 = W.copy()
    W5[5] = W5[:5].T @ np.array([0.3, -1.0, 0.5, 2.0, 0.1])  # 5 independent rows
    out.append(("rank 5", W5, -W5 @ t_in, lo, hi, None, {}))
    Wz = W.copy()
    Wz[4] = 0.0
    out.append(("zero row", Wz, -Wz @ t_in, lo, hi, {0: 10.0}, {}))
    tb = np.where(np.arange(9) % 2, 45.0, 1.0)  # every free cable at a bound
    out.append(("at bounds", W, -W @ tb, lo, hi, None, {}))
    out.append(("all pinned", W, -W @ t_in, t_in.copy(), t_in.copy(), None, {}))
    out.append(("all pinned off", W, -W @ t_in + 1.0, t_in.copy(), t_in.copy(), None, {}))
    W7, w7, lo7, hi7, _ = _pose(19, 7)
    out.append(("m = d + 1", W7, w7, lo7, hi7, None, {"exact": False}))
    out.append(("m = d + 1 fixed", *_pose(20, 8, 1), {"exact": False}))
    out.append(("infeasible", W, -W @ t_in - 300.0, lo, hi, None, {}))
    return out


@pytest.mark.parametrize("case", _degenerate(), ids=lambda c: c[0])
@pytest.mark.parametrize("solver", ["osqp", "daqp"])
def test_degenerate_poses_agree_with_the_general_path_and_an_lp(case, solver):
    _, W, w, lo, hi, fixed, kw = case
    r = distribute(W, w, lo, hi, fixed, solver=solver, **kw)
    g = distribute(W.tolist(), w.tolist(), lo.tolist(), hi.tolist(),
                   None if fixed is None else {j: v for j, v in fixed.items()}, solver=solver,
                   **kw)
    assert r.feasible == g.feasible and r.reason == g.reason
    np.testing.assert_array_equal(r.tensions, g.tensions)
    idx = sorted(fixed or {})
    cap = capacity_margin(W[None], w[None], lo[None], hi[None], idx,
                          [[fixed[j] for j in idx]] if idx else None)
    margin = float(cap["margin"][0])
    if np.isnan(margin):
        assert np.isnan(r.margin) and np.isnan(g.margin)
    else:
        assert r.margin == pytest.approx(margin, rel=1e-9, abs=1e-9 * 45.0)
        assert g.margin == pytest.approx(margin, rel=1e-9, abs=1e-9 * 45.0)
    if r.feasible:
        assert _admissible(W, w, r.tensions, lo, hi, fixed)
    lp = _lp_feasible(W, w, lo, hi, fixed)
    if lp != r.feasible:  # only a pose feasible to the tolerance, not exactly
        assert r.feasible and abs(margin) <= DEFAULT_TOL * 45.0, (lp, r)


@pytest.mark.parametrize("seed", [0, 9, 11])
def test_at_the_feasible_sets_edge_the_verdict_is_the_margins_and_the_lps(seed):
    # the wrench pushed along g until the margin is 0 (the feasible set thinner than tol: its
    # points at bounds), then 1e-3 of that push inside and outside
    rng = np.random.default_rng(seed)
    m = 8 + seed % 2
    W, g = rng.normal(size=(6, m)), rng.normal(size=6)
    lo, hi = np.full(m, 1.0), np.full(m, 45.0)
    mid = -W @ ((lo + hi) / 2)

    def margin(s):
        return float(capacity_margin(W[None], (mid + s * g)[None], lo[None], hi[None])
                     ["margin"][0])

    a, b = 0.0, 1.0
    while margin(b) > 0:
        b *= 2
    for _ in range(60):
        a, b = ((a + b) / 2, b) if margin((a + b) / 2) > 0 else (a, (a + b) / 2)
    for s, want in ((a * (1 - 1e-3), True), (a, True), (a * (1 + 1e-3), False)):
        w = mid + s * g
        if s != a:
            assert _lp_feasible(W, w, lo, hi, None) is want
        for solver in SOLVERS:
            r = distribute(W, w, lo, hi, solver=solver)
            listed = distribute(W.tolist(), w.tolist(), lo, hi, solver=solver)
            assert _same(r, listed)
            assert r.feasible is want, (solver, s, r)
            assert r.margin == pytest.approx(margin(s), rel=1e-9, abs=1e-12)
            if want:
                assert _admissible(W, w, r.tensions, lo, hi, None)


@pytest.mark.parametrize("solver", list(qpsolvers.available_solvers))
def test_every_cable_pinned_is_answered_by_its_pinned_tensions_without_a_backend(
        solver, monkeypatch, capfd):
    W, _, _, _, _ = _pose(24)
    t_in = np.linspace(6.0, 40.0, 8)
    w = -W @ t_in
    assert _lp_feasible(W, w, t_in, t_in, None)
    calls = []
    real = qpsolvers.solve_problem
    monkeypatch.setattr(qpsolvers, "solve_problem",
                        lambda *a, **k: calls.append(1) or real(*a, **k))
    capfd.readouterr()
    r = distribute(W, w, t_in.copy(), t_in.copy(), solver=solver)
    assert r.feasible and _admissible(W, w, r.tensions, t_in, t_in, None)
    np.testing.assert_array_equal(r.tensions, t_in)  # the only tensions within the bounds
    assert calls == [] and r.solver == "exact"  # nothing for a backend to solve
    out = capfd.readouterr()
    assert out.out == out.err == ""  # no backend's complaint about an empty problem


# ---------------------------------------------------------------------------------------------
# 5. lifetimes


def test_results_do_not_keep_the_thread_buffers_alive():
    W, w, lo, hi, _ = _pose(21)
    cdpr.cache.clear()
    results = [distribute(W, w, lo, hi, solver="osqp") for _ in range(3)]
    ref = weakref.ref(qp_buffers(6, 8, ()))
    cdpr.cache.clear()
    gc.collect()
    assert ref() is None
    assert all(r.feasible for r in results)
    cap = float(capacity_margin(W[None], w[None], lo[None], hi[None])["margin"][0])
    assert results[0].margin == pytest.approx(cap, rel=1e-9, abs=1e-9)


def test_a_lazy_margin_is_of_its_own_pose():
    W, w, lo, hi, fixed = _pose(22, 9, 1)
    caps = []
    results = []
    for s in range(3):
        W2, w2, lo2, hi2, f2 = _pose(22 + 10 * s, 9, 1)
        results.append(distribute(W2, w2, lo2, hi2, f2, solver="osqp"))
        caps.append(float(capacity_margin(W2[None], w2[None], lo2[None], hi2[None], [8],
                                          [[f2[8]]])["margin"][0]))
    distribute(W, w * 0.5, lo, hi + 10.0, fixed, solver="osqp")  # the buffers overwritten
    for r, c in zip(results, caps, strict=True):
        assert r.margin_value.computed is False
        assert r.margin == pytest.approx(c, rel=1e-9, abs=1e-9)
