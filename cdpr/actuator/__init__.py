"""The compliant actuator's equilibrium.

What a user calls: :class:`ActuatorSolver` (``predict``, ``inverse``, ``estimate``, ``solve``,
``batch``, ``trajectory``, ``characteristic``, ``sensitivity``), :class:`BufferedSolver` for control
loops, the one symbolic model :class:`ActuatorModel`, the results (:class:`EquilibriumResult`,
:data:`VALIDITY_FLAGS`, :class:`Characteristic`, :class:`Sensitivity`), the method registry
(:class:`Method`, :func:`register`, :func:`available_methods`) and :func:`plot_sweep`. The
internals (the solve call, compilation, Newton steps, cold starts) live in their modules
(docs/architecture.md, "Inside cdpr.actuator").
"""

from cdpr.actuator.buffered import BufferedSolver
from cdpr.actuator.model import ActuatorModel
from cdpr.actuator.plots import plot_sweep
from cdpr.actuator.registry import Method, available_methods, register
from cdpr.actuator.results import VALIDITY_FLAGS, EquilibriumResult
from cdpr.actuator.sensitivity import Sensitivity
from cdpr.actuator.single import DEFAULT_SIGMA
from cdpr.actuator.solver import ActuatorSolver
from cdpr.actuator.start import Characteristic

__all__ = [
    "DEFAULT_SIGMA",
    "VALIDITY_FLAGS",
    "ActuatorModel",
    "ActuatorSolver",
    "BufferedSolver",
    "Characteristic",
    "EquilibriumResult",
    "Method",
    "Sensitivity",
    "available_methods",
    "plot_sweep",
    "register",
]
