"""Kinematics checked against finite differences, hand computations, symmetry and numpy/scipy."""

import casadi as ca
import numpy as np
import pytest
import scipy.linalg
from conftest import rx, ry, rz
from scipy.spatial.transform import Rotation

from cdpr import Cable, Platform, Pose, Robot, SingularGeometryError, load_example
from cdpr.kinematics import (
    cable_kinematics,
    gravity_wrench,
    robot_kinematics,
    structure_matrix,
)
from cdpr.rotations import euler_to_matrix
from cdpr.tensions.closed_form import null_space, particular_solution

CORNERS = [(sx, sy, sz) for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]


def cube_robot(frame=1.0, platform=0.1, crossed=False):
    """8 cables from the corners of a cube (half side ``frame``) to the corners of a smaller cube.

    ``crossed`` swaps the attachments in x so that the robot is not a pure translation mechanism.
    """
    cables = []
    for sx, sy, sz in CORNERS:
        bx = -sx if crossed else sx
        cables.append(
            Cable(
                name=f"c{sx:+d}{sy:+d}{sz:+d}",
                anchor=(frame * sx, frame * sy, frame * sz),
                attachment=(platform * bx, platform * sy, platform * sz),
            )
        )
    pf = Platform(mass=1.0, center_of_mass=(0, 0, 0), inertia=(0.01, 0.01, 0.01),
                  pose=Pose.from_euler((0, 0, 0)))
    return Robot(name="cube", cables=tuple(cables), platform=pf)


def lengths_at(robot, position, rotation):
    return np.array(
        [np.linalg.norm(c.anchor - position - rotation @ c.attachment) for c in robot.cables]
    )


@pytest.mark.parametrize("crossed", [False, True])
def test_finite_differences_give_minus_W_transpose(crossed):
    robot = cube_robot(crossed=crossed)
    rng = np.random.default_rng(1)
    h = 1e-6
    for _ in range(5):
        x = rng.uniform(-0.3, 0.3, 3)
        R = Rotation.from_euler("XYZ", rng.uniform(-0.4, 0.4, 3)).as_matrix()
        kin = robot_kinematics(robot, Pose(x, R))
        J = np.zeros((robot.m, 6))
        for k in range(3):
            e = np.zeros(3)
            e[k] = h
            J[:, k] = (lengths_at(robot, x + e, R) - lengths_at(robot, x - e, R)) / (2 * h)
            # small rotation omega applied in {F}: R -> exp([omega]x) R
            Rp = Rotation.from_rotvec(e).as_matrix() @ R
            Rm = Rotation.from_rotvec(-e).as_matrix() @ R
            J[:, 3 + k] = (lengths_at(robot, x, Rp) - lengths_at(robot, x, Rm)) / (2 * h)
        np.testing.assert_allclose(J[:, :3], -kin.unit_vectors, atol=1e-8)
        np.testing.assert_allclose(J[:, 3:], -np.cross(kin.moment_arms, kin.unit_vectors),
                                   atol=1e-8)
        np.testing.assert_allclose(J, -kin.W.T, atol=1e-8)


def test_rows_by_hand():
    robot = cube_robot(crossed=True)
    x = np.array([0.1, -0.2, 0.05])
    R = rx(0.2) @ ry(-0.1) @ rz(0.3)
    kin = robot_kinematics(robot, Pose.from_euler(x, (0.2, -0.1, 0.3)))
    for i, c in enumerate(robot.cables):
        p = R @ c.attachment
        v = c.anchor - x - p
        L = np.sqrt(v @ v)
        u = v / L
        moment = np.array(
            [p[1] * u[2] - p[2] * u[1], p[2] * u[0] - p[0] * u[2], p[0] * u[1] - p[1] * u[0]]
        )
        assert kin.lengths[i] == pytest.approx(L, abs=1e-14)
        np.testing.assert_allclose(kin.unit_vectors[i], u, atol=1e-14)
        np.testing.assert_allclose(kin.moment_arms[i], p, atol=1e-14)
        np.testing.assert_allclose(kin.W[:3, i], u, atol=1e-14)
        np.testing.assert_allclose(kin.W[3:, i], moment, atol=1e-14)


def test_identity_pose_moment_is_b_cross_u():
    robot = cube_robot(crossed=True)
    kin = robot_kinematics(robot, Pose.from_euler((0.0, 0.0, 0.0)))
    for i, c in enumerate(robot.cables):
        b = c.attachment
        u = (c.anchor - b) / np.linalg.norm(c.anchor - b)
        np.testing.assert_allclose(kin.W[3:, i], np.cross(b, u), atol=1e-14)


def test_symmetric_pose_gives_equal_lengths():
    robot = cube_robot(frame=1.0, platform=0.1)
    kin = robot_kinematics(robot, Pose.from_euler((0, 0, 0)))
    # every cable joins (s, s, s) to (0.1 s, ...): length sqrt(3) * 0.9
    np.testing.assert_allclose(kin.lengths, np.sqrt(3) * 0.9, atol=1e-14)
    np.testing.assert_allclose(np.linalg.norm(kin.unit_vectors, axis=1), 1.0, atol=1e-14)


def test_mirrored_pose_gives_mirrored_lengths():
    robot = cube_robot(crossed=True)
    names = [c.name for c in robot.cables]
    x, a = np.array([0.12, -0.07, 0.2]), np.array([0.15, -0.25, 0.4])
    kin = robot_kinematics(robot, Pose.from_euler(x, a))
    # mirror in the plane y = 0: M = diag(1, -1, 1); M Rx(a) M = Rx(-a), M Ry(b) M = Ry(b),
    # M Rz(c) M = Rz(-c); cable at (sx, sy, sz) maps to the one at (sx, -sy, sz).
    mirrored = robot_kinematics(
        robot, Pose.from_euler(x * (1, -1, 1), a * (-1, 1, -1))
    )
    for i, (sx, sy, sz) in enumerate(CORNERS):
        j = names.index(f"c{sx:+d}{-sy:+d}{sz:+d}")
        assert mirrored.lengths[j] == pytest.approx(kin.lengths[i], abs=1e-13)
        np.testing.assert_allclose(mirrored.unit_vectors[j], kin.unit_vectors[i] * (1, -1, 1),
                                   atol=1e-13)
    # a pure translation along z keeps the x/y symmetry: cables differing in sx, sy are equal
    up = robot_kinematics(robot, Pose.from_euler((0, 0, 0.3)))
    top = [up.lengths[i] for i, s in enumerate(CORNERS) if s[2] == 1]
    bottom = [up.lengths[i] for i, s in enumerate(CORNERS) if s[2] == -1]
    np.testing.assert_allclose(top, top[0], atol=1e-14)
    np.testing.assert_allclose(bottom, bottom[0], atol=1e-14)
    assert top[0] < bottom[0]


def test_null_space_of_redundant_robot():
    robot = cube_robot(crossed=True)
    rng = np.random.default_rng(3)
    for _ in range(5):
        pose = Pose.from_euler(rng.uniform(-0.3, 0.3, 3), rng.uniform(-0.3, 0.3, 3))
        W = robot_kinematics(robot, pose).W
        N = null_space(W)
        assert N.shape == (robot.m, robot.m - 6) == (8, robot.redundancy)
        np.testing.assert_allclose(W @ N, 0.0, atol=1e-12)
        np.testing.assert_allclose(N.T @ N, np.eye(2), atol=1e-12)
        # same subspace as scipy's null space
        Ns = scipy.linalg.null_space(W)
        np.testing.assert_allclose(N @ N.T, Ns @ Ns.T, atol=1e-10)


def test_null_space_of_square_full_rank_is_empty():
    W = np.random.default_rng(0).normal(size=(6, 6))
    assert null_space(W).shape == (6, 0)


@pytest.mark.parametrize("m", [6, 8])
def test_null_space_rejects_rank_deficient(m):
    # every cable attached at O': no cable can produce a moment, rank 3
    rng = np.random.default_rng(5)
    U = rng.normal(size=(m, 3))
    U /= np.linalg.norm(U, axis=1, keepdims=True)
    W = structure_matrix(np.zeros((m, 3)), U)
    assert np.linalg.matrix_rank(W) == 3
    with pytest.raises(SingularGeometryError):
        null_space(W)


def test_null_space_rejects_too_few_cables():
    with pytest.raises(SingularGeometryError):
        null_space(np.random.default_rng(0).normal(size=(6, 5)))


def test_particular_solution_is_min_norm():
    robot = cube_robot(crossed=True)
    pose = Pose.from_euler((0.1, 0.05, -0.1), (0.1, 0.2, -0.1))
    W = robot_kinematics(robot, pose).W
    w = gravity_wrench(robot.platform.mass, (0.0, 0.0, -0.05), pose, robot.gravity)
    t = particular_solution(W, w)
    np.testing.assert_allclose(W @ t + w, 0.0, atol=1e-12)
    t_lstsq = np.linalg.lstsq(W, -w, rcond=None)[0]
    np.testing.assert_allclose(t, t_lstsq, atol=1e-10)
    t_scipy = scipy.linalg.lstsq(W, -w)[0]
    np.testing.assert_allclose(t, t_scipy, atol=1e-10)
    # min norm <=> orthogonal to the null space; any other solution is longer
    N = null_space(W)
    np.testing.assert_allclose(N.T @ t, 0.0, atol=1e-10)
    other = t + N @ np.array([1.0, -2.0])
    np.testing.assert_allclose(W @ other + w, 0.0, atol=1e-10)
    assert np.linalg.norm(other) > np.linalg.norm(t)


def test_particular_solution_rejects_wrong_wrench():
    from cdpr import InvalidInputError

    W = np.eye(6)
    with pytest.raises(InvalidInputError):
        particular_solution(W, np.zeros(5))
    with pytest.raises(InvalidInputError):
        particular_solution(W, np.array([0, 0, np.nan, 0, 0, 0]))


def test_gravity_wrench_by_hand():
    pose = Pose.from_euler((1.0, 2.0, 3.0), (0.0, 0.0, np.pi / 2))
    w = gravity_wrench(2.0, (0.1, 0.0, 0.0), pose, (0.0, 0.0, -9.81))
    # R c = (0, 0.1, 0); force (0, 0, -19.62); moment = (0.1 * -19.62, 0, 0)
    np.testing.assert_allclose(w, [0, 0, -19.62, -1.962, 0, 0], atol=1e-12)


def test_casadi_path_equals_numpy():
    robot = cube_robot(crossed=True)
    x = ca.SX.sym("x", 3)
    a = ca.SX.sym("a", 3)
    R = euler_to_matrix(a)
    ps, us, ls = [], [], []
    for c in robot.cables:
        p, L, u = cable_kinematics(ca.DM(c.anchor), ca.DM(c.attachment), x, R)
        ps.append(p)
        us.append(u)
        ls.append(L)
    W = structure_matrix(ps, us)
    f = ca.Function("ik", [x, a], [ca.vertcat(*ls), W], ["x", "a"], ["L", "W"])
    rng = np.random.default_rng(11)
    for _ in range(5):
        xv, av = rng.uniform(-0.3, 0.3, 3), rng.uniform(-0.5, 0.5, 3)
        L_sym, W_sym = f(xv, av)
        kin = robot_kinematics(robot, Pose.from_euler(xv, av))
        np.testing.assert_allclose(np.array(L_sym).ravel(), kin.lengths, atol=1e-13)
        np.testing.assert_allclose(np.array(W_sym), kin.W, atol=1e-13)
    # the symbolic Jacobian of the lengths is -W^T as well
    J = ca.Function("J", [x, a], [ca.jacobian(ca.vertcat(*ls), x)])
    xv, av = np.array([0.05, 0.1, -0.1]), np.zeros(3)
    np.testing.assert_allclose(np.array(J(xv, av)), -robot_kinematics(
        robot, Pose.from_euler(xv, av)).W[:3].T, atol=1e-13)


def test_zero_length_cable_is_singular():
    with pytest.raises(SingularGeometryError):
        cable_kinematics([0.0, 0.0, 1.0], [0.0, 0.0, 0.0], [0.0, 0.0, 1.0], np.eye(3))


def test_eight_cable_kinematics_ignores_actuator():
    robot = load_example("eight_cable")
    kin = robot_kinematics(robot)
    assert kin.W.shape == (6, len(robot.cables)) == (6, 7)
    assert kin.names == tuple(c.name for c in robot.cables)
