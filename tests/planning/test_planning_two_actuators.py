"""Planning on a robot with two compliant actuators: every actuator's wrench in the feasibility.

Reference: an independent :func:`cdpr.statics.solve_robot` per sample (its own inverse solves and
QP distribution) with the planned actuator at the sample's lE and the other at its held lE.
"""

from __future__ import annotations

import numpy as np
import pytest

from cdpr.actuator import ActuatorSolver
from cdpr.errors import InvalidInputError
from cdpr.io import load_example
from cdpr.planning import plan_optimal, robot_feasibility
from cdpr.statics import actuator_wrench, external_wrench, robot_wrench_matrices, solve_robot


@pytest.fixture(scope="module")
def robot():
    return load_example("two_actuators")


@pytest.fixture(scope="module")
def samples(robot):
    lE = np.array([0.06, 0.1, 0.16, 0.22])
    P = np.tile(robot.pose.as_vector(), (lE.size, 1))
    left = ActuatorSolver(robot, "left").batch(lE, mode="inverse", poses=P)
    right = ActuatorSolver(robot, "right").batch(lE[::-1], mode="inverse", poses=P)
    return lE, P, left, right


def test_one_planned_while_the_other_holds(robot, samples):
    lE, P, left, _ = samples
    feas, margin = robot_feasibility(robot, P, left, "left", hold=0.15)
    assert feas.any() and not feas.all()
    for k, v in enumerate(lE):
        ref = solve_robot(robot, lE={"left": v, "right": 0.15})
        assert feas[k] == ref.feasible
        assert margin[k] == pytest.approx(ref.margin, abs=1e-6)
    # holding by name is the same
    f2, m2 = robot_feasibility(robot, P, left, "left", hold={"right": 0.15})
    assert np.array_equal(f2, feas) and np.allclose(m2, margin)


def test_both_planned_together(robot, samples):
    lE, P, left, right = samples
    feas, margin = robot_feasibility(robot, P, {"left": left, "right": right})
    for k, (a, b) in enumerate(zip(lE, lE[::-1], strict=True)):
        ref = solve_robot(robot, lE={"left": a, "right": b})
        assert feas[k] == ref.feasible
        assert margin[k] == pytest.approx(ref.margin, abs=1e-6)


def test_feasibility_errors(robot, samples):
    _, P, left, right = samples
    with pytest.raises(InvalidInputError, match="hold"):
        robot_feasibility(robot, P, left, "left")  # "right" not planned, no hold
    with pytest.raises(InvalidInputError, match="hold"):
        robot_feasibility(robot, P, {"left": left, "right": right}, hold=0.1)
    with pytest.raises(InvalidInputError, match="unknown"):
        robot_feasibility(robot, P, {"left": left, "middle": right})
    with pytest.raises(InvalidInputError, match="unknown actuator"):
        robot_feasibility(robot, P, left, "left", hold={"middle": 0.15})
    with pytest.raises(InvalidInputError, match="actuator"):
        robot_feasibility(robot, P, left, hold=0.15)  # which one was planned?


def test_plan_with_the_other_actuator_held(robot):
    solver = ActuatorSolver(robot, "left")
    plan = plan_optimal(solver, "smooth", lE_from=0.12, lE_to=0.2, duration=4.0, samples=5,
                        robot=robot, hold=0.15)
    assert plan.success
    for k, v in enumerate(plan.lE):
        ref = solve_robot(robot, lE={"left": float(v), "right": 0.15})
        assert plan.robot_feasible[k] == ref.feasible
        assert plan.robot_margin[k] == pytest.approx(ref.margin, abs=1e-6)
    with pytest.raises(InvalidInputError, match="hold"):
        plan_optimal(solver, "smooth", lE_from=0.12, lE_to=0.2, duration=4.0, samples=5,
                     robot=robot)


def test_kept_feasible_with_the_other_actuator_held(robot):
    # keep_feasible with two actuators: the planned cable tensions must balance EE1 with the
    # planned actuator's state AND the held one's (an independent numpy balance, the held
    # actuator solved here by its own solver), within the bounds less the clearance
    solver = ActuatorSolver(robot, "left")
    margin = 30.0  # [N] kept from every ordinary cable bound (the bounds are 1-95 N)
    plan = plan_optimal(solver, "smooth", lE_from=0.12, lE_to=0.2, duration=4.0, samples=6,
                        robot=robot, hold=0.15, keep_feasible=True, margin=margin)
    assert plan.success and plan.robot_feasible.all()
    lo = np.array([c.tension_min for c in robot.cables])
    hi = np.array([c.tension_max for c in robot.cables])
    T = plan.cable_tensions
    assert np.all(T >= lo + margin - 1e-6) and np.all(T <= hi - margin + 1e-6)
    assert np.min(plan.cable_margin) >= margin - 1e-6
    P = np.tile(robot.pose.as_vector(), (plan.lE.size, 1))
    left = solver.batch(plan.lB0, mode="predict", poses=P)
    right = ActuatorSolver(robot, "right").batch(np.full(plan.lE.size, 0.15), mode="inverse",
                                                 poses=P)
    assert np.all(left.valid) and np.all(right.valid)
    np.testing.assert_allclose(left.lE, plan.lE, atol=1e-9)
    W = robot_wrench_matrices(robot, P, [np.asarray(left.C), np.asarray(right.C)])
    w = (external_wrench(robot, P) + actuator_wrench(robot, P, left, "left")
         + actuator_wrench(robot, P, right, "right"))
    t = np.column_stack([T, left.tension_A, right.tension_A])
    assert np.max(np.abs(np.einsum("nij,nj->ni", W, t) + w)) < 1e-6
    # without the held actuator's wrench the same tensions would not balance EE1
    w_alone = external_wrench(robot, P) + actuator_wrench(robot, P, left, "left")
    assert np.max(np.abs(np.einsum("nij,nj->ni", W[..., :-1], t[:, :-1]) + w_alone)) > 1.0
    with pytest.raises(InvalidInputError, match="hold"):
        plan_optimal(solver, "smooth", lE_from=0.12, lE_to=0.2, duration=4.0, samples=5,
                     robot=robot, keep_feasible=True)
    with pytest.raises(InvalidInputError, match="hold"):  # right cannot hold lE = 0.02 m
        plan_optimal(solver, "smooth", lE_from=0.12, lE_to=0.2, duration=4.0, samples=5,
                     robot=robot, hold=0.02, keep_feasible=True)
