"""The whole robot's statics.

Wrench matrices of cables and compliant actuators, and the equilibrium of EE1 + EE2 with a
tension distribution.
"""

from cdpr.statics.balance import (
    balance_function,
    loaded_balance_function,
)
from cdpr.statics.equilibrium import (
    solve_robot,
)
from cdpr.statics.loaded import (
    ActuatorStates,
    actuator_solvers,
    actuator_states,
    loaded_wrenches,
    ordinary_system,
    per_actuator,
)
from cdpr.statics.results import (
    CABLE_KINDS,
    CableTension,
    RobotEquilibrium,
)
from cdpr.statics.wrench import (
    actuator_wrench,
    ee2_force,
    external_wrench,
    point_wrench,
    pose_array,
    reduce_to_pattern,
    robot_wrench_matrices,
)

__all__ = [
    "CABLE_KINDS",
    "ActuatorStates",
    "CableTension",
    "RobotEquilibrium",
    "actuator_solvers",
    "actuator_states",
    "actuator_wrench",
    "balance_function",
    "ee2_force",
    "external_wrench",
    "loaded_balance_function",
    "loaded_wrenches",
    "ordinary_system",
    "per_actuator",
    "point_wrench",
    "pose_array",
    "reduce_to_pattern",
    "robot_wrench_matrices",
    "solve_robot",
]
