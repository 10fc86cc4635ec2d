"""Immutable robot description: cables, EE1 (the platform), compliant actuators, passive springs.

SI units: lengths [m], forces [N], masses [kg], EA [N] (``k = EA / L``, eq. 32), springs [N/m].

Frames (paper Section 4): {F} fixed, z up; {M} EE1's frame, origin O' (centre of EE1's top face).
Anchors and winch exits B are in {F}; attachment points, A, E and the rod axis in {M}.

Every constructor validates its fields and raises :class:`~cdpr.errors.InvalidInputError` naming the
field, its value and what was expected; the model file loader (:mod:`cdpr.io.model_file`) reports the
same errors with the dotted path of the field.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Any

import numpy as np

from cdpr.cable import Cable, added_field, cable_model
from cdpr.checks import content_key, fields_equal, optional_axis, real_array, scalar, text, vector
from cdpr.errors import InvalidInputError
from cdpr.obstacles import Box, Mesh, Sphere
from cdpr.passive import PassiveSpring, check_springs
from cdpr.pose import Pose
from cdpr.spring import check_curve, curve_force

__all__ = ["CompliantActuator", "Platform", "Robot"]

#: Motion patterns as in WireX / cdpyr, and ``3R`` (CASPR's spherical joints): name -> degrees
#: of freedom n of EE1 (the rows of the reduced structure matrix,
#: :func:`cdpr.kinematics.motion_selection`).
MOTION_PATTERNS = {"1T": 1, "2T": 2, "3T": 3, "1R2T": 3, "2R3T": 5, "3R3T": 6, "3R": 3}

#: Smallest cosine between the rod axis and gravity at the nominal pose (a horizontal rod is refused).
ROD_COS_MIN = 1e-9


@dataclass(frozen=True)
class CompliantActuator:
    """The compliant actuator: one winch cable B-C that splits at node C (paper Section 3).

    Branch C-A is a spring + linear sensor to EE1; branch C-D is a plain cable to EE2, which slides
    on a rod fixed to EE1 from its top E along ``rod_axis``: ``D = E + lE * rod_axis``.

    Parameters
    ----------
    name
        Unique name.
    B
        Winch cable exit point in {F} [m].
    A
        Spring/sensor attachment on EE1, in {M} [m].
    E
        Top of the rod, in {M} [m].
    rod_axis
        Direction from E towards D along the rod, in {M} (normalised here; the paper's rod runs
        along -z', the default).
    rod_length
        Usable rod length [m]: ``0 <= lE <= rod_length``.
    mass_EE2
        Mass of EE2 [kg] (the prototype's encoder pull can be added as mass, paper Section 8).
    mass_C
        Mass of node C [kg]; 0 is the paper's Hypothesis 2, its simulation uses 0.01 kg.
    EA_B, EA_D
        Axial stiffness [N] of the winch cable B-C and of the plain branch C-D (eq. 32).
    lD0
        Unstretched length of C-D [m].
    kA
        Spring stiffness of C-A [N/m] (eq. 4).
    lA0
        Free length of the spring in the sensor's reading [m]: ``tA = F_enc + kA (lA - lA0)``.
    spring_range
        Linear range of the spring elongation ``lA - lA0`` [m], ``(low, high)``.
    F_enc
        Constant pull of the linear encoder along C->A [N].
    tension_max
        Largest winch cable tension the winch can hold [N] (95 N nominal in the paper).
    pulley_radius
        Radius of the pulley at B [m] (the paper's: 5 mm). Used only with ``pulley_axis``: B is
        then the cable's entry into the swivel pulley; the model uses its exit towards C and the
        wrapped length (docs/model.md section 2.2).
    pulley_axis
        Swivel axis at B in {F}, as :attr:`Cable.pulley_axis`; ``None`` (default): B is a point.
    spring_curve
        Optional force-extension table of the spring, rows ``(lA - lA0 [m], force [N])``
        (:mod:`cdpr.spring`: piecewise linear, monotone, continued linearly). When given it
        replaces ``kA (lA - lA0)`` in the equilibrium, the dynamics and the identification
        (``kA`` stays the nominal stiffness of the paper's scheme, MuJoCo and scalings);
        ``None`` (default): the linear law.
    cable_model, mass_per_length_B
        Model of the winch cable B-C, ``"straight"`` (default) or ``"catenary"``, and its mass per
        unit unstretched length [kg/m] (the catenary's weight per metre, :mod:`cdpr.catenary`).
    """

    name: str
    B: np.ndarray
    A: np.ndarray
    E: np.ndarray
    rod_axis: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, -1.0]))
    rod_length: float = 0.26
    mass_EE2: float = 0.3
    mass_C: float = 0.0
    EA_B: float = 1102.7
    EA_D: float = 1102.7
    lD0: float = 0.222
    kA: float = 63.6
    lA0: float = 0.0
    spring_range: tuple[float, float] = (0.0, 0.12)
    F_enc: float = 2.2
    tension_max: float = 95.0
    pulley_radius: float = 0.0
    pulley_axis: np.ndarray | None = None
    spring_curve: np.ndarray | None = None
    cable_model: str = added_field("straight")
    mass_per_length_B: float = added_field(0.0)

    def __post_init__(self) -> None:
        p = f"actuator {self.name!r}"
        cable_model(f"{p}.cable_model", self.cable_model)
        text("actuator.name", self.name)
        for key in ("B", "A", "E"):
            object.__setattr__(self, key, vector(f"{p}.{key}", getattr(self, key)))
        axis = vector(f"{p}.rod_axis", self.rod_axis, unit="-")
        norm = float(np.linalg.norm(axis))
        if norm < 1e-12:
            raise InvalidInputError(f"{p}.rod_axis", self.rod_axis, "a non-zero direction")
        if abs(norm - 1.0) > 1e-14:  # keep a unit axis bit-exact: save/load round trips
            axis = axis / norm
        axis.setflags(write=False)
        object.__setattr__(self, "rod_axis", axis)
        checks = {
            "rod_length": ("m", 0.0, True),
            "mass_EE2": ("kg", 0.0, False),
            "mass_C": ("kg", 0.0, False),
            "EA_B": ("N", 0.0, True),
            "EA_D": ("N", 0.0, True),
            "lD0": ("m", 0.0, True),
            "kA": ("N/m", 0.0, True),
            "lA0": ("m", 0.0, False),
            "F_enc": ("N", 0.0, False),
            "tension_max": ("N", 0.0, True),
            "pulley_radius": ("m", 0.0, False),
            "mass_per_length_B": ("kg/m", 0.0, False),
        }
        for key, (unit, low, strict) in checks.items():
            v = scalar(f"{p}.{key}", getattr(self, key), unit, low=low, strict=strict)
            object.__setattr__(self, key, v)
        rng = self.spring_range
        a = real_array(rng)
        if a is None or a.shape != (2,):
            raise InvalidInputError(f"{p}.spring_range", rng, "two numbers (low, high) [m]")
        lo, hi = float(a[0]), float(a[1])
        if not (np.isfinite(lo) and np.isfinite(hi) and 0.0 <= lo < hi):
            raise InvalidInputError(f"{p}.spring_range", rng, "0 <= low < high, finite [m]")
        object.__setattr__(self, "spring_range", (lo, hi))
        object.__setattr__(self, "pulley_axis", optional_axis(f"{p}.pulley_axis", self.pulley_axis))
        object.__setattr__(self, "spring_curve", check_curve(f"{p}.spring_curve", self.spring_curve))

    @property
    def pulley(self) -> tuple[np.ndarray, float] | None:
        """``(axis, radius)`` of the swivel pulley at B when modelled, else None (B a point)."""
        on = self.pulley_axis is not None and self.pulley_radius > 0
        return (self.pulley_axis, self.pulley_radius) if on else None

    @property
    def lA_range(self) -> tuple[float, float]:
        """Sensor readings lA [m] inside the spring's linear range."""
        return (self.lA0 + self.spring_range[0], self.lA0 + self.spring_range[1])

    def tension_A(self, lA: Any) -> Any:
        """Tension of the spring/sensor branch [N] at length ``lA`` [m] (paper eq. 4 + F_enc)."""
        return self.F_enc + self.spring_force(lA - self.lA0)

    def spring_force(self, x: Any) -> Any:
        """Spring force [N] at the extension ``x = lA - lA0`` [m] (numpy or CasADi).

        ``kA x``, or the :attr:`spring_curve` (:func:`cdpr.spring.curve_force`) when given.
        """
        if self.spring_curve is None:
            return self.kA * x
        return curve_force(x, self.spring_curve[:, 0], self.spring_curve[:, 1])

    def __eq__(self, other: object) -> bool:
        return isinstance(other, CompliantActuator) and fields_equal(self, other)

    __hash__ = None  # type: ignore[assignment]


@dataclass(frozen=True)
class Platform:
    """EE1, the rigid platform held by the cables.

    Parameters
    ----------
    mass
        Mass [kg].
    center_of_mass
        Centre of mass in {M} [m].
    inertia
        Inertia tensor about the centre of mass, in {M} [kg m^2] (3 x 3, symmetric).
    pose
        Current (nominal) pose of EE1.
    """

    mass: float
    center_of_mass: np.ndarray
    inertia: np.ndarray
    pose: Pose

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass", scalar("platform.mass", self.mass, "kg", low=0.0))
        object.__setattr__(self, "center_of_mass", vector("platform.center_of_mass", self.center_of_mass))
        inertia = real_array(self.inertia)
        if inertia is not None and inertia.shape == (3,):
            inertia = np.diag(inertia)
        if (
            inertia is None
            or inertia.shape != (3, 3)
            or not np.all(np.isfinite(inertia))
            or np.abs(inertia - inertia.T).max() > 1e-12
            or np.linalg.eigvalsh(inertia).min() < -1e-12
        ):
            raise InvalidInputError(
                "platform.inertia", self.inertia, "a symmetric positive semi-definite 3 x 3 matrix"
                " or 3 principal moments [kg m^2]"
            )
        inertia.setflags(write=False)
        object.__setattr__(self, "inertia", inertia)
        if not isinstance(self.pose, Pose):
            raise InvalidInputError("platform.pose", self.pose, "a cdpr.Pose")

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Platform) and fields_equal(self, other)

    __hash__ = None  # type: ignore[assignment]


@dataclass(frozen=True)
class Robot:
    """A CDPR: ordinary cables and compliant actuators holding EE1.

    Parameters
    ----------
    name
        Model name.
    cables
        Ordinary cables (to EE1 only).
    platform
        EE1 with its nominal pose.
    actuators
        Compliant actuators; each also pulls EE1 at its point A, so the robot has
        ``m = len(cables) + len(actuators)`` cables.
    gravity
        Gravity vector in {F} [m/s^2].
    description, source
        Free text: what the model is and where its data come from.
    motion_pattern
        EE1's motion pattern (:data:`MOTION_PATTERNS`): ``"3R3T"`` spatial (6 DoF), ``"2R3T"`` (a
        beam along {M}'s z axis, spin not controlled), ``"3T"`` a point mass, ``"1R2T"`` planar in
        {F}'s x-y plane with rotation about z, ``"2T"`` a point in the x-y plane, ``"1T"`` along x,
        ``"3R"`` rotation about O' only (a spherical joint there takes the force).
    obstacles
        Obstacles in the workspace (:mod:`cdpr.obstacles`: ``Box``, ``Sphere``, ``Mesh``, in {F});
        empty (default): none. Used by the interference criteria of
        :mod:`cdpr.workspace.criteria`, not by the statics.
    springs
        Passive linear springs frame -> EE1 (:class:`cdpr.passive.PassiveSpring`, CASPR's passive
        springs): known forces ``K (l - l0)`` in EE1's external wrench; empty (default): none.
    """

    name: str
    cables: tuple[Cable, ...]
    platform: Platform
    actuators: tuple[CompliantActuator, ...] = ()
    gravity: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, -9.81]))
    description: str = ""
    source: str = ""
    motion_pattern: str = "3R3T"
    obstacles: tuple[Box | Sphere | Mesh, ...] = ()
    springs: tuple[PassiveSpring, ...] = added_field(())

    def __post_init__(self) -> None:
        text("name", self.name)
        if not isinstance(self.motion_pattern, str) or self.motion_pattern not in MOTION_PATTERNS:
            raise InvalidInputError("motion_pattern", self.motion_pattern, f"one of {list(MOTION_PATTERNS)}")
        object.__setattr__(self, "cables", tuple(self.cables))
        object.__setattr__(self, "actuators", tuple(self.actuators))
        if isinstance(self.obstacles, (str, bytes)) or not hasattr(self.obstacles, "__iter__"):
            raise InvalidInputError("obstacles", self.obstacles, "a sequence of obstacles"
                                    " (cdpr.obstacles.Box, Sphere, Mesh)")
        object.__setattr__(self, "obstacles", tuple(self.obstacles))
        object.__setattr__(self, "springs", check_springs(self.springs))
        for kind, items, cls in (
            ("cables", self.cables, Cable),
            ("actuators", self.actuators, CompliantActuator),
            ("obstacles", self.obstacles, (Box, Sphere, Mesh)),
        ):
            for i, item in enumerate(items):
                if not isinstance(item, cls):
                    what = ("an obstacle (cdpr.obstacles.Box, Sphere or Mesh)"
                            if isinstance(cls, tuple) else f"a cdpr.{cls.__name__}")
                    raise InvalidInputError(f"{kind}[{i}]", item, what)
        seen: set[str] = set()
        paths = [(f"cables[{i}].name", c.name) for i, c in enumerate(self.cables)]
        paths += [(f"actuators[{i}].name", a.name) for i, a in enumerate(self.actuators)]
        paths += [(f"springs[{i}].name", s.name) for i, s in enumerate(self.springs)]
        for path, item_name in paths:
            if item_name in seen:
                raise InvalidInputError(path, item_name, "a name unique across cables, actuators, springs")
            seen.add(item_name)
        if not self.cables and not self.actuators:
            raise InvalidInputError("cables", self.cables, "at least one cable or actuator")
        g = vector("gravity", self.gravity, unit="m/s^2")
        object.__setattr__(self, "gravity", g)
        if not isinstance(self.platform, Platform):
            raise InvalidInputError("platform", self.platform, "a cdpr.Platform")
        g_norm = float(np.linalg.norm(g))
        if self.actuators and g_norm == 0.0:
            raise InvalidInputError(
                "gravity", g.tolist(), "a non-zero gravity vector [m/s^2] for a robot with a"
                " compliant actuator (EE2 hangs on its weight: paper eqs. 6 and 29)")
        for i, a in enumerate(self.actuators):
            axis_F = self.platform.pose.rotation @ a.rod_axis
            # a margin well above the rotation's round-off, so that a model that is accepted
            # still is after a save/load round trip (the pose is written as a quaternion)
            if float(axis_F @ g) / g_norm <= ROD_COS_MIN:
                raise InvalidInputError(
                    f"actuators[{i}].rod_axis",
                    a.rod_axis.tolist(),
                    "a rod pointing downwards at the nominal pose (rod_axis . gravity / |gravity|"
                    f" > {ROD_COS_MIN:g} in {{F}}; paper eqs. 6 and 29 need EE2's weight to pull D"
                    " away from E)",
                )

    @property
    def m(self) -> int:
        """Number of cables pulling EE1, ordinary and compliant."""
        return len(self.cables) + len(self.actuators)

    @property
    def n(self) -> int:
        """Degrees of freedom of EE1: 6, or fewer for a reduced :attr:`motion_pattern`."""
        return MOTION_PATTERNS[self.motion_pattern]

    @property
    def redundancy(self) -> int:
        """Degree of redundancy ``r = m - n`` (paper eq. 1)."""
        return self.m - self.n

    @property
    def pose(self) -> Pose:
        """EE1's nominal pose."""
        return self.platform.pose

    def actuator(self, name: str | int | None = None) -> CompliantActuator:
        """The compliant actuator by name or index (the only one when ``None``).

        Raises
        ------
        InvalidInputError
            If no such actuator exists, or ``None`` is given and there is not exactly one.
        """
        if not self.actuators:
            raise InvalidInputError("actuator", name,
                                    f"a robot with a compliant actuator: {self.name!r} has none")
        if name is None:
            if len(self.actuators) != 1:
                raise InvalidInputError("actuator", None, f"a name among {[a.name for a in self.actuators]}")
            return self.actuators[0]
        if isinstance(name, int) and 0 <= name < len(self.actuators):
            return self.actuators[name]
        for a in self.actuators:
            if a.name == name:
                return a
        raise InvalidInputError("actuator", name, f"one of {[a.name for a in self.actuators]}")

    def with_pose(self, pose: Pose) -> Robot:
        """A copy of the robot with EE1 at ``pose``."""
        return replace(self, platform=replace(self.platform, pose=pose))

    def replace_actuator(self, name: str | int | None = None, **changes: Any) -> Robot:
        """A copy with one compliant actuator's fields changed (e.g. ``mass_C=0.01``)."""
        old = self.actuator(name)
        new = replace(old, **changes)
        return replace(self, actuators=tuple(new if a is old else a for a in self.actuators))

    @cached_property
    def fingerprint(self) -> str:
        """SHA-256 digest of the robot's content: the key of its built objects in :mod:`cdpr.cache`.

        Computed once per robot object; equal robots have equal fingerprints.
        """
        return content_key(self)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Robot) and fields_equal(self, other)

    __hash__ = None  # type: ignore[assignment]
