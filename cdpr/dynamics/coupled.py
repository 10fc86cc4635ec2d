r"""The whole robot's equations of motion as CasADi expressions (issue 26, item 1).

The equations are the elasto-geometric system of the statics,
:func:`cdpr.statics.stiffness.elastic_equations` (every ordinary cable's elastic law, each
compliant actuator's 7 equations of :class:`cdpr.actuator.model.ActuatorModel`, EE1's net wrench of
:func:`cdpr.statics.balance.loaded_balance_function`), with inertia added where the statics have
none. Nothing of the mechanism is written a second time:

- the tensions: each elastic law is affine in its tension (and the spring branch's in lA), solved
  exactly by :func:`cdpr.dynamics.model.affine_root`; damping on the elongation rates (CasADi's
  ``jtimes`` along the velocities), cables one-sided, ``t = max(0, EA (l - L0) / L0 + c ds/dt)``
  (eq. 32), the actuator's branches by :func:`cdpr.dynamics.model.damped_branches`;
- node C: ``m_C C'' = f_C - c_C C'`` with ``f_C`` the actuator's force balance (its residual
  ``r[0:3]`` at those tensions; a massless node gets the regularising inertia ``mass_C_reg``
  without weight, as :class:`cdpr.dynamics.model.ActuatorDynamics`);
- EE2 rides on the moving rod: ``D = E + lE V`` (from the actuator's ``points``), its acceleration
  ``D'' = a + alpha x (D - O') + omega x (omega x (D - O')) + 2 omega x V lE' + V lE''`` obtained
  by AD of ``D(O', R, lE)``; along the rod ``m_2 V . D'' = r_rod - c_v lE' - F_c tanh(lE'/w)``
  (``r_rod`` the actuator's rod balance: the plain cable's pull and EE2's weight along V);
- EE1 (:mod:`cdpr.dynamics.platform`): ``M nu' + b = w_net - sum_j [m_2 D_j''; (D_j - O') x
  m_2 D_j''] - [0; I_2 alpha + omega x I_2 omega]`` with ``w_net`` the statics' net wrench on EE1
  (its cables, spring branches, weight and each EE2's pull ``t_D u_DC + m_2 g`` at D): the rod's
  reaction on EE1 is that pull minus EE2's inertia force (friction on the rod is internal).

EE1's and EE2's accelerations come from one linear solve (6 + k unknowns, the constrained mass
matrix); C's are explicit. At rest and in equilibrium every acceleration is zero exactly when the
statics hold: the quasi-static limit is :func:`cdpr.statics.solve_robot`'s.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from cdpr.actuator.model import EQ, ActuatorModel
from cdpr.dynamics.model import DynamicsOptions, affine_root, damped_branches
from cdpr.dynamics.platform import PlatformDynamics, quaternion_rate, rigid_body_terms, skew
from cdpr.passive_wrench import spring_energy
from cdpr.robot import Robot
from cdpr.rotations import quaternion_to_matrix
from cdpr.spring import curve_energy
from cdpr.statics.stiffness import elastic_equations
from cdpr.statics.wrench import point_wrench

__all__ = ["equations_of_motion"]

#: Gain [1/s] pulling the quaternion's norm back to 1 (``q' += k (1 - |q|^2) q``); the rotation
#: is that of the normalised quaternion, so the term never changes the motion.
QUATERNION_GAIN = 1.0
#: Newton steps of the quasi-static node per evaluation (from the state's C, which follows the
#: solution: quadratic convergence from an integrator-accurate start; a third step changed no
#: test's answer and tripled the compile time).
NODE_NEWTON_STEPS = 2


def equations_of_motion(robot: Robot, layout: Any, options: Any) -> dict[str, Any]:
    """Symbolic ``xdot(x, u)``, the energy and outputs of the robot (see the module docstring).

    Parameters
    ----------
    robot
        The robot.
    layout
        The state layout (:class:`cdpr.dynamics.state.StateLayout`).
    options
        :class:`cdpr.dynamics.state.RobotDynamicsOptions`.

    Returns
    -------
    dict
        SX ``x``, ``u``, ``xdot``, ``energy`` [J], ``tensions`` (ordinary cables, then per
        actuator ``tA, tB, tD``) [N], ``pose`` (12), ``L`` (the unstretched lengths, nc + k) [m];
        for a given EE1 acceleration ``acc6 = [a, alpha]``, ``w_cables`` (the wrench [N, N m]
        about O' the ordinary cables must supply) and ``lE_dd`` (each EE2's acceleration on its
        rod [m/s^2]).
    """
    nc, k = len(robot.cables), len(robot.actuators)
    ao: DynamicsOptions = options.actuator
    x, u = ca.SX.sym("x", layout.nx), ca.SX.sym("u", layout.nu)
    O, quat = x[layout.slice("position")], x[layout.slice("quaternion")]
    v, om = x[layout.slice("velocity")], x[layout.slice("omega")]
    C = [x[layout.slice(f"C/{a.name}")] for a in robot.actuators]
    lE = [x[layout.index(f"lE/{a.name}")] for a in robot.actuators]
    vC = [x[layout.slice(f"vC/{a.name}")] for a in robot.actuators]
    vE = [x[layout.index(f"vE/{a.name}")] for a in robot.actuators]
    if options.inputs == "rate":
        L, Ld = x[layout.slice("lengths")], u
    else:
        L, Ld = u, ca.DM.zeros(nc + k)
    # build on an independent rotation symbol R and its rate Rd, substituted at the end
    Rs, Rd = ca.SX.sym("R", 3, 3), ca.SX.sym("Rd", 3, 3)
    t = ca.SX.sym("t", nc)
    br = ca.SX.sym("branches", 3 * k)  # tB, tD, lA of each actuator
    xa = ca.vertcat(*[ca.vertcat(C[j], lE[j], br[3 * j:3 * j + 3]) for j in range(k)])
    r = elastic_equations(robot, O, Rs, t, xa, L)
    unknowns = ca.vertcat(t, br)
    q = ca.vertcat(O, ca.vec(Rs), *C, *lE, L)
    qd = ca.vertcat(v, ca.vec(Rd), *vC, *vE, Ld)
    t_dyn, s_cables = [], []
    for i in range(nc):  # eq. 32, one-sided, damped
        s, t_el = affine_root(r[i], t[i], unknowns)
        s_cables.append(s)
        t_dyn.append(ca.fmax(0, t_el + options.damping_cables * ca.jtimes(s, q, qd)))
    b_dyn, s_branches, LA_all = [], [], []
    for j, a in enumerate(robot.actuators):
        e = nc + 7 * j
        sB, tB_el = affine_root(r[e + EQ["elastic_B"]], br[3 * j], unknowns)
        sD, tD_el = affine_root(r[e + EQ["elastic_D"]], br[3 * j + 1], unknowns)
        _, LA = affine_root(r[e + EQ["length_A"]], br[3 * j + 2], unknowns)
        rate = {n: ca.jtimes(s, q, qd) for n, s in (("B", sB), ("D", sD), ("A", LA))}
        b_dyn += list(damped_branches(a, ao, tB_el, tD_el, LA, rate))
        s_branches += [sB, sD]
        LA_all.append(LA)
    r_dyn = ca.substitute(r, unknowns, ca.vertcat(*t_dyn, *b_dyn))
    r_free = ca.substitute(r, unknowns, ca.vertcat(ca.DM.zeros(nc), *b_dyn))  # cables removed

    # accelerations: EE1's [a, alpha] and EE2's lE'' from one linear system
    acc = ca.SX.sym("acc", 6 + k)
    a_O, alpha = acc[0:3], acc[3:6]
    Rdd = ca.mtimes(skew(alpha), Rs) + ca.mtimes(skew(om), Rd)
    pose12 = ca.vertcat(O, ca.vec(Rs))
    platform = PlatformDynamics(robot)
    M1, b1, _ = platform.terms(Rs, om)
    I2 = np.diag(np.asarray(options.inertia_EE2, dtype=float))
    M2, b2, _ = rigid_body_terms(0.0, np.zeros(3), I2, robot.gravity, Rs, om)
    net = r_dyn[nc + 7 * k:nc + 7 * k + 6]  # EE1's net static wrench (weights included)
    eq_EE1 = ca.mtimes(M1, acc[0:6]) + b1 - net + k * (ca.mtimes(M2, acc[0:6]) + b2)  # k EE2s
    eq_rod, xdot_C, aC, energy_kin, energy_pot, f_nodes = [], [], [], 0, 0, []
    g = ca.DM(robot.gravity)
    for j, a in enumerate(robot.actuators):
        model = ActuatorModel(robot, j)
        w = ca.vertcat(C[j], lE[j], 0, 0, 0, L[nc + j])
        _, D, _, V, _ = model.points(w, pose12)
        qj = ca.vertcat(O, ca.vec(Rs), lE[j])
        qdj = ca.vertcat(v, ca.vec(Rd), vE[j])
        D_dot = ca.jtimes(D, qj, qdj)
        D_dd = (ca.jtimes(D, qj, ca.vertcat(a_O, ca.vec(Rdd), acc[6 + j]))
                + ca.jtimes(D_dot, qj, qdj))
        eq_EE1 += point_wrench(D, O, a.mass_EE2 * D_dd)
        f_rod = (r_dyn[nc + 7 * j + EQ["rod"]] - ao.friction_viscous * vE[j]
                 - ao.friction_coulomb * ca.tanh(vE[j] / ao.coulomb_width))
        eq_rod.append(a.mass_EE2 * ca.dot(V, D_dd) - f_rod)
        m_C = a.mass_C if a.mass_C > 0 else ao.mass_C_reg
        f_C = r_dyn[nc + 7 * j:nc + 7 * j + 3] - ao.damping_C * vC[j]
        aC.append(f_C / m_C)
        f_nodes.append(f_C)
        energy_kin += 0.5 * a.mass_EE2 * ca.sumsqr(D_dot) + 0.5 * m_C * ca.sumsqr(vC[j])
        energy_pot -= a.mass_EE2 * ca.dot(g, D) + a.mass_C * ca.dot(g, C[j])
        xdot_C.append(vC[j])
    E_all = ca.vertcat(eq_EE1, *eq_rod)
    A = ca.jacobian(E_all, acc)
    sol = ca.solve(A, -ca.substitute(E_all, acc, ca.DM.zeros(6 + k)))

    # inverse dynamics for a given EE1 acceleration: EE2's lE'' from the rod, then the wrench
    # the ordinary cables must supply (everything else on EE1 included: weights, springs, EE2)
    acc6, lz = ca.SX.sym("acc6", 6), ca.SX.sym("lE_dd", k)
    at = ca.vertcat(acc6, lz)
    rods = ca.substitute(ca.vertcat(*eq_rod), acc, at)
    lE_dd = ca.solve(ca.jacobian(rods, lz), -ca.substitute(rods, lz, ca.DM.zeros(k)))
    free = r_free[nc + 7 * k:nc + 7 * k + 6]
    w_req = ca.substitute(ca.substitute(eq_EE1 + net - free, acc, at), lz, lE_dd)

    nu = ca.vertcat(v, om)
    qn = ca.sumsqr(quat)
    xdot = ca.vertcat(v, quaternion_rate(quat, om) + QUATERNION_GAIN * (1 - qn) * quat,
                      *xdot_C, *vE, sol[0:6], *aC, sol[6:6 + k])
    if options.inputs == "rate":
        xdot = ca.vertcat(xdot, u)

    # energy: kinetic + gravitational + elastic [J]
    energy_kin += 0.5 * ca.dot(nu, ca.mtimes(M1 + k * M2, nu))
    energy_pot -= robot.platform.mass * ca.dot(
        g, O + ca.mtimes(Rs, ca.DM(robot.platform.center_of_mass)))
    energy_pot += spring_energy(robot, O, Rs)  # the passive springs' K (l - l0)^2 / 2
    for i, c in enumerate(robot.cables):
        energy_pot += c.EA / (2 * L[i]) * ca.fmax(0, s_cables[i]) ** 2
    for j, a in enumerate(robot.actuators):
        sB, sD = s_branches[2 * j], s_branches[2 * j + 1]
        energy_pot += (a.EA_B / (2 * L[nc + j]) * ca.fmax(0, sB) ** 2
                       + a.EA_D / (2 * a.lD0) * ca.fmax(0, sD) ** 2 + a.F_enc * LA_all[j])
        ext = LA_all[j] - a.lA0
        energy_pot += (a.kA / 2 * ext**2 if a.spring_curve is None else
                       curve_energy(ext, a.spring_curve[:, 0], a.spring_curve[:, 1]))
    tensions = []
    for j, a in enumerate(robot.actuators):
        tensions += [a.tension_A(b_dyn[3 * j + 2]), b_dyn[3 * j], b_dyn[3 * j + 1]]
    R = quaternion_to_matrix(quat)
    Rdot = ca.mtimes(skew(om), R)
    out = {"x": x, "u": u, "xdot": xdot, "energy": energy_kin + energy_pot,
           "tensions": ca.vertcat(*t_dyn, *tensions), "pose": pose12, "L": L,
           "acc6": acc6, "w_cables": w_req, "lE_dd": lE_dd, "f_C": ca.vertcat(*f_nodes)}
    for key in ("xdot", "energy", "tensions", "pose", "w_cables", "lE_dd", "f_C"):
        out[key] = ca.substitute(ca.substitute(out[key], Rd, Rdot), Rs, R)
    out["C"] = ca.vertcat(*C) if k else ca.SX(0, 1)
    if options.node == "quasi_static":
        out = _eliminate_nodes(robot, layout, out)
    return out


def _eliminate_nodes(robot: Robot, layout: Any, out: dict[str, Any]) -> dict[str, Any]:
    """The quasi-static node: each massless C where its force balance ``f_C = 0`` holds.

    ``NODE_NEWTON_STEPS`` Newton steps on ``f_C(C) = 0`` from the state's C give ``C*``, which
    replaces C in every output; the state's C follows ``C*`` by the implicit derivative
    ``dC*/dt = -(df_C/dC)^-1 (df_C/dx) x'`` (the state's other rates at ``C*``), so the next
    start is the solution to the integrator's accuracy. The node's velocity is unused (zero
    rate, no kinetic energy). Exact when the balance does not depend on velocities (undamped
    branches, no drag on C: checked by the options).
    """
    x, u = out["x"], out["u"]
    free = [j for j, a in enumerate(robot.actuators) if a.mass_C == 0]
    if not free:
        return out
    rows = np.concatenate([np.arange(3 * j, 3 * j + 3) for j in free]).tolist()
    names = [robot.actuators[j].name for j in free]
    iC = np.concatenate([np.arange(layout.nx)[layout.slice(f"C/{n}")] for n in names]).tolist()
    ivC = np.concatenate([np.arange(layout.nx)[layout.slice(f"vC/{n}")] for n in names]).tolist()
    Cs, f = x[iC], out["f_C"][rows]
    J = ca.jacobian(f, Cs)
    newton = ca.Function("node_newton", [x, u], [Cs - ca.solve(J, f)])
    out = {**out, "node_newton": newton, "node_index": iC}
    xk = ca.SX(x)
    for _ in range(NODE_NEWTON_STEPS):
        xk[iC] = newton(xk, u)
    C_star = xk[iC]

    def star(e: ca.SX) -> ca.SX:
        return ca.substitute(e, Cs, C_star)

    res = dict(out)
    for key in ("energy", "tensions", "w_cables", "lE_dd", "f_C", "C"):
        res[key] = star(out[key])
    res["energy"] = ca.substitute(res["energy"], x[ivC], ca.DM.zeros(len(ivC)))
    xdot = star(out["xdot"])
    w = ca.SX(xdot)
    w[iC] = 0
    xdot[iC] = -ca.solve(star(J), ca.mtimes(star(ca.jacobian(f, x)), w))
    xdot[ivC] = 0
    res["xdot"] = xdot
    return res
