"""Forward kinematics: round trips with the inverse kinematics and the statics, typed errors."""

import dataclasses

import numpy as np
import pytest

from cdpr import (
    Cable,
    InvalidInputError,
    Platform,
    Pose,
    Robot,
    SingularGeometryError,
    UnreachableError,
    load_example,
    robot_kinematics,
)
from cdpr.fk.elastic import elastic_fk
from cdpr.fk.rigid import rigid_fk
from cdpr.statics import solve_robot


def _random_poses(robot, n, seed, dp=0.5, da=0.15):
    rng = np.random.default_rng(seed)
    return [Pose.from_euler(robot.pose.position + rng.uniform(-dp, dp, 3),
                            rng.uniform(-da, da, 3)) for _ in range(n)]


@pytest.mark.parametrize(("name", "dp"), [("cogiro", 1.0), ("eight_cable", 0.05)])
def test_rigid_round_trip_all_cables(name, dp):
    robot = load_example(name)
    for pose in _random_poses(robot, 15, seed=1, dp=dp):
        L = robot_kinematics(robot, pose).lengths
        fk = rigid_fk(robot, L)
        assert np.abs(fk.pose.position - pose.position).max() < 1e-10
        # every attachment point is back to 1e-10 m, so the rotation is too
        for c in robot.cables:
            assert np.linalg.norm(fk.pose.to_frame(c.attachment)
                                  - pose.to_frame(c.attachment)) < 1e-10
        assert fk.max_residual < 1e-10


def test_rigid_round_trip_subset_and_start():
    robot = load_example("cogiro")
    subset = ["1", "2", "4", "5", "6", "8"] if robot.cables[0].name == "1" else [0, 1, 3, 4, 5, 7]
    for pose in _random_poses(robot, 8, seed=2, dp=0.8, da=0.1):
        L_all = robot_kinematics(robot, pose).lengths
        idx = [i if isinstance(i, int) else [c.name for c in robot.cables].index(i)
               for i in subset]
        fk = rigid_fk(robot, L_all[idx], cables=subset, start=pose)
        assert np.abs(fk.pose.position - pose.position).max() < 1e-10
        assert len(fk.cables) == 6


def test_rigid_round_trip_with_swivel_pulleys():
    base = load_example("cogiro")
    axis = {True: (0.0, 0.0, 1.0), False: (0.0, 0.0, -1.0)}  # top pulleys up, bottom ones down
    robot = dataclasses.replace(base, cables=tuple(
        dataclasses.replace(c, pulley_radius=0.05, pulley_axis=axis[c.anchor[2] > 2.0])
        for c in base.cables))
    for pose in _random_poses(robot, 6, seed=5, dp=0.8, da=0.1):
        L = robot_kinematics(robot, pose).lengths
        assert np.abs(L - robot_kinematics(base, pose).lengths).max() > 1e-3  # pulleys matter
        fk = rigid_fk(robot, L)
        assert np.abs(fk.pose.position - pose.position).max() < 1e-10
        for c in robot.cables:
            assert np.linalg.norm(fk.pose.to_frame(c.attachment)
                                  - pose.to_frame(c.attachment)) < 1e-10


def test_rigid_typed_errors():
    robot = load_example("cogiro")
    L = robot_kinematics(robot).lengths
    with pytest.raises(InvalidInputError, match="at least 6"):
        rigid_fk(robot, L[:5], cables=[0, 1, 2, 3, 4])
    with pytest.raises(InvalidInputError, match="lengths"):
        rigid_fk(robot, L[:7])
    with pytest.raises(InvalidInputError, match="cables"):
        rigid_fk(robot, L[:6], cables=[0, 0, 1, 2, 3, 4])
    bad = L.copy()
    bad[0] += 0.5  # one cable 0.5 m too long for the other seven
    with pytest.raises(UnreachableError) as err:
        rigid_fk(robot, bad)
    assert err.value.limit == "lengths" and err.value.value > 1e-3
    assert "residual" in str(err.value)


def test_rigid_ambiguous_point_platform():
    # six cables meeting at one point of EE1: the rotation is not determined by the lengths
    anchors = [(1, 0, 1), (-1, 0, 1), (0, 1, 1), (0, -1, 1), (1, 1, 0), (-1, -1, 0)]
    cables = tuple(Cable(f"c{i}", a, (0, 0, 0)) for i, a in enumerate(anchors))
    robot = Robot("point", cables, Platform(1.0, (0, 0, 0), np.zeros(3),
                                            Pose.from_euler((0.1, 0.1, 0.5))))
    L = robot_kinematics(robot, Pose.from_euler((0.05, 0.0, 0.45))).lengths
    with pytest.raises(SingularGeometryError, match="ambiguous"):
        rigid_fk(robot, L)


def _elastic_case(robot, pose, lE):
    """Unstretched lengths of an equilibrium of the statics, with tensions exactly balanced."""
    eq = solve_robot(robot, pose, lE=lE, objective="reference") if robot.actuators else \
        solve_robot(robot, pose, objective="reference")
    nc = len(robot.cables)
    t = np.array(eq.tensions[:nc])
    t = t - np.linalg.pinv(eq.W[:, :nc]) @ (eq.W @ eq.tensions + eq.w)  # |W t + w| ~ 1e-15 N
    L = robot_kinematics(robot, pose).lengths
    EA = np.array([c.EA for c in robot.cables])
    lB0 = float(eq.state.lB0) if robot.actuators else None
    return L / (1 + t / EA), lB0, t, eq


def test_elastic_round_trip_with_the_actuator():
    robot = load_example("eight_cable")
    rng = np.random.default_rng(3)
    for pose in _random_poses(robot, 4, seed=3, dp=0.02, da=0.03):
        lE = float(rng.uniform(0.18, 0.23))
        L0, lB0, t, eq = _elastic_case(robot, pose, lE)
        fk = elastic_fk(robot, L0, lB0)
        assert np.abs(fk.pose.position - pose.position).max() < 1e-10
        for c in robot.cables:
            assert np.linalg.norm(fk.pose.to_frame(c.attachment)
                                  - pose.to_frame(c.attachment)) < 1e-10
        np.testing.assert_allclose(fk.tensions, t, atol=1e-8)
        st = eq.state
        assert fk.actuator[3] == pytest.approx(float(st.lE), abs=1e-10)  # EE2 on the rod
        np.testing.assert_allclose(fk.actuator[0:3], np.ravel(st.C), atol=1e-9)  # node C
        assert fk.actuator[4] == pytest.approx(float(st.tension_B), abs=1e-7)


def test_elastic_round_trip_cables_only():
    # CoGiRo's 91 kg platform with a stiff cable (EA = 2e5 N; the model file's 1102.7 N is a
    # placeholder that would stretch its cables by ~30 %, far from the rigid start)
    base = load_example("cogiro")
    robot = dataclasses.replace(base, cables=tuple(dataclasses.replace(c, EA=2e5)
                                                   for c in base.cables))
    for pose in _random_poses(robot, 3, seed=4, dp=0.5, da=0.05):
        L0, _, t, _ = _elastic_case(robot, pose, None)
        fk = elastic_fk(robot, L0)
        assert np.abs(fk.pose.position - pose.position).max() < 1e-10
        np.testing.assert_allclose(fk.tensions, t, atol=1e-6)


def test_elastic_typed_errors():
    robot = load_example("eight_cable")
    L = robot_kinematics(robot).lengths
    with pytest.raises(InvalidInputError, match="lB0"):
        elastic_fk(robot, L)
    with pytest.raises(InvalidInputError, match="unstretched"):
        elastic_fk(robot, L[:3], 0.6)
    with pytest.raises(InvalidInputError, match="lB0"):
        elastic_fk(load_example("cogiro"), robot_kinematics(load_example("cogiro")).lengths, 0.6)
