"""One actuator of a two-actuator robot controlled while the other holds its EE2 (issue 15, part 7)."""

from __future__ import annotations

import numpy as np
import pytest

import cdpr
from cdpr.actuator import ActuatorSolver
from cdpr.control import ControlOptions, simulate_control, winch_lengths
from cdpr.errors import InvalidInputError
from cdpr.statics import solve_robot


@pytest.fixture(scope="module")
def robot() -> cdpr.Robot:
    return cdpr.load_example("two_actuators")


@pytest.fixture(scope="module")
def run(robot: cdpr.Robot):
    return simulate_control(robot, 0.14, 0.143, 0.018, actuator="left", hold=0.15, seed=1,
                            options=ControlOptions(dt=0.04, hold=0.12))


def test_every_sample_checks_ee1_with_both_actuators(robot: cdpr.Robot, run) -> None:
    # the held winch is the inverse model of the other actuator at EE1's pose (independent solve)
    right = ActuatorSolver(robot, "right").inverse(0.15, pose=robot.pose)
    held = {"right": float(right.lB0)}
    for k in range(run.t.size):
        lB0 = {"left": float(run.lB0_cmd[k]), "right": held["right"]}
        assert winch_lengths("left", run.lB0_cmd[k], held) == lB0
        eq = solve_robot(robot, robot.pose, lB0=lB0)
        assert bool(run.ee1_feasible[k]) == eq.feasible
        assert run.ee1_margin[k] == pytest.approx(eq.margin, abs=1e-9)
    # the held actuator's EE2 is where it was asked to stay
    eq = solve_robot(robot, robot.pose, lB0={"left": float(run.lB0_cmd[-1]), **held})
    names = [a.name for a in robot.actuators]
    assert float(eq.actuators[names.index("right")].lE) == pytest.approx(0.15, abs=1e-9)
    assert run.ee1_feasible.all() and run.violations()["ee1"] == 0


def test_the_controlled_actuator_tracks(run) -> None:
    assert abs(run.error[-1]) <= 3 * run.lE_sensor_sd
    assert np.all(np.abs(run.u) <= run.v_max + 1e-12)


def test_hold_is_required_and_checked(robot: cdpr.Robot) -> None:
    with pytest.raises(InvalidInputError, match="hold"):
        simulate_control(robot, 0.14, 0.143, 0.018, actuator="left")
    with pytest.raises(InvalidInputError, match="hold"):
        simulate_control(robot, 0.14, 0.143, 0.018, actuator="left", hold={"left": 0.15})
    with pytest.raises(InvalidInputError, match="hold"):
        simulate_control("sensors2018", 0.19, 0.2, 0.018, hold=0.15)


def test_ee1_moving_with_the_other_actuator_held(robot: cdpr.Robot) -> None:
    # the whole-robot plant with two actuators: EE1 30 mm along -x while "left" is controlled and
    # "right" holds its winch; no limit broken (EE1's cables included, spread by the objective
    # when more than one redundancy remains), EE2 settled within 3 sd of the lA sensor
    def path(t: float) -> cdpr.Pose:
        return cdpr.Pose(robot.pose.position + np.array([-0.03 * min(t / 0.3, 1.0), 0.0, 0.0]),
                         robot.pose.rotation)

    res = simulate_control(robot, 0.14, 0.143, 0.018, actuator="left", hold=0.15, seed=1,
                           ee1_path=path, options=ControlOptions(dt=0.02, hold=0.5))
    assert set(res.violations().values()) == {0} and "cables" in res.violations()
    assert res.ee1_offset[0] < 1e-9 and np.all(res.cable_margin > 0)
    assert abs(res.error[-1]) <= 3 * res.lE_sensor_sd
