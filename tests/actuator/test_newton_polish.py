"""The closed forms' rootfinder skips the full system's Newton only where it would change nothing.

:func:`cdpr.actuator.newton.reduced_rootfinder` does not call the full system's rootfinder where
the reduced root already has every residual within ``ABSTOL / 2``: its premise is that
``newton`` and ``fast_newton`` return such a start unchanged, bit for bit (their first test,
before any step). The oracle is CasADi's own rootfinder on the mode's full square system, called
from those roots; and the rootfinder with the branch must give the same answers, bit for bit, as
the same composition with the full system's rootfinder always called (the former Function).
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from cdpr import Pose, load_example
from cdpr.actuator import ActuatorSolver
from cdpr.actuator.batch import characteristic_guesses, prepare
from cdpr.actuator.model import EQ, MODES
from cdpr.actuator.newton import ABSTOL, eliminate, rootfinder, unrolled_steps


@pytest.fixture(scope="module")
def problem():
    solver = ActuatorSolver(load_example("eight_cable"))
    rng = np.random.default_rng(7)
    p0 = solver.robot.pose.position
    poses = [Pose.from_euler(p0 + rng.uniform(-0.3, 0.3, 3), rng.uniform(-0.2, 0.2, 3))
             for _ in range(300)]
    lE = rng.uniform(0.05, 0.3, len(poses))
    mode, G, P = prepare(solver, "inverse", "fast_newton", lE, None, poses)
    return solver, P, characteristic_guesses(solver, mode, G, P)


def _former(solver, method):
    """The closed forms' composition with the full system's rootfinder always called."""
    model, m = solver.model, MODES["inverse"]
    residual = model.mode_residual("inverse")
    pairs = [(m.x(u), m.equations.index(EQ[e])) for u, e in m.closed]
    keep, reduced, unknowns = eliminate("inverse", residual, pairs)
    x0, p = ca.MX.sym("x0", residual.size1_in(0)), ca.MX.sym("p", residual.size1_in(1))
    y = unrolled_steps(reduced)(x0[keep], p)
    x = unknowns(rootfinder("rf_reduced_inverse", method, reduced)(y, p), p)
    ok = ca.mmax(ca.fabs(residual(x, p))) <= solver.tol
    for k in (m.x("tB"), m.x("tD")):
        ok = ca.logic_and(ok, x[k] > 0)
    x = rootfinder("rf_full_inverse", method, residual)(ca.if_else(ok, x, x0), p)
    return ca.Function("former", [x0, p], [x])


@pytest.mark.parametrize("method", ["fast_newton", "newton"])
def test_skipped_polish_is_a_no_op(problem, method):
    solver, P, X0 = problem
    rf = solver.model.rootfinder("inverse", method)
    residual = solver.model.mode_residual("inverse")
    X = np.asarray(rf.map(len(P))(X0.T, P.T)).T
    R = np.abs(np.asarray(residual.map(len(P))(X.T, P.T))).max(axis=0)
    skipped = np.flatnonzero(R <= 0.5 * ABSTOL)
    assert skipped.size > 0.5 * len(P)  # most samples: the branch is exercised
    full = rootfinder("rf_full_check", method, residual)
    again = np.asarray(full.map(skipped.size)(X[skipped].T, P[skipped].T)).T
    assert np.array_equal(again, X[skipped])  # the full Newton would not have moved them


@pytest.mark.parametrize("method", ["fast_newton", "newton"])
def test_same_roots_as_always_polishing(problem, method):
    solver, P, X0 = problem
    X = np.asarray(solver.model.rootfinder("inverse", method).map(len(P))(X0.T, P.T))
    Y = np.asarray(_former(solver, method).map(len(P))(X0.T, P.T))
    assert np.array_equal(X, Y, equal_nan=True)
