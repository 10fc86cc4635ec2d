"""The whole robot's equilibrium (EE1 + EE2): :mod:`cdpr.statics.equilibrium` and ``cdpr tensions``.

The coupling is checked independently of the module's own wrench bookkeeping: the net force and
moment on the combined body EE1 + EE2 are summed here from the points and tensions returned.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
import qpsolvers

from cdpr import InfeasibleTensionError, InvalidInputError, Pose, UnknownMethodError, load_example
from cdpr.actuator import ActuatorSolver
from cdpr.cli import COMMANDS, build_parser, main
from cdpr.kinematics import gravity_wrench, robot_kinematics
from cdpr.statics import actuator_wrench, external_wrench, robot_wrench_matrices, solve_robot
from cdpr.statics.wrench import pose_array
from cdpr.tensions import DEFAULT_TOL

#: Net wrench on EE1 + EE2 and the rod reaction's axial part [N, N m] (the issue's target).
BALANCE_TOL = 1e-9
#: Agreement of two QP backends, or of a QP and the exact segment, on the same strictly convex
#: problem [N]: the backends are run at 1e-10 but stop on their own criteria.
QP_AGREEMENT_TOL = 1e-6
#: lE [m] inside the eight_cable actuator's usable range at the nominal pose (spring linear).
LE_VALID = (0.19, 0.21, 0.23)


@pytest.fixture(scope="module")
def eight():
    return load_example("eight_cable")


@pytest.fixture(scope="module")
def two_actuators(eight):
    """eight_cable with a second, mirrored compliant actuator (m = 9, one free redundancy)."""
    a = eight.actuators[0]
    b = dataclasses.replace(a, name="second", B=np.array([0.697, 0.953, 0.902]),
                            A=np.array([0.045, -0.07, -0.047]), E=np.array([0.0, 0.03, -0.03]))
    return dataclasses.replace(eight, actuators=(a, b))


def net_wrench(robot, eq):
    """Net force [N] and moment about {F}'s origin [N m] on EE1 + EE2, built from scratch."""
    pose = eq.pose
    force, moment = np.zeros(3), np.zeros(3)

    def add(f, at):
        nonlocal force, moment
        force = force + f
        moment = moment + np.cross(at, f)

    add(robot.platform.mass * robot.gravity, pose.to_frame(robot.platform.center_of_mass))
    for c in robot.cables:
        at = pose.to_frame(c.attachment)
        u = (c.anchor - at) / np.linalg.norm(c.anchor - at)
        add(eq.cable(c.name).tension * u, at)
    for a, st in zip(robot.actuators, eq.actuators, strict=True):
        C, D = np.asarray(st.C), np.asarray(st.D)
        A = pose.to_frame(a.A)
        # EE2's point D on the rod, recomputed from the pose and lE
        np.testing.assert_allclose(D, pose.to_frame(a.E) + float(st.lE) * (pose.rotation
                                                                         @ a.rod_axis),
                                   atol=1e-12)
        tA = eq.cable(f"{a.name}/C-A").tension
        tD = eq.cable(f"{a.name}/C-D").tension
        assert tA == pytest.approx(float(a.tension_A(st.lA)), abs=1e-12)  # eq. 4, imposed
        assert tD == float(st.tension_D)
        add(tA * (C - A) / np.linalg.norm(C - A), A)
        add(tD * (C - D) / np.linalg.norm(C - D), D)
        add(a.mass_EE2 * robot.gravity, D)
    return force, moment


# -------------------------------------------------------------------------------------------
# Coupling: the whole robot's balance, the rod's reaction


@pytest.mark.parametrize("lE", LE_VALID)
@pytest.mark.parametrize("position, euler", [
    ((0.355, 0.447, 0.622), (0.0, 0.0, 0.0)),
    ((0.34, 0.47, 0.60), (0.05, -0.04, 0.1)),
])
def test_net_wrench_on_EE1_plus_EE2_is_zero(eight, lE, position, euler):
    eq = solve_robot(eight, Pose.from_euler(position, euler), lE=lE)
    assert eq.feasible, eq.reason
    force, moment = net_wrench(eight, eq)
    assert np.abs(force).max() <= BALANCE_TOL
    assert np.abs(moment).max() <= BALANCE_TOL
    assert eq.residual <= BALANCE_TOL


def test_net_wrench_prediction_mode(eight):
    eq = solve_robot(eight, lB0=0.65)
    force, moment = net_wrench(eight, eq)
    assert np.abs(np.r_[force, moment]).max() <= BALANCE_TOL
    assert float(eq.state.lB0) == 0.65


def test_net_wrench_two_actuators(two_actuators):
    eq = solve_robot(two_actuators, lE={"compliant": 0.2, "second": 0.23})
    assert eq.feasible, eq.reason
    assert eq.segment is not None  # m - 6 - 2 == 1
    force, moment = net_wrench(two_actuators, eq)
    assert np.abs(np.r_[force, moment]).max() <= BALANCE_TOL
    assert [float(s.lE) for s in eq.actuators] == pytest.approx([0.2, 0.23], abs=1e-12)


def test_net_wrench_detects_a_missing_force(eight):
    """The balance check can fail: dropping EE2's weight leaves m2 g unbalanced."""
    eq = solve_robot(eight, lE=0.21)
    light = eight.replace_actuator(mass_EE2=0.0)
    force, _ = net_wrench(light, eq)
    assert np.linalg.norm(force) == pytest.approx(0.3 * 9.81, rel=1e-9)


@pytest.mark.parametrize("lE", LE_VALID)
def test_rod_reaction_is_internal(eight, lE):
    pose = Pose.from_euler((0.34, 0.47, 0.60), (0.05, -0.04, 0.1))
    eq = solve_robot(eight, pose, lE=lE)
    st, a = eq.state, eight.actuators[0]
    rod = pose.rotation @ a.rod_axis
    C, D = np.asarray(st.C), np.asarray(st.D)
    f = float(st.tension_D) * (C - D) / np.linalg.norm(C - D) + a.mass_EE2 * eight.gravity
    assert abs(f @ rod) <= BALANCE_TOL  # no friction: EE2 pushes EE1 perpendicular to the rod
    w = actuator_wrench(eight, pose, st)[0]
    np.testing.assert_allclose(w[:3], f, atol=1e-12)
    np.testing.assert_allclose(w[3:], np.cross(D - pose.position, f), atol=1e-12)
    assert abs(w[:3] @ rod) <= BALANCE_TOL


# -------------------------------------------------------------------------------------------
# Tension distribution


@pytest.mark.parametrize("solver", qpsolvers.available_solvers)
@pytest.mark.parametrize("lE", LE_VALID)
def test_every_solver_feasible_within_bounds(eight, solver, lE):
    eq = solve_robot(eight, lE=lE, solver=solver)
    assert eq.feasible, eq.reason
    assert eq.residual <= DEFAULT_TOL
    for c in eq.cables:
        assert c.within_bounds, c
        assert c.tension_min - DEFAULT_TOL <= c.tension <= c.tension_max + DEFAULT_TOL
    ref = solve_robot(eight, lE=lE, solver="osqp")
    # min-norm is strictly convex: one answer whatever the backend
    np.testing.assert_allclose(eq.tensions, ref.tensions, atol=QP_AGREEMENT_TOL)


@pytest.mark.parametrize("lE", LE_VALID)
def test_segment_ends_agree_with_qp(eight, lE):
    eq = solve_robot(eight, lE=lE)
    seg = eq.segment
    assert seg is not None and bool(seg.feasible)
    assert eq.margin == pytest.approx(float(seg.margin), abs=1e-12)
    lam_qp = float(seg.direction @ (eq.tensions - seg.particular))
    assert float(seg.lambda_min) - QP_AGREEMENT_TOL <= lam_qp <= float(seg.lambda_max) + \
        QP_AGREEMENT_TOL
    # the QP closest to a reference far beyond an end of the line stops at that end
    for end, beyond in ((seg.tensions_max, float(seg.lambda_max) + 50.0),
                        (seg.tensions_min, float(seg.lambda_min) - 50.0)):
        far = solve_robot(eight, lE=lE, objective="reference",
                          reference=seg.tensions(beyond))
        assert far.feasible, far.reason
        np.testing.assert_allclose(far.tensions, end, atol=QP_AGREEMENT_TOL)


def test_infeasible_pose_outside_the_frame(eight):
    pose = Pose.from_euler((0.8, 0.447, 0.622))
    eq = solve_robot(eight, pose, lE=0.21)
    assert not eq.feasible
    assert "tension distribution" in eq.reason
    assert eq.margin < 0
    with pytest.raises(InfeasibleTensionError) as err:
        solve_robot(eight, pose, lE=0.21, strict=True)
    assert err.value.reason == eq.reason


def test_infeasible_tight_bounds(eight):
    tight = dataclasses.replace(
        eight, cables=tuple(dataclasses.replace(c, tension_max=1.5) for c in eight.cables))
    eq = solve_robot(tight, lE=0.21)
    assert not eq.feasible and "bound" in eq.reason
    with pytest.raises(InfeasibleTensionError):
        solve_robot(tight, lE=0.21, strict=True)


def test_winch_tension_limit(eight):
    weak = eight.replace_actuator(tension_max=1.0)
    eq = solve_robot(weak, lE=0.23)
    assert not eq.feasible and "winch" in eq.reason
    assert not eq.cable("compliant/B-C").within_bounds
    with pytest.raises(InfeasibleTensionError):
        solve_robot(weak, lE=0.23, strict=True)


def test_cable_lengths(eight):
    eq = solve_robot(eight, lE=0.21)
    kin = robot_kinematics(eight)
    np.testing.assert_allclose([eq.cable(n).length for n in kin.names], kin.lengths, atol=1e-15)
    st = eq.state
    assert eq.cable("compliant/C-A").length == float(st.lA)
    assert eq.cable("compliant/B-C").length == float(st.lB)
    assert eq.cable("compliant/C-D").length == float(st.lD)
    assert len(eq.cables) == len(eight.cables) + 3


# -------------------------------------------------------------------------------------------
# Vectorised building blocks


def _poses(n, seed=7):
    rng = np.random.default_rng(seed)
    return [Pose.from_euler(np.array([0.355, 0.447, 0.622]) + rng.uniform(-0.03, 0.03, 3),
                            rng.uniform(-0.08, 0.08, 3)) for _ in range(n)]


def test_vectorised_equals_per_pose(eight):
    poses = _poses(6)
    P = np.array([p.as_vector() for p in poses])
    states = ActuatorSolver(eight).batch(np.full(6, 0.21), mode="inverse", poses=P)
    assert np.all(states.valid)
    W = robot_wrench_matrices(eight, P, states)
    w_ext = external_wrench(eight, poses)
    w_act = actuator_wrench(eight, P, states)
    assert W.shape == (6, 6, eight.m) and w_ext.shape == w_act.shape == (6, 6)
    np.testing.assert_array_equal(W, robot_wrench_matrices(eight, poses, {"compliant":
                                                                          states.C}))
    a = eight.actuators[0]
    for i, pose in enumerate(poses):
        kin = robot_kinematics(eight, pose)
        np.testing.assert_allclose(W[i, :, :7], kin.W, atol=1e-14)
        A = pose.to_frame(a.A)
        u = (states.C[i] - A) / np.linalg.norm(states.C[i] - A)
        np.testing.assert_allclose(W[i, :, 7], np.r_[u, np.cross(A - pose.position, u)],
                                   atol=1e-14)
        np.testing.assert_allclose(
            w_ext[i], gravity_wrench(eight.platform.mass, eight.platform.center_of_mass, pose,
                                     eight.gravity), atol=1e-14)
        one = solve_robot(eight, pose, lE=0.21)
        np.testing.assert_allclose(W[i], one.W, atol=1e-9)
        np.testing.assert_allclose(w_ext[i] + w_act[i], one.w, atol=1e-9)


def test_pose_array_forms(eight):
    poses = _poses(3)
    P = pose_array(poses)
    np.testing.assert_array_equal(pose_array(P), P)
    np.testing.assert_array_equal(pose_array(poses[0]), P[:1])
    np.testing.assert_array_equal(pose_array(P[0]), P[:1])


# -------------------------------------------------------------------------------------------
# A published robot


def test_cogiro_holds_its_weight():
    """CoGiRo (CASPR's 'original' set): no published tension distribution was found for it.

    Its physically checkable property: the minimum-norm tensions hold the platform's weight
    (W t + w = 0, recomputed with cdpr.kinematics) and every cable pulls within 100-5000 N. With
    those bounds inactive, the QP's answer is the unconstrained -W^+ w (eq. 2).
    """
    cogiro = load_example("cogiro")
    eq = solve_robot(cogiro)
    assert eq.feasible, eq.reason
    kin = robot_kinematics(cogiro)
    w = gravity_wrench(cogiro.platform.mass, cogiro.platform.center_of_mass, cogiro.pose,
                       cogiro.gravity)
    t = eq.tensions
    assert np.all(t > 0)
    assert np.abs(kin.W @ t + w).max() <= DEFAULT_TOL
    t_pinv = -np.linalg.pinv(kin.W) @ w
    assert np.all((t_pinv > 100.0) & (t_pinv < 5000.0))
    np.testing.assert_allclose(t, t_pinv, atol=QP_AGREEMENT_TOL)
    assert eq.actuators == () and eq.segment is None


# -------------------------------------------------------------------------------------------
# Bad input


def test_bad_input(eight):
    with pytest.raises(UnknownMethodError):
        solve_robot(eight, lE=0.21, solver="no-such-solver")
    with pytest.raises(UnknownMethodError):
        solve_robot(eight, lE=0.21, objective="max-norm")
    with pytest.raises(InvalidInputError):
        solve_robot(eight, lE=0.21, lB0=0.65)
    with pytest.raises(InvalidInputError):
        solve_robot(eight)
    with pytest.raises(InvalidInputError):
        solve_robot(eight, lE=float("nan"))
    with pytest.raises(InvalidInputError):
        solve_robot(eight, pose=(0.3, 0.4, 0.6), lE=0.21)
    with pytest.raises(InvalidInputError):
        Pose.from_euler((np.nan, 0.447, 0.622))
    with pytest.raises(InvalidInputError):
        solve_robot(load_example("cogiro"), lE=0.21)
    with pytest.raises(InvalidInputError):
        solve_robot(eight, lE=[0.2, 0.21])  # one actuator, two values
    P = eight.pose.as_vector()[None, :].copy()
    P[0, 1] = np.nan
    C = np.array([[0.2, 0.4, 0.6]])
    for f in (lambda: robot_wrench_matrices(eight, P, C), lambda: external_wrench(eight, P)):
        with pytest.raises(InvalidInputError):
            f()
    with pytest.raises(InvalidInputError):
        pose_array(np.ones((2, 12)))  # not rotations
    with pytest.raises(InvalidInputError):
        robot_wrench_matrices(eight, eight.pose, np.ones((2, 3)))  # 2 nodes for 1 pose


# -------------------------------------------------------------------------------------------
# CLI


def test_cli_registered():
    build_parser()
    assert "tensions" in COMMANDS


def test_cli_json(eight, capsys):
    rc = main(["tensions", "eight_cable", "--pose", "0.355", "0.447", "0.622", "0", "0", "0",
               "--lE", "0.21", "--json"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    eq = solve_robot(eight, lE=0.21)
    assert out["feasible"] is True and out["reason"] == ""
    assert out["margin_N"] == pytest.approx(eq.margin, abs=1e-12)
    assert [c["name"] for c in out["cables"]] == list(eq.names)
    np.testing.assert_allclose([c["tension_N"] for c in out["cables"]],
                               [c.tension for c in eq.cables], atol=1e-12)
    for c in out["cables"]:
        assert set(c) >= {"name", "length_m", "tension_N", "tension_bounds_N"}
    assert out["actuators"][0]["lE_m"] == pytest.approx(0.21, abs=1e-12)
    assert "segment" in out


def test_cli_lB0_text_and_options(capsys):
    rc = main(["tensions", "eight_cable", "--lB0", "0.65", "--solver", "clarabel"
               if "clarabel" in qpsolvers.available_solvers else "osqp",
               "--objective", "reference"])
    assert rc == 0
    text = capsys.readouterr().out
    assert "feasible: True" in text and "compliant/B-C" in text


def test_cli_errors(capsys):
    assert main(["tensions", "eight_cable", "--lE", "0.21", "--solver", "nope", "--json"]) == 2
    assert json.loads(capsys.readouterr().out)["error"] == "UnknownMethodError"
    assert main(["tensions", "eight_cable"]) == 2  # neither --lE nor --lB0
    assert "InvalidInputError" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["tensions", "eight_cable", "--lE", "0.2", "--lB0", "0.6"])
