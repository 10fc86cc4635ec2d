"""Obstacles in the robot's workspace: boxes (axis-aligned or oriented), spheres, triangle meshes.

Each obstacle is immutable, validated at construction (an
:class:`~cdpr.errors.InvalidInputError` naming the field), given in the fixed frame {F} [m], and
answers :meth:`distance`: the exact smallest distance [m] from segments (or points) to it,
vectorised (:mod:`cdpr.geometry`). Boxes and spheres are solid (a segment inside is at distance
0); a mesh is its triangles' surface, or with ``closed=True`` the solid it bounds.
:attr:`cdpr.robot.Robot.obstacles` holds them, the model file's ``[[obstacles]]`` tables declare
them, and the workspace criterion :class:`~cdpr.workspace.obstacles.ObstacleInterference` checks
the cables and EE1 against them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, ClassVar

import numpy as np

from cdpr.checks import fields_equal, real_array, scalar, vector
from cdpr.errors import InvalidInputError
from cdpr.geometry import box_edges, segment_box_distance, segment_distance, segment_triangle_distance
from cdpr.rotations import euler_to_matrix

__all__ = ["OBSTACLE_KINDS", "Box", "Mesh", "Sphere"]

#: Triangles of a mesh taken at once by :meth:`Mesh.distance` (its temporaries scale with it).
_BLOCK = 16


def _name(value: Any) -> str:
    if not isinstance(value, str):
        raise InvalidInputError("obstacle.name", value, "a string (may be empty)")
    return value


class _Obstacle:
    """Equality by content (arrays element-wise), as the model classes; unhashable."""

    def __eq__(self, other: object) -> bool:
        return type(other) is type(self) and fields_equal(self, other)

    __hash__ = None  # type: ignore[assignment]

    def box_distance(self, center: Any, R: Any, half: Any) -> np.ndarray:
        """Distances [m] (n,) to solid boxes: centres (n, 3), axes ``R`` (n, 3, 3), ``half`` (3,).

        The closest pair of two convex polytopes (or a polytope and a triangle) is on an edge of
        one of them: the boxes' edges against this obstacle (:meth:`distance`), this obstacle's
        edges (``edges``) against the boxes.
        """
        c, R = np.asarray(center, dtype=float), np.asarray(R, dtype=float)
        E = np.einsum("nij,ekj->neki", R, box_edges(half)) + c[:, None, None]  # (n, 12, 2, 3) {F}
        own = self.distance(E[:, :, 0], E[:, :, 1]).min(-1)  # type: ignore[attr-defined]
        F = np.einsum("neki,nij->nekj", self.edges[None] - c[:, None, None], R)  # type: ignore[attr-defined]
        return np.minimum(own, segment_box_distance(F[:, :, 0], F[:, :, 1], half).min(-1))


@dataclass(frozen=True, eq=False)
class Box(_Obstacle):
    """A solid box: centre, edge lengths along its own axes and its rotation in {F}.

    Parameters
    ----------
    center
        Centre in {F} [m].
    size
        Edge lengths (x, y, z) along the box's axes [m], each > 0.
    euler
        Rotation of the box's axes in {F} [rad], ``(rx, ry, rz)`` with ``R = Rx Ry Rz`` as the
        platform's; zero (default): axis-aligned.
    name
        Optional label.
    """

    center: np.ndarray
    size: np.ndarray
    euler: np.ndarray = field(default_factory=lambda: np.zeros(3))
    name: str = ""
    kind: ClassVar[str] = "box"

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", vector("box.center", self.center))
        size = vector("box.size", self.size)
        if np.any(size <= 0):
            raise InvalidInputError("box.size", self.size, "three edge lengths > 0 [m]")
        object.__setattr__(self, "size", size)
        object.__setattr__(self, "euler", vector("box.euler", self.euler, unit="rad"))
        object.__setattr__(self, "name", _name(self.name))

    @cached_property
    def rotation(self) -> np.ndarray:
        """(3, 3) rotation: the box's axes as columns in {F}."""
        return np.asarray(euler_to_matrix(self.euler), dtype=float)

    def distance(self, p: Any, q: Any) -> np.ndarray:
        """Distances [m] (...) from segments ``p-q`` (..., 3) in {F} to the box (0 inside)."""
        c, R = self.center, self.rotation
        return segment_box_distance((np.asarray(p) - c) @ R, (np.asarray(q) - c) @ R,
                                    0.5 * self.size)

    @property
    def edges(self) -> np.ndarray:
        """The 12 edges (12, 2, 3) in {F} [m]."""
        return box_edges(0.5 * self.size) @ self.rotation.T + self.center


@dataclass(frozen=True, eq=False)
class Sphere(_Obstacle):
    """A solid sphere.

    Parameters
    ----------
    center
        Centre in {F} [m].
    radius
        Radius [m], > 0.
    name
        Optional label.
    """

    center: np.ndarray
    radius: float
    name: str = ""
    kind: ClassVar[str] = "sphere"

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", vector("sphere.center", self.center))
        object.__setattr__(self, "radius", scalar("sphere.radius", self.radius, "m", low=0.0,
                                                  strict=True))
        object.__setattr__(self, "name", _name(self.name))

    def distance(self, p: Any, q: Any) -> np.ndarray:
        """Distances [m] (...) from segments ``p-q`` (..., 3) in {F} to the sphere (0 inside)."""
        c = self.center
        return np.maximum(segment_distance(p, q, c, c) - self.radius, 0.0)

    def box_distance(self, center: Any, R: Any, half: Any) -> np.ndarray:
        """Distances [m] (n,) to solid boxes: centres (n, 3), axes ``R`` (n, 3, 3), ``half`` (3,)."""
        c = np.einsum("ni,nij->nj", self.center - np.asarray(center, dtype=float), R)
        return np.maximum(segment_box_distance(c, c, half) - self.radius, 0.0)


@dataclass(frozen=True, eq=False)
class Mesh(_Obstacle):
    """A triangle mesh: vertices in {F} and triangles by vertex index; a surface or a solid.

    Parameters
    ----------
    vertices
        (V, 3) vertices in {F} [m].
    triangles
        (T, 3) vertex indices (integers in [0, V)), T >= 1; no triangle of zero area.
    closed
        False (default): the triangles' surface only. True: a closed surface (every edge in
        exactly two triangles) bounding a solid; a point inside (winding number, the triangles'
        solid angles summed, Van Oosterom and Strackee 1983) is at distance 0.
    name
        Optional label.
    """

    vertices: np.ndarray
    triangles: np.ndarray
    closed: bool = False
    name: str = ""
    kind: ClassVar[str] = "mesh"

    def __post_init__(self) -> None:
        v = real_array(self.vertices)
        if v is None or v.ndim != 2 or v.shape[1] != 3 or len(v) < 3 or not np.all(np.isfinite(v)):
            raise InvalidInputError("mesh.vertices", self.vertices,
                                    "at least 3 vertices (V, 3) of finite numbers [m]")
        v.setflags(write=False)
        t = np.array(self.triangles, dtype=object)
        ok = t.ndim == 2 and t.shape[1] == 3 and len(t) >= 1 and all(
            isinstance(i, (int, np.integer)) and not isinstance(i, bool) for i in t.ravel())
        if not ok or not all(0 <= int(i) < len(v) for i in t.ravel()):
            raise InvalidInputError("mesh.triangles", self.triangles, "(T >= 1, 3) integer vertex"
                                    f" indices in [0, {len(v)})")
        t = t.astype(np.int64)
        corners = v[t]
        area = np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0],
                                       corners[:, 2] - corners[:, 0]), axis=-1)
        scale = max(float(np.ptp(v, axis=0).max()), 1e-300)
        if np.any(area <= 1e-12 * scale * scale):
            bad = int(np.flatnonzero(area <= 1e-12 * scale * scale)[0])
            raise InvalidInputError("mesh.triangles", t[bad].tolist(), f"triangle {bad} with a"
                                    " non-zero area (three vertices not on one line)")
        if not isinstance(self.closed, bool):
            raise InvalidInputError("mesh.closed", self.closed, "True or False")
        if self.closed:
            e = np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1)
            _, counts = np.unique(e, axis=0, return_counts=True)
            if np.any(counts != 2):
                raise InvalidInputError("mesh.closed", True, "a closed surface: every edge in"
                                        f" exactly two triangles ({int((counts != 2).sum())}"
                                        " edges are not), or closed = False")
        t.setflags(write=False)
        object.__setattr__(self, "vertices", v)
        object.__setattr__(self, "triangles", t)
        object.__setattr__(self, "name", _name(self.name))

    def distance(self, p: Any, q: Any) -> np.ndarray:
        """Distances [m] (...) from segments ``p-q`` (..., 3) in {F} to the mesh.

        To the nearest triangle; 0 where an end is inside a :attr:`closed` mesh (a segment
        crossing the surface is at distance 0 from a triangle).
        """
        T = self.vertices[self.triangles]
        p, q = np.asarray(p, dtype=float)[..., None, :], np.asarray(q, dtype=float)[..., None, :]
        out = np.full(np.broadcast_shapes(p.shape, q.shape)[:-2], np.inf)
        for k in range(0, len(T), _BLOCK):  # a block of triangles at a time: bounded memory
            B = T[k:k + _BLOCK]
            out = np.minimum(out, segment_triangle_distance(p, q, B[:, 0], B[:, 1], B[:, 2]).min(-1))
        if self.closed:
            out = np.where(self.inside(p[..., 0, :]) | self.inside(q[..., 0, :]), 0.0, out)
        return out

    def inside(self, x: Any) -> np.ndarray:
        """(...) bool: points ``x`` (..., 3) [m] inside the closed mesh (|winding number| > 1/2)."""
        T = self.vertices[self.triangles]
        x = np.asarray(x, dtype=float)[..., None, :]
        w = np.zeros(x.shape[:-2])
        for k in range(0, len(T), _BLOCK):
            A, B, C = (T[k:k + _BLOCK, i] - x for i in range(3))
            la, lb, lc = (np.linalg.norm(v, axis=-1) for v in (A, B, C))
            num = (A * np.cross(B, C)).sum(-1)
            den = la * lb * lc + (A * B).sum(-1) * lc + (B * C).sum(-1) * la + (C * A).sum(-1) * lb
            w += 2.0 * np.arctan2(num, den).sum(-1)  # each triangle's solid angle [sr]
        return np.abs(w) > 2.0 * np.pi

    @property
    def edges(self) -> np.ndarray:
        """Every triangle's three edges (3T, 2, 3) in {F} [m]."""
        T = self.vertices[self.triangles]
        return np.concatenate([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]])


#: Obstacle kinds by their model-file ``kind``.
OBSTACLE_KINDS: dict[str, type] = {"box": Box, "sphere": Sphere, "mesh": Mesh}
