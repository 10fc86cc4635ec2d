"""Identification of the spring curve k(l): a monotone force table in the same least squares."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cdpr import InvalidInputError, load, load_example, save
from cdpr.cli import main
from cdpr.identify import (
    Identifier,
    SpringCurveEstimate,
    measure,
    paper_sweep,
    plot_spring_curve,
    simulate,
)
from cdpr.identify.noise import FitWarning
from cdpr.sensors import Sensors, lx_ep_40, winch_encoder

BASE = load_example("sensors2018_prototype")
KA = BASE.actuator().kA
SENSORS = Sensors(winch_encoder(), lx_ep_40("lA", noise_sd=2e-4), lx_ep_40("lE", noise_sd=2e-4))
#: the true spring: linear (the model's kA) up to 70 mm, stiffening beyond (x 2.5 at 100 mm)
KNOTS = np.array([0.05, 0.06, 0.07, 0.08, 0.09, 0.10])
FORCES = np.array([KA * x if x <= 0.07 else KA * 0.07 + KA * (x - 0.07) * (1 + 30 * (x - 0.07))
                   for x in KNOTS])
TRUE = BASE.replace_actuator(spring_curve=np.column_stack([KNOTS, FORCES]))


@pytest.fixture(scope="module")
def sweeps():
    return simulate(TRUE, paper_sweep("up")), simulate(TRUE, paper_sweep("down"))


def test_the_curve_is_recovered_inside_its_95_percent_band_at_the_knots(sweeps):
    # the true law is in the fitted family (same knots): each knot's 95 % band covers the truth
    # with probability 0.95, so over 20 seeds the hits are Binomial(20, 0.95) (mean 19);
    # "most seeds" is >= 17 (P(X <= 16) = 1.6 % per knot)
    up, down = sweeps
    ident = Identifier(BASE, "spring_curve", SENSORS, knots=KNOTS)
    hits = np.zeros(KNOTS.size)
    for seed in range(20):
        res = ident.fit([measure(up, SENSORS, seed), measure(down, SENSORS, 1000 + seed)])
        assert res.identifiable
        lo, hi = res.spring_curve.ci95
        hits += (lo <= FORCES) & (FORCES <= hi)
        assert np.all(np.diff(res.spring_curve.forces) >= -1e-9)  # monotone by the bounds
    assert np.all(hits >= 17), hits
    # the linear start is far outside the band where the spring stiffens
    lo, hi = res.spring_curve.ci95
    start = res.spring_curve.start
    assert np.all((start[-2:] < lo[-2:]) | (start[-2:] > hi[-2:]))


def test_curve_result_band_table_and_model_file(sweeps, tmp_path):
    up, _ = sweeps
    res = Identifier(BASE, "EA_B,spring_curve", SENSORS, knots=4).fit(measure(up, SENSORS, 5))
    c = res.spring_curve
    assert isinstance(c, SpringCurveEstimate) and res.identifiable
    assert res.names == ("EA_B", "spring_curve.F0", "spring_curve.dF1", "spring_curve.dF2",
                         "spring_curve.dF3")
    # knots spread over the extensions the lA readings cover
    lA = measure(up, SENSORS, 5).lA
    assert c.extensions[0] == pytest.approx(lA.min()) and c.extensions[-1] == pytest.approx(lA.max())
    # knot forces are F0 + cumulative increments, their variances T cov T^T
    v = {e.name: e for e in res.estimates}
    np.testing.assert_allclose(c.forces, v["spring_curve.F0"].value + np.r_[0, np.cumsum(
        [v[f"spring_curve.dF{i}"].value for i in (1, 2, 3)])], rtol=1e-12)
    assert c.se[0] == pytest.approx(v["spring_curve.F0"].se)
    f, lo, hi = c.band(c.extensions)
    np.testing.assert_allclose(f, c.forces, rtol=1e-12)
    np.testing.assert_allclose(np.c_[lo, hi], np.c_[c.ci95], rtol=1e-12)
    # the fitted model carries the curve, and its model file round-trips
    fitted = res.robot.actuator()
    np.testing.assert_allclose(fitted.spring_curve, np.c_[c.extensions, c.forces], atol=1e-12)
    path = tmp_path / "fit.toml"
    save(res.robot, path)
    assert load(path) == res.robot
    json.dumps(res.as_dict())  # plain JSON
    plot_spring_curve(res, TRUE.actuator().spring_force, tmp_path / "curve.png")
    assert (tmp_path / "curve.png").is_file()
    with pytest.warns(FitWarning, match="chi2/dof"):  # a linear spring fitted to a stiffening one
        linear = Identifier(BASE, "EA_B", SENSORS).fit(measure(up, SENSORS, 5))
    with pytest.raises(InvalidInputError, match="result"):
        plot_spring_curve(linear)


@pytest.mark.parametrize("fit, named", [("spring_curve,kA", {"kA"}),
                                        ("spring_curve,F_enc", {"F_enc", "spring_curve.F0"}),
                                        ("spring_curve,lA0", {"lA0", "spring_curve.F0"})])
def test_non_identifiable_curve_requests_are_named(sweeps, fit, named):
    # with the curve, kA no longer enters the model; F_enc and lA0 (at the linear start, a shift
    # of the extension is a constant force) act as the curve's own offset F0
    res = Identifier(BASE, fit, SENSORS, knots=KNOTS).fit(measure(sweeps[0], SENSORS, 2))
    assert not res.identifiable
    assert set(res.diagnosis.unidentifiable) == named
    assert res.spring_curve is None and not res.estimates


def test_a_knot_outside_the_data_is_named(sweeps):
    knots = np.r_[KNOTS, 0.2, 0.3]  # no reading beyond 0.094 m: the last knot has no information
    res = Identifier(BASE, "spring_curve", SENSORS, knots=knots).fit(measure(sweeps[0], SENSORS, 3))
    assert not res.identifiable
    assert "spring_curve.dF7" in res.diagnosis.unidentifiable


@pytest.mark.parametrize("knots", [1, 0, True, [0.1], [0.05, 0.05], [0.06, 0.05], "x", [np.nan, 1]])
def test_bad_knots_are_refused(knots):
    with pytest.raises(InvalidInputError, match="knots"):
        Identifier(BASE, "spring_curve", SENSORS, knots=knots)


def test_cli_fits_a_spring_curve(capsys, tmp_path, sweeps):
    up, down = sweeps
    paths = [measure(up, SENSORS, 7).save_csv(tmp_path / "up.csv"),
             measure(down, SENSORS, 8).save_csv(tmp_path / "down.csv")]
    out = tmp_path / "fit.toml"
    code = main(["identify", "sensors2018_prototype", *map(str, paths), "--fit", "spring_curve",
                 "--knots", "4", "--lA-noise", "2e-4", "--lE-noise", "2e-4", "--out", str(out),
                 "--json"])
    data = json.loads(capsys.readouterr().out)
    assert code == 0 and data["identifiable"]
    curve = data["spring_curve"]
    assert len(curve["force_N"]) == 4
    np.testing.assert_allclose(load(out).actuator().spring_curve[:, 1], curve["force_N"])
    # 4 knots spread over the data are not the truth's knots: the fit is a piecewise-linear
    # approximation of the true curve, off by at most about the interpolation error
    # h (s_max - s_min) / 4 (h: knot spacing, s: the truth's segment slopes) plus its noise
    x = np.array(curve["extension_m"])
    truth = TRUE.actuator().spring_force(x)
    slopes = np.diff(FORCES) / np.diff(KNOTS)
    bound = np.diff(x)[0] * (slopes.max() - slopes.min()) / 4 + 3 * np.array(curve["se_N"])
    assert np.all(np.abs(np.array(curve["force_N"]) - truth) < bound)
