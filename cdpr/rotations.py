r"""Rotations of EE1's frame {M} in the fixed frame {F} (paper eq. 7), for numpy and CasADi alike.

Convention (stated once, tested against scipy): Euler angles ``(rx, ry, rz)`` [rad] compose as

.. math:: R = R_x(r_x)\\, R_y(r_y)\\, R_z(r_z)

i.e. intrinsic rotations x, then y', then z'' (CASPR's convention; scipy's ``"XYZ"``). Note that
scipy's lowercase extrinsic ``"xyz"`` (used by cdpyr) is the other product, ``Rz Ry Rx``.

Quaternions are scalar-first, ``(w, x, y, z)``, and need not be normalised on input.

Every function accepts numpy arrays or CasADi symbols (SX/MX/DM) and returns the same kind, so the
symbolic model differentiates through the very code the numeric kinematics runs.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from cdpr.errors import InvalidInputError

__all__ = ["euler_to_matrices", "euler_to_matrix", "matrix_to_euler", "matrix_to_quaternion",
           "quaternion_to_matrix"]


def _is_symbolic(*xs: Any) -> bool:
    return any(isinstance(x, (ca.SX, ca.MX, ca.DM)) for x in xs)


def _rx(a: Any, sym: bool) -> Any:
    c, s = (ca.cos(a), ca.sin(a)) if sym else (np.cos(a), np.sin(a))
    rows = [[1, 0, 0], [0, c, -s], [0, s, c]]
    return _assemble(rows, sym, () if sym else np.shape(a))


def _ry(a: Any, sym: bool) -> Any:
    c, s = (ca.cos(a), ca.sin(a)) if sym else (np.cos(a), np.sin(a))
    rows = [[c, 0, s], [0, 1, 0], [-s, 0, c]]
    return _assemble(rows, sym, () if sym else np.shape(a))


def _rz(a: Any, sym: bool) -> Any:
    c, s = (ca.cos(a), ca.sin(a)) if sym else (np.cos(a), np.sin(a))
    rows = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    return _assemble(rows, sym, () if sym else np.shape(a))


def _assemble(rows: list[list[Any]], sym: bool, shape: tuple[int, ...] = ()) -> Any:
    """The 3 x 3 matrix of ``rows`` (CasADi, or numpy: (*shape, 3, 3) for angles of ``shape``)."""
    if sym:
        return ca.vertcat(*[ca.horzcat(*r) for r in rows])
    if not shape:
        return np.array(rows, dtype=float)
    out = np.empty((*shape, 3, 3))
    for i, r in enumerate(rows):
        for j, v in enumerate(r):
            out[..., i, j] = v
    return out


def _numbers(x: Any) -> np.ndarray | None:
    """``x`` as a float array if it holds only real numbers (no str, bool, None), else None."""
    try:
        a = np.asarray(x)
    except (TypeError, ValueError):
        return None
    return a.astype(float) if a.dtype.kind in "iuf" else None


def euler_to_matrix(angles: Any) -> Any:
    """Rotation matrix of {M} in {F} from Euler angles, ``R = Rx Ry Rz``.

    Parameters
    ----------
    angles
        ``(rx, ry, rz)`` [rad], numpy array-like or CasADi 3-vector.

    Returns
    -------
    R
        3 x 3 rotation matrix (numpy or CasADi, like the input).

    Raises
    ------
    InvalidInputError
        If a numeric input is not three finite numbers.
    """
    if _is_symbolic(angles):
        return _rx(angles[0], True) @ _ry(angles[1], True) @ _rz(angles[2], True)
    a = _numbers(angles)
    if a is None or a.shape != (3,) or not np.all(np.isfinite(a)):
        raise InvalidInputError("angles", angles, "three finite Euler angles (rx, ry, rz) [rad]")
    return _rx(a[0], False) @ _ry(a[1], False) @ _rz(a[2], False)


def euler_to_matrices(angles: Any) -> np.ndarray:
    """The rotation matrices ``R = Rx Ry Rz`` of n Euler angle triples, in one numpy evaluation.

    The factors of :func:`euler_to_matrix`, on arrays: the same matrices, vectorised.

    Parameters
    ----------
    angles
        ``(n, 3)`` rows ``(rx, ry, rz)`` [rad].

    Returns
    -------
    numpy.ndarray
        ``(n, 3, 3)``.

    Raises
    ------
    InvalidInputError
        If ``angles`` is not finite numbers of shape (n, 3).
    """
    a = _numbers(angles)
    if a is None or a.ndim != 2 or a.shape[1] != 3 or not np.all(np.isfinite(a)):
        raise InvalidInputError("angles", angles, "finite Euler angles (rx, ry, rz) [rad], one"
                                " row of three per rotation (n, 3)")
    return _rx(a[:, 0], False) @ _ry(a[:, 1], False) @ _rz(a[:, 2], False)


def matrix_to_euler(R: np.ndarray) -> np.ndarray:
    """Euler angles ``(rx, ry, rz)`` [rad] with ``R = Rx Ry Rz`` (numpy only).

    At the singularity ``ry = +-pi/2`` the returned ``rz`` is 0.
    """
    R = np.asarray(R, dtype=float)
    ry = np.arcsin(np.clip(R[0, 2], -1.0, 1.0))
    if abs(R[0, 2]) < 1.0 - 1e-12:
        rx = np.arctan2(-R[1, 2], R[2, 2])
        rz = np.arctan2(-R[0, 1], R[0, 0])
    else:  # gimbal lock: only rx +- rz is defined
        rx = np.arctan2(R[2, 1], R[1, 1])
        rz = 0.0
    return np.array([rx, ry, rz])


def quaternion_to_matrix(q: Any) -> Any:
    """Rotation matrix from a scalar-first quaternion ``(w, x, y, z)`` (normalised here).

    Raises
    ------
    InvalidInputError
        If a numeric input is not four finite numbers with a non-zero norm.
    """
    if _is_symbolic(q):
        n = ca.sqrt(ca.sumsqr(q))
        w, x, y, z = q[0] / n, q[1] / n, q[2] / n, q[3] / n
        sym = True
    else:
        a = _numbers(q)
        if a is None or a.shape != (4,) or not np.all(np.isfinite(a)) or np.linalg.norm(a) < 1e-12:
            raise InvalidInputError("quaternion", q, "four finite numbers (w, x, y, z), norm > 0")
        w, x, y, z = a / np.linalg.norm(a)
        sym = False
    rows = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ]
    return _assemble(rows, sym)


def matrix_to_quaternion(R: np.ndarray) -> np.ndarray:
    """Scalar-first unit quaternion ``(w, x, y, z)`` with ``w >= 0`` from a rotation matrix."""
    R = np.asarray(R, dtype=float)
    tr = np.trace(R)
    if tr > 0:
        s = 2.0 * np.sqrt(1.0 + tr)
        q = [0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s]
    else:
        i = int(np.argmax(np.diag(R)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + R[i, i] - R[j, j] - R[k, k])
        q = [0.0, 0.0, 0.0, 0.0]
        q[0] = (R[k, j] - R[j, k]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (R[j, i] + R[i, j]) / s
        q[1 + k] = (R[k, i] + R[i, k]) / s
    q = np.array(q)
    return q if q[0] >= 0 else -q
