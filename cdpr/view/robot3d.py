"""A 3-D picture of the whole robot at one pose, and its projection on workspace slices.

:func:`plot_robot` draws, in {F} [m]: the frame anchors and winch exits B, every cable as a
straight segment coloured by its tension (one colour bar for all), EE1 as the convex hull of its
attachment points (cables' attachments, each actuator's A and E), each rod from E to its end, node
C and EE2 (point D). Tensions come from :func:`cdpr.statics.equilibrium.solve_robot` (or an
equilibrium you pass). Every drawn element carries a ``gid`` naming it (``"cable:<name>"``,
``"spring:<actuator>"``, ``"winch:<actuator>"``, ``"plain:<actuator>"``, ``"rod:<actuator>"``,
``"C:<actuator>"``, ``"EE2:<actuator>"``, ``"anchors"``, ``"EE1"``), so the figure can be checked.

:func:`overlay_robot` draws the same segments projected on the plane of a 2-D axes, e.g. a
workspace slice of :func:`cdpr.workspace.plots.plot_map`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from cdpr.errors import InvalidInputError
from cdpr.figures import plt, save_figure
from cdpr.passive_wrench import spring_function
from cdpr.pose import Pose
from cdpr.robot import Robot
from cdpr.statics.equilibrium import solve_robot
from cdpr.statics.results import RobotEquilibrium

__all__ = ["RobotSegments", "hull_faces", "overlay_robot", "plot_robot", "robot_segments",
           "view_equilibrium"]

_AXES = {"x": 0, "y": 1, "z": 2}


@dataclass(frozen=True)
class RobotSegments:
    """Everything the view draws, in {F} [m], at one equilibrium.

    Attributes
    ----------
    segments
        ``(gid, start, end, tension)`` of every cable: ordinary cables from their anchor to their
        attachment on EE1; per actuator its winch cable B-C, spring branch C-A and plain cable C-D;
        each passive spring (``"passive:<name>"``) with its force ``K (l - l0)``. Tension [N]
        (NaN when unknown).
    anchors
        Frame anchors and winch exits, (k, 3).
    hull_points
        EE1's points (attachments, A, E) in {F}, (h, 3).
    rods
        ``(gid, E, end)`` of each rod (end = E + rod_length V).
    nodes
        ``(gid, point)`` of each node C and EE2's point D.
    """

    segments: tuple[tuple[str, np.ndarray, np.ndarray, float], ...]
    anchors: np.ndarray
    hull_points: np.ndarray
    rods: tuple[tuple[str, np.ndarray, np.ndarray], ...]
    nodes: tuple[tuple[str, np.ndarray], ...]


def robot_segments(robot: Robot, equilibrium: RobotEquilibrium) -> RobotSegments:
    """The segments, points and tensions of a robot at an equilibrium (:class:`RobotSegments`).

    Raises
    ------
    InvalidInputError
        ``robot`` not a Robot, or ``equilibrium`` not a
        :class:`~cdpr.statics.results.RobotEquilibrium` (e.g. a bare Pose: solve it first with
        :func:`cdpr.statics.solve_robot`).
    """
    if not isinstance(robot, Robot):
        raise InvalidInputError("robot", robot, "a cdpr.Robot")
    if not isinstance(equilibrium, RobotEquilibrium):
        raise InvalidInputError("equilibrium", equilibrium,
                                "a RobotEquilibrium (cdpr.statics.solve_robot(robot, pose, lE))")
    pose = equilibrium.pose
    segs: list[tuple[str, np.ndarray, np.ndarray, float]] = []
    for c in robot.cables:
        t = equilibrium.cable(c.name).tension
        segs.append((f"cable:{c.name}", c.anchor.copy(), pose.to_frame(c.attachment), float(t)))
    rods, nodes = [], []
    hull = [pose.to_frame(c.attachment) for c in robot.cables]
    for a, st in zip(robot.actuators, equilibrium.actuators, strict=True):
        C = np.asarray(st.C, dtype=float).reshape(3)
        A, E = pose.to_frame(a.A), pose.to_frame(a.E)
        V = pose.rotation @ a.rod_axis
        D = E + float(st.lE) * V
        segs += [
            (f"winch:{a.name}", a.B.copy(), C, float(equilibrium.cable(f"{a.name}/B-C").tension)),
            (f"spring:{a.name}", C, A, float(equilibrium.cable(f"{a.name}/C-A").tension)),
            (f"plain:{a.name}", C, D, float(equilibrium.cable(f"{a.name}/C-D").tension)),
        ]
        rods.append((f"rod:{a.name}", E, E + a.rod_length * V))
        nodes += [(f"C:{a.name}", C), (f"EE2:{a.name}", D)]
        hull += [A, E]
    if robot.springs:  # passive springs, "tension" their force K (l - l0) (< 0: pushing)
        forces = np.asarray(spring_function(robot)(pose.as_vector())[2], dtype=float).ravel()
        for sp, f in zip(robot.springs, forces, strict=True):
            segs.append((f"passive:{sp.name}", sp.anchor.copy(), pose.to_frame(sp.attachment),
                         float(f)))
            hull.append(pose.to_frame(sp.attachment))
    anchors = np.array([c.anchor for c in robot.cables] + [a.B for a in robot.actuators]
                       + [sp.anchor for sp in robot.springs])
    return RobotSegments(tuple(segs), anchors.reshape(-1, 3), np.array(hull).reshape(-1, 3),
                         tuple(rods), tuple(nodes))


def view_equilibrium(robot: Robot, pose: Pose | None, lE: Any, lB0: Any,
                     equilibrium: RobotEquilibrium | None) -> RobotEquilibrium:
    """The equilibrium drawn: ``equilibrium`` if given, else ``solve_robot`` (EE2 at mid-rod by default)."""
    if equilibrium is not None:
        if not isinstance(equilibrium, RobotEquilibrium):
            raise InvalidInputError("equilibrium", equilibrium, "a cdpr.statics.RobotEquilibrium")
        return equilibrium
    if robot.actuators and lE is None and lB0 is None:
        lE = {a.name: 0.5 * a.rod_length for a in robot.actuators}
    return solve_robot(robot, pose, lE=lE, lB0=lB0)


def hull_faces(points: np.ndarray) -> list[np.ndarray]:
    """Triangles of the 3-D convex hull, or one polygon when the points are (nearly) coplanar."""
    from scipy.spatial import ConvexHull, QhullError

    if len(points) < 3:
        return []
    centred = points - points.mean(axis=0)
    _, s, vt = np.linalg.svd(centred)
    if len(points) >= 4 and s[2] > 1e-9 * max(s[0], 1e-12):
        try:
            h = ConvexHull(points)
            return [points[f] for f in h.simplices]
        except QhullError:  # pragma: no cover - degenerate beyond the SVD test
            pass
    uv = centred @ vt[:2].T  # the best-fit plane
    try:
        h2 = ConvexHull(uv)
    except QhullError:
        return []
    return [points[h2.vertices]]


def plot_robot(
    robot: Robot | str,
    pose: Pose | None = None,
    *,
    lE: Any = None,
    lB0: Any = None,
    equilibrium: RobotEquilibrium | None = None,
    path: str | Path | None = None,
    cmap: str = "viridis",
    title: str = "",
) -> Any:
    """3-D figure of the robot at ``pose`` with its cables coloured by tension [N].

    Parameters
    ----------
    robot
        Robot, model file or built-in example name.
    pose
        EE1's pose (default: the model's).
    lE, lB0
        Each compliant actuator's target for :func:`~cdpr.statics.equilibrium.solve_robot`
        (default: EE2 at mid-rod, ``lE = rod_length / 2`` [m]).
    equilibrium
        An equilibrium already solved (then ``pose``, ``lE`` and ``lB0`` are ignored).
    path
        File to save to (PNG/PDF by suffix).
    cmap
        Matplotlib colour map of the tensions.
    title
        Figure title (default: model name, pose, feasibility).

    Returns
    -------
    matplotlib.figure.Figure
        With attributes ``robot_segments`` (:class:`RobotSegments`) and ``tension_mappable``
        (the colour bar's ``ScalarMappable``).

    Raises
    ------
    InvalidInputError, UnreachableError
        As :func:`~cdpr.statics.equilibrium.solve_robot`.
    """
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    from cdpr.io.examples import load_model

    robot = load_model(robot)
    eq = view_equilibrium(robot, pose, lE, lB0, equilibrium)
    segs = robot_segments(robot, eq)
    tensions = np.array([s[3] for s in segs.segments])
    finite = tensions[np.isfinite(tensions)]
    lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    if hi <= lo:
        lo, hi = lo - 0.5, hi + 0.5
    mappable = ScalarMappable(Normalize(lo, hi), plt.get_cmap(cmap))
    mappable.set_array(finite)
    fig = plt.figure(figsize=(7.5, 6.5))
    ax = fig.add_subplot(projection="3d")
    ax.scatter(*segs.anchors.T, marker="s", c="k", s=20, label="frame anchors", gid="anchors")
    for gid, p0, p1, t in segs.segments:
        xyz = np.array([p0, p1]).T
        if np.isfinite(t):
            ax.plot(*xyz, color=mappable.to_rgba(t), lw=2.0, gid=gid,
                    ls=":" if gid.startswith("passive:") else "-")  # passive springs dotted
        else:
            ax.plot(*xyz, color="0.6", lw=1.0, ls="--", gid=gid)
    faces = hull_faces(segs.hull_points)
    if faces:
        ax.add_collection3d(Poly3DCollection(faces, facecolor="tab:orange", alpha=0.35,
                                             edgecolor="tab:orange", gid="EE1"))
    for gid, p0, p1 in segs.rods:
        ax.plot(*np.array([p0, p1]).T, color="k", lw=3.0, gid=gid)
    for gid, p in segs.nodes:
        kind = gid.split(":")[0]
        ax.scatter(*p, marker="o" if kind == "C" else "D", s=40,
                   c="tab:red" if kind == "C" else "tab:blue", gid=gid,
                   label="node C" if kind == "C" else "EE2 (D)")
    allp = np.vstack([segs.anchors, segs.hull_points])
    span = np.ptp(allp, axis=0).max() / 2 or 1.0
    mid = (allp.max(axis=0) + allp.min(axis=0)) / 2
    ax.set_xlim(mid[0] - span, mid[0] + span)
    ax.set_ylim(mid[1] - span, mid[1] + span)
    ax.set_zlim(mid[2] - span, mid[2] + span)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    fig.colorbar(mappable, ax=ax, shrink=0.7, label="cable tension [N]")
    p = eq.pose.position
    fig.suptitle(title or f"{robot.name} at O' = ({p[0]:.3g}, {p[1]:.3g}, {p[2]:.3g}) m"
                 f" ({'feasible' if eq.feasible else 'infeasible'})")
    ax.legend(fontsize=7, loc="upper left")
    fig.robot_segments = segs
    fig.tension_mappable = mappable
    return save_figure(fig, path)


def overlay_robot(
    ax: Any,
    robot: Robot | str,
    pose: Pose | None = None,
    *,
    plane: str = "xy",
    lE: Any = None,
    lB0: Any = None,
    equilibrium: RobotEquilibrium | None = None,
    color: str = "tab:cyan",
) -> RobotSegments:
    """Draw the robot projected on a 2-D axes whose axes are two of x, y, z [m].

    Use it on a workspace slice (:func:`cdpr.workspace.plots.plot_map` returns the figure; pass
    ``fig.axes[0]`` and the slice's plane). Cables are drawn as thin lines, EE1's hull outline,
    rods, node C and EE2 as on :func:`plot_robot`, each with the same ``gid``.

    Parameters
    ----------
    ax
        A 2-D matplotlib axes.
    robot, pose, lE, lB0, equilibrium
        As :func:`plot_robot`.
    plane
        The axes' horizontal and vertical coordinates, e.g. ``"xy"`` or ``"xz"``.
    color
        Colour of the cables.

    Returns
    -------
    RobotSegments
        What was drawn (in {F}, before projection).

    Raises
    ------
    InvalidInputError
        If ``plane`` is not two distinct letters of ``xyz``.
    """
    from scipy.spatial import ConvexHull, QhullError

    from cdpr.io.examples import load_model

    if not (isinstance(plane, str) and len(plane) == 2 and set(plane) <= set(_AXES)
            and plane[0] != plane[1]):
        raise InvalidInputError("plane", plane, "two distinct letters of 'xyz', e.g. 'xy'")
    dh, dv = _AXES[plane[0]], _AXES[plane[1]]
    robot = load_model(robot)
    segs = robot_segments(robot, view_equilibrium(robot, pose, lE, lB0, equilibrium))
    for gid, p0, p1, _ in segs.segments:
        ax.plot([p0[dh], p1[dh]], [p0[dv], p1[dv]], "-", color=color, lw=0.8, gid=gid)
    pts = segs.hull_points[:, [dh, dv]]
    try:
        loop = pts[ConvexHull(pts).vertices]
        loop = np.vstack([loop, loop[:1]])
        ax.plot(loop[:, 0], loop[:, 1], "-", color="tab:orange", lw=1.5, gid="EE1")
    except (QhullError, ValueError):
        ax.plot(pts[:, 0], pts[:, 1], "o", color="tab:orange", gid="EE1")
    for gid, p0, p1 in segs.rods:
        ax.plot([p0[dh], p1[dh]], [p0[dv], p1[dv]], "-", color="k", lw=2.0, gid=gid)
    for gid, p in segs.nodes:
        ax.plot([p[dh]], [p[dv]], "o" if gid.startswith("C:") else "D", color="tab:red", gid=gid)
    return segs
