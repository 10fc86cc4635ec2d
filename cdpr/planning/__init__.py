"""Path planning of EE2 along its rod: lE profiles, inverse paths with folds, optimal winch plans."""

from cdpr.planning.folds import (
    Branch,
    FoldStructure,
    fold_structure,
)
from cdpr.planning.optimal import (
    CONSTRAINT_TOL,
    IPOPT_OK,
    IPOPT_OPTIONS,
    OBJECTIVES,
    OptimalPlanner,
    naive_duration,
    plan_optimal,
    robot_feasibility,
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
from cdpr.planning.profiles import (
    DT,
    PAPER_WINCH_SPEED,
    LEProfile,
    from_waypoints,
    paper_sweep,
    ramp,
)
from cdpr.planning.results import (
    WinchLimits,
    WinchPlan,
)

__all__ = [
    "BRANCH_POLICIES",
    "CONSTRAINT_TOL",
    "DT",
    "IPOPT_OK",
    "IPOPT_OPTIONS",
    "OBJECTIVES",
    "PAPER_WINCH_SPEED",
    "Branch",
    "FoldCrossing",
    "FoldStructure",
    "LEProfile",
    "OptimalPlanner",
    "PathPlan",
    "WinchLimits",
    "WinchPlan",
    "fold_structure",
    "from_waypoints",
    "naive_duration",
    "paper_sweep",
    "plan_optimal",
    "plan_path",
    "plot_plan",
    "ramp",
    "robot_feasibility",
]
