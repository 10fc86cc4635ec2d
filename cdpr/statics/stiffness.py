r"""EE1's Cartesian stiffness and natural frequencies at an equilibrium, from the one model.

The elasto-geometric system (:func:`elastic_equations`, the one that
:func:`cdpr.fk.elastic.elastic_fk` solves) holds, at fixed unstretched lengths :math:`L_{0,i}`
and winch lengths :math:`l_{B0}`, with unknowns EE1's pose :math:`q`, the ordinary cables'
tensions :math:`t` and each compliant actuator's state :math:`x = [C, l_E, t_B, t_D, l_A]`:

- per ordinary cable its elastic law (eq. 32), the length from
  :func:`cdpr.kinematics.cable_kinematics` (a swivel pulley's exit and wrapped arc included);
- each actuator's 7 equations, :meth:`cdpr.actuator.model.ActuatorModel.residual` (node C's
  balance, B-C and C-D elastic, the spring branch C-A, EE2 on its rod);
- EE1's net wrench :math:`f(q, t, x)`, :func:`cdpr.statics.balance.loaded_balance_function`.

The stiffness is the derivative of the net wrench with the first two groups ``g(q, s) = 0``
(``s = [t, x]``) held, by CasADi's automatic differentiation and static condensation of
``s`` (node C and EE2 included):

.. math:: K = -\frac{df}{dq} = -\left(f_q - f_s\, g_s^{-1} g_q\right)

It holds every term: the cables' axial stiffness :math:`W \mathrm{diag}(EA_i/L_{0,i}) W^T`, the
tension-dependent (geometric) term, the pulleys, the spring branch kA, B-C (EA_B) and C-D
(EA_D) in series through node C, EE2's reaction on the rod, and the moment of EE1's weight. The
pose change is :math:`dq = [dO'; d\theta]`, with :math:`R = (I + [d\theta]_\times) R_0`: a
translation of O' [m] and a small rotation about the axes of {F} [rad]; wrenches are forces [N]
and moments about O' [N m], so :math:`dw = -K\,dq` and :math:`K^{-1} = dq/dw_{ext}`. At an
equilibrium the system is conservative (elastic cables, weights, a frictionless rod) and K is
symmetric.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import casadi as ca
import numpy as np

from cdpr import cache
from cdpr.actuator.model import ActuatorModel
from cdpr.errors import InvalidInputError, SingularGeometryError
from cdpr.kinematics import cable_kinematics, motion_selection
from cdpr.passive_wrench import spring_wrenches
from cdpr.pose import Pose
from cdpr.robot import Robot
from cdpr.statics.balance import loaded_balance_function
from cdpr.statics.loaded import per_actuator
from cdpr.statics.sag_terms import straight_only

__all__ = ["directional_stiffness", "elastic_equations", "mass_matrix", "natural_frequencies",
           "pattern_eigenvalues", "stiffness_matrix"]

#: Default largest residual of the given state accepted as an equilibrium, relative to
#: ``1 + `` the force scale (largest tension, EE1's weight) [N, N m, m].
EQUILIBRIUM_TOL = 1e-6


def elastic_equations(robot: Robot, O: Any, R: Any, t: Any, x: Any, L0: Any) -> Any:
    """The elasto-geometric equations at one pose (CasADi SX), in this order.

    Parameters
    ----------
    robot
        The robot.
    O, R
        EE1's position O' [m] (3) and rotation (3 x 3), symbolic.
    t
        Ordinary cables' tensions [N] (nc).
    x
        The actuators' states ``[C(3), lE, tB, tD, lA]`` stacked (7 k) [m, N].
    L0
        The cables' unstretched lengths, then each actuator's winch length lB0 (nc + k) [m].

    Returns
    -------
    casadi.SX
        ``nc`` elastic laws [m] (eq. 32), ``7 k`` actuator equations (:data:`EQUATIONS`
        of :mod:`cdpr.actuator.model`), EE1's net wrench (6) [N, N m] (eqs. 33-36).
    """
    nc = len(robot.cables)
    pose12 = ca.vertcat(O, ca.reshape(R, 9, 1))
    eqs = []
    for i, c in enumerate(robot.cables):
        _, length, _ = cable_kinematics(ca.DM(c.anchor), ca.DM(c.attachment), O, R, c.pulley)
        eqs.append(length - L0[i] * (1 + t[i] / c.EA))  # eq. 32
    for j in range(len(robot.actuators)):  # each actuator's own 7 equations
        model = ActuatorModel(robot, j)
        eqs.append(model.residual(ca.vertcat(x[7 * j:7 * j + 7], L0[nc + j]), pose12))
    eqs.append(loaded_balance_function(robot)(x, pose12, t))
    return ca.vertcat(*eqs)


def _jacobian_function(robot: Robot) -> ca.Function:
    """``(pose12, s, L0) -> (r, dr/dq, dr/ds, dr/dL0)`` at ``dq = 0`` (first-order rotation)."""
    nc, na = len(robot.cables), len(robot.actuators)
    q = ca.SX.sym("dq", 6)
    pose = ca.SX.sym("pose", 12)
    s = ca.SX.sym("s", nc + 7 * na)
    L0 = ca.SX.sym("L0", nc + na)
    w = q[3:6]
    skew = ca.vertcat(ca.horzcat(0, -w[2], w[1]), ca.horzcat(w[2], 0, -w[0]),
                      ca.horzcat(-w[1], w[0], 0))
    O = pose[0:3] + q[0:3]
    R = ca.mtimes(ca.DM.eye(3) + skew, ca.reshape(pose[3:12], 3, 3))  # exact to first order
    r = elastic_equations(robot, O, R, s[:nc], s[nc:], L0)
    r0 = ca.substitute(r, q, ca.DM.zeros(6))
    jac = [ca.substitute(ca.jacobian(r, v), q, ca.DM.zeros(6)) for v in (q, s, L0)]
    return ca.Function("stiffness_jacobians", [pose, s, L0], [r0, *jac],
                       ["pose", "s", "L0"], ["r", "r_q", "r_s", "r_L0"])


def _states(robot: Robot, states: Any, lB0: Any) -> tuple[np.ndarray, np.ndarray]:
    """The actuators' stacked states (7 k) and winch lengths (k) from the caller's forms."""
    na = len(robot.actuators)
    if not na:
        if states is not None and np.size(states) != 0:
            raise InvalidInputError("states", states, "None: the robot has no compliant actuator")
        return np.zeros(0), np.zeros(0)
    if states is None:
        raise InvalidInputError("states", None, "each compliant actuator's equilibrium")
    if isinstance(states, Sequence) and all(hasattr(s, "lB0") for s in states):
        if len(states) != na:
            raise InvalidInputError("states", len(states), f"{na} actuator equilibria")
        x = np.concatenate([[*np.ravel(s.C), s.lE, s.tension_B, s.tension_D, s.lA]
                            for s in states]).astype(float)
        winch = np.array([float(s.lB0) for s in states]) if lB0 is None else None
    else:
        x = np.asarray(states, dtype=float).ravel()
        if x.shape != (7 * na,):
            raise InvalidInputError("states", np.shape(states), f"({7 * na},) actuator states"
                                    " [C(3), lE, tB, tD, lA] per actuator, or their equilibria")
        if lB0 is None:
            raise InvalidInputError("lB0", None, "the compliant actuators' winch lengths [m]")
        winch = None
    if winch is None:
        winch = np.array(per_actuator("lB0", lB0, robot), dtype=float)
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(winch)) and np.all(winch > 0)):
        raise InvalidInputError("states", x.tolist(), "finite states and winch lengths > 0")
    return x, winch


def stiffness_matrix(
    robot: Robot,
    pose: Pose,
    tensions: Any,
    states: Any = None,
    *,
    lB0: Any = None,
    unstretched: Any = None,
    tol: float = EQUILIBRIUM_TOL,
) -> np.ndarray:
    r"""EE1's Cartesian stiffness matrix K (6 x 6) at an equilibrium, at fixed unstretched lengths.

    Parameters
    ----------
    robot
        The robot.
    pose
        EE1's pose at the equilibrium.
    tensions
        The ordinary cables' tensions [N] (nc,), model order: a
        :class:`~cdpr.statics.results.RobotEquilibrium`'s ``tensions[:nc]`` or an
        :class:`~cdpr.fk.ElasticFK`'s ``tensions``.
    states
        Robots with compliant actuators: each actuator's equilibrium, a sequence of
        :class:`~cdpr.actuator.results.EquilibriumResult` (a ``RobotEquilibrium``'s
        ``actuators``; lB0 read from them), or the stacked ``[C(3), lE, tB, tD, lA]`` (7 k,)
        [m, N] (an ``ElasticFK``'s ``actuator``) with ``lB0``.
    lB0
        The winch lengths [m] (one for all, a sequence or ``{name: lB0}``), with stacked states.
    unstretched
        The cables' unstretched lengths [m] (nc,); default: the ones that give ``tensions`` at
        ``pose`` (the elastic laws solved for them, exactly: they are affine in L0).
    tol
        Largest residual of the equations at the given state [N, N m, m] accepted as an
        equilibrium, relative to ``1 +`` the force scale (the largest tension [N], EE1's weight).

    Returns
    -------
    numpy.ndarray
        K (6, 6): ``dw = -K dq`` with ``dq = [dO' [m], dtheta [rad]]`` (translation of O',
        small rotation about {F}'s axes) and ``w`` the wrench on EE1 [N; N m about O']. Blocks
        ``K[:3, :3]`` [N/m], ``K[:3, 3:]`` [N/rad], ``K[3:, :3]`` [N], ``K[3:, 3:]``
        [N m/rad]. Symmetric at an equilibrium (a conservative system).

    Raises
    ------
    InvalidInputError
        Bad tensions, states or lengths, or a state that is not an equilibrium within ``tol``;
        a robot with catenary cables (named); a passive spring of zero length at the pose.
    SingularGeometryError
        If the cables' and actuators' equations do not determine their unknowns at this pose
        (e.g. a branch of zero length).
    """
    straight_only(robot, "straight cables for the stiffness (the sagging one is not modelled)")
    nc = len(robot.cables)
    if not isinstance(pose, Pose):
        raise InvalidInputError("pose", pose, "a cdpr.Pose")
    if robot.springs:  # a passive spring of zero length: no direction (not a bad tension)
        spring_wrenches(robot, pose.as_vector()[None])
    t = np.asarray(tensions, dtype=float).ravel() if np.ndim(tensions) <= 1 else None
    if t is None or t.shape != (nc,) or not np.all(np.isfinite(t)):
        raise InvalidInputError("tensions", tensions, f"{nc} finite tensions [N], model order")
    x, winch = _states(robot, states, lB0)
    fun = cache.cached(("statics.stiffness", robot.fingerprint),
                       lambda: _jacobian_function(robot))
    s = np.concatenate([t, x])
    p12 = pose.as_vector()
    if unstretched is None:  # the elastic laws are affine in L0: one exact Newton step
        r0, *_, jL = (np.asarray(v, dtype=float) for v in fun(p12, s, np.r_[np.ones(nc), winch]))
        L0 = np.ones(nc) - r0.ravel()[:nc] / jL[:nc, :nc].diagonal()
    else:
        L0 = np.asarray(unstretched, dtype=float).ravel()
        if L0.shape != (nc,) or not np.all(np.isfinite(L0)) or np.any(L0 <= 0):
            raise InvalidInputError("unstretched", unstretched, f"{nc} finite lengths > 0 [m]")
    r, r_q, r_s, _ = (np.asarray(v, dtype=float) for v in fun(p12, s, np.r_[L0, winch]))
    worst = float(np.abs(r).max(initial=0.0))
    scale = 1.0 + max(np.abs(s).max(initial=0.0),
                      robot.platform.mass * float(np.linalg.norm(robot.gravity)))
    if not worst <= tol * scale:
        raise InvalidInputError("tensions", t.tolist(), f"an equilibrium at the pose within"
                                f" {tol * scale:.3g} (N, N m, m): the equations leave a residual"
                                f" of {worst:.3g}")
    m = len(s)
    g_q, g_s, f_q, f_s = r_q[:m], r_s[:m], r_q[m:], r_s[m:]
    if m:
        if np.linalg.matrix_rank(g_s) < m:
            raise SingularGeometryError("stiffness: the cables' and actuators' equations do not"
                                        " determine their tensions and states at this pose")
        f_q = f_q - f_s @ np.linalg.solve(g_s, g_q)  # static condensation of t, C, lE, ...
    return -f_q


def mass_matrix(robot: Robot, pose: Pose | None = None) -> np.ndarray:
    r"""EE1's mass matrix (6 x 6) for ``[v_O', omega]`` in {F}, about O'.

    .. math:: M = \begin{bmatrix} m I & -m [c]_\times \\ m [c]_\times &
              R I_G R^T - m [c]_\times^2 \end{bmatrix}, \quad c = R\, c_M

    with the platform's mass m [kg], centre of mass :math:`c_M` in {M} [m] and inertia
    :math:`I_G` about it [kg m^2] (the model file's). Blocks [kg], [kg m], [kg m^2].
    """
    pose = robot.pose if pose is None else pose
    P = robot.platform
    c = pose.rotation @ P.center_of_mass
    S = np.array([[0.0, -c[2], c[1]], [c[2], 0.0, -c[0]], [-c[1], c[0], 0.0]])
    M = np.zeros((6, 6))
    M[:3, :3] = P.mass * np.eye(3)
    M[:3, 3:] = -P.mass * S
    M[3:, :3] = P.mass * S
    M[3:, 3:] = pose.rotation @ P.inertia @ pose.rotation.T - P.mass * S @ S
    return M


def _reduced(robot: Robot, K: Any, pose: Pose, length: float = 1.0) -> np.ndarray:
    """The motion pattern's rows of K, rotations scaled by a length [m], symmetrised."""
    K = np.asarray(K, dtype=float)
    if K.shape != (6, 6) or not np.all(np.isfinite(K)):
        raise InvalidInputError("stiffness", np.shape(K), "a finite 6 x 6 stiffness matrix")
    scale = np.r_[np.ones(3), np.full(3, 1.0 / length)]
    S = motion_selection(robot.motion_pattern, pose.rotation)
    Kr = S @ (scale[:, None] * K * scale[None, :]) @ S.T
    return 0.5 * (Kr + Kr.T)


def pattern_eigenvalues(robot: Robot, stiffness: Any, pose: Pose | None = None,
                        length: float = 1.0) -> np.ndarray:
    r"""Eigenvalues (ascending) of K on the motion pattern's rows, rotations scaled by a length.

    ``S D K D S^T`` with ``S`` the pattern's rows (:func:`cdpr.kinematics.motion_selection`)
    and ``D = diag(1, 1, 1, 1/length, 1/length, 1/length)``: every entry then in N/m (a
    rotation of ``d / length`` rad counted as a displacement ``d`` [m]). ``length`` [m] > 0.
    """
    if not (isinstance(length, (int, float)) and np.isfinite(length) and length > 0):
        raise InvalidInputError("length", length, "a characteristic length > 0 [m]")
    pose = robot.pose if pose is None else pose
    return np.linalg.eigvalsh(_reduced(robot, stiffness, pose, float(length)))


def directional_stiffness(robot: Robot, stiffness: Any, direction: Any, pose: Pose | None = None,
                          length: float = 1.0) -> float:
    r"""Stiffness along a chosen direction [N/m]: :math:`1 / (d^T K_r^{-1} d)`.

    The load along the unit direction ``d`` per displacement along it when every other
    coordinate is free (a compliance, not the Rayleigh quotient). ``d``: n numbers on the motion
    pattern's coordinates, rotations scaled by ``length`` [m] as in :func:`pattern_eigenvalues`
    (for 3R3T ``(0, 0, 1, 0, 0, 0)`` is a vertical push). 0 where K is singular on them.

    Raises
    ------
    InvalidInputError
        A direction of the wrong size or zero, or a bad length.
    """
    pose = robot.pose if pose is None else pose
    d = np.asarray(direction, dtype=float).ravel()
    if d.shape != (robot.n,) or not np.all(np.isfinite(d)) or not np.any(d):
        raise InvalidInputError("direction", direction, f"{robot.n} finite numbers, not all zero,"
                                f" on the {robot.motion_pattern} pattern's coordinates")
    pattern_eigenvalues(robot, stiffness, pose, length)  # checks K and the length
    Kr = _reduced(robot, stiffness, pose, float(length))
    d = d / np.linalg.norm(d)
    try:
        compliance = float(d @ np.linalg.solve(Kr, d))
    except np.linalg.LinAlgError:
        return 0.0
    return 1.0 / compliance if compliance > 0 else 0.0


def natural_frequencies(robot: Robot, stiffness: Any, pose: Pose | None = None,
                        ) -> tuple[np.ndarray, np.ndarray]:
    r"""EE1's natural frequencies [Hz] and mode shapes from K and its mass matrix.

    The generalized eigenproblem :math:`K \phi = \omega^2 M \phi` on the motion pattern's
    coordinates (``S K S^T``, ``S M S^T``; :func:`mass_matrix`), solved through M's Cholesky
    factor. EE2 and node C follow quasi-statically (their equilibrium is condensed into K;
    their masses are not in M).

    Parameters
    ----------
    robot
        The robot (EE1's mass, centre of mass and inertia).
    stiffness
        K (6, 6) of :func:`stiffness_matrix` at ``pose``.
    pose
        EE1's pose (default: the nominal pose).

    Returns
    -------
    frequencies, modes
        ``omega / (2 pi)`` [Hz] ascending, (n,) for the pattern's n degrees of freedom (an
        unstable direction, ``omega^2 < 0``, gives ``-sqrt(-omega^2) / (2 pi)``), and the
        mass-normalised mode shapes (6, n) in ``[dO' [m], dtheta [rad]]`` (``phi^T M phi = 1``).

    Raises
    ------
    InvalidInputError
        K not 6 x 6 and symmetric (within 1e-8 relative), or a mass matrix that is not
        positive definite on the pattern's coordinates (zero mass or inertia).
    """
    pose = robot.pose if pose is None else pose
    K = np.asarray(stiffness, dtype=float)
    if K.shape != (6, 6) or not np.all(np.isfinite(K)) or (
            np.abs(K - K.T).max() > 1e-8 * max(np.abs(K).max(), 1e-300)):
        raise InvalidInputError("stiffness", np.shape(K), "a finite symmetric 6 x 6 K"
                                " [N/m, N m/rad] (stiffness_matrix at an equilibrium)")
    S = motion_selection(robot.motion_pattern, pose.rotation)
    Kr, Mr = _reduced(robot, K, pose), S @ mass_matrix(robot, pose) @ S.T
    try:
        L = np.linalg.cholesky(0.5 * (Mr + Mr.T))
    except np.linalg.LinAlgError:
        raise InvalidInputError("robot.platform", robot.platform.mass, "a mass and inertia"
                                " that make EE1's mass matrix positive definite") from None
    Li = np.linalg.inv(L)
    lam, y = np.linalg.eigh(Li @ Kr @ Li.T)
    modes = S.T @ (Li.T @ y)
    return np.sign(lam) * np.sqrt(np.abs(lam)) / (2 * np.pi), modes
