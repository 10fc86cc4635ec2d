"""Dynamics of the compliant actuator on the one symbolic model (CasADi ODE, CVODES/IDAS)."""

from cdpr.dynamics.model import NX, ActuatorDynamics, DynamicsOptions
from cdpr.dynamics.simulate import DynamicRamp, simulate_ramp

__all__ = ["NX", "ActuatorDynamics", "DynamicRamp", "DynamicsOptions", "simulate_ramp"]
