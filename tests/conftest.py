"""Shared fixtures and the one tolerance table of the test suite."""

from __future__ import annotations

import numpy as np
import pytest
import qpsolvers

from cdpr import load_example
from cdpr.actuator import ActuatorSolver

#: Tolerances, in one place. Physics checks against independent formulations use the issue's
#: targets (1e-6 m, 1e-6 N); solver-vs-solver agreement is to solver precision.
TOL = {
    "lE_vs_energy": 1e-6,  # [m]
    "tension_vs_energy": 1e-6,  # [N]
    "force_residual": 1e-9,  # [N]
    "paper_fixed_point_vs_newton": 1e-9,  # [m]
    "solver_vs_solver": 1e-9,  # [m, N]
    "ad_vs_fd_rel": 1e-5,  # relative
    # tension distribution (relative to the problem's tension scale, max |t_min|, |t_max|)
    "margin_vs_known_rel": 1e-12,  # exact paths vs a closed-form answer (tests/problems.py)
    "margin_vs_lp_rel": 1e-7,  # any path vs scipy HiGHS written in the test (its tolerances)
    "tension_vs_known_rel": 1e-7,  # QP backends vs a closed-form answer
}

#: The QP backends every tension test runs through (the installed qpsolvers backends).
SOLVERS = tuple(qpsolvers.available_solvers)


# Elementary rotations written out by hand, independent of cdpr.rotations (R = rx ry rz).
def rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def ry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


@pytest.fixture(scope="session")
def prototype():
    return load_example("sensors2018")


@pytest.fixture(scope="session")
def solver(prototype):
    return ActuatorSolver(prototype)
