"""The cdpr model file: a TOML description of a robot, its loader, validator and writer.

The format (SI units throughout) is described key by key in ``docs/model-file.md``, generated
from :data:`cdpr.io.schema.SCHEMA`, the schema this loader checks against. In short: top-level
``name`` (required), ``description``, ``source``, ``gravity``; a ``[platform]`` table (EE1: ``mass``
and ``position`` required); any number of ``[[cables]]`` (``name``, ``anchor``, ``attachment``
required; tension bounds, EA and pulley radius have stated defaults); any number of
``[[actuators]]`` (every physical parameter required; only ``rod_axis`` and ``pulley_radius`` have
defaults); optional ``[[springs]]`` (passive springs: ``name``, ``anchor``, ``attachment``,
``stiffness``, ``rest_length``, all required) and ``[[obstacles]]`` (``kind`` = box, sphere or
mesh, and that kind's keys).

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

from cdpr.cable import Cable
from cdpr.checks import OMIT_DEFAULT
from cdpr.errors import InvalidInputError, ModelFileError
from cdpr.io.schema import OBSTACLE_KEYS, allowed_keys, required_keys
from cdpr.io.text import decode
from cdpr.obstacles import OBSTACLE_KINDS
from cdpr.passive import PassiveSpring
from cdpr.pose import Pose
from cdpr.robot import CompliantActuator, Platform, Robot

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["dumps", "load", "loads", "robot_from_dict", "robot_to_dict", "save"]

_TOP = allowed_keys("")
_PLATFORM = allowed_keys("platform")
_CABLE = allowed_keys("cables")
_ACTUATOR = allowed_keys("actuators")
_CABLE_REQUIRED = required_keys("cables")
_ACTUATOR_REQUIRED = required_keys("actuators")
_OBSTACLE = allowed_keys("obstacles")
_SPRING = allowed_keys("springs")


#: Where a reader finds the model file's keys, with or without the repository.
_REFERENCE = ("`cdpr help model-file` or"
              " https://github.com/cdpr-dev/cdpr/blob/main/docs/model-file.md")


def _check_keys(path: str, table: Any, allowed: set[str], required: set[str]) -> None:
    if not isinstance(table, dict):
        raise ModelFileError(path or "<file>", table, "a table")
    prefix = f"{path}." if path else ""
    for key in table:
        if key not in allowed:
            raise ModelFileError(f"{prefix}{key}", table[key], f"no such key; allowed: {sorted(allowed)}")
    missing = sorted(k for k in required if k not in table)
    if len(missing) == 1:
        raise ModelFileError(f"{prefix}{missing[0]}", None, "this key (it is missing; it has no"
                             f" default, see {_REFERENCE})")
    if missing:
        raise ModelFileError(path or "<file>", f"missing keys {missing}",
                             f"the required keys {missing} (they have no default, see"
                             f" {_REFERENCE})")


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
    _check_keys("", data, _TOP, required_keys(""))
    pf = data["platform"]
    _check_keys("platform", pf, _PLATFORM, required_keys("platform"))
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
        rows = kwargs.get("spring_curve")
        if rows is not None and (not isinstance(rows, list)
                                 or not all(isinstance(r, list) and len(r) == 2 for r in rows)):
            raise ModelFileError(f"actuators[{i}].spring_curve", rows,
                                 "an array of [extension, force] pairs [m, N]")
        actuators.append(_build(f"actuators[{i}]", CompliantActuator, kwargs))
    springs = [_build(f"springs[{i}]", PassiveSpring, dict(t))
               for i, t in _tables(data, "springs", _SPRING, required_keys("springs"))]
    obstacles = [_obstacle(f"obstacles[{i}]", o)
                 for i, o in _tables(data, "obstacles", _OBSTACLE, required_keys("obstacles"))]
    for key in ("description", "source", "motion_pattern"):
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
            motion_pattern=data.get("motion_pattern", "3R3T"),
            obstacles=tuple(obstacles),
            springs=tuple(springs),
        )
    except InvalidInputError as err:
        raise ModelFileError(err.name, err.value, err.expected) from err


def _obstacle(path: str, table: dict[str, Any]) -> Any:
    """One ``[[obstacles]]`` table: its kind's keys checked, the obstacle built."""
    kind = table["kind"]
    if not isinstance(kind, str) or kind not in OBSTACLE_KEYS:
        raise ModelFileError(f"{path}.kind", kind, f"one of {sorted(OBSTACLE_KEYS)}")
    required, optional = OBSTACLE_KEYS[kind]
    _check_keys(path, table, required | optional | {"kind"}, set(required))
    return _build(path, OBSTACLE_KINDS[kind], {k: v for k, v in table.items() if k != "kind"})


def loads(text: str) -> Robot:
    """Parse and validate a model from TOML text.

    Raises
    ------
    ModelFileError
        If the text is not valid TOML or not a valid model.
    """
    if text.startswith("\ufeff"):  # a UTF-8 byte-order mark decoded as text
        text = text[1:]
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ModelFileError("<file>", str(err), "valid TOML") from err
    return robot_from_dict(data)


def load(path: str | Path) -> Robot:
    """Load and validate a model file.

    The file is UTF-8 (TOML's encoding), with or without a byte-order mark.

    Raises
    ------
    ModelFileError
        If the file is missing, not UTF-8 (naming the byte offset), not TOML, or not a valid
        model.
    """
    try:
        data = Path(path).read_bytes()
    except OSError as err:
        raise ModelFileError("path", str(path), "a readable model file") from err
    return loads(decode(data, str(path), ModelFileError, "a model file (TOML)"))


def robot_to_dict(robot: Robot) -> dict[str, Any]:
    """The model file content of a robot (plain Python types; inverse of :func:`robot_from_dict`)."""
    pf = robot.platform
    out: dict[str, Any] = {"name": robot.name}
    if robot.description:
        out["description"] = robot.description
    if robot.source:
        out["source"] = robot.source
    if robot.motion_pattern != "3R3T":
        out["motion_pattern"] = robot.motion_pattern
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
    if robot.springs:  # none: no key (a model without springs writes what it did before)
        out["springs"] = [_as_plain(s) for s in robot.springs]
    if robot.obstacles:  # none: no key, so a model without obstacles writes what it did before
        out["obstacles"] = [{"kind": o.kind, **{k: v for k, v in _as_plain(o).items()
                                                if not (k == "name" and v == "")}}
                            for o in robot.obstacles]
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
        if f.metadata.get(OMIT_DEFAULT) and v == f.default:  # a later field at its default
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
    if isinstance(v, (int, np.integer)):  # indices (a mesh's triangles); quantities are floats
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        f = float(v)
        if not math.isfinite(f):
            raise ModelFileError("value", v, "a finite number")
        return repr(f)
    if isinstance(v, str):
        return _toml_string(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise ModelFileError("value", v, "a number, string or list")


def _toml_string(v: str) -> str:
    """A TOML basic string: backslash, quote, control characters and DEL escaped."""
    out = []
    for ch in v:
        code = ord(ch)
        if 0xD800 <= code <= 0xDFFF:
            raise ModelFileError("string", v, "text without lone surrogate code points (not"
                                 " representable in TOML or UTF-8)")
        if ch == "\\":
            out.append("\\\\")
        elif ch == '"':
            out.append('\\"')
        elif code < 0x20 or code == 0x7F:
            out.append(f"\\u{code:04X}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def dumps(robot: Robot) -> str:
    """TOML text of a robot; ``loads(dumps(r)) == r`` up to the rotation's round-off."""
    d = robot_to_dict(robot)
    lines = []
    for key in ("name", "description", "source", "motion_pattern", "gravity"):
        if key in d:
            lines.append(f"{key} = {_toml_value(d[key])}")
    lines += ["", "[platform]"]
    lines += [f"{k} = {_toml_value(v)}" for k, v in d["platform"].items()]
    for table in ("cables", "actuators", "springs", "obstacles"):
        for item in d.get(table, []):
            lines += ["", f"[[{table}]]"]
            lines += [f"{k} = {_toml_value(v)}" for k, v in item.items()]
    return "\n".join(lines) + "\n"


def save(robot: Robot, path: str | Path) -> Path:
    """Write a robot to a model file and return its path."""
    p = Path(path)
    p.write_text(dumps(robot), encoding="utf-8")
    return p
