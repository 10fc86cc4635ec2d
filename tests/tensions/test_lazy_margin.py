"""The QP path's capacity margin is computed when read, once: the verdict does not wait for it.

- the lazy margin is the eager one: bit for bit :func:`capacity_margin` of the same problem, and
  within HiGHS's accuracy of an LP written here from docs/model.md (scipy ``linprog``);
- ``feasible`` never comes with a margin below ``-tol`` times the force scale, and a feasible
  answer whose margin was left lazy has a margin >= 0 (its verdict was certified by a
  distribution within every bound);
- the verdict is the QP answer's admissibility, checked here in numpy, before any margin is read;
- concurrent first reads compute the margin once and all see the same number.
"""

from __future__ import annotations

import copy
import pickle
import threading
import time
import warnings

import numpy as np
import qpsolvers
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog
from test_tension_properties import _problem

import cdpr
from cdpr.kinematics import robot_kinematics
from cdpr.statics import external_wrench
from cdpr.tensions import DEFAULT_TOL, capacity_margin, distribute
from cdpr.tensions.result import LazyMargin

SOLVERS = list(qpsolvers.available_solvers)


def _highs_margin(W, w, lo, hi, fixed):
    """max s s.t. W_F t_F = -(w + W_K t_K), t_min + s <= t_F <= t_max - s (docs/model.md), HiGHS."""
    m = W.shape[1]
    K = sorted(fixed)
    F = [j for j in range(m) if j not in fixed]
    b = -(w + W[:, K] @ np.array([fixed[j] for j in K]))
    A = W[:, F]
    rows = np.linalg.norm(A, axis=1)  # unit rows: HiGHS's tolerances are absolute
    A, b = A / rows[:, None], b / rows
    f = len(F)
    eye, one = np.eye(f), np.ones((f, 1))
    res = linprog(np.r_[np.zeros(f), -1.0], A_ub=np.block([[-eye, one], [eye, one]]),
                  b_ub=np.r_[-lo[F], hi[F]], A_eq=np.hstack([A, np.zeros((A.shape[0], 1))]),
                  b_eq=b, bounds=[(None, None)] * (f + 1), method="highs")
    return res.x[-1] if res.status == 0 else None


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31), m=st.integers(8, 10), k=st.integers(0, 2),
       scale=st.sampled_from([1e-3, 1.0, 1e3]),
       kind=st.sampled_from(["loose", "tight", "pinned", "infeasible"]),
       solver=st.sampled_from(SOLVERS), objective=st.sampled_from(["min-norm", "reference"]))
def test_the_lazy_margin_is_the_exact_margin_and_never_decides(seed, m, k, scale, kind, solver,
                                                               objective):
    W, w, lo, hi, fixed = _problem(seed, m, k, scale, kind)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = distribute(W, w, lo, hi, fixed, solver=solver, objective=objective, exact=False)
    lazy = type(r.margin_value) is LazyMargin
    if lazy:
        assert not r.margin_value.computed  # nothing read it yet: the verdict did not need it
        assert r.feasible
    t = np.asarray(r.tensions)
    if r.feasible:  # the admissibility the verdict rests on, here in numpy, before the margin
        assert np.abs(W @ t + w).max() <= DEFAULT_TOL * max(np.abs(w).max(),
                                                            50.0 * np.abs(W).max())
        assert np.all(t >= lo - DEFAULT_TOL * 50.0) and np.all(t <= hi + DEFAULT_TOL * 50.0)
    margin = r.margin
    if lazy:
        assert r.margin_value.computed
    idx = sorted(fixed)
    cap = capacity_margin(W[None], w[None], lo[None], hi[None], idx,
                          np.array([[fixed[j] for j in idx]]))
    if m - len(fixed) == 7 and not r.feasible:
        # one free redundancy, infeasible: no QP is sent, the answer is the exact segment's
        # (the same as exact=True), its margin that of the segment's Function, which equals
        # capacity_margin's (the line Function at unit force scale) to rounding
        exact = distribute(W, w, lo, hi, fixed, objective=objective)
        assert (r.feasible, r.reason, margin) == (exact.feasible, exact.reason, exact.margin)
        np.testing.assert_array_equal(r.tensions, exact.tensions)
        assert abs(margin - cap["margin"][0]) <= 1e-9 * max(1.0, abs(margin))
    else:
        assert margin == cap["margin"][0] or (np.isnan(margin) and np.isnan(cap["margin"][0]))
    scale_t = max(np.abs(lo).max(), np.abs(hi).max())  # the force scale (tensions 1..50 N)
    if r.feasible:
        assert margin >= -DEFAULT_TOL * scale_t
        if lazy:
            assert margin >= -1e-12 * scale_t
    ref = _highs_margin(W, w, lo, hi, fixed)
    if ref is not None and np.isfinite(margin):
        assert abs(margin - ref) <= 1e-6 * scale_t


def test_feasible_cogiro_answers_leave_the_margin_lazy_and_read_it_exactly():
    robot = cdpr.load_example("cogiro")
    rng = np.random.default_rng(3)
    poses = [cdpr.Pose(robot.pose.position + rng.uniform(-0.5, 0.5, 3), robot.pose.rotation)
             for _ in range(20)]
    W = np.array([robot_kinematics(robot, p).W for p in poses])
    w = external_wrench(robot, poses)
    lo = np.array([c.tension_min for c in robot.cables])
    hi = np.array([c.tension_max for c in robot.cables])
    out = [distribute(W[i], w[i], lo, hi, solver="daqp") for i in range(len(poses))]
    lazy = [type(r.margin_value) is LazyMargin and not r.margin_value.computed for r in out]
    assert all(r.feasible for r in out)
    assert sum(lazy) >= 15, lazy  # the mid-range projection certifies nearly every pose
    cap = capacity_margin(W, w, np.broadcast_to(lo, (20, 8)), np.broadcast_to(hi, (20, 8)))
    for i, r in enumerate(out):
        assert r.margin == cap["margin"][i] >= 0.0
        assert abs(r.margin - _highs_margin(W[i], w[i], lo, hi, {})) <= 1e-6 * hi.max()


def test_concurrent_first_reads_compute_once():
    calls = []

    def slow():
        calls.append(1)
        time.sleep(0.05)
        return 1.25

    lm = LazyMargin(slow)
    seen: list = []
    threads = [threading.Thread(target=lambda: seen.append(lm.value())) for _ in range(8)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert len(calls) == 1 and seen == [1.25] * 8 and lm.computed


def test_the_lazy_margin_is_of_the_problem_solved_not_of_arrays_changed_since():
    W, w, lo, hi, _ = _problem(11, 9, 0, 1.0, "loose")
    r = distribute(W, w, lo, hi, solver="daqp")
    assert type(r.margin_value) is LazyMargin and not r.margin_value.computed
    expected = capacity_margin(W[None], w[None], lo[None], hi[None])["margin"][0]
    W[:] = 0.0  # the caller reuses its buffers before reading the margin
    w[:] = 1.0
    lo[:] = 40.0
    hi[:] = 41.0
    assert r.margin == expected


def test_a_result_with_a_lazy_margin_pickles_and_copies_with_its_margin():
    W, w, lo, hi, _ = _problem(5, 9, 1, 1.0, "loose")
    r = distribute(W, w, lo, hi, solver="daqp")
    assert type(r.margin_value) is LazyMargin
    for back in (pickle.loads(pickle.dumps(r)), copy.deepcopy(r)):
        assert type(back.margin_value) is float
        assert back.margin == r.margin and back.feasible and back.reason == ""
        assert np.array_equal(back.tensions, r.tensions)
