"""EE1 moving on eight_cable while EE2 is controlled: EE1's tension feasibility comes first."""

from __future__ import annotations

import numpy as np
import pytest

import cdpr
from cdpr.actuator import ActuatorSolver
from cdpr.control import ControlOptions, ee1_feasibility, limit_command, simulate_control
from cdpr.statics import solve_robot


@pytest.fixture(scope="module")
def robot() -> cdpr.Robot:
    return cdpr.load_example("eight_cable")


def _shifted(robot: cdpr.Robot, dx: float) -> cdpr.Pose:
    return cdpr.Pose(robot.pose.position + np.array([dx, 0.0, 0.0]), robot.pose.rotation)


def test_ee1_moving_feasibility_per_sample(robot: cdpr.Robot) -> None:
    def path(t: float) -> cdpr.Pose:
        return _shifted(robot, -0.06 * min(t / 0.3, 1.0))

    res = simulate_control(robot, 0.21, 0.213, 0.018, ee1_path=path, seed=2,
                           options=ControlOptions(dt=0.04, hold=0.2))
    assert res.t.size >= 10
    for k in range(res.t.size):  # an independent whole-robot equilibrium at each command
        eq = solve_robot(robot, path(float(res.t[k])), lB0=float(res.lB0_cmd[k]))
        assert bool(res.ee1_feasible[k]) == eq.feasible
        assert res.ee1_margin[k] == pytest.approx(eq.margin, abs=1e-9)
    assert res.ee1_feasible.all() and res.violations()["ee1"] == 0
    # EE2 is still tracked while EE1 moves (its plan follows EE1's pose)
    assert abs(res.error[-1]) <= 3 * res.lE_sensor_sd


def test_command_limited_to_keep_ee1_feasible(robot: cdpr.Robot) -> None:
    pose = _shifted(robot, -0.09)
    p = pose.as_vector()
    ff, raw = 0.645, 0.665  # EE1 feasible with the winch at ff, infeasible at raw
    assert solve_robot(robot, pose, lB0=ff).feasible
    assert not solve_robot(robot, pose, lB0=raw).feasible
    cmd, names = limit_command(raw, ff, robot=robot, pose=p)
    assert names == ("ee1",) and ff <= cmd < raw
    assert solve_robot(robot, pose, lB0=cmd).feasible  # independent check
    # the limit is the feasibility edge: a little further towards raw is infeasible
    assert not solve_robot(robot, pose, lB0=cmd + (raw - ff) / 2**7).feasible
    assert ee1_feasibility(robot, p, cmd)[0]
    # a command that keeps EE1 feasible is not touched; the tension bound comes first
    assert limit_command(0.65, ff, robot=robot, pose=p) == (0.65, ())
    assert limit_command(0.65, ff, bounds=(0.66, np.inf)) == (0.66, ("tension",))


def test_plan_follows_ee1(robot: cdpr.Robot) -> None:
    # the feedforward of a moving EE1 is the inverse model at each pose (independent solve)
    def path(t: float) -> cdpr.Pose:
        return _shifted(robot, -0.05 * min(t / 0.2, 1.0))

    from cdpr.control import plan_reference
    ref = plan_reference(ActuatorSolver(robot), 0.21, 0.21, 0.0, ee1_path=path,
                         options=ControlOptions(dt=0.05, hold=0.2))
    s = ActuatorSolver(robot)
    for k in (0, ref.t.size - 1):
        want = float(s.inverse(0.21, pose=path(float(ref.t[k]))).lB0)
        assert ref.lB0[k] == pytest.approx(want, abs=1e-9)


def test_one_whole_robot_equilibrium_per_sample(robot: cdpr.Robot, monkeypatch) -> None:
    # the plan checks EE1 at each distinct sample (a held sample equal to the last is not
    # solved again), the loop once more at each command (its limit's verdict is reused for the
    # recorded feasibility): one solve per sample and per distinct plan sample when nothing binds
    import cdpr.control.reference as reference

    calls = []
    real = reference.solve_robot

    def counted(*a, **k):
        calls.append(1)
        return real(*a, **k)

    monkeypatch.setattr(reference, "solve_robot", counted)
    res = simulate_control(robot, 0.21, 0.212, 0.018, seed=2,
                           options=ControlOptions(dt=0.04, hold=0.1))
    distinct = len(set(res.lB0_ff.tolist()))  # EE1 fixed: the plan's samples differ by lB0
    assert res.t.size - distinct == 2  # the hold repeats the last sample twice
    assert not res.ee1_limited.any() and len(calls) == res.t.size + distinct


def _ramp(robot: cdpr.Robot):
    """EE1 0.06 m along -x in 0.3 s (0.2 m/s, from and to rest), then held."""
    return lambda t: _shifted(robot, -0.06 * min(t / 0.3, 1.0))


@pytest.fixture(scope="module")
def moving(robot: cdpr.Robot) -> dict:
    o = ControlOptions(dt=0.02, hold=2.0)
    run = {"cl": simulate_control(robot, 0.21, 0.213, 0.018, ee1_path=_ramp(robot), seed=0,
                                  options=o),
           "ff": simulate_control(robot, 0.21, 0.213, 0.018, ee1_path=_ramp(robot), seed=0,
                                  options=ControlOptions(dt=0.02, hold=2.0, kp_outer=0.0,
                                                         ki_outer=0.0))}
    return run


def test_ee1_moving_on_the_whole_robot_breaks_no_limit(moving: dict, robot: cdpr.Robot) -> None:
    # EE1 moving: by default the plant is the whole robot (RobotDynamics), EE1 moved by its
    # cables. No limit of the controller or of the plant is broken, EE1's cables included. (On
    # the held-pose plant of before, this run read C-D slack on 15 samples: the test fails there.)
    cl, ff = moving["cl"], moving["ff"]
    assert cl.violations() == {"tension_B_predicted": 0, "speed": 0, "acceleration": 0,
                               "ee1": 0, "tension_B": 0, "spring_range": 0, "slack_B": 0,
                               "slack_D": 0, "rod_end": 0, "cables": 0}
    assert np.all(cl.tension_D > 0) and np.all(cl.cable_margin > 0)
    # EE1 really moves in the plant: it starts on the path and lags behind it while moving
    assert cl.ee1_offset[0] < 1e-9 and cl.ee1_offset.max() > 1e-4
    # bounds from the sensor (3 sd of the lA encoder's lE uncertainty), as on the fixed EE1:
    # settled after the hold; the feedback no worse than the feedforward alone on the same
    # plant and noise by more than that
    sd = cl.lE_sensor_sd
    assert abs(cl.error[-1]) <= 3 * sd
    assert cl.max_error <= ff.max_error + 3 * sd
    assert cl.rms_error <= ff.rms_error + 3 * sd


def test_the_held_pose_plant_slackens_c_d_while_ee1_moves(robot: cdpr.Robot) -> None:
    # the cause of the old violations: EE1's pose jumps 4 mm per sample under a node C left
    # where the last step put it; only the samples of the motion read C-D slack
    res = simulate_control(robot, 0.21, 0.213, 0.018, ee1_path=_ramp(robot), seed=0,
                           options=ControlOptions(dt=0.02, hold=0.3), plant_model="actuator")
    slack = res.tension_D <= 0
    assert res.cable_margin is None and "cables" not in res.violations()
    assert slack.any() and np.all((res.t[slack] > 0) & (res.t[slack] <= 0.3 + 1e-9))
    assert not slack[res.t > 0.3 + 1e-9].any()


def test_whole_robot_plant_starts_at_the_plans_capacity_margin(robot: cdpr.Robot) -> None:
    # EE1's cables are planned at the capacity-margin point of the tension segment (the most
    # room for dynamic tensions): at rest, the plant's smallest clearance to the bounds is the
    # margin of an independent whole-robot equilibrium at the first pose
    res = simulate_control(robot, 0.21, 0.211, 0.018, seed=None, plant_model="robot",
                           options=ControlOptions(dt=0.02, hold=0.1))
    eq = solve_robot(robot, robot.pose, lB0=float(res.lB0_ff[0]))
    assert res.cable_margin[0] == pytest.approx(eq.margin, abs=1e-6)
    assert res.ee1_offset[0] < 1e-9
