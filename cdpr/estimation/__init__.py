"""Estimation over time: an EKF and a UKF on the quasi-static actuator model and the readings it fuses."""

from cdpr.estimation.ekf import OUTPUTS, FilterResult, QuasiStaticEKF
from cdpr.estimation.sensors import LA_COUNT, LB0_COUNT, Reading
from cdpr.estimation.ukf import QuasiStaticUKF

__all__ = ["LA_COUNT", "LB0_COUNT", "OUTPUTS", "FilterResult", "QuasiStaticEKF", "QuasiStaticUKF", "Reading"]
