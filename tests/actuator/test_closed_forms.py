"""The inverse mode's closed forms (Newton on C, tB only) give the full 7 x 7 system's answers.

The oracle is the former path: CasADi's ``newton`` rootfinder on the mode's full square system
(:meth:`ActuatorModel.mode_residual`, seven unknowns, no elimination) from the same guesses, a
cold start where that fails, assembled by the same numpy formulas; the batch (compiled, reduced,
unrolled steps) must give the same root to 1e-10, the same ``valid`` flags, and the same flags
wherever both converged, over valid and invalid samples.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from cdpr import Pose, UnreachableError, load_example
from cdpr.actuator import VALIDITY_FLAGS, ActuatorSolver
from cdpr.actuator.batch import characteristic_guesses
from cdpr.actuator.model import EQ, MODES
from cdpr.actuator.newton import eliminate, unrolled_steps
from cdpr.actuator.start import cold_start

FULL_OPTS = {"error_on_fail": False, "abstol": 1e-12, "abstolStep": 1e-14, "max_iter": 60,
             "print_iteration": False}


@pytest.fixture(scope="module")
def eight():
    return ActuatorSolver(load_example("eight_cable"))


def _poses(solver, n, seed):
    rng = np.random.default_rng(seed)
    p0 = solver.robot.pose.position
    return [Pose.from_euler(p0 + rng.uniform(-0.05, 0.05, 3), rng.uniform(-0.05, 0.05, 3))
            for _ in range(n)]


def _former(solver, lE, poses):
    """The former batch: the full 7 x 7 system by CasADi's interpreted newton from the batch's
    guesses, retried from a cold start where that fails or lands on a slack cable."""
    G = np.asarray(lE, float)[:, None]
    P = np.column_stack([np.array([p.as_vector() for p in poses]), G])
    X0 = characteristic_guesses(solver, "inverse", G, P)
    rf = ca.rootfinder("full_inverse", "newton", solver.model.mode_residual("inverse"),
                       FULL_OPTS)
    f = solver.model.all_residuals("inverse")
    X = np.array([np.asarray(rf(x0, p)).ravel() for x0, p in zip(X0, P, strict=True)])
    m = MODES["inverse"]
    for k, (x, p) in enumerate(zip(X, P, strict=True)):
        r = np.asarray(f(x, p)).ravel()
        if np.all(np.abs(r) <= solver.tol) and x[m.x("tB")] > 0 and x[m.x("tD")] > 0:
            continue
        try:
            x0 = cold_start(solver, "inverse", G[k], poses[k])
        except UnreachableError:
            continue
        X[k] = np.asarray(rf(x0, p)).ravel()
    return solver.assemble("inverse", X, P, np.ones(len(G), bool), np.full(len(G), -1),
                           method="newton", time_s=0.0)


def _unknowns(r):
    return np.column_stack([r.C, r.tension_B, r.tension_D, r.lA, r.lB0])


@pytest.mark.parametrize("compiled", [True, False])
def test_batch_inverse_equals_full_system(eight, compiled):
    poses = _poses(eight, 40, 1)
    rng = np.random.default_rng(2)
    lE = rng.uniform(0.05, 0.35, len(poses))
    lE[:3] = (0.0, 0.27, 0.4)  # the rod's end and beyond it: invalid samples too
    ref = _former(eight, lE, poses)
    new = eight.batch(lE, mode="inverse", poses=poses, compiled=compiled,
                      method="fast_newton" if compiled else "newton")
    np.testing.assert_array_equal(new.valid, ref.valid)
    assert ref.valid.sum() >= 8 and (~ref.valid).sum() >= 8
    both = ref.converged & new.converged
    np.testing.assert_allclose(_unknowns(new)[both], _unknowns(ref)[both], rtol=0, atol=1e-10)
    for flag in VALIDITY_FLAGS:
        np.testing.assert_array_equal(getattr(new, flag)[both], getattr(ref, flag)[both],
                                      err_msg=flag)
    # where the full system failed (beyond the rod's end), the reduced one may find a root of
    # the equations: then it is flagged, never valid
    assert not np.any(new.valid & ~ref.converged)


def test_eliminated_guesses_are_not_used(eight):
    poses = _poses(eight, 12, 3)
    lE = np.full(len(poses), 0.2)
    G = lE[:, None]
    P = np.column_stack([np.array([p.as_vector() for p in poses]), G])
    X0 = characteristic_guesses(eight, "inverse", G, P)
    bad = X0.copy()
    m = MODES["inverse"]
    for name in ("tD", "lA", "lB0"):
        bad[:, m.x(name)] = 123.0  # nonsense: the closed forms never read them
    a = eight.batch(lE, mode="inverse", poses=poses, guesses=X0)
    b = eight.batch(lE, mode="inverse", poses=poses, guesses=bad)
    assert a.valid.all()
    np.testing.assert_array_equal(_unknowns(a), _unknowns(b))


def test_closed_forms_hold_at_the_full_roots(eight):
    """At the full system's roots the eliminated unknowns equal their closed forms and the
    reduced residual vanishes; an unrolled step stays on the root."""
    poses = _poses(eight, 8, 4)
    ref = _former(eight, np.full(len(poses), 0.2), poses)
    assert ref.valid.all()
    m = MODES["inverse"]
    pairs = [(m.x(u), m.equations.index(EQ[e])) for u, e in m.closed]
    keep, reduced, unknowns = eliminate("t", eight.model.mode_residual("inverse"), pairs)
    assert [m.unknowns[k] for k in keep] == [0, 1, 2, 4]  # C and tB
    steps = unrolled_steps(reduced, 2)
    X = _unknowns(ref)
    for x, pose in zip(X, poses, strict=True):
        p = np.r_[pose.as_vector(), 0.2]
        y = x[keep]
        assert np.max(np.abs(np.asarray(reduced(y, p)))) < 1e-9
        np.testing.assert_allclose(np.asarray(unknowns(y, p)).ravel(), x, rtol=0, atol=1e-10)
        np.testing.assert_allclose(np.asarray(steps(y, p)).ravel(), y, rtol=0, atol=1e-10)


def test_a_non_affine_pair_is_refused(eight):
    m = MODES["inverse"]
    # force_x is not affine in C_x: the table would be wrong
    with pytest.raises(ValueError, match="not affine"):
        eliminate("t", eight.model.mode_residual("inverse"), [(m.x("C_x"), EQ["force_x"])])
