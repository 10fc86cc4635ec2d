"""The robot drawn over a workspace hull: the 3-D hull's surface, or the planar polygon.

:func:`plot_hull` takes a hull of :mod:`cdpr.workspace` (anything with ``vertices`` (V, 3) and
triangles ``faces`` (F, 3), e.g. :func:`cdpr.workspace.robot_hull`; or ``vertices`` (V, 2) of a
planar polygon, :func:`cdpr.workspace.planar_hull`) and draws the robot at a pose over it: in
3-D the figure of :func:`cdpr.view.robot3d.plot_robot` with the hull's triangulated surface
(translucent, ``gid="hull"``); in 2-D the filled polygon (``gid="hull"``) under
:func:`cdpr.view.robot3d.overlay_robot` in the x-y plane.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from cdpr.errors import InvalidInputError
from cdpr.figures import plt, save_figure
from cdpr.pose import Pose
from cdpr.robot import Robot
from cdpr.statics.results import RobotEquilibrium
from cdpr.view.robot3d import overlay_robot, plot_robot

__all__ = ["hull_arrays", "plot_hull"]


def hull_arrays(hull: Any) -> tuple[np.ndarray, np.ndarray | None]:
    """A hull's vertices [m] and triangles: ``(V (n, 3), F (f, 3))``, or ``(V (n, 2), None)``.

    Raises
    ------
    InvalidInputError
        If ``hull`` is neither a 3-D hull (``vertices`` (V, 3), ``faces`` (F, 3)) nor a planar
        polygon (``vertices`` (V, 2)).
    """
    V = np.asarray(getattr(hull, "vertices", None), dtype=float)
    if V.ndim != 2 or V.shape[1] not in (2, 3) or len(V) < 3 or not np.all(np.isfinite(V)):
        raise InvalidInputError("hull", type(hull).__name__, "a hull with finite vertices (V, 3)"
                                " and faces, or a planar polygon's vertices (V, 2) [m]")
    if V.shape[1] == 2:
        return V, None
    F = np.asarray(getattr(hull, "faces", None))
    if F.ndim != 2 or F.shape[1] != 3 or not np.issubdtype(F.dtype, np.integer) or (
            F.size and (F.min() < 0 or F.max() >= len(V))):
        raise InvalidInputError("hull.faces", getattr(F, "shape", None),
                                "triangles (F, 3) of indices into the vertices")
    return V, F


def plot_hull(hull: Any, robot: Robot | str, pose: Pose | None = None, *, lE: Any = None,
              lB0: Any = None, equilibrium: RobotEquilibrium | None = None,
              path: str | Path | None = None, color: str = "tab:green", alpha: float = 0.15,
              title: str = "") -> Any:
    """The robot at ``pose`` drawn over a workspace hull (3-D surface or planar polygon).

    Parameters
    ----------
    hull
        A 3-D hull (``vertices`` (V, 3) [m], ``faces`` (F, 3)) or a planar one (``vertices``
        (V, 2) [m] in {F}'s x-y plane).
    robot, pose, lE, lB0, equilibrium
        As :func:`cdpr.view.robot3d.plot_robot` (default pose: the model's).
    path
        File to save to (PNG/PDF by suffix).
    color, alpha
        The hull's colour and opacity.
    title
        Figure title (default: the robot's name and the hull's volume or area).

    Returns
    -------
    matplotlib.figure.Figure
        With ``robot_segments`` (what was drawn of the robot) and ``hull_artist`` (the surface
        or polygon).

    Raises
    ------
    InvalidInputError
        If ``hull`` has neither form.
    """
    V, F = hull_arrays(hull)
    if F is not None:
        from mpl_toolkits.mplot3d.art3d import Poly3DCollection

        fig = plot_robot(robot, pose, lE=lE, lB0=lB0, equilibrium=equilibrium, title=title)
        ax = fig.axes[0]
        art = Poly3DCollection(V[F], facecolor=color, edgecolor=color, linewidths=0.2,
                               alpha=alpha, gid="hull")
        ax.add_collection3d(art)
        lims = np.array([ax.get_xlim(), ax.get_ylim(), ax.get_zlim()])
        lo, hi = np.minimum(lims[:, 0], V.min(axis=0)), np.maximum(lims[:, 1], V.max(axis=0))
        span, mid = float(np.max(hi - lo)) / 2, (hi + lo) / 2
        ax.set_xlim(mid[0] - span, mid[0] + span)
        ax.set_ylim(mid[1] - span, mid[1] + span)
        ax.set_zlim(mid[2] - span, mid[2] + span)
        size = f"volume {getattr(hull, 'volume', float('nan')):.4g} m^3"
    else:
        fig, ax = plt.subplots(figsize=(5.5, 5.0))
        loop = np.vstack([V, V[:1]])
        art = ax.fill(loop[:, 0], loop[:, 1], color=color, alpha=max(alpha, 0.3), gid="hull",
                      label="workspace")[0]
        segs = overlay_robot(ax, robot, pose, plane="xy", lE=lE, lB0=lB0,
                             equilibrium=equilibrium)
        fig.robot_segments = segs
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        size = f"area {getattr(hull, 'area', float('nan')):.4g} m^2"
    if not title:
        name = getattr(robot, "name", str(robot))
        fig.suptitle(f"{name}: workspace hull, {size}")
    fig.hull_artist = art
    return save_figure(fig, path)
