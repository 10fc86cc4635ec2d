"""Innovation gating of the EKF and UKF (cdpr.estimation.gating) on outlying and biased readings.

Truth: the minimum of total potential energy (tests/energy_reference.py: plain numpy and scipy,
no cdpr code) along a winch ramp on sensors2018; readings: the truth through the cdpr.sensors
encoders with a seed, then outliers or a bias added. Coverage is the fraction of samples whose
true lE lies within the filter's own 2-sigma interval.
"""

from __future__ import annotations

import numpy as np
import pytest
from energy_reference import energy_equilibrium
from scipy.stats import chi2

import cdpr
from cdpr.errors import InvalidInputError
from cdpr.estimation.ekf import QuasiStaticEKF
from cdpr.estimation.gating import gate_threshold
from cdpr.estimation.ukf import QuasiStaticUKF

FILTERS = {"ekf": QuasiStaticEKF, "ukf": QuasiStaticUKF}
#: (sample, what is done to its lA reading): far out of the spring's range, 20 sd and 8 sd off
OUTLIERS = ((30, "set", 0.5), (60, "sd", -20.0), (90, "sd", 8.0))


@pytest.fixture(scope="module")
def robot() -> cdpr.Robot:
    return cdpr.load_example("sensors2018")


@pytest.fixture(scope="module")
def truth(robot: cdpr.Robot) -> dict:
    lB0 = 0.70 - 0.0006 * np.arange(150)
    rows, x0 = [], None
    for v in lB0:
        e = energy_equilibrium(robot, float(v), x0=x0)
        x0 = np.r_[e["C"], e["lE"]]
        rows.append(e)
    return {"lB0": lB0, "lE": np.array([e["lE"] for e in rows]),
            "lA": np.array([e["lA"] for e in rows])}


def _readings(f: QuasiStaticEKF, truth: dict) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(0)
    return f.lB0_sensor.read(truth["lB0"], rng), f.lA_sensor.read(truth["lA"], rng)


def _with_outliers(zA: np.ndarray, sd: float) -> np.ndarray:
    z = zA.copy()
    for k, how, v in OUTLIERS:
        z[k] = v if how == "set" else z[k] + v * sd
    return z


def _coverage(res, truth: dict) -> np.ndarray:
    return np.abs(res.lE - truth["lE"]) <= 2 * res.sigma_lE


def test_gate_is_the_chi_square_quantile() -> None:
    for p in (0.9, 0.99, 0.9999):
        assert gate_threshold(p) == pytest.approx(chi2.ppf(p, 1), rel=1e-12)
    for bad in (0.0, 1.0, 1.5, "0.99"):
        with pytest.raises(InvalidInputError, match="gate"):
            gate_threshold(bad)


@pytest.mark.parametrize("kind", sorted(FILTERS))
@pytest.mark.parametrize("outliers", ["reject", "inflate"])
def test_outliers_flagged_and_the_estimate_covered(robot, truth, kind: str, outliers: str) -> None:
    f = FILTERS[kind](robot, outliers=outliers)
    zB, zA = _readings(f, truth)
    clean = f.run(zB, zA)
    res = f.run(zB, _with_outliers(zA, f.lA_sensor.sd))
    # flagged exactly where the outliers are, the lA reading only
    hit = [k for k, _, _ in OUTLIERS]
    assert np.array_equal(np.nonzero(res.gated[:, 1])[0], hit) and not res.gated[:, 0].any()
    assert not clean.gated.any()
    reasons = res.reasons()
    verb = "rejected" if outliers == "reject" else "de-weighted"
    assert reasons[30].startswith(f"lA {verb}: d = ") and reasons[29] == ""
    # the estimate stays covered by its own 2 sigma, and near the clean run's
    assert _coverage(clean, truth).all() and _coverage(res, truth).mean() >= 0.99
    assert np.max(np.abs(res.lE - clean.lE) / clean.sigma_lE) <= 0.5
    # without the gate the 0.5 m reading throws the estimate far off (the case)
    off = FILTERS[kind](robot, outliers="off").run(zB, _with_outliers(zA, f.lA_sensor.sd))
    assert np.max(np.abs(off.lE - truth["lE"]) / off.sigma_lE) > 50
    assert off.gated[30, 1]  # flagged even when used


@pytest.mark.parametrize("kind", sorted(FILTERS))
def test_a_rejected_reading_is_the_winch_only_update(robot, truth, kind: str) -> None:
    # rejecting lA at a sample equals an update whose lA reading carries no information: the
    # same filter with that reading's variance made huge (a plain Kalman update)
    f = FILTERS[kind](robot)
    zB, zA = _readings(f, truth)
    st = f.stepper(float(zB[0]))
    for k in range(30):
        st.z[:] = zB[k], zA[k]
        st.update()
    x0, P0, g0 = st.x.copy(), st.P.copy(), st.guess.copy()
    st.z[:] = zB[30], 0.5
    st.update()
    assert st.gated[1] == 1.0 and st.gated[0] == 0.0
    blind = FILTERS[kind](robot, lA_sensor=f.lA_sensor.with_errors(noise_sd=1e3), outliers="off")
    ref = blind.stepper(float(zB[0]), compiled=False)
    ref.reset(x0, P0, g0, st.pose)
    ref.z[:] = zB[30], 0.5
    ref.update()
    assert np.allclose(st.x, ref.x, rtol=0, atol=1e-12)
    assert np.allclose(st.P, ref.P, rtol=1e-6, atol=0)


@pytest.mark.parametrize("kind", sorted(FILTERS))
def test_stepper_refuses_a_non_finite_reading_and_keeps_its_state(robot, truth, kind) -> None:
    f = FILTERS[kind](robot)
    zB, zA = _readings(f, truth)
    a, b = f.stepper(float(zB[0])), f.stepper(float(zB[0]))
    for k in range(40):
        for st in (a, b):
            st.z[:] = zB[k], zA[k]
            st.update()
        if k in (10, 25):
            before = [v.copy() for v in (a.x, a.P, a.y, a.sigma, a.nis, a.d, a.gated)]
            for bad in (np.nan, np.inf, -np.inf):
                a.z[:] = zB[k + 1], bad
                with pytest.raises(InvalidInputError, match="z"):
                    a.update()
                a.z[:] = bad, zA[k + 1]
                with pytest.raises(InvalidInputError, match="z"):
                    a.update()
            after = (a.x, a.P, a.y, a.sigma, a.nis, a.d, a.gated)
            assert all(np.array_equal(u, v) for u, v in zip(before, after, strict=True))
    # the refused readings changed nothing: bit-identical to the stepper that never saw them
    assert np.array_equal(a.x, b.x) and np.array_equal(a.P, b.P) and np.array_equal(a.y, b.y)
    assert np.isfinite(a.y).all()
    a.pose[0] = np.nan
    a.z[:] = zB[41], zA[41]
    with pytest.raises(InvalidInputError, match="pose"):
        a.update()


@pytest.mark.parametrize("kind", sorted(FILTERS))
def test_a_biased_sensor_is_flagged(robot, truth, kind: str) -> None:
    # an undeclared constant lA offset (lA_bias_sd = 0) is absorbed by the state e (EE2's
    # departure from the static model): the filter takes it for a real departure, so its
    # interval misses the truth. What it can do is say so: the windowed NIS test flags the run;
    # the unbiased run is not flagged. (Declared, it is estimated: the next test.)
    f = FILTERS[kind](robot)
    zB, zA = _readings(f, truth)
    clean = f.run(zB, zA)
    biased = f.run(zB, zA + 3e-3)
    assert clean.inconsistent().mean() <= 0.01 and _coverage(clean, truth).all()
    assert _coverage(biased, truth).mean() < 0.5  # the failure the flag is there for
    assert biased.inconsistent().mean() >= 0.3
    # a large offset (25 sd) is beyond the gate from the first reading: every lA is rejected
    # (flagged), the estimate is the static model's, which here is the truth
    far = f.run(zB, zA + 1e-2)
    assert far.gated[:, 1].all() and _coverage(far, truth).all()
    with pytest.raises(InvalidInputError, match="window"):
        clean.inconsistent(window=0)


@pytest.mark.parametrize("kind", sorted(FILTERS))
@pytest.mark.parametrize("offset", [3e-3, -3e-3, 0.0])
def test_a_declared_offset_is_estimated_and_covered(robot, truth, kind: str, offset) -> None:
    # the sensor's zero declared uncertain (sd 2 mm, the offset 1.5 of it): the third state b
    # separates from e as d lA / d lE changes along the ramp; lE's interval holds the truth
    f = FILTERS[kind](robot, lA_bias_sd=2e-3)
    zB, zA = _readings(f, truth)
    res = f.run(zB, zA + offset)
    assert _coverage(res, truth).mean() >= 0.95
    assert abs(res.x[-1, 2] - offset) <= 3 * np.sqrt(res.P[-1, 2, 2])
    assert np.sqrt(res.P[-1, 2, 2]) < 0.25e-3  # learnt: far below its 2 mm prior
    assert not res.gated.any() and res.inconsistent().mean() <= 0.01
    with pytest.raises(InvalidInputError, match="lA_bias_sd"):
        FILTERS[kind](robot, lA_bias_sd=-1e-3)


def test_bad_gate_arguments(robot) -> None:
    with pytest.raises(InvalidInputError, match="outliers"):
        QuasiStaticEKF(robot, outliers="drop")
    with pytest.raises(InvalidInputError, match="gate"):
        QuasiStaticUKF(robot, gate=1.0)
