"""Wrench sets and wrench closure (issue 15, part 2) against per-pose scipy LPs written here.

- ``wrench_feasible``: each (pose, vertex) pair is re-decided by a plain feasibility LP
  (``W t = -(w + v)``, bounds) in HiGHS; invariants: a set of one point 0 is today's
  feasibility (the exact segment / the map), growing the box only removes poses.
- ``wrench_closure``: an independent LP (``max s``, ``W t = 0``, ``t_j >= s``, ``sum t = 1``)
  plus the rank; a suspended robot (CoGiRo) is never in closure, a 6-cable one never either.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linprog

from cdpr import Cable, InvalidInputError, Platform, Pose, Robot, load_example
from cdpr.statics import external_wrench, robot_wrench_matrices
from cdpr.tensions import (
    box_wrench_set,
    feasible_segment,
    polytope_wrench_set,
    wrench_closure,
    wrench_feasible,
)
from cdpr.workspace import PoseGrid, compute_map


def _lp_feasible(W, b, lo, hi):
    """Is there t in [lo, hi] with W t = b? (HiGHS, status 0 feasible, 2 infeasible)."""
    res = linprog(np.zeros(W.shape[1]), A_eq=W, b_eq=b, bounds=list(zip(lo, hi, strict=True)),
                  method="highs")
    assert res.status in (0, 2)
    return res.status == 0


def _lp_closed(W):
    """Positive spanning by an LP independent of capacity_margin: rank d and max s > 0."""
    d, m = W.shape
    if np.linalg.matrix_rank(W) < d:
        return False
    c = np.zeros(m + 1)
    c[-1] = -1.0
    A_ub = np.hstack([-np.eye(m), np.ones((m, 1))])  # s - t_j <= 0
    A_eq = np.vstack([np.hstack([W, np.zeros((d, 1))]), np.r_[np.ones(m), 0.0][None]])
    res = linprog(c, A_ub=A_ub, b_ub=np.zeros(m), A_eq=A_eq, b_eq=np.r_[np.zeros(d), 1.0],
                  bounds=[(None, None)] * m + [(None, 1.0)], method="highs")
    assert res.status == 0
    return -res.fun > 1e-7


def fully_constrained(tmax=300.0):
    """A fully constrained 8-cable robot: anchors at a 2 m cube's corners, x-swapped attachments."""
    cables = []
    for i, (sx, sy, sz) in enumerate([(1, 1, 1), (-1, 1, 1), (-1, -1, 1), (1, -1, 1),
                                      (1, 1, -1), (-1, 1, -1), (-1, -1, -1), (1, -1, -1)]):
        cables.append(Cable(f"c{i}", [sx * 1.0, sy * 1.0, sz * 1.0],
                            [-sx * 0.1, sy * 0.1, sz * 0.05], tension_min=5.0,
                            tension_max=tmax))
    return Robot("cube8", cables, Platform(2.0, [0, 0, 0], [0.01, 0.01, 0.01],
                                           Pose.from_euler([0, 0, 0])))


@pytest.fixture(scope="module")
def cube_poses():
    rng = np.random.default_rng(3)
    poses = [Pose.from_euler(rng.uniform(-0.6, 0.6, 3), rng.uniform(-0.3, 0.3, 3))
             for _ in range(40)]
    robot = fully_constrained()
    W = robot_wrench_matrices(robot, poses)
    w = external_wrench(robot, poses)
    return robot, W, w


def test_box_vertices():
    V = box_wrench_set(force=10.0)
    assert V.shape == (8, 6) and np.all(np.abs(V[:, :3]) == 10.0) and np.all(V[:, 3:] == 0)
    assert len({tuple(v) for v in V}) == 8
    V = box_wrench_set(force=[1.0, 0.0, 2.0], moment=0.5)
    assert V.shape == (32, 6)
    assert box_wrench_set().shape == (1, 6)
    with pytest.raises(InvalidInputError, match="force"):
        box_wrench_set(force=-1.0)
    with pytest.raises(InvalidInputError, match="wrench_set"):
        polytope_wrench_set(np.zeros((2, 5)), 6)


def test_wrench_feasible_against_per_vertex_lp(cube_poses):
    robot, W, w = cube_poses
    lo = np.array([c.tension_min for c in robot.cables])
    hi = np.array([c.tension_max for c in robot.cables])
    V = box_wrench_set(force=40.0, moment=4.0)
    out = wrench_feasible(W, w, lo, hi, V)
    expect = [all(_lp_feasible(W[i], -(w[i] + v), lo, hi) for v in V) for i in range(len(W))]
    assert out["feasible"].tolist() == expect
    assert 0 < sum(expect) < len(expect)  # both answers occur
    assert np.all(out["margin"][out["feasible"]] >= -1e-7)
    # a random polytope (convex hull of 5 wrenches): the same LP at its vertices
    rng = np.random.default_rng(0)
    P = rng.normal(scale=[30, 30, 30, 3, 3, 3], size=(5, 6))
    out = wrench_feasible(W, w, lo, hi, P)
    expect = [all(_lp_feasible(W[i], -(w[i] + v), lo, hi) for v in P) for i in range(len(W))]
    assert out["feasible"].tolist() == expect
    # the margin at the worst vertex is the margin of that vertex alone
    i = int(np.flatnonzero(np.isfinite(out["margin"]))[0])
    j = int(out["worst_vertex"][i])
    alone = wrench_feasible(W[i], w[i] + P[j], lo, hi)
    assert abs(float(alone["margin"]) - out["margin"][i]) < 1e-9


def test_interior_points_do_not_change_the_answer(cube_poses):
    robot, W, w = cube_poses
    lo = np.array([c.tension_min for c in robot.cables])
    hi = np.array([c.tension_max for c in robot.cables])
    V = box_wrench_set(force=40.0)
    more = np.vstack([V, 0.3 * V[:3], np.zeros((1, 6))])
    a, b = wrench_feasible(W, w, lo, hi, V), wrench_feasible(W, w, lo, hi, more)
    assert a["feasible"].tolist() == b["feasible"].tolist()
    assert np.allclose(a["margin"], b["margin"], atol=1e-9, equal_nan=True)


def test_growing_the_box_only_removes_poses(cube_poses):
    robot, W, w = cube_poses
    lo = np.array([c.tension_min for c in robot.cables])
    hi = np.array([c.tension_max for c in robot.cables])
    prev = None
    for f in (0.0, 10.0, 30.0, 60.0, 120.0):
        out = wrench_feasible(W, w, lo, hi, box_wrench_set(force=f, moment=f / 10))
        if prev is not None:
            assert not np.any(out["feasible"] & ~prev["feasible"])
            assert np.all(out["margin"] <= prev["margin"] + 1e-9)
        prev = out
    assert not prev["feasible"].all()


def test_one_point_set_is_todays_feasibility():
    robot = load_example("cogiro")
    grid = PoseGrid.slice(robot, "z", 2.0, 1.5)
    P = grid.poses()
    W, w = robot_wrench_matrices(robot, P), external_wrench(robot, P)
    lo = np.array([c.tension_min for c in robot.cables])
    hi = np.array([c.tension_max for c in robot.cables])
    out = wrench_feasible(W, w, lo, hi)
    ref = compute_map(robot, grid, progress=False)
    assert out["feasible"].tolist() == ref.feasible.ravel().tolist()
    assert np.allclose(out["margin"], ref.margin.ravel(), atol=1e-9)
    assert wrench_feasible(W, w, lo, hi, np.zeros((1, 6)))["feasible"].tolist() == \
        out["feasible"].tolist()
    # and with one redundancy left (a cable fixed), the exact segment decides the same
    seg = feasible_segment(W, w, lo, hi, fixed=([0], [400.0]))
    out1 = wrench_feasible(W, w, lo, hi, fixed=([0], [400.0]))
    assert out1["feasible"].tolist() == seg.feasible.tolist()
    assert np.allclose(out1["margin"], seg.margin, atol=1e-7)


def test_wrench_closure_against_lp(cube_poses):
    _, W, _ = cube_poses
    out = wrench_closure(W)
    expect = [_lp_closed(Wi) for Wi in W]
    assert out["closed"].tolist() == expect
    assert any(expect)
    # suspended CoGiRo: every cable pulls upwards, no positive combination balances
    robot = load_example("cogiro")
    Pc = PoseGrid.slice(robot, "z", 2.0, 2.0).poses()
    Wc = robot_wrench_matrices(robot, Pc)
    oc = wrench_closure(Wc)
    assert not oc["closed"].any() and [_lp_closed(Wi) for Wi in Wc] == [False] * len(Wc)
    # six cables can never positively span 6-D (m >= d + 1 is needed)
    assert not wrench_closure(W[:, :, :6])["closed"].any()
    # planar: four cables to a point at the corners of a square (rows fx, fy)
    u = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]], float).T / np.sqrt(2)
    single = wrench_closure(u)
    assert bool(single["closed"]) and int(single["rank"]) == 2
    assert abs(float(single["closure_margin"]) - 0.5) < 1e-9  # t = 1/2 each
    assert not bool(wrench_closure(u[:, :3])["closed"])


def test_wrench_closure_equals_unbounded_feasibility(cube_poses):
    """Closure <=> any wrench is feasible with large enough tensions (a second invariant)."""
    robot, W, w = cube_poses
    lo = np.zeros(robot.m)
    hi = np.full(robot.m, 1e7)
    V = box_wrench_set(force=1e3, moment=1e2)
    big = wrench_feasible(W, w, lo, hi, V)
    closed = wrench_closure(W)["closed"]
    assert np.all(big["feasible"][closed])
