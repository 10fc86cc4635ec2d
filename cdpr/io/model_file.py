"""The cdpr model file: a TOML description of a robot, its loader, validator and writer.

Format (SI units throughout; every key below is required unless a default is given)::

    name = "sensors2018"                 # string
    description = "..."                  # optional string
    source = "..."                       # optional string
    gravity = [0.0, 0.0, -9.81]          # optional [m/s^2], default shown

    [platform]                           # EE1
    mass = 0.4                           # [kg]
    center_of_mass = [0.0, 0.0, -0.03]   # in {M} [m], default [0, 0, 0]
    inertia = [1e-3, 1e-3, 1e-3]         # principal moments or 3 x 3 [kg m^2], default zeros
    position = [0.355, 0.447, 0.622]     # O' in {F} [m]
    euler = [0.0, 0.0, 0.0]              # (rx, ry, rz) [rad], R = Rx Ry Rz; or
    # quaternion = [1.0, 0.0, 0.0, 0.0]  # (w, x, y, z) instead of euler

    [[cables]]                           # any number of ordinary cables
    name = "c1"
    anchor = [0.0, 0.0, 1.0]             # exit point in {F} [m]
    attachment = [-0.05, -0.05, 0.0]     # on EE1 in {M} [m]
    tension_min = 1.0                    # [N], default 1
    tension_max = 95.0                   # [N], default 100
    EA = 1102.7                          # [N], default 1102.7 (0.6 mm nylon)
    pulley_radius = 0.0025               # [m], default 0
    pulley_axis = [0.0, 0.0, 1.0]        # optional swivel axis in {F}: models the pulley

    [[actuators]]                        # compliant actuators, fields of cdpr.CompliantActuator
    name = "compliant"
    B = [0.023, 0.953, 0.902]            # {F} [m]
    A = [-0.045, -0.07, -0.047]          # {M} [m]
    E = [0.0, -0.03, -0.03]              # {M} [m]
    rod_axis = [0.0, 0.0, -1.0]          # {M}, default shown
    rod_length = 0.26                    # [m]
    ...                                  # mass_EE2, mass_C, EA_B, EA_D, lD0, kA, lA0,
                                         # spring_range, F_enc, tension_max, pulley_radius

Loading rejects unknown keys, missing keys, wrong types and lengths, NaN and out-of-range values
with a :class:`~cdpr.errors.ModelFileError` naming the dotted field path (``cables[2].tension_min``).
"""

from __future__ import annotations

import dataclasses
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from cdpr.errors import InvalidInputError, ModelFileError
from cdpr.pose import Pose
from cdpr.robot import Cable, CompliantActuator, Platform, Robot

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["dumps", "load", "loads", "robot_from_dict", "robot_to_dict", "save"]

_TOP = {"name", "description", "source", "gravity", "platform", "cables", "actuators"}
_PLATFORM = {"mass", "center_of_mass", "inertia", "position", "euler", "quaternion"}
_CABLE = {f.name for f in dataclasses.fields(Cable)}
_ACTUATOR = {f.name for f in dataclasses.fields(CompliantActuator)}
_CABLE_REQUIRED = {"name", "anchor", "attachment"}
_ACTUATOR_REQUIRED = {"name", "B", "A", "E"}


def _check_keys(path: str, table: Any, allowed: set[str], required: set[str]) -> None:
    if not isinstance(table, dict):
        raise ModelFileError(path or "<file>", table, "a table")
    prefix = f"{path}." if path else ""
    for key in table:
        if key not in allowed:
            raise ModelFileError(f"{prefix}{key}", table[key], f"no such key; allowed: {sorted(allowed)}")
    for key in sorted(required):
        if key not in table:
            raise ModelFileError(f"{prefix}{key}", None, "this key (it is missing)")


def _tables(data: dict[str, Any], key: str, allowed: set[str], required: set[str]
            ) -> list[tuple[int, dict[str, Any]]]:
    """The ``[[key]]`` array of tables of a model file, each table's keys checked."""
    raw = data.get(key, [])
    if not isinstance(raw, list):
        raise ModelFileError(key, raw, f"an array of tables [[{key}]]")
    for i, table in enumerate(raw):
        _check_keys(f"{key}[{i}]", table, allowed, required)
    return list(enumerate(raw))


def _build(path: str, cls: type, kwargs: dict[str, Any]) -> Any:
    """Construct a model object, re-raising its validation error with the file path."""
    try:
        return cls(**kwargs)
    except InvalidInputError as err:
        field = err.name.split(".")[-1]
        raise ModelFileError(f"{path}.{field}", err.value, err.expected) from err


def robot_from_dict(data: dict[str, Any]) -> Robot:
    """Build and validate a :class:`~cdpr.robot.Robot` from a parsed model file.

    Raises
    ------
    ModelFileError
        For a missing or unknown key, a wrong type, length or value, or duplicate names.
    """
    _check_keys("", data, _TOP, {"name", "platform"})
    pf = data["platform"]
    _check_keys("platform", pf, _PLATFORM, {"mass", "position"})
    if "euler" in pf and "quaternion" in pf:
        raise ModelFileError("platform.quaternion", pf["quaternion"], "either euler or quaternion")
    try:
        if "quaternion" in pf:
            pose = Pose.from_quaternion(pf["position"], pf["quaternion"])
        else:
            pose = Pose.from_euler(pf["position"], pf.get("euler", [0.0, 0.0, 0.0]))
    except InvalidInputError as err:
        key = {"angles": "euler"}.get(err.name, err.name.split(".")[-1])
        raise ModelFileError(f"platform.{key}", err.value, err.expected) from err
    platform = _build(
        "platform",
        Platform,
        {
            "mass": pf["mass"],
            "center_of_mass": pf.get("center_of_mass", [0.0, 0.0, 0.0]),
            "inertia": pf.get("inertia", [0.0, 0.0, 0.0]),
            "pose": pose,
        },
    )
    cables = [_build(f"cables[{i}]", Cable, dict(c))
              for i, c in _tables(data, "cables", _CABLE, _CABLE_REQUIRED)]
    actuators = []
    for i, a in _tables(data, "actuators", _ACTUATOR, _ACTUATOR_REQUIRED):
        kwargs = dict(a)
        if "spring_range" in kwargs:
            rng = kwargs["spring_range"]
            if not isinstance(rng, list) or len(rng) != 2:
                raise ModelFileError(f"actuators[{i}].spring_range", rng, "two numbers [m]")
            kwargs["spring_range"] = tuple(rng)
        actuators.append(_build(f"actuators[{i}]", CompliantActuator, kwargs))
    for key in ("description", "source"):
        if key in data and not isinstance(data[key], str):
            raise ModelFileError(key, data[key], "a string")
    try:
        return Robot(
            name=data["name"],
            cables=tuple(cables),
            platform=platform,
            actuators=tuple(actuators),
            gravity=data.get("gravity", [0.0, 0.0, -9.81]),
            description=data.get("description", ""),
            source=data.get("source", ""),
        )
    except InvalidInputError as err:
        raise ModelFileError(err.name, err.value, err.expected) from err


def loads(text: str) -> Robot:
    """Parse and validate a model from TOML text.

    Raises
    ------
    ModelFileError
        If the text is not valid TOML or not a valid model.
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ModelFileError("<file>", str(err), "valid TOML") from err
    return robot_from_dict(data)


def load(path: str | Path) -> Robot:
    """Load and validate a model file.

    Raises
    ------
    ModelFileError
        If the file is missing, not TOML, or not a valid model.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as err:
        raise ModelFileError("path", str(path), "a readable model file") from err
    return loads(text)


def robot_to_dict(robot: Robot) -> dict[str, Any]:
    """The model file content of a robot (plain Python types; inverse of :func:`robot_from_dict`)."""
    pf = robot.platform
    out: dict[str, Any] = {"name": robot.name}
    if robot.description:
        out["description"] = robot.description
    if robot.source:
        out["source"] = robot.source
    out["gravity"] = robot.gravity.tolist()
    out["platform"] = {
        "mass": pf.mass,
        "center_of_mass": pf.center_of_mass.tolist(),
        "inertia": pf.inertia.tolist(),
        "position": pf.pose.position.tolist(),
        "quaternion": _quaternion(pf.pose.rotation),
    }
    out["cables"] = [_as_plain(c) for c in robot.cables]
    out["actuators"] = [_as_plain(a) for a in robot.actuators]
    return out


def _quaternion(R: np.ndarray) -> list[float]:
    from cdpr.rotations import matrix_to_quaternion

    return matrix_to_quaternion(R).tolist()


def _as_plain(obj: Any) -> dict[str, Any]:
    out = {}
    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name)
        if v is None:  # an optional field left unset (pulley_axis): no key
            continue
        if isinstance(v, np.ndarray):
            v = v.tolist()
        elif isinstance(v, tuple):
            v = list(v)
        out[f.name] = v
    return out


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        f = float(v)
        if not math.isfinite(f):
            raise ModelFileError("value", v, "a finite number")
        return repr(f)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise ModelFileError("value", v, "a number, string or list")


def dumps(robot: Robot) -> str:
    """TOML text of a robot; ``loads(dumps(r)) == r`` up to the rotation's round-off."""
    d = robot_to_dict(robot)
    lines = []
    for key in ("name", "description", "source", "gravity"):
        if key in d:
            lines.append(f"{key} = {_toml_value(d[key])}")
    lines += ["", "[platform]"]
    lines += [f"{k} = {_toml_value(v)}" for k, v in d["platform"].items()]
    for table in ("cables", "actuators"):
        for item in d[table]:
            lines += ["", f"[[{table}]]"]
            lines += [f"{k} = {_toml_value(v)}" for k, v in item.items()]
    return "\n".join(lines) + "\n"


def save(robot: Robot, path: str | Path) -> Path:
    """Write a robot to a model file and return its path."""
    p = Path(path)
    p.write_text(dumps(robot), encoding="utf-8")
    return p
