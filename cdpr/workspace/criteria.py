r"""Workspace criteria beyond the map's own tension check: wrench sets, closure, interference.

A criterion is an object with a ``name`` and ``evaluate(robot, P) -> (n,) bool`` (True:
the pose passes) for poses ``P`` (n, 12) ``[O'(3), R(9, column-major)]``; every criterion here is
exact and vectorised over the poses. :func:`cdpr.workspace.map.compute_map` (``criteria=``),
:func:`cdpr.workspace.hull.robot_hull` and the orientation workspaces take a list of them and
record which one decided each pose.

- :class:`WrenchFeasible`: the ordinary cables hold gravity plus every wrench of a convex set
  (:func:`cdpr.tensions.wrench_set.wrench_feasible`: exact over the set's vertices); without a
  set, the map's tension feasibility. On a robot with compliant actuators every actuator is
  solved at its target ``lE`` (:func:`cdpr.statics.loaded.actuator_states`), a pose fails where
  one has no valid equilibrium, and each actuator's spring tension and EE2's rod reaction join
  EE1's balance (:func:`cdpr.statics.loaded.loaded_wrenches`), as in the map.
- :class:`WrenchClosure`: the ordinary cables positively span the wrench space (fully
  constrained; a spring branch's tension is fixed, so it adds no direction).
- :class:`CableInterference`: every pair of cable segments (exit point to attachment) stays at
  least ``diameter`` apart (two cylinders of that diameter do not touch).
- :class:`PlatformInterference`: no cable comes within ``diameter / 2`` of an edge of EE1 (edges
  given in {M}; edges through the cable's own attachment are skipped).
- Obstacles (boxes, spheres, meshes of :mod:`cdpr.obstacles`): the cables and EE1 against them,
  :class:`~cdpr.workspace.obstacles.ObstacleInterference`.
- :class:`StiffnessCriterion`: the smallest eigenvalue of EE1's stiffness matrix
  (:func:`cdpr.statics.stiffness.stiffness_matrix`, at the pose's tension distribution) on the
  motion pattern's coordinates is at least a bound [N/m].
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from cdpr.actuator.core import FORCE_TOL
from cdpr.errors import InvalidInputError, SingularGeometryError
from cdpr.geometry import segment_distance
from cdpr.kinematics import pulley_exit
from cdpr.robot import Robot
from cdpr.tensions.inputs import DEFAULT_TOL

__all__ = ["CableInterference", "PlatformInterference", "StiffnessCriterion", "WrenchClosure",
           "WrenchFeasible", "cable_segments", "check_criteria", "first_failure", "segment_distance",
           "with_lE"]


def cable_segments(robot: Robot, P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exit points and attachments {F} (n, m, 3) [m] of the ordinary cables at poses ``P``."""
    R = P[:, 3:12].reshape(-1, 3, 3).transpose(0, 2, 1)
    ends = np.stack([P[:, :3] + R @ c.attachment for c in robot.cables], axis=1)
    starts = []
    for j, c in enumerate(robot.cables):
        if c.pulley_axis is not None and c.pulley_radius > 0:
            starts.append(pulley_exit(c.anchor, c.pulley_axis, c.pulley_radius, ends[:, j])[0])
        else:
            starts.append(np.broadcast_to(c.anchor, ends[:, j].shape))
    return np.stack(starts, axis=1), ends


def _ordinary(robot: Robot, what: str) -> None:
    if not robot.cables:
        raise InvalidInputError("robot", robot.name, f"a robot with ordinary cables for {what}")


@dataclass(frozen=True)
class WrenchFeasible:
    """EE1's weight, the springs' pull and every wrench of a convex set held in bounds (exact).

    The weight and the passive springs' pull are :func:`cdpr.statics.wrench.external_wrench`'s.

    Attributes
    ----------
    wrench_set
        Vertices (K, 6) of the extra wrenches [N, N m] (:func:`cdpr.tensions.box_wrench_set`),
        or None: the weight and the springs alone.
    tol
        Feasibility tolerance on the margin [N].
    name
        Label recorded in maps and hulls.
    lE
        Robots with compliant actuators: each actuator's target lE [m] (one for all, a
        sequence in model order or a mapping ``{name: lE}``). None: filled in by
        :func:`compute_map` (one lE sample) and :func:`robot_hull` (``lE=``) through
        :func:`with_lE`; required on such robots.
    actuator_tol
        The actuators' residual tolerance [N, m].
    """

    wrench_set: Any = None
    tol: float = DEFAULT_TOL
    name: str = "wrench-feasible"
    lE: Any = None
    actuator_tol: float = FORCE_TOL

    def evaluate(self, robot: Robot, P: np.ndarray) -> np.ndarray:
        """(n,) bool: True where the pose is wrench-feasible."""
        from cdpr.kinematics import motion_selection
        from cdpr.statics.loaded import actuator_states, loaded_wrenches, ordinary_system
        from cdpr.statics.wrench import external_wrench, reduce_to_pattern, robot_wrench_matrices
        from cdpr.tensions.wrench_set import wrench_feasible

        _ordinary(robot, "a wrench-feasibility criterion")
        out = np.zeros(len(P), bool)
        if robot.actuators:
            if self.lE is None:
                raise InvalidInputError("lE", None, "each compliant actuator's target lE [m] for"
                                        f" a wrench-feasibility criterion on {robot.name!r}")
            states = actuator_states(robot, P, self.lE, tol=self.actuator_tol)
            rows = np.flatnonzero(states.valid.all(axis=0))  # every actuator in equilibrium
            if rows.size == 0:
                return out
            P = P[rows]
            W, w = ordinary_system(robot, *loaded_wrenches(robot, P, states.subset(rows)))
        else:
            rows = np.arange(len(P))
            W, w = robot_wrench_matrices(robot, P, check=False), external_wrench(robot, P,
                                                                                  check=False)
        W, w = reduce_to_pattern(robot, P, W, w)
        V = self.wrench_set
        if V is not None and robot.n != 6 and np.shape(V)[-1] == 6:  # a 6-D set: its rows
            if robot.motion_pattern == "2R3T":
                raise InvalidInputError("wrench_set", np.shape(V), "a set of 5-D wrenches for"
                                        " a 2R3T robot (its moment rows turn with EE1)")
            V = np.asarray(V, dtype=float) @ motion_selection(robot.motion_pattern).T
        lo = np.array([c.tension_min for c in robot.cables])
        hi = np.array([c.tension_max for c in robot.cables])
        out[rows] = wrench_feasible(W, w, lo, hi, V, tol=self.tol)["feasible"]
        return out


@dataclass(frozen=True)
class WrenchClosure:
    """The ordinary cables positively span the wrench space (:func:`cdpr.tensions.wrench_closure`)."""

    name: str = "wrench-closure"

    def evaluate(self, robot: Robot, P: np.ndarray) -> np.ndarray:
        """(n,) bool: True where the pose is in wrench closure."""
        from cdpr.statics.wrench import reduce_to_pattern, robot_wrench_matrices
        from cdpr.tensions.wrench_set import wrench_closure

        _ordinary(robot, "a wrench-closure criterion")
        if robot.actuators:  # the ordinary cables' columns (the springs' tensions are fixed)
            robot = dataclasses.replace(robot, actuators=())
        W = robot_wrench_matrices(robot, P, check=False)
        W, _ = reduce_to_pattern(robot, P, W, np.zeros((len(P), 6)))
        return wrench_closure(W)["closed"]


def _diameter(value: Any) -> float:
    if not (isinstance(value, (int, float)) and np.isfinite(value) and value >= 0):
        raise InvalidInputError("diameter", value, "a finite cable diameter >= 0 [m]")
    return float(value)


@dataclass(frozen=True)
class CableInterference:
    """No two cables (segments exit point to attachment) come closer than ``diameter`` [m].

    Pairs of cables sharing an end point (same anchor or same attachment) are skipped: they
    meet there by design.
    """

    diameter: float
    name: str = "cable-cable interference"

    def __post_init__(self) -> None:
        object.__setattr__(self, "diameter", _diameter(self.diameter))

    def distances(self, robot: Robot, P: np.ndarray) -> np.ndarray:
        """(n, m, m) distances [m] between cable pairs (inf on the diagonal and skipped pairs)."""
        a, b = cable_segments(robot, P)
        m = a.shape[1]
        D = segment_distance(a[:, :, None], b[:, :, None], a[:, None, :], b[:, None, :])
        share = (np.linalg.norm(a[:, :, None] - a[:, None, :], axis=-1) < 1e-12) | (
            np.linalg.norm(b[:, :, None] - b[:, None, :], axis=-1) < 1e-12)
        return np.where(share | np.eye(m, dtype=bool), np.inf, D)

    def evaluate(self, robot: Robot, P: np.ndarray) -> np.ndarray:
        """(n,) bool: True where no pair interferes."""
        if len(robot.cables) < 2:
            return np.ones(len(P), bool)
        return self.distances(robot, P).min(axis=(1, 2)) >= self.diameter


@dataclass(frozen=True)
class PlatformInterference:
    """No cable comes within ``diameter / 2`` [m] of an edge of EE1.

    Attributes
    ----------
    edges
        Edges of EE1 in {M}, (E, 2, 3) [m] (e.g. the 12 edges of its box). An edge through a
        cable's own attachment point is skipped for that cable.
    diameter
        Cable diameter [m].
    """

    edges: Any
    diameter: float = 0.0
    name: str = "cable-platform interference"

    def __post_init__(self) -> None:
        e = np.asarray(self.edges, dtype=float)
        if e.ndim != 3 or e.shape[1:] != (2, 3) or not np.all(np.isfinite(e)):
            raise InvalidInputError("edges", self.edges, "finite edges (E, 2, 3) in {M} [m]")
        object.__setattr__(self, "edges", e)
        object.__setattr__(self, "diameter", _diameter(self.diameter))

    def evaluate(self, robot: Robot, P: np.ndarray) -> np.ndarray:
        """(n,) bool: True where no cable touches an edge."""
        a, b = cable_segments(robot, P)
        R = P[:, 3:12].reshape(-1, 3, 3).transpose(0, 2, 1)
        E = self.edges
        e0 = P[:, None, :3] + np.einsum("nij,ej->nei", R, E[:, 0])
        e1 = P[:, None, :3] + np.einsum("nij,ej->nei", R, E[:, 1])
        D = segment_distance(a[:, :, None], b[:, :, None], e0[:, None], e1[:, None])  # (n,m,E)
        att = np.array([c.attachment for c in robot.cables])
        own = segment_distance(att[:, None], att[:, None], E[None, :, 0], E[None, :, 1]) < 1e-9
        D = np.where(own[None], np.inf, D)
        return D.min(axis=(1, 2), initial=np.inf) >= 0.5 * self.diameter


def check_criteria(criteria: Any) -> tuple[Any, ...]:
    """A tuple of criteria (objects with ``name`` and ``evaluate``), checked.

    Raises
    ------
    InvalidInputError
        Not a sequence of criteria.
    """
    items = (criteria,) if hasattr(criteria, "evaluate") else tuple(criteria)
    for i, c in enumerate(items):
        if not (hasattr(c, "evaluate") and isinstance(getattr(c, "name", None), str)):
            raise InvalidInputError(f"criteria[{i}]", c, "a criterion: an object with a name and"
                                    " evaluate(robot, poses) -> (n,) bool")
    return items


def first_failure(robot: Robot, P: np.ndarray, criteria: tuple[Any, ...],
                  passed: np.ndarray | None = None) -> np.ndarray:
    """Index (n,) int of the first criterion each pose fails (-1: passes all).

    Only poses with ``passed`` True (default: all) are evaluated; each criterion sees only the
    poses that passed the ones before it.
    """
    out = np.full(len(P), -1, np.int16)
    live = np.ones(len(P), bool) if passed is None else np.asarray(passed, bool).copy()
    for i, c in enumerate(criteria):
        idx = np.flatnonzero(live)
        if idx.size == 0:
            break
        ok = np.asarray(c.evaluate(robot, P[idx]), bool)
        out[idx[~ok]] = i
        live[idx[~ok]] = False
    return out


def with_lE(criteria: tuple[Any, ...], lE: Any) -> tuple[Any, ...]:
    """The criteria with ``lE`` filled in where they take one and have none (``lE=None``).

    Criteria that solve the robot's compliant actuators (:class:`WrenchFeasible`) get the
    map's or hull's targets; the others are returned as they are. ``lE`` None: unchanged.
    """
    if lE is None:
        return tuple(criteria)
    return tuple(dataclasses.replace(c, lE=lE) if dataclasses.is_dataclass(c)
                 and hasattr(c, "lE") and c.lE is None else c for c in criteria)


@dataclass(frozen=True)
class StiffnessCriterion:
    """EE1's smallest stiffness eigenvalue (or its stiffness along a direction) >= a bound [N/m].

    At each pose the robot's equilibrium (:func:`cdpr.statics.equilibrium.solve_robot`: the
    actuators at ``lE``, the ordinary cables' tensions by ``objective``) gives the stiffness
    matrix at fixed unstretched lengths (:func:`cdpr.statics.stiffness.stiffness_matrix`); its
    eigenvalues on the motion pattern's coordinates, rotations scaled by ``length``
    (:func:`cdpr.statics.stiffness.pattern_eigenvalues`), are compared with the bound; with a
    ``direction``, the stiffness along it (:func:`cdpr.statics.stiffness.directional_stiffness`).
    A pose with no admissible equilibrium fails. One pose at a time: for small grids.

    Attributes
    ----------
    min_eigenvalue
        Smallest accepted eigenvalue [N/m] (rotational rows count ``length`` m per rad), or
        smallest stiffness along ``direction``.
    length
        Characteristic length [m] turning N m/rad into N/m (``K_rot / length^2``).
    objective
        Tension distribution of the ordinary cables (:func:`cdpr.tensions.distribute`).
    lE
        Robots with compliant actuators: each actuator's target lE [m] (as
        :class:`WrenchFeasible`; filled in by the map through :func:`with_lE`).
    direction
        None (the smallest eigenvalue), or n numbers on the motion pattern's coordinates: the
        stiffness ``1 / (d^T K^-1 d)`` along that unit direction, the others free.
    name
        Label recorded in maps and hulls.
    """

    min_eigenvalue: float
    length: float = 1.0
    objective: str = "min-norm"
    lE: Any = None
    direction: Any = None
    name: str = "stiffness"

    def __post_init__(self) -> None:
        for key, low in (("min_eigenvalue", None), ("length", 0.0)):
            v = getattr(self, key)
            ok = isinstance(v, (int, float)) and np.isfinite(v) and (low is None or v > low)
            if not ok:
                raise InvalidInputError(key, v, "a finite number [N/m]" if low is None
                                        else "a characteristic length > 0 [m]")

    def values(self, robot: Robot, P: np.ndarray) -> np.ndarray:
        """(n,) smallest eigenvalue (or directional stiffness) [N/m] at each pose.

        NaN where the pose has no admissible equilibrium.
        """
        from cdpr.pose import Pose
        from cdpr.statics.equilibrium import solve_robot
        from cdpr.statics.stiffness import (
            directional_stiffness,
            pattern_eigenvalues,
            stiffness_matrix,
        )

        if robot.actuators and self.lE is None:
            raise InvalidInputError("lE", None, "each compliant actuator's target lE [m] for a"
                                    f" stiffness criterion on {robot.name!r}")
        nc = len(robot.cables)
        out = np.full(len(P), np.nan)
        for k, row in enumerate(np.asarray(P, dtype=float)):
            pose = Pose(row[:3], row[3:12].reshape(3, 3, order="F"))
            eq = solve_robot(robot, pose, lE=self.lE if robot.actuators else None,
                             objective=self.objective)
            if not eq.feasible:
                continue
            try:
                K = stiffness_matrix(robot, pose, eq.tensions[:nc], eq.actuators or None)
            except SingularGeometryError:  # a degenerate branch: no stiffness to speak of
                continue
            out[k] = (pattern_eigenvalues(robot, K, pose, self.length)[0] if self.direction is None
                      else directional_stiffness(robot, K, self.direction, pose, self.length))
        return out

    def evaluate(self, robot: Robot, P: np.ndarray) -> np.ndarray:
        """(n,) bool: True where the smallest eigenvalue reaches ``min_eigenvalue``."""
        return self.values(robot, P) >= self.min_eigenvalue
