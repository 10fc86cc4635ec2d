"""Built-in examples against their published or stated data (docs/model.md, Sensors 2018, CASPR)."""

import numpy as np
import pytest

from cdpr import InvalidInputError, Robot, example_names, load_example, load_model
from cdpr.io import robot_from_dict, robot_to_dict, save
from cdpr.kinematics import gravity_wrench, robot_kinematics
from cdpr.tensions.closed_form import null_space, particular_solution


def test_expected_examples_exist():
    assert {"sensors2018", "eight_cable", "cogiro"} <= set(example_names())


@pytest.mark.parametrize("name", example_names())
def test_every_example_loads_and_validates(name):
    robot = load_example(name)
    assert isinstance(robot, Robot)
    assert robot.name == name
    assert robot.source.strip()
    assert robot.description.strip()
    # validation passes again on the written form
    assert robot_from_dict(robot_to_dict(robot)) == robot
    kin = robot_kinematics(robot)
    assert np.all(kin.lengths > 0)
    assert robot.m == len(robot.cables) + len(robot.actuators)


def test_load_model_accepts_name_path_robot(tmp_path):
    robot = load_example("eight_cable")
    assert load_model("eight_cable") == robot
    assert load_model(save(robot, tmp_path / "x.toml")) == robot
    assert load_model(str(tmp_path / "x.toml")) == robot
    assert load_model(robot) is robot


def test_unknown_example():
    with pytest.raises(InvalidInputError) as info:
        load_example("no_such_robot")
    assert info.value.name == "name"
    with pytest.raises(InvalidInputError) as info:
        load_model("no_such_robot")
    assert info.value.name == "model"


# ---- eight_cable --------------------------------------------------------------------------------


def test_eight_cable():
    robot = load_example("eight_cable")
    assert robot.m == 8
    assert robot.n == 6
    assert robot.redundancy == 2
    assert len(robot.actuators) == 1
    np.testing.assert_allclose(robot.actuator().B, [0.023, 0.953, 0.902], atol=0)
    # the 7 ordinary cables alone span the wrench space at the nominal pose
    W = robot_kinematics(robot).W
    assert np.linalg.matrix_rank(W) == 6


# ---- sensors2018: docs/model.md / the paper's Tables 3 and 7 -----------------------------------------


def test_sensors2018_points_in_F():
    robot = load_example("sensors2018")
    a = robot.actuator()
    pose = robot.pose
    np.testing.assert_allclose(pose.position, [0.355, 0.447, 0.622], atol=1e-12)  # Table 7
    np.testing.assert_allclose(pose.rotation, np.eye(3), atol=0)
    np.testing.assert_allclose(a.B, [0.023, 0.953, 0.902], atol=1e-12)  # Tables 3, 7
    np.testing.assert_allclose(pose.to_frame(a.A), [0.310, 0.377, 0.575], atol=1e-12)  # Table 3
    np.testing.assert_allclose(pose.to_frame(a.E), [0.355, 0.417, 0.592], atol=1e-12)
    # Table 3's D = (355, 417, 502) mm lies on the rod, lE = 90 mm below E
    D = pose.to_frame(a.E) + 0.090 * pose.rotation @ a.rod_axis
    np.testing.assert_allclose(D, [0.355, 0.417, 0.502], atol=1e-12)


def test_sensors2018_parameters():
    robot = load_example("sensors2018")
    a = robot.actuator()
    assert robot.cables == ()
    assert robot.platform.mass == 0.4
    assert a.mass_EE2 == 0.3
    assert a.mass_C == 0.0
    assert a.lD0 == 0.222
    assert a.kA == 63.6
    assert a.F_enc == 2.2
    assert a.tension_max == 95.0
    assert a.rod_length == 0.26
    assert a.spring_range == (0.0, 0.12)
    # EA = E pi d^2 / 4 with E = 3.9 GPa, d = 0.6 mm (Table 2)
    assert a.EA_B == pytest.approx(3.9e9 * np.pi * 0.6e-3**2 / 4, rel=1e-4)
    assert a.EA_D == a.EA_B
    np.testing.assert_allclose(a.rod_axis, [0, 0, -1], atol=0)
    # spring at the top of its linear range: kA * 0.12 m + F_enc = 7.632 N + 2.2 N (the paper
    # rounds the spring's share to 7.5 N)
    assert a.tension_A(a.lA_range[1]) == pytest.approx(63.6 * 0.12 + 2.2, abs=1e-12)
    assert a.tension_A(a.lA_range[1]) == pytest.approx(9.7, abs=0.2)


# ---- cogiro: CASPR CoGiRo_cables.xml (cable_set "original") and CoGiRo_bodies.xml ---------------


def test_cogiro_matches_caspr():
    robot = load_example("cogiro")
    assert robot.m == 8
    assert robot.redundancy == 2
    assert robot.actuators == ()
    c = {cab.name: cab for cab in robot.cables}
    np.testing.assert_allclose(c["cable 1"].anchor, [-7.1775, -5.4361, 5.3911], atol=0)
    np.testing.assert_allclose(c["cable 1"].attachment, [0.5032, -0.4928, 0.0], atol=0)
    np.testing.assert_allclose(c["cable 6"].anchor, [7.5208, 5.0851, 5.4200], atol=0)
    np.testing.assert_allclose(c["cable 8"].attachment, [-0.5045, -0.3463, 0.9976], atol=0)
    assert all(cab.tension_min == 100.0 and cab.tension_max == 5000.0 for cab in robot.cables)
    assert robot.platform.mass == 91.058
    np.testing.assert_allclose(robot.platform.center_of_mass, [-0.034, -0.013, 0.264], atol=0)
    assert robot.platform.inertia[0, 2] == 3.012
    np.testing.assert_allclose(robot.pose.position, [0.0, 0.0, 2.0], atol=0)
    np.testing.assert_allclose(robot.pose.rotation, np.eye(3), atol=0)
    # suspended: every exit above the platform
    assert all(cab.anchor[2] > 5.3 for cab in robot.cables)


def test_cogiro_is_non_singular_at_nominal_pose():
    robot = load_example("cogiro")
    kin = robot_kinematics(robot)
    assert np.linalg.matrix_rank(kin.W) == 6
    s = np.linalg.svd(kin.W, compute_uv=False)
    assert s.min() / s.max() > 0.1
    N = null_space(kin.W)
    assert N.shape == (8, 2)
    # hand formula for cable 1 at O' = (0, 0, 2), identity rotation
    a, b = robot.cables[0].anchor, robot.cables[0].attachment
    expected = np.sqrt((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2 + (a[2] - 2.0 - b[2]) ** 2)
    assert kin.lengths[0] == pytest.approx(expected, abs=1e-12)


def test_cogiro_holds_its_weight_with_pulling_cables():
    # the minimum-norm tensions that hold the platform's weight all pull (t > 0)
    robot = load_example("cogiro")
    kin = robot_kinematics(robot)
    p = robot.platform
    w = gravity_wrench(p.mass, p.center_of_mass, robot.pose, robot.gravity)
    t = particular_solution(kin.W, w)
    np.testing.assert_allclose(kin.W @ t + w, 0.0, atol=1e-9)
    assert np.all(t > 0)
    # the vertical components carry the weight; inclined cables pull more than it in total
    np.testing.assert_allclose(kin.unit_vectors[:, 2] @ t, p.mass * 9.81, rtol=1e-12)
    assert t.sum() > p.mass * 9.81
