"""The capacity margin: one verdict and one number in every path (issue 21 item 3, issue 22 item 2).

Oracles: the closed-form answers of ``tests/problems.py`` and scipy's HiGHS LP written here
(:func:`lp_oracle`, from the definition of docs/model.md: ``max s`` over ``W_F t_F = b``,
``t_min + s <= t_F <= t_max - s``; equalities without a solution: outside the span).

- Known problems, every path (distribute exact and through every QP backend, distribute_batch,
  feasible_segment, capacity_margin): the known verdict, margin and minimum-norm tensions, at
  force scales from 1e-8 to 1e8 (the answers scale exactly).
- Random problems (hypothesis), full-rank and rank-deficient, wrench inside and outside the
  span: the same verdict and margin from every path and from the LP; ``feasible`` never with a
  margin below ``-tol`` times the tension scale.
- Random robots, rank-deficient ones included (attachments on EE1's own z axis): compute_map,
  solve_robot and ``cdpr tensions --json`` give the LP's verdict and margin, and the same reason
  for a wrench outside the span.
- An infeasible problem is answered infeasible on every backend without a QP being sent, and a
  feasible one is sent with the budgets of SOLVER_OPTIONS.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import qpsolvers
from conftest import SOLVERS, TOL
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from problems import PROBLEMS, line, outside_span
from scipy.optimize import linprog

from cdpr import Pose
from cdpr.cli import main
from cdpr.io import robot_from_dict, robot_to_dict, save
from cdpr.io.examples import load_example
from cdpr.statics import external_wrench, robot_wrench_matrices
from cdpr.statics.equilibrium import solve_robot
from cdpr.tensions import (
    DEFAULT_TOL,
    SOLVER_OPTIONS,
    capacity_margin,
    distribute,
    distribute_batch,
    feasible_segment,
)
from cdpr.tensions.segment import SEGMENT_REASONS
from cdpr.workspace import PoseGrid, compute_map

SCALES = [1e-8, 1e-4, 1.0, 1e4, 1e8]


def lp_oracle(W, w, lo, hi, fixed):
    """The capacity margin by HiGHS from its definition; NaN when the equalities have no solution."""
    m = W.shape[1]
    idx = sorted(fixed)
    free = [j for j in range(m) if j not in fixed]
    b = -w - W[:, idx] @ np.array([fixed[j] for j in idx], dtype=float).reshape(-1)
    s = max(np.abs(lo).max(), np.abs(hi).max())  # posed at unit scale (HiGHS is absolute)
    nf = len(free)
    A_ub = np.block([[-np.eye(nf), np.ones((nf, 1))], [np.eye(nf), np.ones((nf, 1))]])
    res = linprog(np.r_[np.zeros(nf), -1.0], A_ub=A_ub,
                  b_ub=np.concatenate([-lo[free], hi[free]]) / s,
                  A_eq=np.hstack([W[:, free], np.zeros((W.shape[0], 1))]), b_eq=b / s,
                  bounds=[(None, None)] * (nf + 1), method="highs")
    if res.status == 2:
        return float("nan")
    assert res.status == 0, res.message
    return float(res.x[-1]) * s


def fixed_ok(lo, hi, fixed, tol):
    return all(lo[j] - tol <= v <= hi[j] + tol for j, v in fixed.items())


def every_path(W, w, lo, hi, fixed, solvers=SOLVERS):
    """``{path: (feasible, margin)}`` of every path that applies to the problem."""
    m = W.shape[1]
    out = {"exact": distribute(W, w, lo, hi, fixed)}
    for s in solvers:
        out[s] = distribute(W, w, lo, hi, fixed, solver=s, exact=False)
    got = {k: (r.feasible, r.margin) for k, r in out.items()}
    idx = sorted(fixed)
    vals = np.array([[fixed[j] for j in idx]])
    cap = capacity_margin(W[None], w[None], lo[None], hi[None], idx, vals)
    got["capacity_margin"] = (None, float(cap["margin"][0]))
    if m - 6 - len(fixed) == 1:
        seg = feasible_segment(W, w, lo, hi, fixed)
        got["feasible_segment"] = (bool(seg.feasible), float(seg.margin))
        bt = distribute_batch(W[None], w[None], lo, hi, (idx, vals))
        got["distribute_batch"] = (bool(bt.feasible[0]), float(bt.margin[0]))
    return got, out


@pytest.mark.parametrize("scale", SCALES)
@pytest.mark.parametrize("problem", PROBLEMS, ids=lambda p: p.name)
def test_known_problems_in_every_path_at_every_scale(problem, scale):
    p = problem.scaled(scale)
    s = max(np.abs(p.tmin).max(), np.abs(p.tmax).max())
    got, results = every_path(*p.args)
    for path, (feasible, margin) in got.items():
        if feasible is not None:
            assert feasible == p.feasible, (path, results.get(path))
        if np.isnan(p.margin):
            assert np.isnan(margin), path
        else:
            assert abs(margin - p.margin) <= TOL["margin_vs_lp_rel"] * s, (path, margin)
    for path in ("exact", "capacity_margin", "feasible_segment", "distribute_batch"):
        if path in got and not np.isnan(p.margin):  # the exact paths: to rounding
            assert abs(got[path][1] - p.margin) <= TOL["margin_vs_known_rel"] * s, path
    for r in results.values():
        if r.feasible:  # the admissibility of every answer, checked here
            assert np.abs(p.W @ r.tensions + p.w).max() <= DEFAULT_TOL * s
            assert np.all(r.tensions >= p.tmin - DEFAULT_TOL * s)
            assert np.all(r.tensions <= p.tmax + DEFAULT_TOL * s)
            if p.min_norm is not None:
                np.testing.assert_allclose(r.tensions, p.min_norm, rtol=0,
                                           atol=TOL["tension_vs_known_rel"] * s)
        else:
            assert r.reason
        if np.isnan(p.margin):
            assert r.reason.startswith("wrench outside the span of the cables"), r.reason


def test_the_answers_scale_exactly():
    base = distribute(*line().args)
    for c in SCALES:
        r = distribute(*line().scaled(c).args)
        assert r.feasible == base.feasible and r.solver == base.solver
        np.testing.assert_allclose(r.tensions / c, base.tensions, rtol=1e-12, atol=0)
        assert r.margin / c == pytest.approx(base.margin, rel=1e-12)


@st.composite
def random_problems(draw):
    """A random problem: full rank or rank 5, the wrench inside or outside the span."""
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    m = draw(st.sampled_from([7, 8, 9]))
    k = draw(st.sampled_from([0, 1]))
    rank = draw(st.sampled_from([6, 6, 5]))
    W = rng.normal(size=(6, m))
    if rank == 5:
        B = np.linalg.qr(rng.normal(size=(6, 5)))[0]
        W = B @ rng.normal(size=(5, m))
    t_in = rng.uniform(5.0, 45.0, m)
    w = -W @ t_in + B @ rng.normal(scale=10.0, size=5) if rank == 5 else \
        -W @ t_in + rng.normal(scale=draw(st.sampled_from([0.0, 5.0, 40.0])), size=6)
    outside = rank == 5 and draw(st.booleans())
    if outside:
        v = rng.normal(size=6)
        w = w + 5.0 * (v - B @ (B.T @ v))  # a component off the cables' span
    lo, hi = rng.uniform(0.5, 2.0, m), rng.uniform(40.0, 60.0, m)
    fixed = {m - 1: float(t_in[m - 1] + draw(st.sampled_from([0.0, 30.0])))} if k else {}
    return W, w, lo, hi, fixed


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(problem=random_problems())
def test_every_path_gives_the_lps_verdict_and_margin(problem):
    W, w, lo, hi, fixed = problem
    s = max(np.abs(lo).max(), np.abs(hi).max())
    ref = lp_oracle(W, w, lo, hi, fixed)
    assume(np.isnan(ref) or abs(ref) > 1e-6 * s)  # not on the boundary of the verdict
    feasible = bool(not np.isnan(ref) and ref > 0 and fixed_ok(lo, hi, fixed, 0.0))
    got, results = every_path(W, w, lo, hi, fixed, solvers=SOLVERS[:2])
    for path, (f, margin) in got.items():
        if np.isnan(ref):
            assert np.isnan(margin), (path, margin)
        else:
            assert abs(margin - ref) <= TOL["margin_vs_lp_rel"] * s, (path, margin, ref)
        if f is None:
            continue
        r = results.get(path)
        if r is not None and not f and r.reason.startswith("solver failed"):
            continue  # a backend's failure is named, never a wrong verdict
        assert f == feasible, (path, r.reason if r is not None else "")
        if f:
            assert margin >= -DEFAULT_TOL * s
    for r in results.values():
        if np.isnan(ref):
            assert r.reason.startswith("wrench outside the span of the cables")


def _robot(rng, deficient):
    """A random 8-cable robot (no actuator) around CoGiRo's frame; rank 5 when ``deficient``."""
    d = robot_to_dict(load_example("cogiro"))
    d["actuators"] = []
    d["name"] = "random"
    for c in d["cables"]:
        c["anchor"] = (np.array(c["anchor"]) * rng.uniform(0.8, 1.2, 3)).tolist()
        c["attachment"] = ([0.0, 0.0, float(rng.uniform(-0.5, 0.5))] if deficient
                           else (np.array(c["attachment"]) + rng.normal(scale=0.1, size=3))
                           .tolist())
    return robot_from_dict(d)


@pytest.mark.filterwarnings("ignore:grid positions outside the frame")
@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), deficient=st.booleans(), tilted=st.booleans())
def test_maps_and_the_whole_robot_give_the_lps_verdict_and_margin(seed, deficient, tilted):
    rng = np.random.default_rng(seed)
    robot = _robot(rng, deficient)
    rot = Pose.from_euler([0, 0, 0], [0.3, -0.2, 0.1] if tilted else [0, 0, 0]).rotation
    grid = PoseGrid(np.array([-1.0, 0.5, 7.0]), np.array([0.0]), np.array([1.5, 2.5]), rot)
    wmap = compute_map(robot, grid, progress=False)
    P = grid.poses()
    W = robot_wrench_matrices(robot, P, None)
    w = external_wrench(robot, P)
    lo = np.array([c.tension_min for c in robot.cables])
    hi = np.array([c.tension_max for c in robot.cables])
    s = float(hi.max())
    feas, margin, reason = (wmap.feasible.ravel(), wmap.margin.ravel(), wmap.reason.ravel())
    for i in range(len(P)):
        ref = lp_oracle(W[i], w[i], lo, hi, {})
        pose = Pose(P[i, :3], P[i, 3:12].reshape(3, 3).T)
        eq = solve_robot(robot, pose)
        if np.isnan(ref):  # outside the span: infeasible everywhere, one reason
            assert not feas[i] and np.isnan(margin[i]) and reason[i] == 11
            assert not eq.feasible and np.isnan(eq.margin)
            assert SEGMENT_REASONS[3] in eq.reason
            continue
        assert abs(margin[i] - ref) <= TOL["margin_vs_lp_rel"] * s
        assert abs(eq.margin - ref) <= TOL["margin_vs_lp_rel"] * s
        if abs(ref) > 1e-6 * s:
            assert feas[i] == (ref > 0)
            assert eq.feasible == (ref > 0) or eq.distribution.reason.startswith("solver")


@pytest.mark.parametrize("case", ["eight_cable", "rank5_inside", "rank5_outside"])
def test_cdpr_tensions_json_gives_the_maps_verdict_and_margin(case, tmp_path, capsys):
    if case == "eight_cable":
        robot, pose, lE = load_example("eight_cable"), None, 0.2
    else:
        robot = _robot(np.random.default_rng(7), deficient=True)
        euler = [0.3, -0.2, 0.1] if case == "rank5_outside" else [0, 0, 0]
        pose, lE = Pose.from_euler([-1.0, 0.0, 2.0], euler), None
    path = save(robot, tmp_path / "model.toml")
    pose = robot.pose if pose is None else pose
    argv = ["tensions", str(path), "--pose", *map(str, pose.position), *map(str, pose.euler),
            "--json"] + ([] if lE is None else ["--lE", str(lE)])
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    grid = PoseGrid(*[np.array([v]) for v in pose.position], pose.rotation)
    wmap = compute_map(robot, grid, progress=False, **({} if lE is None else {"lE": lE}))
    assert out["feasible"] == bool(wmap.feasible.ravel()[0])
    if case == "rank5_outside":
        assert out["margin_N"] is None and np.isnan(wmap.margin.ravel()[0])
        assert SEGMENT_REASONS[3] in out["reason"]
    else:
        assert out["margin_N"] == pytest.approx(float(wmap.margin.ravel()[0]), rel=1e-9)
    if case == "eight_cable":  # the spring's clearance has its own name, not the margin's
        assert "spring_clearance_N" in out and out["spring_clearance_N"] != out["margin_N"]


@pytest.mark.parametrize("solver", SOLVERS)
def test_an_infeasible_problem_is_never_sent_to_a_backend(solver, monkeypatch):
    calls = []
    real = qpsolvers.solve_problem

    def spy(problem, solver=None, **opts):
        calls.append((solver, opts))
        return real(problem, solver=solver, **opts)

    monkeypatch.setattr(qpsolvers, "solve_problem", spy)
    for p in (line(w=np.array([-80.0, -2.0, -20.0, -15.0, -25.0, -18.0])), outside_span()):
        r = distribute(*p.args, solver=solver, exact=False)
        assert not r.feasible and not r.reason.startswith("solver failed")
    assert calls == []
    r = distribute(*line().args, solver=solver, exact=False)  # feasible: sent, with the budgets
    assert r.feasible and r.solver == solver
    assert len(calls) == 1 and calls[0][0] == solver
    assert calls[0][1] == SOLVER_OPTIONS.get(solver, {})


def test_every_backend_has_a_budget():
    budget = ("time_limit", "time_limit_secs", "max_iter", "max_iters", "iter_limit")
    for solver in SOLVERS:
        if solver == "quadprog":  # a finite active-set method: no option, never infeasible QPs
            continue
        assert any(k in SOLVER_OPTIONS[solver] for k in budget), solver


def test_the_compiled_segment_is_the_interpreted_one():
    """One pose and batches (whole blocks, a padded last one) run the C-compiled Function of the
    same graph: equal to CasADi's interpreter on the same inputs."""
    from cdpr.tensions.evaluation import BLOCK, compiled, evaluate
    from cdpr.tensions.line import line_function

    rng = np.random.default_rng(5)
    n = BLOCK + 37  # whole blocks and a padded last one
    f = line_function(6)
    args = [rng.normal(size=(n, 42)), rng.normal(size=(n, 6)), rng.uniform(0, 2, (n, 7)),
            rng.uniform(40, 60, (n, 7)), np.column_stack([np.full(n, 1e-6), np.full(n, np.inf),
                                                          np.zeros((n, 7)), np.ones((n, 7))])]
    fast = evaluate(f, *args)
    one = np.vstack([evaluate(f, *[a[i:i + 1] for a in args]) for i in range(0, n, 41)])
    interp = np.array(f.map(n)(*[a.T for a in args])).T  # the interpreter, DM in and out
    np.testing.assert_allclose(fast, interp, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(one, interp[::41], rtol=1e-12, atol=1e-12)
    if compiled(f) is not f:  # a C compiler is present: the calls ran compiled code
        assert compiled(f).class_name() == "External"


def test_subnormal_bounds_are_infeasible_not_an_overflow():
    # a tension_max of 2.2e-311 N (found by the interop property test through a WireX f_max):
    # posing the problem at the bounds' scale overflowed into scipy's "b_eq must not contain inf"
    robot = load_example("cogiro")
    P = robot.pose.as_vector()[None, :]
    W, w = robot_wrench_matrices(robot, P), external_wrench(robot, P)
    lo, hi = np.zeros((1, 8)), np.full((1, 8), 2.225073858507e-311)
    out = capacity_margin(W, w, lo, hi)
    assert np.isfinite(out["margin"][0]) and out["margin"][0] < 0  # infeasible: negative margin
    res = distribute(W[0], w[0], lo[0], hi[0])
    assert not res.feasible and res.reason
