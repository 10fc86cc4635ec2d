"""CASPR's cable elements (``*_cables.xml``) as cdpr cables: what each kind keeps and loses.

One function, :func:`caspr_cable`, reads one element of a cable set into a :class:`~cdpr.cable.Cable`
in cdpr's frame (``Q`` applied), with a note in ``source`` for what it could not keep:

- ``cable_ideal``: no stiffness in the file; EA is the caller's or cdpr's default (warned once
  by the importer).
- ``cable_linear_spring``: CASPR's stiffness ``K = K_cable / l`` (``CableModelLinearSpring``) is
  cdpr's ``EA / l``: ``EA = K`` of the file, exactly.
- ``cable_vsd_torsion_spring``, ``cable_vsd_polynomial`` (``K = 1 / (l / K_cable + 1 / K_vsd)``)
  and ``cable_vsd_flexure_linear`` (``K = 1 / (1 / K_cable + 1 / K_vsd)``): a variable-stiffness
  device in series with the cable, its stiffness ``K_vsd`` a function of the tension. cdpr's
  cables have a constant EA: EA is the cable's own (``K_cable``; for the flexure, whose
  ``K_cable`` is a stiffness [N/m], ``K_cable`` times the length at the nominal pose), the device
  is not modelled, and each such cable gets a warning and a ``source`` entry naming the device's
  parameters as the file gives them.
- ``cable_passive_linear_spring`` (``f = K (l - l0)``, no winch: ``CableModelPassiveLinearSpring``)
  is not a cdpr cable but cdpr's :class:`~cdpr.passive.PassiveSpring` (``stiffness = K``,
  ``rest_length = l0``): :func:`passive_spring` reads it, :func:`spring_notes` records it
  (:func:`cdpr.interop.caspr.read_caspr` models it by default, or leaves it out on request).
- Frame ends: a point, a ``base_rotating_pulley`` (``fixed_location`` -> ``anchor``,
  ``pulley_radius``, ``pulley_axis = -cable_entry_vector``: cdpr's pulley model exactly), or a
  ``screw_base_rotating_pulley``, whose pulley slides along ``winch_vector`` by ``h / (pi D)`` per
  metre of cable wound (groove width h, drum diameter D; ``ScrewDriveRotatingPulleyAttachment``):
  cdpr keeps it fixed where CASPR starts it (:data:`SCREW_OUTLET_START` along ``winch_vector``
  from ``constant_winch_point``) and the importer measures and warns about the error.
"""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

from cdpr.cable import Cable
from cdpr.errors import InvalidInputError, ModelFileError, PhysicsError
from cdpr.interop.common import FileNotes
from cdpr.kinematics import cable_kinematics, gravity_wrench, motion_selection
from cdpr.passive import PassiveSpring
from cdpr.passive_wrench import spring_function
from cdpr.pose import Pose
from cdpr.robot import Robot

__all__ = ["PASSIVE", "SCREW_OUTLET_START", "SCREW_SAMPLES", "ScrewDrive", "caspr_cable",
           "numbers", "passive_spring", "screw_error", "spring_notes"]

#: Where CASPR's screw-drive pulley starts along ``winch_vector`` [m]: its
#: ``obtainInitialOutletPose`` (encoder 28032 counts * 1e-6 + 0.038819).
SCREW_OUTLET_START: float = 28032 * 1e-6 + 0.038819

#: Tags of CASPR's variable-stiffness cables whose ``K_cable`` is an axial stiffness EA [N]
#: (``K = 1 / (l / K_cable + 1 / K_vsd)``) and of the one whose ``K_cable`` is in N/m.
_VSD_EA = ("cable_vsd_torsion_spring", "cable_vsd_polynomial")
_VSD_PER_M = ("cable_vsd_flexure_linear",)
_KNOWN = ("cable_ideal", "cable_linear_spring", *_VSD_EA, *_VSD_PER_M)


def numbers(el: ET.Element | None, path: str, n: int) -> np.ndarray:
    """``n`` finite numbers from an element's text (:class:`ModelFileError` naming ``path``)."""
    if el is None or el.text is None:
        raise ModelFileError(path, None, f"{n} numbers (the element is missing)")
    try:
        v = np.array([float(x) for x in el.text.split()])
    except ValueError as err:
        raise ModelFileError(path, el.text, f"{n} numbers") from err
    if v.shape != (n,) or not np.all(np.isfinite(v)):
        raise ModelFileError(path, el.text, f"{n} finite numbers")
    return v


@dataclass(frozen=True)
class ScrewDrive:
    """A screw-drive pulley kept fixed by cdpr: the drum's axis and its pitch per metre wound.

    Attributes
    ----------
    cable
        Name of the cable.
    direction
        CASPR's ``winch_vector`` (as written, CASPR moves the outlet by ``t`` times it) in
        cdpr's frame: the pulley's sliding direction.
    pitch
        Slide of the pulley per metre of cable wound, ``h / (pi D)`` [m/m].
    start
        CASPR's ``constant_winch_point`` in cdpr's frame [m] (the outlet is at
        ``start + t direction``, ``t`` starting at :data:`SCREW_OUTLET_START`).
    """

    cable: str
    direction: np.ndarray
    pitch: float
    start: np.ndarray


def _ends(c: ET.Element, path: str, name: str, Q: np.ndarray, notes: FileNotes
          ) -> tuple[dict[int, np.ndarray], tuple[np.ndarray, float] | None, ScrewDrive | None]:
    """The frame and link-1 ends of one element, its pulley ``(axis, radius)`` and screw drive."""
    atts = c.find("attachments")
    items = [] if atts is None else list(atts)
    ends: dict[int, np.ndarray] = {}
    pulley, screw = None, None
    for att in items:
        if att.tag == "attachment":
            ends[int(numbers(att.find("link"), f"{path}.link", 1)[0])] = numbers(
                att.find("location"), f"{path}.location", 3)
            continue
        if att.tag == "base_rotating_pulley":
            ends[0] = numbers(att.find("fixed_location"), f"{path}.fixed_location", 3)
            entry_tag = "cable_entry_vector"
        elif att.tag == "screw_base_rotating_pulley":
            start = numbers(att.find("constant_winch_point"), f"{path}.constant_winch_point", 3)
            v = numbers(att.find("winch_vector"), f"{path}.winch_vector", 3)
            h = numbers(att.find("winch_groove_width"), f"{path}.winch_groove_width", 1)[0]
            D = 2 * numbers(att.find("winch_radius"), f"{path}.winch_radius", 1)[0]
            if np.linalg.norm(v) == 0 or not D > 0:
                raise ModelFileError(f"{path}.winch_vector", v.tolist(), "non-zero, with a"
                                     " winch_radius > 0")
            ends[0] = start + SCREW_OUTLET_START * v  # CASPR: r_A = r_A0 + t v (v as written)
            screw = ScrewDrive(name, Q @ v, float(h / (np.pi * D)), Q @ start)
            notes.note(f"cable {name!r}: CASPR's screw-drive pulley kept fixed at its start"
                       f" (constant_winch_point + {SCREW_OUTLET_START:g} m winch_vector, CASPR's"
                       f" initial outlet pose); CASPR slides it by h/(pi D) = {screw.pitch:.4g}"
                       " m per m of cable wound")
            entry_tag = "cable_pulley_entry_vector"
        else:
            raise ModelFileError(f"{path}.attachments.{att.tag}", None, "attachment,"
                                 " base_rotating_pulley or screw_base_rotating_pulley")
        entry = numbers(att.find(entry_tag), f"{path}.{entry_tag}", 3)
        radius = numbers(att.find("pulley_radius"), f"{path}.pulley_radius", 1)[0]
        if np.linalg.norm(entry) == 0:
            raise ModelFileError(f"{path}.{entry_tag}", entry.tolist(), "non-zero")
        pulley = (-entry / np.linalg.norm(entry), radius)  # the axis points back up the cable
    if set(ends) != {0, 1} or len(items) != 2:
        raise ModelFileError(f"{path}.attachments", sorted(ends),
                             "two attachments, on link 0 (frame) and link 1 (platform)")
    return ends, pulley, screw


def _geometry(c: ET.Element, path: str, name: str, com: np.ndarray, Q: np.ndarray,
              notes: FileNotes, fmin: float, fmax: float, EA: float
              ) -> tuple[Cable, ScrewDrive | None]:
    ends, pulley, screw = _ends(c, path, name, Q, notes)
    b = ends[1] + (com if c.get("attachment_reference") == "com" else 0.0)
    axis, radius = (None, 0.0) if pulley is None else (Q @ pulley[0], pulley[1])
    try:
        return Cable(name, Q @ ends[0], Q @ b, fmin, fmax, EA, radius, axis), screw
    except InvalidInputError as err:
        raise ModelFileError(f"{path}.{err.name.split('.')[-1]}", err.value,
                             err.expected) from err


def _value(props: ET.Element | None, tag: str, path: str) -> float:
    return numbers(props.find(tag) if props is not None else None, f"{path}.{tag}", 1)[0]


def caspr_cable(c: ET.Element, path: str, name: str, com: np.ndarray, Q: np.ndarray,
                EA: float, notes: FileNotes, pose: Pose) -> tuple[Cable, ScrewDrive | None]:
    """One active CASPR cable element as a cdpr cable (and its screw drive, if any).

    Parameters
    ----------
    c, path, name
        The element, its XML path (for errors) and the (unique) cable name.
    com, Q
        Link 1's centre of mass in its frame [m] (``attachment_reference="com"``) and the
        rotation from CASPR's frame to cdpr's.
    EA
        Axial stiffness [N] for an ideal cable (which has none in the file).
    notes
        Where what is not kept is recorded (and warned about).
    pose
        The nominal pose in cdpr's frame (the length of a ``cable_vsd_flexure_linear`` there
        turns its ``K_cable`` [N/m] into an EA).
    """
    if c.tag not in _KNOWN:
        raise ModelFileError(f"{path}.tag", c.tag, f"one of {list(_KNOWN)} (or"
                             " cable_passive_linear_spring, which the importer handles)")
    props = c.find("properties")
    fmin, fmax = _value(props, "force_min", path), _value(props, "force_max", path)
    if c.tag == "cable_linear_spring":
        EA = _value(props, "K", path)  # CASPR's K_cable / l is cdpr's EA / l
    elif c.tag != "cable_ideal":
        EA = _value(props, "K_cable", path)
    cable, screw = _geometry(c, path, name, com, Q, notes, fmin, fmax, EA)
    if c.tag in _VSD_EA + _VSD_PER_M:
        how = "EA = K_cable"
        if c.tag in _VSD_PER_M:  # K_cable [N/m]: the EA with that stiffness at the nominal pose
            length = cable_kinematics(cable.anchor, cable.attachment, pose.position,
                                      pose.rotation, cable.pulley)[1]
            cable = dataclasses.replace(cable, EA=EA * length)
            how = (f"EA = K_cable * l = {cable.EA:g} N (K_cable = {EA:g} N/m is a stiffness;"
                   f" l = {length:g} m at the nominal pose)")
        device = ", ".join(f"{p.tag} = {(p.text or '').strip()}" for p in props
                           if p.tag not in ("K_cable", "force_min", "force_max", "diameter"))
        notes.note(f"cable {name!r}: {c.tag}: the variable-stiffness device in series with the"
                   f" cable ({device}) is not modelled, its tension-dependent stiffness K_vsd is"
                   f" lost: cdpr's stiffness EA / l is the cable's alone, {how}", warn=True)
    return cable, screw


def passive_spring(c: ET.Element, path: str, name: str, com: np.ndarray, Q: np.ndarray,
                   notes: FileNotes) -> PassiveSpring:
    """A ``cable_passive_linear_spring`` as cdpr's :class:`~cdpr.passive.PassiveSpring`.

    CASPR's ``K`` [N/m] is the stiffness, ``l0`` [m] the rest length (``f = K (l - l0)``,
    ``CableModelPassiveLinearSpring.update``); its two ends as a cable's, in cdpr's frame. A
    spring over a rotating pulley or a screw drive is refused (cdpr's springs are straight).
    """
    props = c.find("properties")
    K, l0 = _value(props, "K", path), _value(props, "l0", path)
    geometry, screw = _geometry(c, path, name, com, Q, notes, 0.0, 1.0, 1.0)
    if screw is not None or geometry.pulley_axis is not None:
        raise ModelFileError(f"{path}.attachments", "screw_base_rotating_pulley" if screw else
                             "base_rotating_pulley", "two point attachments for a passive spring"
                             " (cdpr's springs are straight segments)")
    try:
        return PassiveSpring(name, geometry.anchor, geometry.attachment, K, l0)
    except InvalidInputError as err:
        key = {"stiffness": "K", "rest_length": "l0"}.get(err.name.split(".")[-1], "")
        raise ModelFileError(f"{path}.{key}", err.value, err.expected) from err


#: CASPR's passive spring element tag.
PASSIVE = "cable_passive_linear_spring"

#: Poses of the joint range (q_min..q_max, uniform, seed 0) on which the error of keeping a
#: screw-drive pulley fixed is measured.
SCREW_SAMPLES = 64


def _pull(cable: Cable, pose: Pose) -> float:
    """Length [m] of a cable's geometry at a pose."""
    return float(cable_kinematics(cable.anchor, cable.attachment, pose.position, pose.rotation,
                                  cable.pulley)[1])


def spring_notes(robot: Robot, springs: list[PassiveSpring], notes: FileNotes, omitted: bool
                 ) -> None:
    """Record what each passive spring is and its pull at the nominal pose, kept or omitted.

    Each spring's force ``K (l - l0)`` [N] at the nominal pose and the springs' total wrench in
    the motion pattern's rows against EE1's weight's (both [N, N m] about O'), from
    :func:`cdpr.passive_wrench.spring_function` (the expression cdpr's statics use). ``omitted``:
    the springs were left out (each warned about, cdpr's analyses lack their wrench).
    """
    pose = robot.pose
    S = motion_selection(robot.motion_pattern, pose.rotation)
    w, _, f = (np.asarray(v, dtype=float).ravel() for v in spring_function(
        dataclasses.replace(robot, springs=tuple(springs)))(pose.as_vector()))
    what = "omitted" if omitted else "modelled"
    for s, t in zip(springs, f, strict=True):
        notes.note(f"passive spring {s.name!r} {what} ({PASSIVE}: K = {s.stiffness:g} N/m, l0 ="
                   f" {s.rest_length:g} m, anchor {s.anchor.tolist()}, attachment"
                   f" {s.attachment.tolist()}): force K (l - l0) = {t:.6g} N at the nominal pose",
                   warn=omitted)
    g = gravity_wrench(robot.platform.mass, robot.platform.center_of_mass, pose, robot.gravity)
    tail = (": cdpr's analyses of this robot lack it" if omitted else
            ": part of EE1's external wrench in cdpr's analyses")
    notes.note(f"the {what} springs' wrench at the nominal pose is {np.round(S @ w, 6)}"
               f" (norm {np.linalg.norm(S @ w):.6g}) against EE1's weight's"
               f" {np.round(S @ g, 6)} (norm {np.linalg.norm(S @ g):.6g}; {robot.motion_pattern}"
               f" rows, N and N m about O'){tail}", warn=omitted)


def screw_error(robot: Robot, screws: list[ScrewDrive], poses: list[Pose] | None,
                notes: FileNotes) -> None:
    """Measure (and warn about) the length error of keeping screw-drive pulleys fixed.

    CASPR's outlet (``ScrewDriveRotatingPulleyAttachment.ComputeVaryingPulleyPoint``) is at
    ``start + (t0 + pitch dL) v`` (``t0`` = :data:`SCREW_OUTLET_START`, ``v`` the winch vector),
    with ``dL`` the root of ``|c - pitch dL v|^2 = (l0 + dL)^2`` that CASPR keeps (the larger):
    ``c`` from ``start`` to the attachment, ``l0 = |c|`` at the nominal pose. The length over the
    moved pulley is compared with cdpr's fixed one over ``poses`` (the joint range's samples;
    poses where a cable is singular are skipped).
    """
    by_name = {c.name: c for c in robot.cables}
    worst, travel, used = 0.0, 0.0, 0
    for pose in poses or []:
        try:
            rows = []
            for sd in screws:
                cable = by_name[sd.cable]
                B0 = robot.pose.position + robot.pose.rotation @ cable.attachment
                B = pose.position + pose.rotation @ cable.attachment
                l0, c, v, k = float(np.linalg.norm(B0 - sd.start)), B - sd.start, sd.direction, \
                    sd.pitch
                dL = max(np.roots([1 - k**2 * (v @ v), 2 * l0 + 2 * k * (c @ v), l0**2 - c @ c]
                                  ).real)
                moved = dataclasses.replace(cable, anchor=cable.anchor + k * dL * v)
                rows.append((abs(_pull(moved, pose) - _pull(cable, pose)),
                             abs(k * dL) * float(np.linalg.norm(v))))
        except PhysicsError:
            continue
        used += 1
        worst = max([worst, *(r[0] for r in rows)])
        travel = max([travel, *(r[1] for r in rows)])
    where = (f"over {used} poses of the joint range (q_min..q_max), the fixed pulleys' lengths"
             f" differ from CASPR's sliding ones by up to {worst * 1e3:.4g} mm (outlet travel up"
             f" to {travel * 1e3:.4g} mm)" if used else "the joint has no usable q_min..q_max:"
             " the error was not measured (about pitch times the change of length)")
    notes.note(f"screw-drive pulleys of {[s.cable for s in screws]} kept fixed: {where}",
               warn=True)
