"""An independent multibody check of the compliant actuator in MuJoCo (optional extra)."""

from cdpr.mujoco.check import ramp, settle, sweep
from cdpr.mujoco.model import DEFAULT_TOLERANCE, MujocoActuatorModel
from cdpr.mujoco.results import MujocoEquilibrium, RampResult, to_equilibrium_result
from cdpr.mujoco.runtime import MujocoNotInstalledError, mujoco_version

__all__ = [
    "DEFAULT_TOLERANCE",
    "MujocoActuatorModel",
    "MujocoEquilibrium",
    "MujocoNotInstalledError",
    "RampResult",
    "mujoco_version",
    "ramp",
    "settle",
    "sweep",
    "to_equilibrium_result",
]
