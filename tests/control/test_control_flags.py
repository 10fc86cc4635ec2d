"""What the closed loop cannot do is refused or flagged: coarse periods, the plant's own limits,
limit cycles (cdpr.control.sampling, ControlResult.violations / limit_cycle / warnings).

Oracles: the sampled winch loop simulated step by step in plain numpy and Jury's stability
criterion in closed form; the plant's modes from a finite-difference Jacobian of its ODE; the
plant's spring range judged from its tension output (a different output of the dynamics).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

import cdpr
import cdpr.control.simulate as simulate_module
from cdpr.control import DEFAULT_DYNAMICS, ControlOptions, simulate_control
from cdpr.dynamics import ActuatorDynamics
from cdpr.errors import InvalidInputError

KP, KI = ControlOptions.kp_winch, ControlOptions.ki_winch


@pytest.fixture(scope="module")
def robot() -> cdpr.Robot:
    return cdpr.load_example("sensors2018")


def _winch_loop_diverges(dt: float, kp: float = KP, ki: float = KI, steps: int = 400) -> bool:
    """The winch's sampled PID on ``d lB0 / dt = u`` from a 1 mm offset, in plain numpy."""
    lB0, integral = 1e-3, 0.0
    for _ in range(steps):
        e = -lB0
        u = kp * e + integral
        integral += ki * e * dt
        lB0 += dt * u
    return not abs(lB0) < 1e-3  # NaN or inf after an overflow: diverged


@pytest.mark.parametrize("dt", [0.5, 0.1, 0.06, 0.0587])
def test_a_period_the_winch_loop_cannot_follow_is_refused(dt: float) -> None:
    assert _winch_loop_diverges(dt)
    with pytest.raises(InvalidInputError) as info:
        ControlOptions(dt=dt)
    assert info.value.name == "dt" and info.value.value == dt
    # Jury: z^2 - (2 - kp dt) z + (1 - kp dt + ki dt^2) is stable iff dt < (kp - sqrt(kp^2 -
    # 4 ki)) / ki (the 1 + a1 + a0 > 0 condition binds for these gains)
    bound = (KP - math.sqrt(KP**2 - 4 * KI)) / KI
    assert f"dt < {bound:.4g} s" in str(info.value)


@pytest.mark.parametrize("dt", [0.01, 0.04, 0.05, 0.0585])
def test_periods_within_the_bound_are_accepted(dt: float) -> None:
    assert not _winch_loop_diverges(dt)
    assert ControlOptions(dt=dt).dt == dt


def test_a_period_that_aliases_the_plants_mode_is_refused(robot, monkeypatch) -> None:
    # soft winch gains pass rule 1 at 0.2 s; EE2's mode on the rod is then sampled < 2x/period
    soft = {"kp_winch": 5.0, "ki_winch": 5.0}
    assert not _winch_loop_diverges(0.2, 5.0, 5.0)
    # the mode, independently: eigenvalues of a central-difference Jacobian of the ODE at rest
    dyn = ActuatorDynamics(robot, options=DEFAULT_DYNAMICS)
    st = cdpr.actuator.ActuatorSolver(robot).inverse(0.19)
    x0 = dyn.rest_state(float(st.lB0), float(st.lE), np.asarray(st.C))
    pose, h = robot.pose.as_vector(), 1e-7
    J = np.column_stack([(np.array(dyn.rhs(x0 + h * e, 0.0, pose)).ravel()
                          - np.array(dyn.rhs(x0 - h * e, 0.0, pose)).ravel()) / (2 * h)
                         for e in np.eye(9)])
    lam = np.linalg.eigvals(J)
    slow = lam[(np.abs(lam.imag) > 0) & (np.abs(lam) < 100)]  # EE2's pair
    assert slow.size == 2
    w, sigma = float(np.abs(slow.imag).max()), float(-slow.real.max())
    assert w * 0.2 >= math.pi and sigma * 0.2 < math.log(100)  # aliased, not settled

    def no_run(*_a: object, **_k: object) -> None:
        raise AssertionError("integrated a refused request")

    monkeypatch.setattr(simulate_module.ActuatorDynamics, "integrator", no_run)
    with pytest.raises(InvalidInputError) as info:
        simulate_control(robot, 0.19, 0.2, 0.018, options=ControlOptions(dt=0.2, **soft))
    assert info.value.name == "dt" and f"pi / {w:.4g}" in str(info.value)
    monkeypatch.undo()
    ok = simulate_control(robot, 0.19, 0.2, 0.018, options=ControlOptions(dt=0.1, hold=0.3,
                                                                         **soft))
    assert w * 0.1 < math.pi and ok.t.size > 3


def test_the_plants_spring_beyond_its_range_is_a_violation(robot) -> None:
    # the plant's spring is linear only up to 0.1 m (the model believes 0.12 m): the controller
    # cannot know, the result must say so
    plant = robot.replace_actuator(spring_range=(0.0, 0.1))
    res = simulate_control(robot, 0.19, 0.225, 0.018, seed=1, plant=plant,
                           options=ControlOptions(hold=0.1))
    a = plant.actuator()
    beyond = res.tension_A > a.F_enc + a.kA * (a.lA0 + 0.1) + 1e-9  # from the plant's force
    assert beyond.sum() >= 5
    assert res.violations()["spring_range"] == beyond.sum()
    assert np.array_equal(res.spring_out_of_range(), beyond)
    assert any("spring beyond its linear range" in w for w in res.warnings())
    matched = simulate_control(robot, 0.19, 0.225, 0.018, seed=1,
                               options=ControlOptions(hold=0.1))
    assert matched.violations()["spring_range"] == 0 and matched.warnings() == []


def test_slack_rod_end_and_true_tension_are_counted(robot) -> None:
    res = simulate_control(robot, 0.2, 0.2, 0.0, seed=None, options=ControlOptions(hold=0.1))
    n = res.t.size
    assert all(v == 0 for v in res.violations().values())
    tD, lE, tB = res.tension_D.copy(), res.lE_true.copy(), res.tension_B.copy()
    tD[[1, 4]] = 0.0
    lE[2] = res.rod_length + 1e-3
    lE[3] = -1e-3
    tB[5:8] = res.tension_max + 1.0
    bad = replace(res, tension_D=tD, lE_true=lE, tension_B=tB)
    v = bad.violations()
    assert (v["slack_D"], v["rod_end"], v["tension_B"], v["slack_B"]) == (2, 2, 3, 0)
    assert len(bad.warnings()) == 3 and n == res.t.size


def test_a_limit_cycle_is_flagged(robot) -> None:
    # at 0.05 s the linear winch loop is stable (radius 0.71) but its alternating mode, excited
    # by the noise, runs into the acceleration limit and stays there: the winch swings back and
    # forth at ~0.1 m/s while the reference is at rest. At 0.01 s it settles.
    cyc = simulate_control(robot, 0.19, 0.225, 0.018, seed=1,
                           options=ControlOptions(dt=0.05, hold=1.0))
    calm = simulate_control(robot, 0.19, 0.225, 0.018, seed=1,
                            options=ControlOptions(dt=0.01, hold=1.0))
    for res in (cyc, calm):
        w = res.rest_window()
        assert np.all(res.lE_ref[w] == res.lE_ref[-1]) and res.u[w].size >= 6
    assert np.ptp(cyc.u[cyc.rest_window()]) >= 0.1  # m/s, swinging
    assert np.ptp(calm.u[calm.rest_window()]) <= 0.01
    assert cyc.limit_cycle and not calm.limit_cycle
    assert cyc.summary()["limit_cycle"] is True
    assert any("limit cycle" in w for w in cyc.warnings())
