"""CASPR model files (bodies + cables XML) to and from cdpr robots.

CASPR (github.com/darwinlau/CASPR) describes a robot in two XML files: ``*_bodies.xml`` (links,
their joint, mass, centre of mass and inertia) and ``*_cables.xml`` (cable sets, each cable with
its force bounds and its attachments on link 0, the frame, and link 1, the platform). cdpr reads
one rigid link whose joint has a cdpr motion pattern (:data:`JOINTS`: ``SPATIAL_EULER_XYZ``, with
CASPR's ``q = [x, y, z, rx, ry, rz]`` and ``R = Rx Ry Rz``, cdpr's own convention, is 3R3T;
``PLANAR_XY/YZ/XZ`` are 1R2T, ``P_XY/XZ`` 2T, ``TRANSLATIONAL_XYZ`` 3T, the spherical joints
``S_EULER_XYZ`` (``R = Rx Ry Rz``) and ``S_FIXED_XYZ`` (``R = Rz Ry Rx``) 3R, O' at the joint's
centre; a joint in the y-z or x-z plane is turned into cdpr's x-y plane, gravity with it, and
``source`` says so), placed at its ``parent`` location, and the cables of one cable set (by id,
default the file's ``default_cable_set``) going from the frame to link 1, each kind as
:mod:`cdpr.interop.caspr_cables` says (ideal, linear-spring and variable-stiffness cables; point,
rotating-pulley and screw-drive frame ends; CASPR's passive springs as cdpr's
:class:`~cdpr.passive.PassiveSpring`, ``passive_springs="model"``, or left out or refused on
request). ``q_initial`` becomes the nominal pose. Duplicate cable names are
renamed by :func:`cdpr.interop.common.unique_names` (MACARM's second ``"1"`` becomes ``"1#2"``).

CASPR's ideal cables carry no stiffness: EA is the caller's (``EA=``) or cdpr's default, with an
:class:`~cdpr.interop.common.ImportDefaultWarning` and a ``source`` entry. The exporter writes
each cable as CASPR's ``cable_linear_spring`` with ``K = EA`` (CASPR's stiffness ``K / l`` is
cdpr's ``EA / l``, so EA survives a round trip; pulleys with an axis are written) and refuses
compliant actuators, which CASPR cannot describe; passive springs are written back as CASPR's
``cable_passive_linear_spring`` (``K = stiffness``, ``l0 = rest_length``).
"""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from cdpr.cable import Cable
from cdpr.errors import InvalidInputError, ModelFileError
from cdpr.interop.caspr_cables import (
    PASSIVE,
    SCREW_SAMPLES,
    caspr_cable,
    numbers,
    passive_spring,
    screw_error,
    spring_notes,
)
from cdpr.interop.common import DEFAULT_EA, FileNotes, unique_names
from cdpr.io.text import parse_xml
from cdpr.pose import Pose
from cdpr.robot import Platform, Robot

__all__ = ["read_caspr", "write_caspr"]


def _parse(path_or_text: str | Path, what: str) -> ET.Element:
    return parse_xml(path_or_text, what, f"a CASPR {what} XML file", ModelFileError)


#: What :func:`read_caspr` does with CASPR's passive springs (``passive_springs=``).
PASSIVE_SPRINGS = ("model", "omit", "refuse")

#: CASPR's gravity [m/s^2] (``SystemModel.GRAVITY_CONSTANT``), along -z of its frame.
GRAVITY = 9.81

#: CASPR joint -> (cdpr motion pattern, number of q, rotation Q with cdpr's frame = Q CASPR's).
#: cdpr's planar patterns are in its x-y plane: a CASPR joint in the y-z (x-z) plane is turned
#: so that its plane's axes are cdpr's x and y (Q a proper rotation, also applied to gravity).
JOINTS: dict[str, tuple[str, int, np.ndarray]] = {
    "SPATIAL_EULER_XYZ": ("3R3T", 6, np.eye(3)),
    "TRANSLATIONAL_XYZ": ("3T", 3, np.eye(3)),
    "PLANAR_XY": ("1R2T", 3, np.eye(3)),
    "PLANAR_YZ": ("1R2T", 3, np.array([[0.0, 1, 0], [0, 0, 1], [1, 0, 0]])),
    "PLANAR_XZ": ("1R2T", 3, np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]])),
    "P_XY": ("2T", 2, np.eye(3)),
    "P_XZ": ("2T", 2, np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]])),
    "S_EULER_XYZ": ("3R", 3, np.eye(3)),
    "S_FIXED_XYZ": ("3R", 3, np.eye(3)),
}


def _joint_pose(kind: str, q: np.ndarray) -> Pose:
    """The link's pose in CASPR's frame from its joint variables (CASPR's joint classes)."""
    if kind == "SPATIAL_EULER_XYZ":
        return Pose.from_euler(q[:3], q[3:])
    if kind == "TRANSLATIONAL_XYZ":
        return Pose.from_euler(q)
    if kind == "S_EULER_XYZ":  # R = Rx(a) Ry(b) Rz(g), q = [a, b, g] (SphericalEulerXYZ)
        return Pose.from_euler(np.zeros(3), q)
    if kind == "S_FIXED_XYZ":  # R = Rz(g) Ry(b) Rx(a), q = [a, b, g] (SphericalFixedXYZ)
        turn = [Pose.from_euler(np.zeros(3), a * np.eye(3)[i]).rotation for i, a in enumerate(q)]
        return Pose(np.zeros(3), turn[2] @ turn[1] @ turn[0])
    plane = kind.split("_")[1]  # the two translated axes, in order
    r = np.zeros(3)
    r["XYZ".index(plane[0])], r["XYZ".index(plane[1])] = q[0], q[1]
    angles = np.zeros(3)
    if kind.startswith("PLANAR"):  # about the third axis
        angles[({0, 1, 2} - {"XYZ".index(c) for c in plane}).pop()] = q[2]
    return Pose.from_euler(r, angles)


def read_caspr(bodies: str | Path, cables: str | Path, cable_set: str | None = None,
               *, name: str | None = None, EA: float | None = None,
               passive_springs: str = "model") -> Robot:
    """A cdpr robot from CASPR's bodies and cables XML (paths or XML text).

    Parameters
    ----------
    bodies, cables
        The two files (or their text).
    cable_set
        Id of the cable set (default: the file's ``default_cable_set``).
    name
        Model name (default: the link's name).
    EA
        Axial stiffness [N] of every ideal cable (CASPR's ideal cables have none); without it
        cdpr's default, with an :class:`~cdpr.interop.common.ImportDefaultWarning`. Spring and
        variable-stiffness cables take theirs from the file (:mod:`cdpr.interop.caspr_cables`).
    passive_springs
        What to do with CASPR's passive springs (``cable_passive_linear_spring``, force
        ``K (l - l0)`` set by the geometry, CASPR's ``CableModelPassiveLinearSpring``):
        ``"model"`` (default) makes each a :class:`~cdpr.passive.PassiveSpring` of the robot
        (``stiffness = K``, ``rest_length = l0``; a ``source`` entry per spring with its force at
        the nominal pose, and the springs' wrench there), so every analysis holds their pull;
        ``"omit"`` loads the robot without them, with a warning and a ``source`` entry per
        spring (the wrench the springs exert at the nominal pose, which cdpr's analyses then
        lack); ``"refuse"`` raises.

    Raises
    ------
    ModelFileError
        Unreadable XML, not one rigid link, a joint cdpr has no motion pattern for (``JOINTS``),
        an unknown cable set, an unknown cable kind, a passive spring with
        ``passive_springs="refuse"`` or over a pulley, a cable that does not go from the frame to
        link 1, or values cdpr rejects (named by their XML path).
    InvalidInputError
        ``passive_springs`` not one of ``"model"``, ``"omit"``, ``"refuse"``.
    """
    if passive_springs not in PASSIVE_SPRINGS:
        raise InvalidInputError("passive_springs", passive_springs,
                                f"one of {', '.join(map(repr, PASSIVE_SPRINGS))}")
    broot, croot = _parse(bodies, "bodies"), _parse(cables, "cables")
    links = broot.findall("./links/link_rigid")
    if len(links) != 1:
        raise ModelFileError("bodies_system.links", len(links), "exactly one link_rigid")
    link = links[0]
    joint = link.find("joint")
    kind = None if joint is None else joint.get("type")
    if kind not in JOINTS:
        raise ModelFileError("link_rigid.joint.type", kind, f"one of {sorted(JOINTS)} (cdpr's"
                             " motion patterns)")
    pattern, nq, Q = JOINTS[kind]
    label = name or link.get("name") or "caspr"
    notes = FileNotes(f"CASPR model {label!r}")
    if joint.get("q_initial") is None:
        notes.default("pose", "q = 0", "the joint has no q_initial")
    q = _joint_values(joint, "q_initial", nq, kind, " ".join(["0"] * nq))
    phys = link.find("physical")
    if phys is None:
        raise ModelFileError("link_rigid.physical", None, "the element (it is missing)")
    mass = numbers(phys.find("mass"), "physical.mass", 1)[0]
    com = numbers(phys.find("com_location"), "physical.com_location", 3)
    I = np.zeros((3, 3))
    inertia = phys.find("inertia")
    if inertia is None:
        notes.default("inertia", "0 kg m^2", "the link has no inertia")
    else:
        for key, (i, j) in {"Ixx": (0, 0), "Iyy": (1, 1), "Izz": (2, 2), "Ixy": (0, 1),
                            "Ixz": (0, 2), "Iyz": (1, 2)}.items():
            el = inertia.find(key)
            if el is not None:
                I[i, j] = I[j, i] = numbers(el, f"inertia.{key}", 1)[0]
    parent = link.find("parent/location")
    if parent is None:
        notes.default("pose.position", "the joint at the frame's origin",
                      "the link has no parent location")
    origin = np.zeros(3) if parent is None else numbers(parent, "link_rigid.parent.location", 3)
    set_id = cable_set or croot.get("default_cable_set")
    sets = {s.get("id"): s for s in croot.findall("cable_set")}
    if set_id not in sets:
        raise ModelFileError("cable_set", set_id, f"one of {sorted(k for k in sets if k)}")
    elements = list(sets[set_id])
    springs = [k for k, c in enumerate(elements) if c.tag == PASSIVE]
    if springs and passive_springs == "refuse":
        raise ModelFileError(f"cable_set[{set_id}][{springs[0]}].tag", PASSIVE,
                             "an active cable (passive_springs='refuse'): read_caspr("
                             "passive_springs='model') models each passive spring (force"
                             " K (l - l0) set by the geometry) as a cdpr.passive.PassiveSpring,"
                             " passive_springs='omit' loads the robot without them")
    if any(c.tag == "cable_ideal" for c in elements):
        if EA is None:
            notes.default("EA", f"{DEFAULT_EA:g} N", "CASPR's ideal cables have no stiffness")
        else:
            notes.note(f"EA: {float(EA):g} N given by the user (CASPR's ideal cables have none)")
    elif EA is not None:
        notes.note(f"EA: {float(EA):g} N given by the user, not used (the file's cables carry"
                   " their own stiffness)", warn=True)
    names = unique_names([c.get("name") or f"cable {k + 1}" for k, c in enumerate(elements)],
                         notes)
    local = _joint_pose(kind, q)
    pose = Pose(Q @ (origin + local.position), Q @ local.rotation @ Q.T)
    built = [caspr_cable(c, f"cable_set[{set_id}][{k}]", names[k], com, Q,
                         DEFAULT_EA if EA is None else float(EA), notes, pose)
             for k, c in enumerate(elements) if k not in springs]
    if kind not in ("SPATIAL_EULER_XYZ", "S_EULER_XYZ", "S_FIXED_XYZ") and not np.array_equal(
            Q, np.eye(3)):
        notes.note(f"frame: cdpr's (x, y, z) = CASPR's {_axes(Q)} ({kind}: cdpr's planar"
                   " patterns are in its x-y plane)")
    head = f"imported from CASPR XML (cable set {set_id!r}, joint {kind})"
    read = [passive_spring(elements[k], f"cable_set[{set_id}][{k}]", names[k], com, Q, notes)
            for k in springs]
    robot = Robot(label, tuple(c for c, _ in built), Platform(mass, Q @ com, Q @ I @ Q.T, pose),
                  gravity=Q @ np.array([0.0, 0.0, -GRAVITY]), motion_pattern=pattern,
                  source=head, springs=tuple(read) if passive_springs == "model" else ())
    if read:
        spring_notes(robot, read, notes, omitted=passive_springs == "omit")
    screws = [s for _, s in built if s is not None]
    if screws:
        lo = _joint_values(joint, "q_min", nq, kind, None)
        hi = _joint_values(joint, "q_max", nq, kind, None)
        box = None if lo is None or hi is None else [
            Pose(Q @ (origin + p.position), Q @ p.rotation @ Q.T) for p in
            (_joint_pose(kind, x) for x in lo + (hi - lo) * np.random.default_rng(0).random(
                (SCREW_SAMPLES, nq)))]
        screw_error(robot, screws, box, notes)
    return dataclasses.replace(robot, source=notes.source(head))


def _joint_values(joint: ET.Element, key: str, nq: int, kind: str,
                  default: str | None) -> np.ndarray | None:
    """The joint's ``nq`` numbers ``key`` (q_initial, q_min, q_max), or None when absent."""
    text = joint.get(key) or default
    if text is None:
        return None
    try:
        q = np.array([float(x) for x in text.split()])
    except ValueError as err:
        raise ModelFileError(f"link_rigid.joint.{key}", joint.get(key),
                             f"{nq} numbers ({kind})") from err
    if q.shape != (nq,) or not np.all(np.isfinite(q)):
        raise ModelFileError(f"link_rigid.joint.{key}", joint.get(key), f"{nq} numbers ({kind})")
    return q


def _axes(Q: np.ndarray) -> str:
    return "(" + ", ".join(("-" if row.sum() < 0 else "") + "xyz"[int(np.argmax(np.abs(row)))]
                           for row in Q) + ")"


def _vec(v: np.ndarray) -> str:
    return " ".join(repr(float(x)) for x in v)


def write_caspr(robot: Robot, cable_set: str = "cdpr") -> tuple[str, str]:
    """CASPR bodies and cables XML text of a robot (one rigid link, one cable set).

    Raises
    ------
    InvalidInputError
        If the robot has compliant actuators (CASPR has no branching cable) or a motion pattern
        without a CASPR joint (1T, 2R3T). Cables are CASPR's ``cable_linear_spring`` with
        ``K = EA``; pulleys with an axis are written as CASPR's ``base_rotating_pulley``; a 3R
        robot's spherical joint (``S_EULER_XYZ``) is placed at O' by its parent location; a
        planar robot whose gravity is cdpr's -y is written in CASPR's x-z plane (``PLANAR_XZ``,
        ``P_XZ``), turned back as :func:`read_caspr` turned it. Also if the gravity is not
        CASPR's (9.81 m/s^2 along -z of its frame), which CASPR cannot describe. Passive springs
        are written as CASPR's ``cable_passive_linear_spring`` (``K``, ``l0``).
    """
    if robot.actuators:
        raise InvalidInputError("robot.actuators", [a.name for a in robot.actuators],
                                "none: CASPR's cables cannot describe a compliant actuator")
    kinds = {"3R3T": "SPATIAL_EULER_XYZ", "3T": "TRANSLATIONAL_XYZ", "1R2T": "PLANAR_XY",
             "2T": "P_XY", "3R": "S_EULER_XYZ"}
    if robot.motion_pattern not in kinds:
        raise InvalidInputError("robot.motion_pattern", robot.motion_pattern,
                                f"one of {sorted(kinds)} (CASPR's joints {sorted(kinds.values())})")
    kind = kinds[robot.motion_pattern]
    down = np.array([0.0, 0.0, -GRAVITY])
    if kind in ("PLANAR_XY", "P_XY") and np.array_equal(robot.gravity, [0.0, -GRAVITY, 0.0]):
        kind = kind.replace("XY", "XZ")  # a vertical plane: CASPR's x-z plane, its gravity -z
    Q = JOINTS[kind][2]
    if not np.array_equal(robot.gravity, Q @ down):
        raise InvalidInputError("robot.gravity", robot.gravity.tolist(), f"{(Q @ down).tolist()}"
                                f" m/s^2 ({kind}: CASPR's gravity is {GRAVITY:g} m/s^2 along -z"
                                " of its frame; a planar robot's along -z or -y of cdpr's)")
    T = Q.T  # CASPR's frame from cdpr's (exact: Q's entries are 0 and +-1)
    cables_out = [dataclasses.replace(c, anchor=T @ c.anchor, attachment=T @ c.attachment,
                                      pulley_axis=None if c.pulley_axis is None
                                      else T @ c.pulley_axis) for c in robot.cables]
    pf = robot.platform
    pf = Platform(pf.mass, T @ pf.center_of_mass, T @ pf.inertia @ Q,
                  Pose(T @ pf.pose.position, T @ pf.pose.rotation @ Q))
    p, e = pf.pose.position, pf.pose.euler
    q = {"SPATIAL_EULER_XYZ": np.concatenate([p, e]), "TRANSLATIONAL_XYZ": p,
         "PLANAR_XY": np.array([p[0], p[1], e[2]]), "P_XY": p[:2], "S_EULER_XYZ": e,
         "PLANAR_XZ": np.array([p[0], p[2], e[1]]), "P_XZ": p[[0, 2]]}[kind]
    origin = p - _joint_pose(kind, q).position  # what q leaves out: the parent location
    I = pf.inertia
    inertia = "".join(f"<{k}>{float(I[i, j])!r}</{k}>" for k, (i, j) in {
        "Ixx": (0, 0), "Iyy": (1, 1), "Izz": (2, 2), "Ixy": (0, 1), "Ixz": (0, 2),
        "Iyz": (1, 2)}.items())
    bodies = f"""<?xml version="1.0" encoding="utf-8"?>
<bodies_system>
  <links>
    <link_rigid num="1" name="{_escape(robot.name)}">
      <joint type="{kind}" q_initial="{_vec(q)}"/>
      <physical>
        <mass>{pf.mass!r}</mass>
        <com_location>{_vec(pf.center_of_mass)}</com_location>
        <end_location>{_vec(pf.center_of_mass)}</end_location>
        <inertia ref="com">{inertia}</inertia>
      </physical>
      <parent><num>0</num><location>{_vec(origin)}</location></parent>
    </link_rigid>
  </links>
</bodies_system>
"""
    rows = [f"""    <cable_linear_spring name="{_escape(c.name)}" attachment_reference="joint">
      <properties><K>{c.EA!r}</K><force_min>{c.tension_min!r}</force_min><force_max>{c.tension_max!r}</force_max></properties>
      <attachments>
        {_base(c)}
        <attachment><link>1</link><location>{_vec(c.attachment)}</location></attachment>
      </attachments>
    </cable_linear_spring>
""" for c in cables_out]
    rows += [f"""    <cable_passive_linear_spring name="{_escape(sp.name)}" attachment_reference="joint">
      <properties><K>{sp.stiffness!r}</K><l0>{sp.rest_length!r}</l0></properties>
      <attachments>
        <attachment><link>0</link><location>{_vec(T @ sp.anchor)}</location></attachment>
        <attachment><link>1</link><location>{_vec(T @ sp.attachment)}</location></attachment>
      </attachments>
    </cable_passive_linear_spring>
""" for sp in robot.springs]
    cables = (f'<?xml version="1.0" encoding="utf-8"?>\n<cables default_cable_set='
              f'"{_escape(cable_set)}">\n  <cable_set id="{_escape(cable_set)}">\n'
              + "".join(rows) + "  </cable_set>\n</cables>\n")
    return bodies, cables


def _base(c: Cable) -> str:
    """The frame end of a cable: a point, or CASPR's rotating pulley when cdpr models one."""
    if c.pulley is None:
        return f"<attachment><link>0</link><location>{_vec(c.anchor)}</location></attachment>"
    return (f"<base_rotating_pulley><fixed_location>{_vec(c.anchor)}</fixed_location>"
            f"<pulley_radius>{c.pulley_radius!r}</pulley_radius><cable_entry_vector>"
            f"{_vec(-c.pulley[0])}</cable_entry_vector></base_rotating_pulley>")


def _escape(s: str) -> str:
    return s.replace("&", "&amp;").replace('"', "&quot;").replace("<", "&lt;")
