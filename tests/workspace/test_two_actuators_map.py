"""Maps, criteria and hulls of a robot with two compliant actuators (the two_actuators example).

References: an independent per-pose :func:`cdpr.statics.solve_robot` (its own actuator solves
and QP distribution) at every pose of a small grid, and the robot's mirror symmetry about
x = 0.36 m (both actuators at the same lE: the map and the hull are mirror images).
"""

from __future__ import annotations

import numpy as np
import pytest

from cdpr.errors import InvalidInputError
from cdpr.io import load_example
from cdpr.pose import Pose
from cdpr.statics import solve_robot
from cdpr.workspace import PoseGrid, WrenchFeasible, compute_map, robot_hull

X0 = 0.36  # the mirror plane x = X0


@pytest.fixture(scope="module")
def robot():
    return load_example("two_actuators")


LE = {"left": 0.12, "right": 0.18}


def _grid(n=3):
    # 6 poses: feasible ones, cable bounds and an actuator's spring range (checked below)
    xs = X0 + np.array([-0.2, 0.05, 0.22]) if n == 3 else X0 + np.array([-0.1, 0.1])
    return PoseGrid(xs, np.array([0.25, 0.8]), np.array([0.5]), np.eye(3))


@pytest.fixture(scope="module")
def reference(robot):
    """solve_robot at every pose of the 3 x 2 grid, at LE."""
    return _reference(robot, _grid().poses(), LE)


def _reference(robot, P, lE):
    out = []
    for p in P:
        pose = Pose(p[:3], p[3:].reshape(3, 3).T)
        try:
            out.append(solve_robot(robot, pose, lE=lE))
        except Exception as err:  # unreachable lE: infeasible, no state
            out.append(err)
    return out


def test_map_equals_per_pose_solve_robot(robot, reference):
    grid = _grid()
    mp = compute_map(robot, grid, lE=LE)
    P = grid.poses()
    ref = reference
    feas = mp.feasible.ravel()
    act = mp.limit_actuator.ravel()
    names = [a.name for a in robot.actuators]
    assert 0 < feas.sum() < len(P)  # the grid crosses the boundary
    assert (act >= 0).any()  # and an actuator fails somewhere
    for i, r in enumerate(ref):
        if isinstance(r, Exception):
            assert not feas[i]
            continue
        if abs(r.margin) < 1e-6:  # on the boundary: either answer
            continue
        assert feas[i] == r.feasible, (i, r.reason)
        actuator_failed = [nm for nm in names if f"actuator {nm!r}" in r.reason]
        if actuator_failed:  # the map names the first actuator that failed
            assert act[i] >= 0 and names[act[i]] == actuator_failed[0]
        else:
            assert act[i] == -1


def test_map_sweep_of_one_actuator_while_the_other_holds(robot):
    grid = PoseGrid(np.array([X0 - 0.1, X0 + 0.1]), np.array([0.447]), np.array([0.622]),
                    np.eye(3))
    sweep = [0.06, 0.2]
    mp = compute_map(robot, grid, lE={"left": sweep, "right": 0.15})
    assert mp.settings.lE == tuple(sweep)
    assert mp.settings.lE_table == tuple((v, 0.15) for v in sweep)
    assert mp.lB0_k.shape == (*grid.shape, 2, 2)
    P = grid.poses()
    for k, v in enumerate(sweep):
        ref = _reference(robot, P, {"left": v, "right": 0.15})
        for i, r in enumerate(ref):
            got = bool(mp.feasible_k.reshape(len(P), 2)[i, k])
            if isinstance(r, Exception):
                assert not got
            elif abs(r.margin) > 1e-6:
                assert got == r.feasible
                lB0 = mp.lB0_k.reshape(len(P), 2, 2)[i, k]
                assert np.allclose(lB0, [float(s.lB0) for s in r.actuators], atol=1e-8)


def test_mirror_image_gives_a_symmetric_map(robot):
    # both actuators at the same lE: the robot is its own mirror image through x = X0
    grid = PoseGrid(X0 + np.linspace(-0.3, 0.3, 7), np.linspace(0.1, 0.85, 4),
                    np.array([0.35, 0.6]), np.eye(3))
    mp = compute_map(robot, grid, lE=0.15)
    f, m = mp.feasible[0], mp.margin[0]  # (nx, ny, nz)
    assert 0 < f.mean() < 1
    sure = np.abs(m) > 1e-6
    assert np.array_equal(f[sure], f[::-1][sure])
    assert np.allclose(m, m[::-1], atol=1e-8, equal_nan=True)
    # the mirror maps actuator 0's failures onto actuator 1's
    a = mp.limit_actuator[0]
    assert np.array_equal(np.where(a >= 0, 1 - a, -1), a[::-1])
    counts = mp.reason_counts(by_cable=True)
    left = {k.split(": ", 1)[1]: v for k, v in counts.items() if k.startswith("actuator 0 'left'")}
    right = {k.split(": ", 1)[1]: v for k, v in counts.items()
             if k.startswith("actuator 1 'right'")}
    assert left == right


def test_criterion_and_hull_with_both_actuators(robot, reference):
    grid = _grid()
    P = grid.poses()
    crit = WrenchFeasible(lE=[LE["left"], LE["right"]]).evaluate(robot, P)  # model order
    ref = reference
    for i, r in enumerate(ref):
        if isinstance(r, Exception):
            assert not crit[i]
        elif abs(r.margin) > 1e-6:
            assert crit[i] == r.feasible
    # a map with the criterion (filled with the map's lE) agrees with the map alone
    mp = compute_map(robot, grid, lE=LE, criteria=[WrenchFeasible()])
    assert np.array_equal(mp.feasible.ravel(), crit)
    # the hull at the same lE for both is symmetric: mirrored rays have the same radius
    h = robot_hull(robot, [X0, 0.447, 0.622], lE=0.15, depth=2, tol=1e-3, length=0.6)
    D = h.directions
    mirror = np.array([np.argmin(np.linalg.norm(D - d * [-1, 1, 1], axis=1)) for d in D])
    assert np.allclose(D[mirror], D * [-1, 1, 1], atol=1e-12)
    assert np.allclose(h.radius, h.radius[mirror], atol=1e-9)
    assert abs(h.centroid[0] - X0) < 1e-6


def test_lE_per_actuator_errors(robot):
    grid = _grid(2)
    with pytest.raises(InvalidInputError, match="one per actuator"):
        compute_map(robot, grid, lE=[0.1, 0.12, 0.14])  # three values, two actuators
    with pytest.raises(InvalidInputError, match="unknown actuator"):
        compute_map(robot, grid, lE={"left": 0.1, "middle": 0.12})
    with pytest.raises(InvalidInputError, match="keys"):
        compute_map(robot, grid, lE={"left": 0.1})  # "right" missing
    with pytest.raises(InvalidInputError, match="share the same lE samples"):
        compute_map(robot, grid, lE={"left": [0.1, 0.12], "right": [0.1, 0.14]})
    with pytest.raises(InvalidInputError, match="lE"):
        compute_map(robot, grid, lE={"left": [np.nan], "right": 0.1})
    with pytest.raises(InvalidInputError, match="lE"):
        compute_map(robot, grid)  # actuators but no lE
    with pytest.raises(InvalidInputError, match="lE"):
        WrenchFeasible().evaluate(robot, grid.poses())
    with pytest.raises(InvalidInputError, match="one per actuator"):
        solve_robot(robot, lE=[0.1])
