"""Path planning of EE2 along its rod: lE profiles, inverse paths with folds, optimal winch plans."""

from cdpr.planning.feasibility import (
    cable_margin,
    robot_feasibility,
    spring_range_margin,
    tension_start,
)
from cdpr.planning.folds import (
    Branch,
    FoldStructure,
    fold_structure,
)
from cdpr.planning.optimal import (
    CONSTRAINT_TOL,
    IPOPT_OK,
    TRACK_TOL,
    naive_duration,
    plan_optimal,
)
from cdpr.planning.path import (
    BRANCH_POLICIES,
    FoldCrossing,
    PathPlan,
    plan_path,
)
from cdpr.planning.plots import (
    plot_plan,
)
from cdpr.planning.problem import (
    IPOPT_OPTIONS,
    OBJECTIVES,
    WARM_START_OPTIONS,
    OptimalPlanner,
    optimal_planner,
)
from cdpr.planning.profiles import (
    DT,
    PAPER_WINCH_SPEED,
    LEProfile,
    from_waypoints,
    paper_sweep,
    ramp,
)
from cdpr.planning.results import (
    IPOPT_STATUS_MEANINGS,
    WinchLimits,
    WinchPlan,
    ipopt_status_meaning,
)

__all__ = [
    "BRANCH_POLICIES",
    "CONSTRAINT_TOL",
    "DT",
    "IPOPT_OK",
    "IPOPT_OPTIONS",
    "IPOPT_STATUS_MEANINGS",
    "OBJECTIVES",
    "PAPER_WINCH_SPEED",
    "TRACK_TOL",
    "WARM_START_OPTIONS",
    "Branch",
    "FoldCrossing",
    "FoldStructure",
    "LEProfile",
    "OptimalPlanner",
    "PathPlan",
    "WinchLimits",
    "WinchPlan",
    "cable_margin",
    "fold_structure",
    "from_waypoints",
    "ipopt_status_meaning",
    "naive_duration",
    "optimal_planner",
    "paper_sweep",
    "plan_optimal",
    "plan_path",
    "plot_plan",
    "ramp",
    "robot_feasibility",
    "spring_range_margin",
    "tension_start",
]
