"""Fast paths of cdpr.tensions against the formulations they replace.

- ``distribute``'s exact path (one free redundancy, no QP) against the QP of every installed
  qpsolvers backend, on random feasible and infeasible problems and every objective.
- ``capacity_margin`` (batched active-set LP, any redundancy) against one scipy HiGHS LP per
  pose written here, on CoGiRo grids (r = 2) and random r = 3 problems.
- Issue 11's classes: scaled wrench matrices, coinciding bounds, a budget on every backend.
"""

from __future__ import annotations

import threading

import numpy as np
import pytest
import qpsolvers
from scipy.optimize import linprog

from cdpr import Pose, load_example
from cdpr.statics import external_wrench, robot_wrench_matrices
from cdpr.tensions import DEFAULT_TOL, capacity_margin, distribute, feasible_segment
from cdpr.workspace import PoseGrid

SOLVERS = list(qpsolvers.available_solvers)
TOL = {
    "agree": 1e-6,  # [N] exact path vs a QP solver's tensions (the solvers' own tolerances)
    "margin_lp": 1e-9,  # [N] batched margin vs the per-pose LP
    "residual": 1e-9,  # [N, N m] wrench residual of the batched margin's tensions
}


def _random_problems(n: int, seed: int, m: int = 8, k: int = 1):
    """Random 6 x m wrench matrices, wrenches and bounds; roughly half of them feasible."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        W = rng.normal(size=(6, m))
        W[3:] *= rng.uniform(0.05, 1.0)
        t_in = rng.uniform(2.0, 40.0, m)
        w = -W @ t_in + rng.normal(scale=rng.choice([0.0, 5.0, 40.0]), size=6)
        lo = np.full(m, 1.0)
        hi = np.full(m, 50.0)
        fixed = {m - 1 - j: float(t_in[m - 1 - j]) for j in range(k)}
        out.append((W, w, lo, hi, fixed))
    return out


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("objective", ["min-norm", "reference", "weighted"])
def test_exact_path_equals_the_qp_answer(solver, objective):
    n_feasible = n_infeasible = 0
    for W, w, lo, hi, fixed in _random_problems(40, seed=1):
        kw = {"weights": np.linspace(1.0, 4.0, 8)} if objective == "weighted" else {}
        fast = distribute(W, w, lo, hi, fixed, objective=objective, **kw)
        qp = distribute(W, w, lo, hi, fixed, objective=objective, solver=solver, exact=False, **kw)
        assert fast.solver == "exact" and qp.solver == solver
        # the QP backend may fail (reported as such); it must never call feasible what is not
        if qp.feasible or not qp.reason.startswith("solver failed"):
            assert fast.feasible == qp.feasible, (fast.reason, qp.reason)
        if fast.feasible and qp.feasible:
            np.testing.assert_allclose(fast.tensions, qp.tensions, rtol=0, atol=TOL["agree"])
            n_feasible += 1
        if not fast.feasible:
            assert fast.margin < -DEFAULT_TOL
            n_infeasible += 1
        if fast.feasible:  # independent check of the exact answer
            assert np.abs(W @ fast.tensions + w).max() <= DEFAULT_TOL
            assert np.all(fast.tensions >= lo - DEFAULT_TOL) and np.all(fast.tensions <= hi
                                                                       + DEFAULT_TOL)
    assert n_feasible >= 5 and n_infeasible >= 5  # both kinds were exercised


def test_exact_path_margin_equals_the_segment():
    for W, w, lo, hi, fixed in _random_problems(20, seed=2):
        seg = feasible_segment(W, w, lo, hi, fixed)
        r = distribute(W, w, lo, hi, fixed)
        assert r.feasible == bool(seg.feasible)
        assert abs(r.margin - float(seg.margin)) <= 1e-9


def _lp_margin(W, w, lo, hi, fixed_idx, fixed_vals):
    """max s s.t. W t + w = 0, t_K fixed, lo + s <= t_F <= hi - s (HiGHS, tight tolerances)."""
    m = W.shape[1]
    free = np.setdiff1d(np.arange(m), fixed_idx)
    b = -w - W[:, fixed_idx] @ fixed_vals
    nf = free.size
    c = np.zeros(nf + 1)
    c[-1] = -1.0
    A_ub = np.block([[-np.eye(nf), np.ones((nf, 1))], [np.eye(nf), np.ones((nf, 1))]])
    res = linprog(c, A_ub=A_ub, b_ub=np.concatenate([-lo[free], hi[free]]),
                  A_eq=np.hstack([W[:, free], np.zeros((6, 1))]), b_eq=b,
                  bounds=[(None, None)] * (nf + 1), method="highs",
                  options={"primal_feasibility_tolerance": 1e-10,
                           "dual_feasibility_tolerance": 1e-10})
    assert res.status == 0, res.message
    # the capacity margin is the free cables' (docs/model.md): a fixed tension's own clearance
    # to its bounds is not part of it
    return float(res.x[-1])


@pytest.mark.parametrize("grid_kind", ["z2", "z3_rotated", "x0"])
def test_batched_margin_equals_the_per_pose_lp_on_cogiro(grid_kind):
    robot = load_example("cogiro")
    if grid_kind == "z2":
        grid = PoseGrid.slice(robot, "z", 2.0, 0.6)
    elif grid_kind == "z3_rotated":
        grid = PoseGrid.slice(robot, "z", 3.0, 0.6,
                              rotation=Pose.from_euler([0, 0, 0], [0.2, -0.1, 0.3]).rotation)
    else:
        grid = PoseGrid.slice(robot, "x", 0.0, 0.4, bounds=[(-7, 7), (-5, 5), (0.5, 5.0)])
    P = grid.poses()
    W = robot_wrench_matrices(robot, P, None)
    w = external_wrench(robot, P)
    lo = np.tile([c.tension_min for c in robot.cables], (len(P), 1))
    hi = np.tile([c.tension_max for c in robot.cables], (len(P), 1))
    out = capacity_margin(W, w, lo, hi)
    ref = np.array([_lp_margin(W[i], w[i], lo[i], hi[i], np.zeros(0, int), np.zeros(0))
                    for i in range(len(P))])
    assert np.array_equal(out["margin"] >= -DEFAULT_TOL, ref >= -DEFAULT_TOL)
    np.testing.assert_allclose(out["margin"], ref, rtol=0, atol=TOL["margin_lp"])
    t = out["tensions"]
    assert np.abs(np.einsum("nij,nj->ni", W, t) + w).max() <= TOL["residual"]
    clear = np.minimum(t - lo, hi - t).min(axis=1)
    np.testing.assert_allclose(clear, out["margin"], rtol=0, atol=TOL["margin_lp"])
    assert 0 < np.sum(ref >= 0) < len(P) or grid_kind == "x0"


def test_batched_margin_any_redundancy_and_its_fallback():
    probs = _random_problems(30, seed=3, m=10, k=1)  # r - k = 3
    W = np.array([p[0] for p in probs])
    w = np.array([p[1] for p in probs])
    lo = np.array([p[2] for p in probs])
    hi = np.array([p[3] for p in probs])
    vals = np.array([[p[4][9]] for p in probs])
    ref = np.array([_lp_margin(W[i], w[i], lo[i], hi[i], np.array([9]), vals[i])
                    for i in range(len(W))])
    for max_iter in (60, 0):  # 0: every pose through the per-pose LP fallback
        out = capacity_margin(W, w, lo, hi, [9], vals, max_iter=max_iter)
        assert np.all(out["fallback"]) == (max_iter == 0)
        np.testing.assert_allclose(out["margin"], ref, rtol=0, atol=1e-7 if max_iter == 0
                                   else TOL["margin_lp"])


def _cogiro_nominal():
    """CoGiRo's wrench matrix, weight wrench and bounds at its nominal pose."""
    robot = load_example("cogiro")
    P = robot.pose.as_vector()[None]
    W = robot_wrench_matrices(robot, P, None)[0]
    w = external_wrench(robot, P)[0]
    lo = np.array([c.tension_min for c in robot.cables])
    hi = np.array([c.tension_max for c in robot.cables])
    return W, w, lo, hi


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("scale", [1e5, 1e-6])
def test_scaled_wrench_matrix_is_still_feasible(solver, scale):
    W, w, lo, hi = _cogiro_nominal()
    ref = distribute(W, w, lo, hi, solver=solver)
    assert ref.feasible, ref.reason
    # the same equilibrium with the wrench rows in other units
    r = distribute(W * scale, w * scale, lo, hi, solver=solver)
    assert r.feasible, r.reason
    assert np.abs(W @ r.tensions + w).max() <= 1e-6


@pytest.mark.parametrize("solver", SOLVERS)
def test_coinciding_bounds_are_a_fixed_tension(solver):
    W, w, lo, hi = _cogiro_nominal()
    t0 = distribute(W, w, lo, hi).tensions
    lo2, hi2 = lo.copy(), hi.copy()
    lo2[2] = hi2[2] = t0[2]  # tmin == tmax on one cable, at a value that admits a solution
    r = distribute(W, w, lo2, hi2, solver=solver, exact=False)
    assert r.feasible, r.reason
    assert r.tensions[2] == t0[2]


def _call_with_deadline(fn, seconds):
    box = {}
    th = threading.Thread(target=lambda: box.setdefault("out", fn()), daemon=True)
    th.start()
    th.join(seconds)
    return th.is_alive(), box.get("out")


@pytest.mark.parametrize("solver", SOLVERS)
def test_every_backend_answers_an_infeasible_cogiro_pose(solver):
    """Issue 11: proxqp ran for minutes here; each backend has a budget and must return."""
    robot = load_example("cogiro")
    pose = Pose.from_euler([-1.2576, -4.0915, 2.4815], [0.2589, -0.1757, 0.0781])
    P = pose.as_vector()[None]
    W = robot_wrench_matrices(robot, P, None)[0]
    w = external_wrench(robot, P)[0]
    lo = np.array([c.tension_min for c in robot.cables])
    hi = np.array([c.tension_max for c in robot.cables])
    hung, r = _call_with_deadline(lambda: distribute(W, w, lo, hi, solver=solver), 60.0)
    assert not hung
    assert not r.feasible and r.margin < 0
    assert not r.reason.startswith("solver failed")
