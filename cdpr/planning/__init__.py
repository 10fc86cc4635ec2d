"""Path planning of EE2 along its rod: lE profiles, inverse paths with folds, optimal winch plans."""

from cdpr.planning.feasibility import robot_feasibility
from cdpr.planning.folds import fold_structure
from cdpr.planning.optimal import plan_optimal
from cdpr.planning.path import PathPlan, plan_path
from cdpr.planning.plots import plot_plan
from cdpr.planning.problem import OBJECTIVES, OptimalPlanner
from cdpr.planning.profiles import LEProfile, from_waypoints, paper_sweep, ramp
from cdpr.planning.results import WinchLimits, WinchPlan

__all__ = [
    "OBJECTIVES",
    "LEProfile",
    "OptimalPlanner",
    "PathPlan",
    "WinchLimits",
    "WinchPlan",
    "fold_structure",
    "from_waypoints",
    "paper_sweep",
    "plan_optimal",
    "plan_path",
    "plot_plan",
    "ramp",
    "robot_feasibility",
]
