"""The computed-torque law against a numpy Newton-Euler written here from the equations.

Oracle: EE1's wrench from the centre-of-mass Newton-Euler equations (omega and alpha from the
Euler XYZ rate map written out: omega = e_x rx' + Rx e_y ry' + Rx Ry e_z rz'), EE2's reaction as
a point mass at D on a frictionless rod (the rod passes on the normal part of its inertia), the
cable columns from the anchors and attachments, all in plain numpy.
"""

from __future__ import annotations

import numpy as np
import pytest

import cdpr
from cdpr.errors import InvalidInputError
from cdpr.statics import solve_robot
from cdpr.tracking import ComputedTorque, TrackingOptions


def rot(a: np.ndarray) -> np.ndarray:
    cx, sx, cy, sy, cz, sz = np.cos(a[0]), np.sin(a[0]), np.cos(a[1]), np.sin(a[1]), \
        np.cos(a[2]), np.sin(a[2])
    Rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return Rx, Ry, Rz


def kinematics(q: np.ndarray, qd: np.ndarray, qdd: np.ndarray):
    """R, omega, alpha for Euler XYZ (R = Rx Ry Rz), written out."""
    Rx, Ry, Rz = rot(q[3:])
    ex, ey, ez = np.eye(3)
    a1, a2 = Rx @ ey, Rx @ Ry @ ez
    r = qd[3:]
    omega = ex * r[0] + a1 * r[1] + a2 * r[2]
    w1 = ex * r[0]                # angular velocity of the frame after Rx
    w2 = w1 + a1 * r[1]           # after Rx Ry
    alpha = (ex * qdd[3] + a1 * qdd[4] + a2 * qdd[5]
             + np.cross(w1, a1) * r[1] + np.cross(w2, a2) * r[2])
    return Rx @ Ry @ Rz, omega, alpha


def newton_euler(robot, q, qd, qdd, states, with_ee2=True):
    """The wrench [f; moment about O'] the cables must supply (cables + springs), numpy."""
    R, omega, alpha = kinematics(q, qd, qdd)
    O, a = q[:3], qdd[:3]
    p = robot.platform
    g = robot.gravity
    c = R @ p.center_of_mass
    I = R @ p.inertia @ R.T
    a_G = a + np.cross(alpha, c) + np.cross(omega, np.cross(omega, c))
    f = p.mass * (a_G - g)
    n = I @ alpha + np.cross(omega, I @ omega) + np.cross(c, p.mass * (a_G - g))
    w = np.r_[f, n]
    if with_ee2:
        for act, st in zip(robot.actuators, states, strict=True):
            axis = R @ act.rod_axis
            D = O + R @ act.E + float(st.lE) * axis
            C = np.ravel(st.C)
            r = D - O
            a_P = a + np.cross(alpha, r) + np.cross(omega, np.cross(omega, r))
            push = (float(st.tension_D) * (C - D) / np.linalg.norm(C - D) + act.mass_EE2 * g
                    - act.mass_EE2 * (a_P - axis * (axis @ a_P)))
            w = w - np.r_[push, np.cross(r, push)]
    return w


def columns(robot, q, states):
    R = kinematics(q, np.zeros(6), np.zeros(6))[0]
    O = q[:3]
    cols = []
    for cab in robot.cables:
        b = R @ cab.attachment
        u = cab.anchor - O - b
        u /= np.linalg.norm(u)
        cols.append(np.r_[u, np.cross(b, u)])
    for act, st in zip(robot.actuators, states, strict=True):
        b = R @ act.A
        u = np.ravel(st.C) - O - b
        u /= np.linalg.norm(u)
        cols.append(np.r_[u, np.cross(b, u)])
    return np.array(cols).T


def actuator_vector(states) -> np.ndarray:
    return np.concatenate([np.r_[np.ravel(s.C), float(s.lE), float(s.tension_B),
                                 float(s.tension_D), float(s.lA)] for s in states])


@pytest.fixture(scope="module", params=["eight_cable", "two_actuators"])
def case(request):
    robot = cdpr.load_example(request.param)
    eq = solve_robot(robot, lE=0.2)
    return robot, eq, ComputedTorque(robot, TrackingOptions(omega=10.0, zeta=0.8))


def test_wrench_equals_numpy_newton_euler(case):
    robot, eq, ctc = case
    rng = np.random.default_rng(1)
    x = actuator_vector(eq.actuators)
    q0 = np.r_[robot.pose.position, robot.pose.euler]
    for _ in range(20):
        q = q0 + np.r_[rng.uniform(-0.02, 0.02, 3), rng.uniform(-0.2, 0.2, 3)]
        qd, qdd = rng.normal(0, 0.5, 6), rng.normal(0, 3.0, 6)
        W, w, L = ctc.terms(q, qd, qdd, x)
        np.testing.assert_allclose(w, newton_euler(robot, q, qd, qdd, eq.actuators),
                                   rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(W, columns(robot, q, eq.actuators), atol=1e-12)
        R = kinematics(q, qd, qdd)[0]
        lengths = [np.linalg.norm(c.anchor - q[:3] - R @ c.attachment) for c in robot.cables]
        np.testing.assert_allclose(L[:len(robot.cables)], lengths, rtol=1e-12)


def test_without_ee2_reaction_is_ee1_alone(case):
    robot, eq, _ = case
    ctc = ComputedTorque(robot, TrackingOptions(ee2_reaction=False))
    x = actuator_vector(eq.actuators)
    q = np.r_[robot.pose.position, robot.pose.euler]
    qd, qdd = np.r_[0.1, 0, 0, 0, 0.2, 0], np.r_[0, 0, 1.0, 0.5, 0, 0]
    w = ctc.terms(q, qd, qdd, x)[1]
    np.testing.assert_allclose(w, newton_euler(robot, q, qd, qdd, eq.actuators, with_ee2=False),
                               rtol=1e-10, atol=1e-10)


def test_control_law_and_distribution(case):
    """q_ddot_c = q_ddot_d + Kd e_dot + Kp e; W [t; tau*] = w_req; bounds with the margin."""
    robot, eq, ctc = case
    o = ctc.options
    x = actuator_vector(eq.actuators)
    q_d = np.r_[robot.pose.position, robot.pose.euler]
    q = q_d + np.r_[0.002, -0.001, 0.001, 0.01, 0.0, -0.01]
    qd, qd_d = np.r_[0.01, 0, 0, 0, 0, 0.02], np.r_[0.05, 0.02, 0, 0, 0, 0]
    qdd_d = np.r_[0.3, 0, -0.2, 0, 0.1, 0]
    st = ctc.step(q, qd, q_d, qd_d, qdd_d, x)
    qdd_c = qdd_d + o.kd * (qd_d - qd) + o.kp * (q_d - q)
    w = newton_euler(robot, q, qd, qdd_c, eq.actuators)
    assert st.feasible, st.reason
    np.testing.assert_allclose(st.wrench, w, rtol=1e-10, atol=1e-10)
    W = columns(robot, q, eq.actuators)
    np.testing.assert_allclose(W @ st.tensions, w, atol=1e-6)
    nc = len(robot.cables)
    tmin = np.array([c.tension_min for c in robot.cables])
    tmax = np.array([c.tension_max for c in robot.cables])
    assert np.all(st.tensions[:nc] >= tmin + o.tension_margin - 1e-6)
    assert np.all(st.tensions[:nc] <= tmax - o.tension_margin + 1e-6)
    tau = [a.F_enc + a.kA * (float(s.lA) - a.lA0) for a, s in zip(robot.actuators, eq.actuators,
                                                                  strict=True)]
    np.testing.assert_allclose(st.tensions[nc:], tau, rtol=1e-12)
    # the winch commands: EA (l - L0) / L0 = t at the pose half a sample ahead
    q_ahead = q + 0.5 * o.dt * qd_d
    Ra = kinematics(q_ahead, np.zeros(6), np.zeros(6))[0]
    l_ahead = np.array([np.linalg.norm(c.anchor - q_ahead[:3] - Ra @ c.attachment)
                        for c in robot.cables])
    EA = np.array([c.EA for c in robot.cables])
    np.testing.assert_allclose(EA * (l_ahead - st.L0) / st.L0, st.tensions[:nc], atol=1e-9)


def test_at_rest_equals_solve_robot():
    """At rest on the reference the CTC's tensions are solve_robot's (same objective, bounds)."""
    robot = cdpr.load_example("eight_cable")
    eq = solve_robot(robot, lE=0.2, objective="min-norm")
    assert eq.feasible
    ctc = ComputedTorque(robot, TrackingOptions(tension_margin=0.0, objective="min-norm"))
    q = np.r_[robot.pose.position, robot.pose.euler]
    st = ctc.step(q, np.zeros(6), q, np.zeros(6), np.zeros(6), actuator_vector(eq.actuators))
    np.testing.assert_allclose(st.tensions, eq.tensions, atol=1e-8)


def test_bad_input():
    robot = cdpr.load_example("eight_cable")
    ctc = ComputedTorque(robot)
    q = np.r_[robot.pose.position, robot.pose.euler]
    with pytest.raises(InvalidInputError, match="q_d"):
        ctc.step(q, np.zeros(6), q[:5], np.zeros(6), np.zeros(6), np.zeros(7))
    with pytest.raises(InvalidInputError, match="qd"):
        ctc.step(q, np.r_[np.nan, np.zeros(5)], q, np.zeros(6), np.zeros(6), np.zeros(7))
    with pytest.raises(InvalidInputError, match="x"):
        ctc.step(q, np.zeros(6), q, np.zeros(6), np.zeros(6), np.zeros(3))
    with pytest.raises(InvalidInputError, match="tension_margin"):
        ComputedTorque(robot, TrackingOptions(tension_margin=60.0))
    with pytest.raises(InvalidInputError, match="options"):
        ComputedTorque(robot, options={"omega": 3})
    for field, value in (("dt", 0.0), ("omega", -1.0), ("horizon", 1), ("blocks", 0),
                         ("velocity_filter", 1.5), ("objective", "max"), ("rti", 1),
                         ("tension_margin", float("nan"))):
        with pytest.raises(InvalidInputError, match=field):
            TrackingOptions(**{field: value})


def qp_oracle(robot, W, w, tau, lo, hi, objective):
    """The distribution's QP solved by enumerating its active sets (numpy, springs fixed).

    On ``t = t_p + N lam`` (numpy lstsq and SVD) the objective ``|t - t_ref|^2`` is minimised
    with every set of at most ``dim(lam)`` bounds held as equalities; the best candidate within
    every bound is the convex QP's optimum. Returns it and whether one was found.
    """
    from itertools import combinations

    nc = len(robot.cables)
    WF, b = W[:, :nc], w - W[:, nc:] @ tau
    tp = np.linalg.lstsq(WF, b, rcond=None)[0]
    N = np.linalg.svd(WF)[2][6:].T
    r = N.shape[1]
    ref = 0.5 * (lo + hi) if objective == "reference" else np.zeros(nc)
    rows = [(j, lo[j]) for j in range(nc)] + [(j, hi[j]) for j in range(nc)]
    best, val = None, np.inf
    for k in range(r + 1):
        for act in combinations(rows, k):
            A = np.array([N[j] for j, _ in act]).reshape(k, r)
            c = np.array([v - tp[j] for j, v in act])
            K = np.block([[np.eye(r), A.T], [A, np.zeros((k, k))]])
            rhs = np.r_[N.T @ (ref - tp), c]
            sol = np.linalg.lstsq(K, rhs, rcond=None)[0]
            if np.linalg.norm(K @ sol - rhs) > 1e-9 * (1 + np.abs(rhs).max()):
                continue
            t = tp + N @ sol[:r]
            if np.all(t >= lo - 1e-9) and np.all(t <= hi + 1e-9):
                f = np.sum((t - ref) ** 2)
                if f < val:
                    best, val = t, f
    return best, best is not None


@pytest.mark.parametrize("objective", ["reference", "min-norm"])
def test_step_tensions_equal_scipy_qp(case, objective):
    """The one-Function step (fast path) and the distribute fallback both give the QP's optimum.

    Oracle: the QP of the distribution posed here in numpy (the wrench and the columns from the
    numpy Newton-Euler above) and solved by scipy's SLSQP. Accelerations large enough that some
    samples have a bound active (two redundancies: the fallback through distribute).
    """
    robot, eq, _ = case
    o = TrackingOptions(objective=objective)
    ctc = ComputedTorque(robot, o)
    x = actuator_vector(eq.actuators)
    nc = len(robot.cables)
    lo, hi = ctc.bounds
    tau = ctc.spring_tensions(x)
    q0 = np.r_[robot.pose.position, robot.pose.euler]
    rng = np.random.default_rng(3)
    taken = []
    for _ in range(30):
        q = q0 + np.r_[rng.uniform(-0.01, 0.01, 3), rng.uniform(-0.05, 0.05, 3)]
        qd, qdd = rng.normal(0, 0.2, 6), rng.normal(0, 1.0, 6) * rng.uniform(1.0, 15.0)
        st = ctc.step(q, qd, q, qd, qdd, x)
        if not st.feasible:
            continue
        w = newton_euler(robot, q, qd, qdd, eq.actuators)
        t, ok = qp_oracle(robot, columns(robot, q, eq.actuators), w, tau, lo, hi, objective)
        assert ok
        np.testing.assert_allclose(st.tensions[:nc], t, atol=1e-5 * hi.max())
        np.testing.assert_allclose(st.tensions[nc:], tau, rtol=1e-12)
        q_hold = q + o.lead * o.dt * qd
        taken.append(ctc._eval(q, qd, qdd, x, 1.0, q_hold, ctc._lo, ctc._hi)[5])
    assert len(taken) >= 10
    # both paths checked: the one Function (its answer within the bounds) and, for two
    # redundancies with min-norm (t_p below the lower bounds), the fallback through distribute
    if nc - 6 >= 2 and objective == "min-norm":
        assert not all(taken)
    else:
        assert any(taken)


@pytest.mark.parametrize("name", ["cogiro", "sensors2018"])
def test_step_equals_distribute_without_actuators_or_cables(name):
    """cogiro (8 cables, no actuator): the one-Function step equals distribute's QP (daqp);
    sensors2018 (no ordinary cable): the step falls back to distribute and says why."""
    robot = cdpr.load_example(name)
    ctc = ComputedTorque(robot)
    o = ctc.options
    x = np.zeros(7 * len(robot.actuators))
    q0 = np.r_[robot.pose.position, robot.pose.euler]
    rng = np.random.default_rng(5)
    for _ in range(10):
        q = q0 + np.r_[rng.uniform(-0.01, 0.01, 3), rng.uniform(-0.03, 0.03, 3)]
        qd, qdd = rng.normal(0, 0.1, 6), rng.normal(0, 1.0, 6)
        st = ctc.step(q, qd, q, qd, qdd, x)
        W, w_req, _ = ctc.terms(q, qd, qdd, x)
        ref = ctc.distribute(W, w_req, q + o.lead * o.dt * qd, x)
        assert st.feasible == ref.feasible and st.reason == ref.reason
        np.testing.assert_allclose(st.tensions, ref.tensions, atol=1e-6 * ctc.bounds[1].max(
            initial=1.0))
        np.testing.assert_allclose(st.L0, ref.L0, rtol=1e-9)
    if not robot.cables:
        assert not st.feasible and "span" in st.reason


def test_required_wrench_holds_the_passive_springs_pull():
    """A passive spring added to cogiro changes the CTC's required wrench by minus its wrench,
    ``K (l - l0) [u; (R b) x u]`` written here in numpy, at rest and in motion."""
    from dataclasses import replace

    from cdpr.passive import PassiveSpring
    from cdpr.rotations import euler_to_matrix

    robot = cdpr.load_example("cogiro")
    a = np.asarray(robot.cables[0].anchor) + np.array([0.3, -0.2, 0.1])
    b = np.array([0.05, 0.1, -0.2])
    spring = PassiveSpring(name="s1", anchor=a, attachment=b, stiffness=350.0, rest_length=1.5)
    plain, sprung = ComputedTorque(robot), ComputedTorque(replace(robot, springs=(spring,)))
    q0 = np.r_[robot.pose.position, robot.pose.euler]
    rng = np.random.default_rng(11)
    for _ in range(5):
        q = q0 + np.r_[rng.uniform(-0.05, 0.05, 3), rng.uniform(-0.05, 0.05, 3)]
        qd, qdd = rng.normal(0, 0.1, 6), rng.normal(0, 1.0, 6)
        R = euler_to_matrix(q[3:6])
        d = a - (q[:3] + R @ b)
        length = np.linalg.norm(d)
        f = 350.0 * (length - 1.5) * d / length
        w_spring = np.r_[f, np.cross(R @ b, f)]
        _, w0, _ = plain.terms(q, qd, qdd, np.zeros(0))
        _, w1, _ = sprung.terms(q, qd, qdd, np.zeros(0))
        np.testing.assert_allclose(w1, w0 - w_spring, rtol=0, atol=1e-9 * max(1.0, abs(f).max()))
