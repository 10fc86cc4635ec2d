"""Independent numpy kinematics for the calibration tests (docs/model.md 1.4 and eq. 7-8).

Written from the equations, not from cdpr: ``R = Rx Ry Rz`` of the Euler angles and
``L_ik = |a_i - O'_k - R_k b_i| + o_i`` (point model).
"""

from __future__ import annotations

import numpy as np

import cdpr
from cdpr.calibrate import CalibrationData


def rotation(rx: float, ry: float, rz: float) -> np.ndarray:
    """``Rx(rx) Ry(ry) Rz(rz)``."""
    cx, sx, cy, sy, cz, sz = np.cos(rx), np.sin(rx), np.cos(ry), np.sin(ry), np.cos(rz), np.sin(rz)
    Rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return Rx @ Ry @ Rz


def lengths(A: np.ndarray, B: np.ndarray, o: np.ndarray, poses: np.ndarray) -> np.ndarray:
    """(N, m) point-model lengths [m] of anchors A (m, 3), attachments B (m, 3), offsets o (m,)."""
    out = np.empty((len(poses), len(A)))
    for k, p in enumerate(poses):
        R = rotation(*p[3:])
        for i in range(len(A)):
            out[k, i] = np.sqrt(np.sum((A[i] - p[:3] - R @ B[i]) ** 2)) + o[i]
    return out


def cogiro_case(seed: int, n: int = 30, noise: float = 0.0, rotate: bool = True):
    """CoGiRo's model, a true geometry off it (cm errors), n random poses, measured lengths.

    Returns ``(robot, data, truth)`` with ``truth`` the true parameters cable by cable
    ``[a (3), b (3), o]`` (the order of :func:`cdpr.calibrate.parameter_names`).
    """
    robot = cdpr.load_example("cogiro")
    rng = np.random.default_rng(seed)
    A = np.array([c.anchor for c in robot.cables]) + rng.normal(0, 0.02, (8, 3))
    B = np.array([c.attachment for c in robot.cables]) + rng.normal(0, 0.01, (8, 3))
    o = rng.normal(0, 0.05, 8)
    poses = np.column_stack([rng.uniform(-3, 3, n), rng.uniform(-2.5, 2.5, n),
                             rng.uniform(1, 3, n), rng.uniform(-0.25, 0.25, (n, 3))])
    if not rotate:
        poses[:, 3:] = 0.0
    L = lengths(A, B, o, poses) + rng.normal(0, noise, (n, 8)) * (noise > 0)
    data = CalibrationData(poses, L, tuple(c.name for c in robot.cables))
    return robot, data, np.column_stack([A, B, o]).ravel()


def pulley_lengths(A: np.ndarray, k: np.ndarray, r: float, B: np.ndarray, o: np.ndarray,
                   poses: np.ndarray) -> np.ndarray:
    """(N, m) lengths [m] over swivel pulleys of radius r, swivel axis k (towards the winch).

    Derived here: the cable arrives at the anchor a moving along -k, the pulley's circle touches
    the axis at a with its centre M = a + r e (e: the attachment's direction normal to k). On
    the circle c(beta) = M - r (cos beta e + sin beta k) (c(0) = a, moving along -k), the cable
    leaves where its tangent (sin beta, -cos beta) points at the attachment: with (x, y) the
    attachment's coordinates from M along (e, k), x cos beta + y sin beta = -r with
    x sin beta - y cos beta > 0, i.e. beta = atan2(y, x) + arccos(-r / d) (mod 2 pi); the length
    is the arc r beta plus the free tangent sqrt(d^2 - r^2).
    """
    out = np.empty((len(poses), len(A)))
    for j, p in enumerate(poses):
        R = rotation(*p[3:])
        for i in range(len(A)):
            b = p[:3] + R @ B[i]
            h = (b - A[i]) - ((b - A[i]) @ k) * k
            e = h / np.sqrt(h @ h)
            M = A[i] + r * e
            x, y = (b - M) @ e, (b - M) @ k
            d = np.hypot(x, y)
            beta = np.mod(np.arctan2(y, x) + np.arccos(-r / d), 2 * np.pi)
            out[j, i] = r * beta + np.sqrt(d * d - r * r) + o[i]
    return out
