"""Repeatability and deviation tables (the paper's Tables 8-10) on data with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cdpr import InvalidInputError, load_example
from cdpr.identify.plots import plot_residuals
from cdpr.identify.problem import identify
from cdpr.identify.synthetic import measure, paper_sweep, simulate
from cdpr.identify.tables import deviation_table, predict_readings, repeatability_table
from cdpr.sensors.data import Experiment
from cdpr.sensors.encoder import Sensors


def test_deviation_table_by_hand():
    predicted = np.array([0.054, 0.064, 0.074, 0.084, 0.094])
    err = np.array([-3.5e-3, 0.0, -1.0e-3, -0.5e-3, -1.0e-3])
    t = deviation_table(predicted + err, predicted)
    assert t["max_error"] == pytest.approx(-3.5e-3)
    assert t["min_error"] == 0.0
    assert t["mean_error"] == pytest.approx(-1.2e-3)
    assert t["sd_error"] == pytest.approx(np.std(err, ddof=1))
    span = (0.094 - 1e-3) - (0.054 - 3.5e-3)
    assert t["relative_error"] == pytest.approx(-1.2e-3 / span)
    with pytest.raises(InvalidInputError):
        deviation_table([0.1, 0.2], [0.1])


def _run(lB0, lA, name):
    return Experiment(0.025 * np.arange(len(lB0)), lB0, lA, None, None, name)


def test_repeatability_of_shifted_runs():
    lB0 = np.linspace(0.63, 0.67, 50)
    lA = 0.094 - (lB0 - 0.63)
    d = 2e-3
    runs = [_run(lB0, lA, "a"), _run(lB0[::-1], (lA + d)[::-1], "b")]  # one run goes down
    t = repeatability_table(runs, "lA")
    assert t["max_range"] == pytest.approx(d) and t["mean_range"] == pytest.approx(d)
    assert t["max_sd"] == pytest.approx(d / math.sqrt(2))
    with pytest.raises(InvalidInputError):
        repeatability_table(runs, "lE")  # not recorded
    with pytest.raises(InvalidInputError):
        repeatability_table(runs[:1], "lA")


def test_predicted_readings_of_the_true_model_are_within_half_a_count(tmp_path):
    robot = load_example("sensors2018_prototype")
    sensors = Sensors.prototype()
    e = measure(simulate(robot, paper_sweep("down")), sensors, None)
    pred = predict_readings(robot, e, sensors)
    assert "invalid_samples" not in pred
    for ch in ("lA", "lE"):
        enc = sensors.channels()[ch]
        assert np.max(np.abs(getattr(e, ch) - pred[ch])) <= 0.5 * enc.count * (1 + 1e-6)
        t = deviation_table(getattr(e, ch), pred[ch])
        assert abs(t["mean_error"]) < enc.count / 2
    res = identify(robot, e, ["kA"], sensors)
    fig = plot_residuals(res, tmp_path / "res.png")
    assert (tmp_path / "res.png").is_file() and fig is not None
