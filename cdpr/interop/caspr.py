"""CASPR model files (bodies + cables XML) to and from cdpr robots.

CASPR (github.com/darwinlau/CASPR) describes a robot in two XML files: ``*_bodies.xml`` (links,
their joint, mass, centre of mass and inertia) and ``*_cables.xml`` (cable sets, each cable with
its force bounds and its attachments on link 0, the frame, and link 1, the platform). cdpr reads
one rigid link with a ``SPATIAL_EULER_XYZ`` joint (CASPR's ``q = [x, y, z, rx, ry, rz]`` with
``R = Rx Ry Rz``, cdpr's own convention) and the cables of one cable set (by id, default the file's
``default_cable_set``) going from link 0 to link 1. ``q_initial`` becomes the nominal pose.

CASPR's ideal cables carry no stiffness or pulley: imported cables get cdpr's default EA; the
exporter writes ``cable_ideal`` cables (EA and pulleys are lost) and refuses compliant actuators,
which CASPR cannot describe.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from cdpr.cable import Cable
from cdpr.errors import InvalidInputError, ModelFileError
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


def read_caspr(bodies: str | Path, cables: str | Path, cable_set: str | None = None,
               *, name: str | None = None) -> Robot:
    """A cdpr robot from CASPR's bodies and cables XML (paths or XML text).

    Parameters
    ----------
    bodies, cables
        The two files (or their text).
    cable_set
        Id of the cable set (default: the file's ``default_cable_set``).
    name
        Model name (default: the link's name).

    Raises
    ------
    ModelFileError
        Unreadable XML, not one rigid SPATIAL_EULER_XYZ link, an unknown cable set, a cable that
        does not go from link 0 to link 1, or values cdpr rejects (named by their XML path).
    """
    broot, croot = _parse(bodies, "bodies"), _parse(cables, "cables")
    links = broot.findall("./links/link_rigid")
    if len(links) != 1:
        raise ModelFileError("bodies_system.links", len(links), "exactly one link_rigid")
    link = links[0]
    joint = link.find("joint")
    if joint is None or joint.get("type") != "SPATIAL_EULER_XYZ":
        raise ModelFileError("link_rigid.joint.type", None if joint is None else joint.get("type"),
                             "SPATIAL_EULER_XYZ (the only joint cdpr imports)")
    q = np.array([float(x) for x in (joint.get("q_initial") or "0 0 0 0 0 0").split()])
    if q.shape != (6,):
        raise ModelFileError("link_rigid.joint.q_initial", joint.get("q_initial"), "6 numbers")
    phys = link.find("physical")
    if phys is None:
        raise ModelFileError("link_rigid.physical", None, "the element (it is missing)")
    mass = _numbers(phys.find("mass"), "physical.mass", 1)[0]
    com = _numbers(phys.find("com_location"), "physical.com_location", 3)
    I = np.zeros((3, 3))
    inertia = phys.find("inertia")
    if inertia is not None:
        for key, (i, j) in {"Ixx": (0, 0), "Iyy": (1, 1), "Izz": (2, 2), "Ixy": (0, 1),
                            "Ixz": (0, 2), "Iyz": (1, 2)}.items():
            el = inertia.find(key)
            if el is not None:
                I[i, j] = I[j, i] = _numbers(el, f"inertia.{key}", 1)[0]
    set_id = cable_set or croot.get("default_cable_set")
    sets = {s.get("id"): s for s in croot.findall("cable_set")}
    if set_id not in sets:
        raise ModelFileError("cable_set", set_id, f"one of {sorted(k for k in sets if k)}")
    out = []
    for k, c in enumerate(sets[set_id]):
        path = f"cable_set[{set_id}][{k}]"
        ends = {}
        for att in c.findall("./attachments/attachment"):
            ends[int(_numbers(att.find("link"), f"{path}.link", 1)[0])] = _numbers(
                att.find("location"), f"{path}.location", 3)
        if set(ends) != {0, 1} or len(c.findall("./attachments/attachment")) != 2:
            raise ModelFileError(f"{path}.attachments", sorted(ends),
                                 "two attachments, on link 0 (frame) and link 1 (platform)")
        b = ends[1] + (com if c.get("attachment_reference") == "com" else 0.0)
        props = c.find("properties")
        fmin = _numbers(props.find("force_min") if props is not None else None,
                        f"{path}.force_min", 1)[0]
        fmax = _numbers(props.find("force_max") if props is not None else None,
                        f"{path}.force_max", 1)[0]
        try:
            out.append(Cable(c.get("name") or f"cable {k + 1}", ends[0], b, fmin, fmax))
        except InvalidInputError as err:
            raise ModelFileError(f"{path}.{err.name.split('.')[-1]}", err.value,
                                 err.expected) from err
    pose = Pose.from_euler(q[:3], q[3:])
    source = (f"imported from CASPR XML (cable set {set_id!r}); CASPR's ideal cables give no EA"
              " or pulley (cdpr defaults)")
    return Robot(name or link.get("name") or "caspr", tuple(out),
                 Platform(mass, com, I, pose), source=source)


def _vec(v: np.ndarray) -> str:
    return " ".join(repr(float(x)) for x in v)


def write_caspr(robot: Robot, cable_set: str = "cdpr") -> tuple[str, str]:
    """CASPR bodies and cables XML text of a robot (one rigid link, one cable set).

    Raises
    ------
    InvalidInputError
        If the robot has compliant actuators (CASPR has no branching cable).
    """
    if robot.actuators:
        raise InvalidInputError("robot.actuators", [a.name for a in robot.actuators],
                                "none: CASPR's cables cannot describe a compliant actuator")
    pf = robot.platform
    q = np.concatenate([pf.pose.position, pf.pose.euler])
    I = pf.inertia
    inertia = "".join(f"<{k}>{float(I[i, j])!r}</{k}>" for k, (i, j) in {
        "Ixx": (0, 0), "Iyy": (1, 1), "Izz": (2, 2), "Ixy": (0, 1), "Ixz": (0, 2),
        "Iyz": (1, 2)}.items())
    bodies = f"""<?xml version="1.0" encoding="utf-8"?>
<bodies_system>
  <links>
    <link_rigid num="1" name="{_escape(robot.name)}">
      <joint type="SPATIAL_EULER_XYZ" q_initial="{_vec(q)}"/>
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
        <attachment><link>0</link><location>{_vec(c.anchor)}</location></attachment>
        <attachment><link>1</link><location>{_vec(c.attachment)}</location></attachment>
      </attachments>
    </cable_ideal>
""" for c in robot.cables]
    cables = (f'<?xml version="1.0" encoding="utf-8"?>\n<cables default_cable_set='
              f'"{_escape(cable_set)}">\n  <cable_set id="{_escape(cable_set)}">\n'
              + "".join(rows) + "  </cable_set>\n</cables>\n")
    return bodies, cables


def _escape(s: str) -> str:
    return s.replace("&", "&amp;").replace('"', "&quot;").replace("<", "&lt;")
