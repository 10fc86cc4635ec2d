"""Hypothesis properties of the filters against independent oracles (cheap: modest examples).

- one lA reading 0-20 sd off (either sign, any sample), every filter and outlier handling that
  gates: the estimate stays within 5 of its own sigma of the energy-minimum truth
  (tests/energy_reference.py, no cdpr code) at every sample; from 8 sd on the reading is flagged,
  a rejected reading's value changes nothing (bit-identical runs), a de-weighted one moves the
  estimate by at most sqrt(gamma) sd of the update without it (linear regression of lE on lA);
- non-finite readings anywhere in a run: refused with InvalidInputError, and the stepper ends
  bit-identical to one that never saw them;
- the gate equals scipy's chi-square quantile.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pytest
from energy_reference import energy_equilibrium
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.stats import chi2

import cdpr
from cdpr.errors import InvalidInputError
from cdpr.estimation.ekf import QuasiStaticEKF
from cdpr.estimation.gating import gate_threshold
from cdpr.estimation.ukf import QuasiStaticUKF

N = 60
SETTINGS = settings(max_examples=30, deadline=None)


@lru_cache(maxsize=1)
def _case() -> tuple:
    robot = cdpr.load_example("sensors2018")
    lB0 = 0.70 - 0.0008 * np.arange(N)
    lE, lA, x0 = [], [], None
    for v in lB0:
        e = energy_equilibrium(robot, float(v), x0=x0)
        x0 = np.r_[e["C"], e["lE"]]
        lE.append(e["lE"])
        lA.append(e["lA"])
    return robot, lB0, np.array(lE), np.array(lA)


@lru_cache(maxsize=8)
def _filter(kind: str, outliers: str) -> QuasiStaticEKF:
    cls = QuasiStaticEKF if kind == "ekf" else QuasiStaticUKF
    return cls(_case()[0], outliers=outliers)


@SETTINGS
@given(kind=st.sampled_from(["ekf", "ukf"]), outliers=st.sampled_from(["reject", "inflate"]),
       k=st.integers(5, N - 1), offset=st.floats(0.0, 20.0), sign=st.sampled_from([-1.0, 1.0]),
       seed=st.integers(0, 2**16))
def test_one_outlier_never_throws_the_estimate_off(kind, outliers, k, offset, sign, seed) -> None:
    _, lB0, lE, lA = _case()
    f = _filter(kind, outliers)
    rng = np.random.default_rng(seed)
    zB, zA = f.lB0_sensor.read(lB0, rng), f.lA_sensor.read(lA, rng)
    zA[k] += sign * offset * f.lA_sensor.sd
    res = f.run(zB, zA)
    assert np.all(np.abs(res.lE - lE) <= 5 * res.sigma_lE)  # as test_ekf: 5 sigma, every sample
    if offset >= 8:  # far beyond the gate: flagged, and of bounded effect
        assert res.gated[k, 1]
        if outliers == "reject":  # not used at all: its value does not matter
            zA[k] = 0.5
            assert np.array_equal(f.run(zB, zA).y, res.y)
        else:  # de-weighted: moves lE from the update without it (the rejecting filter's) by
            # at most sqrt(gamma) of that update's sd (the reading sits on the gate)
            without = _filter(kind, "reject").run(zB, zA)
            shift = abs(res.lE[k] - without.lE[k])
            assert shift <= np.sqrt(f.gamma) * without.sigma_lE[k] * (1 + 1e-9)


@SETTINGS
@given(kind=st.sampled_from(["ekf", "ukf"]),
       bad=st.lists(st.tuples(st.integers(1, N - 1), st.integers(0, 1),
                              st.sampled_from([np.nan, np.inf, -np.inf])), min_size=1, max_size=4))
def test_non_finite_readings_are_refused_without_a_trace(kind, bad) -> None:
    _, lB0, _, lA = _case()
    f = _filter(kind, "reject")
    rng = np.random.default_rng(1)
    zB, zA = f.lB0_sensor.read(lB0, rng), f.lA_sensor.read(lA, rng)
    a, b = f.stepper(float(zB[0])), f.stepper(float(zB[0]))
    at = {}
    for k, which, v in bad:
        at.setdefault(k, []).append((which, v))
    for k in range(N):
        for which, v in at.get(k, []):
            a.z[:] = zB[k], zA[k]
            a.z[which] = v
            with pytest.raises(InvalidInputError):
                a.update()
        for s in (a, b):
            s.z[:] = zB[k], zA[k]
            s.update()
    for name in ("x", "P", "y", "sigma", "nis", "d", "gated", "guess"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name


@settings(max_examples=60, deadline=None)
@given(p=st.floats(1e-6, 1 - 1e-9))
def test_gate_is_the_chi_square_quantile(p: float) -> None:
    assert gate_threshold(p) == pytest.approx(chi2.ppf(p, 1), rel=1e-9, abs=1e-15)
