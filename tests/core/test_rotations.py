"""Rotations against scipy: R = Rx Ry Rz (scipy "XYZ"), scalar-first quaternions."""

import casadi as ca
import numpy as np
import pytest
from conftest import rx, ry, rz
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from cdpr import InvalidInputError
from cdpr.rotations import (
    euler_to_matrices,
    euler_to_matrix,
    matrix_to_euler,
    matrix_to_quaternion,
    quaternion_to_matrix,
)

angle = st.floats(-np.pi, np.pi, allow_nan=False, allow_infinity=False)
angles3 = st.tuples(angle, angle, angle)
quat_component = st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False)
quats = st.tuples(quat_component, quat_component, quat_component, quat_component).filter(
    lambda q: np.linalg.norm(q) > 1e-3
)


@settings(max_examples=200, deadline=None)
@given(angles3)
def test_euler_is_scipy_intrinsic_XYZ(a):
    expected = Rotation.from_euler("XYZ", a).as_matrix()
    np.testing.assert_allclose(euler_to_matrix(a), expected, atol=1e-13)


@settings(max_examples=100, deadline=None)
@given(angles3)
def test_euler_is_product_rx_ry_rz(a):
    np.testing.assert_allclose(
        euler_to_matrix(a), rx(a[0]) @ ry(a[1]) @ rz(a[2]), atol=1e-13
    )


def test_euler_batch_is_scipy_and_each_single_rotation():
    a = np.random.default_rng(4).uniform(-np.pi, np.pi, (50, 3))
    R = euler_to_matrices(a)
    assert R.shape == (50, 3, 3)
    np.testing.assert_allclose(R, Rotation.from_euler("XYZ", a).as_matrix(), atol=1e-13)
    np.testing.assert_array_equal(R, [euler_to_matrix(x) for x in a])  # the same factors
    assert euler_to_matrices(a[:0]).shape == (0, 3, 3)
    for bad in (np.zeros((4, 2)), np.zeros((2, 2, 3)), np.zeros(3), [[0.0, np.nan, 0.0]]):
        with pytest.raises(InvalidInputError, match="angles"):
            euler_to_matrices(bad)
    with pytest.raises(InvalidInputError, match="angles"):
        euler_to_matrix(a)  # one rotation only


def test_euler_differs_from_extrinsic_xyz():
    a = (0.3, -0.5, 0.9)
    R = euler_to_matrix(a)
    extrinsic = Rotation.from_euler("xyz", a).as_matrix()  # Rz Ry Rx
    assert np.abs(R - extrinsic).max() > 0.1
    np.testing.assert_allclose(extrinsic, rz(a[2]) @ ry(a[1]) @ rx(a[0]), atol=1e-13)


@pytest.mark.parametrize(
    ("a", "R"),
    [
        ((np.pi / 2, 0, 0), [[1, 0, 0], [0, 0, -1], [0, 1, 0]]),
        ((0, np.pi / 2, 0), [[0, 0, 1], [0, 1, 0], [-1, 0, 0]]),
        ((0, 0, np.pi / 2), [[0, -1, 0], [1, 0, 0], [0, 0, 1]]),
    ],
)
def test_elementary_rotations_by_hand(a, R):
    np.testing.assert_allclose(euler_to_matrix(a), R, atol=1e-15)


@settings(max_examples=200, deadline=None)
@given(quats)
def test_quaternion_to_matrix_matches_scipy(q):
    w, x, y, z = q
    expected = Rotation.from_quat([x, y, z, w]).as_matrix()  # scipy is scalar-last
    np.testing.assert_allclose(quaternion_to_matrix(q), expected, atol=1e-12)


def test_quaternion_scalar_first_by_hand():
    # 90 deg about z: (w, x, y, z) = (cos 45, 0, 0, sin 45)
    h = np.sqrt(0.5)
    np.testing.assert_allclose(quaternion_to_matrix([h, 0, 0, h]), rz(np.pi / 2), atol=1e-15)
    # not normalised on input
    np.testing.assert_allclose(quaternion_to_matrix([2, 0, 0, 2]), rz(np.pi / 2), atol=1e-15)


@settings(max_examples=200, deadline=None)
@given(quats)
def test_matrix_to_quaternion_matches_scipy(q):
    R = Rotation.from_quat([q[1], q[2], q[3], q[0]]).as_matrix()
    x, y, z, w = Rotation.from_matrix(R).as_quat()
    expected = np.array([w, x, y, z])
    got = matrix_to_quaternion(R)
    assert got[0] >= 0
    assert np.linalg.norm(got) == pytest.approx(1.0, abs=1e-12)
    # q and -q are the same rotation; compare up to sign
    assert min(np.abs(got - expected).max(), np.abs(got + expected).max()) < 1e-9


@pytest.mark.parametrize(
    "rotvec",
    [
        (np.pi, 0, 0),
        (0, np.pi, 0),
        (0, 0, np.pi),
        (np.pi / np.sqrt(2), np.pi / np.sqrt(2), 0),
        (0.0, 3.0, 0.5),  # trace < 0: the non-trace branches
        (0.0, 0.0, 0.0),
    ],
)
def test_matrix_quaternion_round_trip_near_half_turn(rotvec):
    R = Rotation.from_rotvec(rotvec).as_matrix()
    np.testing.assert_allclose(quaternion_to_matrix(matrix_to_quaternion(R)), R, atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(
    st.floats(-np.pi, np.pi),
    st.floats(-np.pi / 2 + 1e-3, np.pi / 2 - 1e-3),
    st.floats(-np.pi, np.pi),
)
def test_matrix_to_euler_round_trip(rx, ry, rz):
    R = euler_to_matrix((rx, ry, rz))
    a = matrix_to_euler(R)
    np.testing.assert_allclose(euler_to_matrix(a), R, atol=1e-12)
    # inside the principal range the angles themselves come back (mod 2 pi)
    diff = (np.array(a) - (rx, ry, rz) + np.pi) % (2 * np.pi) - np.pi
    np.testing.assert_allclose(diff, 0.0, atol=1e-8)


@pytest.mark.parametrize("ry", [np.pi / 2, -np.pi / 2])
def test_matrix_to_euler_gimbal_lock(ry):
    R = euler_to_matrix((0.4, ry, 0.3))
    a = matrix_to_euler(R)
    np.testing.assert_allclose(euler_to_matrix(a), R, atol=1e-12)
    assert a[2] == 0.0


def test_matrix_to_euler_against_scipy():
    a = (0.2, -0.7, 1.9)
    R = Rotation.from_euler("XYZ", a).as_matrix()
    np.testing.assert_allclose(matrix_to_euler(R), a, atol=1e-12)


def test_casadi_and_numpy_give_the_same_matrix():
    rng = np.random.default_rng(7)
    a = ca.SX.sym("a", 3)
    q = ca.SX.sym("q", 4)
    f_euler = ca.Function("R_euler", [a], [euler_to_matrix(a)])
    f_quat = ca.Function("R_quat", [q], [quaternion_to_matrix(q)])
    for _ in range(20):
        angles = rng.uniform(-np.pi, np.pi, 3)
        quat = rng.normal(size=4)
        np.testing.assert_allclose(
            np.array(f_euler(angles)), euler_to_matrix(angles), atol=1e-14
        )
        np.testing.assert_allclose(np.array(f_quat(quat)), quaternion_to_matrix(quat), atol=1e-14)


def test_casadi_jacobian_of_rotation():
    # dR/drz at zero is the skew matrix of z: a check that AD runs through the same code
    a = ca.SX.sym("a", 3)
    J = ca.Function("J", [a], [ca.jacobian(ca.vec(euler_to_matrix(a)), a)])
    dR_drz = np.array(J([0, 0, 0]))[:, 2].reshape(3, 3, order="F")
    np.testing.assert_allclose(dR_drz, [[0, -1, 0], [1, 0, 0], [0, 0, 0]], atol=1e-15)


@pytest.mark.parametrize(
    "bad",
    [[0.0, 0.0], [0.0, np.nan, 0.0], [0.0, np.inf, 0.0], ["0", "0", "0"], [True, False, True]],
)
def test_euler_rejects_bad_input(bad):
    with pytest.raises(InvalidInputError) as info:
        euler_to_matrix(bad)
    assert info.value.name == "angles"


@pytest.mark.parametrize(
    "bad", [[0.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, np.nan, 0.0, 0.0], ["1", 0, 0, 0]]
)
def test_quaternion_rejects_bad_input(bad):
    with pytest.raises(InvalidInputError) as info:
        quaternion_to_matrix(bad)
    assert info.value.name == "quaternion"
