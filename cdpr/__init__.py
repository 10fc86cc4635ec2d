"""cdpr: cable-driven parallel robots with a reconfigurable end effector and compliant actuators.

This face re-exports the core (models, model files, kinematics, errors); each subpackage
(:mod:`cdpr.actuator`, :mod:`cdpr.tensions`, :mod:`cdpr.statics`, :mod:`cdpr.planning`,
:mod:`cdpr.workspace`, :mod:`cdpr.paper`, :mod:`cdpr.mujoco`, :mod:`cdpr.cli`) has its own face.
Importing cdpr registers the paper's scheme as the solver methods ``"paper"`` and ``"fixed-point"``.
"""

__version__ = "0.1.0"

import cdpr.paper  # noqa: F401  (the composition root: registers the paper's methods)
from cdpr.cable import Cable
from cdpr.errors import (
    CdprError,
    ConvergenceError,
    DataFileError,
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
from cdpr.kinematics import robot_kinematics
from cdpr.pose import Pose
from cdpr.robot import CompliantActuator, Platform, Robot

__all__ = [
    "Cable",
    "CdprError",
    "CompliantActuator",
    "ConvergenceError",
    "DataFileError",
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
]
