"""MuJoCo multibody check of the compliant actuator's static equilibrium (cdpr.mujoco.check).

Balances are recomputed here from the returned points and tensions, independently of MuJoCo.
"""

from __future__ import annotations

import sys

import numpy as np
import pytest

import cdpr

pytest.importorskip("mujoco")

import cdpr.mujoco as mc

pytestmark = pytest.mark.mujoco


def unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


@pytest.fixture(scope="module")
def robot() -> cdpr.Robot:
    return cdpr.load_example("sensors2018")


def balances(s: mc.MujocoEquilibrium, g: np.ndarray) -> tuple[np.ndarray, float]:
    """Net force on C [N] (3,) and on EE2 along the rod [N], from points and tensions only."""
    f_C = (
        s.tension_B * unit(s.B - s.C)
        + s.tension_A * unit(s.A - s.C)
        + s.tension_D * unit(s.D - s.C)
        + s.mass_C * g
    )
    f_rod = float((s.tension_D * unit(s.C - s.D) + s.mass_EE2 * g) @ s.rod_axis)
    return f_C, f_rod


@pytest.mark.parametrize(("lB0", "mass_C"), [(0.60, 0.0), (0.65, 0.01), (0.70, 0.0)])
def test_settled_state_balances(robot: cdpr.Robot, lB0: float, mass_C: float) -> None:
    r = robot.replace_actuator(mass_C=mass_C)
    s = mc.settle(r, lB0)
    a = r.actuator()
    assert s.converged and s.stable and not s.at_rod_end
    assert s.tolerance == mc.DEFAULT_TOLERANCE
    assert s.residual <= s.tolerance
    # geometry consistent with the robot
    assert np.allclose(s.A, r.pose.to_frame(a.A))
    assert np.allclose(s.D, r.pose.to_frame(a.E) + s.lE * r.pose.rotation @ a.rod_axis)
    assert s.lB == pytest.approx(np.linalg.norm(s.C - s.B), abs=1e-12)
    assert s.lA == pytest.approx(np.linalg.norm(s.C - s.A), abs=1e-12)
    assert s.lD == pytest.approx(np.linalg.norm(s.C - s.D), abs=1e-12)
    # tensions follow the laws (cables taut in this range)
    assert s.tension_B == pytest.approx(a.EA_B * (s.lB - lB0) / lB0, rel=1e-12)
    assert s.tension_D == pytest.approx(a.EA_D * (s.lD - a.lD0) / a.lD0, rel=1e-12)
    assert s.tension_A == pytest.approx(a.F_enc + a.kA * (s.lA - a.lA0), rel=1e-12)
    assert s.tension_B > 0 and s.tension_D > 0
    f_C, f_rod = balances(s, r.gravity)
    assert np.abs(f_C).max() <= s.tolerance
    assert abs(f_rod) <= s.tolerance


def test_lE_increases_with_lB0_and_matches_model_md(robot: cdpr.Robot) -> None:
    values = np.linspace(0.55, 0.70, 7)
    states = mc.sweep(robot, values)
    lE = np.array([s.lE for s in states])
    assert np.all(np.diff(lE) > 0)
    assert all(s.converged and s.stable for s in states)
    # docs/model.md: lE ~ 0.10 m at lB0 ~ 0.53 m, ~ 0.245 m once B-C is slack (lB0 > ~0.73 m)
    low, slack = mc.sweep(robot, [0.53, 0.75])
    assert low.lE == pytest.approx(0.10, abs=0.005)
    assert slack.tension_B == 0.0 and slack.lB < 0.75
    assert slack.lE == pytest.approx(0.245, abs=0.005)
    f_C, f_rod = balances(slack, robot.gravity)
    assert np.abs(f_C).max() <= slack.tolerance and abs(f_rod) <= slack.tolerance


def test_sweep_continuation_equals_fresh_settle(robot: cdpr.Robot) -> None:
    cont = mc.sweep(robot, [0.55, 0.60, 0.66])
    fresh = mc.settle(robot, 0.66)
    assert fresh.settle_time > 0
    assert abs(cont[-1].lE - fresh.lE) <= cont[-1].lE_tolerance + fresh.lE_tolerance


def test_node_mass_effect_of_model_md_order(robot: cdpr.Robot) -> None:
    values = [0.55, 0.60, 0.65, 0.70]
    massless = mc.sweep(robot, values)
    heavy = mc.sweep(robot.replace_actuator(mass_C=0.01), values)
    delta = np.array([h.lE - m.lE for h, m in zip(heavy, massless, strict=True)])
    # docs/model.md: 0.01 kg at C moves lE by about 1.2 mm (bound 1.5 mm) (EE2 lower: lE larger)
    assert np.all(delta > 0)
    assert delta.max() <= 1.5e-3
    assert delta.max() >= 0.3e-3


def test_tiny_mass_is_compensated_and_its_bias_negligible(robot: cdpr.Robot) -> None:
    comp = mc.settle(robot, 0.65)
    assert comp.mass_C == 0.0 and comp.mass_C_model > 0 and comp.weight_compensated
    f_C, _ = balances(comp, robot.gravity)  # uses mass_C = 0: a massless node
    assert np.abs(f_C).max() <= comp.tolerance
    raw = mc.settle(robot, 0.65, compensate_tiny_mass=False)
    assert not raw.weight_compensated
    bias = raw.lE - comp.lE
    assert 0 < bias < 1e-5  # 1e-4 kg uncompensated: ~6 um, far below the 0.5 mm accuracy


def test_rotated_scene_gives_same_equilibrium(robot: cdpr.Robot) -> None:
    # rotate EE1 and B together about the vertical through O': gravity is vertical, so the
    # equilibrium must be the same (tests the non-identity pose path)
    th = 0.7
    Rz = np.array([[np.cos(th), -np.sin(th), 0], [np.sin(th), np.cos(th), 0], [0, 0, 1.0]])
    origin = robot.pose.position
    a = robot.actuator()
    rotated = robot.with_pose(cdpr.Pose(origin, Rz @ robot.pose.rotation)).replace_actuator(
        B=origin + Rz @ (a.B - origin)
    )
    s0 = mc.settle(robot, 0.62)
    s1 = mc.settle(rotated, 0.62)
    assert abs(s1.lE - s0.lE) <= s0.lE_tolerance + s1.lE_tolerance
    assert np.allclose(s1.C, origin + Rz @ (s0.C - origin), atol=1e-9)
    f_C, f_rod = balances(s1, rotated.gravity)
    assert np.abs(f_C).max() <= s1.tolerance and abs(f_rod) <= s1.tolerance


def test_ramp_approaches_quasi_static_when_slower(robot: cdpr.Robot) -> None:
    fast = mc.ramp(robot, 0.60, 0.62, speed=0.018)
    slow = mc.ramp(robot, 0.60, 0.62, speed=0.0045)
    for rr, speed in ((fast, 0.018), (slow, 0.0045)):
        assert rr.lB0[0] == 0.60 and rr.lB0[-1] == pytest.approx(0.62, abs=1e-12)
        t_ramp = 0.02 / speed
        assert np.allclose(rr.lB0, 0.60 + speed * np.minimum(rr.t, t_ramp), rtol=0, atol=1e-12)
        assert rr.t[-1] == pytest.approx(t_ramp, abs=fast.t[1] - fast.t[0])
        assert rr.lE_error[0] == pytest.approx(0.0, abs=1e-9)  # starts settled
        assert np.all(np.diff(rr.lE_quasi_static) > 0)
    err_fast = np.abs(fast.lE_error).max()
    err_slow = np.abs(slow.lE_error).max()
    assert err_slow < 0.5 * err_fast


def test_equilibrium_result_view(robot: cdpr.Robot) -> None:
    states = mc.sweep(robot, [0.62, 0.66])
    res = mc.to_equilibrium_result(states, robot)
    assert res.n_samples == 2 and res.method == "mujoco"
    assert np.all(res.valid)
    assert np.allclose(res.lE, [s.lE for s in states])


def test_missing_mujoco_message(robot: cdpr.Robot, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "mujoco", None)
    with pytest.raises(mc.MujocoNotInstalledError, match=r'pip install "cdpr\[mujoco\]"'):
        mc.settle(robot, 0.6)
    with pytest.raises(ImportError):
        mc.mujoco_version()
    assert issubclass(mc.MujocoNotInstalledError, cdpr.CdprError)


@pytest.mark.parametrize("mass_C", [0.0, 0.01])
def test_agrees_with_cdpr_newton_solver(robot: cdpr.Robot, mass_C: float) -> None:
    equilibrium = pytest.importorskip("cdpr.actuator")
    r = robot.replace_actuator(mass_C=mass_C)
    a = r.actuator()
    solver = equilibrium.ActuatorSolver(r)
    # a length residual of cdpr's solver is worth (stiffest branch) x residual in newtons
    k_max = max(a.EA_B / 0.6, a.EA_D / a.lD0, a.kA)
    for s in mc.sweep(r, [0.60, 0.65, 0.70]):
        p = solver.predict(s.lB0)
        cdpr_force_residual = k_max * float(p.residual)
        bound = s.lE_tolerance + 2 * s.compliance * cdpr_force_residual
        assert abs(float(p.lE) - s.lE) <= bound
        assert np.linalg.norm(np.asarray(p.C) - s.C) <= bound
        k_B = a.EA_B / s.lB0
        assert abs(float(p.tension_B) - s.tension_B) <= k_B * bound + 1e-9


def test_a_spring_curve_is_refused_not_linearised(robot: cdpr.Robot) -> None:
    # MuJoCo's tendon is a linear spring: a curved spring law would be checked against kA
    kA = robot.actuator().kA
    x = np.array([0.0, 0.1, 0.2])
    curved = robot.replace_actuator(spring_curve=np.column_stack([x, kA * x * (1 + x)]))
    with pytest.raises(cdpr.errors.InvalidInputError, match="spring_curve"):
        mc.MujocoActuatorModel(curved)
    with pytest.raises(cdpr.errors.InvalidInputError, match="linear spring"):
        mc.settle(curved, 0.6)
