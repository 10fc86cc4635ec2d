"""Parameter identification of the compliant actuator and its encoders from experiments."""

from cdpr.identify.diagnosis import (
    MEMBER_TOL,
    RANK_TOL,
    Diagnosis,
    fisher_diagnosis,
)
from cdpr.identify.parameters import (
    FITTABLE,
    MODEL_PARAMETERS,
    SENSOR_PARAMETERS,
    Parameter,
    check_fit,
)
from cdpr.identify.problem import (
    CHANNELS,
    Identifier,
    identify,
)
from cdpr.identify.results import (
    Z95,
    IdentificationResult,
    ParameterEstimate,
)
from cdpr.identify.synthetic import (
    PAPER_DT,
    PAPER_SPEED,
    SyntheticExperiment,
    measure,
    paper_sweep,
    simulate,
    synthetic_experiment,
)

__all__ = [
    "CHANNELS",
    "FITTABLE",
    "MEMBER_TOL",
    "MODEL_PARAMETERS",
    "PAPER_DT",
    "PAPER_SPEED",
    "RANK_TOL",
    "SENSOR_PARAMETERS",
    "Z95",
    "Diagnosis",
    "IdentificationResult",
    "Identifier",
    "Parameter",
    "ParameterEstimate",
    "SyntheticExperiment",
    "check_fit",
    "fisher_diagnosis",
    "identify",
    "measure",
    "paper_sweep",
    "simulate",
    "synthetic_experiment",
]
