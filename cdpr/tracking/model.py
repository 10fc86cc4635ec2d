r"""The tracking controllers' model of EE1: the wrench its cables must supply, in CasADi.

EE1's coordinates are ``q = [O'(3) [m], phi(3) [rad]]`` with Euler XYZ angles (``R = Rx Ry Rz``,
:meth:`cdpr.pose.Pose.from_euler`, the convention of :mod:`cdpr.dynamics.platform`). At
``(q, q_dot, q_ddot)`` the ordinary cables (tensions ``t``) and the compliant actuators' spring
branches (tensions ``tau*``, eq. 4) must supply

.. math:: W(q) \begin{bmatrix} t \\ \tau^* \end{bmatrix} = w_{req}, \qquad
          w_{req} = M \dot\nu + b - w_g - s \sum_j w_{EE2,j} - w_s

where ``M nu_dot + b - w_g`` is EE1's Newton-Euler inverse dynamics
(:attr:`cdpr.dynamics.platform.PlatformDynamics.inverse_euler_function`), ``W`` the wrench matrix
of every column (:func:`cdpr.statics.balance.loaded_wrench_function`) and ``w_EE2,j`` EE2's
reaction on EE1 through the rod (eq. 36) with EE2's inertia riding on EE1
(:func:`cdpr.dynamics.ee2.ee2_inertia_function`):

.. math:: f_j = t_D u_{DC} + m_2 g - m_2 (I - r r^T)\, a_P, \qquad
          w_{EE2,j} = [f_j;\ (D - O') \times f_j]

with ``r`` the rod's axis in {F} and ``a_P = a + alpha x (D - O') + omega x (omega x (D - O'))``
the acceleration of EE1's point at D (EE2 slides freely along ``r``: the rod passes on only the
component of EE2's inertia perpendicular to it; the Coriolis term of EE2's sliding speed is
neglected). ``s`` switches EE2's reaction on (1) or off (0), to compare the two controllers.
``w_s`` is the passive springs' pull on EE1 (:func:`cdpr.passive_wrench.spring_wrench`; zero
without springs).

The actuators' states ``x = [C(3), lE, tB, tD, lA]`` per actuator (7 k, the prediction unknowns
of :data:`cdpr.actuator.model.MODES`) are the EKF's estimates in the loop.
"""

from __future__ import annotations

from functools import cached_property
from typing import Any

import casadi as ca
import numpy as np

from cdpr.dynamics.ee2 import ee2_inertia_function
from cdpr.dynamics.platform import PlatformDynamics
from cdpr.dynamics.robot import RobotDynamics
from cdpr.errors import InvalidInputError
from cdpr.passive_wrench import spring_wrench
from cdpr.robot import Robot
from cdpr.rotations import euler_to_matrix
from cdpr.statics.balance import loaded_wrench_function
from cdpr.statics.wrench import ee2_force, point_wrench

__all__ = ["BufferedCall", "TrackingModel", "pose_vector"]


def pose_vector(q: np.ndarray) -> np.ndarray:
    """The pose 12-vector ``[O'(3), R(9, column-major)]`` of coordinates ``q`` (6,) [m, rad]."""
    R = euler_to_matrix(q[3:6])
    return np.concatenate([q[0:3], R.ravel(order="F")])


class TrackingModel:
    """The wrench EE1's cables must supply (module docstring), built once per robot.

    Parameters
    ----------
    robot
        The controller's robot (mass, inertia, cables, actuators).

    Attributes
    ----------
    robot
        The robot.
    nc, k, m
        Ordinary cables, compliant actuators, columns of ``W`` (``nc + k``).
    tmin, tmax
        The ordinary cables' tension bounds (nc,) [N].
    """

    def __init__(self, robot: Robot) -> None:
        if not isinstance(robot, Robot):
            raise InvalidInputError("robot", robot, "a cdpr.Robot")
        if robot.motion_pattern != "3R3T":
            raise InvalidInputError("robot.motion_pattern", robot.motion_pattern,
                                    "'3R3T' (EE1 tracked in 6 DoF)")
        self.robot = robot
        self.nc, self.k, self.m = len(robot.cables), len(robot.actuators), robot.m
        self.tmin = np.array([c.tension_min for c in robot.cables], dtype=float)
        self.tmax = np.array([c.tension_max for c in robot.cables], dtype=float)
        self.platform = PlatformDynamics(robot)
        self._unstretched = RobotDynamics(robot).unstretched_function  # eq. 32 solved for L0
        self._unstretched_call = BufferedCall(self._unstretched)

    def symbolic(self, q: ca.SX, qd: ca.SX, qdd: ca.SX, x: ca.SX, s: ca.SX
                 ) -> tuple[ca.SX, ca.SX, ca.SX, ca.SX]:
        """``(W (6, m), w_req (6), L (m), pose (12))`` of the module docstring (CasADi SX)."""
        w_id, nu, nud = self.platform.inverse_euler_function(q, qd, qdd)
        R = euler_to_matrix(q[3:6])
        O = q[0:3]
        pose = ca.vertcat(O, ca.reshape(R, 9, 1))
        W, _, L = loaded_wrench_function(self.robot)(x, pose)
        g = self.robot.gravity
        w_ee2 = ca.SX.zeros(6)
        for j, act in enumerate(self.robot.actuators):
            xj = x[7 * j:7 * j + 7]
            C, lE, tD = xj[0:3], xj[3], xj[5]
            D = O + ca.mtimes(R, ca.DM(act.E)) + lE * ca.mtimes(R, ca.DM(act.rod_axis))
            w_ee2 += (point_wrench(D, O, ee2_force(tD, C, D, act.mass_EE2, g))
                      + ee2_inertia_function(act)(pose[3:12], D - O, nu, nud))
        w_req = w_id - s * w_ee2
        if self.robot.springs:  # the passive springs' pull is part of the robot's known wrench
            w_req -= spring_wrench(self.robot, O, R)
        return W, w_req, L, pose

    @cached_property
    def function(self) -> ca.Function:
        """``tracking_terms(q, q_dot, q_ddot, x, s) -> (W, w_req, L, pose)`` (SX Function)."""
        q, qd, qdd = ca.SX.sym("q", 6), ca.SX.sym("q_dot", 6), ca.SX.sym("q_ddot", 6)
        x, s = ca.SX.sym("x", 7 * self.k), ca.SX.sym("s")
        W, w, L, pose = self.symbolic(q, qd, qdd, x, s)
        return ca.Function("tracking_terms", [q, qd, qdd, x, s], [W, w, L, pose],
                           ["q", "q_dot", "q_ddot", "x", "s"], ["W", "w_req", "L", "pose"])

    def unstretched(self, q: np.ndarray, tensions: np.ndarray) -> np.ndarray:
        r"""The ordinary cables' unstretched lengths [m] that give ``tensions`` [N] at ``q``.

        Each cable's elastic law (eq. 32) solved for its L0, ``L0 = l(q) / (1 + t / EA)``
        (:attr:`cdpr.dynamics.robot.RobotDynamics.unstretched_function` of the model).
        """
        return self._unstretched_call(pose_vector(q), tensions)[0]

    def unstretched_symbolic(self, q: ca.SX, tensions: ca.SX) -> ca.SX:
        """:meth:`unstretched` on CasADi symbols (the MPC's winch rates)."""
        R = euler_to_matrix(q[3:6])
        return self._unstretched(ca.vertcat(q[0:3], ca.reshape(R, 9, 1)), tensions)


class BufferedCall:
    """A CasADi Function with dense outputs evaluated through preallocated numpy buffers.

    Returns the outputs in order: vectors as copies, matrices (column-major) as views of the
    buffers, valid until the next call.

    Raises
    ------
    InvalidInputError
        If an output of ``f`` is sparse (the buffer holds only its nonzeros).
    """

    def __init__(self, f: ca.Function) -> None:
        for i in range(f.n_out()):
            if not f.sparsity_out(i).is_dense():
                raise InvalidInputError("f", f.name(), f"a Function with dense outputs (output {i}"
                                        " is sparse: wrap it in ca.densify)")
        self.args = [np.zeros(f.size_in(i)).ravel(order="F") for i in range(f.n_in())]
        self.shapes = [f.size_out(i) for i in range(f.n_out())]
        self.res = [np.zeros(sh[0] * sh[1]) for sh in self.shapes]
        self._buf, self._eval = f.buffer()
        for i, a in enumerate(self.args):
            self._buf.set_arg(i, memoryview(a))
        for i, a in enumerate(self.res):
            self._buf.set_res(i, memoryview(a))

    def __call__(self, *args: Any) -> list[np.ndarray]:
        """The outputs at ``args`` (numpy arrays or numbers, in the Function's input order)."""
        for a, v in zip(self.args, args, strict=True):
            a[:] = v
        self._eval()
        return [r.reshape(sh, order="F") if sh[1] > 1 else r.copy()
                for r, sh in zip(self.res, self.shapes, strict=True)]
