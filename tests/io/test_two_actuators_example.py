"""The two_actuators example: mirror-symmetric data and a useful range of feasible lE."""

from __future__ import annotations

import numpy as np

from cdpr.io import example_names, load_example
from cdpr.statics import solve_robot

M = np.diag([-1.0, 1.0, 1.0])  # mirror x -> -x


def test_two_actuators_is_its_own_mirror_image():
    assert "two_actuators" in example_names()
    r = load_example("two_actuators")
    assert [a.name for a in r.actuators] == ["left", "right"]
    left, right = r.actuators
    assert np.allclose(right.B, [0.72 - left.B[0], *left.B[1:]])  # B in {F}: through x = 0.36
    for name in ("A", "E", "rod_axis"):  # points and axes in {M}: x negated
        assert np.allclose(getattr(right, name), M @ getattr(left, name))
    for name in ("kA", "lA0", "EA_B", "EA_D", "lD0", "mass_EE2", "F_enc", "rod_length"):
        assert getattr(right, name) == getattr(left, name)
    ends = {tuple(c.anchor) + tuple(c.attachment) for c in r.cables}
    mirrored = {(0.72 - c.anchor[0], *c.anchor[1:], *(M @ c.attachment)) for c in r.cables}
    assert {tuple(np.round(e, 12)) for e in ends} == {tuple(np.round(e, 12)) for e in mirrored}
    assert r.pose.position[0] == 0.36 and r.platform.center_of_mass[0] == 0.0


def test_feasible_over_a_useful_lE_range():
    r = load_example("two_actuators")
    for lE in (0.12, 0.16, 0.2):  # the file's comment: feasible for about 0.10..0.22 m
        eq = solve_robot(r, lE=lE)
        assert eq.feasible, (lE, eq.reason)
    assert not solve_robot(r, lE=0.05).feasible  # the spring leaves its range below
