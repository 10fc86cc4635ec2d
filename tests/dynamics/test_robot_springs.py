"""RobotDynamics with passive springs: Newton-Euler with their pull, energy with their potential.

Oracles in numpy: EE1's Newton and Euler laws (tests/dynamics/test_robot_momentum.py's momentum
rates and external forces: each cable's pull from the model's tension along its direction, EE1's
weight) plus each spring's ``K (l - l0)`` along it, written here (CASPR's passive spring); the
springs' potential ``K (l - l0)^2 / 2`` in the conserved energy (its rate along the ODE's motion
is zero without damping); at the static equilibrium of ``solve_robot`` with the springs, EE1 is
at rest. On the same robot, the sagging statics' weightless limit keeps the springs.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from test_robot_momentum import _external, _momentum_rates

import cdpr
from cdpr.dynamics.robot import RobotDynamics
from cdpr.passive import PassiveSpring


@pytest.fixture(scope="module")
def case():
    base = cdpr.load_example("cogiro")
    O = base.pose.position
    springs = (PassiveSpring("s1", np.add(O, [3.0, 1.0, 4.0]), [0.2, 0.1, 0.3], 150.0, 2.0),
               PassiveSpring("s2", np.add(O, [-2.5, -1.5, 3.5]), [-0.2, 0.0, 0.3], 80.0, 6.0))  # pushes
    robot = dataclasses.replace(base, springs=springs)
    return robot, RobotDynamics(robot)


def _spring_forces(robot, O, R):
    F, M = np.zeros(3), np.zeros(3)
    for s in robot.springs:
        P = O + R @ s.attachment
        v = s.anchor - P
        f = s.stiffness * (np.linalg.norm(v) - s.rest_length) * v / np.linalg.norm(v)
        F, M = F + f, M + np.cross(P, f)
    return F, M


def test_rest_at_the_static_equilibrium_with_springs(case):
    robot, dyn = case
    x, u = dyn.rest_state()
    xdot = np.asarray(dyn.rhs(x, u), dtype=float).ravel()
    lay = dyn.layout
    acc = np.r_[xdot[lay.slice("velocity")], xdot[lay.slice("omega")]]
    assert np.abs(acc).max() < 1e-8
    # the same state and lengths without the springs is not at rest: they are not ignored
    bare = RobotDynamics(dataclasses.replace(robot, springs=()))
    xdot0 = np.asarray(bare.rhs(x, u), dtype=float).ravel()
    assert np.abs(xdot0[lay.slice("velocity")]).max() > 1e-2


def test_newton_euler_and_energy_hold_the_springs(case):
    robot, dyn = case
    x0, u = dyn.rest_state()
    lay, p = dyn.layout, robot.platform
    rng = np.random.default_rng(3)
    for _ in range(4):
        x = x0 + 1e-3 * rng.normal(size=x0.size)
        x[lay.slice("velocity")] = rng.normal(scale=0.05, size=3)
        x[lay.slice("omega")] = rng.normal(scale=0.05, size=3)
        xdot = np.asarray(dyn.rhs(x, u), dtype=float).ravel()
        dP, dH = _momentum_rates(robot, dyn, x, xdot)  # EE1's, in numpy
        F, M = _external(robot, dyn, x, u)  # the cables' pulls and the weight, in numpy
        O, R, t = x[lay.slice("position")], dyn.pose(x).rotation, dyn.tensions(x, u)
        Fs, Ms = _spring_forces(robot, O, R)
        scale = 1.0 + np.abs(t).sum() + p.mass * 9.81
        assert np.abs(dP - (F + Fs)).max() <= 1e-9 * scale
        assert np.abs(dH - (M + Ms)).max() <= 1e-9 * scale * (1 + np.abs(O).max())
        # undamped: the energy (with the springs' potential) does not change along the motion
        h = 1e-6
        rate = (dyn.energy(x + h * xdot, u) - dyn.energy(x - h * xdot, u)) / (2 * h)
        power = abs(Fs @ x[lay.slice("velocity")]) + 1.0  # the springs' power, for scale
        assert abs(rate) < 1e-5 * power


def test_sagging_statics_hold_the_springs(case):
    # nearly weightless catenaries (1 mg/m) are straight cables: the tensions of the sagging
    # statics with the springs tend to the straight ones with the springs, not to those without
    from cdpr.statics import solve_robot, solve_sagging
    robot, _ = case
    sag = dataclasses.replace(robot, cables=tuple(
        dataclasses.replace(c, model="catenary", mass_per_length=1e-6) for c in robot.cables))
    t_sag = solve_sagging(sag, sag.pose).tension_attachment
    t = solve_robot(robot).tensions
    t_bare = solve_robot(dataclasses.replace(robot, springs=())).tensions
    assert np.abs(t_sag - t).max() < 1e-3 * np.abs(t).max()
    assert np.abs(t_bare - t).max() > 10.0
