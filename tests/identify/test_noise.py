"""Identification says when the declared noise does not explain the fit, and can estimate it.

Oracles: scipy.stats' chi-square quantiles for the test's p-value; synthetic experiments whose noise and
parameters are known (:mod:`cdpr.identify.synthetic`) for the warning, the estimated noise and
the intervals' coverage (issue 23: >= 90 % of 20 seeds).
"""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest
from scipy import stats

from cdpr import load_example
from cdpr.cli import main
from cdpr.identify.noise import FitWarning, chi2_p_value, chi2_warning
from cdpr.identify.problem import Identifier
from cdpr.identify.synthetic import measure, simulate
from cdpr.sensors.encoder import Sensors, lx_ep_40, winch_encoder

BASE = load_example("sensors2018_prototype")
TRUE = {"EA_B": 850.0, "kA": 60.0, "mass_EE2": 0.40}
NOISE = 6e-4  # [m] the readings' white noise, 1.5 counts of the LX-EP-40
REAL = Sensors(winch_encoder(), lx_ep_40("lA", noise_sd=NOISE), lx_ep_40("lE", noise_sd=NOISE))
QUANTISED = Sensors(winch_encoder(), lx_ep_40("lA"), lx_ep_40("lE"))
TRUTH = simulate(BASE.replace_actuator(**TRUE), np.linspace(0.6276, 0.6742, 40))


@pytest.mark.parametrize("dof", [3, 10, 100, 2000])
@pytest.mark.parametrize("q", [1e-5, 1e-3, 0.05, 0.5, 0.95, 0.999, 1 - 1e-5])
def test_the_p_value_is_the_chi_square_law(dof, q):
    x = stats.chi2.ppf(q, dof)  # the q-quantile: the two-sided p there is 2 min(q, 1 - q)
    assert chi2_p_value(x, dof) == pytest.approx(2 * min(q, 1 - q), rel=1e-6)


def test_a_chi2_near_its_dof_gives_no_warning():
    assert chi2_warning(100.0, 100) == "" and chi2_warning(130.0, 100) == ""
    assert "too narrow" in chi2_warning(820.0, 100) and "too wide" in chi2_warning(40.0, 100)


def _fit(e, sensors, noise):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = Identifier(BASE, list(TRUE), sensors).fit(e, noise=noise)
    return res, [w for w in caught if issubclass(w.category, FitWarning)]


def test_undeclared_noise_warns_and_its_estimate_gives_intervals_that_cover():
    hits = {"declared": dict.fromkeys(TRUE, 0), "estimate": dict.fromkeys(TRUE, 0)}
    warned = 0
    reading_sd = np.hypot(QUANTISED.lA.quantisation_sd, NOISE)
    for seed in range(20):
        e = measure(TRUTH, REAL, seed)
        res, caught = _fit(e, QUANTISED, "declared")
        warned += bool(caught) and bool(res.warnings) and res.chi2_per_dof > 5
        est, caught = _fit(e, QUANTISED, "estimate")
        assert not caught and not est.warnings
        assert est.chi2_per_dof == pytest.approx(1.0, abs=1e-3)
        for ch, sd in est.noise_sd.items():  # 38 readings a channel: the sd within 40 %
            assert abs(sd / reading_sd - 1) < 0.4, (seed, ch, sd)
            assert est.sensors.channels()[ch].reading_sd == pytest.approx(sd)
        for mode, r in (("declared", res), ("estimate", est)):
            for p in r.estimates:
                lo, hi = p.ci95
                hits[mode][p.name] += lo <= TRUE[p.name] <= hi
    assert warned == 20
    assert all(h >= 18 for h in hits["estimate"].values()), hits
    assert min(hits["declared"].values()) < 18, hits  # what the warning is about


def test_declared_noise_rarely_warns():
    # p < 1e-3 two-sided: 20 seeds with the right noise give a warning with probability 0.02
    warned = sum(bool(_fit(measure(TRUTH, REAL, seed), REAL, "declared")[1]) for seed in range(20))
    assert warned <= 1


def test_the_command_line_reports_the_warning_and_estimates_the_noise(capsys, tmp_path):
    f = measure(TRUTH, REAL, 3).save_csv(tmp_path / "noisy.csv")
    assert main(["identify", "sensors2018_prototype", str(f), "--fit", "EA_B,kA", "--json"]) == 0
    cap = capsys.readouterr()
    out = json.loads(cap.out)
    assert out["warnings"] and out["chi2_per_dof"] > 5 and out["chi2_p_value"] < 1e-3
    assert cap.err.startswith("cdpr identify: warning: chi2/dof") and cap.err.count("\n") == 1
    assert main(["identify", "sensors2018_prototype", str(f), "--fit", "EA_B,kA", "--json",
                 "--estimate-noise"]) == 0
    cap = capsys.readouterr()
    out = json.loads(cap.out)
    assert cap.err == "" and out["warnings"] == [] and set(out["noise_estimated_sd_m"]) == {
        "lA", "lE"}
    assert out["chi2_per_dof"] == pytest.approx(1.0, abs=1e-3)
