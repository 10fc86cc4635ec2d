"""CASPR model files (bodies + cables XML) to and from cdpr robots.

CASPR (github.com/darwinlau/CASPR) describes a robot in two XML files: ``*_bodies.xml`` (links,
their joint, mass, centre of mass and inertia) and ``*_cables.xml`` (cable sets, each cable with
its force bounds and its attachments on link 0, the frame, and link 1, the platform). cdpr reads
one rigid link whose joint has a cdpr motion pattern (:data:`JOINTS`: ``SPATIAL_EULER_XYZ``, with
CASPR's ``q = [x, y, z, rx, ry, rz]`` and ``R = Rx Ry Rz``, cdpr's own convention, is 3R3T;
``PLANAR_XY/YZ/XZ`` are 1R2T, ``P_XY/XZ`` 2T, ``TRANSLATIONAL_XYZ`` 3T; a joint in the y-z or x-z
plane is turned into cdpr's x-y plane, gravity with it, and ``source`` says so) and the ideal
cables of one cable set (by id, default the file's ``default_cable_set``) going from the frame
(a point, or a ``base_rotating_pulley``: ``fixed_location`` -> ``anchor``, ``pulley_radius``,
``pulley_axis = -cable_entry_vector``, which is cdpr's pulley model exactly) to link 1.
``q_initial`` becomes the nominal pose. Duplicate cable names are renamed by
:func:`cdpr.interop.common.unique_names` (MACARM's second ``"1"`` becomes ``"1#2"``).

CASPR's ideal cables carry no stiffness: EA is the caller's (``EA=``) or cdpr's default, with an
:class:`~cdpr.interop.common.ImportDefaultWarning` and a ``source`` entry. The exporter writes
``cable_ideal`` cables (EA is lost; pulleys with an axis are written) and refuses compliant
actuators, which CASPR cannot describe.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from cdpr.cable import Cable
from cdpr.errors import InvalidInputError, ModelFileError
from cdpr.interop.common import DEFAULT_EA, FileNotes, unique_names
from cdpr.io.text import parse_xml
from cdpr.pose import Pose
from cdpr.robot import Platform, Robot

__all__ = ["read_caspr", "write_caspr"]


def _parse(path_or_text: str | Path, what: str) -> ET.Element:
    return parse_xml(path_or_text, what, f"a CASPR {what} XML file", ModelFileError)


def _numbers(el: ET.Element | None, path: str, n: int) -> np.ndarray:
    if el is None or el.text is None:
        raise ModelFileError(path, None, f"{n} numbers (the element is missing)")
    try:
        v = np.array([float(x) for x in el.text.split()])
    except ValueError as err:
        raise ModelFileError(path, el.text, f"{n} numbers") from err
    if v.shape != (n,) or not np.all(np.isfinite(v)):
        raise ModelFileError(path, el.text, f"{n} finite numbers")
    return v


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
}


def _joint_pose(kind: str, q: np.ndarray) -> Pose:
    """The link's pose in CASPR's frame from its joint variables (CASPR's joint classes)."""
    if kind == "SPATIAL_EULER_XYZ":
        return Pose.from_euler(q[:3], q[3:])
    if kind == "TRANSLATIONAL_XYZ":
        return Pose.from_euler(q)
    plane = kind.split("_")[1]  # the two translated axes, in order
    r = np.zeros(3)
    r["XYZ".index(plane[0])], r["XYZ".index(plane[1])] = q[0], q[1]
    angles = np.zeros(3)
    if kind.startswith("PLANAR"):  # about the third axis
        angles[({0, 1, 2} - {"XYZ".index(c) for c in plane}).pop()] = q[2]
    return Pose.from_euler(r, angles)


def read_caspr(bodies: str | Path, cables: str | Path, cable_set: str | None = None,
               *, name: str | None = None, EA: float | None = None) -> Robot:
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
        Axial stiffness [N] of every cable (CASPR's ideal cables have none); without it cdpr's
        default, with an :class:`~cdpr.interop.common.ImportDefaultWarning`.

    Raises
    ------
    ModelFileError
        Unreadable XML, not one rigid link, a joint cdpr has no motion pattern for (``JOINTS``;
        e.g. the spherical ``S_EULER_XYZ``), an unknown cable set, a cable that is not ideal
        (springs, variable stiffness), a screw-drive pulley, a cable that does not go from the
        frame to link 1, or values cdpr rejects (named by their XML path).
    """
    broot, croot = _parse(bodies, "bodies"), _parse(cables, "cables")
    links = broot.findall("./links/link_rigid")
    if len(links) != 1:
        raise ModelFileError("bodies_system.links", len(links), "exactly one link_rigid")
    link = links[0]
    joint = link.find("joint")
    kind = None if joint is None else joint.get("type")
    if kind not in JOINTS:
        raise ModelFileError("link_rigid.joint.type", kind, f"one of {sorted(JOINTS)} (cdpr's"
                             " motion patterns; a spherical joint has none)")
    pattern, nq, Q = JOINTS[kind]
    label = name or link.get("name") or "caspr"
    notes = FileNotes(f"CASPR model {label!r}")
    if joint.get("q_initial") is None:
        notes.default("pose", "q = 0", "the joint has no q_initial")
    try:
        q = np.array([float(x) for x in (joint.get("q_initial") or " ".join(["0"] * nq)).split()])
    except ValueError as err:
        raise ModelFileError("link_rigid.joint.q_initial", joint.get("q_initial"),
                             f"{nq} numbers ({kind})") from err
    if q.shape != (nq,) or not np.all(np.isfinite(q)):
        raise ModelFileError("link_rigid.joint.q_initial", joint.get("q_initial"),
                             f"{nq} numbers ({kind})")
    phys = link.find("physical")
    if phys is None:
        raise ModelFileError("link_rigid.physical", None, "the element (it is missing)")
    mass = _numbers(phys.find("mass"), "physical.mass", 1)[0]
    com = _numbers(phys.find("com_location"), "physical.com_location", 3)
    I = np.zeros((3, 3))
    inertia = phys.find("inertia")
    if inertia is None:
        notes.default("inertia", "0 kg m^2", "the link has no inertia")
    else:
        for key, (i, j) in {"Ixx": (0, 0), "Iyy": (1, 1), "Izz": (2, 2), "Ixy": (0, 1),
                            "Ixz": (0, 2), "Iyz": (1, 2)}.items():
            el = inertia.find(key)
            if el is not None:
                I[i, j] = I[j, i] = _numbers(el, f"inertia.{key}", 1)[0]
    set_id = cable_set or croot.get("default_cable_set")
    sets = {s.get("id"): s for s in croot.findall("cable_set")}
    if set_id not in sets:
        raise ModelFileError("cable_set", set_id, f"one of {sorted(k for k in sets if k)}")
    if EA is None:
        notes.default("EA", f"{DEFAULT_EA:g} N", "CASPR's ideal cables have no stiffness")
    else:
        notes.note(f"EA: {float(EA):g} N given by the user (CASPR's ideal cables have none)")
    elements = list(sets[set_id])
    names = unique_names([c.get("name") or f"cable {k + 1}" for k, c in enumerate(elements)],
                         notes)
    out = [_cable(c, f"cable_set[{set_id}][{k}]", names[k], com, Q,
                  DEFAULT_EA if EA is None else float(EA)) for k, c in enumerate(elements)]
    pose = _joint_pose(kind, q)
    if kind != "SPATIAL_EULER_XYZ" and not np.array_equal(Q, np.eye(3)):
        notes.note(f"frame: cdpr's (x, y, z) = CASPR's {_axes(Q)} ({kind}: cdpr's planar"
                   " patterns are in its x-y plane)")
    head = f"imported from CASPR XML (cable set {set_id!r}, joint {kind})"
    return Robot(label, tuple(out),
                 Platform(mass, Q @ com, Q @ I @ Q.T,
                          Pose(Q @ pose.position, Q @ pose.rotation @ Q.T)),
                 gravity=Q @ np.array([0.0, 0.0, -9.81]), motion_pattern=pattern,
                 source=notes.source(head))


def _axes(Q: np.ndarray) -> str:
    return "(" + ", ".join(("-" if row.sum() < 0 else "") + "xyz"[int(np.argmax(np.abs(row)))]
                           for row in Q) + ")"


def _cable(c: ET.Element, path: str, name: str, com: np.ndarray, Q: np.ndarray,
           EA: float) -> Cable:
    """One ideal cable (frame point or rotating pulley, then a point on link 1), in cdpr's frame."""
    if c.tag != "cable_ideal":
        raise ModelFileError(f"{path}.tag", c.tag, "cable_ideal (cdpr's cables are ideal cables"
                             " with an EA; springs and variable-stiffness cables are not imported)")
    atts = c.find("attachments")
    items = [] if atts is None else list(atts)
    ends: dict[int, np.ndarray] = {}
    pulley: tuple[np.ndarray, float] | None = None
    for att in items:
        if att.tag == "attachment":
            ends[int(_numbers(att.find("link"), f"{path}.link", 1)[0])] = _numbers(
                att.find("location"), f"{path}.location", 3)
        elif att.tag == "base_rotating_pulley":
            ends[0] = _numbers(att.find("fixed_location"), f"{path}.fixed_location", 3)
            entry = _numbers(att.find("cable_entry_vector"), f"{path}.cable_entry_vector", 3)
            radius = _numbers(att.find("pulley_radius"), f"{path}.pulley_radius", 1)[0]
            if np.linalg.norm(entry) == 0:
                raise ModelFileError(f"{path}.cable_entry_vector", entry.tolist(), "non-zero")
            pulley = (-entry / np.linalg.norm(entry), radius)  # the axis points back up the cable
        else:
            raise ModelFileError(f"{path}.attachments.{att.tag}", None, "attachment or"
                                 " base_rotating_pulley (a screw-drive pulley moves along its"
                                 " axis: not in cdpr's pulley model)")
    if set(ends) != {0, 1} or len(items) != 2:
        raise ModelFileError(f"{path}.attachments", sorted(ends),
                             "two attachments, on link 0 (frame) and link 1 (platform)")
    b = ends[1] + (com if c.get("attachment_reference") == "com" else 0.0)
    props = c.find("properties")
    fmin = _numbers(props.find("force_min") if props is not None else None,
                    f"{path}.force_min", 1)[0]
    fmax = _numbers(props.find("force_max") if props is not None else None,
                    f"{path}.force_max", 1)[0]
    axis, radius = (None, 0.0) if pulley is None else (Q @ pulley[0], pulley[1])
    try:
        return Cable(name, Q @ ends[0], Q @ b, fmin, fmax, EA, radius, axis)
    except InvalidInputError as err:
        raise ModelFileError(f"{path}.{err.name.split('.')[-1]}", err.value,
                             err.expected) from err


def _vec(v: np.ndarray) -> str:
    return " ".join(repr(float(x)) for x in v)


def write_caspr(robot: Robot, cable_set: str = "cdpr") -> tuple[str, str]:
    """CASPR bodies and cables XML text of a robot (one rigid link, one cable set).

    Raises
    ------
    InvalidInputError
        If the robot has compliant actuators (CASPR has no branching cable) or a motion pattern
        without a CASPR joint (1T, 2R3T). Cables' EA is not written (CASPR's ideal cables have
        none); pulleys with an axis are written as CASPR's ``base_rotating_pulley``.
    """
    if robot.actuators:
        raise InvalidInputError("robot.actuators", [a.name for a in robot.actuators],
                                "none: CASPR's cables cannot describe a compliant actuator")
    pf = robot.platform
    kinds = {"3R3T": "SPATIAL_EULER_XYZ", "3T": "TRANSLATIONAL_XYZ", "1R2T": "PLANAR_XY",
             "2T": "P_XY"}
    if robot.motion_pattern not in kinds:
        raise InvalidInputError("robot.motion_pattern", robot.motion_pattern,
                                f"one of {sorted(kinds)} (CASPR's joints {sorted(kinds.values())})")
    kind = kinds[robot.motion_pattern]
    p, e = pf.pose.position, pf.pose.euler
    q = {"SPATIAL_EULER_XYZ": np.concatenate([p, e]), "TRANSLATIONAL_XYZ": p,
         "PLANAR_XY": np.array([p[0], p[1], e[2]]), "P_XY": p[:2]}[kind]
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
      <parent><num>0</num><location>0.0 0.0 0.0</location></parent>
    </link_rigid>
  </links>
</bodies_system>
"""
    rows = [f"""    <cable_ideal name="{_escape(c.name)}" attachment_reference="joint">
      <properties><force_min>{c.tension_min!r}</force_min><force_max>{c.tension_max!r}</force_max></properties>
      <attachments>
        {_base(c)}
        <attachment><link>1</link><location>{_vec(c.attachment)}</location></attachment>
      </attachments>
    </cable_ideal>
""" for c in robot.cables]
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
