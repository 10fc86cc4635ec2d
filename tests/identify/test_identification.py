"""Identification on seeded synthetic experiments whose truth is known."""

from __future__ import annotations

import numpy as np
import pytest

from cdpr import DataFileError, InvalidInputError, load_example
from cdpr.identify.problem import Identifier, identify
from cdpr.identify.synthetic import measure, paper_sweep, simulate
from cdpr.sensors.data import Experiment
from cdpr.sensors.encoder import Sensors, lx_ep_40, winch_encoder

BASE = load_example("sensors2018_prototype")
# a prototype whose nylon is softer, spring slightly weaker and EE2 lighter than the model's
TRUE = {"EA_B": 850.0, "kA": 60.0, "mass_EE2": 0.40}
SENSORS = Sensors(winch_encoder(), lx_ep_40("lA", noise_sd=2e-4), lx_ep_40("lE", noise_sd=2e-4))
LB0 = (0.6276, 0.6742)  # the prototype's measured stretch (docs/prototype.md)


@pytest.fixture(scope="module")
def truth20():
    return simulate(BASE.replace_actuator(**TRUE), np.linspace(*LB0, 20))


def test_true_parameters_inside_the_95_percent_intervals(truth20):
    # 40 seeded runs: a correct 95 % interval misses with probability 0.05, so the number of
    # hits of each parameter is Binomial(40, 0.95) (mean 38); the issue asks for >= 36 (90 %)
    ident = Identifier(BASE, list(TRUE), SENSORS)
    hits = dict.fromkeys(TRUE, 0)
    for seed in range(40):
        res = ident.fit(measure(truth20, SENSORS, seed))
        assert res.identifiable
        for est in res.estimates:
            lo, hi = est.ci95
            hits[est.name] += lo <= TRUE[est.name] <= hi
    assert all(h >= 36 for h in hits.values()), hits


def test_interval_widths_shrink_as_one_over_root_n():
    true = BASE.replace_actuator(**TRUE)
    se = {}
    for n in (20, 80):
        truth = simulate(true, np.linspace(*LB0, n))
        res = identify(BASE, measure(truth, SENSORS, 3), list(TRUE), SENSORS)
        se[n] = np.array([e.se for e in res.estimates])
    ratio = se[20] / se[80]
    np.testing.assert_allclose(ratio, 2.0, rtol=0.2)


def test_noise_free_data_give_the_truth_back():
    # without noise the only error is quantisation: the estimate must be within its own interval
    true = BASE.replace_actuator(EA_B=TRUE["EA_B"], kA=TRUE["kA"])
    truth = simulate(true, paper_sweep("up"))
    res = identify(BASE, measure(truth, Sensors.prototype(), None), ["EA_B", "kA"])
    for est in res.estimates:
        assert abs(est.value - TRUE[est.name]) < 3 * est.se
    assert res.robot.actuator().EA_B == res["EA_B"].value
    assert res.dof == 3 * truth.lB0.shape[0] - 2 - truth.lB0.shape[0]


def test_several_experiments_and_sensor_offsets():
    true = BASE.replace_actuator(kA=61.0)
    sensors_true = Sensors(winch_encoder(), lx_ep_40("lA", offset=1.5e-3, noise_sd=1e-4), None)
    nominal = Sensors(winch_encoder(), lx_ep_40("lA", noise_sd=1e-4), None)
    up = measure(simulate(true, paper_sweep("up")[::4]), sensors_true, 1, name="up")
    down = measure(simulate(true, paper_sweep("down")[::4]), sensors_true, 2, name="down")
    res = identify(BASE, [up, down], "kA,lA_offset", nominal)
    assert set(res.residuals) == {"up", "down"}
    for est, want in zip(res.estimates, (61.0, 1.5e-3), strict=True):
        assert abs(est.value - want) < 4 * est.se
    assert res.sensors.lA.offset == res["lA_offset"].value
    assert -1 <= res.correlation[0, 1] <= 1


def test_spring_law_parameters_from_lA_only_are_named_not_fitted():
    # tA = F_enc + kA (lA - lA0): F_enc and lA0 only enter as F_enc - kA lA0
    truth = simulate(BASE, np.linspace(*LB0, 20))
    sensors = Sensors(winch_encoder(), lx_ep_40("lA", noise_sd=2e-4), None)
    res = identify(BASE, measure(truth, sensors, 0), ["kA", "lA0", "F_enc"], sensors)
    assert not res.identifiable
    assert set(res.diagnosis.unidentifiable) >= {"lA0", "F_enc"}
    assert res.estimates == ()
    assert "lA0" in res.diagnosis.message() and "F_enc" in res.diagnosis.message()
    with pytest.raises(InvalidInputError):
        res["kA"]
    # a parameter with no effect on what was recorded (no lE channel) is named too
    res = identify(BASE, measure(truth, sensors, 0), ["kA", "lE_offset"], sensors)
    assert res.diagnosis.unidentifiable == ("lE_offset",)


def test_bad_requests():
    with pytest.raises(InvalidInputError):
        Identifier(BASE, ["kA", "no_such"])
    with pytest.raises(InvalidInputError):
        Identifier(BASE, "kA,kA")
    with pytest.raises(InvalidInputError):
        Identifier(BASE, [])
    with pytest.raises(DataFileError):
        Experiment([0.0, 0.1], [0.63, np.nan], [0.09, 0.09])
