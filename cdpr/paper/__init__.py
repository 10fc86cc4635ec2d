"""The source paper's own scheme and its simulated experiment.

One geometric + wrench iteration per sample, its fixed point, and the 400-sample experiment.
"""

import cdpr.paper.methods  # noqa: F401  (registers the methods "paper", "fixed-point")
from cdpr.paper.experiment import (
    FINDINGS,
    QUANTITIES,
    STAGES,
    ExperimentResult,
    error_statistics,
    paper_experiment,
    rod_balance_tension,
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
from cdpr.paper.plots import (
    plot_experiment,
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
    "FINDINGS",
    "METHODS",
    "QUANTITIES",
    "STAGES",
    "CircleOfC",
    "ExperimentResult",
    "FastPaperScheme",
    "GeometricSolution",
    "PaperSchemeReport",
    "WrenchSolution",
    "candidate_roots",
    "circle_of_C",
    "error_statistics",
    "fast_paper_scheme",
    "geometric_resolution",
    "paper_experiment",
    "paper_scheme",
    "paper_scheme_report",
    "plot_experiment",
    "reference_paper_scheme",
    "rod_balance_tension",
    "step_function",
    "step_parameters",
    "wrench_resolution",
]
