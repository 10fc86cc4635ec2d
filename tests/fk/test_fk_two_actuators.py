"""Elasto-geometric forward kinematics of a robot with two compliant actuators: round trips.

Reference: the statics (:func:`cdpr.statics.solve_robot`) at a pose and each actuator's lE gives
every tension and each winch's lB0; the cables' unstretched lengths follow from their elastic
law. The forward kinematics from those lengths must give the pose, tensions and states back.
"""

from __future__ import annotations

import numpy as np
import pytest

from cdpr import InvalidInputError, Pose, load_example, robot_kinematics
from cdpr.fk import elastic_fk
from cdpr.rotations import euler_to_matrix
from cdpr.statics import solve_robot


def test_elastic_round_trip_with_two_actuators():
    robot = load_example("two_actuators")
    rng = np.random.default_rng(5)
    nc = len(robot.cables)
    for _ in range(2):
        pose = Pose(robot.pose.position + rng.uniform(-0.02, 0.02, 3),
                    np.asarray(euler_to_matrix(rng.uniform(-0.02, 0.02, 3)), dtype=float))
        lE = {"left": float(rng.uniform(0.13, 0.19)), "right": float(rng.uniform(0.13, 0.19))}
        eq = solve_robot(robot, pose, lE=lE, objective="reference")
        t = np.array(eq.tensions[:nc])
        t = t - np.linalg.pinv(eq.W[:, :nc]) @ (eq.W @ eq.tensions + eq.w)  # exact balance
        L0 = robot_kinematics(robot, pose).lengths / (1 + t / np.array([c.EA for c in robot.cables]))
        lB0 = {a.name: float(s.lB0) for a, s in zip(robot.actuators, eq.actuators, strict=True)}
        fk = elastic_fk(robot, L0, lB0)
        assert np.abs(fk.pose.position - pose.position).max() < 1e-10
        assert np.abs(fk.pose.rotation - pose.rotation).max() < 1e-10
        np.testing.assert_allclose(fk.tensions, t, atol=1e-7)
        assert fk.actuator.shape == (14,)
        for j, s in enumerate(eq.actuators):  # each actuator's state, in model order
            x = fk.actuator[7 * j:7 * j + 7]
            np.testing.assert_allclose(x[0:3], np.ravel(s.C), atol=1e-9)
            assert x[3] == pytest.approx(lE[robot.actuators[j].name], abs=1e-9)
            assert x[4] == pytest.approx(float(s.tension_B), abs=1e-7)
        # the sequence form in model order is the same
        fk2 = elastic_fk(robot, L0, [lB0["left"], lB0["right"]])
        np.testing.assert_allclose(fk2.pose.position, fk.pose.position, atol=1e-12)


def test_elastic_lB0_per_actuator_errors():
    robot = load_example("two_actuators")
    L = robot_kinematics(robot).lengths
    with pytest.raises(InvalidInputError, match="lB0"):
        elastic_fk(robot, L)
    with pytest.raises(InvalidInputError, match="one per actuator"):
        elastic_fk(robot, L, [0.5, 0.5, 0.5])
    with pytest.raises(InvalidInputError, match="unknown actuator"):
        elastic_fk(robot, L, {"left": 0.5, "middle": 0.5})
