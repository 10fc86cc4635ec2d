r"""Workspace criteria against obstacles: the cables and EE1 clear of boxes, spheres and meshes.

Criteria as in :mod:`cdpr.workspace.criteria` (a ``name`` and ``evaluate(robot, P) -> (n,)
bool`` over poses ``P`` (n, 12) ``[O'(3), R(9, column-major)]``), usable in
:func:`cdpr.workspace.map.compute_map` (``criteria=``) and the hulls. The obstacles are the
robot's own (:attr:`cdpr.robot.Robot.obstacles`, the model file's ``[[obstacles]]``) or given;
the distances are exact (:mod:`cdpr.geometry`), vectorised over poses, and a pose passes only
where every distance exceeds the clearance (touching interferes).

:class:`ObstacleInterference` checks every cable segment (anchor or pulley exit to attachment; a
compliant actuator's B-C, C-A, C-D through its solved node C) and, when given, EE1 as points or a
solid box in {M}, against every obstacle.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from cdpr.actuator.core import FORCE_TOL
from cdpr.errors import InvalidInputError
from cdpr.kinematics import pulley_exit
from cdpr.obstacles import Box, Mesh, Sphere
from cdpr.robot import Robot
from cdpr.workspace.criteria import cable_segments

__all__ = ["ObstacleInterference", "robot_cable_segments"]


def _obstacles(value: Any, robot: Robot) -> tuple[Any, ...]:
    items = robot.obstacles if value is None else (
        (value,) if isinstance(value, (Box, Sphere, Mesh)) else tuple(value))
    for i, o in enumerate(items):
        if not isinstance(o, (Box, Sphere, Mesh)):
            raise InvalidInputError(f"obstacles[{i}]", o, "a cdpr.obstacles Box, Sphere or Mesh")
    if not items:
        raise InvalidInputError("obstacles", value, f"at least one obstacle (robot {robot.name!r}"
                                " declares none: [[obstacles]] in its model file, or obstacles=)")
    return items


def robot_cable_segments(robot: Robot, P: np.ndarray, lE: Any = None, tol: float = FORCE_TOL
                         ) -> tuple[np.ndarray, np.ndarray, tuple[str, ...], np.ndarray]:
    """Every straight cable (n, s, 3) [m] in {F}: ends ``a``, ``b``, names and (n,) solved mask.

    The ordinary cables (:func:`cable_segments`), then per compliant actuator its winch cable
    B-C (from B's pulley exit when modelled), spring branch C-A and plain branch C-D, with C and
    D of its inverse equilibrium at target ``lE`` [m] (:func:`cdpr.statics.loaded.actuator_states`);
    where an actuator has no valid equilibrium the mask is False and its segments are NaN.
    """
    a, b = cable_segments(robot, P) if robot.cables else (np.zeros((len(P), 0, 3)),) * 2
    names = [c.name for c in robot.cables]
    ok = np.ones(len(P), bool)
    if robot.actuators:
        from cdpr.statics.loaded import actuator_states

        if lE is None:
            raise InvalidInputError("lE", None, "each compliant actuator's target lE [m] for the"
                                    f" actuators' branches of {robot.name!r}")
        st = actuator_states(robot, P, lE, tol=tol)
        ok = st.valid.all(axis=0)
        R = P[:, 3:12].reshape(-1, 3, 3).transpose(0, 2, 1)
        starts, ends = [a], [b]
        for j, act in enumerate(robot.actuators):
            C = np.where(ok[:, None], st.C[j], np.nan)
            B = np.broadcast_to(act.B, C.shape)
            if act.pulley is not None and ok.any():
                B = np.full(C.shape, np.nan)
                B[ok] = pulley_exit(act.B, *act.pulley, C[ok])[0]
            A = P[:, :3] + R @ act.A
            starts.append(np.stack([B, C, C], axis=1))
            ends.append(np.stack([C, A, np.where(ok[:, None], st.D[j], np.nan)], axis=1))
            names += [f"{act.name}/B-C", f"{act.name}/C-A", f"{act.name}/C-D"]
        a, b = np.concatenate(starts, axis=1), np.concatenate(ends, axis=1)
    return a, b, tuple(names), ok


@dataclass(frozen=True)
class ObstacleInterference:
    """The cables and/or EE1 stay more than ``clearance`` [m] from every obstacle.

    A pose passes where every distance exceeds the clearance: touching interferes.

    Attributes
    ----------
    clearance
        Smallest allowed distance [m] between a cable's centre line (or EE1) and an obstacle
        (a cable of diameter d: at least d / 2).
    obstacles
        Obstacles (:mod:`cdpr.obstacles`), or None: the robot's own (``robot.obstacles``).
    platform
        EE1's shape in {M}, checked when given: points (k, 3) [m] (its corners,
        attachments...), or a solid :class:`cdpr.obstacles.Box` in {M} (centre, size and euler
        relative to {M}). None (default): EE1 is not checked.
    cables
        Check every cable (:func:`robot_cable_segments`); False: EE1 only.
    lE, actuator_tol
        Robots with compliant actuators (cables checked): the targets that place each
        actuator's node C and EE2 (as :class:`~cdpr.workspace.criteria.WrenchFeasible`; filled
        in by the map and the hull) and the residual tolerance. A pose where an actuator has no
        valid equilibrium fails.
    name
        Label recorded in maps and hulls (name two instances apart to tell cables and EE1).
    """

    clearance: float = 0.0
    obstacles: Any = None
    platform: Any = None
    cables: bool = True
    lE: Any = None
    actuator_tol: float = FORCE_TOL
    name: str = "obstacle interference"

    def __post_init__(self) -> None:
        if self.platform is not None and not isinstance(self.platform, Box):
            pts = np.asarray(self.platform, dtype=float) if np.ndim(self.platform) == 2 else None
            if pts is None or pts.shape[1] != 3 or not len(pts) or not np.all(np.isfinite(pts)):
                raise InvalidInputError("platform", self.platform, "EE1's points (k, 3) in {M}"
                                        " [m], a cdpr.obstacles.Box in {M}, or None")
            pts.setflags(write=False)
            object.__setattr__(self, "platform", pts)
        if not isinstance(self.cables, bool) or (not self.cables and self.platform is None):
            raise InvalidInputError("cables", self.cables, "True, or False with a platform= to"
                                    " check (something to check)")
        object.__setattr__(self, "clearance", _clearance(self.clearance))

    def cable_distances(self, robot: Robot, P: np.ndarray) -> np.ndarray:
        """(n, s, K) distances [m] of the s cables (:func:`robot_cable_segments`) to K obstacles."""
        obstacles = _obstacles(self.obstacles, robot)
        a, b, _, _ = robot_cable_segments(robot, P, self.lE, self.actuator_tol)
        return np.stack([o.distance(a, b) for o in obstacles], axis=-1)

    def platform_distances(self, robot: Robot, P: np.ndarray) -> np.ndarray:
        """(n, K) distances [m] from EE1 (:attr:`platform`) at poses ``P`` to the K obstacles."""
        obstacles = _obstacles(self.obstacles, robot)
        if self.platform is None:
            raise InvalidInputError("platform", None, "EE1's points or box in {M}")
        R = P[:, 3:12].reshape(-1, 3, 3).transpose(0, 2, 1)
        if isinstance(self.platform, np.ndarray):
            X = P[:, None, :3] + np.einsum("nij,kj->nki", R, self.platform)
            return np.stack([o.distance(X, X).min(-1) for o in obstacles], axis=-1)
        box = self.platform
        c, RB, half = P[:, :3] + R @ box.center, R @ box.rotation, 0.5 * box.size
        return np.stack([o.box_distance(c, RB, half) for o in obstacles], axis=-1)

    def evaluate(self, robot: Robot, P: np.ndarray) -> np.ndarray:
        """(n,) bool: True where nothing checked comes within ``clearance`` of an obstacle."""
        ok = np.ones(len(P), bool)
        if self.platform is not None:
            ok &= np.all(self.platform_distances(robot, P) > self.clearance, axis=1)
        if self.cables:  # NaN (an actuator without equilibrium) fails
            ok &= np.all(self.cable_distances(robot, P) > self.clearance, axis=(1, 2))
        return ok


def _clearance(value: Any) -> float:
    if isinstance(value, bool) or not (isinstance(value, (int, float)) and np.isfinite(value)
                                       and value >= 0):
        raise InvalidInputError("clearance", value, "a finite clearance >= 0 [m]")
    return float(value)
