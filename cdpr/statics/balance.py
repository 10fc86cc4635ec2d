"""EE1's whole-robot wrench balance as one symbolic CasADi Function, for optimisers."""

from __future__ import annotations

import casadi as ca

from cdpr.errors import InvalidInputError
from cdpr.kinematics import cable_kinematics, structure_matrix
from cdpr.robot import Robot
from cdpr.statics.wrench import ee2_force, point_wrench, robot_actuator

__all__ = ["balance_function", "loaded_balance_function"]


def balance_function(robot: Robot, actuator: str | int | None = None) -> ca.Function:
    r"""Symbolic whole-robot wrench balance of EE1 for optimisers (CasADi, SX).

    ``balance(x, pose, t) -> r`` (6,) with ``x = [C(3), lE, tB, tD, lA]`` the compliant actuator's
    prediction unknowns (:data:`cdpr.actuator.model.MODES`), ``pose`` the 12-vector of
    :meth:`cdpr.robot.Pose.as_vector` and ``t`` the ordinary cables' tensions [N]:

    .. math:: r = W_{cables}\,t + t_A\,[u_{AC};\ (A - O') \times u_{AC}] + w_{ext} + w_{EE2}

    the same equilibrium as :func:`robot_wrench_matrices`, :func:`external_wrench` and
    :func:`actuator_wrench` (a test checks they agree), written once more in CasADi so an
    optimiser can constrain the tensions (:mod:`cdpr.planning.optimal`). Only robots with one
    compliant actuator are supported.

    Raises
    ------
    InvalidInputError
        If the robot does not have exactly one compliant actuator.
    """
    if len(robot.actuators) != 1:
        raise InvalidInputError("robot", robot.name, "a robot with exactly one compliant actuator")
    robot_actuator(robot, actuator)  # checks the name
    f = loaded_balance_function(robot)
    return ca.Function("robot_balance", f.sx_in(), f.call(f.sx_in()), ["x", "pose", "t"], ["r"])


def loaded_balance_function(robot: Robot) -> ca.Function:
    r"""Symbolic wrench balance of EE1 with every compliant actuator (CasADi, SX).

    ``balance(x, pose, t) -> r`` (6,) with ``x`` the k actuators' prediction unknowns stacked in
    model order (7 k: ``[C(3), lE, tB, tD, lA]`` each), ``pose`` the 12-vector and ``t`` the
    ordinary cables' tensions [N]:

    .. math:: r = W_{cables}\,t + \sum_j \left(t_{A,j}\,[u_{AC,j};\ (A_j - O') \times
              u_{AC,j}] + w_{EE2,j}\right) + w_{ext}

    :func:`balance_function` is its one-actuator case; a robot without actuators has ``x`` of
    size 0.
    """
    k = len(robot.actuators)
    x = ca.SX.sym("x", 7 * k)
    pose = ca.SX.sym("pose", 12)
    t = ca.SX.sym("t", len(robot.cables))
    O, R = pose[0:3], ca.reshape(pose[3:12], 3, 3)
    g = ca.DM(robot.gravity)
    arms, units = [], []
    for c in robot.cables:
        p, _, u = cable_kinematics(ca.DM(c.anchor), ca.DM(c.attachment), O, R, c.pulley)
        arms.append(p)
        units.append(u)
    r = ca.mtimes(structure_matrix(arms, units), t) if robot.cables else ca.DM.zeros(6)
    for j, a in enumerate(robot.actuators):
        xj = x[7 * j:7 * j + 7]
        C, lE, tD, lA = xj[0:3], xj[3], xj[5], xj[6]
        A = O + ca.mtimes(R, ca.DM(a.A))
        D = O + ca.mtimes(R, ca.DM(a.E)) + lE * ca.mtimes(R, ca.DM(a.rod_axis))
        u_AC = (C - A) / ca.norm_2(C - A)
        f_A = a.tension_A(lA) * u_AC  # spring branch at its tension tau* (eq. 4)
        r += point_wrench(A, O, f_A) + point_wrench(D, O, ee2_force(tD, C, D, a.mass_EE2,
                                                                      robot.gravity))
    f_ext = robot.platform.mass * g  # eq. 34
    com = O + ca.mtimes(R, ca.DM(robot.platform.center_of_mass))
    r += point_wrench(com, O, f_ext)
    return ca.Function("robot_balance_all", [x, pose, t], [r], ["x", "pose", "t"], ["r"])
