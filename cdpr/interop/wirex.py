"""WireX / WireCenter robot files (``.wcrfx``) to and from cdpr robots.

A ``.wcrfx`` file (WireLib's XML, A. Pott, Fraunhofer IPA) lists per ``chain`` the frame point
``base`` (with the pulley ``radius``) and the platform point ``platform``, the platform's mass,
centre of gravity and inertia, one ``cable`` type (Young's modulus ``elasticity`` [Pa], ``radius``
[m], ``minimum_load`` [N]) and winch types with their largest force ``f_max`` [N]. cdpr maps

- ``base`` -> ``anchor``, ``base@radius`` -> ``pulley_radius`` (recorded; the swivel axis is not
  in the file, so the pulley stays a point until an axis is set), ``platform`` -> ``attachment``;
- ``f_max`` of the chain's winch -> ``tension_max``, the cable's ``minimum_load`` ->
  ``tension_min``, ``EA = elasticity * pi * radius^2``;
- ``inertiatensor`` -> inertia (a missing ``Iyy``/``Izz`` takes ``Ixx``'s value), the platform's
  ``centerofgravity`` -> centre of mass.

The file has no pose: the nominal pose is the centroid of the frame points, unrotated. Only the
``3R3T`` motion pattern is imported (cdpr's EE1 has 6 degrees of freedom).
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

__all__ = ["read_wcrfx", "write_wcrfx"]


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


def read_wcrfx(source: str | Path, *, name: str | None = None) -> Robot:
    """A cdpr robot from a WireX ``.wcrfx`` file (path or XML text).

    Raises
    ------
    ModelFileError
        Unreadable XML, another motion pattern than 3R3T, missing chains or values cdpr rejects
        (named by their XML path).
    """
    root = parse_xml(source, "wcrfx", "a WireX .wcrfx file (XML)", ModelFileError)
    robot = root.find("robot")
    if robot is None:
        raise ModelFileError("models.robot", None, "a <robot> element")
    pattern = robot.get("motionpattern", "3R3T")
    if pattern != "3R3T":
        raise ModelFileError("robot@motionpattern", pattern, "3R3T (cdpr's EE1 has 6 DoF)")
    winches = {w.get("name"): w for w in root.findall("winch")}
    cable_el = root.find("cable")
    tmin, EA = 0.0, None
    if cable_el is not None:
        tmin = _float(cable_el, "minimum_load", "cable", 0.0)
        E, r = _float(cable_el, "elasticity", "cable", 0.0), _float(cable_el, "radius", "cable", 0.0)
        EA = E * np.pi * r**2 if E > 0 and r > 0 else None
    cables = []
    chains = robot.findall("./geometry/chain")
    if not chains:
        raise ModelFileError("robot.geometry.chain", None, "at least one chain")
    for k, ch in enumerate(chains):
        path = f"geometry.chain[{k}]"
        base, plat = ch.find("base"), ch.find("platform")
        winch = winches.get(ch.get("winchtype"))
        wc = winch.find("cable") if winch is not None else None
        fmax = _float(wc, "f_max", f"winch[{ch.get('winchtype')}].cable") if wc is not None \
            else 100.0
        kwargs = {"tension_min": tmin, "tension_max": fmax,
                  "pulley_radius": _float(base, "radius", f"{path}.base", 0.0)
                  if base is not None else 0.0}
        if EA is not None:
            kwargs["EA"] = EA
        try:
            cables.append(Cable(ch.get("id") or str(k + 1), _xyz(base, f"{path}.base"),
                                _xyz(plat, f"{path}.platform"), **kwargs))
        except InvalidInputError as err:
            raise ModelFileError(f"{path}.{err.name.split('.')[-1]}", err.value,
                                 err.expected) from err
    pf = robot.find("platform")
    if pf is None:
        raise ModelFileError("robot.platform", None, "a <platform> element")
    mass = _float(pf, "mass", "platform")
    it = pf.find("inertiatensor")
    I = np.zeros((3, 3))
    if it is not None:
        ixx = _float(it, "Ixx", "platform.inertiatensor", 0.0)
        I = np.diag([ixx, _float(it, "Iyy", "platform.inertiatensor", ixx),
                     _float(it, "Izz", "platform.inertiatensor", ixx)])
    cog = pf.find("centerofgravity")
    com = _xyz(cog, "platform.centerofgravity") if cog is not None else np.zeros(3)
    centre = np.mean([c.anchor for c in cables], axis=0)
    return Robot(name or robot.get("name") or "wirex", tuple(cables),
                 Platform(mass, com, I, Pose.from_euler(centre)),
                 source="imported from a WireX .wcrfx file; pose: centroid of the frame points"
                 " (the file has none); pulley radii recorded without a swivel axis")


def write_wcrfx(robot: Robot) -> str:
    """The ``.wcrfx`` text of a robot (one winch type per cable for its ``f_max``).

    WireX has one cable type: its ``minimum_load`` is the smallest ``tension_min`` and its
    elasticity gives the first cable's EA with a 1 mm radius. The pose is not written.

    Raises
    ------
    InvalidInputError
        If the robot has compliant actuators, or cables with different EA or ``tension_min``
        (the format has one cable type).
    """
    if robot.actuators:
        raise InvalidInputError("robot.actuators", [a.name for a in robot.actuators],
                                "none: WireX cannot describe a compliant actuator")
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
        f'        <base {xyz(c.anchor)} {eye} radius="{c.pulley_radius!r}" />\n'
        f'        <platform {xyz(c.attachment)} {eye} />\n      </chain>\n'
        for k, c in enumerate(robot.cables))
    winches = "".join(f'  <winch name="cdpr-{k}">\n    <cable nr_cables="1" f_max='
                      f'"{c.tension_max!r}" />\n  </winch>\n' for k, c in enumerate(robot.cables))
    r = 1e-3
    E = robot.cables[0].EA / (np.pi * r**2)
    I = robot.platform.inertia
    return (f'<models version="0.31">\n  <robot name="{_esc(robot.name)}" motionpattern="3R3T">\n'
            f"    <geometry>\n{chains}    </geometry>\n"
            f'    <platform mass="{robot.platform.mass!r}">\n'
            f'      <inertiatensor Ixx="{float(I[0, 0])!r}" Iyy="{float(I[1, 1])!r}"'
            f' Izz="{float(I[2, 2])!r}" />\n'
            f"      <centerofgravity {xyz(robot.platform.center_of_mass)} />\n"
            f"    </platform>\n  </robot>\n"
            f'  <cable name="cdpr" elasticity="{float(E)!r}" radius="{r!r}" minimum_load='
            f'"{tmins.pop()!r}" />\n{winches}</models>\n')


def _esc(s: str) -> str:
    return s.replace("&", "&amp;").replace('"', "&quot;").replace("<", "&lt;")
