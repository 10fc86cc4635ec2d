r"""Hull workspaces by ray bisection, and orientation workspaces.

Hull
    From a centre inside the workspace, rays along the vertices of an octahedron subdivided
    ``depth`` times (each triangle split in four, the new vertices pushed onto the unit sphere:
    ``4 * 4^depth + 2`` rays, ``8 * 4^depth`` triangles) are bisected between 0 and ``length``
    until the boundary is bracketed within ``tol`` [m]; the inside end of each bracket (or its
    midpoint, ``vertex="midpoint"``, as WireX) is a vertex of the triangulated hull (a ray still
    inside at ``length`` stops there, ``clipped``). This assumes a star-shaped workspace seen from
    the centre (the usual assumption of WireX's and CASPR's hulls): where a ray crosses the
    boundary several times, the bisection finds one crossing. Volume, surface and centroid are
    those of the triangulated polyhedron (a fan of tetrahedra from the centre). :func:`ray_hull`
    takes any vectorised membership test; :func:`robot_hull` the robot's criteria at a fixed
    orientation, and records which criterion rejected the point just outside each vertex.

Orientation workspaces
    :func:`orientation_workspace`: the feasible orientations at one position on a grid of Euler
    angles (R = Rx Ry Rz); :func:`total_workspace`: the positions feasible for *every*
    orientation of a set (the constant-orientation total workspace). Both run
    :func:`cdpr.workspace.map.compute_map`, so they accept robots with compliant actuators
    (``lE``) and extra criteria.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from cdpr.errors import InvalidInputError
from cdpr.robot import Robot
from cdpr.rotations import euler_to_matrix
from cdpr.workspace.criteria import WrenchFeasible, check_criteria, first_failure, with_lE
from cdpr.workspace.grid import PoseGrid, check_joint_centre, check_map_memory
from cdpr.workspace.map import compute_map
from cdpr.workspace.rays import bisect_rays
from cdpr.workspace.result import WorkspaceMap

__all__ = ["Hull", "OrientationWorkspace", "orientation_workspace", "ray_hull", "robot_hull",
           "sphere_directions", "total_workspace"]


def sphere_directions(depth: int) -> tuple[np.ndarray, np.ndarray]:
    """Unit directions (V, 3) and outward triangles (F, 3) of an octahedron subdivided ``depth`` times."""
    if not (isinstance(depth, int) and 0 <= depth <= 8):
        raise InvalidInputError("depth", depth, "an integer subdivision depth in 0..8")
    V = [np.array(v, float) for v in
         [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)]]
    F = [(0, 2, 4), (2, 1, 4), (1, 3, 4), (3, 0, 4), (2, 0, 5), (1, 2, 5), (3, 1, 5), (0, 3, 5)]
    cache: dict[tuple[int, int], int] = {}

    def mid(i: int, j: int) -> int:
        key = (min(i, j), max(i, j))
        if key not in cache:
            v = V[i] + V[j]
            V.append(v / np.linalg.norm(v))
            cache[key] = len(V) - 1
        return cache[key]

    for _ in range(depth):
        new = []
        for a, b, c in F:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            new += [(a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca)]
        F = new
    return np.array(V), np.array(F, dtype=int)


@dataclass(frozen=True)
class Hull:
    """A triangulated hull from ray bisection.

    Attributes
    ----------
    centre
        The rays' origin [m].
    directions
        Unit ray directions (V, 3).
    radius
        Distance [m] from the centre to each vertex (the bracket's inside end or midpoint).
    faces
        Triangles (F, 3), indices into the vertices, counter-clockwise seen from outside.
    clipped
        (V,) bool: the ray was still inside at the search length.
    decided
        (V,) int: index of the criterion that rejected the point just outside the vertex (-1
        where clipped, or for a plain membership test).
    criteria_names
        Names of the criteria, in order.
    """

    centre: np.ndarray
    directions: np.ndarray
    radius: np.ndarray
    faces: np.ndarray
    clipped: np.ndarray
    decided: np.ndarray
    criteria_names: tuple[str, ...] = ()

    @property
    def vertices(self) -> np.ndarray:
        """Vertices (V, 3) [m]."""
        return self.centre + self.radius[:, None] * self.directions

    def _tetra(self) -> tuple[np.ndarray, np.ndarray]:
        X = self.vertices[self.faces] - self.centre  # (F, 3, 3)
        vol = np.einsum("fi,fi->f", X[:, 0], np.cross(X[:, 1], X[:, 2])) / 6.0
        return vol, self.centre + X.sum(axis=1) / 4.0

    @property
    def volume(self) -> float:
        """Volume [m^3] of the triangulated hull."""
        return float(self._tetra()[0].sum())

    @property
    def surface(self) -> float:
        """Surface area [m^2] of the triangulated hull."""
        X = self.vertices[self.faces]
        return float(0.5 * np.linalg.norm(np.cross(X[:, 1] - X[:, 0], X[:, 2] - X[:, 0]),
                                          axis=1).sum())

    @property
    def centroid(self) -> np.ndarray:
        """Centroid [m] of the solid hull (volume-weighted centroids of the fan's tetrahedra)."""
        vol, c = self._tetra()
        return (vol[:, None] * c).sum(axis=0) / vol.sum()


def ray_hull(inside: Callable[[np.ndarray], np.ndarray], centre: Any, *, depth: int = 3,
             tol: float = 1e-3, length: float = 1.0,
             decide: Callable[[np.ndarray], np.ndarray] | None = None,
             criteria_names: Sequence[str] = (), vertex: str = "inside") -> Hull:
    """Hull of a star-shaped set by bisection along rays from ``centre``.

    Parameters
    ----------
    inside
        Vectorised membership: points (n, 3) [m] -> (n,) bool.
    centre
        A point inside the set [m].
    depth
        Subdivisions of the octahedron (rays: ``4 * 4^depth + 2``).
    tol
        Bracket width at which the bisection stops [m].
    length
        Search length along each ray [m].
    decide, criteria_names
        Optional: points (n, 3) -> (n,) index of the criterion rejecting each point, recorded
        for the point just outside each vertex.
    vertex
        ``"inside"`` (the bracket's inside end, default) or ``"midpoint"`` (its middle, as
        WireX's line search): see :func:`~cdpr.workspace.rays.bisect_rays`.

    Raises
    ------
    InvalidInputError
        Bad parameters, or a centre outside the set.
    """
    c = np.asarray(centre, dtype=float)
    if c.shape != (3,) or not np.all(np.isfinite(c)):
        raise InvalidInputError("centre", centre, "a finite point (3,) [m]")
    D, F = sphere_directions(depth)
    lo, clipped, decided = bisect_rays(inside, c, D, tol=tol, length=length, decide=decide,
                                       vertex=vertex)
    return Hull(c, D, lo, F, clipped, decided, tuple(criteria_names))


def _poses(points: np.ndarray, R: np.ndarray) -> np.ndarray:
    P = np.empty((len(points), 12))
    P[:, :3] = points
    P[:, 3:] = R.T.reshape(-1)
    return P


def robot_hull(robot: Robot, centre: Any, criteria: Any = None, *, rotation: Any = None,
               depth: int = 3, tol: float = 1e-3, length: float = 1.0, lE: Any = None,
               vertex: str = "inside") -> Hull:
    """Constant-orientation hull of ``robot`` for a list of criteria (ray bisection).

    Parameters
    ----------
    robot
        The robot.
    centre
        A feasible position of O' [m].
    criteria
        Criteria (:mod:`cdpr.workspace.criteria`); default ``[WrenchFeasible()]`` (gravity,
        the passive springs' pull and every compliant actuator's wrench at ``lE``, held within
        the bounds).
    rotation
        EE1's orientation (3 x 3; default: the model's).
    depth, tol, length, vertex
        See :func:`ray_hull`.
    lE
        Robots with compliant actuators: each actuator's target lE [m] (one for all, a
        sequence in model order or a mapping ``{name: lE}``), given to the criteria that
        solve the actuators and have none (:func:`cdpr.workspace.criteria.with_lE`).

    Raises
    ------
    InvalidInputError
        Bad arguments, or a ``3R`` robot, whose O' cannot move (:func:`check_joint_centre`: its
        workspace is :func:`orientation_workspace` at the joint centre).
    """
    check_joint_centre(robot)
    crit = with_lE(check_criteria([WrenchFeasible()] if criteria is None else criteria), lE)
    R = robot.pose.rotation if rotation is None else np.asarray(rotation, dtype=float)
    PoseGrid(np.zeros(1), np.zeros(1), np.zeros(1), R)  # checks the rotation

    def fail(points: np.ndarray) -> np.ndarray:
        return first_failure(robot, _poses(points, R), crit)

    return ray_hull(lambda pts: fail(pts) < 0, centre, depth=depth, tol=tol, length=length,
                    decide=fail, criteria_names=[c.name for c in crit], vertex=vertex)


@dataclass(frozen=True)
class OrientationWorkspace:
    """Feasible orientations at one position on a grid of Euler angles (R = Rx Ry Rz).

    Attributes
    ----------
    position
        O' [m].
    rx, ry, rz
        The angle axes [rad].
    feasible
        (n_rx, n_ry, n_rz) bool.
    map
        The underlying :class:`WorkspaceMap` (its rotations in C order over the angle axes).
    """

    position: np.ndarray
    rx: np.ndarray
    ry: np.ndarray
    rz: np.ndarray
    feasible: np.ndarray
    map: WorkspaceMap

    @property
    def fraction(self) -> float:
        """Fraction of the orientations that are feasible."""
        return float(self.feasible.mean())


def _angles(name: str, value: Any) -> np.ndarray:
    a = np.atleast_1d(np.asarray(value, dtype=float))
    if a.ndim != 1 or a.size == 0 or not np.all(np.isfinite(a)):
        raise InvalidInputError(name, value, "a non-empty 1-D array of finite angles [rad]")
    return a


def orientation_workspace(robot: Robot, position: Any, rx: Any, ry: Any, rz: Any,
                          **map_options: Any) -> OrientationWorkspace:
    """The feasible orientations of EE1 at ``position`` on the grid ``rx x ry x rz`` [rad].

    ``map_options`` go to :func:`compute_map` (``lE``, ``criteria``, ``tol``...). A ``3R``
    robot (a spherical joint at O') takes only its joint centre, ``robot.pose.position``.

    Raises
    ------
    InvalidInputError
        Bad position or angles; a ``3R`` robot's position away from its joint centre
        (:func:`check_joint_centre`).
    """
    p = np.asarray(position, dtype=float)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise InvalidInputError("position", position, "a finite position (3,) [m]")
    check_joint_centre(robot, *p, name="position")
    ax = [_angles(n, v) for n, v in (("rx", rx), ("ry", ry), ("rz", rz))]
    check_map_memory(ax[0].size * ax[1].size * ax[2].size)  # before the rotations are built
    Rs = np.array([np.asarray(euler_to_matrix([a, b, c]), dtype=float)
                   for a in ax[0] for b in ax[1] for c in ax[2]])
    mp = compute_map(robot, PoseGrid(p[:1], p[1:2], p[2:], Rs), **map_options)
    feas = mp.feasible.reshape(len(ax[0]), len(ax[1]), len(ax[2]))
    return OrientationWorkspace(p, ax[0], ax[1], ax[2], feas, mp)


def total_workspace(robot: Robot, grid: PoseGrid, **map_options: Any
                    ) -> tuple[np.ndarray, WorkspaceMap]:
    """Positions of ``grid`` feasible for every one of its orientations (total workspace).

    Returns
    -------
    feasible, map
        (nx, ny, nz) bool, and the map over all (orientation, position) pairs.

    Raises
    ------
    InvalidInputError
        As :func:`compute_map`; a ``3R`` robot's grid with positions away from its joint centre
        (:func:`check_joint_centre`).
    """
    check_joint_centre(robot, grid.x, grid.y, grid.z, name="grid")
    mp = compute_map(robot, grid, **map_options)
    return mp.feasible.all(axis=0), mp
