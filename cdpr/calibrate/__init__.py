"""Geometric calibration: anchors, attachments and cable length offsets from measured poses."""

from cdpr.calibrate.data import CalibrationData, load_calibration_data
from cdpr.calibrate.problem import GROUPS, calibrate, parameter_names
from cdpr.calibrate.result import Calibration

__all__ = [
    "GROUPS",
    "Calibration",
    "CalibrationData",
    "calibrate",
    "load_calibration_data",
    "parameter_names",
]
