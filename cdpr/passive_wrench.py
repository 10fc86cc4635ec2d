r"""The passive springs' wrench on EE1: one CasADi expression, for the symbolic and numpy paths.

Each spring j (:class:`cdpr.passive.PassiveSpring`, CASPR's ``CableModelPassiveLinearSpring``)
pulls EE1 at its attachment with the force ``f_j = K_j (l_j - l_{0,j})`` [N] along ``u_j``, the
unit vector from the attachment towards the anchor; its wrench about O' is a cable column of
eq. 3 times that known force:

.. math:: w_s = \sum_j K_j (l_j - l_{0,j})\,[u_j;\ (R b_j) \times u_j], \qquad
          l_j = |a_j - O' - R b_j|

the length, unit vector and arm from :func:`cdpr.kinematics.cable_kinematics` (the one cable
kinematics), the column from :func:`cdpr.kinematics.structure_matrix`. ``f_j < 0`` (a compressed
spring, ``l_j < l_{0,j}``) pushes EE1 away from the anchor, as in CASPR. The wrench is the
negative gradient of the potential ``sum_j K_j (l_j - l_{0,j})^2 / 2`` with respect to EE1's
position (and, for the moments, its small rotations about {F}'s axes).

:func:`spring_wrench` is the expression (built into EE1's symbolic balance,
:mod:`cdpr.statics.balance`); :func:`spring_wrenches` evaluates the same expression, as a CasADi
Function built once per robot (:mod:`cdpr.cache`), over N poses for the vectorised external
wrench (:func:`cdpr.statics.wrench.external_wrench`).
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from cdpr import cache
from cdpr.kinematics import cable_kinematics, structure_matrix
from cdpr.robot import Robot

__all__ = ["spring_energy", "spring_function", "spring_terms", "spring_wrench", "spring_wrenches"]


def spring_terms(robot: Robot, O: Any, R: Any) -> tuple[Any, Any, Any]:
    """The springs' columns ``W_s`` (6, k), lengths ``l`` (k,) [m] and forces ``f`` (k,) [N].

    ``O`` (3) [m] and ``R`` (3 x 3) are CasADi symbols or matrices of EE1's pose.
    """
    arms, units, lengths = [], [], []
    for s in robot.springs:
        p, length, u = cable_kinematics(ca.DM(s.anchor), ca.DM(s.attachment), O, R)
        arms.append(p)
        units.append(u)
        lengths.append(length)
    if not arms:
        return ca.DM.zeros(6, 0), ca.DM.zeros(0), ca.DM.zeros(0)
    L = ca.vertcat(*lengths)
    f = ca.vertcat(*[s.force(lengths[j]) for j, s in enumerate(robot.springs)])
    return structure_matrix(arms, units), L, f


def spring_wrench(robot: Robot, O: Any, R: Any) -> Any:
    """The springs' total wrench on EE1 about O' [N, N m] (6,): ``W_s f`` (zero without springs)."""
    if not robot.springs:
        return ca.DM.zeros(6)
    W, _, f = spring_terms(robot, O, R)
    return ca.mtimes(W, f)


def spring_energy(robot: Robot, O: Any, R: Any) -> Any:
    """The springs' potential energy ``sum_j K_j (l_j - l_0j)^2 / 2`` [J] (CasADi, 0 without)."""
    _, L, _ = spring_terms(robot, O, R)
    return sum((s.stiffness / 2 * (L[j] - s.rest_length) ** 2 for j, s in enumerate(robot.springs)),
               ca.DM(0.0))


def spring_function(robot: Robot) -> ca.Function:
    """``springs(pose) -> (w, l, f)``: :func:`spring_wrench`, lengths and forces at a 12-vector.

    ``pose = [O'(3), R(9, column-major)]`` (:meth:`cdpr.pose.Pose.as_vector`); built once per
    robot. Called with an (12, N) matrix it evaluates N poses (CasADi's column-wise map).
    """
    def build() -> ca.Function:
        pose = ca.SX.sym("pose", 12)
        O, R = pose[0:3], ca.reshape(pose[3:12], 3, 3)
        W, L, f = spring_terms(robot, O, R)
        w = ca.mtimes(W, f) if robot.springs else ca.SX.zeros(6)
        return ca.Function("passive_springs", [pose], [w, L, f], ["pose"], ["w", "l", "f"])

    return cache.cached(("passive.springs", robot.fingerprint), build)


def spring_wrenches(robot: Robot, P: np.ndarray) -> np.ndarray:
    """The springs' wrenches (N, 6) [N, N m about O'] at N poses ``P`` (N, 12); zeros without."""
    P = np.asarray(P, dtype=float)
    if not robot.springs:
        return np.zeros((P.shape[0], 6))
    w = spring_function(robot)(P.T)[0]
    return np.asarray(w, dtype=float).reshape(6, P.shape[0]).T
