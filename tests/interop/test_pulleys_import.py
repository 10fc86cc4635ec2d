"""Peer files with pulleys, planar joints, duplicate names and missing values.

Oracles: the pulley formulas of WireX (WireLib's ``doInverseKinematicsPulley``: a law-of-cosines
wrap angle with its two branches) and CASPR (``BaseRotatingPulleyAttachment``: the pulley centre
from cross products, the leaving point from ``rho = r / |B - C|``, the arc from an arccos),
written here in plain numpy from their documented formulas and applied to the files' own numbers
(parsed here with ElementTree); a HiGHS LP for wrench feasibility.
"""

import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from caspr_reference import pulley_length
from scipy.optimize import linprog
from scipy.spatial.transform import Rotation

from cdpr import ModelFileError, Pose, robot_kinematics
from cdpr.cli import main
from cdpr.interop import ImportDefaultWarning
from cdpr.interop.caspr import read_caspr, write_caspr
from cdpr.interop.wirex import read_wcrfx, write_wcrfx
from cdpr.io import load

DATA = Path(__file__).parent / "data"
WCRFX = sorted((DATA / "wirex").glob("*.wcrfx"))
CASPR = DATA / "caspr"


def _quiet(fn, *args, **kwargs):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = fn(*args, **kwargs)
    return out, [str(w.message) for w in caught if w.category is ImportDefaultWarning]


def _wirex_length(base, R_base, rp, P):
    """WireLib's pulley length: hug angle by the law of cosines, branch by the axis' side."""
    AP = P - base
    k = R_base[:, 2]
    AM = np.cross(np.cross(k, AP), k)
    M = base + rp * AM / np.linalg.norm(AM)
    b = np.linalg.norm(P - M)
    # WireLib's angle AMP, arccos((b^2 + r^2 - a^2) / (2 b r)) by the law of cosines, taken here
    # as atan2(|MA x MP|, MA . MP): the same angle, without the arccos' loss of digits near 0, pi
    MA, MP = base - M, P - M
    theta = np.arctan2(np.linalg.norm(np.cross(MA, MP)), MA @ MP) - np.arccos(rp / b)
    thetax = 2 * np.pi - theta - 2 * np.arccos(rp / b)
    return (theta if k @ AP > 0 else thetax) * rp + np.sqrt(b * b - rp * rp)


def _random_poses(robot, n, rng, shift=0.3, angle=0.1):
    return [Pose(robot.pose.position + rng.uniform(-shift, shift, 3),
                 Rotation.from_rotvec(rng.uniform(-angle, angle, 3)).as_matrix())
            for _ in range(n)]


@pytest.mark.parametrize("path", WCRFX, ids=[p.stem for p in WCRFX])
def test_wirex_pulley_lengths_equal_wirelibs_formula(path):
    robot, _ = _quiet(read_wcrfx, path)
    chains = ET.parse(path).getroot().findall("./robot/geometry/chain")
    assert robot.m == len(chains)
    rng = np.random.default_rng(len(chains))
    for pose in _random_poses(robot, 5, rng):
        L = robot_kinematics(robot, pose).lengths
        for i, ch in enumerate(chains):
            base = ch.find("base")
            g = {k: float(v) for k, v in base.attrib.items()}
            R = np.array([[g.get(f"a{r}{c}", float(r == c)) for c in (1, 2, 3)]
                          for r in (1, 2, 3)])
            a = np.array([g["x"], g["y"], g["z"]])
            P = pose.position + pose.rotation @ robot.cables[i].attachment
            ref = _wirex_length(a, R, g["radius"], P) if g.get("radius", 0) > 0 \
                else np.linalg.norm(P - a)
            assert abs(L[i] - ref) < 1e-12, (path.stem, i)


def test_caspr_rotating_pulleys_equal_casprs_formula():
    bodies, cables = CASPR / "CAROCA_bodies.xml", CASPR / "CAROCA_cables.xml"
    robot, _ = _quiet(read_caspr, bodies, cables, "with_rotating_pulleys", EA=5e4)
    assert all(c.pulley is not None for c in robot.cables)
    sets = {s.get("id"): s for s in ET.parse(cables).getroot().findall("cable_set")}
    rows = []
    for c in sets["with_rotating_pulleys"]:
        p = c.find("./attachments/base_rotating_pulley")
        vec = [np.array(p.find(t).text.split(), float)
               for t in ("fixed_location", "cable_entry_vector")]
        loc = np.array(c.find("./attachments/attachment/location").text.split(), float)
        rows.append((*vec, float(p.find("pulley_radius").text), loc))
    rng = np.random.default_rng(4)
    for pose in _random_poses(robot, 20, rng, shift=1.0, angle=0.2):
        L = robot_kinematics(robot, pose).lengths
        for i, (r_F, v_F, R, b) in enumerate(rows):
            ref = pulley_length(r_F, v_F, pose.position + pose.rotation @ b, R)
            assert abs(L[i] - ref) < 1e-12, i
    # the pulleys survive the round trip through CASPR's XML
    again, _ = _quiet(read_caspr, *write_caspr(robot), EA=5e4)
    for a, b in zip(robot.cables, again.cables, strict=True):
        assert a.pulley_radius == b.pulley_radius
        np.testing.assert_array_equal(a.pulley_axis, b.pulley_axis)


@pytest.mark.parametrize("stem", ["IPAnema", "CoGiRo", "HRPCables", "MACARM"])
def test_wirex_round_trip_writes_what_it_read(stem):
    robot, _ = _quiet(read_wcrfx, DATA / "wirex" / f"{stem}.wcrfx")
    again, msgs = _quiet(read_wcrfx, write_wcrfx(robot))
    assert not msgs  # every value is in the written file, the pose included
    assert again.motion_pattern == robot.motion_pattern and again.name == robot.name
    np.testing.assert_array_equal(again.pose.position, robot.pose.position)
    np.testing.assert_allclose(again.pose.rotation, robot.pose.rotation, atol=1e-15)
    for a, b in zip(robot.cables, again.cables, strict=True):
        assert (a.name, a.tension_min, a.tension_max, a.pulley_radius) == \
            (b.name, b.tension_min, b.tension_max, b.pulley_radius)
        np.testing.assert_array_equal(a.anchor, b.anchor)
        np.testing.assert_array_equal(a.attachment, b.attachment)
        np.testing.assert_allclose(b.pulley_axis, a.pulley_axis, atol=1e-15)
        assert b.EA == pytest.approx(a.EA, rel=1e-15)
    assert again.platform == robot.platform


def test_caspr_and_wirex_planar_round_trips():
    planar, _ = _quiet(read_caspr, CASPR / "KNTU_planar_bodies.xml",
                       CASPR / "KNTU_planar_cables.xml", EA=100.0)
    back, _ = _quiet(read_wcrfx, write_wcrfx(planar), pose=planar.pose)
    assert back.motion_pattern == "1R2T"
    again, _ = _quiet(read_caspr, *write_caspr(planar), EA=100.0)
    assert again.motion_pattern == "1R2T" and again.pose == planar.pose


def _rot(axis, th):
    c, s = np.cos(th), np.sin(th)
    i, j = [k for k in range(3) if k != axis]
    R = np.eye(3)
    R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
    return R


@pytest.mark.parametrize(("model", "q", "pattern"), [
    ("KNTU_planar", (0.1, -0.2, 0.3), "1R2T"),
    ("Example_planar_XY", (0.2, 0.1, -0.25), "1R2T"),
    ("Passive_springs_planar", (0.3, -0.2, 0.4), "1R2T"),  # PLANAR_YZ, springs left out
    ("Example_point_XZ", (1.1, 0.9), "2T"),
])
def test_planar_caspr_models_lengths_from_the_xml(model, q, pattern):
    bodies_text = (CASPR / f"{model}_bodies.xml").read_text()
    broot = ET.fromstring(bodies_text)
    joint = broot.find("./links/link_rigid/joint")
    bodies_text = bodies_text.replace(f'q_initial="{joint.get("q_initial")}"',
                                      f'q_initial="{" ".join(map(str, q))}"')
    croot = ET.parse(CASPR / f"{model}_cables.xml").getroot()
    cset = croot.find(f"cable_set[@id='{croot.get('default_cable_set')}']")
    for c in [c for c in cset if c.tag != "cable_ideal"]:  # passive springs: not cdpr cables
        cset.remove(c)
    robot, _ = _quiet(read_caspr, bodies_text, ET.tostring(croot, encoding="unicode"),
                      EA=100.0)
    assert robot.motion_pattern == pattern
    kind = joint.get("type")
    com = np.array(broot.find(".//com_location").text.split(), float)
    # the joint's pose in CASPR's own frame, by hand (CASPR's joint classes); lengths do not
    # depend on the frame cdpr turns the plane into
    plane = ["XYZ".index(a) for a in kind.split("_")[1]]
    r = np.zeros(3)
    r[plane] = q[:2]
    R = _rot(3 - sum(plane), q[2]) if kind.startswith("PLANAR") else np.eye(3)
    L = robot_kinematics(robot).lengths
    assert len(L) == len(cset)
    for i, c in enumerate(cset):
        loc = {int(a.find("link").text): np.array(a.find("location").text.split(), float)
               for a in c.findall("./attachments/attachment")}
        b = loc[1] + (com if c.get("attachment_reference") == "com" else 0)
        assert abs(L[i] - np.linalg.norm(loc[0] - r - R @ b)) < 1e-12
    # the plane of motion is cdpr's x-y plane: EE1 moves in it and turns about z
    assert robot.pose.position[2] == 0.0
    np.testing.assert_allclose(robot.pose.rotation[:, 2], [0.0, 0.0, 1.0], atol=1e-15)
    assert np.linalg.norm(robot.pose.position) == pytest.approx(np.linalg.norm(q[:2]))
    # CASPR's gravity (-z) keeps its size; in the x-z and y-z planes it lies in cdpr's x-y plane
    assert np.linalg.norm(robot.gravity) == pytest.approx(9.81, abs=1e-15)
    assert robot.gravity[2] == (-9.81 if 2 not in plane else 0.0)


def test_refused_models_name_the_reason():
    # passive springs are refused when asked to (modelled by default: tests/interop/test_springs.py)
    for set_id in ("one_spring", "four_springs"):
        with pytest.raises(ModelFileError, match="cable_passive_linear_spring"):
            read_caspr(CASPR / "Passive_springs_planar_bodies.xml",
                       CASPR / "Passive_springs_planar_cables.xml", set_id, EA=1.0,
                       passive_springs="refuse")
    # a joint cdpr has no motion pattern for (a universal joint)
    text = (CASPR / "Myorob_shoulder_bodies.xml").read_text().replace(
        'type="S_EULER_XYZ" q_initial="0 0 0"', 'type="U_XY" q_initial="0 0"')
    with pytest.raises(ModelFileError, match="U_XY"):
        read_caspr(text, CASPR / "Myorob_shoulder_cables.xml")
    robot, _ = _quiet(read_caspr, CASPR / "2_DoF_VSD_bodies.xml",
                      CASPR / "2_DoF_VSD_cables.xml", "stiff", EA=1.0)
    assert robot.motion_pattern == "2T"


def test_duplicate_names_renamed_and_reported():
    robot, msgs = _quiet(read_caspr, CASPR / "MACARM_bodies.xml", CASPR / "MACARM_cables.xml",
                         EA=100.0)
    names = [c.name for c in robot.cables]
    assert names == ["1", "2", "3", "4", "5", "6", "7", "1#2"]
    assert any("'1' -> '1#2'" in m for m in msgs) and "'1#2'" in robot.source


@pytest.mark.parametrize("path", WCRFX, ids=[p.stem for p in WCRFX])
def test_no_wirex_field_defaulted_without_a_warning(path):
    root = ET.parse(path).getroot()
    robot, msgs = _quiet(read_wcrfx, path)
    cable = root.find("cable")
    has_E = cable is not None and float(cable.get("elasticity", 0)) > 0
    assert has_E or any("EA set to" in m for m in msgs)
    assert has_E or "EA: 1102.7 N (cdpr default" in robot.source
    winches = {w.get("name") for w in root.findall("winch")}
    if any(ch.get("winchtype") not in winches for ch in root.iter("chain")):
        assert any("tension_max set to 100 N" in m for m in msgs)
    if cable is None or cable.get("minimum_load") is None:
        assert any("tension_min set to" in m for m in msgs)
    # given by the user: used, not warned about
    given, msgs = _quiet(read_wcrfx, path, EA=2.5e4, tension_max=650.0)
    assert not any("EA set" in m or "tension_max set" in m for m in msgs)
    if not has_E:
        assert all(c.EA == 2.5e4 for c in given.cables)


@pytest.mark.parametrize("stem", ["CoGiRo", "HRPCables", "ExpoLeft"])
def test_suspended_robots_get_a_wrench_feasible_pose(stem):
    robot, msgs = _quiet(read_wcrfx, DATA / "wirex" / f"{stem}.wcrfx")
    anchors = np.array([c.anchor for c in robot.cables])
    np.testing.assert_allclose(robot.pose.position[:2], anchors.mean(axis=0)[:2], atol=1e-12)
    assert robot.pose.position[2] < anchors.mean(axis=0)[2]
    assert any("capacity margin" in m for m in msgs) and "pose: (" in robot.source

    def feasible(pose):  # HiGHS LP: some tensions in bounds hold the weight (W t = -w)
        W = robot_kinematics(robot, pose).W
        p = pose.rotation @ robot.platform.center_of_mass
        f = robot.platform.mass * robot.gravity
        res = linprog(np.zeros(robot.m), A_eq=W, b_eq=-np.concatenate([f, np.cross(p, f)]),
                      bounds=[(c.tension_min, c.tension_max) for c in robot.cables],
                      method="highs")
        return res.status == 0

    assert feasible(robot.pose)
    assert not feasible(Pose(anchors.mean(axis=0), np.eye(3)))  # the centroid was not


def test_cli_import_flags(tmp_path, capsys):
    out = tmp_path / "macarm.toml"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ImportDefaultWarning)
        assert main(["import", str(DATA / "wirex" / "MACARM.wcrfx"), "--EA", "3000",
                     "--tension-max", "250", "--out", str(out)]) == 0
    robot = load(out)
    assert all(c.EA == 3000.0 and c.tension_max == 250.0 for c in robot.cables)
    assert "given by the user" in robot.source
    capsys.readouterr()
