"""Encoder models: counts from true lengths and back, quantisation bounds, stated sd."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cdpr import InvalidInputError
from cdpr.sensors.encoder import Encoder, Sensors, lx_ep_40, winch_count, winch_encoder


def test_prototype_counts_from_the_data_sheet_numbers():
    # 14 mm drum, 16 counts per motor turn, 275:1 gear: circumference / counts per drum turn
    assert winch_count() == pytest.approx(math.pi * 14e-3 / 4400, rel=1e-15)
    assert winch_count() == pytest.approx(9.996e-6, rel=1e-4)
    # 2.45 counts/mm: the paper's "0.4 mm/count" is 1/2.45 mm
    assert lx_ep_40().count == pytest.approx(1e-3 / 2.45, rel=1e-15)
    assert lx_ep_40().pull == 2.2
    assert winch_encoder().pull == 0.0


@pytest.mark.parametrize("enc", [
    lx_ep_40(),
    lx_ep_40(offset=1.3e-3, scale_error=0.0035),
    winch_encoder(offset=-0.545, scale_error=-0.01),
])
def test_round_trip_within_half_a_count(enc):
    x = np.linspace(0.05, 0.7, 2001)
    n = enc.counts(x)
    assert n.dtype == np.int64
    err = enc.length(n) - x
    assert np.max(np.abs(err)) <= 0.5 * enc.count / enc.gain * (1 + 1e-9)
    # counts -> length -> counts is the identity
    assert np.array_equal(enc.counts(enc.length(n)), n)


def test_sd_combines_quantisation_and_noise():
    enc = Encoder("lA", 4e-4, noise_sd=3e-4, scale_error=0.02)
    assert enc.quantisation_sd == pytest.approx(4e-4 / math.sqrt(12))
    assert enc.sd == pytest.approx(math.sqrt(4e-4**2 / 12 + 3e-4**2) / 1.02)


@pytest.mark.parametrize("noise", [0.0, 1e-4, 5e-4])
def test_simulated_readings_have_the_stated_sd(noise):
    # true lengths spread over many counts, so the quantisation error is uniform on +-count/2
    enc = lx_ep_40(offset=2e-3, scale_error=-0.003, noise_sd=noise)
    n = 200_000
    rng = np.random.default_rng(20181)
    x = rng.uniform(0.05, 0.10, n)
    err = enc.length(enc.counts(x, rng)) - x
    # the sample sd of n iid errors has a relative standard error sqrt((kurtosis - 1) / (4 n)),
    # below 1/sqrt(2 n) * 0.8 = 1.3e-3 for the uniform (kurtosis 1.8) up to the normal (3):
    # 2 % is more than ten standard errors; the mean must vanish within 5 standard errors
    assert np.std(err) == pytest.approx(enc.sd, rel=0.02)
    assert abs(np.mean(err)) < 5 * enc.sd / math.sqrt(n)


def test_noise_is_reproducible_by_seed():
    enc = lx_ep_40(noise_sd=2e-4)
    x = np.linspace(0.05, 0.09, 50)
    assert np.array_equal(enc.counts(x, 7), enc.counts(x, 7))
    assert not np.array_equal(enc.counts(x, 7), enc.counts(x, 8))
    assert np.array_equal(enc.counts(x, None), enc.counts(x))


@pytest.mark.parametrize("kwargs, name", [
    ({"name": "lA", "count": 0.0}, "count"),
    ({"name": "lA", "count": 4e-4, "noise_sd": -1e-4}, "noise_sd"),
    ({"name": "lA", "count": 4e-4, "scale_error": -1.0}, "scale_error"),
    ({"name": "", "count": 4e-4}, "name"),
    ({"name": "lA", "count": float("nan")}, "count"),
])
def test_bad_encoders_raise_typed_errors(kwargs, name):
    with pytest.raises(InvalidInputError) as err:
        Encoder(**kwargs)
    assert err.value.name == name


def test_bad_lengths_and_sensor_sets():
    with pytest.raises(InvalidInputError):
        lx_ep_40().counts([0.1, float("nan")])
    with pytest.raises(InvalidInputError):
        Sensors(lx_ep_40(), "lA")  # type: ignore[arg-type]
    s = Sensors.prototype()
    assert set(s.channels()) == {"lB0", "lA", "lE"}
    assert set(Sensors.prototype(lE=False).channels()) == {"lB0", "lA"}
