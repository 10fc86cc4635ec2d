"""The judged solve call (result row and verdict inside the call) equals the assembly.

Two paths to the one judge (:mod:`cdpr.actuator.judge`): compiled into the solve call, and
:meth:`ActuatorCore.assemble` mapped over the plain solve call's answers; over valid and invalid
samples of every mode, and against the flags' definitions recomputed here in numpy.
"""

from __future__ import annotations

from dataclasses import fields

import numpy as np
import pytest

from cdpr.actuator import VALIDITY_FLAGS, BufferedSolver
from cdpr.actuator.call import FINITE, NOT_FINITE, VALID, SolveCall
from cdpr.actuator.results import ROW_FIELDS, ROW_SIZE
from cdpr.codegen import c_compiler


def _old_path(solver, mode, method, x0, p, compiled=False):
    call = SolveCall(solver.model, mode, method, compiled=compiled)
    X, _, _ = call(x0[None], p[None])
    return solver.assemble(mode, X, p[None], np.array([True]), np.array([-1]), method=method,
                           time_s=0.0, single=True)


def _same(a, b):
    for f in fields(a):
        if f.name == "time_s":
            continue
        u, v = getattr(a, f.name), getattr(b, f.name)
        if isinstance(u, np.ndarray):
            assert u.shape == v.shape and u.dtype == v.dtype, f.name
            np.testing.assert_allclose(u, v, rtol=1e-14, atol=1e-15, equal_nan=True,
                                       err_msg=f.name)
            assert not u.flags.writeable, f.name
        else:
            assert u == v, f.name


def _flags_by_definition(solver, res):
    """The flags recomputed in numpy from their definitions (docs/model.md, paper eqs. 6, 29)."""
    a, pose = solver.actuator, solver.robot.pose
    E, V = pose.to_frame(a.E), pose.rotation @ a.rod_axis
    lo, hi = a.spring_range
    with np.errstate(invalid="ignore"):
        np.testing.assert_allclose(res.D, E + float(res.lE) * V, atol=1e-12)
        expected = {
            "converged": bool(float(res.residual) <= solver.tol),
            "taut_B": bool(res.tension_B > 0), "taut_D": bool(res.tension_D > 0),
            "spring_linear": bool(lo <= float(res.lA) - a.lA0 <= hi),
            "on_rod": bool(0 <= float(res.lE) <= a.rod_length),
            "hypothesis_1": bool((res.D - res.C) @ solver.robot.gravity > 0),
            "eq_29": bool((res.D - E) @ (res.D - res.C) > 0),
        }
    if res.mode == "estimate":  # the reading within n_sigma of the consistent one
        expected["rod_balance"] = bool(abs(float(res.lA) - float(res.lA_consistent))
                                       <= solver.n_sigma * solver.sensor_sigma)
    for name, value in expected.items():
        assert bool(getattr(res, name)) == value, (name, res.mode)


def _cases(solver):
    """(mode, given, guess) valid and invalid: slack, off the spring range, inconsistent, NaN."""
    pose = solver.robot.pose
    A = pose.to_frame(solver.actuator.A)
    out = []
    for lB0 in (0.58, 0.62, 0.66, 0.70):  # 0.58: the spring is past its linear range
        r = solver.predict(lB0, strict=False)
        xp = np.r_[r.C, r.lE, r.tension_B, r.tension_D, r.lA]
        out.append(("predict", [lB0], xp))
        out.append(("predict", [lB0 + 0.2], xp))  # B-C would push: taut_B fails
        for dlA in (0.0, 2e-3, -2e-3):  # consistent, then two inconsistent sensor readings
            out.append(("estimate", [float(r.lA) + dlA, lB0], xp[:6]))
        out.append(("inverse", [float(r.lE)], np.r_[xp[:3], xp[4:], lB0]))
    bad = np.r_[A, 0.2, 1.0, 1.0, 0.05]  # C on A: the spring's direction is 0/0
    out.append(("predict", [0.62], bad))
    return out


@pytest.mark.parametrize("compiled", [False, True])
def test_judged_call_equals_assembly(solver, compiled):
    if compiled and c_compiler() is None:
        pytest.skip("no C compiler")
    method = "fast_newton" if compiled else "newton"
    verdicts = set()
    for mode, given, x0 in _cases(solver):
        p = np.r_[solver.robot.pose.as_vector(), given]
        call = solver.judged_call(mode, method, compiled)
        row = call.judged_row(x0, p)
        assert row.shape == (ROW_SIZE,) == (sum(w for _, w in ROW_FIELDS),)
        new = type(_old_path(solver, mode, method, x0, p)).from_row(
            row, method=method, mode=mode, time_s=0.0)
        old = _old_path(solver, mode, method, x0, p, compiled)
        _same(new, old)
        _flags_by_definition(solver, new)
        flag = float(call.flag[0, 0])
        finite = bool(np.isfinite(old.residual))
        expected = VALID if bool(old.valid) else (FINITE if finite else NOT_FINITE)
        assert flag == expected, (mode, given, old.reasons())
        verdicts.add(flag)
    assert verdicts == {VALID, FINITE, NOT_FINITE}  # every verdict was exercised


def test_predict_with_guess_equals_assembly(solver):
    for mode, given, x0 in _cases(solver):
        p = np.r_[solver.robot.pose.as_vector(), given]
        res = solver.solve(mode, given, guess=x0, strict=False, method="newton")
        _same(res, _old_path(solver, mode, "newton", x0, p))
        if mode == "predict":
            again = solver.predict(given[0], guess=x0, strict=False, method="newton")
            _same(again, res)


def test_buffered_valid_and_reasons(solver):
    b = BufferedSolver(solver, "estimate", compiled=False)
    r = solver.predict(0.64)
    b.solve(float(r.lA), 0.64)
    assert b.valid and b.result().valid
    b.solve(float(r.lA) + 3e-3, 0.64)  # a reading that does not match lB0
    assert not b.valid
    res = b.result()
    assert res.reasons() == ["rod_balance"]
    ref = solver.estimate(0.64, float(r.lA) + 3e-3, strict=False)
    assert not ref.valid and ref.reasons() == ["rod_balance"]
    np.testing.assert_allclose(res.lE, ref.lE, atol=1e-10)
    assert set(VALIDITY_FLAGS) == {name for name in VALIDITY_FLAGS if hasattr(res, name)}


def test_buffered_nan_does_not_seed(solver):
    b = BufferedSolver(solver, compiled=False, recover=False)
    b.solve(0.62)
    A = solver.robot.pose.to_frame(solver.actuator.A)
    b._x0[:] = np.r_[A, 0.2, 1.0, 1.0, 0.05]  # poison the warm start: C on A
    b.solve(0.62)
    assert not b.valid and not np.all(np.isfinite(b.out))
    x = b.solve(0.63).copy()  # cold-started again, not seeded by the NaN
    assert b.valid
    assert abs(x[3] - float(solver.predict(0.63).lE)) < 1e-10


def test_buffered_recovers_a_sample_off_its_branch(solver):
    b = BufferedSolver(solver, compiled=False)
    b.solve(0.62)
    A = solver.robot.pose.to_frame(solver.actuator.A)
    b._x0[:] = np.r_[A, 0.2, 1.0, 1.0, 0.05]  # a poisoned warm start: the same sample redone cold
    x = b.solve(0.62).copy()
    assert b.valid
    assert abs(x[3] - float(solver.predict(0.62).lE)) < 1e-10


def test_noisy_warm_loop_flags_only_what_a_cold_start_cannot_solve(solver):
    # a warm loop over noisy readings: once off its branch, without recovery it stays there
    lB0 = np.linspace(0.60, 0.72, 120)
    lA = solver.trajectory(lB0).lA + np.random.default_rng(3).normal(0.0, 1e-4, lB0.size)
    cold = solver.batch(lB0, mode="estimate", lA=lA)  # independent samples, cold retries
    flagged = {}
    for recover in (True, False):
        b = BufferedSolver(solver, "estimate", compiled=False, recover=recover)
        flagged[recover] = np.array([not (b.solve(a, l) is None or b.valid)
                                     for a, l in zip(lA, lB0, strict=True)])
    assert np.all(flagged[True] <= ~np.asarray(cold.valid))  # flagged only where cold fails too
    assert flagged[False].sum() >= flagged[True].sum()
