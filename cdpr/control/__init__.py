"""Closed-loop control of EE2: cascade controller, reference and refusals, closed-loop simulation."""

from cdpr.control.controller import CascadeController, ControlStep
from cdpr.control.options import ANTI_WINDUP, ControlOptions
from cdpr.control.plant import DEFAULT_DYNAMICS
from cdpr.control.reference import (
    Reference,
    ee1_feasibility,
    limit_command,
    plan_reference,
    winch_lengths,
)
from cdpr.control.result import ControlResult
from cdpr.control.simulate import simulate_control

__all__ = ["ANTI_WINDUP", "DEFAULT_DYNAMICS", "CascadeController", "ControlOptions", "ControlResult",
           "ControlStep", "Reference", "ee1_feasibility", "limit_command", "plan_reference",
           "simulate_control", "winch_lengths"]
