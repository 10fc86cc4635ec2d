"""Tension-feasibility maps over grids of poses."""

from cdpr.workspace.chunks import (
    REASONS,
    TIE_RTOL,
    Reason,
    evaluate_chunk,
    limit_cable,
)
from cdpr.workspace.criteria import (
    CableInterference,
    PlatformInterference,
    WrenchClosure,
    WrenchFeasible,
    cable_segments,
    check_criteria,
    first_failure,
    segment_distance,
    with_lE,
)
from cdpr.workspace.grid import (
    PoseGrid,
    WorkspaceSettings,
    outside_frame,
)
from cdpr.workspace.hull import (
    Hull,
    OrientationWorkspace,
    orientation_workspace,
    ray_hull,
    robot_hull,
    sphere_directions,
    total_workspace,
)
from cdpr.workspace.hull2d import (
    Hull2D,
    planar_hull,
    ray_polygon,
)
from cdpr.workspace.map import (
    CHUNK_SLACK,
    chunk_bounds,
    compute_map,
)
from cdpr.workspace.plots import (
    plot_map,
)
from cdpr.workspace.result import (
    WorkspaceMap,
)

__all__ = [
    "CHUNK_SLACK",
    "REASONS",
    "TIE_RTOL",
    "CableInterference",
    "Hull",
    "Hull2D",
    "OrientationWorkspace",
    "PlatformInterference",
    "PoseGrid",
    "Reason",
    "WorkspaceMap",
    "WorkspaceSettings",
    "WrenchClosure",
    "WrenchFeasible",
    "cable_segments",
    "check_criteria",
    "chunk_bounds",
    "compute_map",
    "evaluate_chunk",
    "first_failure",
    "limit_cable",
    "orientation_workspace",
    "outside_frame",
    "planar_hull",
    "plot_map",
    "ray_hull",
    "ray_polygon",
    "robot_hull",
    "segment_distance",
    "sphere_directions",
    "total_workspace",
    "with_lE",
]
