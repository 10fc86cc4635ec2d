r"""EE1 as a 6-DoF rigid body: Newton-Euler about O' in CasADi (issue 26, item 1).

Velocities and wrenches in {F}, moments about O' (the convention of :mod:`cdpr.kinematics` and
:mod:`cdpr.statics`): the twist is ``nu = [v, omega]`` with ``v`` the velocity of O' [m/s] and
``omega`` EE1's angular velocity in {F} [rad/s]; ``nu_dot = [a, alpha]`` its derivative. With the
platform's mass ``m`` [kg], centre of mass ``c = R c_M`` (from O', in {F}) and inertia
``I = R I_G R^T`` about the centre of mass [kg m^2] (:class:`cdpr.robot.Platform`), the
Newton-Euler equations about O' read

.. math:: M(R)\,\dot\nu + b(R, \omega) = w_{cables} + w_g, \qquad
          M = \begin{bmatrix} m I_3 & -m [c]_\times \\ m [c]_\times & I - m [c]_\times^2
          \end{bmatrix},

.. math:: b = \begin{bmatrix} m\,\omega \times (\omega \times c) \\
          \omega \times (I \omega) + m\, c \times (\omega \times (\omega \times c)) \end{bmatrix},
          \qquad w_g = \begin{bmatrix} m g \\ c \times m g \end{bmatrix} \quad (eq.\ 34)

(``M`` is :func:`cdpr.statics.stiffness.mass_matrix`'s). The wrench the cables (and whatever else
acts on EE1, e.g. EE2 through its rod) must supply is the inverse dynamics
``w = M nu_dot + b - w_g``; at rest it is ``-w_g``, the static balance ``W t + w_ext = 0``. A
tension distribution on the dynamic wrench uses ``w_ext = -w`` in place of EE1's weight.

Orientation for trajectories: Euler angles ``phi = (rx, ry, rz)`` as in
:meth:`cdpr.pose.Pose.from_euler`, ``R = Rx(rx) Ry(ry) Rz(rz)``; the angular velocity in {F} is

.. math:: \omega = T(\phi)\,\dot\phi, \qquad T = [\,e_x,\ R_x e_y,\ R_x R_y e_z\,], \qquad
          \alpha = T \ddot\phi + \dot T \dot\phi

(singular at ``ry = +-pi/2``). For integration the orientation is a scalar-first quaternion
``q = (w, x, y, z)`` with ``q_dot = 1/2 [0; omega] (x) q`` (omega in {F}); the rotation is
:func:`cdpr.rotations.quaternion_to_matrix` of the normalised ``q``, so its norm's drift never
changes the pose.
"""

from __future__ import annotations

from functools import cached_property
from typing import Any

import casadi as ca
import numpy as np

from cdpr.checks import real_array, vector
from cdpr.errors import InvalidInputError
from cdpr.robot import Robot
from cdpr.rotations import euler_to_matrix

__all__ = ["PlatformDynamics", "euler_rate_matrix", "quaternion_rate", "rigid_body_terms", "skew"]


def skew(v: Any) -> ca.SX:
    """``[v]_x`` (3 x 3) with ``[v]_x u = v x u`` (CasADi)."""
    return ca.vertcat(ca.horzcat(0, -v[2], v[1]), ca.horzcat(v[2], 0, -v[0]),
                      ca.horzcat(-v[1], v[0], 0))


def rigid_body_terms(mass: float, center_of_mass: Any, inertia: Any, gravity: Any, R: Any,
                     omega: Any) -> tuple[ca.SX, ca.SX, ca.SX]:
    """Mass matrix ``M`` (6 x 6), bias ``b`` (6) and weight ``w_g`` (6) of a body about O' in {F}.

    Parameters
    ----------
    mass
        Mass [kg].
    center_of_mass
        Centre of mass in the body frame {M} [m].
    inertia
        Inertia about the centre of mass in {M} [kg m^2] (3 x 3).
    gravity
        Gravity in {F} [m/s^2].
    R
        Rotation of {M} in {F} (CasADi 3 x 3).
    omega
        Angular velocity in {F} [rad/s] (CasADi 3-vector).

    Returns
    -------
    M, b, w_g
        Blocks [kg, kg m, kg m^2]; ``b`` and ``w_g`` [N, N m], moments about O'.
    """
    c = ca.mtimes(R, ca.DM(np.asarray(center_of_mass, dtype=float)))
    I_F = ca.mtimes([R, ca.DM(np.asarray(inertia, dtype=float)), R.T])
    S = skew(c)
    M = ca.vertcat(ca.horzcat(mass * ca.DM.eye(3), -mass * S),
                   ca.horzcat(mass * S, I_F - mass * ca.mtimes(S, S)))
    centripetal = ca.cross(omega, ca.cross(omega, c))  # a_G - a - alpha x c [m/s^2]
    b = ca.vertcat(mass * centripetal,
                   ca.cross(omega, ca.mtimes(I_F, omega)) + mass * ca.cross(c, centripetal))
    f_g = mass * ca.DM(np.asarray(gravity, dtype=float))
    return M, b, ca.vertcat(f_g, ca.cross(c, f_g))


def euler_rate_matrix(angles: Any) -> ca.SX:
    """``T(phi)`` (3 x 3) with ``omega = T(phi) phi_dot`` in {F} for ``R = Rx Ry Rz`` (CasADi)."""
    Rx = euler_to_matrix(ca.vertcat(angles[0], 0, 0))
    Rxy = euler_to_matrix(ca.vertcat(angles[0], angles[1], 0))
    return ca.horzcat(ca.DM([1, 0, 0]), Rx[:, 1], Rxy[:, 2])


def quaternion_rate(q: Any, omega: Any) -> ca.SX:
    """``q_dot = 1/2 [0; omega] (x) q`` [1/s] for a scalar-first quaternion, omega in {F}."""
    w, v = q[0], q[1:4]
    return 0.5 * ca.vertcat(-ca.dot(omega, v), w * omega + ca.cross(omega, v))


class PlatformDynamics:
    """Newton-Euler of EE1 alone (mass, centre of mass, inertia of ``robot.platform``).

    Parameters
    ----------
    robot
        The robot: its platform and gravity. Nothing else is read (the cables, the actuators and
        EE2 are :class:`cdpr.dynamics.robot.RobotDynamics`'s); in particular the passive springs'
        pull is not in these wrenches: with springs, the cables supply the wrench here minus
        :func:`cdpr.passive_wrench.spring_wrench` (as the trajectory check and the tracking
        model subtract it).

    Attributes
    ----------
    wrench_function
        ``ee1_wrench(pose[12], nu[6], nu_dot[6]) -> w[6]``: the wrench [N, N m] (about O', in {F})
        the cables must supply, ``M nu_dot + b - w_g``.
    forward_function
        ``ee1_forward(pose[12], nu[6], w[6]) -> nu_dot[6]``: EE1's acceleration under an applied
        wrench ``w`` (its weight added).
    inverse_euler_function
        ``ee1_inverse_euler(q[6], q_dot[6], q_ddot[6]) -> (w[6], nu[6], nu_dot[6])`` with
        ``q = [O'(3) m, phi(3) rad]`` (Euler XYZ as :meth:`cdpr.pose.Pose.from_euler`).
    """

    def __init__(self, robot: Robot) -> None:
        if not isinstance(robot, Robot):
            raise InvalidInputError("robot", robot, "a cdpr.Robot")
        self.robot = robot
        p = robot.platform
        if not p.mass > 0:
            raise InvalidInputError("platform.mass", p.mass, "a mass > 0 [kg] for the dynamics")
        self.mass = p.mass
        self.center_of_mass = np.array(p.center_of_mass, dtype=float)
        self.inertia = np.array(p.inertia, dtype=float)

    def terms(self, R: Any, omega: Any) -> tuple[ca.SX, ca.SX, ca.SX]:
        """``(M, b, w_g)`` of EE1 at rotation ``R`` and angular velocity ``omega`` (symbolic)."""
        return rigid_body_terms(self.mass, self.center_of_mass, self.inertia, self.robot.gravity,
                                R, omega)

    @cached_property
    def wrench_function(self) -> ca.Function:
        """``ee1_wrench(pose, nu, nu_dot) -> w``: the inverse dynamics ``M nu_dot + b - w_g``."""
        pose, nu, nud = ca.SX.sym("pose", 12), ca.SX.sym("nu", 6), ca.SX.sym("nu_dot", 6)
        M, b, w_g = self.terms(ca.reshape(pose[3:12], 3, 3), nu[3:6])
        return ca.Function("ee1_wrench", [pose, nu, nud], [ca.mtimes(M, nud) + b - w_g],
                           ["pose", "nu", "nu_dot"], ["w"])

    @cached_property
    def forward_function(self) -> ca.Function:
        """``ee1_forward(pose, nu, w) -> nu_dot``: ``M^-1 (w + w_g - b)``."""
        pose, nu, w = ca.SX.sym("pose", 12), ca.SX.sym("nu", 6), ca.SX.sym("w", 6)
        M, b, w_g = self.terms(ca.reshape(pose[3:12], 3, 3), nu[3:6])
        return ca.Function("ee1_forward", [pose, nu, w], [ca.solve(M, w + w_g - b)],
                           ["pose", "nu", "w"], ["nu_dot"])

    @cached_property
    def inverse_euler_function(self) -> ca.Function:
        """``ee1_inverse_euler(q, q_dot, q_ddot) -> (w, nu, nu_dot)`` in Euler XYZ coordinates."""
        q, qd, qdd = ca.SX.sym("q", 6), ca.SX.sym("q_dot", 6), ca.SX.sym("q_ddot", 6)
        T = euler_rate_matrix(q[3:6])
        omega = ca.mtimes(T, qd[3:6])
        alpha = ca.mtimes(T, qdd[3:6]) + ca.jtimes(omega, q[3:6], qd[3:6])  # T phi'' + T' phi'
        R = euler_to_matrix(q[3:6])
        pose = ca.vertcat(q[0:3], ca.reshape(R, 9, 1))
        nu, nud = ca.vertcat(qd[0:3], omega), ca.vertcat(qdd[0:3], alpha)
        w = self.wrench_function(pose, nu, nud)
        return ca.Function("ee1_inverse_euler", [q, qd, qdd], [w, nu, nud],
                           ["q", "q_dot", "q_ddot"], ["w", "nu", "nu_dot"])

    def wrench(self, position: Any, angles: Any, velocity: Any = (0, 0, 0),
               angle_rates: Any = (0, 0, 0), acceleration: Any = (0, 0, 0),
               angle_accelerations: Any = (0, 0, 0)) -> np.ndarray:
        """The wrench the cables must supply [N, N m] at one trajectory sample (numpy).

        Parameters
        ----------
        position, velocity, acceleration
            O', its velocity and acceleration in {F} [m, m/s, m/s^2].
        angles, angle_rates, angle_accelerations
            Euler angles ``(rx, ry, rz)`` (``R = Rx Ry Rz``) and their first and second
            derivatives [rad, rad/s, rad/s^2].

        Returns
        -------
        numpy.ndarray
            (6,) ``[f; moment about O']`` in {F}: ``M nu_dot + b - w_g``.

        Raises
        ------
        InvalidInputError
            If an argument is not three finite numbers.
        """
        q = np.concatenate([_three("position", position), _three("angles", angles)])
        qd = np.concatenate([_three("velocity", velocity), _three("angle_rates", angle_rates)])
        qdd = np.concatenate([_three("acceleration", acceleration),
                              _three("angle_accelerations", angle_accelerations)])
        return np.asarray(self.inverse_euler_function(q, qd, qdd)[0], dtype=float).ravel()

    def wrenches(self, q: Any, q_dot: Any, q_ddot: Any) -> np.ndarray:
        """:meth:`wrench` at N trajectory samples at once (one mapped CasADi call).

        Parameters
        ----------
        q, q_dot, q_ddot
            (N, 6) arrays ``[O'(3), phi(3)]`` and their first and second time derivatives
            [m, rad; m/s, rad/s; m/s^2, rad/s^2].

        Returns
        -------
        numpy.ndarray
            (N, 6) wrenches [N, N m] the cables must supply, about O' in {F}.

        Raises
        ------
        InvalidInputError
            If the arrays are not finite (N, 6) arrays of one N.
        """
        arrays = []
        for name, value in (("q", q), ("q_dot", q_dot), ("q_ddot", q_ddot)):
            a = real_array(value)  # numbers only (no bool, str)
            a = None if a is None else np.atleast_2d(a)
            if a is None or a.ndim != 2 or a.shape[1] != 6 or not np.all(np.isfinite(a)):
                raise InvalidInputError(name, f"shape {np.shape(a)}" if a is not None else value,
                                        "a finite (N, 6) array of numbers")
            arrays.append(a)
        n = arrays[0].shape[0]
        if any(a.shape[0] != n for a in arrays):
            raise InvalidInputError("q_dot", [a.shape for a in arrays], "as many rows as q")
        if n == 0:
            return np.zeros((0, 6))
        f = self.inverse_euler_function.map(n)
        return np.asarray(f(*(a.T for a in arrays))[0], dtype=float).T



#: Units of the trajectory sample's arguments of :meth:`PlatformDynamics.wrench`.
_UNITS = {"position": "m", "angles": "rad", "velocity": "m/s", "angle_rates": "rad/s",
          "acceleration": "m/s^2", "angle_accelerations": "rad/s^2"}


def _three(name: str, value: Any) -> np.ndarray:
    return vector(name, value, 3, _UNITS[name])
