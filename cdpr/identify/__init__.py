"""Parameter identification of the compliant actuator and its encoders from experiments."""

from cdpr.identify.noise import FitWarning
from cdpr.identify.parameters import FITTABLE
from cdpr.identify.plots import plot_residuals, plot_spring_curve
from cdpr.identify.problem import Identifier, identify
from cdpr.identify.results import IdentificationResult, SpringCurveEstimate
from cdpr.identify.synthetic import measure, paper_sweep, simulate, synthetic_experiment
from cdpr.identify.tables import deviation_table, predict_readings, repeatability_table

__all__ = [
    "FITTABLE",
    "FitWarning",
    "IdentificationResult",
    "Identifier",
    "SpringCurveEstimate",
    "deviation_table",
    "identify",
    "measure",
    "paper_sweep",
    "plot_residuals",
    "plot_spring_curve",
    "predict_readings",
    "repeatability_table",
    "simulate",
    "synthetic_experiment",
]
