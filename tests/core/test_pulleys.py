"""Swivel pulleys: hand-derived wraps, invariants, and zero radius = the point model, bit for bit."""

import dataclasses

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from cdpr import Cable, InvalidInputError, Pose, SingularGeometryError, load_example
from cdpr.actuator import ActuatorModel, ActuatorSolver
from cdpr.io import dumps, loads
from cdpr.kinematics import cable_kinematics, pulley_exit, robot_kinematics
from cdpr.statics import robot_wrench_matrices, solve_robot

R = 0.1


@pytest.mark.parametrize(
    ("point", "exit_", "beta"),
    [
        # the cable comes down the axis, wraps a quarter turn and leaves horizontally at the bottom
        ((R + 1.0, 0.0, -R), (R, 0.0, -R), np.pi / 2),
        # half a turn: it leaves upwards at the far side of the pulley
        ((2 * R, 0.0, 1.0), (2 * R, 0.0, 0.0), np.pi),
        # a point on the swivel axis itself: no pulley plane
        ((0.0, 0.0, -1.0), None, None),
    ],
)
def test_hand_derived_wraps(point, exit_, beta):
    anchor, axis = np.zeros(3), np.array([0.0, 0.0, 1.0])
    if exit_ is None:  # point on the axis itself: the pulley's plane is undetermined
        with pytest.raises(SingularGeometryError):
            pulley_exit(anchor, axis, R, np.array(point))
        return
    P, wrapped, free = pulley_exit(anchor, axis, R, np.array(point))
    np.testing.assert_allclose(P, exit_, atol=1e-15)
    assert wrapped == pytest.approx(R * beta, abs=1e-15)
    assert free == pytest.approx(np.linalg.norm(np.array(point) - exit_), abs=1e-15)


def test_rigid_motion_invariance_tangency_and_gradient():
    rng = np.random.default_rng(0)
    anchor, axis = np.zeros(3), np.array([0.0, 0.0, 1.0])
    for _ in range(20):
        pt = rng.uniform(-2, 2, 3)
        pt[:2] += np.sign(pt[:2]) * 0.3  # off the axis
        P, wrapped, free = pulley_exit(anchor, axis, R, pt)
        # the free cable is tangent to the pulley at P: (P - M) . (pt - P) = 0, |P - M| = r
        h = pt - (pt @ axis) * axis
        M = anchor + R * h / np.linalg.norm(h)
        assert abs((P - M) @ (pt - P)) < 1e-12 and np.linalg.norm(P - M) == pytest.approx(R)
        # the length's gradient in the free end is the unit vector from the exit (finite diff.)
        u = (pt - P) / free
        eps = 1e-6
        grad = [(sum(pulley_exit(anchor, axis, R, pt + eps * e)[1:])
                 - sum(pulley_exit(anchor, axis, R, pt - eps * e)[1:])) / (2 * eps)
                for e in np.eye(3)]
        np.testing.assert_allclose(grad, u, atol=1e-8)
        # a rigid motion of everything moves the exit with it and keeps the lengths
        Q, t = Rotation.random(random_state=rng).as_matrix(), rng.uniform(-1, 1, 3)
        P2, w2, f2 = pulley_exit(Q @ anchor + t, Q @ axis, R, Q @ pt + t)
        np.testing.assert_allclose(P2, Q @ P + t, atol=1e-12)
        assert (w2, f2) == pytest.approx((wrapped, free), abs=1e-12)


def test_symbolic_equals_numeric():
    import casadi as ca

    x = ca.SX.sym("x", 3)
    f = ca.Function("f", [x], list(pulley_exit(ca.DM([0.1, 0.2, 1.0]), ca.DM([0, 0, 1.0]), R, x)))
    pt = np.array([1.0, -0.5, 0.2])
    num = pulley_exit(np.array([0.1, 0.2, 1.0]), np.array([0, 0, 1.0]), R, pt)
    for a, b in zip(f(pt), num, strict=True):
        np.testing.assert_allclose(np.ravel(np.asarray(a)), np.ravel(b), atol=1e-15)


def _with_pulleys(robot, radius, axis=(0.0, 0.0, 1.0), actuator=True):
    cables = tuple(dataclasses.replace(c, pulley_radius=radius, pulley_axis=axis)
                   for c in robot.cables)
    acts = tuple(dataclasses.replace(a, pulley_radius=radius, pulley_axis=axis) if actuator else a
                 for a in robot.actuators)
    return dataclasses.replace(robot, cables=cables, actuators=acts)


def test_zero_radius_is_the_point_model_bit_for_bit():
    robot = load_example("eight_cable")
    zero = _with_pulleys(robot, 0.0)
    pose = Pose.from_euler(robot.pose.position + np.array([0.01, 0.0, -0.02]), [0.03, -0.02, 0.01])
    k0, k1 = robot_kinematics(robot, pose), robot_kinematics(zero, pose)
    for f in ("lengths", "unit_vectors", "moment_arms", "W", "exits"):
        assert np.array_equal(getattr(k0, f), getattr(k1, f)), f
    C = np.array([[0.25, 0.5, 0.63]])
    P = pose.as_vector()[None, :]
    assert np.array_equal(robot_wrench_matrices(robot, P, C), robot_wrench_matrices(zero, P, C))
    w = np.array([0.25, 0.5, 0.63, 0.2, 15.0, 4.0, 0.15, 0.58])
    r0 = np.asarray(ActuatorModel(robot).residual(w, pose.as_vector()))
    r1 = np.asarray(ActuatorModel(zero).residual(w, pose.as_vector()))
    assert np.array_equal(r0, r1)
    # and a real pulley switched off (pulleys=False) is the point model too
    on = _with_pulleys(robot, 0.02)
    off = robot_kinematics(on, pose, pulleys=False)
    assert np.array_equal(off.lengths, k0.lengths) and np.array_equal(off.W, k0.W)


def test_pulley_in_the_robot_kinematics_and_statics():
    robot = load_example("eight_cable")
    on = _with_pulleys(robot, 0.02, actuator=False)
    pose = robot.pose
    kin = robot_kinematics(on, pose)
    for i, c in enumerate(on.cables):
        b = pose.to_frame(c.attachment)
        P, wrapped, free = pulley_exit(c.anchor, c.pulley_axis, 0.02, b)
        assert kin.lengths[i] == pytest.approx(wrapped + free, abs=1e-14)
        np.testing.assert_allclose(kin.exits[i], P, atol=1e-15)
        np.testing.assert_allclose(kin.unit_vectors[i], (P - b) / free, atol=1e-14)
    C = np.array([[0.25, 0.5, 0.63]])
    W = robot_wrench_matrices(on, pose.as_vector()[None, :], C)[0]
    np.testing.assert_allclose(W[:, :7], kin.W, atol=1e-14)
    # the lengths move off the point model by O(r): about r * wrap angle
    k0 = robot_kinematics(robot, pose)
    assert np.all(np.abs(kin.lengths - k0.lengths) < 0.02 * 2 * np.pi)
    eq = solve_robot(on, lE=0.2)
    assert eq.cable(on.cables[0].name).length == pytest.approx(kin.lengths[0], abs=1e-14)


def test_the_papers_5mm_pulley_at_B():
    robot = load_example("sensors2018")
    on = robot.replace_actuator(pulley_radius=0.005, pulley_axis=(0.0, 0.0, 1.0))
    a = on.actuator()
    res = ActuatorSolver(on).predict(0.65)
    C = np.ravel(res.C)
    P, wrapped, free = pulley_exit(a.B, a.pulley_axis, 0.005, C)
    # the winch cable's elastic law holds for its whole length, arc on the pulley included
    assert wrapped + free == pytest.approx(0.65 * (1 + float(res.tension_B) / a.EA_B), abs=1e-9)
    # node C balances the pull towards the exit point (not towards B)
    A = on.pose.to_frame(a.A)
    D = on.pose.to_frame(a.E) + float(res.lE) * (on.pose.rotation @ a.rod_axis)
    tA = a.tension_A(float(res.lA))
    f = (float(res.tension_B) * (P - C) / free + tA * (A - C) / np.linalg.norm(A - C)
         + float(res.tension_D) * (D - C) / np.linalg.norm(D - C))
    assert np.abs(f).max() < 1e-8
    # a 5 mm pulley moves EE2 by about a wrap's length, far less than a centimetre
    base = ActuatorSolver(robot).predict(0.65)
    assert 0 < abs(float(res.lE) - float(base.lE)) < 0.01


def test_model_file_round_trip_and_validation():
    robot = _with_pulleys(load_example("eight_cable"), 0.005, axis=(0.0, 0.0, 2.0))
    assert np.array_equal(robot.cables[0].pulley_axis, [0.0, 0.0, 1.0])  # normalised
    again = loads(dumps(robot))
    assert again.cables[0] == robot.cables[0] and again.actuators[0] == robot.actuators[0]
    assert "pulley_axis" not in dumps(load_example("eight_cable"))  # unset: no key
    with pytest.raises(InvalidInputError, match="pulley_axis"):
        Cable("c", (0, 0, 1), (0, 0, 0), pulley_axis=(0, 0, 0))


def test_cable_kinematics_with_a_pulley_matches_the_hand_case():
    _, length, u = cable_kinematics(np.zeros(3), np.zeros(3), np.array([R + 1.0, 0.0, -R]),
                                    np.eye(3), (np.array([0.0, 0.0, 1.0]), R))
    assert length == pytest.approx(1.0 + R * np.pi / 2, abs=1e-15)
    np.testing.assert_allclose(u, [-1.0, 0.0, 0.0], atol=1e-15)
