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
    # the plan checks EE1 at each sample, the loop once more at each command (its limit's
    # verdict is reused for the recorded feasibility): 2 solves per sample when nothing binds
    import cdpr.control.reference as reference

    calls = []
    real = reference.solve_robot

    def counted(*a, **k):
        calls.append(1)
        return real(*a, **k)

    monkeypatch.setattr(reference, "solve_robot", counted)
    res = simulate_control(robot, 0.21, 0.212, 0.018, seed=2,
                           options=ControlOptions(dt=0.04, hold=0.1))
    assert not res.ee1_limited.any() and len(calls) == 2 * res.t.size
