"""Parameter identification of the compliant actuator and its encoders from experiments."""

from cdpr.identify.diagnosis import (
    MEMBER_TOL,
    RANK_TOL,
    Diagnosis,
    fisher_diagnosis,
)
from cdpr.identify.noise import Z95, FitWarning
from cdpr.identify.parameters import (
    FITTABLE,
    MODEL_PARAMETERS,
    SENSOR_PARAMETERS,
    Parameter,
    check_fit,
)
from cdpr.identify.plots import (
    plot_residuals,
    plot_spring_curve,
)
from cdpr.identify.problem import (
    CHANNELS,
    Identifier,
    identify,
)
from cdpr.identify.results import (
    IdentificationResult,
    ParameterEstimate,
    SpringCurveEstimate,
)
from cdpr.identify.spring_fit import (
    FORCE_SCALE,
    SPRING_CURVE,
    CurveParameters,
    check_knots,
    knots_from_readings,
)
from cdpr.identify.synthetic import (
    PAPER_DT,
    PAPER_SPEED,
    SyntheticExperiment,
    measure,
    paper_sweep,
    simulate,
    synthetic_experiment,
    with_spring_curve,
)
from cdpr.identify.tables import (
    deviation_table,
    predict_readings,
    repeatability_table,
)

__all__ = [
    "CHANNELS",
    "FITTABLE",
    "FORCE_SCALE",
    "MEMBER_TOL",
    "MODEL_PARAMETERS",
    "PAPER_DT",
    "PAPER_SPEED",
    "RANK_TOL",
    "SENSOR_PARAMETERS",
    "SPRING_CURVE",
    "Z95",
    "CurveParameters",
    "Diagnosis",
    "FitWarning",
    "IdentificationResult",
    "Identifier",
    "Parameter",
    "ParameterEstimate",
    "SpringCurveEstimate",
    "SyntheticExperiment",
    "check_fit",
    "check_knots",
    "deviation_table",
    "fisher_diagnosis",
    "identify",
    "knots_from_readings",
    "measure",
    "paper_sweep",
    "plot_residuals",
    "plot_spring_curve",
    "predict_readings",
    "repeatability_table",
    "simulate",
    "synthetic_experiment",
    "with_spring_curve",
]
