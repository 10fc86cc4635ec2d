"""The quasi-static EKF (cdpr.estimation) on seeded synthetic runs.

Truth: ActuatorSolver.trajectory along a winch ramp; readings: the truth quantised (and noisy for
lA) by the cdpr.sensors encoders with a seed. Consistency is the classical NEES test over Monte
Carlo runs (Bar-Shalom): the run-averaged NEES at each sample inside its 95 % chi-square band.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import chi2

import cdpr
from cdpr import InvalidInputError
from cdpr.actuator import ActuatorSolver
from cdpr.estimation.ekf import QuasiStaticEKF
from cdpr.estimation.ukf import QuasiStaticUKF
from cdpr.sensors import Encoder, lx_ep_40

RUNS = 10


@pytest.fixture(scope="module")
def robot() -> cdpr.Robot:
    return cdpr.load_example("sensors2018")


@pytest.fixture(scope="module")
def ramp_runs(robot: cdpr.Robot) -> dict:
    """Winch paying in from 0.70 m into the ill-conditioned region (0.545 m), 10 seeded runs.

    Each run starts at a random fraction of a winch count, so that the encoder's rounding errors
    differ between runs (as they do between real runs).
    """
    f = QuasiStaticEKF(robot)
    u = QuasiStaticUKF(robot)
    solver = ActuatorSolver(robot)
    runs, unscented = [], []
    for seed in range(RUNS):
        rng = np.random.default_rng(seed)
        lB0 = 0.70 - rng.uniform(0, f.lB0_sensor.count) - 0.00045 * np.arange(340)
        truth = solver.trajectory(lB0)
        assert np.all(truth.converged)
        zB = f.lB0_sensor.read(lB0, rng)
        zA = f.lA_sensor.read(np.asarray(truth.lA), rng)
        runs.append((lB0, truth, zB, zA, f.run(zB, zA)))
        unscented.append((lB0, truth, zB, zA, u.run(zB, zA)))
    return {"lB0": runs[0][0], "truth": runs[0][1], "filter": f, "runs": runs,
            "ukf": unscented}


@pytest.mark.parametrize("kind", ["runs", "ukf"])
def test_nees_inside_95_band(ramp_runs: dict, kind: str) -> None:
    nees = []
    for lB0, _, _, _, res in ramp_runs[kind]:
        err = np.c_[lB0 - res.x[:, 0], -res.x[:, 1]]  # truth: e = 0 (the static model)
        # no declared lA offset: b stays 0 with zero variance, the state is [lB0, e]
        assert not res.x[:, 2].any() and not res.P[:, 2, :].any() and not res.P[:, :, 2].any()
        nees.append(np.einsum("ki,kij,kj->k", err, np.linalg.inv(res.P[:, :2, :2]), err))
    avg = np.mean(nees, axis=0)
    lo, hi = chi2.ppf([0.025, 0.975], 2 * RUNS) / RUNS
    inside = (avg >= lo) & (avg <= hi)
    assert inside.mean() >= 0.9, f"only {inside.mean():.2%} of samples inside [{lo:.2f}, {hi:.2f}]"


def test_bounded_and_sigma_grows_in_ill_conditioned_region(ramp_runs: dict,
                                                            robot: cdpr.Robot) -> None:
    lB0, truth = ramp_runs["lB0"], ramp_runs["truth"]
    well = np.argmin(np.abs(lB0 - 0.68))
    ill = np.argmin(np.abs(lB0 - 0.60))
    deep = np.argmin(np.abs(lB0 - 0.55))  # the spring beyond its linear range (flagged, modelled)
    # the problem: d lE / d lA grows threefold between 0.68 and 0.60 m (sensitivities by AD)
    s = ActuatorSolver(robot)
    gain = [s.sensitivity(float(lB0[k]), float(truth.lA[k])).dlE_dlA for k in (well, ill)]
    assert abs(gain[1]) > 2 * abs(gain[0])
    for k, (_, truth, zB, zA, res) in enumerate(ramp_runs["runs"]):
        err = res.lE - np.asarray(truth.lE)
        assert res.sigma_lE[deep] > res.sigma_lE[ill] > 1.2 * res.sigma_lE[well]
        assert np.all(np.abs(err) <= 5 * res.sigma_lE)  # bounded by its own sigma
        if k >= 2:
            continue
        # per-sample Newton estimation on the same readings: worse in the ill-conditioned region
        newton = s.trajectory(zB, mode="estimate", lA=zA)
        late = slice(ill, deep + 1)
        e_newton = np.abs(np.asarray(newton.lE)[late] - np.asarray(truth.lE)[late])
        assert np.nanmean(np.abs(err[late])) < np.nanmean(e_newton)


def test_tension_outputs_consistent_with_model(ramp_runs: dict, robot: cdpr.Robot) -> None:
    # the outputs at the filter's last state are the equilibrium of its own lB0 (e ~ 0):
    # tensions within a few sigma of the truth, and tA by the spring law of the estimated C
    res = ramp_runs["runs"][0][-1]
    truth = ramp_runs["truth"]
    a = robot.actuator()
    A = robot.pose.to_frame(a.A)
    C = np.c_[res.C_x, res.C_y, res.C_z]
    lA = np.linalg.norm(C - A, axis=1)
    assert np.allclose(res.tension_A, a.F_enc + a.kA * (lA - a.lA0), atol=1e-3)
    for name in ("tension_B", "tension_D"):
        err = getattr(res, name) - np.asarray(getattr(truth, name))
        assert np.all(np.abs(err[20:]) <= 5 * getattr(res, "sigma_" + name)[20:] + 1e-6)


@pytest.mark.parametrize("lB0", [0.62, 0.68])
def test_measurement_jacobian_by_ift_matches_finite_differences(robot: cdpr.Robot,
                                                                lB0: float) -> None:
    # H = d [lB0, lA] / d [lB0, e] at e = 0: column 1 is d lA / d lB0 along the static solutions
    # (finite differences of predict), column 2 is d lA / d lE at fixed lB0, i.e. the inverse of
    # the estimation mode's d lE / d lA (AD through the public sensitivity)
    f = QuasiStaticEKF(robot)
    s = ActuatorSolver(robot)
    st = s.predict(lB0)
    ys = np.r_[np.asarray(st.C).ravel(), st.lE, st.tension_B, st.tension_D, st.lA]
    yf = np.r_[np.asarray(st.C).ravel(), st.tension_B, st.tension_D, st.lA]
    y, H, J = (np.array(v) for v in f.linearisation(ys, yf, st.lE, lB0, robot.pose.as_vector()))
    h = 1e-6
    dlA = (float(s.predict(lB0 + h).lA) - float(s.predict(lB0 - h).lA)) / (2 * h)
    assert H[0] == pytest.approx([1.0, 0.0])
    assert H[1, 0] == pytest.approx(dlA, rel=1e-6)
    assert H[1, 1] == pytest.approx(1.0 / s.sensitivity(lB0, float(st.lA)).dlE_dlA, rel=1e-9)
    assert y.ravel()[0] == pytest.approx(float(st.lE)) and J[0, 1] == pytest.approx(1.0)


def test_compiled_and_interpreted_agree(ramp_runs: dict) -> None:
    _, _, zB, zA, res = ramp_runs["runs"][0]
    other = ramp_runs["filter"].run(zB[:50], zA[:50], compiled=False)
    assert np.allclose(other.y, res.y[:50], rtol=0, atol=1e-9)
    assert np.allclose(other.P, res.P[:50], rtol=1e-9, atol=0)


def test_ukf_agrees_with_ekf_within_sigma(ramp_runs: dict) -> None:
    # two different approximations of the same posterior: far closer than either's sigma
    for (_, truth, _, _, a), (_, _, _, _, b) in zip(ramp_runs["runs"], ramp_runs["ukf"],
                                                    strict=True):
        assert np.all(np.abs(a.lE - b.lE) <= 0.2 * a.sigma_lE)
        assert np.allclose(b.sigma_lE, a.sigma_lE, rtol=0.05)
        assert np.all(np.abs(b.lE - np.asarray(truth.lE)) <= 5 * b.sigma_lE)


def test_reading_quantises(robot: cdpr.Robot) -> None:
    # the filters' readings are cdpr.sensors encoders; R is their sd (noise and rounding)
    rng = np.random.default_rng(0)
    truth = np.linspace(0.0, 0.1, 1001)
    enc = lx_ep_40("lA")
    count = enc.count
    z = enc.read(truth, rng)
    assert np.allclose(z / count, np.round(z / count))
    assert np.all(np.abs(z - truth) <= count / 2 + 1e-15)
    assert lx_ep_40("lA", noise_sd=3e-4).sd == pytest.approx(np.hypot(3e-4, count / np.sqrt(12)))
    f = QuasiStaticEKF(robot, lA_sensor=lx_ep_40("lA", noise_sd=3e-4))
    assert f.R[1] == pytest.approx(3e-4**2 + count**2 / 12)


def test_bad_inputs(robot: cdpr.Robot) -> None:
    with pytest.raises(InvalidInputError, match="count"):
        Encoder("lA", 0.0)
    with pytest.raises(InvalidInputError, match="lA_sensor"):
        QuasiStaticEKF(robot, lA_sensor=4e-4)
    with pytest.raises(InvalidInputError, match="q_e"):
        QuasiStaticEKF(robot, q_e=-1.0)
    with pytest.raises(InvalidInputError, match="lA_readings"):
        QuasiStaticEKF(robot).run([0.6, 0.61], [0.1])


def test_built_objects_are_shared_through_the_cache(robot: cdpr.Robot) -> None:
    import cdpr.cache

    a = QuasiStaticEKF(robot)
    step, compiled, rf = a.step, a.compiled_step, a.fixed_rootfinder
    before = cdpr.cache.info()["misses"]
    b = QuasiStaticEKF(cdpr.load_example("sensors2018"))  # an equal robot, another object
    assert b.step is step and b.compiled_step is compiled and b.fixed_rootfinder is rf
    assert cdpr.cache.info()["misses"] == before  # nothing built
    u = QuasiStaticUKF(robot)
    assert u.fixed_rootfinder is rf and u.step is not step  # same model parts, another update
    assert QuasiStaticEKF(robot, q_e=3e-5).step is not step  # Q is part of the key
    heavy = robot.replace_actuator(mass_EE2=0.4)
    assert QuasiStaticEKF(heavy).fixed_rootfinder is not rf  # another robot's content
