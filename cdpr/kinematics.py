r"""Rigid-body kinematics of EE1: inverse kinematics and the wrench (structure) matrix (eqs. 1-3).

Conventions
-----------
- ``u_i`` is the unit vector along cable i **from its attachment on EE1 towards the frame**: the
  direction of the force the cable exerts on EE1 (paper eq. 3).
- Moments are taken about O' (the origin of {M}, centre of EE1's top face; paper eq. 33 takes
  wrenches "from the geometric center of EE1"): ``p_i = R b_i`` with ``b_i`` in {M}.
- The wrench matrix is ``W = [[u_1 ... u_m], [p_1 x u_1 ... p_m x u_m]]`` (6 x m) and the static
  equilibrium of EE1 under cable tensions ``t`` and an external wrench ``w`` (forces [N] and moments
  [N m] about O', e.g. gravity) is

  .. math:: W t + w = 0 \\quad\\Leftrightarrow\\quad t = -W^{+} w + N \\lambda \\quad (eq. 2)

  which is the paper's ``tau = -pinv(A) W + N lambda`` and CASPR/WireX/cdpyr's ``A^T t + w = 0``
  with their ``A^T`` equal to this ``W``.

The geometric functions accept numpy arrays or CasADi symbols (one pose) and return the same kind.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from cdpr.catenary.cables import unstretched_length
from cdpr.errors import InvalidInputError, SingularGeometryError
from cdpr.pose import Pose
from cdpr.robot import MOTION_PATTERNS, Robot

__all__ = [
    "CableKinematics",
    "cable_kinematics",
    "gravity_wrench",
    "motion_selection",
    "pulley_exit",
    "robot_kinematics",
    "structure_matrix",
    "unstretched_length_straight",
    "unstretched_lengths",
]


def _symbolic(*xs: Any) -> bool:
    return any(isinstance(x, (ca.SX, ca.MX)) for x in xs)


def pulley_exit(anchor: Any, axis: Any, radius: float, point: Any) -> tuple:
    r"""Exit point and lengths of a cable over a swivel pulley towards ``point`` (docs/model.md 2.2).

    The cable arrives along the swivel axis ``k`` and enters the pulley at ``anchor`` (on the
    axis). The pulley turns about the axis into the plane of ``k`` and ``point``; its centre is
    ``M = anchor + r e`` with ``e`` the unit direction of ``point - anchor`` normal to ``k``. In
    that plane, with ``(x, y)`` the coordinates of ``point - M`` along ``(e, k)``,
    ``d = |point - M|`` and :math:`\psi = \mathrm{atan2}(y, x)`, the cable leaves tangentially at
    the angle :math:`arphi = \psi - rccos(r/d)`:

    .. math:: P = M + r(\cosarphi\, e + \sinarphi\, k), \quad
              eta = arphi + \pi, \quad l = reta + \sqrt{d^2 - r^2}

    Parameters
    ----------
    anchor
        Entry point on the swivel axis, {F} [m].
    axis
        Unit swivel axis, pointing towards where the cable comes from.
    radius
        Pulley radius [m], > 0.
    point
        Where the free cable goes (EE1's attachment, or the node C), {F} [m]: a 3-vector or an
        (n, 3) array (numpy), or a CasADi 3-vector.

    Returns
    -------
    exit, wrapped, free
        Exit point P [m], wrapped arc length ``r beta`` [m] and free length ``|point - P|`` [m].
    """
    r = radius
    if _symbolic(anchor, axis, point):
        k = ca.DM(axis) if not _symbolic(axis) else axis
        v0 = point - anchor
        h = v0 - ca.dot(v0, k) * k
        e = h / ca.norm_2(h)
        M = anchor + r * e
        v = point - M
        x, y = ca.dot(v, e), ca.dot(v, k)
        d = ca.sqrt(x**2 + y**2)
        phi = ca.atan2(y, x) - ca.acos(r / d)
        return M + r * (ca.cos(phi) * e + ca.sin(phi) * k), r * (phi + np.pi), ca.sqrt(d**2 - r**2)
    k = np.asarray(axis, dtype=float)
    pt = np.asarray(point, dtype=float)
    v0 = pt - np.asarray(anchor, dtype=float)
    h = v0 - (v0 @ k)[..., None] * k
    hn = np.linalg.norm(h, axis=-1)
    if np.any(hn < 1e-12):
        raise SingularGeometryError("a cable runs along its pulley's swivel axis: the pulley's"
                                    " plane is undetermined")
    e = h / hn[..., None]
    M = np.asarray(anchor, dtype=float) + r * e
    v = pt - M
    x, y = (v * e).sum(-1), v @ k
    d = np.hypot(x, y)
    if np.any(d <= r):
        raise SingularGeometryError("a cable's free end lies inside its pulley")
    phi = np.arctan2(y, x) - np.arccos(r / d)
    exit_ = M + r * (np.cos(phi)[..., None] * e + np.sin(phi)[..., None] * k)
    return exit_, r * (phi + np.pi), np.sqrt(d**2 - r**2)


def cable_kinematics(anchor: Any, attachment_M: Any, position: Any, rotation: Any,
                     pulley: tuple[Any, float] | None = None) -> tuple:
    """Vector, length and unit vector of one cable (inverse kinematics of eq. 7-8).

    Parameters
    ----------
    anchor
        Frame exit point a in {F} [m].
    attachment_M
        Attachment b on EE1 in {M} [m].
    position
        O' in {F} [m].
    rotation
        3 x 3 rotation of {M} in {F}.
    pulley
        ``(axis, radius)`` of a swivel pulley at the anchor (:attr:`cdpr.robot.Cable.pulley`),
        or None for the point model.

    Returns
    -------
    p, length, u
        ``p = R b`` (moment arm about O') [m], cable length ``|a - O' - R b|`` [m] (with a pulley:
        wrapped arc + free length, :func:`pulley_exit`), and the unit vector from the attachment
        towards the anchor (the pulley's exit point).
    """
    if _symbolic(anchor, attachment_M, position, rotation):
        p = ca.mtimes(rotation, attachment_M)
        if pulley is not None:
            exit_, wrapped, _ = pulley_exit(anchor, pulley[0], pulley[1], position + p)
            v = exit_ - position - p
            free = ca.norm_2(v)
            return p, wrapped + free, v / free
        v = anchor - position - p
        length = ca.norm_2(v)
        return p, length, v / length
    p = np.asarray(rotation) @ np.asarray(attachment_M, dtype=float)
    if pulley is not None:
        b = np.asarray(position, dtype=float) + p
        exit_, wrapped, _ = pulley_exit(anchor, pulley[0], pulley[1], b)
        v = exit_ - b
        free = float(np.linalg.norm(v))
        return p, float(wrapped) + free, v / free
    v = np.asarray(anchor, dtype=float) - np.asarray(position, dtype=float) - p
    length = float(np.linalg.norm(v))
    if length < 1e-12:
        raise SingularGeometryError("a cable has zero length: its anchor coincides with EE1's point")
    return p, length, v / length


def structure_matrix(p: Any, u: Any) -> Any:
    """Wrench matrix W (6 x m) of eq. 3 from moment arms and unit vectors.

    Parameters
    ----------
    p, u
        Moment arms about O' [m] and unit vectors, as (m, 3) numpy arrays (or (N, m, 3) for N
        poses: W is then (N, 6, m)), or lists of CasADi 3-vectors.
    """
    if isinstance(p, (list, tuple)) and p and _symbolic(*p, *u):
        cols = [ca.vertcat(ui, ca.cross(pi, ui)) for pi, ui in zip(p, u, strict=True)]
        return ca.horzcat(*cols)
    P, U = np.atleast_2d(p), np.atleast_2d(u)  # (m, 3), or (N, m, 3) for N poses at once
    return np.concatenate([U, np.cross(P, U)], axis=-1).swapaxes(-1, -2)


def motion_selection(pattern: str, rotation: Any = None) -> np.ndarray:
    r"""Rows S (n x 6) keeping a motion pattern's wrench components: ``W_r = S W``, ``w_r = S w``.

    With wrenches ``[f; m]`` in {F} (moments about O'): ``1T`` keeps ``f_x``; ``2T``
    ``(f_x, f_y)``; ``3T`` ``f``; ``1R2T`` ``(f_x, f_y, m_z)`` (planar in the x-y plane,
    rotation about z, the rows of WireX / cdpyr); ``2R3T`` ``f`` and the moment's components
    along {M}'s x and y axes (``R^T m`` without its z row: a beam along {M}'s z axis, whose spin
    about itself is not controlled); ``3R3T`` everything (S = I); ``3R`` ``m`` (rotation only,
    about a spherical joint at O': the joint takes the force, the cables must balance the
    moments about its centre O', ``sum_i t_i p_i x u_i + m_ext = 0``; CASPR's ``S_EULER_XYZ``).

    Parameters
    ----------
    pattern
        One of :data:`cdpr.robot.MOTION_PATTERNS`.
    rotation
        EE1's rotation (3, 3) or (N, 3, 3); only ``2R3T`` depends on it (default: identity).

    Returns
    -------
    numpy.ndarray
        (n, 6), or (N, n, 6) for N rotations.

    Raises
    ------
    InvalidInputError
        Unknown pattern.
    """
    if pattern not in MOTION_PATTERNS:
        raise InvalidInputError("motion_pattern", pattern, f"one of {list(MOTION_PATTERNS)}")
    rows = {"1T": [0], "2T": [0, 1], "3T": [0, 1, 2], "1R2T": [0, 1, 5],
            "3R3T": [0, 1, 2, 3, 4, 5], "3R": [3, 4, 5]}
    if pattern != "2R3T":
        S = np.eye(6)[rows[pattern]]
        if rotation is not None and np.ndim(rotation) == 3:
            S = np.broadcast_to(S, (len(rotation), *S.shape)).copy()
        return S
    R = np.eye(3) if rotation is None else np.asarray(rotation, dtype=float)
    S = np.zeros((*R.shape[:-2], 5, 6))
    S[..., :3, :3] = np.eye(3)
    S[..., 3:, 3:] = np.swapaxes(R, -1, -2)[..., :2, :]  # rows: {M}'s x and y axes in {F}
    return S


@dataclass(frozen=True)
class CableKinematics:
    """Inverse kinematics of a robot's ordinary cables at one pose.

    Attributes
    ----------
    names
        Cable names, in model order.
    lengths
        Straight-line cable lengths [m], shape (m,).
    unit_vectors
        Unit vectors from EE1 towards the anchors, shape (m, 3).
    moment_arms
        Attachment points relative to O' in {F} [m], shape (m, 3).
    W
        Wrench matrix (6 x m) of those cables, eq. 3.
    exits
        Where each cable leaves the frame [m], (m, 3): the anchor, or its pulley's exit point.
    """

    names: tuple[str, ...]
    lengths: np.ndarray
    unit_vectors: np.ndarray
    moment_arms: np.ndarray
    W: np.ndarray
    exits: np.ndarray | None = None


def robot_kinematics(robot: Robot, pose: Pose | None = None, *,
                     pulleys: bool = True) -> CableKinematics:
    """Inverse kinematics of the robot's ordinary cables at ``pose`` (default: the nominal pose).

    Cables with a swivel pulley (:attr:`cdpr.robot.Cable.pulley`) leave from its exit point and
    their length includes the wrapped arc, unless ``pulleys=False`` (the point model for all).
    The compliant actuators are not included: their pull on EE1 at A is along A->C, which depends
    on the actuator's equilibrium (:mod:`cdpr.actuator.solver`).
    """
    pose = robot.pose if pose is None else pose
    rows = [cable_kinematics(c.anchor, c.attachment, pose.position, pose.rotation,
                             c.pulley if pulleys else None) for c in robot.cables]
    if not rows:
        empty = np.zeros((0, 3))
        return CableKinematics((), np.zeros(0), empty, empty, np.zeros((6, 0)), empty)
    P = np.array([r[0] for r in rows])
    L = np.array([r[1] for r in rows])
    U = np.array([r[2] for r in rows])
    exits = np.array([c.anchor if (c.pulley is None or not pulleys) else
                      pulley_exit(c.anchor, *c.pulley, pose.position + r[0])[0]
                      for c, r in zip(robot.cables, rows, strict=True)])
    return CableKinematics(tuple(c.name for c in robot.cables), L, U, P, structure_matrix(P, U),
                           exits)



def unstretched_length_straight(length: Any, tension: Any, EA: Any) -> Any:
    """A straight cable's elastic law (eq. 32) solved for its unstretched length [m].

    ``L0 = l / (1 + t / EA)``: the one inverse of eq. 32, used by :func:`unstretched_lengths`
    and by the sagging statics (a straight cable's L0, a catenary's straight start).

    Parameters
    ----------
    length
        The stretched length l [m] (with a swivel pulley, its wrapped arc included).
    tension
        The tension t [N].
    EA
        The axial stiffness [N].

    Returns
    -------
    Any
        ``L0`` [m]: numpy arrays broadcast; CasADi expressions give one.
    """
    return length / (1.0 + tension / EA)


def unstretched_lengths(robot: Robot, pose: Pose | None, tensions: Any) -> np.ndarray:
    """Unstretched lengths of the ordinary cables holding ``tensions`` at EE1 (inverse kinematics).

    Parameters
    ----------
    robot, pose
        The robot and EE1's pose (None: the nominal pose).
    tensions
        Tension magnitude of each ordinary cable at its attachment on EE1 [N], (m,), > 0 (e.g.
        from a tension distribution).

    Returns
    -------
    numpy.ndarray
        ``L0`` [m], (m,): :func:`unstretched_length_straight` for a straight cable (eq. 32, ``l``
        its length of :func:`robot_kinematics`); for a catenary cable (:attr:`cdpr.robot.Cable.model`) the
        length whose elastic catenary from its exit point to its attachment has that tension at
        the attachment (:func:`cdpr.catenary.cables.unstretched_length`, the taut branch), with
        weight per metre ``mass_per_length * |gravity|`` along the robot's gravity. With a pulley
        the exit point is the one of the straight cable (the sag's tilt of the tangent is not fed
        back into the wrap).

    Raises
    ------
    InvalidInputError
        ``tensions`` of the wrong shape, not finite or not > 0.
    UnreachableError, SingularGeometryError, ConvergenceError
        From :func:`cdpr.catenary.cables.unstretched_length`.
    """
    pose = robot.pose if pose is None else pose
    m = len(robot.cables)
    t = np.asarray(tensions, dtype=float) if np.ndim(tensions) == 1 else None
    if t is None or t.shape != (m,) or not np.all(np.isfinite(t)) or np.any(t <= 0):
        raise InvalidInputError("tensions", tensions, f"{m} finite tensions > 0 [N], one per "
                                "ordinary cable")
    kin = robot_kinematics(robot, pose)
    EA = np.array([c.EA for c in robot.cables])
    out = unstretched_length_straight(kin.lengths, t, EA)
    sag = [i for i, c in enumerate(robot.cables) if c.model == "catenary"]
    if sag:
        g = float(np.linalg.norm(robot.gravity))
        up = -robot.gravity / g if g > 0 else np.array([0.0, 0.0, 1.0])
        b = pose.position + kin.moment_arms[sag]
        w = np.array([robot.cables[i].mass_per_length * g for i in sag])
        out[sag] = unstretched_length(kin.exits[sag], b, t[sag], EA[sag], w, "b", up).L0
    return out


def gravity_wrench(mass: float, center_of_mass_M: Any, pose: Pose, gravity: Any) -> np.ndarray:
    """Wrench of a body's weight about O' in {F}: ``[m g; (R c) x m g]`` [N, N m] (eq. 34)."""
    f = mass * np.asarray(gravity, dtype=float)
    return np.concatenate([f, np.cross(pose.rotation @ np.asarray(center_of_mass_M), f)])
