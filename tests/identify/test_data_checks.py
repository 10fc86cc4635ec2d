"""Identification refuses data that cannot determine its parameters, before IPOPT.

Data come from the synthetic generator (:mod:`cdpr.identify.synthetic`: equilibria of a known
truth read by modelled encoders); the refusals are checked against what the test did to the
data (the column it broke, the row it repeated), and the fits against the known truth.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cdpr import load_example
from cdpr.errors import DataFileError
from cdpr.identify.problem import Identifier
from cdpr.identify.synthetic import measure, simulate
from cdpr.sensors.data import Experiment
from cdpr.sensors.encoder import Sensors, lx_ep_40, winch_encoder

BASE = load_example("sensors2018_prototype")
TRUE = {"EA_B": 850.0, "kA": 60.0, "mass_EE2": 0.40}
NOISY = Sensors(winch_encoder(), lx_ep_40("lA", noise_sd=2e-4), lx_ep_40("lE", noise_sd=2e-4))
QUANTISED = Sensors(winch_encoder(), lx_ep_40("lA"), lx_ep_40("lE"))
TRUTH = simulate(BASE.replace_actuator(**TRUE), np.linspace(0.6276, 0.6742, 20))
GOOD = measure(TRUTH, NOISY, 1)


def _with(e: Experiment, **cols) -> Experiment:
    kw = {"time": e.time, "lB0": e.lB0, "lA": e.lA, "lE": e.lE, "name": "broken.csv"}
    kw.update(cols)
    return Experiment(**kw)


def _refused(exp, fit=tuple(TRUE), sensors=NOISY):
    with pytest.raises(DataFileError) as info:
        Identifier(BASE, list(fit), sensors).fit(exp)
    assert "IPOPT" not in str(info.value)
    return info.value


def test_lA_in_millimetres_is_refused_naming_the_unit():
    err = _refused(_with(GOOD, lA=GOOD.lA * 1000))
    assert err.column == "lA [m]" and err.path == "broken.csv" and "millimetres" in str(err)
    assert "[0, 0.12] m" in str(err)  # the spring's range (sensors2018_prototype: 0-120 mm)


def test_lA_beyond_the_spring_range_is_refused_naming_the_range():
    err = _refused(_with(GOOD, lA=np.full(20, 0.5)))
    assert err.column == "lA [m]" and err.value == 0.5 and "spring" in str(err)


def test_swapped_lA_and_lE_headers_are_named():
    err = _refused(_with(GOOD, lA=GOOD.lE, lE=GOOD.lA))
    assert err.column == "lA [m]" and "swapped" in str(err)


def test_lE_of_zero_is_refused_before_ipopt():
    err = _refused(_with(GOOD, lE=np.zeros(20)))
    assert err.column == "lE [m]" and err.value == 0.0


def test_one_row_is_refused_with_the_number_of_samples_needed():
    one = Experiment(GOOD.time[:1], GOOD.lB0[:1], GOOD.lA[:1], GOOD.lE[:1], name="one.csv")
    err = _refused(one)
    # 3 parameters + 1 lB0 from 3 readings: 2 samples (4 spare readings) are the least
    assert "at least 2 distinct samples" in str(err) and err.path == "one.csv"


def test_copies_of_one_sample_are_refused():
    k = 3
    copies = Experiment(0.025 * np.arange(104), np.full(104, GOOD.lB0[k]),
                        np.full(104, GOOD.lA[k]), np.full(104, GOOD.lE[k]), name="rep.csv")
    for sensors in (NOISY, QUANTISED):  # 104 identical noisy readings are not chance either
        err = _refused(copies, ["kA"], sensors)
        assert err.row == 1 and "repeats row 0" in str(err)


def test_repeats_within_the_declared_noise_are_accepted():
    # the same sweep read twice with noise: quantisation makes some pairs of rows equal, which
    # the declared noise explains; the fit runs and covers the truth
    a, b = measure(TRUTH, NOISY, 1), measure(TRUTH, NOISY, 2)
    both = np.vstack([a.lA, b.lA]), np.vstack([a.lE, b.lE])
    assert np.any((both[0][0] == both[0][1]) & (both[1][0] == both[1][1]))  # some equal rows
    res = Identifier(BASE, list(TRUE), NOISY).fit([a, b])
    assert res.identifiable
    for est in res.estimates:
        assert abs(est.value - TRUE[est.name]) < 5 * est.se


def test_without_noise_exact_repeats_are_refused():
    a = measure(TRUTH, QUANTISED, None)
    err = _refused([a, _with(a)], sensors=QUANTISED)
    assert err.path == "broken.csv" and err.row == 0 and "repeats row 0" in str(err)


def test_a_fitted_offset_may_move_the_readings_out_of_the_declared_range():
    # a 35 mm lA offset: outside the spring's range as declared, fine when the offset is fitted
    real = Sensors(winch_encoder(), lx_ep_40("lA", offset=0.035, noise_sd=2e-4),
                   lx_ep_40("lE", noise_sd=2e-4))
    truth = simulate(BASE.replace_actuator(kA=60.0), np.linspace(0.6276, 0.6742, 40))
    e = measure(truth, real, 0)
    res = Identifier(BASE, ["kA", "lA_offset"], NOISY).fit(e)
    for name, want in (("kA", 60.0), ("lA_offset", 0.035)):
        assert abs(res[name].value - want) < 5 * res[name].se
    err = _refused(e, ["kA"])
    assert err.column == "lA [m]" and "swapped" not in str(err)


# ---- properties ---------------------------------------------------------------------------

DEGENERATE = st.sampled_from(["mm", "beyond", "swap", "lE0", "few", "copies", "unrecorded"])


@settings(max_examples=30, deadline=None)
@given(kind=DEGENERATE, seed=st.integers(0, 2**16), n=st.integers(1, 60))
def test_property_degenerate_data_are_always_refused_or_flagged(kind, seed, n):
    e = measure(TRUTH, NOISY, seed)
    fit = list(TRUE)
    if kind == "mm":
        e = _with(e, lA=e.lA * 1000)
    elif kind == "beyond":
        e = _with(e, lA=e.lA + 0.2)
    elif kind == "swap":
        e = _with(e, lA=e.lE, lE=e.lA)
    elif kind == "lE0":
        e = _with(e, lE=np.zeros(e.n_samples))
    elif kind == "few":  # one sample: 2 spare readings for 3 parameters
        e = Experiment(e.time[:1], e.lB0[:1], e.lA[:1], e.lE[:1])
    elif kind == "copies":  # 15 or more: beyond what the declared noise explains (p < 1e-6)
        k, c = seed % e.n_samples, max(n, 15)
        e = Experiment(0.025 * np.arange(c), np.full(c, e.lB0[k]), np.full(c, e.lA[k]),
                       np.full(c, e.lE[k]))
        fit = ["kA"]
    else:  # the lE encoder's offset without an lE column: nothing determines it
        e = Experiment(e.time, e.lB0, e.lA)
        fit = ["kA", "lE_offset"]
    try:
        res = Identifier(BASE, fit, NOISY).fit(e)
    except DataFileError:
        assert kind != "unrecorded"
        return
    assert kind == "unrecorded" and not res.identifiable
    assert res.diagnosis.unidentifiable == ("lE_offset",)


@settings(max_examples=12, deadline=None)
@given(kA=st.floats(55.0, 70.0), EA_B=st.floats(700.0, 1300.0), seed=st.integers(0, 2**16),
       n=st.integers(12, 40))
def test_property_fits_of_synthetic_data_cover_the_truth(kA, EA_B, seed, n):
    truth = {"kA": kA, "EA_B": EA_B}
    exp = measure(simulate(BASE.replace_actuator(**truth), np.linspace(0.6276, 0.6742, n)),
                  NOISY, seed)
    res = Identifier(BASE, list(truth), NOISY).fit(exp)
    assert res.identifiable and res.dof == 2 * n - 2
    for est in res.estimates:  # 5 SE: a correct interval misses with probability 6e-7
        assert abs(est.value - truth[est.name]) < 5 * est.se, (est, truth)
    # chi2 with dof degrees of freedom: 6 sd above the mean has probability below 1e-6
    assert res.chi2 < res.dof + 6 * np.sqrt(2 * res.dof)
