"""EE1's stiffness matrix, its workspace criterion and natural frequencies (issue 24 item 4).

Oracles: the stiffness of a cable written by hand (a planar point mass: ``k u u^T + t/l (I - u
u^T)``; a spatial platform: the axial, geometric and weight terms derived from ``w = t [u; p x
u]``), central finite differences of :func:`cdpr.fk.elastic_fk` (a change of the external wrench
or of an unstretched length, the pose's change measured: ``K dq = dw``), per-pose eigenvalues for
the criterion, scipy's generalized symmetric eigen-solver with the mass matrix written here, and
the free response of the linearised equations of motion integrated by scipy.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import cdpr
from cdpr import Cable, Platform, Pose, Robot
from cdpr.fk import elastic_fk
from cdpr.rotations import euler_to_matrix
from cdpr.statics import natural_frequencies, solve_robot, stiffness_matrix
from cdpr.statics.stiffness import directional_stiffness
from cdpr.workspace import PoseGrid, StiffnessCriterion, compute_map


def skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def vee_rotation(Ra, Rb):
    """Small rotation vector [rad] of ``Ra Rb^T`` (its skew part)."""
    A = Ra @ Rb.T
    return 0.5 * np.array([A[2, 1] - A[1, 2], A[0, 2] - A[2, 0], A[1, 0] - A[0, 1]])


def point_mass(EA=2000.0):
    anchors = [(1.0, 1.0), (-1.2, 0.9), (-1.0, -1.1), (0.9, -1.0)]
    cables = tuple(Cable(f"c{i}", np.array([x, y, 0.0]), np.zeros(3), EA=EA, tension_min=1.0,
                         tension_max=500.0) for i, (x, y) in enumerate(anchors))
    platform = Platform(2.0, np.zeros(3), np.diag([1e-3, 1e-3, 1e-3]), Pose(np.zeros(3), np.eye(3)))
    return Robot("point4", cables, platform, gravity=np.array([0.0, -9.81, 0.0]),
                 motion_pattern="2T")


def equilibrium(robot, pose, **kw):
    eq = solve_robot(robot, pose, **kw)
    assert eq.feasible, eq.reason
    return eq


def test_point_mass_equals_the_hand_derived_cable_stiffness():
    robot = point_mass()
    pose = Pose(np.array([0.15, -0.1, 0.0]), np.eye(3))
    eq = equilibrium(robot, pose)
    t = eq.tensions
    K = stiffness_matrix(robot, pose, t)
    hand = np.zeros((3, 3))
    for c, ti in zip(robot.cables, t, strict=True):
        d = c.anchor - pose.position
        length = np.linalg.norm(d)
        u = d / length
        k = c.EA / (length / (1 + ti / c.EA))  # EA / L0, L0 from t = EA (l / L0 - 1)
        hand += k * np.outer(u, u) + ti / length * (np.eye(3) - np.outer(u, u))
    assert np.allclose(K[:3, :3], hand, rtol=1e-12, atol=1e-9)
    assert np.allclose(K[3:], 0.0, atol=1e-9) and np.allclose(K[:, 3:], 0.0, atol=1e-9)
    assert hand[2, 2] > 0  # out of the plane only the tension-dependent term holds it


def hand_spatial(robot, pose, t):
    """K of a platform on point-anchored cables, from w_i = t_i [u_i; p_i x u_i] and the weight.

    With dq = [dO', dtheta], dp_i = dtheta x p_i: dl = -u^T G^T dq, du = -(I - u u^T) G^T dq / l,
    d(p x u) adds skew(u) skew(p) dtheta, the weight's moment skew(f) skew(c) dtheta.
    """
    hand = np.zeros((6, 6))
    for c, ti in zip(robot.cables, t, strict=True):
        p = pose.rotation @ c.attachment
        d = c.anchor - pose.position - p
        length = np.linalg.norm(d)
        u = d / length
        G = np.vstack([np.eye(3), skew(p)])  # wrench column = G u
        k = c.EA * (1 + ti / c.EA) / length  # EA / L0
        hand += k * G @ np.outer(u, u) @ G.T + ti / length * G @ (np.eye(3) - np.outer(u, u)) @ G.T
        hand[3:, 3:] -= ti * skew(u) @ skew(p)
    f = robot.platform.mass * robot.gravity
    hand[3:, 3:] -= skew(f) @ skew(pose.rotation @ robot.platform.center_of_mass)
    return hand


def test_spatial_platform_equals_the_hand_derived_formula():
    robot = cdpr.load_example("cogiro")
    assert all(c.pulley is None for c in robot.cables)
    pose = Pose(robot.pose.position + np.array([0.3, -0.2, 0.1]),
                np.asarray(euler_to_matrix([0.05, -0.04, 0.08])))
    t = equilibrium(robot, pose).tensions
    K, hand = stiffness_matrix(robot, pose, t), hand_spatial(robot, pose, t)
    assert np.allclose(K, hand, rtol=1e-10, atol=1e-10 * np.abs(hand).max())
    assert np.abs(K - K.T).max() < 1e-10 * np.abs(K).max()  # conservative, at an equilibrium
    assert np.linalg.eigvalsh(K).min() > 0


@settings(max_examples=25, deadline=None)
@given(st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3),
       st.lists(st.floats(-0.15, 0.15), min_size=3, max_size=3))
def test_hand_formula_and_symmetry_over_random_poses(offset, angles):
    robot = cdpr.load_example("cogiro")
    pose = Pose(robot.pose.position + np.array(offset), np.asarray(euler_to_matrix(angles)))
    eq = solve_robot(robot, pose)
    assume(eq.residual < 1e-9)  # the tensions balance EE1 (bounds aside)
    K = stiffness_matrix(robot, pose, eq.tensions)
    hand = hand_spatial(robot, pose, eq.tensions)
    assert np.allclose(K, hand, rtol=1e-9, atol=1e-9 * np.abs(hand).max())
    assert np.abs(K - K.T).max() < 1e-9 * np.abs(K).max()


def _fd_pose(fk_plus, fk_minus, h):
    dq = np.r_[fk_plus.pose.position - fk_minus.pose.position,
               vee_rotation(fk_plus.pose.rotation, fk_minus.pose.rotation)]
    return dq / (2 * h)


def test_inverse_is_the_elastic_fk_pose_change_per_external_wrench():
    """Perturb gravity (a force at the centre of mass) and the centre of mass (a moment)."""
    robot = cdpr.load_example("cogiro")
    pose = Pose(robot.pose.position + np.array([0.2, 0.1, -0.1]), robot.pose.rotation)
    eq = equilibrium(robot, pose)
    t = eq.tensions
    L0 = np.array([kin / (1 + ti / c.EA) for c, kin, ti in
                   zip(robot.cables, cdpr.robot_kinematics(robot, pose).lengths, t, strict=True)])
    base = elastic_fk(robot, L0, start=pose)
    assert np.allclose(base.pose.position, pose.position, atol=1e-8)
    K = stiffness_matrix(robot, pose, t)
    m, c = robot.platform.mass, robot.platform.center_of_mass
    h = 1e-4
    dQ, dW = [], []
    for axis in range(3):  # gravity + dg: force m dg at the centre of mass
        e = np.eye(3)[axis]
        runs = [elastic_fk(replace(robot, gravity=robot.gravity + s * h * e), L0, start=pose)
                for s in (1, -1)]
        dQ.append(_fd_pose(*runs, h))
        dW.append(np.r_[m * e, np.cross(pose.rotation @ c, m * e)])
    for axis in range(2):  # centre of mass + dc (not along gravity): moment (R dc) x m g
        e = np.eye(3)[axis]
        runs = [elastic_fk(replace(robot, platform=replace(robot.platform,
                                                          center_of_mass=c + s * h * e)),
                           L0, start=pose) for s in (1, -1)]
        dQ.append(_fd_pose(*runs, h))
        dW.append(np.r_[np.zeros(3), np.cross(pose.rotation @ e, m * robot.gravity)])
    dQ, dW = np.array(dQ).T, np.array(dW).T
    assert np.linalg.matrix_rank(dW) == 5
    # K dq = dw: K^-1 = d pose / d wrench
    assert np.abs(np.linalg.solve(K, dW) - dQ).max() < 1e-6 * np.abs(dQ).max()


def with_pulleys_at_B(robot):
    for a in robot.actuators:
        robot = robot.replace_actuator(a.name, pulley_axis=np.array([0.0, 0.0, 1.0]),
                                       pulley_radius=0.005)
    return robot


@pytest.mark.parametrize("pulleys", [False, True])
def test_compliant_actuator_against_elastic_fk(pulleys):
    """A robot with compliant actuators: node C, EE2 on its rod, springs in series.

    Shortening cable i by dL0 at a fixed pose changes the net wrench by ``W_i dt_i`` with
    ``dt_i = -EA l / L0^2 dL0`` (t = EA (l / L0 - 1); the actuators do not see L0), so the
    pose moves by ``K^-1 W_i dt_i``; a heavier EE1 or a moved centre of mass adds the external
    wrench ``[dm g; c x dm g]`` or ``[0; (R dc) x m g]``.
    """
    robot = cdpr.load_example("two_actuators")
    robot = with_pulleys_at_B(robot) if pulleys else robot
    pose = robot.pose
    eq = equilibrium(robot, pose, lE=0.1)
    nc = len(robot.cables)
    t = eq.tensions[:nc]
    lB0 = [float(s.lB0) for s in eq.actuators]
    kin = cdpr.robot_kinematics(robot, pose)
    L0 = kin.lengths / (1 + t / np.array([c.EA for c in robot.cables]))
    K = stiffness_matrix(robot, pose, t, eq.actuators)
    base = elastic_fk(robot, L0, lB0, start=pose)
    assert np.abs(base.pose.position - pose.position).max() < 1e-8
    assert np.allclose(stiffness_matrix(robot, pose, base.tensions, base.actuator, lB0=lB0,
                                        unstretched=L0), K, rtol=1e-6, atol=1e-6)
    h = 1e-6
    dQ, dW = [], []
    for i, c in enumerate(robot.cables):
        e = np.eye(nc)[i] * h
        runs = [elastic_fk(robot, L0 + s * e, lB0, start=pose) for s in (1, -1)]
        dQ.append(_fd_pose(*runs, h))
        dW.append(kin.W[:, i] * (-c.EA * kin.lengths[i] / L0[i] ** 2))
    dQ, dW = np.array(dQ).T, np.array(dW).T
    assert np.linalg.matrix_rank(dW) == 6
    assert np.abs(np.linalg.solve(K, dW) - dQ).max() < 1e-5 * np.abs(dQ).max()
    if not pulleys:  # an external wrench: EE1's weight and its moment
        m, c, g, h = robot.platform.mass, robot.platform.center_of_mass, robot.gravity, 1e-4
        platforms = [(replace(robot.platform, mass=m + h), replace(robot.platform, mass=m - h),
                      np.r_[g, np.cross(pose.rotation @ c, g)])]
        for e in np.eye(3)[:2]:
            platforms.append((replace(robot.platform, center_of_mass=c + h * e),
                              replace(robot.platform, center_of_mass=c - h * e),
                              np.r_[np.zeros(3), np.cross(pose.rotation @ e, m * g)]))
        dQ = np.array([_fd_pose(*(elastic_fk(replace(robot, platform=p), L0, lB0, start=pose)
                                  for p in (plus, minus)), h)
                       for plus, minus, _ in platforms]).T
        dW = np.array([w for *_, w in platforms]).T
        assert np.abs(np.linalg.solve(K, dW) - dQ).max() < 1e-6 * np.abs(dQ).max()
    # the actuators matter: without their branches the stiffness differs
    bare = replace(robot, actuators=())
    assert np.abs(stiffness_matrix(bare, pose, t, tol=np.inf) - K).max() > 1e-3 * np.abs(K).max()
    assert np.abs(K - K.T).max() < 1e-9 * np.abs(K).max()
    if pulleys:  # the pulleys at B matter too
        plain = cdpr.load_example("two_actuators")
        eq0 = equilibrium(plain, pose, lE=0.1)
        K0 = stiffness_matrix(plain, pose, eq0.tensions[:nc], eq0.actuators)
        assert np.abs(K0 - K).max() > 1e-5 * np.abs(K).max()  # 1.7e-4 measured


def test_pulleys_enter_through_the_one_model():
    robot = cdpr.load_example("cogiro")
    axis = np.array([0.0, 0.0, 1.0])
    pulleyed = replace(robot, cables=tuple(replace(c, pulley_axis=axis, pulley_radius=0.05)
                                           for c in robot.cables))
    pose = robot.pose
    eq = equilibrium(pulleyed, pose)
    K = stiffness_matrix(pulleyed, pose, eq.tensions)
    L0 = np.array([kin / (1 + ti / c.EA) for c, kin, ti in
                   zip(pulleyed.cables, cdpr.robot_kinematics(pulleyed, pose).lengths,
                       eq.tensions, strict=True)])
    h = 1e-6
    dQ, dW = [], []
    kin = cdpr.robot_kinematics(pulleyed, pose)
    for i, c in enumerate(pulleyed.cables):
        runs = [elastic_fk(pulleyed, L0 + s * h * np.eye(8)[i], start=pose) for s in (1, -1)]
        dQ.append(_fd_pose(*runs, h))
        dW.append(kin.W[:, i] * (-c.EA * kin.lengths[i] / L0[i] ** 2))
    dQ, dW = np.array(dQ).T, np.array(dW).T
    assert np.abs(np.linalg.solve(K, dW) - dQ).max() < 1e-5 * np.abs(dQ).max()
    assert np.abs(K - stiffness_matrix(robot, pose, solve_robot(robot, pose).tensions)).max() > 1.0


def test_bad_input_is_refused():
    robot = cdpr.load_example("cogiro")
    eq = equilibrium(robot, robot.pose)
    with pytest.raises(cdpr.InvalidInputError, match="equilibrium"):
        stiffness_matrix(robot, robot.pose, eq.tensions * 1.1)
    with pytest.raises(cdpr.InvalidInputError, match="tensions"):
        stiffness_matrix(robot, robot.pose, eq.tensions[:3])
    with pytest.raises(cdpr.InvalidInputError, match="states"):
        stiffness_matrix(robot, robot.pose, eq.tensions, np.zeros(7))
    two = cdpr.load_example("two_actuators")
    with pytest.raises(cdpr.InvalidInputError, match="states"):
        stiffness_matrix(two, two.pose, np.zeros(len(two.cables)))
    with pytest.raises(cdpr.InvalidInputError, match="stiffness"):
        natural_frequencies(robot, np.triu(np.ones((6, 6))))
    with pytest.raises(cdpr.InvalidInputError, match="direction"):
        directional_stiffness(robot, stiffness_matrix(robot, robot.pose, eq.tensions), [1, 0])
    with pytest.raises(cdpr.InvalidInputError, match="min_eigenvalue"):
        StiffnessCriterion(min_eigenvalue=float("nan"))


def mass_matrix_here(robot, pose):
    """[v_O', omega] -> momentum: T = m/2 |v + omega x c|^2 + omega^T I_c omega / 2."""
    m, R = robot.platform.mass, pose.rotation
    c = R @ robot.platform.center_of_mass
    Ic = R @ robot.platform.inertia @ R.T
    J = np.hstack([np.eye(3), -skew(c)])  # velocity of the centre of mass
    return m * J.T @ J + np.block([[np.zeros((3, 3)), np.zeros((3, 3))],
                                   [np.zeros((3, 3)), Ic]])


def test_natural_frequencies_against_scipy_and_the_free_response():
    robot = cdpr.load_example("cogiro")
    pose = Pose(robot.pose.position + np.array([0.1, 0.0, 0.2]), robot.pose.rotation)
    K = stiffness_matrix(robot, pose, equilibrium(robot, pose).tensions)
    f, modes = natural_frequencies(robot, K, pose)
    M = mass_matrix_here(robot, pose)
    lam = scipy.linalg.eigh(K, M, eigvals_only=True)
    assert np.allclose(f, np.sqrt(lam) / (2 * np.pi), rtol=1e-10)
    assert np.allclose(modes.T @ M @ modes, np.eye(6), atol=1e-9)
    assert np.allclose(K @ modes, M @ modes * (2 * np.pi * f) ** 2, rtol=1e-8,
                       atol=1e-8 * np.abs(K).max())
    # free response of the nonlinear platform (numpy cable forces t = EA (l / L0 - 1), no K) from
    # a 1 mm push along x: small amplitude, so M [dv; domega] = w(q) (velocity terms dropped)
    anchors = np.array([c.anchor for c in robot.cables])
    att = np.array([c.attachment for c in robot.cables])
    EA = np.array([c.EA for c in robot.cables])
    t = equilibrium(robot, pose).tensions
    L0 = np.linalg.norm(anchors - pose.position - att @ pose.rotation.T, axis=1) / (1 + t / EA)
    m, c_M, g = robot.platform.mass, robot.platform.center_of_mass, robot.gravity

    def wrench(q):
        R = Rotation.from_rotvec(q[3:]).as_matrix() @ pose.rotation
        b = att @ R.T
        d = anchors - pose.position - q[:3] - b
        length = np.linalg.norm(d, axis=1)
        force = (EA * (length / L0 - 1))[:, None] * d / length[:, None]
        return np.r_[force.sum(0) + m * g, np.cross(b, force).sum(0) + np.cross(R @ c_M, m * g)]

    assert np.abs(wrench(np.zeros(6))).max() < 1e-9
    Minv = np.linalg.inv(M)
    T, n = 100.0, 2**11
    ts = np.linspace(0.0, T, n, endpoint=False)
    sol = scipy.integrate.solve_ivp(lambda _, y: np.r_[y[6:], Minv @ wrench(y[:6])], (0, T),
                                    np.r_[1e-3, np.zeros(11)], t_eval=ts, rtol=1e-8, atol=1e-12,
                                    method="DOP853")
    weight = np.abs(modes * (modes.T @ M[:, 0])) / f  # each mode's share of each coordinate
    peaks = []
    for k in (0, 5):  # along x and the rotation about z: the spectrum's peak
        spectrum = np.abs(np.fft.rfft(sol.y[k] * np.hanning(n), 8 * n))
        peak = np.fft.rfftfreq(8 * n, ts[1])[np.argmax(spectrum)]
        assert abs(peak - f[np.argmax(weight[k])]) <= 0.5 / T
        peaks.append(peak)
    assert abs(peaks[0] - peaks[1]) > 0.1  # two different modes


def test_planar_frequencies_on_the_pattern_coordinates():
    robot = point_mass()
    pose = Pose(np.array([0.1, 0.05, 0.0]), np.eye(3))
    K = stiffness_matrix(robot, pose, equilibrium(robot, pose).tensions)
    f, modes = natural_frequencies(robot, K, pose)
    assert f.shape == (2,) and modes.shape == (6, 2)
    lam = scipy.linalg.eigh(K[:2, :2], robot.platform.mass * np.eye(2), eigvals_only=True)
    assert np.allclose(f, np.sqrt(lam) / (2 * np.pi), rtol=1e-10)


def test_criterion_on_a_small_grid_against_per_pose_eigenvalues():
    robot = cdpr.load_example("planar4")
    grid = PoseGrid.slice(robot, "z", 0.0, 0.2, bounds=((-1, 1), (-1, 1), (-1, 1)))
    P = grid.poses()
    direct = np.full(len(P), np.nan)
    S = np.eye(6)[[0, 1, 5]]  # 1R2T: x, y and the rotation about z
    for k, row in enumerate(P):
        pose = Pose(row[:3], row[3:12].reshape(3, 3, order="F"))
        eq = solve_robot(robot, pose)
        if eq.feasible:
            D = np.diag([1, 1, 1, 2, 2, 2.0])  # length 0.5 m
            direct[k] = np.linalg.eigvalsh(S @ D @ stiffness_matrix(robot, pose, eq.tensions)
                                           @ D @ S.T).min()
    ok = np.isfinite(direct)
    assert ok.sum() >= 10
    values = np.unique(np.round(direct[ok], 6))
    bound = float(values[len(values) // 2 - 1: len(values) // 2 + 1].mean())  # between values
    crit = StiffnessCriterion(min_eigenvalue=bound, length=0.5)
    assert np.allclose(crit.values(robot, P), direct, rtol=1e-9, equal_nan=True)
    mp = compute_map(robot, grid, progress=False, criteria=[crit])
    base = compute_map(robot, grid, progress=False)
    flat = mp.feasible.ravel()
    expect = base.feasible.ravel() & (np.where(ok, direct, -np.inf) >= bound)
    assert np.array_equal(flat, expect)
    assert flat.any() and (base.feasible.ravel() & ~flat).any()
    assert mp.criteria_names == ("stiffness",)
    # the stiffness along y (gravity's axis), the rotation free: 1 / (e_y^T K_r^-1 e_y)
    along = StiffnessCriterion(min_eigenvalue=0.0, direction=[0, 1, 0], length=0.5)
    expect = []
    for row in P:
        pose = Pose(row[:3], row[3:12].reshape(3, 3, order="F"))
        eq = solve_robot(robot, pose)
        if not eq.feasible:
            expect.append(np.nan)
            continue
        D = np.diag([1, 1, 1, 2, 2, 2.0])
        Kr = S @ D @ stiffness_matrix(robot, pose, eq.tensions) @ D @ S.T
        expect.append(1.0 / np.linalg.inv(Kr)[1, 1])
    assert np.allclose(along.values(robot, P), expect, rtol=1e-9, equal_nan=True)
    assert np.all(np.array(expect)[ok] >= direct[ok] * (1 - 1e-12))  # >= the smallest eigenvalue


def test_criterion_on_a_robot_with_compliant_actuators():
    robot = cdpr.load_example("two_actuators")
    grid = PoseGrid.slice(robot, "z", robot.pose.position[2], 0.1, margin=0.3)
    P = grid.poses()
    direct = []
    for row in P:
        pose = Pose(row[:3], row[3:12].reshape(3, 3, order="F"))
        eq = equilibrium(robot, pose, lE=0.1)
        K = stiffness_matrix(robot, pose, eq.tensions[:len(robot.cables)], eq.actuators)
        D = np.diag([1, 1, 1, 2, 2, 2.0])
        direct.append(np.linalg.eigvalsh(D @ K @ D).min())
    direct = np.array(direct)
    assert len(direct) == 3 and np.ptp(direct) > 1.0
    bound = float(np.sort(direct)[:2].mean())  # between two poses' values
    mp = compute_map(robot, grid, lE=0.1, progress=False,
                     criteria=[StiffnessCriterion(min_eigenvalue=bound, length=0.5)])
    assert np.array_equal(mp.feasible.ravel(), direct >= bound)
    with pytest.raises(cdpr.InvalidInputError, match="lE"):
        StiffnessCriterion(min_eigenvalue=bound).evaluate(robot, P)
