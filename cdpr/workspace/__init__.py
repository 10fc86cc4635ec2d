"""Tension-feasibility maps over grids of poses."""

from cdpr.workspace.chunks import (
    REASONS,
    Reason,
    evaluate_chunk,
)
from cdpr.workspace.grid import (
    PoseGrid,
    WorkspaceSettings,
    outside_frame,
)
from cdpr.workspace.map import (
    compute_map,
)
from cdpr.workspace.plots import (
    plot_map,
)
from cdpr.workspace.result import (
    WorkspaceMap,
)

__all__ = [
    "REASONS",
    "PoseGrid",
    "Reason",
    "WorkspaceMap",
    "WorkspaceSettings",
    "compute_map",
    "evaluate_chunk",
    "outside_frame",
    "plot_map",
]
