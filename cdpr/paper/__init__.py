"""The source paper's own scheme and its simulated experiment.

One geometric + wrench iteration per sample, its fixed point, and the 400-sample experiment.
"""

from __future__ import annotations

from cdpr.paper.experiment import (
    ExperimentResult,
    paper_experiment,
)
from cdpr.paper.fast import (
    FastPaperScheme,
    fast_paper_scheme,
)
from cdpr.paper.geometry import (
    CircleOfC,
    GeometricSolution,
    candidate_roots,
    circle_of_C,
    geometric_resolution,
)
from cdpr.paper.reference import (
    METHODS,
    PaperSchemeReport,
    paper_scheme_report,
    reference_paper_scheme,
)
from cdpr.paper.scheme import (
    paper_scheme,
)
from cdpr.paper.step import (
    step_function,
    step_parameters,
)
from cdpr.paper.wrench import (
    WrenchSolution,
    wrench_resolution,
)

__all__ = [
    "METHODS",
    "CircleOfC",
    "ExperimentResult",
    "FastPaperScheme",
    "GeometricSolution",
    "PaperSchemeReport",
    "WrenchSolution",
    "candidate_roots",
    "circle_of_C",
    "fast_paper_scheme",
    "geometric_resolution",
    "paper_experiment",
    "paper_scheme",
    "paper_scheme_report",
    "reference_paper_scheme",
    "step_function",
    "step_parameters",
    "wrench_resolution",
]
