"""The warm BufferedSolver loop on the paper's experiment: the batch's verdicts, no wrong answer.

Oracles, independent of the warm loop: the batch (every sample alone, from the characteristic's
guess, retried from a cold start) and Newton cold-started at the energy minimum
(``solver.solve`` without a guess). Inputs are made as the equilibrium benchmark makes its stress
cases: the experiment's readings lA (the simulation's 0.01 kg node, inconsistent with the massless
model as the paper's ADAMS readings were) with Gaussian noise of 0.1 / 0.4 mm or rounded to
0.4 mm counts.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from cdpr.actuator import ActuatorSolver, BufferedSolver
from cdpr.actuator.batch import characteristic_guesses
from cdpr.codegen import c_compiler

SAMPLES, DT, SPEED, LB0_START = 400, 0.025, 0.018, 0.545  # the paper's ramp (cdpr.paper)
COUNT = 4e-4  # the sensor's count [m]
SILENT = 1e-3  # [m] an accepted answer this far from the exact one is a silent failure


@pytest.fixture(scope="module")
def massless(prototype):
    return ActuatorSolver(prototype.replace_actuator(mass_C=0.0))


@pytest.fixture(scope="module")
def experiment(prototype):
    lB0 = LB0_START + SPEED * DT * np.arange(SAMPLES)
    lA = ActuatorSolver(prototype.replace_actuator(mass_C=0.01)).trajectory(lB0).lA
    rng = np.random.default_rng(0)
    cases = {f"noise {s:g} mm": lA + rng.normal(0.0, s * 1e-3, lA.shape) for s in (0.1, 0.4)}
    cases["quantised"] = np.round(lA / COUNT) * COUNT
    cases["clean"] = lA
    return lB0, cases


def _loop(bs, lB0, lA):
    X, ok = np.empty((lB0.size, 6)), np.empty(lB0.size, bool)
    bs.set_pose(None)
    for k in range(lB0.size):
        X[k] = bs.solve(lA[k], lB0[k])
        ok[k] = bs.valid
    return X, ok


@pytest.mark.parametrize("case", ["noise 0.1 mm", "noise 0.4 mm", "quantised", "clean"])
def test_warm_loop_flags_what_the_batch_flags_and_accepts_no_wrong_answer(
        massless, experiment, case):
    lB0, cases = experiment
    lA = cases[case]
    bs = BufferedSolver(massless, "estimate", compiled=c_compiler() is not None)
    X, ok = _loop(bs, lB0, lA)
    batch = massless.batch(lB0, mode="estimate", lA=lA)
    np.testing.assert_array_equal(ok, np.asarray(batch.valid))  # the same verdicts
    assert 0 < ok.sum() < ok.size  # both kinds present (the ramp starts beyond the spring range)
    assert np.max(np.abs(X[ok, 3] - np.asarray(batch.lE)[ok])) <= SILENT
    # cold-started Newton (energy minimum) on every 8th accepted sample: the same root
    for k in np.flatnonzero(ok)[::8]:
        cold = massless.solve("estimate", [lA[k], lB0[k]], strict=False)
        assert bool(cold.valid)
        assert abs(X[k, 3] - float(cold.lE)) <= SILENT, k
        assert abs(X[k, 3] - float(cold.lE)) <= 1e-9, k  # in fact to solver precision
    # the loop is cheap: a curve start per sample it cannot trust, cold starts only where the
    # batch retries and the reading lets the sample be valid
    assert bs.n_curve_starts <= (~ok).sum() + 2 * np.sum(ok[1:] != ok[:-1]) + 1
    assert bs.n_cold_starts <= 3


@pytest.mark.parametrize("mode", ["predict", "estimate"])
def test_a_valid_ramp_takes_one_call_per_sample(prototype, mode):
    # the benchmark's ramp, twice (the second pass starts with the jump back to its start): every
    # sample after the first is one warm call (no curve or cold restart), and the answers are
    # the batch's (each sample alone, from the characteristic's guess) to solver precision
    solver = ActuatorSolver(prototype)
    lB0 = np.linspace(0.62, 0.70, 100)
    batch = solver.batch(lB0)
    assert np.all(np.asarray(batch.valid))
    lA = np.asarray(batch.lA)
    bs = BufferedSolver(solver, mode, compiled=c_compiler() is not None)
    for _ in range(2):
        for k, b in enumerate(lB0.tolist()):
            x = bs.solve(b) if mode == "predict" else bs.solve(float(lA[k]), b)
            assert bs.valid, k
            assert abs(x[3] - float(batch.lE[k])) <= 1e-9, k
    assert (bs.n_curve_starts, bs.n_cold_starts) == (1, 0)  # the first sample alone


def test_without_recovery_the_warm_loop_accepts_wrong_answers_or_flags_more(massless, experiment):
    # the defect recovery repairs, so the test above is not vacuous
    lB0, cases = experiment
    lA = cases["noise 0.4 mm"]
    batch = massless.batch(lB0, mode="estimate", lA=lA)
    X, ok = _loop(BufferedSolver(massless, "estimate", compiled=False, recover=False), lB0, lA)
    good = np.asarray(batch.valid)
    wrong = ok & good & (np.abs(X[:, 3] - np.asarray(batch.lE)) > SILENT)
    assert wrong.any() or np.any(good & ~ok)


@pytest.mark.parametrize("mode", ["predict", "estimate", "inverse"])
def test_curve_guess_is_the_batch_start(massless, mode):
    bs = BufferedSolver(massless, mode, compiled=False)
    q = (np.linspace(0.40, 0.80, 97) if mode != "inverse" else np.linspace(-0.02, 0.3, 97))
    G = np.column_stack([np.full_like(q, 0.09), q]) if mode == "estimate" else q[:, None]
    P = np.column_stack([np.tile(massless.robot.pose.as_vector(), (q.size, 1)), G])
    ref = characteristic_guesses(massless, mode, G, P)
    got = np.array([bs.curve_guess(v) for v in q])
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12)


def test_curve_guess_moves_with_the_pose(massless):
    from cdpr import Pose

    nominal = massless.robot.pose
    pose = Pose(nominal.position + np.array([0.01, -0.02, 0.005]), nominal.rotation)
    bs = BufferedSolver(massless, "predict", compiled=False, pose=pose)
    q = np.linspace(0.55, 0.72, 23)
    P = np.column_stack([np.tile(pose.as_vector(), (q.size, 1)), q])
    ref = characteristic_guesses(massless, "predict", q[:, None], P)
    np.testing.assert_allclose([bs.curve_guess(v) for v in q], ref, rtol=0, atol=1e-12)


# -- predict / estimate / inverse with a guess ---------------------------------------------------

@pytest.mark.parametrize("method", ["newton", "fast_newton"])
def test_warm_single_solves_equal_cold_ones(massless, method):
    # every 9th sample of the ramp, warm-started from the previous sample's (cold) solution
    lB0 = LB0_START + SPEED * DT * np.arange(SAMPLES)
    n_valid = 0
    for k in range(1, SAMPLES, 9):
        b = float(lB0[k])
        cold = massless.predict(b, strict=False)
        prev = massless.predict(float(lB0[k - 1]), strict=False)
        guess = np.r_[prev.C, prev.lE, prev.tension_B, prev.tension_D, prev.lA]
        warm = massless.predict(b, guess=guess, method=method, strict=False)
        assert warm.reasons() == cold.reasons(), k
        assert bool(warm.valid) == bool(cold.valid)
        assert warm.method == method and int(warm.iterations) == -1
        if not cold.valid:
            continue
        n_valid += 1
        assert abs(float(warm.lE) - float(cold.lE)) <= 1e-12, k
        assert abs(float(warm.tension_B) - float(cold.tension_B)) <= 1e-9
        est = massless.estimate(b, float(cold.lA), method=method,
                                guess=np.r_[prev.C, prev.lE, prev.tension_B, prev.tension_D])
        assert abs(float(est.lE) - float(cold.lE)) <= 1e-12, k
        if b > 0.70:  # near the slack end lE(lB0) folds: the inverse is ill-conditioned there
            continue
        inv = massless.inverse(float(cold.lE), method=method,
                               guess=np.r_[prev.C, prev.tension_B, prev.tension_D, prev.lA,
                                           prev.lB0])
        assert abs(float(inv.lB0) - b) <= 1e-12, k
    assert n_valid > 20


def test_warm_predict_result_fields_are_read_only_views(massless):
    r = massless.predict(0.65, method="fast_newton")
    w = massless.predict(0.651, guess=np.r_[r.C, r.lE, r.tension_B, r.tension_D, r.lA],
                         method="fast_newton")
    for name in ("lE", "C", "taut_B", "residual", "rod_balance", "misfit"):
        v = getattr(w, name)
        assert isinstance(v, np.ndarray) and not v.flags.writeable, name
    assert w.C.shape == (3,) and w.lE.shape == () and w.taut_B.dtype == bool
    assert w.as_dict()["valid"] is True and w == w


def test_warm_predict_shared_by_threads_gives_the_serial_answers(prototype):
    solver = ActuatorSolver(prototype)
    grid = np.linspace(0.60, 0.70, 16)
    seeds = {float(b): solver.predict(float(b)) for b in grid}
    jobs = [(float(b), m) for b in grid for m in ("newton", "fast_newton")] * 4

    def run(job):
        b, method = job
        r = seeds[b]
        g = np.r_[r.C, r.lE, r.tension_B, r.tension_D, r.lA]
        return float(solver.predict(b + 2e-4, guess=g, method=method).lE)

    serial = [run(j) for j in jobs]
    with ThreadPoolExecutor(max_workers=4) as pool:
        threaded = list(pool.map(run, jobs))
    assert threaded == serial
