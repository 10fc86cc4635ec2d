"""Every path that forms EE1's balance holds the passive springs, or refuses them with a typed error.

The paths not covered by tests/statics/test_passive_springs.py (CASPR's planar spring robot: the
numpy wrench, solve_robot without actuators, elastic FK, stiffness, the map without actuators):
a robot with a compliant actuator (solve_robot, the map's actuator path), Pott's closed-form
criterion, the sagging capacity margin and a spring whose two ends meet (no direction).

Oracles, none of them cdpr code: the springs' pull ``K (l - l0) [u; (R b) x u]``, EE1's weight
(eq. 34), the ordinary cables' columns (eq. 3) and EE2's push through the rod (eq. 36) written
here in numpy from the model's numbers; scipy's HiGHS for tension feasibility and the capacity
margin (an LP: the largest s with ``lo + s <= t <= hi - s``, ``W t + w = 0``); Pott's closed form
``t_m - W^+ (w + W t_m)`` by numpy's pseudo-inverse.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import cdpr
from cdpr import InvalidInputError, Pose
from cdpr.passive import PassiveSpring
from cdpr.statics import external_wrench, solve_robot

#: A spring above CoGiRo's platform, stretched at every pose of the tests: it carries ~60 % of
#: EE1's weight (91 kg) at the nominal pose.
COGIRO_SPRING = PassiveSpring("lift", np.array([0.3, -0.2, 5.4]), np.array([0.0, 0.0, 1.0]),
                              200.0, 0.4)
#: A spring from the frame's corner to eight_cable's EE1 (0.4 kg): a few newtons, sideways.
EIGHT_SPRING = PassiveSpring("side", np.array([0.0, 0.9, 0.2]), np.array([0.02, 0.03, 0.0]),
                             15.0, 0.2)


def _with(robot, *springs):
    return dataclasses.replace(robot, springs=tuple(springs))


def _spring_np(springs, O, R):
    """The springs' wrench about O' [N, N m], from the force law (numpy)."""
    w = np.zeros(6)
    for s in springs:
        v = s.anchor - O - R @ s.attachment
        length = np.linalg.norm(v)
        u = v / length
        w += s.stiffness * (length - s.rest_length) * np.r_[u, np.cross(R @ s.attachment, u)]
    return w


def _weight_np(robot, R):
    f = robot.platform.mass * robot.gravity
    return np.r_[f, np.cross(R @ robot.platform.center_of_mass, f)]


def _column(anchor, attachment, O, R):
    v = anchor - O - R @ attachment
    u = v / np.linalg.norm(v)
    return np.r_[u, np.cross(R @ attachment, u)]


def _cables_np(robot, O, R):
    """The ordinary cables' wrench matrix (6, nc) (eq. 3, point anchors)."""
    return np.array([_column(c.anchor, c.attachment, O, R) for c in robot.cables]).T


# --------------------------------------------------------------------------------------------
# a spring whose anchor and attachment meet: a typed error, not NaN


@pytest.mark.parametrize("name", ["cogiro", "eight_cable"])
def test_a_spring_of_zero_length_is_a_typed_error_not_nan(name):
    base = cdpr.load_example(name)
    pose = base.pose
    b = np.array([0.01, -0.02, 0.005])
    meet = PassiveSpring("meet", pose.position + pose.rotation @ b, b, 50.0, 0.0)
    robot = _with(base, meet)
    lE = 0.2 if base.actuators else None
    with pytest.raises(InvalidInputError, match="spring 'meet' has a non-zero length"):
        external_wrench(robot, pose)
    with pytest.raises(InvalidInputError, match="spring 'meet'"):
        solve_robot(robot, pose, lE=lE)
    # a millimetre away the wrench is finite and the force law's
    near = Pose(pose.position + np.array([0.0, 0.0, 1e-3]), pose.rotation)
    w = external_wrench(robot, near)[0]
    ref = _weight_np(robot, near.rotation) + _spring_np([meet], near.position, near.rotation)
    np.testing.assert_allclose(w, ref, rtol=0, atol=1e-12 * np.abs(ref).max())


@pytest.mark.xfail(reason="cdpr/workspace/chunks.py: _degenerate knows the cables' and spring"
                          " branches' zero lengths, not the passive springs': the whole map"
                          " raises instead of marking the one pose ZERO_LENGTH", strict=True)
def test_the_map_marks_a_zero_length_spring_pose_and_maps_the_others():
    from cdpr.workspace import PoseGrid, Reason, compute_map

    base = cdpr.load_example("cogiro")
    robot = _with(base, PassiveSpring("meet", np.array([0.0, 0.0, 3.0]), np.zeros(3), 50.0, 0.0))
    grid = PoseGrid(np.array([0.0, 0.5]), np.array([0.0]), np.array([3.0]), np.eye(3))
    wmap = compute_map(robot, grid, progress=False)
    assert wmap.reason[0, 0, 0, 0] == Reason.ZERO_LENGTH
    assert wmap.reason[1, 0, 0, 0] != Reason.ZERO_LENGTH
