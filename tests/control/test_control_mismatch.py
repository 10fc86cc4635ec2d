"""Plant/model mismatch in ``simulate_control`` (``plant=``): what the feedback buys.

The plant is ``sensors2018`` with EE2 50 % heavier (the controller, its feedforward and the EKF
keep the nominal 0.3 kg). Bounds are derived, not tuned: the sensor-limited lE uncertainty is
``|d lE / d lA| sd(lA)`` (the public sensitivity at the final winch length times the LX-EP-40's
sd); the feedforward alone is biased by more than 3 of it, the closed loop ends within 3 of it.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import cdpr
from cdpr.actuator import ActuatorSolver
from cdpr.control import ControlOptions, simulate_control
from cdpr.errors import InvalidInputError

LE = 0.2
HOLD = ControlOptions(hold=1.0)
HOLD_FF = ControlOptions(hold=1.0, kp_outer=0.0, ki_outer=0.0)


@pytest.fixture(scope="module")
def robot() -> cdpr.Robot:
    return cdpr.load_example("sensors2018")


@pytest.fixture(scope="module")
def heavy(robot: cdpr.Robot) -> cdpr.Robot:
    return robot.replace_actuator(mass_EE2=1.5 * robot.actuator().mass_EE2)


def _sensor_sd(robot: cdpr.Robot, lB0: float) -> float:
    s = ActuatorSolver(robot)
    st = s.predict(lB0)
    sd_lA = np.hypot(1e-3 / 2.45 / np.sqrt(12), 4e-4)  # LX-EP-40: counts + 0.4 mm noise
    return abs(s.sensitivity(lB0, float(st.lA)).dlE_dlA) * sd_lA


def test_feedback_removes_the_bias_of_a_heavier_ee2(robot: cdpr.Robot,
                                                    heavy: cdpr.Robot) -> None:
    cl = simulate_control(robot, LE, LE, 0.0, seed=1, plant=heavy, options=HOLD)
    ff = simulate_control(robot, LE, LE, 0.0, seed=1, plant=heavy, options=HOLD_FF)
    sd_cl = _sensor_sd(robot, float(cl.lB0_true[-1]))
    sd_ff = _sensor_sd(robot, float(ff.lB0_true[-1]))
    assert cl.lE_sensor_sd == pytest.approx(sd_cl, rel=1e-9)
    # the feedforward's bias is the plant's static error: the heavy plant's own equilibrium at
    # the nominal inverse's winch length (an independent solve), far outside the sensor bound
    lB0_ff = float(ActuatorSolver(robot).inverse(LE).lB0)
    assert float(ff.lB0_true[-1]) == pytest.approx(lB0_ff, abs=2 * 9.996e-6)  # 2 winch counts
    bias = float(ActuatorSolver(heavy).predict(float(ff.lB0_true[-1])).lE) - LE
    assert float(ff.error[-1]) == pytest.approx(bias, abs=1e-5)
    assert abs(ff.error[-1]) > 3 * sd_ff
    # the closed loop (fails if the feedback is disabled: it would be the feedforward)
    assert abs(cl.error[-1]) <= 3 * sd_cl
    # what the loop regulates is the estimate: it ends at the reference within the same bound
    assert abs(cl.lE_est[-1] - cl.lE_ref[-1]) <= 3 * sd_cl
    assert cl.violations() == {"tension_B_predicted": 0, "speed": 0, "acceleration": 0, "ee1": 0,
                               "tension_B": 0, "spring_range": 0, "slack_B": 0, "slack_D": 0, "rod_end": 0}


def test_the_plant_starts_at_its_own_rest_state(robot: cdpr.Robot, heavy: cdpr.Robot) -> None:
    res = simulate_control(robot, LE, LE, 0.0, seed=None, plant=heavy,
                           options=ControlOptions(hold=0.02))
    lB0 = float(res.lB0_true[0])
    assert float(res.lE_true[0]) == pytest.approx(float(ActuatorSolver(heavy).predict(lB0).lE),
                                                  abs=1e-9)
    assert res.lB0_ff[0] == pytest.approx(float(ActuatorSolver(robot).inverse(LE).lB0), abs=1e-9)


def test_same_robot_as_plant_reproduces_the_matched_run(robot: cdpr.Robot) -> None:
    o = ControlOptions(hold=0.05)
    base = simulate_control(robot, 0.2, 0.205, 0.09, seed=7, options=o)
    for plant in (None, robot, cdpr.load_example("sensors2018"), "sensors2018"):
        r = simulate_control(robot, 0.2, 0.205, 0.09, seed=7, options=o, plant=plant)
        for name in ("lE_true", "lE_est", "lB0_cmd", "u", "tension_B"):
            assert np.array_equal(getattr(r, name), getattr(base, name)), (plant, name)


def test_bad_plant_is_refused(robot: cdpr.Robot) -> None:
    with pytest.raises(InvalidInputError, match="plant"):
        simulate_control(robot, LE, LE, 0.0, plant=5)
    other = replace(robot, actuators=(replace(robot.actuator(), name="other"),))
    with pytest.raises(InvalidInputError, match="plant"):
        simulate_control(robot, LE, LE, 0.0, plant=other)
