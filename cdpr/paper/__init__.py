"""The source paper's own scheme and its simulated experiment.

One geometric + wrench iteration per sample, its fixed point, and the 400-sample experiment.
"""

import cdpr.paper.methods  # noqa: F401  (registers the methods "paper", "fixed-point")
from cdpr.paper.experiment import ExperimentResult, paper_experiment
from cdpr.paper.fast import FastPaperScheme, fast_paper_scheme
from cdpr.paper.geometry import geometric_resolution
from cdpr.paper.plots import plot_experiment
from cdpr.paper.reference import METHODS, PaperSchemeReport, paper_scheme_report, reference_paper_scheme
from cdpr.paper.scheme import paper_scheme
from cdpr.paper.wrench import wrench_resolution

__all__ = [
    "METHODS",
    "ExperimentResult",
    "FastPaperScheme",
    "PaperSchemeReport",
    "fast_paper_scheme",
    "geometric_resolution",
    "paper_experiment",
    "paper_scheme",
    "paper_scheme_report",
    "plot_experiment",
    "reference_paper_scheme",
    "wrench_resolution",
]
