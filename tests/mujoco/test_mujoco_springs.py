"""Passive springs in motion: cdpr's robot dynamics against MuJoCo's two-sided spring tendons.

MuJoCo shares no code with cdpr's model: each passive spring is a spatial tendon of stiffness K
and spring length l0 (force ``K (l - l0)`` both ways, CASPR's law), the cables tendons with dead
bands. Both start from the same rest state of solve_robot (springs included) and follow the same
cable-length inputs; one spring is compressed (it pushes).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import cdpr
from cdpr.dynamics.robot import RobotDynamics
from cdpr.dynamics.state import RobotDynamicsOptions
from cdpr.passive import PassiveSpring

pytest.importorskip("mujoco")

from cdpr.mujoco.robot_model import MujocoRobotModel

pytestmark = pytest.mark.mujoco


#: per robot: (anchor offset from O' [m], attachment [m], K [N/m], l0 [m]) of two springs, the
#: second longer than it is (it pushes)
SPRINGS = {
    "cogiro": [((3.0, 1.0, 4.0), (0.2, 0.1, 0.3), 150.0, 2.0),
               ((-2.5, -1.5, 3.5), (-0.2, 0.0, 0.3), 80.0, 6.0)],
    "eight_cable": [((0.3, 0.1, 0.4), (0.02, 0.01, 0.0), 8.0, 0.2),
                    ((-0.25, -0.15, 0.35), (-0.02, 0.0, 0.0), 4.0, 0.6)],
}


@pytest.mark.parametrize("name, lE", [("cogiro", None), ("eight_cable", 0.2)])
def test_robot_dynamics_with_springs_equal_mujoco(name, lE):
    base = cdpr.load_example(name)
    springs = tuple(PassiveSpring(f"p{j}", base.pose.position + np.array(d), b, K, l0)
                    for j, (d, b, K, l0) in enumerate(SPRINGS[name]))
    robot = replace(base, springs=springs)
    dyn = RobotDynamics(robot, RobotDynamicsOptions(inputs="rate"))
    x, _ = dyn.rest_state(lE=lE)
    lay = dyn.layout
    n, dt = 20, 0.01
    t = (np.arange(n) + 0.5) * dt
    U = np.zeros((n, lay.nu))
    amp = 0.2 if name == "cogiro" else 0.02  # [m/s]: CoGiRo's cables are stiffer
    U[:, 0] = amp * np.cos(2 * np.pi * t)  # one cable paid out and hauled in
    X = dyn.simulate(x, U, dt)
    S = _mujoco_run(robot, dyn, x, U, dt)
    assert np.abs(S["position"] - X[:, lay.slice("position")]).max() <= 1e-6
    R_mj = np.array([cdpr.Pose.from_quaternion(p, q).rotation
                     for p, q in zip(S["position"], S["quaternion"], strict=True)])
    R = np.array([dyn.pose(xi).rotation for xi in X])
    assert np.abs(R_mj - R).max() <= 1e-6
    assert np.abs(X[:, 0:3] - X[0, 0:3]).max() > 1e-4  # EE1 moved
    # MuJoCo without the springs, from the same state, leaves that path: they are in its model
    B = _mujoco_run(replace(robot, springs=()), dyn, x, U, dt)
    assert np.abs(B["position"] - X[:, lay.slice("position")]).max() > 1e-4


def _mujoco_run(robot, dyn, x, U, dt):
    """MuJoCo's motion from cdpr's state ``x`` under the length rates ``U``."""
    lay, names = dyn.layout, [a.name for a in robot.actuators]

    def each(key, at):
        return [x[at(f"{key}/{a}")] for a in names]

    mj = MujocoRobotModel(robot, timestep=5e-5)
    mj.set_state(*(x[lay.slice(k)] for k in ("position", "quaternion", "velocity", "omega")),
                 each("C", lay.slice), each("lE", lay.index), each("vC", lay.slice),
                 each("vE", lay.index))
    return mj.simulate(U, dt, lengths=x[lay.slice("lengths")])
