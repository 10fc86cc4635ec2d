"""Rigid FK from its default starts: every valid pose of IPAnema 1 and CoGiRo is found again.

The lengths are computed here by plain numpy from the true pose (``|a_i - O' - R b_i|``, straight
cables), and the answer is compared with that pose, not with cdpr's own inverse kinematics.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cdpr import Pose, UnreachableError, load_example
from cdpr.cli import main
from cdpr.fk.elastic import elastic_fk
from cdpr.fk.rigid import default_starts, rigid_fk
from cdpr.interop.caspr import read_caspr
from cdpr.statics import solve_robot

DATA = Path(__file__).parents[1] / "interop" / "data"
#: Position [m] and attachment points [m] of the answer against the true pose.
POSE_TOL = 1e-9


def ipanema():
    return read_caspr(DATA / "IPAnema_1_bodies.xml", DATA / "IPAnema_1_cables.xml")


ROBOTS = {"cogiro": lambda: load_example("cogiro"), "ipanema1": ipanema}


def numpy_lengths(robot, pose):
    """Straight cable lengths written from the geometry (no cdpr kinematics)."""
    return np.array([np.linalg.norm(c.anchor - pose.position - pose.rotation @ c.attachment)
                     for c in robot.cables])


def euler_rotation(a):
    """R = Rx Ry Rz written out here."""
    cx, sx, cy, sy, cz, sz = np.cos(a[0]), np.sin(a[0]), np.cos(a[1]), np.sin(a[1]), \
        np.cos(a[2]), np.sin(a[2])
    Rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return Rx @ Ry @ Rz


def valid_pose(robot, u, angles):
    """A pose inside 70 % of the anchors' box (a suspended robot's between 0.5 m and 1 m below
    its anchors) from ``u`` in [-1, 1]^3, turned by ``angles`` [rad]."""
    A = np.array([c.anchor for c in robot.cables])
    lo, hi = A.min(axis=0), A.max(axis=0)
    p = (lo + hi) / 2 + 0.7 * np.asarray(u) * (hi - lo) / 2
    if hi[2] - lo[2] < 1.0:  # anchors nearly coplanar: a suspended robot hangs below them
        p[2] = 0.5 + (u[2] + 1) / 2 * (hi[2] - 1.5)
    return Pose(p, euler_rotation(angles))


def assert_recovered(robot, fk, pose):
    assert np.abs(fk.pose.position - pose.position).max() < POSE_TOL
    for c in robot.cables:
        assert np.linalg.norm(fk.pose.rotation @ c.attachment - pose.rotation @ c.attachment) \
            < POSE_TOL


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_default_start_recovers_200_random_valid_poses(name):
    robot = ROBOTS[name]()
    rng = np.random.default_rng(24)
    starts = set()
    for _ in range(200):
        pose = valid_pose(robot, rng.uniform(-1, 1, 3), rng.uniform(-0.4, 0.4, 3))
        fk = rigid_fk(robot, numpy_lengths(robot, pose))
        assert_recovered(robot, fk, pose)
        starts.add(fk.start)
    assert "spheres" in starts  # the linearised start still serves the common case


@pytest.mark.parametrize(("position", "euler"), [
    ((2.197, -0.94, 1.997), (0.09, -0.365, -0.371)),  # issue 22: residual 0.072 m before
    ((3.599, -3.141, 3.732), (-0.107, 0.083, -0.091)),  # issue 24: linearised start 1.3-2 m high
])
def test_the_reported_cogiro_poses(position, euler):
    robot = load_example("cogiro")
    pose = Pose(np.array(position), euler_rotation(euler))
    L = numpy_lengths(robot, pose)
    fk = rigid_fk(robot, L)
    assert_recovered(robot, fk, pose)
    # the linearised start alone ends in a local minimum: a later start found the pose
    assert fk.start != "spheres" and fk.attempts >= 2
    names = [name for name, _ in default_starts(robot, range(8), L)]
    assert names[0] == "spheres" and names[fk.attempts - 1] == fk.start


def test_a_given_start_is_tried_first_and_unreachable_lengths_still_raise():
    robot = load_example("cogiro")
    pose = valid_pose(robot, (0.2, -0.1, 0.3), (0.1, -0.2, 0.05))
    fk = rigid_fk(robot, numpy_lengths(robot, pose), start=pose)
    assert (fk.start, fk.attempts) == ("given", 1)
    bad = numpy_lengths(robot, pose)
    bad[0] += 0.5  # one cable 0.5 m too long for the other seven
    with pytest.raises(UnreachableError, match="starts") as err:
        rigid_fk(robot, bad)
    assert err.value.limit == "lengths" and err.value.value > 1e-3


@settings(max_examples=40, deadline=None)
@given(name=st.sampled_from(sorted(ROBOTS)),
       u=st.tuples(*[st.floats(-1, 1)] * 3),
       angles=st.tuples(*[st.floats(-0.6, 0.6)] * 3))
def test_reachable_lengths_are_never_called_unreachable(name, u, angles):
    robot = ROBOTS[name]()
    pose = valid_pose(robot, u, angles)
    L = numpy_lengths(robot, pose)
    fk = rigid_fk(robot, L)  # never UnreachableError: these lengths have a pose
    found = numpy_lengths(robot, fk.pose)
    assert np.abs(found - L).max() < 1e-9  # the pose, or another with the same lengths


def test_cli_fk_json_and_typed_errors(capsys):
    robot = load_example("cogiro")
    pose = Pose(np.array([3.599, -3.141, 3.732]), euler_rotation((-0.107, 0.083, -0.091)))
    L = numpy_lengths(robot, pose)
    assert main(["fk", "cogiro", "--json", "--lengths", *map(repr, L.tolist())]) == 0
    out = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(out["pose"]["position_m"], pose.position, atol=POSE_TOL)
    np.testing.assert_allclose(out["pose"]["rotation"], pose.rotation, atol=POSE_TOL)
    assert out["max_residual_m"] < 1e-9 and out["start"] and out["starts_tried"] >= 1
    assert out["cables"] == [c.name for c in robot.cables]
    names = [c.name for c in robot.cables][:7]
    assert main(["fk", "cogiro", "--json", "--cables", *names, "--lengths",
                 *map(repr, L[:7].tolist())]) == 0
    np.testing.assert_allclose(json.loads(capsys.readouterr().out)["pose"]["position_m"],
                               pose.position, atol=POSE_TOL)
    for argv, error in ((["--lengths", "1", "2", "3"], "InvalidInputError"),
                        (["--lengths", *map(repr, (L + 0.4 * (np.arange(8) == 0)).tolist())],
                         "UnreachableError"),
                        (["--lengths", *["nan"] * 8], "InvalidInputError"),
                        (["--cables", "no such", "--lengths", "1"], "InvalidInputError")):
        assert main(["fk", "cogiro", "--json", *argv]) == 2
        assert json.loads(capsys.readouterr().out)["error"] == error


def test_elastic_fk_of_turned_cogiro_poses_finds_the_pulling_equilibrium():
    # stiff cables (EA = 2e5 N): the rigid "spheres" start of these turned poses lies above the
    # anchors, where the elastic system has an equilibrium with pushing cables
    base = load_example("cogiro")
    robot = dataclasses.replace(base, cables=tuple(dataclasses.replace(c, EA=2e5)
                                                   for c in base.cables))
    rng = np.random.default_rng(3)
    found = 0
    while found < 8:
        pose = valid_pose(robot, rng.uniform(-0.7, 0.7, 3), rng.uniform(-0.3, 0.3, 3))
        eq = solve_robot(robot, pose, objective="reference")
        if not eq.feasible:
            continue
        found += 1
        t = np.array(eq.tensions)
        t = t - np.linalg.pinv(eq.W) @ (eq.W @ t + eq.w)  # balanced to ~1e-13 N
        L0 = numpy_lengths(robot, pose) / (1 + t / 2e5)  # eq. 32, unstretched
        fk = elastic_fk(robot, L0)
        assert_recovered(robot, fk, pose)
        np.testing.assert_allclose(fk.tensions, t, atol=1e-6)
        assert np.all(fk.tensions >= 0)
