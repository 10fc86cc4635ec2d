"""An interactive 3-D view of the robot in one HTML file (plotly, the optional ``view`` extra).

:func:`html_view` writes the robot at a pose as a self-contained HTML page (plotly.js embedded,
so it opens without a network): the frame anchors and winch exits, every cable coloured by its
tension [N] (one colour bar), EE1's hull, each rod, node C and EE2 (point D) with the compliant
actuator's branches B-C, C-A, C-D, and optionally a workspace hull's surface
(:func:`cdpr.workspace.robot_hull`; a planar polygon is drawn in the plane of the pose) and the
feasible poses of a :class:`~cdpr.workspace.result.WorkspaceMap`. The geometry is
:func:`cdpr.view.robot3d.robot_segments`' (the same segments as :func:`~cdpr.view.robot3d.plot_robot`),
the tensions :func:`cdpr.statics.equilibrium.solve_robot`'s. :func:`plotly_figure` returns the
``plotly.graph_objects.Figure`` itself; every trace is named by the ``gid`` of the matplotlib
view (``"cable:<name>"``, ``"winch:<actuator>"``, ``"spring:<actuator>"``, ``"plain:<actuator>"``,
``"rod:<actuator>"``, ``"C:<actuator>"``, ``"EE2:<actuator>"``, ``"anchors"``, ``"EE1"``,
``"hull"``, ``"map"``) in its ``meta``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from cdpr.errors import CdprError, InvalidInputError
from cdpr.pose import Pose
from cdpr.robot import Robot
from cdpr.statics.results import RobotEquilibrium
from cdpr.view.hulls import hull_arrays
from cdpr.view.robot3d import RobotSegments, hull_faces, robot_segments, view_equilibrium

__all__ = ["DIV_ID", "PlotlyNotInstalledError", "html_view", "plotly_figure"]

#: The ``id`` of the plot's ``<div>`` in the HTML page.
DIV_ID = "cdpr-view"


class PlotlyNotInstalledError(CdprError, ImportError):
    """plotly (the optional ``view`` extra) is not installed."""


def import_plotly() -> Any:
    """``plotly.graph_objects`` (PlotlyNotInstalledError, with the install command, without it)."""
    try:
        import plotly.graph_objects as go
    except ImportError as exc:
        raise PlotlyNotInstalledError(
            'the interactive view (cdpr.view.html_view, cdpr show --html) needs plotly:'
            ' pip install "cdpr[view]"') from exc
    return go


def _line(go: Any, gid: str, p0: np.ndarray, p1: np.ndarray, color: str, width: float,
          text: str, dash: str = "solid", legend: str | None = None) -> Any:
    xyz = np.array([p0, p1]).T
    return go.Scatter3d(x=xyz[0], y=xyz[1], z=xyz[2], mode="lines", name=legend or gid,
                        meta=gid, line={"color": color, "width": width, "dash": dash},
                        hovertext=text, hoverinfo="text", showlegend=legend is not None,
                        legendgroup=legend)


def _mesh(go: Any, gid: str, triangles: list[np.ndarray], color: str, opacity: float,
          name: str) -> Any:
    """A Mesh3d of triangles or polygons (each a (k, 3) array, fanned from its first point)."""
    pts, ijk = [], []
    for poly in triangles:
        base = sum(len(p) for p in pts)
        pts.append(poly)
        ijk += [(base, base + j, base + j + 1) for j in range(1, len(poly) - 1)]
    P, T = np.vstack(pts), np.array(ijk, dtype=int)
    return go.Mesh3d(x=P[:, 0], y=P[:, 1], z=P[:, 2], i=T[:, 0], j=T[:, 1], k=T[:, 2],
                     color=color, opacity=opacity, name=name, meta=gid, showlegend=True,
                     hoverinfo="name", flatshading=True)


def _map_points(wmap: Any, max_points: int) -> tuple[np.ndarray, np.ndarray]:
    """Feasible positions of a map [m] (every ``stride``-th when more than ``max_points``)."""
    try:
        P = np.asarray(wmap.grid.poses(), dtype=float)
        ok = np.asarray(wmap.feasible, dtype=bool).reshape(-1)
        margin = np.asarray(wmap.margin, dtype=float).reshape(-1)
    except (AttributeError, TypeError, ValueError):
        raise InvalidInputError("wmap", type(wmap).__name__, "a cdpr.workspace.WorkspaceMap"
                                ) from None
    if P.shape != (ok.size, 12) or margin.size != ok.size:
        raise InvalidInputError("wmap", type(wmap).__name__, "a WorkspaceMap whose feasible"
                                " and margin arrays match its grid")
    idx = np.flatnonzero(ok)
    if idx.size > max_points:
        idx = idx[:: int(np.ceil(idx.size / max_points))]
    return P[idx, :3], margin[idx]


def _robot_traces(go: Any, segs: RobotSegments, cmap: str) -> tuple[list[Any], float, float]:
    from plotly.colors import sample_colorscale

    tensions = np.array([s[3] for s in segs.segments])
    finite = tensions[np.isfinite(tensions)]
    lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    if hi <= lo:
        lo, hi = lo - 0.5, hi + 0.5
    A = segs.anchors
    traces = [go.Scatter3d(x=A[:, 0], y=A[:, 1], z=A[:, 2], mode="markers", name="frame anchors",
                           meta="anchors", marker={"symbol": "square", "size": 4, "color": "black"})]
    for gid, p0, p1, t in segs.segments:
        if np.isfinite(t):
            color = sample_colorscale(cmap, [(t - lo) / (hi - lo)])[0]
            traces.append(_line(go, gid, p0, p1, color, 6, f"{gid}: {t:.4g} N"))
        else:
            traces.append(_line(go, gid, p0, p1, "grey", 3, f"{gid}: tension unknown", "dash"))
    faces = hull_faces(segs.hull_points)
    if faces:
        traces.append(_mesh(go, "EE1", faces, "orange", 0.5, "EE1"))
    for gid, p0, p1 in segs.rods:
        traces.append(_line(go, gid, p0, p1, "black", 9, gid, legend=None))
    for gid, p in segs.nodes:
        is_c = gid.startswith("C:")
        traces.append(go.Scatter3d(
            x=[p[0]], y=[p[1]], z=[p[2]], mode="markers", name=gid, meta=gid,
            marker={"symbol": "circle" if is_c else "diamond", "size": 5,
                    "color": "red" if is_c else "blue"},
            hovertext=f"{'node C' if is_c else 'EE2 (D)'} {gid.split(':', 1)[1]}",
            hoverinfo="text"))
    # an invisible marker carrying the tensions' colour bar
    mid = segs.hull_points.mean(axis=0) if len(segs.hull_points) else A.mean(axis=0)
    traces.append(go.Scatter3d(
        x=[mid[0]], y=[mid[1]], z=[mid[2]], mode="markers", showlegend=False, hoverinfo="skip",
        meta="colorbar", marker={"size": 0.1, "opacity": 0, "color": [lo], "cmin": lo,
                                 "cmax": hi, "colorscale": cmap, "showscale": True,
                                 "colorbar": {"title": {"text": "tension [N]"}}}))
    return traces, lo, hi


def plotly_figure(
    robot: Robot | str,
    pose: Pose | None = None,
    *,
    lE: Any = None,
    lB0: Any = None,
    equilibrium: RobotEquilibrium | None = None,
    hull: Any = None,
    wmap: Any = None,
    max_points: int = 20000,
    cmap: str = "Viridis",
    title: str = "",
) -> Any:
    """The interactive figure of :func:`html_view` (a ``plotly.graph_objects.Figure``).

    Parameters
    ----------
    robot, pose, lE, lB0, equilibrium, hull, wmap, max_points, cmap, title
        As :func:`html_view`.

    Returns
    -------
    plotly.graph_objects.Figure
        Its traces' ``meta`` name what each draws: the robot's are the segments and points
        of :func:`~cdpr.view.robot3d.robot_segments` at the equilibrium.

    Raises
    ------
    PlotlyNotInstalledError
        Without plotly.
    InvalidInputError, UnreachableError
        As :func:`~cdpr.statics.equilibrium.solve_robot`; a ``hull`` or ``wmap`` of the wrong
        kind, ``max_points`` not a positive integer.
    """
    from cdpr.io.examples import load_model

    if not (isinstance(max_points, int) and not isinstance(max_points, bool) and max_points > 0):
        raise InvalidInputError("max_points", max_points, "a positive integer")
    go = import_plotly()
    robot = load_model(robot)
    eq = view_equilibrium(robot, pose, lE, lB0, equilibrium)
    segs = robot_segments(robot, eq)
    traces, _, _ = _robot_traces(go, segs, cmap)
    if hull is not None:
        V, F = hull_arrays(hull)
        if F is None:  # a planar polygon, drawn in the plane of EE1's pose
            loop = np.column_stack([V, np.full(len(V), eq.pose.position[2])])
            traces.append(_mesh(go, "hull", [loop], "green", 0.25,
                                f"hull (area {getattr(hull, 'area', float('nan')):.4g} m^2)"))
        else:
            traces.append(_mesh(go, "hull", list(V[F]), "green", 0.2,
                                f"hull (volume {getattr(hull, 'volume', float('nan')):.4g} m^3)"))
    if wmap is not None:
        X, margin = _map_points(wmap, max_points)
        traces.append(go.Scatter3d(
            x=X[:, 0], y=X[:, 1], z=X[:, 2], mode="markers", meta="map",
            name=f"feasible poses ({len(X)})", marker={"size": 2, "color": "seagreen",
                                                         "opacity": 0.5},
            hovertext=[f"margin {m:.4g} N" for m in margin], hoverinfo="text"))
    p = eq.pose.position
    fig = go.Figure(traces)
    fig.update_layout(
        title=title or f"{robot.name} at O' = ({p[0]:.3g}, {p[1]:.3g}, {p[2]:.3g}) m"
        f" ({'feasible' if eq.feasible else 'infeasible'})",
        scene={"aspectmode": "data", "xaxis_title": "x [m]", "yaxis_title": "y [m]",
               "zaxis_title": "z [m]"},
        legend={"x": 0, "y": 1}, margin={"l": 0, "r": 0, "t": 40, "b": 0})
    return fig


def html_view(
    robot: Robot | str,
    pose: Pose | None = None,
    *,
    lE: Any = None,
    lB0: Any = None,
    equilibrium: RobotEquilibrium | None = None,
    hull: Any = None,
    wmap: Any = None,
    path: str | Path = "robot.html",
    max_points: int = 20000,
    cmap: str = "Viridis",
    title: str = "",
) -> Path:
    """Write an interactive 3-D view of the robot at ``pose`` to a self-contained HTML file.

    Parameters
    ----------
    robot, pose, lE, lB0, equilibrium
        As :func:`cdpr.view.robot3d.plot_robot`: the robot (or a model file or example name),
        EE1's pose (default: the model's), each compliant actuator's target (default: EE2 at
        mid-rod) or an equilibrium already solved.
    hull
        Optional workspace hull drawn as a translucent surface: a 3-D hull (``vertices`` (V, 3)
        [m], ``faces`` (F, 3), e.g. :func:`cdpr.workspace.robot_hull`) or a planar polygon
        (``vertices`` (V, 2), :func:`cdpr.workspace.planar_hull`).
    wmap
        Optional :class:`~cdpr.workspace.result.WorkspaceMap`: its feasible positions as points
        (hover: the capacity margin [N]).
    path
        The HTML file to write (``.html`` or ``.htm``).
    max_points
        Most map points drawn (every k-th feasible pose beyond it).
    cmap
        Plotly colour scale of the tensions.
    title
        Page title (default: model name, pose, feasibility).

    Returns
    -------
    pathlib.Path
        The file written (plotly.js embedded: it opens without a network).

    Raises
    ------
    PlotlyNotInstalledError
        Without plotly (``pip install "cdpr[view]"``).
    InvalidInputError, UnreachableError
        As :func:`plotly_figure`; a ``path`` that is not an ``.html`` file.
    """
    target = Path(path)
    if target.suffix.lower() not in (".html", ".htm"):
        raise InvalidInputError("path", str(path), "an .html file")
    fig = plotly_figure(robot, pose, lE=lE, lB0=lB0, equilibrium=equilibrium, hull=hull,
                        wmap=wmap, max_points=max_points, cmap=cmap, title=title)
    fig.write_html(target, include_plotlyjs=True, full_html=True, div_id=DIV_ID)
    return target
