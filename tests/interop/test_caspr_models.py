"""Every CASPR single-body model loads: spherical joints (3R), springs, VSDs, screw drives.

Oracles: tests/caspr_reference.py, plain numpy from CASPR's classes applied to the XML parsed here
(lengths, the joints' rotation and angular-velocity matrices, the rotating pulley); CASPR's
joint-space Jacobian ``dl/dq`` by central differences of those lengths; a spherical joint's
statics written here (the moments of the cables and of the weight about the joint's centre,
which takes the force) and a HiGHS LP on them.
"""

import dataclasses
import itertools
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from caspr_reference import (
    body_velocity_matrix,
    cable_rows,
    joint_pose,
    length,
    screw_outlet,
    screw_pulley_length,
    unit_vector,
)
from scipy.optimize import linprog

from cdpr import InvalidInputError, ModelFileError, Pose, robot_kinematics
from cdpr.interop import ImportDefaultWarning
from cdpr.interop.caspr import JOINTS, read_caspr, write_caspr
from cdpr.interop.wirex import read_wcrfx, write_wcrfx
from cdpr.io import dumps, loads
from cdpr.statics import external_wrench, reduce_to_pattern, robot_wrench_matrices, solve_robot
from cdpr.tensions import capacity_margin
from cdpr.workspace import orientation_workspace
from cdpr.workspace.criteria import WrenchFeasible

CASPR = Path(__file__).parent / "data" / "caspr"
PASSIVE = "cable_passive_linear_spring"


def _quiet(fn, *args, **kwargs):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = fn(*args, **kwargs)
    return out, [str(w.message) for w in caught if w.category is ImportDefaultWarning]


def _single_body_sets():
    out = []
    for bodies in sorted(CASPR.glob("*_bodies.xml")):
        if len(ET.parse(bodies).getroot().findall("./links/link_rigid")) != 1:
            continue
        cables = bodies.with_name(bodies.name.replace("_bodies", "_cables"))
        for s in ET.parse(cables).getroot().findall("cable_set"):
            out.append((bodies, cables, s.get("id")))
    return out


SETS = _single_body_sets()


def _joint(bodies, q=None):
    """The bodies text with ``q_initial`` replaced by ``q``, the joint type, q and parent."""
    text = bodies.read_text()
    joint = ET.fromstring(text).find("./links/link_rigid/joint")
    if q is not None:
        text = text.replace(f'q_initial="{joint.get("q_initial")}"',
                            f'q_initial="{" ".join(repr(float(x)) for x in q)}"')
    link = ET.fromstring(text).find("./links/link_rigid")
    q = np.array(link.find("joint").get("q_initial").split(), float)
    parent = np.array(link.find("parent/location").text.split(), float)
    return text, link.find("joint").get("type"), q, parent


def test_the_copies_cover_every_single_body_model():
    stems = {b.name[:-len("_bodies.xml")] for b, _, _ in SETS}
    assert len(stems) == 21 and len(SETS) == 43  # 36 sets of models/, 7 of two indev models
    assert {"Myorob_shoulder", "Example_spherical", "Passive_springs_planar", "2_DoF_VSD",
            "SpiderBot_UR3_Test", "CNITECH_VariableStiffnessTestbed"} <= stems


@pytest.mark.parametrize(("bodies", "cables", "set_id"), SETS,
                         ids=[f"{b.name[:-11]}:{s}" for b, _, s in SETS])
def test_every_single_body_model_loads_with_casprs_kinematics(bodies, cables, set_id):
    robot, msgs = _quiet(read_caspr, bodies, cables, set_id, passive_springs="omit")
    rows = cable_rows(bodies, cables, set_id)
    active = [r for r in rows if r["tag"] != PASSIVE]
    assert robot.m == len(active)
    # no field defaulted without a warning: an ideal cable's EA, a VSD's lost device, a spring
    if any(r["tag"] == "cable_ideal" for r in rows):
        assert any("EA set to 1102.7 N" in m for m in msgs)
    for r, c in zip(active, robot.cables, strict=True):
        if r["tag"] == "cable_linear_spring":
            assert c.EA == float(r["props"]["K"])  # CASPR's K / l is cdpr's EA / l
        if r["tag"].startswith("cable_vsd"):
            assert any(f"cable {c.name!r}: {r['tag']}" in m and "not modelled" in m for m in msgs)
            assert f"cable {c.name!r}: {r['tag']}" in robot.source
    assert sum(f"passive spring {r['name']!r} omitted" in " ".join(msgs) for r in rows) == \
        len(rows) - len(active)
    # CASPR's lengths at the file's pose and at two others in the joint's range
    _, kind, q0, parent = _joint(bodies)
    rng = np.random.default_rng(len(rows))
    for q in [q0, *(q0 + rng.uniform(-0.05, 0.05, q0.size) for _ in range(2))]:
        text, _, _, _ = _joint(bodies, q)
        moved, _ = _quiet(read_caspr, text, cables, set_id, passive_springs="omit")
        r0, R = joint_pose(kind, q)
        ik = robot_kinematics(moved)
        ref = [length(r, parent + r0, R) for r in active]
        np.testing.assert_allclose(ik.lengths, ref, rtol=0, atol=1e-12)
        # the structure matrix [u; R b x u] (u towards the anchor or the pulley's leaving
        # point), in cdpr's frame: CASPR's turned by the joint's Q (planar joints in y-z, x-z)
        Q = JOINTS[kind][2]
        U = np.array([unit_vector(r, parent + r0, R) for r in active])
        arms = np.array([R @ r["b"] for r in active])
        np.testing.assert_allclose(ik.W, np.vstack([Q @ U.T, Q @ np.cross(arms, U).T]),
                                   rtol=0, atol=1e-12)
    # round trip: write -> read gives the same robot (EA as CASPR's spring K)
    again, msgs = _quiet(read_caspr, *write_caspr(robot))
    assert not msgs
    assert again.cables == robot.cables and again.motion_pattern == robot.motion_pattern
    assert (again.platform.mass, again.gravity.tolist()) == (robot.platform.mass,
                                                             robot.gravity.tolist())
    np.testing.assert_array_equal(again.platform.center_of_mass, robot.platform.center_of_mass)
    np.testing.assert_array_equal(again.pose.position, robot.pose.position)
    np.testing.assert_allclose(again.pose.rotation, robot.pose.rotation, rtol=0, atol=1e-15)
    assert loads(dumps(robot)) == robot  # and through cdpr's model file


SPHERICAL = [("Myorob_shoulder", "original"), ("Example_spherical", "basic_4_cables"),
             ("Example_spherical", "VSD_6_cables"),
             ("CNITECH_VariableStiffnessTestbed", "calibration_setup")]


@pytest.mark.parametrize(("stem", "set_id"), SPHERICAL)
def test_spherical_joint_structure_matrix_is_casprs(stem, set_id):
    bodies, cables = CASPR / f"{stem}_bodies.xml", CASPR / f"{stem}_cables.xml"
    rows = cable_rows(bodies, cables, set_id)
    rng = np.random.default_rng(7)
    for _ in range(5):
        q = rng.uniform(-0.5, 0.5, 3)
        text, kind, _, parent = _joint(bodies, q)
        robot, _ = _quiet(read_caspr, text, cables, set_id)
        assert robot.motion_pattern == "3R" and robot.n == 3
        assert robot.redundancy == len(rows) - 3
        _, R = joint_pose(kind, q)
        np.testing.assert_allclose(robot.pose.rotation, R, rtol=0, atol=1e-15)
        np.testing.assert_array_equal(robot.pose.position, parent)
        W6 = robot_wrench_matrices(robot, [robot.pose])
        Wr, wr = reduce_to_pattern(robot, [robot.pose], W6, external_wrench(robot, [robot.pose]))
        # the moments about the joint's centre, numpy from the XML: p_i x u_i
        ref = []
        for r in rows:
            p = R @ r["b"]
            d = r["frame"] - parent - p
            ref.append(np.cross(p, d / np.linalg.norm(d)))
        np.testing.assert_allclose(Wr[0], np.array(ref).T, rtol=0, atol=1e-12)
        # the weight's moment about the centre, (R c) x m g
        com = robot.platform.center_of_mass
        np.testing.assert_allclose(wr[0], np.cross(R @ com, robot.platform.mass * np.array(
            [0, 0, -9.81])), rtol=0, atol=1e-12)
        # CASPR's joint-space Jacobian l' = L q' (L = V S, S its angular-velocity matrix): the
        # moment rows with the body angular velocity turned into {F}, against differences of
        # CASPR's lengths
        L = -Wr[0].T @ (R @ body_velocity_matrix(kind, q))
        h = 1e-6
        fd = np.array([[(length(r, parent, joint_pose(kind, q + h * e)[1])
                         - length(r, parent, joint_pose(kind, q - h * e)[1])) / (2 * h)
                        for e in np.eye(3)] for r in rows])
        np.testing.assert_allclose(L, fd, rtol=0, atol=1e-8)


def _lp_margin(W, b, lo, hi):
    m = W.shape[1]
    A_ub = np.block([[-np.eye(m), np.ones((m, 1))], [np.eye(m), np.ones((m, 1))]])
    res = linprog(np.r_[np.zeros(m), -1.0], A_ub=A_ub, b_ub=np.r_[-lo, hi],
                  A_eq=np.hstack([W, np.zeros((len(W), 1))]), b_eq=b,
                  bounds=[(None, None)] * (m + 1), method="highs")
    return -res.fun if res.status == 0 else np.nan


@pytest.mark.parametrize(("stem", "set_id"), [("Myorob_shoulder", "original"),
                                             ("Example_spherical", "basic_4_cables")])
def test_spherical_joint_statics_balance_the_moments_about_its_centre(stem, set_id):
    bodies, cables = CASPR / f"{stem}_bodies.xml", CASPR / f"{stem}_cables.xml"
    robot, _ = _quiet(read_caspr, bodies, cables, set_id, EA=1e4)
    rows = cable_rows(bodies, cables, set_id)
    lo = np.array([c.tension_min for c in robot.cables])
    hi = np.array([c.tension_max for c in robot.cables])
    m, g = robot.platform.mass, np.array([0.0, 0.0, -9.81])
    rng = np.random.default_rng(3)
    feasible, poses = 0, []
    for q in itertools.chain([(0.3, -0.2, 0.1)], rng.uniform(-0.6, 0.6, (20, 3))):
        _, R = joint_pose("S_EULER_XYZ", q)
        pose = Pose(robot.pose.position, R)
        poses.append(pose)
        # the spherical joint's statics, numpy: sum t_i p_i x u_i + (R c) x m g = 0
        U, M = [], []
        for r in rows:
            p = R @ r["b"]
            d = r["frame"] - p
            U.append(d / np.linalg.norm(d))
            M.append(np.cross(p, U[-1]))
        U, M = np.array(U).T, np.array(M).T
        moment = np.cross(R @ robot.platform.center_of_mass, m * g)
        ref = _lp_margin(M, -moment, lo, hi)
        Wr, wr = reduce_to_pattern(robot, [pose], robot_wrench_matrices(robot, [pose]),
                                   external_wrench(robot, [pose]))
        cap = capacity_margin(Wr, wr, lo[None], hi[None])["margin"][0]
        assert abs(cap - ref) < 1e-8 * max(1.0, abs(ref))
        eq = solve_robot(robot, pose)
        assert eq.feasible == (ref >= -1e-7)
        if eq.feasible:
            feasible += 1
            t = np.array([c.tension for c in eq.cables])
            assert np.all(t >= lo - 1e-9) and np.all(t <= hi + 1e-9)
            np.testing.assert_allclose(M @ t + moment, 0.0, rtol=0, atol=1e-8)
            # the joint takes the force: the cables alone do not balance it
            assert np.linalg.norm(U @ t + m * g) > 1.0
    assert feasible >= 10 if stem == "Myorob_shoulder" else 5 <= feasible <= 16
    # the workspace criterion decides on the same moments (a 6-row treatment would not balance)
    P = np.array([p.as_vector() for p in poses])
    margins = [_lp_margin(*_moments(robot, rows, p), lo, hi) for p in poses]
    assert WrenchFeasible().evaluate(robot, P).tolist() == [x >= -1e-7 for x in margins]


def _moments(robot, rows, pose):
    M = []
    for r in rows:
        p = pose.rotation @ r["b"]
        d = r["frame"] - p
        M.append(np.cross(p, d / np.linalg.norm(d)))
    m, g = robot.platform.mass, np.array([0.0, 0.0, -9.81])
    return np.array(M).T, -np.cross(pose.rotation @ robot.platform.center_of_mass, m * g)


def test_passive_springs_refused_or_omitted_with_their_wrench():
    bodies = CASPR / "Passive_springs_planar_bodies.xml"
    cables = CASPR / "Passive_springs_planar_cables.xml"
    with pytest.raises(ModelFileError, match="passive_springs='omit'"):
        read_caspr(bodies, cables, EA=100.0, passive_springs="refuse")
    robot, msgs = _quiet(read_caspr, bodies, cables, EA=100.0, passive_springs="omit")
    rows = [r for r in cable_rows(bodies, cables, "four_springs") if r["tag"] == PASSIVE]
    assert len(rows) == 4 and robot.m == 4
    # each spring's tension K (l - l0) at the nominal pose (q = 0: the link frame at the origin)
    for r in rows:
        t = float(r["props"]["K"]) * (length(r, np.zeros(3), np.eye(3)) - float(r["props"]["l0"]))
        assert any(f"{r['name']!r} omitted" in m and f"{t:.6g} N" in m for m in msgs)
    assert any("the omitted springs' wrench" in m for m in msgs)
    assert "passive spring 'spring 1' omitted" in robot.source
    with pytest.raises(InvalidInputError, match="passive_springs"):
        read_caspr(bodies, cables, passive_springs="keep")


def test_screw_drive_pulley_fixed_at_casprs_start_with_its_measured_error():
    bodies = CASPR / "SpiderBot_UR3_Test_bodies.xml"
    cables = CASPR / "SpiderBot_UR3_Test_cables.xml"
    robot, msgs = _quiet(read_caspr, bodies, cables, EA=1e5)
    rows = cable_rows(bodies, cables, "CUcablerobot")
    note = [m for m in msgs if "screw-drive pulleys" in m]
    assert len(note) == 1 and "differ from CASPR's sliding ones by up to" in note[0]
    worst = float(note[0].split("by up to ")[1].split(" mm")[0])
    _, kind, q0, parent = _joint(bodies)
    joint = ET.parse(bodies).getroot().find("./links/link_rigid/joint")
    lo, hi = (np.array(joint.get(k).split(), float) for k in ("q_min", "q_max"))
    r0, R0 = joint_pose(kind, q0)
    seen = 0.0
    # at the importer's 64 poses of the joint's range (uniform, seed 0): cdpr's fixed pulley is
    # CASPR's screw-drive pulley with the outlet where it starts (its own leaving-point formula),
    # and differs from CASPR's sliding outlet by what the importer says
    for q in lo + (hi - lo) * np.random.default_rng(0).random((64, 6)):
        r, R = joint_pose(kind, q)
        L = robot_kinematics(robot, Pose(parent + r, R)).lengths
        for row, c, Li in zip(rows, robot.cables, L, strict=True):
            assert c.pulley is not None and c.pulley_radius == row["pulley"][1]
            B0, B = parent + r0 + R0 @ row["b"], parent + r + R @ row["b"]
            v_A, radius = row["pulley"]
            assert abs(Li - screw_pulley_length(row["frame"], v_A, B, radius)) < 1e-12
            slid = screw_pulley_length(screw_outlet(row, B0, B), v_A, B, radius)
            seen = max(seen, abs(slid - Li))
    assert f"{seen * 1e3:.4g}" == f"{worst:.4g}" and seen > 1e-3  # millimetres: not negligible


def test_spherical_joint_orientation_workspace_is_the_moment_lp():
    bodies = CASPR / "Example_spherical_bodies.xml"
    cables = CASPR / "Example_spherical_cables.xml"
    robot, _ = _quiet(read_caspr, bodies, cables, EA=1e4)
    rows = cable_rows(bodies, cables, "basic_4_cables")
    lo = np.array([c.tension_min for c in robot.cables])
    hi = np.array([c.tension_max for c in robot.cables])
    angles = np.linspace(-0.9, 0.9, 3)
    ow = orientation_workspace(robot, robot.pose.position, angles, angles, angles,
                               progress=False)
    ref = np.array([[[_lp_margin(*_moments(robot, rows, Pose(robot.pose.position, joint_pose(
        "S_EULER_XYZ", (a, b, g))[1])), lo, hi) >= -1e-7 for g in angles] for b in angles]
        for a in angles])
    assert ow.feasible.tolist() == ref.tolist()
    assert 0 < ref.sum() < ref.size  # both verdicts occur


def test_a_missing_parent_location_is_warned_and_a_given_one_kept():
    text = (CASPR / "Example_spherical_bodies.xml").read_text()
    cables = CASPR / "Example_spherical_cables.xml"
    moved = text.replace("<location>0.0 0.0 0.0</location>", "<location>0.1 -0.2 0.3</location>")
    robot, _ = _quiet(read_caspr, moved, cables, EA=1.0)
    np.testing.assert_array_equal(robot.pose.position, [0.1, -0.2, 0.3])
    a = robot_kinematics(robot).lengths
    b = robot_kinematics(_quiet(read_caspr, text, cables, EA=1.0)[0]).lengths
    assert np.all(np.abs(a - b) > 1e-3)  # the anchors stay, the joint moved
    root = ET.fromstring(text)
    link = root.find("./links/link_rigid")
    link.remove(link.find("parent"))
    robot, msgs = _quiet(read_caspr, ET.tostring(root, encoding="unicode"), cables, EA=1.0)
    assert any("pose.position set to the joint at the frame's origin" in m for m in msgs)
    assert "pose.position: the joint at the frame's origin (cdpr default" in robot.source
    np.testing.assert_array_equal(robot.pose.position, [0.0, 0.0, 0.0])


def test_wirex_has_no_spherical_pattern():
    robot, _ = _quiet(read_caspr, CASPR / "Example_spherical_bodies.xml",
                      CASPR / "Example_spherical_cables.xml", EA=1.0)
    with pytest.raises(InvalidInputError, match="WireLib's motion patterns") as info:
        write_wcrfx(robot)
    assert info.value.name == "robot.motion_pattern" and info.value.value == "3R"
    text = write_wcrfx(dataclasses.replace(robot, motion_pattern="3R3T"))
    with pytest.raises(ModelFileError, match="WireLib's motion patterns"):
        read_wcrfx(text.replace('motionpattern="3R3T"', 'motionpattern="3R"'))
