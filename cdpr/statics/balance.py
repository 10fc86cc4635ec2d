"""EE1's whole-robot wrench balance as one symbolic CasADi Function, for optimisers."""

from __future__ import annotations

import casadi as ca

from cdpr.errors import InvalidInputError
from cdpr.kinematics import cable_kinematics, structure_matrix
from cdpr.passive_wrench import spring_wrench
from cdpr.robot import Robot
from cdpr.statics.wrench import ee2_force, point_wrench, robot_actuator

__all__ = ["balance_function", "loaded_balance_function", "loaded_wrench_function"]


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


def _loaded_terms(robot: Robot, x: ca.SX, pose: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX, ca.SX]:
    """Symbolic ``W`` (6, m), ``w`` (6,), the columns' lengths (m,) and spring tensions (k,).

    ``x``: the k actuators' prediction unknowns (7 k); the columns are the ordinary cables, then
    each actuator's spring branch at A towards C (eq. 3); ``w`` is EE1's weight plus every EE2's
    rod reaction (eqs. 34-36) and the passive springs' pull (:func:`spring_wrench`); the lengths
    are the cables' (a pulley's wrapped arc included) and the spring branches' ``|C A|`` [m]; the
    spring tensions ``tau*`` are eq. 4 at ``lA``.
    """
    O, R = pose[0:3], ca.reshape(pose[3:12], 3, 3)
    g = ca.DM(robot.gravity)
    arms, units, lengths, tau = [], [], [], []
    for c in robot.cables:
        p, length, u = cable_kinematics(ca.DM(c.anchor), ca.DM(c.attachment), O, R, c.pulley)
        arms.append(p)
        units.append(u)
        lengths.append(length)
    f_ext = robot.platform.mass * g  # eq. 34
    w = point_wrench(O + ca.mtimes(R, ca.DM(robot.platform.center_of_mass)), O, f_ext)
    w += spring_wrench(robot, O, R)  # the passive springs' known pull (cdpr.passive_wrench)
    for j, a in enumerate(robot.actuators):
        xj = x[7 * j:7 * j + 7]
        C, lE, tD, lA = xj[0:3], xj[3], xj[5], xj[6]
        p = ca.mtimes(R, ca.DM(a.A))
        D = O + ca.mtimes(R, ca.DM(a.E)) + lE * ca.mtimes(R, ca.DM(a.rod_axis))
        length = ca.norm_2(C - O - p)
        arms.append(p)
        units.append((C - O - p) / length)
        lengths.append(length)
        tau.append(a.tension_A(lA))
        w += point_wrench(D, O, ee2_force(tD, C, D, a.mass_EE2, robot.gravity))
    W = structure_matrix(arms, units) if arms else ca.SX.zeros(6, 0)
    return W, w, ca.vertcat(*lengths), ca.vertcat(*tau)


def loaded_wrench_function(robot: Robot) -> ca.Function:
    r"""EE1's loaded wrench system at one pose as a CasADi Function (SX), for one-pose callers.

    ``wrench(x, pose) -> (W, w, L)``: the wrench matrix ``W`` (6, m) of every column (ordinary
    cables, then one spring branch per actuator, eq. 3), the external wrench ``w`` (6,) [N, N m]
    (EE1's weight, the passive springs' pull and every EE2's rod reaction, eqs. 34-36) and the
    columns' lengths ``L`` (m,) [m], from the actuators' prediction unknowns ``x`` (7 k) and the
    pose's 12-vector: the same
    terms as :func:`loaded_balance_function` (``r = W [t; tau*] + w``) and as the vectorised
    :func:`~cdpr.statics.wrench.robot_wrench_matrices`, :func:`~cdpr.statics.wrench.external_wrench`
    and :func:`~cdpr.statics.wrench.actuator_wrench` (a test holds them equal).
    """
    x = ca.SX.sym("x", 7 * len(robot.actuators))
    pose = ca.SX.sym("pose", 12)
    W, w, L, _ = _loaded_terms(robot, x, pose)
    return ca.Function("robot_wrench", [x, pose], [W, w, L], ["x", "pose"], ["W", "w", "L"])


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
    x = ca.SX.sym("x", 7 * len(robot.actuators))
    pose = ca.SX.sym("pose", 12)
    t = ca.SX.sym("t", len(robot.cables))
    W, w, _, tau = _loaded_terms(robot, x, pose)
    r = ca.mtimes(W, ca.vertcat(t, tau)) + w
    return ca.Function("robot_balance_all", [x, pose, t], [r], ["x", "pose", "t"], ["r"])
