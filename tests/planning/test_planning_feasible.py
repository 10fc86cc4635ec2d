"""Planning with EE1 moving: the optimal planner keeps the whole robot tension-feasible."""

from __future__ import annotations

import numpy as np
import pytest

import cdpr
from cdpr.actuator import ActuatorSolver
from cdpr.planning import LEProfile, plan_optimal
from cdpr.planning.optimal import IPOPT_OK, TRACK_TOL
from cdpr.statics import (
    actuator_wrench,
    balance_function,
    external_wrench,
    robot_wrench_matrices,
    solve_robot,
)

N = 30


@pytest.fixture(scope="module")
def setting():
    robot = cdpr.load_example("eight_cable")
    p0, p1 = np.array([0.45, 0.40, 0.6]), np.array([0.57, 0.33, 0.6])
    poses = [cdpr.Pose.from_euler(p0 + (p1 - p0) * k / (N - 1)) for k in range(N)]
    profile = LEProfile(np.linspace(0.0, 3.0, N), np.full(N, 0.20))
    return robot, ActuatorSolver(robot), poses, profile


def test_symbolic_balance_equals_the_numpy_wrenches():
    robot = cdpr.load_example("eight_cable")
    pose = cdpr.Pose.from_euler([0.37, 0.43, 0.61], [0.05, -0.04, 0.1])
    eq = solve_robot(robot, pose, lE=0.21)
    s = eq.state
    x = np.r_[s.C, s.lE, s.tension_B, s.tension_D, s.lA]
    t = np.linspace(2.0, 9.0, 7)  # arbitrary tensions: the two forms must agree for any t
    W = robot_wrench_matrices(robot, [pose], s.C[None, :])[0]
    w = external_wrench(robot, [pose])[0] + actuator_wrench(robot, [pose], s)[0]
    numpy_form = W @ np.r_[t, s.tension_A] + w
    symbolic = np.asarray(balance_function(robot)(x, pose.as_vector(), t)).ravel()
    np.testing.assert_allclose(symbolic, numpy_form, atol=1e-12)


def test_tracking_plan_is_flagged_then_kept_feasible(setting):
    robot, solver, poses, profile = setting
    free = plan_optimal(solver, "track", profile=profile, samples=N, poses=poses, robot=robot)
    assert np.sum(~free.robot_feasible) > 0  # holding lE = 0.2 m is infeasible near the end
    kept = plan_optimal(solver, "track", profile=profile, samples=N, poses=poses, robot=robot,
                        keep_feasible=True, margin=0.5)
    assert kept.robot_feasible.all() and kept.status in IPOPT_OK
    # EE2 has to leave the reference to keep the cables within bounds: the plan is feasible but
    # does not track, so it is not a success, and the tracking error says by how much
    assert not kept.success
    assert kept.violations["tracking"] == pytest.approx(np.max(np.abs(kept.lE - 0.20)), abs=1e-15)
    assert kept.violations["tracking"] > TRACK_TOL
    np.testing.assert_allclose(kept.cable_margin, np.min(np.minimum(
        kept.cable_tensions - [c.tension_min for c in robot.cables],
        [c.tension_max for c in robot.cables] - kept.cable_tensions), axis=1), atol=1e-12)
    assert np.min(kept.cable_margin) >= 0.5 - 1e-6
    assert np.min(kept.robot_margin) >= 0.5 - 1e-6  # the requested clearance, checked apart
    assert kept.lE[-1] > 0.21  # EE2 had to move to keep the cables within bounds
    # the planned cable tensions balance EE1 with the planned actuator state
    back = solver.trajectory(kept.lB0, poses=poses)
    np.testing.assert_allclose(back.lE, kept.lE, atol=1e-6)
    lo = np.array([c.tension_min for c in robot.cables])
    hi = np.array([c.tension_max for c in robot.cables])
    assert np.all(kept.cable_tensions >= lo + 0.5 - 1e-6)
    assert np.all(kept.cable_tensions <= hi - 0.5 + 1e-6)
    P = np.array([p.as_vector() for p in poses])
    W = robot_wrench_matrices(robot, P, back.C)
    w = external_wrench(robot, P) + actuator_wrench(robot, P, back)
    t = np.column_stack([kept.cable_tensions, back.tension_A])
    residual = np.einsum("nij,nj->ni", W, t) + w
    assert np.max(np.abs(residual)) < 1e-6


def test_keep_feasible_needs_a_robot(setting):
    _, solver, poses, profile = setting
    with pytest.raises(cdpr.InvalidInputError, match="keep_feasible"):
        plan_optimal(solver, "track", profile=profile, samples=N, poses=poses,
                     keep_feasible=True)
