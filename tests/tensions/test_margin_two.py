"""The exact two-redundancy margin (``margin_two``, ``capacity_margin`` with r = 2) against LPs.

The reference is scipy's HiGHS on the margin LP written here, in tension space (CoGiRo) or in
the null-space coordinates (hand-made degenerate bases), with tight tolerances. Covered: dense
CoGiRo grids, poses on the feasibility boundary (margin ~ 0), parallel and zero null-space rows
(parallel or flat bound lines), three mutually parallel rows, per-cable and per-pose bounds,
and a cable whose two bounds coincide.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linprog

from cdpr import Pose, load_example
from cdpr.statics import external_wrench, robot_wrench_matrices
from cdpr.tensions import DEFAULT_TOL, capacity_margin
from cdpr.tensions.margin import margin_two
from cdpr.workspace import PoseGrid

TOL = {"margin": 1e-9, "residual": 1e-9}  # [N], [N, N m]
HIGHS = {"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10}


def _lp_t(W, w, lo, hi):
    """max s s.t. W t + w = 0, lo + s <= t <= hi - s (tension space)."""
    m = W.shape[1]
    c = np.zeros(m + 1)
    c[-1] = -1.0
    A_ub = np.block([[-np.eye(m), np.ones((m, 1))], [np.eye(m), np.ones((m, 1))]])
    res = linprog(c, A_ub=A_ub, b_ub=np.concatenate([-lo, hi]),
                  A_eq=np.hstack([W, np.zeros((W.shape[0], 1))]), b_eq=-w,
                  bounds=[(None, None)] * (m + 1), method="highs", options=HIGHS)
    assert res.status == 0, res.message
    return float(res.x[-1])


def _lp_lambda(tp, N, lo, hi):
    """max s s.t. lo + s <= tp + N lambda <= hi - s (null-space coordinates)."""
    f, r = N.shape
    c = np.zeros(r + 1)
    c[-1] = -1.0
    one = np.ones((f, 1))
    res = linprog(c, A_ub=np.block([[-N, one], [N, one]]),
                  b_ub=np.concatenate([tp - lo, hi - tp]), bounds=[(None, None)] * (r + 1),
                  method="highs", options=HIGHS)
    assert res.status == 0, res.message
    return float(res.x[-1])


def _cogiro_problem(P):
    robot = load_example("cogiro")
    W = robot_wrench_matrices(robot, P, None)
    w = external_wrench(robot, P)
    lo = np.tile([c.tension_min for c in robot.cables], (len(P), 1))
    hi = np.tile([c.tension_max for c in robot.cables], (len(P), 1))
    return W, w, lo, hi


def _check_against_lp(W, w, lo, hi):
    out = capacity_margin(W, w, lo, hi)
    ref = np.array([_lp_t(W[i], w[i], lo[i], hi[i]) for i in range(len(W))])
    assert np.array_equal(out["margin"] >= -DEFAULT_TOL, ref >= -DEFAULT_TOL)
    np.testing.assert_allclose(out["margin"], ref, rtol=0, atol=TOL["margin"])
    t = out["tensions"]
    assert np.abs(np.einsum("nij,nj->ni", W, t) + w).max() <= TOL["residual"]
    np.testing.assert_allclose(np.minimum(t - lo, hi - t).min(axis=1), out["margin"], rtol=0,
                               atol=TOL["margin"])
    return out, ref


def test_cogiro_box_grid_equals_the_lp_on_every_pose():
    robot = load_example("cogiro")
    rot = Pose.from_euler([0, 0, 0], [0.15, 0.1, -0.2]).rotation
    P = np.concatenate([PoseGrid.box(robot, 1.1, bounds=[(-7, 7), (-5, 5), (0.5, 5.5)]).poses(),
                        PoseGrid.box(robot, 1.4, rotation=rot,
                                     bounds=[(-7, 7), (-5, 5), (0.5, 5.5)]).poses()])
    out, ref = _check_against_lp(*_cogiro_problem(P))
    assert 0.1 < np.mean(ref >= 0) < 0.9  # both verdicts exercised
    assert not out["fallback"].all()


def test_cogiro_poses_on_the_feasibility_boundary():
    """Bisection along segments from feasible to infeasible grid poses: margins ~ 0."""
    robot = load_example("cogiro")
    grid = PoseGrid.slice(robot, "z", 2.0, 0.5)
    P = grid.poses()
    mg = capacity_margin(*_cogiro_problem(P))["margin"].reshape(grid.shape[1:3])
    inside = np.argwhere(mg >= 0.0)
    pairs = [(i, j, i + di, j + dj) for i, j in inside for di, dj in ((1, 0), (0, 1))
             if i + di < mg.shape[0] and j + dj < mg.shape[1] and mg[i + di, j + dj] < 0.0]
    assert len(pairs) >= 10
    a = np.array([[grid.x[i], grid.y[j]] for i, j, _, _ in pairs])
    b = np.array([[grid.x[k], grid.y[m]] for _, _, k, m in pairs])
    B = np.repeat(P[:1], len(pairs), axis=0)
    for _ in range(45):  # bisection on the margin's sign
        mid = 0.5 * (a + b)
        B[:, :2] = mid
        ok = capacity_margin(*_cogiro_problem(B))["margin"] >= 0.0
        a[ok], b[~ok] = mid[ok], mid[~ok]
    B[:, :2] = a
    _, ref = _check_against_lp(*_cogiro_problem(B))
    assert np.abs(ref).max() < 1e-6  # on the boundary


def _degenerate_basis(kind: str, rng) -> np.ndarray:
    N = rng.normal(size=(8, 2))
    if kind == "parallel":  # two parallel bound-line pairs (opposite directions)
        N[1] = -2.0 * N[0]
    elif kind == "three_parallel":  # three mutually parallel rows
        N[1], N[2] = 0.5 * N[0], -3.0 * N[0]
    elif kind == "zero_row":  # a cable whose tension does not depend on lambda: flat lines
        N[3] = 0.0
    elif kind == "symmetric":  # rows in +- pairs, as a symmetric robot at a symmetric pose
        N[4:] = N[:4] * np.array([[1.0], [-1.0], [1.0], [-1.0]])
    return np.linalg.qr(N)[0]  # orthonormal columns, same row structure


@pytest.mark.parametrize("kind", ["generic", "parallel", "three_parallel", "zero_row",
                                  "symmetric"])
def test_degenerate_null_spaces_equal_the_lp(kind):
    rng = np.random.default_rng(7)
    n = 60
    N = np.array([_degenerate_basis(kind, rng) for _ in range(n)])
    lo = rng.uniform(0.0, 20.0, (n, 8))
    hi = lo + rng.uniform(5.0, 100.0, (n, 8))
    hi[::5, 2] = lo[::5, 2]  # a cable with coinciding bounds (h_j = 0)
    tp = rng.uniform(-30.0, 150.0, (n, 8))
    margin, t, cert = margin_two(tp, N, lo, hi)
    ref = np.array([_lp_lambda(tp[i], N[i], lo[i], hi[i]) for i in range(n)])
    np.testing.assert_allclose(margin, ref, rtol=0, atol=TOL["margin"])
    assert cert.mean() > 0.5
    # where certified, the tensions are on the solution set and reach the margin
    lam = np.einsum("nfr,nf->nr", N, t - tp)
    assert np.abs(tp + np.einsum("nfr,nr->nf", N, lam) - t)[cert].max() <= 1e-9
    clear = np.minimum(t - lo, hi - t).min(axis=1)
    np.testing.assert_allclose(clear[cert], margin[cert], rtol=0, atol=TOL["margin"])


@pytest.mark.parametrize("kind", ["parallel", "zero_row", "symmetric"])
def test_capacity_margin_certifies_or_falls_back_on_degenerate_robots(kind):
    """W with a prescribed (degenerate) null space: capacity_margin = LP in tension space."""
    rng = np.random.default_rng(11)
    n = 40
    Ns = np.array([_degenerate_basis(kind, rng) for _ in range(n)])
    # rows: an orthonormal basis of the complement of N, scaled (condition number <= 4, so
    # that the reference LP is itself accurate to 1e-9 N)
    Q = np.linalg.qr(np.concatenate([Ns, rng.normal(size=(n, 8, 6))], axis=2))[0][:, :, 2:]
    W = rng.uniform(0.5, 2.0, (n, 6, 1)) * Q.transpose(0, 2, 1) * 10.0
    t_in = rng.uniform(5.0, 60.0, (n, 8))
    # wrenches near the tensions' span: a flat cable's tension is set by w alone, and a
    # computed null-space row is zero only to rounding (1e-12), so margins stay O(10 N) here
    w = -np.einsum("nij,nj->ni", W, t_in) + rng.normal(scale=0.3, size=(n, 6))
    lo, hi = np.full((n, 8), 2.0), np.full((n, 8), 70.0)
    hi[:, 5] = 40.0  # unequal ranges
    _, ref = _check_against_lp(W, w, lo, hi)
    assert 0 < np.sum(ref >= 0) < n


@pytest.mark.parametrize("uniform", [True, False])
@pytest.mark.parametrize("kind", ["parallel", "three_parallel", "zero_row", "symmetric"])
def test_degenerate_null_spaces_with_positive_margins(kind, uniform):
    """Tensions near mid-range (margins > 0), so a triple of parallel rows, which has no vertex
    of its own, must not pass for a candidate below the margin; one range for every cable (the
    CoGiRo case) and per-cable ranges."""
    rng = np.random.default_rng(5)
    n = 60
    N = np.array([_degenerate_basis(kind, rng) for _ in range(n)])
    lo = np.full((n, 8), 10.0) if uniform else rng.uniform(0.0, 20.0, (n, 8))
    hi = lo + (100.0 if uniform else rng.uniform(60.0, 140.0, (n, 8)))
    tp = 0.5 * (lo + hi) + rng.uniform(-15.0, 15.0, (n, 8))
    margin, t, cert = margin_two(tp, N, lo, hi)
    ref = np.array([_lp_lambda(tp[i], N[i], lo[i], hi[i]) for i in range(n)])
    assert np.all(ref > 0)
    np.testing.assert_allclose(margin, ref, rtol=0, atol=TOL["margin"])
    assert cert.any()  # where certified, the tensions reach the margin
    clear = np.minimum(t - lo, hi - t).min(axis=1)
    np.testing.assert_allclose(clear[cert], margin[cert], rtol=0, atol=TOL["margin"])
