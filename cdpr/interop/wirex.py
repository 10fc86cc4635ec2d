"""WireX / WireCenter robot files (``.wcrfx``) to and from cdpr robots.

A ``.wcrfx`` file (WireLib's XML, A. Pott, Fraunhofer IPA) lists per ``chain`` the frame point
``base`` (with the pulley ``radius``) and the platform point ``platform``, the platform's mass,
centre of gravity and inertia, one ``cable`` type (Young's modulus ``elasticity`` [Pa], ``radius``
[m], ``minimum_load`` [N]) and winch types with their largest force ``f_max`` [N]. cdpr maps

- ``base`` -> ``anchor``, ``base@radius`` -> ``pulley_radius`` with the swivel axis
  ``pulley_axis`` = minus the z column ``(a13, a23, a33)`` of the base's rotation matrix
  (WireLib's ``doInverseKinematicsPulley``: the pulley turns about that column, which points
  away from the winch; a base without a matrix has the identity), ``platform`` -> ``attachment``;
- ``f_max`` of the chain's winch -> ``tension_max``, the cable's ``minimum_load`` ->
  ``tension_min``, ``EA = elasticity * pi * radius^2``;
- ``inertiatensor`` -> inertia, the platform's ``centerofgravity`` -> centre of mass;
- ``robot@motionpattern`` (``1T`` ... ``3R3T``, WireLib's names) -> ``motion_pattern``;
- duplicate chain ids -> renamed by :func:`cdpr.interop.common.unique_names`.

Values the file lacks (elasticity, a chain's winch, ``minimum_load``, ``Iyy``/``Izz`` (then
``Ixx``'s value), the centre of gravity) are the caller's (``EA=``, ``tension_max=``) or cdpr's
defaults, each with an :class:`~cdpr.interop.common.ImportDefaultWarning` and an entry in
``source``. WireLib's files have no pose: the nominal pose is ``pose=``, else the file's
``cdpr_pose`` (written by :func:`write_wcrfx`), else the centroid of the frame
points, unrotated, if it is wrench-feasible, else the largest capacity margin on the vertical
below it (:func:`~cdpr.interop.common.feasible_vertical_pose`), reported in a warning and in
``source``.
"""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from cdpr.cable import Cable
from cdpr.errors import InvalidInputError, ModelFileError
from cdpr.interop.common import DEFAULT_EA, FileNotes, feasible_vertical_pose, unique_names
from cdpr.io.text import parse_xml
from cdpr.pose import Pose
from cdpr.robot import Platform, Robot

__all__ = ["DEFAULT_TENSION_MAX", "read_wcrfx", "write_wcrfx"]

#: WireLib's motion patterns (``CRobotData::MotionPatternType``): cdpr's, without ``3R``.
WIREX_PATTERNS = ("1T", "2T", "3T", "1R2T", "2R3T", "3R3T")

#: ``tension_max`` [N] of a chain whose winch type the file does not define (with a warning).
DEFAULT_TENSION_MAX = 100.0


def _float(el: ET.Element, key: str, path: str, default: float | None = None) -> float:
    raw = el.get(key)
    if raw is None:
        if default is None:
            raise ModelFileError(f"{path}@{key}", None, "this attribute (it is missing)")
        return default
    try:
        v = float(raw)
    except ValueError as err:
        raise ModelFileError(f"{path}@{key}", raw, "a number") from err
    if not np.isfinite(v):
        raise ModelFileError(f"{path}@{key}", raw, "a finite number")
    return v


def _xyz(el: ET.Element | None, path: str) -> np.ndarray:
    if el is None:
        raise ModelFileError(path, None, "this element (it is missing)")
    return np.array([_float(el, k, path) for k in "xyz"])


def read_wcrfx(source: str | Path, *, name: str | None = None, EA: float | None = None,
               tension_max: float | None = None, pose: Pose | None = None) -> Robot:
    """A cdpr robot from a WireX ``.wcrfx`` file (path or XML text).

    Parameters
    ----------
    source
        The file (or its text).
    name
        Model name (default: the file's).
    EA
        Axial stiffness [N] when the file's cable type has no elasticity (ignored otherwise);
        without it cdpr's default is used, with an :class:`ImportDefaultWarning`.
    tension_max
        Largest tension [N] of chains whose winch type the file does not define; without it
        100 N, with a warning.
    pose
        Nominal pose (the file has none; default: see the module's docstring).

    Raises
    ------
    ModelFileError
        Unreadable XML, an unknown motion pattern, missing chains, a base matrix that is not a
        rotation or values cdpr rejects (named by their XML path).
    """
    root = parse_xml(source, "wcrfx", "a WireX .wcrfx file (XML)", ModelFileError)
    robot = root.find("robot")
    if robot is None:
        raise ModelFileError("models.robot", None, "a <robot> element")
    label = name or robot.get("name") or "wirex"
    notes = FileNotes(f"WireX file {label!r}")
    pattern = robot.get("motionpattern")
    if pattern is None:
        pattern = "3R3T"
        notes.note("motion pattern: 3R3T (WireX's own default: the file names none)")
    if pattern not in WIREX_PATTERNS:
        raise ModelFileError("robot@motionpattern", pattern, f"one of {list(WIREX_PATTERNS)}"
                             " (WireLib's motion patterns)")
    chains = robot.findall("./geometry/chain")
    if not chains:
        raise ModelFileError("robot.geometry.chain", None, "at least one chain")
    tmin, EA_file = _cable_type(root.find("cable"), EA, notes)
    winches = {w.get("name"): w for w in root.findall("winch")}
    names = unique_names([ch.get("id") or str(k + 1) for k, ch in enumerate(chains)], notes)
    cables, unmatched = [], []
    for k, ch in enumerate(chains):
        path = f"geometry.chain[{k}]"
        base, plat = ch.find("base"), ch.find("platform")
        wc = winches[ch.get("winchtype")].find("cable") if ch.get("winchtype") in winches \
            else None
        if wc is not None:
            fmax = _float(wc, "f_max", f"winch[{ch.get('winchtype')}].cable")
        else:
            unmatched.append(names[k])
            fmax = DEFAULT_TENSION_MAX if tension_max is None else float(tension_max)
        radius = _float(base, "radius", f"{path}.base", 0.0) if base is not None else 0.0
        axis = _swivel_axis(base, path) if radius > 0 else None
        try:
            cables.append(Cable(names[k], _xyz(base, f"{path}.base"),
                                _xyz(plat, f"{path}.platform"), tmin, fmax, EA_file,
                                radius, axis))
        except InvalidInputError as err:
            raise ModelFileError(f"{path}.{err.name.split('.')[-1]}", err.value,
                                 err.expected) from err
    if unmatched:
        why = "no winch type of the file matches chains " + ", ".join(unmatched) + " (the" \
            " file's winches: " + (", ".join(f"{n!r} f_max {w.find('cable').get('f_max')} N"
                                             for n, w in winches.items()
                                             if w.find("cable") is not None) or "none") + ")"
        if tension_max is None:
            notes.default("tension_max", f"{DEFAULT_TENSION_MAX:g} N", why)
        else:
            notes.note(f"tension_max: {float(tension_max):g} N given by the user ({why})")
    mass, com, I = _platform(robot.find("platform"), notes)
    centre = np.mean([c.anchor for c in cables], axis=0)
    out = Robot(label, tuple(cables), Platform(mass, com, I, pose or Pose.from_euler(centre)),
                motion_pattern=pattern)
    stored = robot.find("cdpr_pose")
    if pose is not None:
        notes.note("pose: given by the user")
    elif stored is not None:  # written by write_wcrfx (WireLib ignores the element)
        out = out.with_pose(Pose(_xyz(stored, "robot.cdpr_pose"), _rotation(stored,
                                                                        "robot.cdpr_pose")))
        notes.note("pose: the file's cdpr_pose")
    else:
        found, margin, moved = feasible_vertical_pose(out)
        if moved:
            notes.note(f"pose: {_fmt(found.position)} m, the largest capacity margin ({margin:.4g}"
                       " N) on the vertical below the frame points' centroid (the file has no"
                       " pose and the centroid is wrench-infeasible)", warn=True)
            out = out.with_pose(found)
        elif margin >= 0:
            notes.note("pose: centroid of the frame points (the file has none; wrench-feasible)")
        else:
            notes.note("pose: centroid of the frame points (the file has none); it is"
                       " wrench-infeasible and so is every pose on the vertical below it",
                       warn=True)
    return dataclasses.replace(out, source=notes.source("imported from a WireX .wcrfx file"))


def _fmt(v: np.ndarray) -> str:
    return "(" + ", ".join(f"{float(x):.6g}" for x in v) + ")"


def _rotation(el: ET.Element, path: str) -> np.ndarray:
    """The rotation matrix of an element's a11..a33 (the identity when it has none)."""
    keys = [f"a{i}{j}" for j in (1, 2, 3) for i in (1, 2, 3)]
    if all(el.get(k) is None for k in keys):
        return np.eye(3)  # WireLib's frames are the identity by default
    A = np.array([_float(el, k, path) for k in keys]).reshape(3, 3).T
    if np.abs(A.T @ A - np.eye(3)).max() > 1e-6 or np.linalg.det(A) <= 0:
        raise ModelFileError(f"{path}@a11..a33", A.round(6).tolist(), "a rotation matrix")
    return A


def _swivel_axis(base: ET.Element, path: str) -> np.ndarray:
    """The pulley's swivel axis: minus the z column (a13, a23, a33) of the base's rotation.

    WireLib's pulley turns about that column, which points away from where the cable comes from
    (its winch); cdpr's ``pulley_axis`` points towards it.
    """
    z = _rotation(base, f"{path}.base")[:, 2]
    return -z / np.linalg.norm(z)


def _cable_type(el: ET.Element | None, EA: float | None,
                notes: FileNotes) -> tuple[float, float]:
    """``tension_min`` and EA [N] from the file's ``<cable>`` (or the caller's/cdpr's EA)."""
    tmin, E, r = 0.0, 0.0, 0.0
    if el is None or el.get("minimum_load") is None:
        notes.default("tension_min", "0 N", "the file's <cable> has no minimum_load")
    if el is not None:
        tmin = _float(el, "minimum_load", "cable", 0.0)
        E, r = _float(el, "elasticity", "cable", 0.0), _float(el, "radius", "cable", 0.0)
    if E > 0 and r > 0:
        return tmin, E * np.pi * r**2
    if EA is not None:
        notes.note(f"EA: {float(EA):g} N given by the user (the file has no elasticity)")
        return tmin, float(EA)
    notes.default("EA", f"{DEFAULT_EA:g} N", "the file's <cable> has no elasticity and radius")
    return tmin, DEFAULT_EA


def _platform(pf: ET.Element | None, notes: FileNotes) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass [kg], centre of mass [m] and inertia [kg m^2] of the file's ``<platform>``."""
    if pf is None:
        raise ModelFileError("robot.platform", None, "a <platform> element")
    mass = _float(pf, "mass", "platform")
    it = pf.find("inertiatensor")
    I = np.zeros((3, 3))
    if it is None:
        notes.default("inertia", "0 kg m^2", "the file's platform has no inertiatensor")
    else:
        ixx = _float(it, "Ixx", "platform.inertiatensor", 0.0)
        missing = [k for k in ("Ixx", "Iyy", "Izz") if it.get(k) is None]
        if missing:
            notes.default("inertia " + "/".join(missing), f"Ixx = {ixx:g} kg m^2",
                          "the file's inertiatensor gives only Ixx")
        I = np.diag([ixx, _float(it, "Iyy", "platform.inertiatensor", ixx),
                     _float(it, "Izz", "platform.inertiatensor", ixx)])
    cog = pf.find("centerofgravity")
    if cog is None:
        notes.default("center_of_mass", "(0, 0, 0) m", "the file's platform has no"
                      " centerofgravity")
    com = _xyz(cog, "platform.centerofgravity") if cog is not None else np.zeros(3)
    return mass, com, I


def write_wcrfx(robot: Robot) -> str:
    """The ``.wcrfx`` text of a robot (one winch type per cable for its ``f_max``).

    WireX has one cable type: its ``minimum_load`` is the smallest ``tension_min`` and its
    elasticity gives the first cable's EA with a 1 mm radius. Pulleys are written as the radius
    and a base rotation whose z column is ``-pulley_axis``, the motion pattern as
    ``motionpattern``, the nominal pose as a ``cdpr_pose`` element (WireLib has no pose and
    ignores it; :func:`read_wcrfx` reads it back).

    Raises
    ------
    InvalidInputError
        If the robot has compliant actuators or passive springs, cables with different EA or
        ``tension_min`` (the format has one cable type), or a motion pattern WireLib does not
        have (``3R``).
    """
    if robot.actuators:
        raise InvalidInputError("robot.actuators", [a.name for a in robot.actuators],
                                "none: WireX cannot describe a compliant actuator")
    if robot.springs:
        raise InvalidInputError("robot.springs", [s.name for s in robot.springs],
                                "none: WireX's format has no passive spring (write_caspr keeps"
                                " them)")
    if robot.motion_pattern not in WIREX_PATTERNS:
        raise InvalidInputError("robot.motion_pattern", robot.motion_pattern,
                                f"one of {list(WIREX_PATTERNS)} (WireLib's motion patterns)")
    EAs = {c.EA for c in robot.cables}
    tmins = {c.tension_min for c in robot.cables}
    if len(EAs) > 1 or len(tmins) > 1:
        raise InvalidInputError("robot.cables", sorted(EAs | tmins),
                                "one EA and one tension_min for every cable (one cable type)")
    eye = " ".join(f'a{i}{j}="{1.0 if i == j else 0.0!r}"' for j in (1, 2, 3) for i in (1, 2, 3))

    def xyz(v: np.ndarray) -> str:
        return " ".join(f'{k}="{float(x)!r}"' for k, x in zip("xyz", v, strict=True))

    chains = "".join(
        f'      <chain id="{_esc(c.name)}" winchtype="cdpr-{k}">\n'
        f'        <base {xyz(c.anchor)} {_frame(c.pulley_axis)} radius="{c.pulley_radius!r}" />\n'
        f'        <platform {xyz(c.attachment)} {eye} />\n      </chain>\n'
        for k, c in enumerate(robot.cables))
    winches = "".join(f'  <winch name="cdpr-{k}">\n    <cable nr_cables="1" f_max='
                      f'"{c.tension_max!r}" />\n  </winch>\n' for k, c in enumerate(robot.cables))
    r = 1e-3
    E = robot.cables[0].EA / (np.pi * r**2)
    I = robot.platform.inertia
    return (f'<models version="0.31">\n  <robot name="{_esc(robot.name)}"'
            f' motionpattern="{robot.motion_pattern}">\n'
            f"    <geometry>\n{chains}    </geometry>\n"
            f'    <platform mass="{robot.platform.mass!r}">\n'
            f'      <inertiatensor Ixx="{float(I[0, 0])!r}" Iyy="{float(I[1, 1])!r}"'
            f' Izz="{float(I[2, 2])!r}" />\n'
            f"      <centerofgravity {xyz(robot.platform.center_of_mass)} />\n"
            f"    </platform>\n    <cdpr_pose {xyz(robot.pose.position)}"
            f" {_matrix(robot.pose.rotation)} />\n  </robot>\n"
            f'  <cable name="cdpr" elasticity="{float(E)!r}" radius="{r!r}" minimum_load='
            f'"{tmins.pop()!r}" />\n{winches}</models>\n')


def _frame(axis: np.ndarray | None) -> str:
    """Attributes a11..a33 of a base rotation whose z column is ``-axis`` (WireLib's pulley)."""
    if axis is None:
        A = np.eye(3)
    else:
        z = -np.asarray(axis, dtype=float)
        x = np.cross([0.0, 1.0, 0.0] if abs(z[1]) < 0.9 else [1.0, 0.0, 0.0], z)
        x /= np.linalg.norm(x)
        A = np.column_stack([x, np.cross(z, x), z])
    return _matrix(A)


def _matrix(A: np.ndarray) -> str:
    return " ".join(f'a{i + 1}{j + 1}="{float(A[i, j])!r}"' for j in range(3) for i in range(3))


def _esc(s: str) -> str:
    return s.replace("&", "&amp;").replace('"', "&quot;").replace("<", "&lt;")
