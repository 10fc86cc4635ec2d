"""The model file's schema: every table and key, its type, unit, default or requirement, range.

:data:`SCHEMA` is the single source of the model file's keys: :mod:`cdpr.io.model_file` takes its
allowed and required keys from it, and :func:`reference_markdown` renders it as the key reference
``docs/model-file.md`` (regenerate with ``python -m cdpr.io.schema > docs/model-file.md``; a test
fails when the committed file differs). The value checks themselves are done by the constructors of
:mod:`cdpr.robot` (whose error messages state the same ranges); a test checks that every optional
key's default here is the constructor's default.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

__all__ = ["OBSTACLE_KEYS", "REQUIRED", "SCHEMA", "Key", "allowed_keys", "reference_markdown",
           "required_keys"]

#: Marker of a key without a default.
REQUIRED = "required"


@dataclass(frozen=True)
class Key:
    """One key of a model file table.

    Attributes
    ----------
    table
        ``""`` (top level), ``"platform"``, ``"cables"``, ``"actuators"``, ``"springs"`` or
        ``"obstacles"``.
    key
        The key's name.
    type
        TOML type in words (``"float"``, ``"3 floats"``...).
    unit
        SI unit (``"-"`` when dimensionless or not a quantity).
    default
        The default value, or :data:`REQUIRED`.
    allowed
        Allowed values in words.
    meaning
        What the key is (with the paper's symbol or equation).
    """

    table: str
    key: str
    type: str
    unit: str
    default: Any
    allowed: str
    meaning: str

    @property
    def required(self) -> bool:
        """True if the key has no default."""
        return isinstance(self.default, str) and self.default == REQUIRED


_R = REQUIRED
_V3 = "3 floats"
_FIN = "finite"
_POS = "finite, > 0"
_NONNEG = "finite, >= 0"

#: Every key of a model file, table by table.
SCHEMA: tuple[Key, ...] = (
    Key("", "name", "string", "-", _R, "non-empty", "model name"),
    Key("", "description", "string", "-", "", "any", "what the model is"),
    Key("", "source", "string", "-", "", "any", "where its data come from"),
    Key("", "motion_pattern", "string", "-", "3R3T", "1T, 2T, 3T, 1R2T, 2R3T, 3R3T, 3R",
        "EE1's motion pattern as in WireX/cdpyr: 3R3T spatial (n = 6); 2R3T a beam along {M}'s z"
        " axis (n = 5); 3T a point (n = 3); 1R2T planar in {F}'s x-y plane with rotation about z"
        " (n = 3); 2T a point in the x-y plane (n = 2); 1T along x (n = 1); 3R rotation only about O'"
        " (a spherical joint at O', n = 3: the moments about O'). The structure matrix"
        " keeps the pattern's n rows, the redundancy is m - n"),
    Key("", "gravity", _V3, "m/s^2", [0.0, 0.0, -9.81], "finite; non-zero when there are actuators"
        " (EE2 hangs on its weight)", "gravity vector in {F}"),
    Key("platform", "mass", "float", "kg", _R, _NONNEG, "mass of EE1"),
    Key("platform", "center_of_mass", _V3, "m", [0.0, 0.0, 0.0], _FIN, "EE1's centre of mass in {M}"),
    Key("platform", "inertia", "3 floats or 3 x 3 floats", "kg m^2", [0.0, 0.0, 0.0],
        "principal moments, or a symmetric positive semi-definite matrix",
        "inertia about the centre of mass, in {M}"),
    Key("platform", "position", _V3, "m", _R, _FIN, "O', origin of {M}, in {F} (EE1's nominal pose)"),
    Key("platform", "euler", _V3, "rad", [0.0, 0.0, 0.0], "finite; not with quaternion",
        "rotation of {M} in {F}, (rx, ry, rz) with R = Rx Ry Rz"),
    Key("platform", "quaternion", "4 floats", "-", "(euler's)", "non-zero (normalised); not with euler",
        "rotation of {M} in {F}, scalar first (w, x, y, z)"),
    Key("cables", "name", "string", "-", _R, "non-empty, unique across cables and actuators",
        "cable name"),
    Key("cables", "anchor", _V3, "m", _R, _FIN, "exit point a_i in {F}"),
    Key("cables", "attachment", _V3, "m", _R, _FIN, "attachment point b_i on EE1, in {M}"),
    Key("cables", "tension_min", "float", "N", 1.0, "finite, >= 0, <= tension_max", "lowest tension"),
    Key("cables", "tension_max", "float", "N", 100.0, _POS, "highest tension"),
    Key("cables", "EA", "float", "N", 1102.7, _POS,
        "axial stiffness (Young's modulus x section; default: 0.6 mm nylon, 1102.699 N rounded)"),
    Key("cables", "pulley_radius", "float", "m", 0.0, _NONNEG,
        "radius of the swivel pulley at the anchor (modelled when pulley_axis is given)"),
    Key("cables", "pulley_axis", _V3, "-", None, "non-zero, finite; absent: a point exit",
        "swivel axis of the anchor's pulley in {F}: with pulley_radius > 0 the exit point and the"
        " wrapped length enter the kinematics"),
    Key("cables", "model", "string", "-", "straight", "straight, catenary",
        "cable model: straight (massless, elastic) or catenary (Irvine's elastic catenary under"
        " its own weight, cdpr.catenary)"),
    Key("cables", "mass_per_length", "float", "kg/m", 0.0, _NONNEG,
        "mass per unit unstretched length (the catenary's weight per metre times |gravity|)"),
    Key("actuators", "name", "string", "-", _R, "non-empty, unique across cables and actuators",
        "actuator name"),
    Key("actuators", "B", _V3, "m", _R, _FIN, "winch cable exit B in {F}"),
    Key("actuators", "A", _V3, "m", _R, _FIN, "spring/sensor attachment A on EE1, in {M}"),
    Key("actuators", "E", _V3, "m", _R, _FIN, "top E of the rod, in {M}"),
    Key("actuators", "rod_axis", _V3, "-", [0.0, 0.0, -1.0],
        "non-zero (normalised); pointing downwards at the nominal pose (rod_axis . gravity > 0)",
        "direction from E towards D along the rod, in {M}"),
    Key("actuators", "rod_length", "float", "m", _R, _POS, "usable rod length: 0 <= lE <= rod_length"),
    Key("actuators", "mass_EE2", "float", "kg", _R, _NONNEG, "mass of EE2"),
    Key("actuators", "mass_C", "float", "kg", _R, _NONNEG,
        "mass of node C (0: the paper's Hypothesis 2)"),
    Key("actuators", "EA_B", "float", "N", _R, _POS, "axial stiffness of the winch cable B-C (eq. 32)"),
    Key("actuators", "EA_D", "float", "N", _R, _POS, "axial stiffness of the branch C-D (eq. 32)"),
    Key("actuators", "lD0", "float", "m", _R, _POS, "unstretched length of C-D"),
    Key("actuators", "kA", "float", "N/m", _R, _POS, "spring stiffness of C-A (eq. 4)"),
    Key("actuators", "lA0", "float", "m", _R, _NONNEG,
        "sensor reading of the unstretched spring: tA = F_enc + kA (lA - lA0)"),
    Key("actuators", "spring_range", "2 floats", "m", _R, "0 <= low < high, finite",
        "linear range (low, high) of the spring elongation lA - lA0"),
    Key("actuators", "F_enc", "float", "N", _R, _NONNEG, "constant pull of the linear encoder along C->A"),
    Key("actuators", "tension_max", "float", "N", _R, _POS, "largest winch cable tension"),
    Key("actuators", "pulley_radius", "float", "m", 0.0, _NONNEG,
        "radius of the swivel pulley at B (modelled when pulley_axis is given)"),
    Key("actuators", "pulley_axis", _V3, "-", None, "non-zero, finite; absent: a point exit",
        "swivel axis of B's pulley in {F}: with pulley_radius > 0 the winch cable leaves from the"
        " pulley's exit point and its wrapped length counts in eq. 32"),
    Key("actuators", "spring_curve", "n x 2 floats", "m, N", None,
        "n >= 2 rows [extension, force], finite, extensions strictly increasing, forces"
        " non-decreasing; absent: the linear law",
        "nonlinear force-extension law of the spring: rows (lA - lA0, spring force without F_enc),"
        " interpolated piecewise linearly and continued linearly beyond the first and last rows;"
        " it replaces kA (lA - lA0) in the equilibrium, the dynamics and the identification, so"
        " tA = F_enc + F(lA - lA0)"),
    Key("actuators", "cable_model", "string", "-", "straight", "straight, catenary",
        "model of the winch cable B-C: straight or catenary (it sags into node C)"),
    Key("actuators", "mass_per_length_B", "float", "kg/m", 0.0, _NONNEG,
        "mass per unit unstretched length of the winch cable B-C"),
    Key("springs", "name", "string", "-", _R, "non-empty, unique across cables, actuators and"
        " springs", "spring name"),
    Key("springs", "anchor", _V3, "m", _R, _FIN, "fixed end a in {F}"),
    Key("springs", "attachment", _V3, "m", _R, _FIN, "end b on EE1, in {M}"),
    Key("springs", "stiffness", "float", "N/m", _R, _POS, "spring rate K"),
    Key("springs", "rest_length", "float", "m", _R, _NONNEG,
        "rest length l0: the force K (l - l0) pulls EE1 towards the anchor, pushes it (< 0) below"
        " l0 (CASPR's cable_passive_linear_spring); a known force in EE1's external wrench"),
    Key("obstacles", "kind", "string", "-", _R, "box, sphere, mesh",
        "what the obstacle is: a solid box, a solid sphere, or a triangle mesh (its surface)"),
    Key("obstacles", "name", "string", "-", "", "any", "label"),
    Key("obstacles", "center", _V3, "m", "required (box, sphere)", _FIN,
        "centre of the box or sphere in {F}"),
    Key("obstacles", "size", _V3, "m", "required (box)", "finite, each > 0",
        "the box's edge lengths along its own axes"),
    Key("obstacles", "euler", _V3, "rad", [0.0, 0.0, 0.0], "finite; box only",
        "rotation of the box's axes in {F}, (rx, ry, rz) with R = Rx Ry Rz (zero: axis-aligned)"),
    Key("obstacles", "radius", "float", "m", "required (sphere)", _POS, "the sphere's radius"),
    Key("obstacles", "vertices", "n x 3 floats", "m", "required (mesh)", "finite, n >= 3",
        "the mesh's vertices in {F}"),
    Key("obstacles", "triangles", "t x 3 integers", "-", "required (mesh)",
        "t >= 1 rows of vertex indices from 0, each triangle of non-zero area",
        "the mesh's triangles, three vertex indices each"),
    Key("obstacles", "closed", "boolean", "-", False, "true, false; true: every edge in exactly two"
        " triangles; mesh only", "true: the mesh is a closed surface bounding a solid (a cable end"
        " or EE1 inside it interferes); false: its surface only"),
)

#: Keys of an ``[[obstacles]]`` table by its ``kind``: (required, optional), besides ``kind``.
OBSTACLE_KEYS: dict[str, tuple[frozenset[str], frozenset[str]]] = {
    "box": (frozenset({"center", "size"}), frozenset({"euler", "name"})),
    "sphere": (frozenset({"center", "radius"}), frozenset({"name"})),
    "mesh": (frozenset({"vertices", "triangles"}), frozenset({"closed", "name"})),
}

_TITLES = {"": "Top level", "platform": "[platform] (EE1)",
           "cables": "[[cables]] (any number of ordinary cables)",
           "actuators": "[[actuators]] (compliant actuators)",
           "springs": "[[springs]] (optional: passive linear springs from the frame to EE1)",
           "obstacles": "[[obstacles]] (optional: boxes, spheres, triangle meshes for the"
                        " interference criteria)"}


def allowed_keys(table: str) -> set[str]:
    """Keys allowed in ``table`` (``""`` for the top level, which also holds the tables)."""
    keys = {k.key for k in SCHEMA if k.table == table}
    if table == "":
        keys |= {"platform", "cables", "actuators", "springs", "obstacles"}
    return keys


def required_keys(table: str) -> set[str]:
    """Keys without a default in ``table`` (``""``: top level, which also requires platform)."""
    keys = {k.key for k in SCHEMA if k.table == table and k.required}
    if table == "":
        keys.add("platform")
    return keys


def _default_text(k: Key) -> str:
    if k.required:
        return "**required**"
    if isinstance(k.default, str):
        return f'"{k.default}"' if k.default == "" else k.default
    if k.default is None:
        return "absent"
    if isinstance(k.default, bool):
        return f"`{str(k.default).lower()}`"
    return f"`{k.default}`"


def reference_markdown() -> str:
    """The key reference of the model file as Markdown (the content of ``docs/model-file.md``)."""
    lines = [
        "# Model file reference",
        "",
        "<!-- Generated by `python -m cdpr.io.schema > docs/model-file.md` from cdpr/io/schema.py;"
        " do not edit by hand (tests/io/test_model_reference.py fails when it differs). -->",
        "",
        "A cdpr model file is TOML, SI units throughout. {F} is the fixed frame (z up in the"
        " examples), {M} is EE1's frame with origin O'. Loading refuses unknown keys, missing"
        " required keys (all of them named at once), wrong types and lengths, NaN or infinite"
        " values and values outside the allowed range, with a `ModelFileError` naming the dotted"
        " path of the field (`cables[2].tension_min`). A robot needs at least one cable or"
        " actuator. Every physical parameter of a compliant actuator is required: there is no"
        " silent prototype default. `cdpr export NAME FILE` writes a built-in example to start"
        " from.",
        "",
    ]
    for table, title in _TITLES.items():
        lines += [f"## {title}", "", "| key | type | unit | default | allowed | meaning |",
                  "|---|---|---|---|---|---|"]
        for k in SCHEMA:
            if k.table == table:
                lines.append(f"| `{k.key}` | {k.type} | {k.unit} | {_default_text(k)} | {k.allowed}"
                             f" | {k.meaning} |")
        lines.append("")
    lines += [
        "Vectors are TOML arrays (`[0.0, 0.0, 1.0]`); integers are accepted where floats are,"
        " booleans and strings are not numbers. An obstacle's table holds `kind` and the keys of"
        " that kind only (box: center, size, euler; sphere: center, radius; mesh: vertices,"
        " triangles, closed; any: name); a model without obstacles writes no `[[obstacles]]`,"
        " one without springs no `[[springs]]`."
        " Names may hold any printable text; control"
        " characters are written as TOML escapes by `cdpr.save`.",
        "",
    ]
    return "\n".join(lines)


if __name__ == "__main__":  # pragma: no cover - regenerates docs/model-file.md
    print(reference_markdown(), end="")
