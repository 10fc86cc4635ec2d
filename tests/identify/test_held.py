"""The check of held parameters: a score test per held value, and what the fit depends on.

Oracles: an actual refit with the held parameter released (IPOPT, not the linearisation) for the
score statistic, the shift and the moves; synthetic experiments whose truth is known
(:mod:`cdpr.identify.synthetic`) for detection and false alarms.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from cdpr import load_example
from cdpr.identify.noise import FitWarning
from cdpr.identify.problem import Identifier
from cdpr.identify.synthetic import measure, paper_sweep, simulate
from cdpr.sensors.encoder import Sensors, lx_ep_40, winch_encoder

BASE = load_example("sensors2018_prototype")
M0 = BASE.actuator().mass_EE2
SENSORS = Sensors(winch_encoder(), lx_ep_40("lA", noise_sd=2e-4), lx_ep_40("lE", noise_sd=2e-4))
FIT = ["EA_B", "kA"]


def _sweeps(**truth):
    robot = BASE.replace_actuator(EA_B=850.0, kA=60.0, **truth)
    return [simulate(robot, paper_sweep(d)) for d in ("up", "down")]


def _fit(truths, seed, fit=FIT):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = Identifier(BASE, fit, SENSORS).fit(
            [measure(t, SENSORS, 2 * seed + i, name=f"run{i}") for i, t in enumerate(truths)])
    return res, [str(w.message) for w in caught if issubclass(w.category, FitWarning)]


def test_the_score_test_is_the_refit_with_the_held_value_released():
    truth = simulate(BASE.replace_actuator(EA_B=850.0, kA=60.0, mass_EE2=0.95 * M0),
                     np.linspace(0.6276, 0.6742, 30))
    e = measure(truth, SENSORS, 1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FitWarning)
        held = Identifier(BASE, FIT, SENSORS).fit(e)
        free = Identifier(BASE, [*FIT, "mass_EE2"], SENSORS).fit(e)
    h = next(x for x in held.held if x.name == "mass_EE2")
    # linearised at the held fit's optimum against the released fit: chi2 drop, shift, moves
    assert h.score == pytest.approx(held.chi2 - free.chi2, rel=0.05)
    assert h.shift == pytest.approx(free["mass_EE2"].value - M0, rel=0.15)
    for name in FIT:
        assert h.moves[name] == pytest.approx((free[name].value - held[name].value)
                                              / held[name].se, rel=0.15)


def test_a_wrong_held_mass_is_named():
    truths = _sweeps(mass_EE2=0.9 * M0)
    for seed in range(3):
        res, caught = _fit(truths, seed)
        flagged = {h.name for h in res.held if h.flagged}
        assert "mass_EE2" in flagged, flagged
        assert caught and "held value is likely wrong" in caught[-1] and "mass_EE2" in caught[-1]
        assert any(d["name"] == "mass_EE2" for d in res.as_dict()["held_flagged"])


def test_correct_held_values_are_not_flagged():
    # Bonferroni p < 1e-3 over the held parameters: a false alarm has probability ~1e-3 a fit
    truths = _sweeps()
    for seed in range(8):
        res, caught = _fit(truths, seed)
        assert not [h.name for h in res.held if h.flagged] and not caught, seed


def test_a_held_value_the_data_cannot_check_is_named_in_the_report():
    # EA_D held at 1102.7 N while the truth is 850 N: kA's interval misses the truth, chi2/dof
    # stays near 1, and the data determine EA_D only to about +- 300 N once EA_B and kA are
    # fitted: the report says kA depends on EA_D beyond its interval
    truth = simulate(BASE.replace_actuator(EA_B=850.0, kA=60.0, EA_D=850.0),
                     np.linspace(0.6276, 0.6742, 60))
    for seed in range(3):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", FitWarning)
            res = Identifier(BASE, FIT, SENSORS).fit(measure(truth, SENSORS, seed))
        lo, hi = res["kA"].ci95
        assert not lo <= 60.0 <= hi and abs(res.chi2_per_dof - 1) < 0.3
        report = res.as_dict()["held_untestable"]
        ea = next(d for d in report if d["name"] == "EA_D")
        assert ea["shift_se"] > 0.1 * 1102.7 and "kA depends on the held EA_D" in ea["message"]
