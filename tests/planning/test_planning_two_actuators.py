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
from cdpr.statics import solve_robot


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
    with pytest.raises(InvalidInputError, match="keep_feasible"):
        plan_optimal(solver, "smooth", lE_from=0.12, lE_to=0.2, duration=4.0, samples=5,
                     robot=robot, hold=0.15, keep_feasible=True)
