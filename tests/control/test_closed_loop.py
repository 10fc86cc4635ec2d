"""Closed-loop control of EE2 on the dynamic model (cdpr.control), sensors2018, seeded runs.

Bounds are derived, not tuned: the steady-state error is within 3 sigma of the lA sensor's lE
uncertainty (|d lE / d lA| sd(lA), from the public sensitivity); during the motion the feedback
on an estimate of that uncertainty may not be worse than the feedforward alone (the same plant,
noise and limits with zero outer gains) by more than the same 3 sigma.
"""

from __future__ import annotations

import numpy as np
import pytest

import cdpr
from cdpr.actuator import ActuatorSolver
from cdpr.control import DEFAULT_DYNAMICS, ControlOptions, simulate_control

LE_FROM, LE_TO = 0.19, 0.225


@pytest.fixture(scope="module")
def robot() -> cdpr.Robot:
    return cdpr.load_example("sensors2018")


@pytest.fixture(scope="module")
def runs(robot: cdpr.Robot) -> dict:
    out = {}
    for v in (0.018, 0.09):
        out[v] = (simulate_control(robot, LE_FROM, LE_TO, v, seed=1),
                  simulate_control(robot, LE_FROM, LE_TO, v, seed=1,
                                   options=ControlOptions(kp_outer=0.0, ki_outer=0.0)))
    return out


@pytest.mark.parametrize("speed", [0.018, 0.09])
def test_tracks_within_the_sensor_bound(runs: dict, robot: cdpr.Robot, speed: float) -> None:
    cl, ff = runs[speed]
    s = ActuatorSolver(robot)
    st = s.predict(float(cl.lB0_true[-1]))
    # the LX-EP-40's sd: 1/2.45 mm counts (uniform rounding) and 0.4 mm of white noise
    sd_lA = np.hypot(1e-3 / 2.45 / np.sqrt(12), 4e-4)
    sd = abs(s.sensitivity(float(cl.lB0_true[-1]), float(st.lA)).dlE_dlA) * sd_lA
    assert cl.lE_sensor_sd == pytest.approx(sd, rel=1e-9)
    assert abs(cl.error[-1]) <= 3 * sd  # settled after the hold
    assert cl.max_error <= ff.max_error + 3 * sd
    assert cl.rms_error <= ff.rms_error + 3 * sd
    assert cl.rms_error == pytest.approx(np.sqrt(np.mean((cl.lE_true - cl.lE_ref) ** 2)))
    # the reference is the requested ramp
    assert cl.lE_ref[0] == pytest.approx(LE_FROM) and cl.lE_ref[-1] == pytest.approx(LE_TO)
    assert np.all(np.diff(cl.lE_ref) <= speed * 0.01 * (1 + 1e-9))


@pytest.mark.parametrize("speed", [0.018, 0.09])
def test_limits_held_at_every_sample(runs: dict, speed: float) -> None:
    cl, _ = runs[speed]
    assert cl.violations() == {"tension_B_predicted": 0, "speed": 0, "acceleration": 0, "ee1": 0,
                               "tension_B": 0, "spring_range": 0, "slack_B": 0, "slack_D": 0, "rod_end": 0}
    assert np.all(np.abs(cl.u) <= cl.v_max)
    assert np.all(np.abs(np.diff(cl.u)) <= cl.a_max * 0.01 * (1 + 1e-9))
    assert np.all(cl.tension_B <= 95.0 + 1e-6)


def test_tension_clamp_holds_a_low_limit(robot: cdpr.Robot) -> None:
    # a limit just above the planned tB: the noise-driven corrections ask for more, get clamped
    plan = simulate_control(robot, LE_FROM, LE_TO, 0.018, seed=3,
                            options=ControlOptions(hold=0.1, kp_outer=0, ki_outer=0))
    limit = float(np.max(plan.tension_B_predicted)) + 0.01
    res = simulate_control(robot, LE_FROM, LE_TO, 0.018, seed=3,
                           options=ControlOptions(hold=0.1, tension_max=limit))
    assert res.tension_max == limit and res.limit_counts()["tension_limited"] >= 1
    assert np.all(res.tension_B_predicted <= limit + 1e-9)
    # the true tension differs from the static prediction at the command by the damping term
    # (c_B |d sB/dt| <= c_B v_max) and by the winch's lag (|dtB/dlB0| |lB0_cmd - lB0|)
    s = ActuatorSolver(robot)
    slope = max(abs(s.sensitivity(float(v)).jacobian[4, 0]) for v in  # row 4: tB
                np.linspace(res.lB0_true.min(), res.lB0_true.max(), 5))
    tol = DEFAULT_DYNAMICS.damping_B * res.v_max + 1.2 * slope * np.max(
        np.abs(res.lB0_cmd - res.lB0_true))
    assert np.all(res.tension_B <= limit + tol)


def test_zero_speed_zero_noise_settles_at_the_static_equilibrium(robot: cdpr.Robot) -> None:
    res = simulate_control(robot, 0.2, 0.2, 0.0, seed=None, options=ControlOptions(hold=1.0))
    s = ActuatorSolver(robot)
    lB0 = float(res.lB0_true[-1])
    # the model's static equilibrium at the final winch length (an independent solve)
    assert float(res.lE_true[-1]) == pytest.approx(float(s.predict(lB0).lE), abs=1e-5)
    assert float(res.lB0_ff[0]) == pytest.approx(float(s.inverse(0.2).lB0), abs=1e-9)
    assert abs(res.error[-1]) <= 3 * res.lE_sensor_sd
    assert np.all(res.lE_ref == 0.2)


def test_zero_noise_ramp_ends_at_the_static_equilibrium(robot: cdpr.Robot) -> None:
    res = simulate_control(robot, 0.19, 0.205, 0.018, seed=None, options=ControlOptions(hold=1.0))
    s = ActuatorSolver(robot)
    assert float(res.lE_true[-1]) == pytest.approx(float(s.predict(float(res.lB0_true[-1])).lE),
                                                   abs=1e-5)
    assert abs(res.error[-1]) <= 3 * res.lE_sensor_sd


def test_seeded_runs_repeat(robot: cdpr.Robot) -> None:
    o = ControlOptions(hold=0.05)
    a = simulate_control(robot, 0.2, 0.205, 0.09, seed=7, options=o)
    b = simulate_control(robot, 0.2, 0.205, 0.09, seed=7, options=o)
    c = simulate_control(robot, 0.2, 0.205, 0.09, seed=8, options=o)
    assert np.array_equal(a.lE_est, b.lE_est) and not np.array_equal(a.lE_est, c.lE_est)


def test_plot_and_csv(runs: dict, tmp_path) -> None:
    cl, _ = runs[0.09]
    fig = cl.plot(tmp_path / "c.png", title="t")
    assert (tmp_path / "c.png").stat().st_size > 0 and len(fig.axes) == 3
    path = cl.save_csv(tmp_path / "c.csv")
    data = np.genfromtxt(path, delimiter=",", names=True)
    assert np.allclose(data["lE_true"], cl.lE_true) and data.size == cl.t.size
