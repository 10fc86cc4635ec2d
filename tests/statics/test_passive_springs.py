"""CASPR's passive springs in cdpr's statics: their wrench, tensions and elastic FK with them.

Oracles, none of them cdpr code: CASPR's ``CableModelPassiveLinearSpring`` rewritten in numpy on
the XML (tests/caspr_reference.py's lengths and unit vectors; the force ``K (l - l0)``, its wrench
``f [u; p x u]`` in CASPR's own frame, and CASPR's joint-space form ``-L^T f`` with
``L = dl/dq`` by central differences); a HiGHS LP (scipy) on the numpy structure matrix and the
numpy weight + spring wrench, whose two ends of the one-redundancy segment give the exact
minimum-norm tensions; scipy's root of the gradient of the total potential energy (gravity,
cables' strain energy, springs' ``K (l - l0)^2 / 2``) for elastic FK and its Hessian for the
stiffness matrix.
"""

from __future__ import annotations

import dataclasses
import warnings
from pathlib import Path

import numpy as np
import pytest
from caspr_reference import cable_rows, joint_pose, length, unit_vector
from conftest import rx
from scipy.optimize import linprog, minimize, root

from cdpr import Pose
from cdpr.fk import elastic_fk
from cdpr.interop.caspr import read_caspr
from cdpr.kinematics import motion_selection, robot_kinematics
from cdpr.statics import external_wrench, solve_robot, stiffness_matrix

CASPR = Path(__file__).parents[1] / "interop" / "data" / "caspr"
BODIES = CASPR / "Passive_springs_planar_bodies.xml"
CABLES = CASPR / "Passive_springs_planar_cables.xml"
PASSIVE = "cable_passive_linear_spring"
#: CASPR's PLANAR_YZ joint: q = (y, z, rotation about x); cdpr's frame turns (y, z, x) into (x, y, z).
Q = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
G = 9.81
EA = 1e4
POSES = [(0.0, 0.0, 0.0), (0.3, -0.2, 0.15), (-0.5, 0.4, -0.1)]


def _read(q=(0.0, 0.0, 0.0), set_id=None, **kw):
    text = BODIES.read_text().replace('q_initial="0 0 0"',
                                      f'q_initial="{" ".join(repr(float(x)) for x in q)}"')
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return read_caspr(text, CABLES, set_id, EA=EA, **kw)


def _rows(set_id="four_springs"):
    rows = cable_rows(BODIES, CABLES, set_id)
    return [r for r in rows if r["tag"] != PASSIVE], [r for r in rows if r["tag"] == PASSIVE]


def _caspr_pose(q):
    """The link frame's origin and rotation in CASPR's frame (parent at the origin)."""
    return joint_pose("PLANAR_YZ", q)


def _spring_wrench_caspr(q, springs):
    """CASPR's passive springs' wrench [F; M about the link origin] in CASPR's frame (numpy)."""
    o, R = _caspr_pose(q)
    w = np.zeros(6)
    for r in springs:
        f = float(r["props"]["K"]) * (length(r, o, R) - float(r["props"]["l0"]))  # update()
        u = unit_vector(r, o, R)
        w += f * np.r_[u, np.cross(R @ r["b"], u)]
    return w


def _weight_caspr(q, mass, com):
    R = _caspr_pose(q)[1]
    f = mass * np.array([0.0, 0.0, -G])
    return np.r_[f, np.cross(R @ com, f)]


def _joint_rows(w):
    """PLANAR_YZ's generalised forces (F_y, F_z, M_x) of a wrench in CASPR's frame."""
    return w[[1, 2, 3]]


@pytest.mark.parametrize("q", POSES)
def test_spring_wrench_is_casprs_force_law(q):
    robot = _read(q)
    cables, springs = _rows()
    assert [s.name for s in robot.springs] == [r["name"] for r in springs]
    assert [c.name for c in robot.cables] == [r["name"] for r in cables]
    o, R = _caspr_pose(q)
    # IK of the active cables: CASPR's lengths
    L = robot_kinematics(robot).lengths
    np.testing.assert_allclose(L, [length(r, o, R) for r in cables], rtol=0, atol=1e-12)
    # the springs' wrench: cdpr's (x, y, m_z) rows are CASPR's (F_y, F_z, M_x)
    S = motion_selection(robot.motion_pattern, robot.pose.rotation)
    w_s = S @ (external_wrench(robot, robot.pose)[0]
               - external_wrench(robot, robot.pose, springs=False)[0])
    ref = _joint_rows(_spring_wrench_caspr(q, springs))
    assert np.abs(w_s - ref).max() < 1e-12 * max(1.0, np.abs(ref).max())
    # CASPR's joint-space form -L_passive^T f (L = dl/dq, central differences of the lengths)
    h = 1e-6
    gen = np.zeros(3)
    for r in springs:
        f = float(r["props"]["K"]) * (length(r, o, R) - float(r["props"]["l0"]))
        dl = [(length(r, *_caspr_pose(np.add(q, h * e))) - length(r, *_caspr_pose(np.subtract(
            q, h * e)))) / (2 * h) for e in np.eye(3)]
        gen -= f * np.array(dl)
    np.testing.assert_allclose(w_s, gen, rtol=0, atol=1e-7)
    # the omitted model has EE1's weight alone
    bare = _read(q, passive_springs="omit")
    assert not bare.springs
    np.testing.assert_array_equal(external_wrench(bare, bare.pose),
                                  external_wrench(robot, robot.pose, springs=False))


def test_a_compressed_spring_pushes_as_in_caspr():
    # the one_spring set's spring: anchor 5 m above; with l0 = 6 m it is compressed (l < l0)
    robot = _read(set_id="one_spring")
    s = robot.springs[0]
    longer = dataclasses.replace(robot, springs=(dataclasses.replace(s, rest_length=6.0),))
    l = np.linalg.norm(s.anchor - robot.pose.position - robot.pose.rotation @ s.attachment)
    assert l < 6.0
    w = external_wrench(longer, longer.pose)[0] - external_wrench(longer, longer.pose,
                                                                  springs=False)[0]
    u = (s.anchor - robot.pose.position - s.attachment) / l
    np.testing.assert_allclose(w[:3], s.stiffness * (l - 6.0) * u, rtol=0, atol=1e-12)
    assert w[:3] @ u < 0  # away from the anchor


def _lp_segment(W, w, lo, hi):
    """The ends of the one-redundancy tension segment by HiGHS: min and max of t_0."""
    ends = []
    for sign in (1.0, -1.0):
        c = np.zeros(W.shape[1])
        c[0] = sign
        res = linprog(c, A_eq=W, b_eq=-w, bounds=list(zip(lo, hi, strict=True)), method="highs")
        assert res.status == 0
        ends.append(res.x)
    return ends


@pytest.mark.parametrize("q", POSES)
def test_tensions_with_springs_against_a_highs_lp(q):
    robot = _read(q)
    cables, springs = _rows()
    o, R = _caspr_pose(q)
    U = np.array([unit_vector(r, o, R) for r in cables])
    W = np.vstack([U.T, np.cross((R @ np.array([r["b"] for r in cables]).T).T, U).T])
    w = _spring_wrench_caspr(q, springs) + _weight_caspr(q, robot.platform.mass, np.zeros(3))
    Wr, wr = W[[1, 2, 3]], _joint_rows(w)
    lo = np.array([float(r["props"]["force_min"]) for r in cables])
    hi = np.array([float(r["props"]["force_max"]) for r in cables])
    a, b = _lp_segment(Wr, wr, lo, hi)
    d = b - a  # the minimum norm on the segment a + s d, s in [0, 1] (exact: a 1-D quadratic)
    s = 0.0 if d @ d == 0 else float(np.clip(-(a @ d) / (d @ d), 0.0, 1.0))
    t_ref = a + s * d
    eq = solve_robot(robot, robot.pose)
    assert eq.feasible
    assert np.abs(eq.tensions - t_ref).max() < 1e-7 * hi.max()
    assert np.abs(Wr @ eq.tensions + wr).max() < 1e-9 * max(1.0, np.abs(wr).max())
    # without the springs the same pose needs other tensions: they are not ignored
    bare = solve_robot(_read(q, passive_springs="omit"), robot.pose)
    assert np.abs(bare.tensions - eq.tensions).max() > 1.0


def _energy_parts(robot, L0):
    """Total potential energy V(q) [J] and its gradient in CASPR's joint coordinates (numpy)."""
    cables, springs = _rows()
    m = robot.platform.mass
    K = np.array([float(r["props"]["K"]) for r in springs])
    l0 = np.array([float(r["props"]["l0"]) for r in springs])
    k = EA / L0

    def parts(q):
        o, R = _caspr_pose(q)
        dR = rx(q[2]) @ np.array([[0.0, 0, 0], [0, 0, -1], [0, 1, 0]])  # dRx/dtheta
        V, grad = m * G * o[2], np.array([0.0, m * G, 0.0])  # weight: com at the link origin
        for rows, stiff, rest, one_sided in ((cables, k, L0, True), (springs, K, l0, False)):
            for r, kk, ll in zip(rows, stiff, rest, strict=True):
                B = o + R @ r["b"]
                v = r["frame"] - B
                lj = np.linalg.norm(v)
                ext = max(0.0, lj - ll) if one_sided else lj - ll
                V += 0.5 * kk * ext**2
                dl = np.array([-v[1] / lj, -v[2] / lj, -(v @ (dR @ r["b"])) / lj])
                grad += kk * ext * dl
        return V, grad

    return parts


def test_elastic_fk_with_springs_is_the_energy_minimum():
    robot = _read()
    q_true = np.array([0.2, -0.3, 0.1])
    pose = Pose(Q @ _caspr_pose(q_true)[0], Q @ _caspr_pose(q_true)[1] @ Q.T)
    eq = solve_robot(robot, pose)
    assert eq.feasible
    L = robot_kinematics(robot, pose).lengths
    L0 = L / (1 + eq.tensions / EA)  # eq. 32: the unstretched lengths of that equilibrium
    parts = _energy_parts(robot, L0)
    res = minimize(lambda q: parts(q)[0], np.zeros(3), jac=lambda q: parts(q)[1], method="BFGS",
                   options={"gtol": 1e-10})
    q_min = root(lambda q: parts(q)[1], res.x, method="hybr", options={"xtol": 1e-14}).x
    assert np.abs(parts(q_min)[1]).max() < 1e-9  # a stationary point [N, N m] ...
    assert parts(q_min)[0] <= parts(res.x)[0] + 1e-12  # ... of the minimiser's basin
    np.testing.assert_allclose(q_min, q_true, rtol=0, atol=1e-8)  # the chosen equilibrium
    fk = elastic_fk(robot, L0)
    o, R = _caspr_pose(q_min)
    assert np.abs(fk.pose.position - Q @ o).max() < 1e-9
    assert np.abs(fk.pose.rotation - Q @ R @ Q.T).max() < 1e-9
    # without the springs the same lengths settle elsewhere (the springs hold EE1 up)
    bare = elastic_fk(_read(passive_springs="omit"), L0)
    assert np.linalg.norm(bare.pose.position - fk.pose.position) > 1e-3


def test_stiffness_with_springs_is_the_energy_hessian():
    robot = _read()
    q0 = np.array([0.1, 0.2, -0.05])
    pose = Pose(Q @ _caspr_pose(q0)[0], Q @ _caspr_pose(q0)[1] @ Q.T)
    eq = solve_robot(robot, pose)
    L0 = robot_kinematics(robot, pose).lengths / (1 + eq.tensions / EA)
    K = stiffness_matrix(robot, pose, eq.tensions)
    S = motion_selection(robot.motion_pattern, pose.rotation)
    Kr = S @ K @ S.T  # (x, y, theta_z) in cdpr's frame = CASPR's (y, z, theta_x)
    parts = _energy_parts(robot, L0)

    def grad(q):
        return parts(q)[1]

    np.testing.assert_allclose(grad(q0), 0.0, atol=1e-8)  # an equilibrium of the energy too
    # steps well inside the elongation of the cables at their 1 mN lower bound (~3e-7 m), so
    # that no cable goes slack in the differences
    h = 1e-8
    H = np.array([(grad(q0 + h * e) - grad(q0 - h * e)) / (2 * h) for e in np.eye(3)])
    np.testing.assert_allclose(Kr, H, rtol=1e-6, atol=1e-6 * np.abs(H).max())


def test_workspace_map_with_springs_against_highs_feasibility():
    from cdpr.workspace import PoseGrid, compute_map
    robot = _read()
    cables, springs = _rows()
    xs, ys = np.linspace(-1.5, 1.5, 7), np.linspace(-2.0, 2.0, 7)
    wmap = compute_map(robot, PoseGrid(xs, ys, np.array([0.0]), np.eye(3)), progress=False)
    lo = np.array([float(r["props"]["force_min"]) for r in cables])
    hi = np.array([float(r["props"]["force_max"]) for r in cables])
    differ = 0
    for i, x in enumerate(xs):
        for j, y in enumerate(ys):
            q = (x, y, 0.0)  # cdpr's (x, y) in the plane = CASPR's (y, z)
            o, R = _caspr_pose(q)
            U = np.array([unit_vector(r, o, R) for r in cables])
            W = np.vstack([U.T, np.cross((R @ np.array([r["b"] for r in cables]).T).T, U).T])
            w = _spring_wrench_caspr(q, springs) + _weight_caspr(q, robot.platform.mass,
                                                                 np.zeros(3))
            res = linprog(np.zeros(len(cables)), A_eq=W[[1, 2, 3]], b_eq=-_joint_rows(w),
                          bounds=list(zip(lo, hi, strict=True)), method="highs")
            assert bool(wmap.feasible[0, i, j, 0]) == (res.status == 0), (x, y)
            bare = _spring_wrench_caspr(q, []) + _weight_caspr(q, robot.platform.mass,
                                                               np.zeros(3))
            differ += linprog(np.zeros(len(cables)), A_eq=W[[1, 2, 3]], b_eq=-_joint_rows(bare),
                              bounds=list(zip(lo, hi, strict=True)), method="highs").status != \
                res.status
    assert differ > 0  # the springs change which poses are feasible
