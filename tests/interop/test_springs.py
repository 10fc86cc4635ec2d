"""Passive springs as part of the robot: the element, its files, its wrench on every path.

Oracles: the spring force law ``K (l - l0)`` and wrench ``f [u; (R b) x u]`` written here in numpy,
its potential ``K (l - l0)^2 / 2`` (the wrench's force is minus its gradient, central differences),
the XML and TOML read back with ElementTree / tomllib; hypothesis on random springs and poses.
"""

from __future__ import annotations

import dataclasses
import sys
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cdpr import InvalidInputError, ModelFileError, Pose, load_example
from cdpr.interop.caspr import read_caspr, write_caspr
from cdpr.interop.wirex import write_wcrfx
from cdpr.io import dumps, loads
from cdpr.passive import PassiveSpring
from cdpr.statics import external_wrench
from cdpr.statics.balance import loaded_wrench_function
from cdpr.trajectory import check_trajectory, rest_to_rest

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

CASPR = Path(__file__).parent / "data" / "caspr"
BODIES = CASPR / "Passive_springs_planar_bodies.xml"
CABLES = CASPR / "Passive_springs_planar_cables.xml"
PROPS = settings(max_examples=30, deadline=None)
PASSIVE_TAG = "cable_passive_linear_spring"


def _caspr(**kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return read_caspr(BODIES, CABLES, EA=1e4, **kw)


def _numpy_spring_wrench(springs, pose):
    """CASPR's passive springs' wrench about O' in {F}, plain numpy."""
    w = np.zeros(6)
    for s in springs:
        p = pose.rotation @ np.asarray(s.anchor_attachment[1])
        v = np.asarray(s.anchor_attachment[0]) - pose.position - p
        l = np.linalg.norm(v)
        f = s.K * (l - s.l0)
        w += f * np.r_[v / l, np.cross(p, v / l)]
    return w


@dataclasses.dataclass
class _Spec:  # the test's own record of a spring (not cdpr's class)
    anchor_attachment: tuple
    K: float
    l0: float


def _weight(robot, pose):
    f = robot.platform.mass * robot.gravity
    return np.r_[f, np.cross(pose.rotation @ robot.platform.center_of_mass, f)]


vec = st.lists(st.floats(-2.0, 2.0), min_size=3, max_size=3)
spring_specs = st.lists(st.tuples(vec, vec, st.floats(0.1, 500.0), st.floats(0.0, 3.0)),
                        min_size=1, max_size=3)


def _with_springs(robot, specs):
    springs = tuple(PassiveSpring(f"s{k}", a, b, K, l0) for k, (a, b, K, l0) in enumerate(specs))
    return dataclasses.replace(robot, springs=springs)


@PROPS
@given(specs=spring_specs, dO=vec, angles=st.lists(st.floats(-0.4, 0.4), min_size=3, max_size=3))
def test_property_spring_wrench_on_every_path_is_the_force_law(specs, dO, angles):
    base = load_example("cogiro")
    robot = _with_springs(base, specs)
    pose = Pose.from_euler(base.pose.position + 0.05 * np.asarray(dO), angles)
    ends = [(a, b) for a, b, _, _ in specs]
    if min(np.linalg.norm(np.asarray(a) - pose.position - pose.rotation @ np.asarray(b))
           for a, b in ends) < 1e-3:
        return  # a spring of (nearly) zero length has no direction
    ref = _numpy_spring_wrench([_Spec(e, K, l0) for e, (_, _, K, l0) in zip(ends, specs,
                                                                               strict=True)], pose)
    scale = max(1.0, np.abs(ref).max())
    # the numpy path (maps, hulls, trajectory checks) ...
    w = external_wrench(robot, pose)[0]
    assert np.abs(w - _weight(robot, pose) - ref).max() < 1e-12 * scale
    # ... and the symbolic one (solve_robot, elastic FK, dynamics) hold the same wrench
    _, w_sym, _ = loaded_wrench_function(robot)(np.zeros(0), pose.as_vector())
    assert np.abs(np.asarray(w_sym).ravel() - w).max() < 1e-12 * scale
    # with a compliant actuator too: the symbolic balance differs by the springs' wrench alone
    act = load_example("eight_cable")
    x = np.r_[act.actuators[0].B - [0.0, 0.0, 0.3], 0.1, 20.0, 5.0, 0.05]  # C, lE, tB, tD, lA
    pose = Pose(act.pose.position, pose.rotation)
    ref = _numpy_spring_wrench([_Spec(e, K, l0) for e, (_, _, K, l0) in zip(ends, specs,
                                                                               strict=True)], pose)
    if min(np.linalg.norm(np.asarray(a) - pose.position - pose.rotation @ np.asarray(b))
           for a, b in ends) > 1e-3:
        with_s = loaded_wrench_function(_with_springs(act, specs))(x, pose.as_vector())[1]
        without = loaded_wrench_function(act)(x, pose.as_vector())[1]
        assert np.abs(np.asarray(with_s - without).ravel() - ref).max() < 1e-12 * max(
            1.0, np.abs(ref).max())
    # the force is minus the gradient of the springs' potential K (l - l0)^2 / 2 in O'
    def energy(O):
        return sum(0.5 * K * (np.linalg.norm(np.asarray(a) - O - pose.rotation @ np.asarray(b))
                              - l0) ** 2 for a, b, K, l0 in specs)
    h = 1e-6
    grad = [(energy(pose.position + h * e) - energy(pose.position - h * e)) / (2 * h)
            for e in np.eye(3)]
    np.testing.assert_allclose(ref[:3], -np.array(grad), rtol=0, atol=1e-6 * scale)


@PROPS
@given(specs=spring_specs)
def test_property_springs_round_trip_the_model_file_and_keep_old_fingerprints(specs):
    base = load_example("cogiro")
    robot = _with_springs(base, specs)
    text = dumps(robot)
    back = loads(text)
    assert back.springs == robot.springs
    table = tomllib.loads(text)["springs"]
    for s, row in zip(robot.springs, table, strict=True):
        assert row == {"name": s.name, "anchor": s.anchor.tolist(),
                       "attachment": s.attachment.tolist(), "stiffness": s.stiffness,
                       "rest_length": s.rest_length}
    assert robot.fingerprint != base.fingerprint
    assert dataclasses.replace(robot, springs=()).fingerprint == base.fingerprint
    assert "springs" not in dumps(base)
    # and through CASPR's XML: each spring a cable_passive_linear_spring, read back as written
    bodies, cables = write_caspr(robot)
    assert len(list(ET.fromstring(cables).iter(PASSIVE_TAG))) == len(specs)
    assert read_caspr(bodies, cables).springs == robot.springs


def test_every_example_writes_no_springs_table():
    from cdpr.io import example_names
    for name in example_names():
        text = dumps(load_example(name))
        assert "springs" not in tomllib.loads(text) and not load_example(name).springs


@pytest.mark.parametrize(("kwargs", "field"), [
    ({"stiffness": 0.0}, "stiffness"),
    ({"stiffness": -5.0}, "stiffness"),
    ({"stiffness": float("nan")}, "stiffness"),
    ({"rest_length": -0.1}, "rest_length"),
    ({"anchor": [0.0, 1.0]}, "anchor"),
    ({"attachment": [0.0, np.inf, 0.0]}, "attachment"),
    ({"name": ""}, "name"),
])
def test_bad_spring_values_are_typed_errors(kwargs, field):
    args = {"name": "s", "anchor": [0.0, 1.0, 2.0], "attachment": [0.0, 0.0, 0.1],
            "stiffness": 5.0, "rest_length": 1.0, **kwargs}
    with pytest.raises(InvalidInputError, match=field):
        PassiveSpring(**args)


def test_bad_springs_on_a_robot_and_in_a_file_are_named():
    base = load_example("cogiro")
    with pytest.raises(InvalidInputError, match=r"springs\[0\]"):
        dataclasses.replace(base, springs=("not a spring",))
    with pytest.raises(InvalidInputError, match="unique"):
        dataclasses.replace(base, springs=(PassiveSpring(base.cables[0].name, [0, 0, 3],
                                                         [0, 0, 0], 5.0, 1.0),))
    text = dumps(_with_springs(base, [([0.0, 0.0, 3.0], [0.0, 0.0, 0.0], 5.0, 1.0)]))
    with pytest.raises(ModelFileError, match=r"springs\[0\]\.stiffness"):
        loads(text.replace("stiffness = 5.0", "stiffness = -5.0"))
    with pytest.raises(ModelFileError, match=r"springs\[0\]"):
        loads(text.replace("rest_length = 1.0", "rest_lenght = 1.0"))


def test_caspr_springs_modelled_by_default_and_written_back():
    robot = _caspr()
    root = ET.parse(CABLES).getroot()
    sets = {s.get("id"): s for s in root.findall("cable_set")}
    rows = [e for e in sets[root.get("default_cable_set")] if e.tag == PASSIVE_TAG]
    assert len(robot.springs) == len(rows) == 4 and robot.m == 4
    for s, e in zip(robot.springs, rows, strict=True):
        assert s.name == e.get("name")
        assert s.stiffness == float(e.find("properties/K").text)
        assert s.rest_length == float(e.find("properties/l0").text)
        assert f"passive spring {s.name!r} modelled" in robot.source
    assert "part of EE1's external wrench" in robot.source
    bodies, cables = write_caspr(robot)
    out = [e for e in ET.fromstring(cables).iter(PASSIVE_TAG)]
    assert [e.get("name") for e in out] == [s.name for s in robot.springs]
    back = read_caspr(bodies, cables)
    assert back.springs == robot.springs and back.cables == robot.cables
    omitted = _caspr(passive_springs="omit")
    assert not omitted.springs and omitted.cables == robot.cables


def test_a_spring_over_a_pulley_is_refused_not_straightened():
    text = CABLES.read_text().replace(
        "<attachment>\n          <link>0</link>\n          <location>0 4.0 3.0</location>\n"
        "        </attachment>",
        "<base_rotating_pulley><fixed_location>0 4.0 3.0</fixed_location><pulley_radius>0.05"
        "</pulley_radius><cable_entry_vector>0 0 1</cable_entry_vector></base_rotating_pulley>")
    assert "base_rotating_pulley" in text
    with pytest.raises(ModelFileError, match="passive spring"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            read_caspr(BODIES, text, EA=1e4)


def test_the_wirex_writer_refuses_springs_rather_than_drop_them():
    with pytest.raises(InvalidInputError, match="springs"):
        write_wcrfx(_caspr())


def test_trajectory_check_at_rest_holds_the_springs():
    # at rest the cables must supply minus (weight + springs), written here in numpy
    robot = _caspr()
    start = np.r_[robot.pose.position, robot.pose.euler]
    goal = start + np.array([0.1, -0.05, 0.0, 0.0, 0.0, 0.05])
    check = check_trajectory(robot, rest_to_rest(start, goal, 1.0))
    for k in (0, -1):  # the two ends, at rest
        end = (start, goal)[k]
        pose = Pose.from_euler(end[:3], end[3:])
        springs = [_Spec((s.anchor, s.attachment), s.stiffness, s.rest_length)
                   for s in robot.springs]
        need = -(_weight(robot, pose) + _numpy_spring_wrench(springs, pose))
        rows = [0, 1, 5]  # 1R2T
        np.testing.assert_allclose(check.wrench[k][rows], need[rows], rtol=0, atol=1e-9)


def test_the_view_draws_each_spring_with_its_force():
    from cdpr.statics import solve_robot
    from cdpr.view import robot_segments
    robot = _caspr()
    segs = {g: (p0, p1, t) for g, p0, p1, t in robot_segments(robot, solve_robot(robot)).segments}
    pose = robot.pose
    for s in robot.springs:
        p0, p1, t = segs[f"passive:{s.name}"]
        end = pose.position + pose.rotation @ s.attachment
        np.testing.assert_array_equal(p0, s.anchor)
        np.testing.assert_allclose(p1, end, rtol=0, atol=1e-15)
        assert t == pytest.approx(s.stiffness * (np.linalg.norm(s.anchor - end) - s.rest_length),
                                  rel=1e-12)
