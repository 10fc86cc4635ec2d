"""cdpr: cable-driven parallel robots with a reconfigurable end effector and compliant actuators."""

__version__ = "0.1.0"

from cdpr.errors import (
    CdprError,
    ConvergenceError,
    InfeasibleTensionError,
    InvalidInputError,
    ModelFileError,
    PhysicsError,
    SingularGeometryError,
    SlackCableError,
    UnknownMethodError,
    UnreachableError,
)
from cdpr.io.examples import example_names, load_example, load_model
from cdpr.io.model_file import load, loads, save
from cdpr.kinematics import robot_kinematics, structure_matrix
from cdpr.robot import Cable, CompliantActuator, Platform, Pose, Robot

__all__ = [
    "Cable",
    "CdprError",
    "CompliantActuator",
    "ConvergenceError",
    "InfeasibleTensionError",
    "InvalidInputError",
    "ModelFileError",
    "PhysicsError",
    "Platform",
    "Pose",
    "Robot",
    "SingularGeometryError",
    "SlackCableError",
    "UnknownMethodError",
    "UnreachableError",
    "__version__",
    "example_names",
    "load",
    "load_example",
    "load_model",
    "loads",
    "robot_kinematics",
    "save",
    "structure_matrix",
]
