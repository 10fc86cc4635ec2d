"""Requests the closed loop refuses before simulating, with a typed error naming the argument."""

from __future__ import annotations

import numpy as np
import pytest

import cdpr
import cdpr.control.simulate as simulate_module
from cdpr import InfeasibleTensionError, InvalidInputError, UnreachableError
from cdpr.actuator import ActuatorSolver
from cdpr.control import ControlOptions, simulate_control


@pytest.fixture
def no_simulation(monkeypatch: pytest.MonkeyPatch) -> None:
    """Fail if the dynamic model is built: a refusal must come before any simulation."""
    def boom(*_a: object, **_k: object) -> None:
        raise AssertionError("simulated a refused request")
    monkeypatch.setattr(simulate_module, "ActuatorDynamics", boom)


@pytest.mark.parametrize("lE_to, limit", [(0.30, "rod_end"), (0.25, "slack_B"),
                                          (0.15, "spring_range")])
def test_unreachable_ranges(no_simulation: None, lE_to: float, limit: str) -> None:
    with pytest.raises(UnreachableError) as info:
        simulate_control("sensors2018", 0.2, lE_to, 0.018)
    assert info.value.limit == limit
    assert info.value.value == (0.2, lE_to) and f"lE_to = {lE_to}" in str(info.value)


def test_independent_check_of_the_slack_refusal() -> None:
    # lE = 0.25 m is beyond the taut equilibria: the actuator's own inverse refuses it too, and
    # the winch length that comes closest (the fold's end, lB0 = 0.74 m) has B-C slack
    s = ActuatorSolver(cdpr.load_example("sensors2018"))
    with pytest.raises(UnreachableError) as info:
        s.inverse(0.25, strict=False)
    assert info.value.limit == "slack_B"
    assert "taut_B" in s.predict(0.74, strict=False).reasons()


def test_winch_tension_limit_refused(no_simulation: None) -> None:
    with pytest.raises(UnreachableError) as info:
        simulate_control("sensors2018", 0.19, 0.2, 0.018, options=ControlOptions(tension_max=5.0))
    assert info.value.limit == "winch_tension" and "lE_from = 0.19" in str(info.value)


def test_speed_above_the_winch_limit_refused(no_simulation: None) -> None:
    with pytest.raises(InvalidInputError) as info:
        simulate_control("sensors2018", 0.19, 0.225, 0.09, options=ControlOptions(v_max=0.05))
    assert info.value.name == "speed" and info.value.value == 0.09
    # the same request within a faster winch is accepted by the planner's speed check
    with pytest.raises(InvalidInputError, match="speed"):
        simulate_control("sensors2018", 0.19, 0.225, -0.01)


def test_infeasible_ee1_trajectory_refused(no_simulation: None) -> None:
    robot = cdpr.load_example("eight_cable")

    def path(t: float) -> cdpr.Pose:  # EE1 pushed 0.15 m along -x: the cables cannot hold it
        return cdpr.Pose(robot.pose.position + np.array([-0.15 * min(t, 1.0), 0, 0]),
                         robot.pose.rotation)

    with pytest.raises(InfeasibleTensionError, match="ee1_path"):
        simulate_control(robot, 0.21, 0.212, 0.018, ee1_path=path,
                         options=ControlOptions(dt=0.05, hold=1.0))
    # independent: solve_robot at the final pose with EE2 on its plan is infeasible
    end = path(1.0)
    lB0 = float(ActuatorSolver(robot).inverse(0.212, pose=end).lB0)
    assert not cdpr.statics.solve_robot(robot, end, lB0=lB0).feasible


def test_bad_arguments(no_simulation: None) -> None:
    with pytest.raises(InvalidInputError, match="lE_from"):
        simulate_control("sensors2018", float("nan"), 0.2, 0.018)
    with pytest.raises(InvalidInputError, match="sensors"):
        simulate_control("sensors2018", 0.2, 0.21, 0.018, sensors="lx")
    with pytest.raises(InvalidInputError, match="ee1_path"):
        simulate_control("sensors2018", 0.2, 0.21, 0.018, ee1_path=lambda t: t)
    with pytest.raises(InvalidInputError, match="plant_model"):
        simulate_control("eight_cable", 0.21, 0.212, 0.018, plant_model="quasi-static")
    with pytest.raises(InvalidInputError, match=r"plant_model.*no ordinary cables"):
        simulate_control("sensors2018", 0.2, 0.21, 0.018, plant_model="robot")
    from cdpr.dynamics import RobotDynamicsOptions
    with pytest.raises(InvalidInputError, match="dynamics"):  # the actuator plant's options
        simulate_control("eight_cable", 0.21, 0.212, 0.018, dynamics=RobotDynamicsOptions())
    with pytest.raises(InvalidInputError, match="dynamics"):
        simulate_control("eight_cable", 0.21, 0.212, 0.018, plant_model="robot", dynamics=2.0)


def test_a_failed_filter_update_names_the_actuator_and_the_sample(monkeypatch) -> None:
    # the EKF's closed-loop update (cdpr.control.readings, the one tracking steps too)
    from cdpr.control.readings import FilterLoop, loop_sensors
    from cdpr.errors import ConvergenceError

    robot = cdpr.load_example("sensors2018")
    s = loop_sensors(None)
    f = FilterLoop(robot, robot.actuators[0].name, ControlOptions(), robot.pose, s.lB0, s.lA)
    zB, st = f.update(0.65, 0.07, None, None, 0, 0.0)
    assert zB == pytest.approx(0.65, abs=s.lB0.count) and np.isfinite(st.y[0])

    def fail() -> None:
        raise ConvergenceError("no root")
    monkeypatch.setattr(st, "update", fail)
    with pytest.raises(ConvergenceError, match=r"actuator '.*' failed at sample 7 \(t = 0\.07 s\)"):
        f.update(0.65, 0.07, None, None, 7, 0.07)
