"""The compliant actuator's equilibrium.

One symbolic model, its solver, batches, trajectories, compiled calls, sensitivities, results
and plots.
"""

from cdpr.actuator.batch import (
    CHUNK,
    WARM_START_ROD_FRACTION,
    batch,
    characteristic_guesses,
    chunk_sizes,
    pose_rows,
    trajectory,
)
from cdpr.actuator.buffered import (
    BufferedSolver,
)
from cdpr.actuator.call import (
    FINITE,
    NOT_FINITE,
    VALID,
    SolveCall,
    judged_function,
    residual_ok,
)
from cdpr.actuator.compiled import (
    c_compiler,
    cache_dir,
    compile_function,
)
from cdpr.actuator.core import (
    FORCE_TOL,
    SENSOR_SIGMA,
    ActuatorCore,
)
from cdpr.actuator.model import (
    EQ,
    EQUATIONS,
    MODES,
    STATE,
    ActuatorModel,
    Mode,
    S,
)
from cdpr.actuator.newton import (
    NEWTON_STEPS,
    eliminate,
    reduced_rootfinder,
    rootfinder,
    unrolled_steps,
)
from cdpr.actuator.plots import (
    FAINT_NOTE,
    draw_masked,
    faint_legend,
    physical,
    plot_sweep,
)
from cdpr.actuator.registry import (
    METHODS,
    Method,
    available_methods,
    lookup,
    register,
)
from cdpr.actuator.results import (
    ROW_FIELDS,
    ROW_SIZE,
    VALIDITY_FLAGS,
    EquilibriumResult,
)
from cdpr.actuator.sensitivity import (
    SENSOR_COUNT,
    WINCH_COUNT,
    Sensitivity,
    sensitivity,
)
from cdpr.actuator.single import (
    DEFAULT_SIGMA,
    IPOPT_LSQ_OK,
    solve_ipopt,
    solve_rootfinder,
    start,
)
from cdpr.actuator.solver import (
    ActuatorSolver,
)
from cdpr.actuator.start import (
    Characteristic,
    characteristic,
    cold_start,
    continuation_step,
    solve_one,
)

__all__ = [
    "CHUNK",
    "DEFAULT_SIGMA",
    "EQ",
    "EQUATIONS",
    "FAINT_NOTE",
    "FINITE",
    "FORCE_TOL",
    "IPOPT_LSQ_OK",
    "METHODS",
    "MODES",
    "NEWTON_STEPS",
    "NOT_FINITE",
    "ROW_FIELDS",
    "ROW_SIZE",
    "SENSOR_COUNT",
    "SENSOR_SIGMA",
    "STATE",
    "VALID",
    "VALIDITY_FLAGS",
    "WARM_START_ROD_FRACTION",
    "WINCH_COUNT",
    "ActuatorCore",
    "ActuatorModel",
    "ActuatorSolver",
    "BufferedSolver",
    "Characteristic",
    "EquilibriumResult",
    "Method",
    "Mode",
    "S",
    "Sensitivity",
    "SolveCall",
    "available_methods",
    "batch",
    "c_compiler",
    "cache_dir",
    "characteristic",
    "characteristic_guesses",
    "chunk_sizes",
    "cold_start",
    "compile_function",
    "continuation_step",
    "draw_masked",
    "eliminate",
    "faint_legend",
    "judged_function",
    "lookup",
    "physical",
    "plot_sweep",
    "pose_rows",
    "reduced_rootfinder",
    "register",
    "residual_ok",
    "rootfinder",
    "sensitivity",
    "solve_ipopt",
    "solve_one",
    "solve_rootfinder",
    "start",
    "trajectory",
    "unrolled_steps",
]
