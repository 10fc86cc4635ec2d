"""The fast paper scheme (warm Newton, compiled step) against the reference implementation.

The reference (:func:`cdpr.paper.reference_paper_scheme`) finds every root of eq. 28 on every
sample by a scan + brentq and solves the force triangle by lstsq; the fast path must give the
same result: lE and lengths to 1e-12 m, tensions to 1e-9 N, identical flags (flagged samples
included) and iteration counts. Inputs: the paper's 400-sample ramp with the sensor readings
of a 0.01 kg-node simulation (as :func:`cdpr.paper.paper_experiment`), and the stress cases of
``benchmarks/bench_equilibrium.py`` (spacing, cold starts, noise, quantisation).
"""

from __future__ import annotations

import logging

import numpy as np
import pytest

import cdpr
import cdpr.paper.fast as fast_module
from cdpr.actuator import VALIDITY_FLAGS, ActuatorSolver
from cdpr.codegen import c_compiler
from cdpr.paper import (
    FastPaperScheme,
    fast_paper_scheme,
    paper_scheme,
    paper_scheme_report,
    reference_paper_scheme,
)
from cdpr.paper.step import step_function, step_parameters

ROBOT = cdpr.load_example("sensors2018")
SIM = ActuatorSolver(ROBOT.replace_actuator(mass_C=0.01))
RAMP = 0.545 + 0.018 * 0.025 * np.arange(400)
LENGTHS = ("lE", "lB", "lD", "C", "D")
FORCES = ("tension_A", "tension_B", "tension_D", "rod_residual")


@pytest.fixture(autouse=True)
def _quiet_flag_log():
    logging.disable(logging.WARNING)  # both paths log every flagged run
    yield
    logging.disable(logging.NOTSET)


def sensor(lB0):
    """lA of the 0.01 kg-node simulation (NaN where it has none: the mean, as the experiment)."""
    lA = np.asarray(SIM.trajectory(np.sort(lB0)).lA, dtype=float)
    lA = np.where(np.isfinite(lA), lA, np.nanmean(lA))
    return np.interp(lB0, np.sort(lB0), lA)


def assert_same(fast, ref):
    for name in LENGTHS + FORCES:
        a, b = np.asarray(getattr(fast, name)), np.asarray(getattr(ref, name))
        np.testing.assert_array_equal(np.isnan(a), np.isnan(b), err_msg=name)
        tol = 1e-12 if name in LENGTHS else 1e-9
        np.testing.assert_allclose(a, b, rtol=0, atol=tol, err_msg=name)
    for name in (*VALIDITY_FLAGS, "iterations", "lB0", "lA", "A"):
        np.testing.assert_array_equal(getattr(fast, name), getattr(ref, name), err_msg=name)
    assert fast.method == ref.method and fast.mode == ref.mode == "estimate"
    assert np.shape(fast.lE) == np.shape(ref.lE)


@pytest.fixture(scope="module")
def ramp_lA():
    return sensor(RAMP)


@pytest.fixture(scope="module")
def scheme():
    return FastPaperScheme(ROBOT)


def test_paper_ramp_equals_reference(ramp_lA, scheme):
    ref = reference_paper_scheme(ROBOT, RAMP, ramp_lA, method="paper")
    assert np.isfinite(ref.lE).all()  # the scheme answers every sample
    # ... and its answers are judged as Newton's: the one-iteration lag from the elastic laws
    # (eqs. 4, 32, recomputed here from the returned lengths and tensions) is the residual
    act = ROBOT.actuator()
    lag = np.maximum(np.abs(ref.lB - RAMP * (1 + ref.tension_B / act.EA_B)),
                     np.abs(ref.lD - act.lD0 * (1 + ref.tension_D / act.EA_D)))
    assert (ref.residual >= lag * (1 - 1e-9)).all()
    assert not ref.converged[lag > 1e-9].any() and (lag > 1e-9).any()
    assert_same(scheme.run(RAMP, ramp_lA, method="paper"), ref)
    assert_same(paper_scheme(ROBOT, RAMP, ramp_lA), ref)  # the public entry is the fast path


def test_fixed_point_equals_reference_and_is_a_fixed_point(ramp_lA, scheme):
    lB0, lA = RAMP[::8], ramp_lA[::8]
    ref = reference_paper_scheme(ROBOT, lB0, lA, method="fixed-point")
    fast = scheme.run(lB0, lA, method="fixed-point")
    assert_same(fast, ref)
    act = ROBOT.actuator()  # converged: the elastic laws hold with the returned tensions
    assert (fast.iterations > 1).all()
    np.testing.assert_allclose(fast.lB, lB0 * (1 + fast.tension_B / act.EA_B), atol=1e-11)
    np.testing.assert_allclose(fast.lD, act.lD0 * (1 + fast.tension_D / act.EA_D), atol=1e-11)


@pytest.mark.parametrize("mm", [2.0, 40.0])
def test_sample_spacing(mm, scheme):
    lB0 = RAMP[0] + mm * 1e-3 * np.arange(int((RAMP[-1] - RAMP[0]) / (mm * 1e-3)) + 1)
    lA = sensor(lB0)
    for method, x, a in (("paper", lB0, lA), ("fixed-point", lB0[::4], lA[::4])):
        assert_same(scheme.run(x, a, method=method),
                    reference_paper_scheme(ROBOT, x, a, method=method))


@pytest.mark.parametrize("method", ["paper", "fixed-point"])
@pytest.mark.parametrize("pretension", [None, (0.0, 0.0)])
def test_cold_starts_with_flagged_samples(method, pretension):
    grid = np.round(np.arange(0.480, 0.7401, 0.01), 6)
    lA = sensor(grid)
    flagged = 0
    for b, a in zip(grid, lA, strict=True):  # every sample alone, as a single call
        ref = reference_paper_scheme(ROBOT, b, a, method=method, pretension=pretension)
        assert_same(fast_paper_scheme(ROBOT, b, a, method=method, pretension=pretension), ref)
        flagged += int(np.isnan(ref.lE))  # no answer
    assert 0 < flagged < len(grid)


@pytest.mark.parametrize("kind", ["noise", "quantised"])
def test_noisy_and_quantised_sensor(kind, ramp_lA, scheme):
    rng = np.random.default_rng(0)
    lA = (ramp_lA + rng.normal(0.0, 0.4e-3, ramp_lA.shape) if kind == "noise"
          else np.round(ramp_lA / 4e-4) * 4e-4)
    assert_same(scheme.run(RAMP, lA), reference_paper_scheme(ROBOT, RAMP, lA))
    part = slice(0, 30)  # the flagged samples of the stress case are in this part
    ref = reference_paper_scheme(ROBOT, RAMP[part], lA[part], method="fixed-point", max_iter=50)
    answered = np.isfinite(ref.lE)
    assert (~answered).any() and answered.any()
    assert_same(scheme.run(RAMP[part], lA[part], method="fixed-point", max_iter=50), ref)


def test_fallback_root_search_is_used_and_agrees(ramp_lA, monkeypatch):
    """Samples in shuffled order: the warm Newton misses, the full search finds the root."""
    calls = []
    original = fast_module.iterate

    def spy(*args):
        state = original(*args)  # raises where the reference flags the sample
        calls.append(args[1])
        return state

    monkeypatch.setattr(fast_module, "iterate", spy)
    lB0 = np.random.default_rng(1).permutation(np.round(np.arange(0.50, 0.7401, 0.005), 6))
    lA = sensor(lB0)
    ref = reference_paper_scheme(ROBOT, lB0, lA)
    fast = fast_paper_scheme(ROBOT, lB0, lA)
    assert_same(fast, ref)
    assert calls and all(bool(np.isfinite(fast.lE[list(lB0).index(b)])) for b in calls)


def test_tension_A_not_positive_is_flagged_as_the_reference():
    robot = ROBOT.replace_actuator(lA0=0.2)  # tA < 0 for lA < 0.165 m
    lB0, lA = np.array([0.62, 0.62, 0.62]), np.array([0.2, 0.1, 0.2])
    ref = paper_scheme_report(robot, lB0, lA)
    assert "tA" in ref.reasons[1]
    assert_same(fast_paper_scheme(robot, lB0, lA), ref.result)


@pytest.mark.skipif(c_compiler() is None, reason="no C compiler")
def test_interpreted_and_compiled_step_agree(ramp_lA):
    compiled, is_c = step_function(compiled=True)
    interpreted, is_i = step_function(compiled=False)
    assert is_c and not is_i
    p = step_parameters(FastPaperScheme(ROBOT).setup)
    rng = np.random.default_rng(2)
    for _ in range(20):
        x = np.r_[rng.uniform(0.55, 0.72), rng.uniform(0.08, 0.2), rng.uniform(5, 25),
                  rng.uniform(1, 5), rng.uniform(0, 2 * np.pi)]
        for w in (0.0, 1.0):
            a = np.asarray(compiled(x, w, p)).ravel()
            b = np.asarray(interpreted(x, w, p)).ravel()
            np.testing.assert_array_equal(np.isnan(a), np.isnan(b))
            np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)
    for method, sl in (("paper", slice(None)), ("fixed-point", slice(None, None, 10))):
        c = FastPaperScheme(ROBOT, compiled=True).run(RAMP[sl], ramp_lA[sl], method=method)
        i = FastPaperScheme(ROBOT, compiled=False).run(RAMP[sl], ramp_lA[sl], method=method)
        assert_same(c, i)


def test_step_is_the_paper_equations_at_a_root():
    """At the reference's root, the step's C, lE and triangle tensions are the reference's."""
    rep = paper_scheme_report(ROBOT, 0.62, 0.14, pretension=(12.0, 3.0))
    fs = FastPaperScheme(ROBOT)
    out = fs.step(0.62, 0.14, 12.0, 3.0, float(rep.theta), newton=False)
    from cdpr.paper.step import OUT

    assert abs(out[OUT["lE"]] - rep.result.lE) < 1e-12
    np.testing.assert_allclose(out[OUT["C"]], rep.result.C, atol=1e-12)
    assert abs(out[OUT["tB"]] - rep.result.tension_B) < 1e-9
    assert abs(out[OUT["tC"]] - rep.tension_C_rod) < 1e-9
    assert abs(out[OUT["closure"]]) < 1e-12 and out[OUT["accepted"]] == 1.0


def test_a_spring_curve_reaches_the_compiled_step_as_the_reference():
    # a stiffening spring (cdpr.spring force table): the reference evaluates it through
    # act.tension_A; the compiled step must use the same law (it once used kA whatever the curve)
    act = ROBOT.actuator()
    x = np.linspace(0.0, 0.2, 9)
    forces = act.kA * x * (1.0 + 4.0 * x)  # monotone, 1.8x kA's force at 0.2 m
    curved = ROBOT.replace_actuator(spring_curve=np.column_stack([x, forces]))
    lB0 = RAMP[::10]
    lA = np.asarray(ActuatorSolver(curved).trajectory(lB0).lA)  # the curved model's own readings
    lA = np.where(np.isfinite(lA), lA, np.nanmean(lA))
    for method, xs, a in (("paper", lB0, lA), ("fixed-point", lB0[::3], lA[::3])):
        ref = reference_paper_scheme(curved, xs, a, method=method)
        fast = FastPaperScheme(curved).run(xs, a, method=method)
        assert_same(fast, ref)
        linear = FastPaperScheme(ROBOT).run(xs, a, method=method)
        ok = np.isfinite(fast.lE) & np.isfinite(linear.lE)
        assert ok.sum() >= len(xs) // 2
        assert np.max(np.abs(fast.tension_A - linear.tension_A)[ok]) > 0.5  # the curve is used
    # the fixed point is the one model's estimate with the same curve (independent solver)
    est = ActuatorSolver(curved).batch(lB0[::3], mode="estimate", lA=lA[::3])
    fp = FastPaperScheme(curved).run(lB0[::3], lA[::3], method="fixed-point")
    ok = np.asarray(est.valid) & np.isfinite(fp.lE)
    assert ok.sum() >= 5
    np.testing.assert_allclose(np.asarray(fp.lE)[ok], np.asarray(est.lE)[ok], atol=1e-9)
