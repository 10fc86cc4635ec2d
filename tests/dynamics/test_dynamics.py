"""The actuator's dynamics (cdpr.dynamics) against MuJoCo and against the static solution.

MuJoCo shares no code with cdpr's model: agreement of lE(t) checks the ODE built from the
symbolic residual. The static limit checks that the dynamics settle on ActuatorSolver.predict.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

import cdpr
from cdpr import InvalidInputError
from cdpr.actuator import ActuatorSolver
from cdpr.dynamics.model import ActuatorDynamics, DynamicsOptions
from cdpr.dynamics.simulate import simulate_ramp


@pytest.fixture(scope="module")
def robot() -> cdpr.Robot:
    return cdpr.load_example("sensors2018")


@pytest.mark.mujoco
@pytest.mark.parametrize("speed", [0.018, 0.09])
def test_undamped_ramp_matches_mujoco(robot: cdpr.Robot, speed: float) -> None:
    mc = pytest.importorskip("cdpr.mujoco")
    start, end = 0.60, 0.60 + speed * 0.5  # 0.5 s of ramp, 0.25 s hold
    mine = simulate_ramp(ActuatorDynamics(robot), start, end, speed, hold=0.25, compare=False)
    ref = mc.ramp(robot, start, end, speed, hold=0.25, compare=False)
    assert np.allclose(mine.t, ref.t, atol=1e-9)
    assert np.allclose(mine.lB0, ref.lB0, atol=1e-12)
    assert np.abs(mine.lE - ref.lE).max() <= 1e-6
    # the node's fast mode (1e-4 kg between ~7e3 N/m, ~1.3 kHz), excited by the ramp's start, is
    # resolved by CVODES but only by ~12 steps per period in MuJoCo (implicitfast): C and tB agree
    # to that mode's amplitude (proportional to the speed), not to 1e-6 m
    scale = speed / 0.018
    assert np.abs(mine.C - ref.C).max() <= 2e-5 * scale
    assert np.abs(mine.tension_B - ref.tension_B).max() <= 0.05 * scale


def test_rest_at_equilibrium_stays(robot: cdpr.Robot) -> None:
    # starting at rest in the static equilibrium with the winch held, nothing moves
    dyn = ActuatorDynamics(robot)
    st = ActuatorSolver(robot).predict(0.65)
    x = dyn.rest_state(0.65, float(st.lE), np.asarray(st.C))
    xdot = np.array(dyn.rhs(x, 0.0, robot.pose.as_vector())).ravel()
    assert np.abs(xdot).max() <= 1e-6  # accelerations of a 1e-4 kg node: 1e-10 N / 1e-4 kg


def test_damped_slow_ramp_settles_on_static(robot: cdpr.Robot) -> None:
    opts = DynamicsOptions(damping_C=0.5, friction_viscous=5.0, damping_B=0.5, damping_D=0.5)
    dyn = ActuatorDynamics(robot, options=opts)
    errs = {}
    for speed in (0.002, 0.02):
        res = simulate_ramp(dyn, 0.62, 0.62 + speed * 1.0, speed, sample_dt=0.05, hold=2.0)
        ramp_part = res.t <= 1.0
        errs[speed] = np.abs(res.lE_error[ramp_part][-5:]).mean()
        # after the hold the damped system sits on the static solution
        static = ActuatorSolver(robot).predict(float(res.lB0[-1]))
        assert res.lE[-1] == pytest.approx(float(static.lE), abs=1e-7)
        assert res.tension_B[-1] == pytest.approx(float(static.tension_B), abs=1e-5)
    # the quasi-static lag is proportional to the winch speed
    assert errs[0.02] / errs[0.002] == pytest.approx(10.0, rel=0.1)


def test_one_sided_cable(robot: cdpr.Robot) -> None:
    dyn = ActuatorDynamics(robot)
    st = ActuatorSolver(robot).predict(0.65)
    x = dyn.rest_state(0.65, float(st.lE), np.asarray(st.C))
    x[8] = 1.0  # winch paid out far beyond |BC|: B-C slack, carries nothing
    y = np.array(dyn.outputs(x, 0.0, robot.pose.as_vector())).ravel()
    assert y[2] == 0.0 and y[3] > 0


@pytest.mark.parametrize(("name", "value"), [("damping_B", -1.0), ("coulomb_width", 0.0),
                                               ("mass_C_reg", float("nan"))])
def test_bad_options(name: str, value: float) -> None:
    with pytest.raises(InvalidInputError, match=name):
        DynamicsOptions(**{name: value})


def _energy(robot: cdpr.Robot, dyn: ActuatorDynamics, x: np.ndarray) -> float:
    """Total energy [J], written here in plain numpy (kinetic + one-sided elastic + gravity)."""
    a, pose, g = robot.actuator(), robot.pose, np.asarray(robot.gravity)
    A, E, V = pose.to_frame(a.A), pose.to_frame(a.E), pose.rotation @ a.rod_axis
    C, lE, vC, vE, lB0 = x[0:3], x[3], x[4:7], x[7], x[8]
    D = E + lE * V
    LB, LD, LA = (np.linalg.norm(P - C) for P in (np.asarray(a.B), D, A))
    elastic = (a.EA_B / (2 * lB0) * max(0.0, LB - lB0) ** 2
               + a.EA_D / (2 * a.lD0) * max(0.0, LD - a.lD0) ** 2
               + a.kA / 2 * (LA - a.lA0) ** 2 + a.F_enc * LA)
    kinetic = 0.5 * dyn.mass_C * vC @ vC + 0.5 * a.mass_EE2 * vE**2
    return float(kinetic + elastic - a.mass_EE2 * g @ D - a.mass_C * g @ C)


def _released(robot: cdpr.Robot, dyn: ActuatorDynamics, offset: float) -> np.ndarray:
    """At rest, EE2 ``offset`` [m] off its equilibrium at lB0 = 0.65 m, C relaxed (numpy/scipy)."""
    st = ActuatorSolver(robot).predict(0.65)
    lE = float(st.lE) + offset
    x = dyn.rest_state(0.65, lE, np.asarray(st.C))

    def energy_of_C(C: np.ndarray) -> float:
        return _energy(robot, dyn, np.r_[C, x[3:]])

    C = minimize(energy_of_C, x[0:3], method="BFGS", options={"gtol": 1e-10}).x
    return np.r_[C, x[3:]]


def test_undamped_free_motion_conserves_energy(robot: cdpr.Robot) -> None:
    # winch held, EE2 released 5 mm off its equilibrium: no damping, so the energy is constant
    dyn = ActuatorDynamics(robot)
    x0 = _released(robot, dyn, 0.005)
    grid = np.linspace(0.0, 0.5, 51)
    F = dyn.integrator(grid)
    X = np.array(F(x0=x0, p=np.r_[0.0, robot.pose.as_vector()])["xf"]).T
    energies = np.array([_energy(robot, dyn, x) for x in X])
    swing = max(0.5 * robot.actuator().mass_EE2 * x[7] ** 2 for x in X)  # kinetic energy scale
    assert swing > 1e-4  # it does move
    assert np.abs(energies - _energy(robot, dyn, x0)).max() <= 1e-6 * swing


def test_viscous_and_coulomb_friction_dissipate(robot: cdpr.Robot) -> None:
    grid = np.linspace(0.0, 0.5, 11)
    out = {}
    for name, opts in (("none", DynamicsOptions()),
                       ("viscous", DynamicsOptions(friction_viscous=1.0)),
                       ("coulomb", DynamicsOptions(friction_coulomb=0.05))):
        dyn = ActuatorDynamics(robot, options=opts)
        x0 = _released(robot, dyn, 0.005)
        X = np.array(dyn.integrator(grid)(x0=x0, p=np.r_[0.0, robot.pose.as_vector()])["xf"]).T
        out[name] = _energy(robot, dyn, X[-1]) - _energy(robot, dyn, x0)
    assert out["viscous"] < -1e-4 and out["coulomb"] < -1e-4
    assert abs(out["none"]) < 1e-3 * min(-out["viscous"], -out["coulomb"])
