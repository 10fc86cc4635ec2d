"""Model files: save/load round trips and one test per kind of invalid file."""

import numpy as np
import pytest

from cdpr import InvalidInputError, ModelFileError, Pose, example_names, load_example
from cdpr.io import dumps, load, loads, robot_from_dict, robot_to_dict, save

BASE = """\
name = "test"
description = "two cables and a compliant actuator"
source = "made up for the tests"

[platform]
mass = 0.4
center_of_mass = [0.0, 0.0, -0.03]
inertia = [0.001, 0.001, 0.002]
position = [0.355, 0.447, 0.622]
euler = [0.0, 0.0, 0.0]

[[cables]]
name = "c0"
anchor = [0.0, 0.0, 1.0]
attachment = [-0.08, -0.08, 0.0]
tension_min = 1.0
tension_max = 95.0

[[cables]]
name = "c1"
anchor = [0.72, 0.0, 1.0]
attachment = [0.08, -0.08, 0.0]
tension_min = 1.0
tension_max = 95.0

[[actuators]]
name = "compliant"
B = [0.023, 0.953, 0.902]
A = [-0.045, -0.07, -0.047]
E = [0.0, -0.03, -0.03]
rod_axis = [0.0, 0.0, -1.0]
rod_length = 0.26
mass_EE2 = 0.3
mass_C = 0.0
EA_B = 1102.7
EA_D = 1102.7
lD0 = 0.222
kA = 63.6
lA0 = 0.0
spring_range = [0.0, 0.12]
F_enc = 2.2
tension_max = 95.0
"""


def edit(old, new, text=BASE, count=1):
    """Replace the ``count``-th occurrence of ``old`` (which must exist) by ``new``."""
    parts = text.split(old)
    assert len(parts) > count, f"{old!r} occurs fewer than {count} times"
    return old.join(parts[:count]) + new + old.join(parts[count:])


def error_of(text):
    with pytest.raises(ModelFileError) as info:
        loads(text)
    return info.value


def test_base_is_valid():
    r = loads(BASE)
    assert r.m == 3
    assert [c.name for c in r.cables] == ["c0", "c1"]
    assert r.actuators[0].lD0 == 0.222
    assert r.actuators[0].pulley_radius == 0.0  # one of the two actuator keys with a default


@pytest.mark.parametrize("name", example_names())
def test_round_trip_examples(name, tmp_path):
    robot = load_example(name)
    path = save(robot, tmp_path / f"{name}.toml")
    assert load(path) == robot
    assert loads(dumps(robot)) == robot
    assert robot_from_dict(robot_to_dict(robot)) == robot


def test_round_trip_rotated_robot(tmp_path):
    angles = (0.3, -0.4, 1.2)
    robot = loads(BASE)
    robot = robot.with_pose(Pose.from_euler((0.3, 0.4, 0.6), angles))
    robot = loads(edit("rod_axis = [0.0, 0.0, -1.0]", "rod_axis = [0.1, 0.2, -1.0]",
                       dumps(robot)))
    back = load(save(robot, tmp_path / "r.toml"))
    assert back == robot
    np.testing.assert_allclose(back.pose.rotation, robot.pose.rotation, atol=1e-15)
    np.testing.assert_allclose(back.pose.euler, angles, atol=1e-12)
    np.testing.assert_allclose(back.actuators[0].rod_axis, np.array([0.1, 0.2, -1]) /
                               np.linalg.norm([0.1, 0.2, -1]), atol=1e-15)


def test_quaternion_pose_is_read():
    text = edit("euler = [0.0, 0.0, 0.0]", "quaternion = [0.0, 0.0, 0.0, 1.0]")  # 180 deg about z
    r = loads(text)
    np.testing.assert_allclose(r.pose.rotation, np.diag([-1.0, -1.0, 1.0]), atol=1e-15)


def test_unreadable_path(tmp_path):
    with pytest.raises(ModelFileError) as info:
        load(tmp_path / "missing.toml")
    assert info.value.name == "path"


# ---- one test per kind of invalid file --------------------------------------------------------


def test_missing_key():
    err = error_of(edit('anchor = [0.72, 0.0, 1.0]\n', ""))
    assert err.name == "cables[1].anchor"
    assert "missing" in str(err)


def test_missing_top_level_key():
    err = error_of(edit("mass = 0.4\n", ""))
    assert err.name == "platform.mass"


def test_unknown_key():
    err = error_of(edit('name = "c0"\n', 'name = "c0"\ncolour = "red"\n'))
    assert err.name == "cables[0].colour"
    assert "tension_max" in err.expected  # lists the allowed keys


def test_unknown_top_level_key():
    err = error_of("author = 'me'\n" + BASE)
    assert err.name == "author"


def test_nan_scalar():
    err = error_of(edit("tension_max = 95.0", "tension_max = nan", count=2))
    assert err.name == "cables[1].tension_max"
    assert "finite" in err.expected


def test_nan_in_vector():
    err = error_of(edit("anchor = [0.0, 0.0, 1.0]", "anchor = [0.0, nan, 1.0]"))
    assert err.name == "cables[0].anchor"


def test_infinite_position():
    err = error_of(edit("position = [0.355, 0.447, 0.622]", "position = [inf, 0.447, 0.622]"))
    assert err.name == "platform.position"


def test_negative_mass():
    err = error_of(edit("mass = 0.4", "mass = -0.4"))
    assert err.name == "platform.mass"
    assert err.value == -0.4
    assert ">= 0" in err.expected and "kg" in err.expected


def test_negative_actuator_mass():
    err = error_of(edit('mass_EE2 = 0.3', 'mass_EE2 = -0.1'))
    assert err.name == "actuators[0].mass_EE2"


def test_zero_rod_axis():
    err = error_of(edit("rod_axis = [0.0, 0.0, -1.0]", "rod_axis = [0.0, 0.0, 0.0]"))
    assert err.name == "actuators[0].rod_axis"


def test_tension_min_above_max():
    text = edit("tension_min = 1.0", "tension_min = 50.0", count=2)
    text = edit("tension_max = 95.0", "tension_max = 10.0", text=text, count=2)
    err = error_of(text)
    assert err.name == "cables[1].tension_min"
    assert "10" in err.expected


def test_negative_tension_min():
    err = error_of(edit("tension_min = 1.0", "tension_min = -1.0"))
    assert err.name == "cables[0].tension_min"


def test_duplicate_cable_names():
    err = error_of(edit('name = "c1"', 'name = "c0"'))
    assert err.name == "cables[1].name"
    assert err.value == "c0"
    assert "unique" in err.expected


def test_duplicate_name_across_cables_and_actuators():
    err = error_of(edit('name = "compliant"', 'name = "c1"'))
    assert err.name == "actuators[0].name"


def test_wrong_vector_length():
    err = error_of(edit("attachment = [-0.08, -0.08, 0.0]", "attachment = [-0.08, -0.08]"))
    assert err.name == "cables[0].attachment"
    assert "3" in err.expected


def test_wrong_euler_length():
    err = error_of(edit("euler = [0.0, 0.0, 0.0]", "euler = [0.0, 0.0]"))
    assert err.name == "platform.euler"


def test_wrong_type_scalar():
    err = error_of(edit("tension_max = 95.0", 'tension_max = "95"', count=2))
    assert err.name == "cables[1].tension_max"


def test_wrong_type_bool_scalar():
    err = error_of(edit("mass = 0.4", "mass = true"))
    assert err.name == "platform.mass"


@pytest.mark.parametrize("bad", ['["0", "0", "1"]', "[true, false, true]", '"0 0 1"'])
def test_wrong_type_in_vector(bad):
    err = error_of(edit("anchor = [0.0, 0.0, 1.0]", f"anchor = {bad}"))
    assert err.name == "cables[0].anchor"


def test_wrong_type_in_euler():
    err = error_of(edit("euler = [0.0, 0.0, 0.0]", 'euler = ["a", "b", "c"]'))
    assert err.name == "platform.euler"


def test_wrong_type_in_inertia():
    err = error_of(edit("inertia = [0.001, 0.001, 0.002]", 'inertia = ["1", "1", "1"]'))
    assert err.name == "platform.inertia"


def test_wrong_type_name():
    err = error_of(edit('name = "c0"', "name = 3"))
    assert err.name == "cables[0].name"


def test_cables_not_an_array():
    text = BASE.replace("[[cables]]", "[cables_x]", 1).split("[cables_x]")[0]
    err = error_of(text + '[cables]\nname = "c0"\n')
    assert err.name == "cables"


def test_invalid_toml_syntax():
    err = error_of(edit("position = [0.355, 0.447, 0.622]", "position = [0.355, 0.447, 0.622"))
    assert err.name == "<file>"
    assert "TOML" in err.expected


def test_euler_and_quaternion_both_given():
    err = error_of(edit("euler = [0.0, 0.0, 0.0]",
                        "euler = [0.0, 0.0, 0.0]\nquaternion = [1.0, 0.0, 0.0, 0.0]"))
    assert err.name == "platform.quaternion"
    assert "either" in err.expected


def test_zero_quaternion():
    err = error_of(edit("euler = [0.0, 0.0, 0.0]", "quaternion = [0.0, 0.0, 0.0, 0.0]"))
    assert err.name == "platform.quaternion"


def test_rod_pointing_up():
    err = error_of(edit("rod_axis = [0.0, 0.0, -1.0]", "rod_axis = [0.0, 0.0, 1.0]"))
    assert err.name == "actuators[0].rod_axis"
    assert "downwards" in err.expected


def test_rod_pointing_up_after_rotation():
    # rod_axis -z' is fine at identity, but a half turn about x turns it upwards
    err = error_of(edit("euler = [0.0, 0.0, 0.0]", "euler = [3.14159, 0.0, 0.0]"))
    assert err.name == "actuators[0].rod_axis"


def test_horizontal_rod():
    err = error_of(edit("rod_axis = [0.0, 0.0, -1.0]", "rod_axis = [1.0, 0.0, 0.0]"))
    assert err.name == "actuators[0].rod_axis"


@pytest.mark.parametrize(
    "bad", ["[0.12, 0.0]", "[0.0, 0.0]", "[-0.01, 0.1]", "[0.1]", "[0.0, 0.1, 0.2]",
            "[0.0, nan]", '["a", "b"]', "0.12"]
)
def test_bad_spring_range(bad):
    err = error_of(edit("spring_range = [0.0, 0.12]", f"spring_range = {bad}"))
    assert err.name == "actuators[0].spring_range"


def test_non_positive_stiffness():
    err = error_of(edit("kA = 63.6", "kA = 0.0"))
    assert err.name == "actuators[0].kA"


def test_bad_gravity():
    err = error_of("gravity = [0.0, -9.81]\n" + BASE)
    assert err.name == "gravity"


def test_inertia_not_symmetric():
    err = error_of(edit("inertia = [0.001, 0.001, 0.002]",
                        "inertia = [[1.0, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]"))
    assert err.name == "platform.inertia"


def test_no_cables_at_all():
    text = BASE.split("[[cables]]")[0]
    err = error_of(text)
    assert err.name == "cables"


def test_model_file_error_is_invalid_input_and_value_error():
    err = error_of(edit("mass = 0.4", "mass = -1.0"))
    assert isinstance(err, InvalidInputError)
    assert isinstance(err, ValueError)
    assert "platform.mass" in str(err) and "-1.0" in str(err)
