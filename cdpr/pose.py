"""Poses of EE1: position O' of {M} in {F} [m] and rotation R (paper eq. 8)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from cdpr.checks import vector
from cdpr.errors import InvalidInputError
from cdpr.rotations import euler_to_matrix, matrix_to_euler, quaternion_to_matrix

__all__ = ["Pose"]


@dataclass(frozen=True)
class Pose:
    """Pose of EE1: position of O' in {F} [m] and rotation matrix of {M} in {F} (paper eq. 7).

    Build it with :meth:`from_euler` (``R = Rx Ry Rz``, see :mod:`cdpr.rotations`) or
    :meth:`from_quaternion`.
    """

    position: np.ndarray
    rotation: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", vector("pose.position", self.position))
        R = np.array(self.rotation, dtype=float)
        if R.shape != (3, 3) or not np.all(np.isfinite(R)):
            raise InvalidInputError("pose.rotation", self.rotation, "a finite 3 x 3 matrix")
        if np.abs(R.T @ R - np.eye(3)).max() > 1e-9 or np.linalg.det(R) < 0:
            raise InvalidInputError("pose.rotation", self.rotation, "a proper rotation matrix")
        R.setflags(write=False)
        object.__setattr__(self, "rotation", R)

    @classmethod
    def from_euler(cls, position: Any, angles: Any = (0.0, 0.0, 0.0)) -> Pose:
        """Pose from O' [m] and Euler angles ``(rx, ry, rz)`` [rad], ``R = Rx Ry Rz``."""
        return cls(vector("position", position), euler_to_matrix(angles))

    @classmethod
    def from_quaternion(cls, position: Any, quaternion: Any) -> Pose:
        """Pose from O' [m] and a scalar-first quaternion ``(w, x, y, z)``."""
        return cls(vector("position", position), quaternion_to_matrix(quaternion))

    @property
    def euler(self) -> np.ndarray:
        """Euler angles ``(rx, ry, rz)`` [rad] of the rotation, ``R = Rx Ry Rz``."""
        return matrix_to_euler(self.rotation)

    def to_frame(self, point_M: Any) -> np.ndarray:
        """Express a point given in {M} in {F} [m] (paper eq. 8): ``O' + R p``."""
        return self.position + self.rotation @ np.asarray(point_M, dtype=float)

    def as_vector(self) -> np.ndarray:
        """Parameter vector ``[O'(3), R(9, column-major)]`` used by the symbolic model."""
        return np.concatenate([self.position, self.rotation.flatten(order="F")])

    @classmethod
    def from_vector(cls, vector: Any) -> Pose:
        """The pose of a parameter vector ``[O'(3) [m], R(9, column-major)]`` (:meth:`as_vector`).

        Raises
        ------
        InvalidInputError
            If ``vector`` has not 12 finite entries or R is not a rotation.
        """
        v = np.asarray(vector, dtype=float)
        if v.shape != (12,):
            raise InvalidInputError("vector", vector, "12 numbers [O'(3) m, R(9) column-major]")
        return cls(v[:3], v[3:12].reshape(3, 3, order="F"))

    def __eq__(self, other: object) -> bool:
        return (
            isinstance(other, Pose)
            and np.array_equal(self.position, other.position)
            and np.allclose(self.rotation, other.rotation, atol=1e-14)
        )

    __hash__ = None  # type: ignore[assignment]
