"""The source paper's own scheme and its simulated experiment.

One geometric + wrench iteration per sample, its fixed point, and the 400-sample experiment.
"""

import cdpr.paper.methods  # noqa: F401  (registers the methods "paper", "fixed-point")
from cdpr.paper.experiment import (
    ExperimentResult,
    paper_experiment,
)
from cdpr.paper.geometry import (
    CircleOfC,
    GeometricSolution,
    candidate_roots,
    circle_of_C,
    geometric_resolution,
)
from cdpr.paper.scheme import (
    METHODS,
    PaperSchemeReport,
    paper_scheme,
    paper_scheme_report,
)
from cdpr.paper.wrench import (
    WrenchSolution,
    wrench_resolution,
)

__all__ = [
    "METHODS",
    "CircleOfC",
    "ExperimentResult",
    "GeometricSolution",
    "PaperSchemeReport",
    "WrenchSolution",
    "candidate_roots",
    "circle_of_C",
    "geometric_resolution",
    "paper_experiment",
    "paper_scheme",
    "paper_scheme_report",
    "wrench_resolution",
]
