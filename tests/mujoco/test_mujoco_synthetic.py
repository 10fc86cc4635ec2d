"""Synthetic experiments from a dynamic MuJoCo ramp (optional extra) read by the sensor models."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("mujoco")

from cdpr import load_example
from cdpr.identify.problem import identify
from cdpr.identify.synthetic import measure, paper_sweep, simulate
from cdpr.mujoco import ramp
from cdpr.sensors.encoder import Sensors

pytestmark = pytest.mark.mujoco


def test_a_damped_ramp_is_read_like_a_quasi_static_sweep():
    robot = load_example("sensors2018_prototype")
    up = paper_sweep("up")
    dyn = ramp(robot, up[0], up[-1], damping_C=0.5, damping_EE2=2.0, compare=False)
    sensors = Sensors.prototype()
    e = measure(dyn, sensors, 0, name="mujoco-up")
    assert e.n_samples == np.asarray(dyn.lB0).shape[0]
    # quantised readings of the dynamic lengths, within half a count
    assert np.max(np.abs(e.lA - dyn.lA)) <= 0.5 * sensors.lA.count * (1 + 1e-9)
    # a slow damped ramp stays within a few mm of the quasi-static equilibria
    qs = simulate(robot, dyn.lB0)
    assert np.max(np.abs(np.asarray(dyn.lE) - np.asarray(qs.lE))) < 5e-3
    res = identify(robot, e, ["kA"])
    assert res.identifiable and abs(res["kA"].value - 63.6) < 2.0
