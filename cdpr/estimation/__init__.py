"""Estimation over time: an EKF and a UKF on the quasi-static actuator model (readings: cdpr.sensors)."""

from cdpr.estimation.ekf import OUTPUTS, FilterResult, QuasiStaticEKF
from cdpr.estimation.stepper import FilterStepper
from cdpr.estimation.ukf import QuasiStaticUKF

__all__ = ["OUTPUTS", "FilterResult", "FilterStepper", "QuasiStaticEKF", "QuasiStaticUKF"]
