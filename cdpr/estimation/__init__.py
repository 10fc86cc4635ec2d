"""Estimation over time: an EKF on the quasi-static actuator model and the readings it fuses."""

from cdpr.estimation.ekf import OUTPUTS, FilterResult, QuasiStaticEKF
from cdpr.estimation.sensors import LA_COUNT, LB0_COUNT, Reading

__all__ = ["LA_COUNT", "LB0_COUNT", "OUTPUTS", "FilterResult", "QuasiStaticEKF", "Reading"]
