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
from cdpr.paper.geometry import (
    CircleOfC,
    GeometricSolution,
    candidate_roots,
    circle_of_C,
    geometric_resolution,
)
from cdpr.paper.plots import (
    FAINT_NOTE,
    physical,
    plot_experiment,
    plot_paper_sweep,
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
    "FAINT_NOTE",
    "FINDINGS",
    "METHODS",
    "QUANTITIES",
    "STAGES",
    "CircleOfC",
    "ExperimentResult",
    "GeometricSolution",
    "PaperSchemeReport",
    "WrenchSolution",
    "candidate_roots",
    "circle_of_C",
    "error_statistics",
    "geometric_resolution",
    "paper_experiment",
    "paper_scheme",
    "paper_scheme_report",
    "physical",
    "plot_experiment",
    "plot_paper_sweep",
    "rod_balance_tension",
    "wrench_resolution",
]
