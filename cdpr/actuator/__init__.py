"""The compliant actuator's equilibrium.

One symbolic model, its solver, batches, trajectories, compiled calls, sensitivities, results
and plots.
"""

from __future__ import annotations

from cdpr.actuator.batch import (
    Characteristic,
    batch,
    characteristic,
    trajectory,
)
from cdpr.actuator.compiled import (
    BufferedSolver,
    c_compiler,
    compile_function,
)
from cdpr.actuator.model import (
    EQUATIONS,
    MODES,
    STATE,
    ActuatorModel,
    Mode,
)
from cdpr.actuator.plots import (
    plot_sweep,
)
from cdpr.actuator.results import (
    VALIDITY_FLAGS,
    EquilibriumResult,
)
from cdpr.actuator.sensitivity import (
    SENSOR_COUNT,
    WINCH_COUNT,
    Sensitivity,
    sensitivity,
)
from cdpr.actuator.solver import (
    FORCE_TOL,
    ActuatorSolver,
)

__all__ = [
    "EQUATIONS",
    "FORCE_TOL",
    "MODES",
    "SENSOR_COUNT",
    "STATE",
    "VALIDITY_FLAGS",
    "WINCH_COUNT",
    "ActuatorModel",
    "ActuatorSolver",
    "BufferedSolver",
    "Characteristic",
    "EquilibriumResult",
    "Mode",
    "Sensitivity",
    "batch",
    "c_compiler",
    "characteristic",
    "compile_function",
    "plot_sweep",
    "sensitivity",
    "trajectory",
]
