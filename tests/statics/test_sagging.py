"""Whole-robot statics with sagging cables (:mod:`cdpr.statics.sagging`).

Oracles: Irvine's equations and EE1's balance written in numpy with the capacity margin maximised
by scipy's SLSQP (tests/sag_reference.py, nothing of cdpr's catenary code); the straight limit
(mass per length 0) against :func:`cdpr.statics.solve_robot` and the straight inverse kinematics.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from sag_reference import ROPE, balance, end_tensions, geometry, irvine, sag_margin, sagging

from cdpr import InvalidInputError, Pose, SingularGeometryError, load_example
from cdpr.statics import solve_robot
from cdpr.statics.sagging import solve_sagging


@pytest.fixture(scope="module")
def cogiro():
    return load_example("cogiro")


@pytest.fixture(scope="module")
def heavy(cogiro):
    return sagging(cogiro, **ROPE)


#: Random poses over CoGiRo's workspace (positions [m], Euler angles [rad]), a fixed seed.
POSES = np.c_[np.random.default_rng(25).uniform([-5, -3.5, 0.8, -0.15, -0.15, -0.3],
                                                [5, 3.5, 3.8, 0.15, 0.15, 0.3], (10, 6))]


@pytest.mark.parametrize("q", POSES.tolist())
def test_margin_and_equations_match_the_numpy_irvine_oracle(heavy, q):
    pose = Pose.from_euler(q[:3], q[3:])
    eq = solve_sagging(heavy, pose)
    w = ROPE["mass_per_length"] * 9.81
    # the answer satisfies Irvine's equations and EE1's balance written independently
    _, _, _, span, rise, _ = geometry(heavy, pose.position, pose.rotation)
    for i in range(8):
        r = irvine(eq.H[i], eq.V[i], span[i], rise[i], eq.unstretched[i], ROPE["EA"], w)
        assert np.abs(r).max() < 1e-9
    assert np.abs(balance(heavy, pose.position, pose.rotation, eq.H, eq.V)).max() < 1e-7
    Tb, Ta = end_tensions(eq.H, eq.V, eq.unstretched, w)
    np.testing.assert_allclose(eq.tension_attachment, Tb, rtol=1e-12)
    np.testing.assert_allclose(eq.tension_anchor, Ta, rtol=1e-12)
    # the capacity margin is the independent SLSQP optimum
    s, *_, res = sag_margin(heavy, pose.position, pose.rotation, eq.straight.tensions, **ROPE)
    assert res.violation < 1e-9
    assert eq.margin == pytest.approx(s, abs=1e-6 * 5000.0)
    assert eq.feasible == (s >= 0)
    if eq.feasible:  # the min-norm answer is within the bounds at both ends
        lo, hi = 100.0 - 1e-6, 5000.0 + 1e-6
        assert np.all((Tb >= lo) & (Ta >= lo) & (Tb <= hi) & (Ta <= hi))
        # the upper end (the anchor, above EE1 on CoGiRo) carries the larger tension
        assert np.all(Ta > Tb)


def test_straight_limit_is_solve_robot(cogiro):
    """mass_per_length = 0: the catenaries are straight elastic cables, solve_robot's answer."""
    stiff = dataclasses.replace(cogiro, cables=tuple(dataclasses.replace(c, EA=1.05e6)
                                                     for c in cogiro.cables))
    light = sagging(stiff, mass_per_length=0.0)
    for q in ([0.0, 0.0, 2.0], [2.5, -1.5, 3.0], [-3.0, 2.0, 1.2]):
        pose = Pose.from_euler(q, [0.02, -0.03, 0.05])
        ref = solve_robot(stiff, pose, solver="quadprog")
        eq = solve_sagging(light, pose)
        np.testing.assert_allclose(eq.tension_attachment, ref.tensions, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(eq.tension_anchor, ref.tensions, rtol=1e-9, atol=1e-9)
        assert eq.margin == pytest.approx(ref.margin, rel=1e-9, abs=1e-9)
        lengths = np.array([c.length for c in ref.cables])
        np.testing.assert_allclose(eq.unstretched, lengths / (1 + ref.tensions / 1.05e6),
                                   rtol=1e-12)


def test_sag_changes_the_answer(cogiro, heavy):
    """A heavy rope is not a straight one: the tensions move by about the cables' weight."""
    pose = Pose.from_euler([1.0, -0.5, 2.5], [0.0, 0.0, 0.0])
    eq = solve_sagging(heavy, pose)
    weight = 0.124 * 9.81 * eq.unstretched
    diff = eq.tension_anchor - eq.tension_attachment
    assert np.all(diff > 0) and np.all(diff < weight)
    assert np.abs(eq.tension_attachment - eq.straight.tensions).max() > 1.0


def test_partly_sagging_robot(cogiro):
    """One catenary among straight cables: the straight ones keep equal end tensions."""
    cables = list(cogiro.cables)
    cables[2] = dataclasses.replace(cables[2], model="catenary", **ROPE)
    robot = dataclasses.replace(cogiro, cables=tuple(cables))
    eq = solve_sagging(robot)
    assert eq.sagging.tolist() == [i == 2 for i in range(8)]
    straight = ~eq.sagging
    np.testing.assert_array_equal(eq.tension_anchor[straight], eq.tension_attachment[straight])
    assert eq.tension_anchor[2] > eq.tension_attachment[2]
    assert eq.feasible and eq.residual < 1e-8


def test_straight_cables_among_catenaries_obey_the_elastic_law(cogiro):
    """Every other cable a catenary: each straight one's L0 gives its tension at its chord by
    eq. 32 forward, ``t = EA (|b - a| / L0 - 1)`` (numpy geometry, tests/sag_reference.py)."""
    cables = tuple(dataclasses.replace(c, model="catenary", **ROPE) if i % 2 else c
                   for i, c in enumerate(cogiro.cables))
    robot = dataclasses.replace(cogiro, cables=cables)
    pose = Pose.from_euler([0.8, -0.4, 2.2], [0.04, -0.02, 0.08])
    eq = solve_sagging(robot, pose)
    a, b, *_ = geometry(robot, pose.position, pose.rotation)
    chord = np.linalg.norm(b - a, axis=1)
    st = ~eq.sagging
    assert st.sum() == 4 and eq.residual < 1e-8
    EA = np.array([c.EA for c in robot.cables])[st]
    np.testing.assert_allclose(EA * (chord[st] / eq.unstretched[st] - 1),
                               eq.tension_attachment[st], rtol=1e-9)


def test_straight_paths_refuse_sagging_cables_by_name(heavy):
    """solve_robot, elastic_fk and the stiffness never treat a catenary as straight."""
    from cdpr.fk import elastic_fk
    from cdpr.statics import stiffness_matrix

    with pytest.raises(InvalidInputError, match=r"cable 1.*solve_sagging"):
        solve_robot(heavy)
    with pytest.raises(InvalidInputError, match=r"cable 1.*sagging_fk"):
        elastic_fk(heavy, np.full(8, 10.0))
    with pytest.raises(InvalidInputError, match="cable 1"):
        stiffness_matrix(heavy, heavy.pose, np.full(8, 500.0))


def test_typed_errors(cogiro, heavy):
    with pytest.raises(InvalidInputError, match="pose"):
        solve_sagging(heavy, pose=[0.0, 0.0, 2.0])
    pulley = dataclasses.replace(heavy.cables[0], pulley_axis=np.array([0.0, 0.0, 1.0]),
                                 pulley_radius=0.05)
    with pytest.raises(InvalidInputError, match="pulley"):
        solve_sagging(dataclasses.replace(heavy, cables=(pulley, *heavy.cables[1:])))
    above = Pose.from_euler(cogiro.cables[0].anchor - cogiro.cables[0].attachment
                            - np.array([0.0, 0.0, 3.0]), [0.0, 0.0, 0.0])
    with pytest.raises(SingularGeometryError, match="vertical"):
        solve_sagging(heavy, above)


def test_infeasible_pose_has_a_reason(heavy):
    eq = solve_sagging(heavy, Pose.from_euler([6.5, 4.8, 1.0], [0.0, 0.0, 0.0]))
    assert not eq.feasible and "margin" in eq.reason and eq.margin < 0
    with pytest.raises(Exception, match="sagging"):
        eq.require()


def test_with_a_compliant_actuator():
    """eight_cable (7 cables + 1 actuator): the spring tension fixed at tau*, EE2's reaction in."""
    robot = load_example("eight_cable")
    ref = solve_robot(robot, lE=0.21, solver="quadprog")
    eq = solve_sagging(sagging(robot, mass_per_length=0.0), lE=0.21)
    np.testing.assert_allclose(eq.tension_attachment, ref.tensions[:7], rtol=1e-9, atol=1e-9)
    assert eq.feasible == ref.feasible
    heavy = solve_sagging(sagging(robot, mass_per_length=0.05), lE=0.21)
    assert heavy.residual < 1e-8
    assert float(heavy.actuators[0].tension_A) == float(ref.actuators[0].tension_A)
    assert np.abs(heavy.tension_attachment - ref.tensions[:7]).max() > 1e-3


def test_robot_without_ordinary_cables_is_refused():
    with pytest.raises(InvalidInputError, match="ordinary cables"):
        solve_sagging(load_example("sensors2018"), lE=0.2)


def test_unstretched_lengths_are_the_inverse_kinematics(heavy):
    """The distribution's L0 equal cdpr.kinematics.unstretched_lengths at its tensions at EE1
    (catcore's Newton inverse against this module's IPOPT answer)."""
    from cdpr.kinematics import unstretched_lengths

    pose = Pose.from_euler([1.0, -0.5, 2.5], [0.05, -0.03, 0.1])
    eq = solve_sagging(heavy, pose)
    np.testing.assert_allclose(unstretched_lengths(heavy, pose, eq.tension_attachment),
                               eq.unstretched, rtol=0, atol=1e-9)
