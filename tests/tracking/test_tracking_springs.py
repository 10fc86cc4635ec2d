"""CTC and MPC closed on the whole robot's dynamics with a passive spring on EE1.

The plant (RobotDynamics) holds the spring (checked against MuJoCo in
tests/mujoco/test_mujoco_springs.py); the controller's model must hold it too
(tests/tracking/test_ctc.py checks its required wrench against the force law in numpy). Here the
loop: with the spring in both, EE1 tracks within test_loop.py's bounds for eight_cable's runs
(CTC 3 mm, 10 mrad; MPC 3 mm, 25 mrad); a controller whose model lacks the spring leaves them
(measured: CTC 4.2 mm, 22 mrad against 1.3 mm, 4.3 mrad; MPC 7.6 mm, 33 mrad against 1.7 mm,
7.9 mrad).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import cdpr
from cdpr.passive import PassiveSpring
from cdpr.tracking import track
from cdpr.trajectory import example_trajectories


@pytest.fixture(scope="module")
def setting():
    robot = cdpr.load_example("eight_cable")
    spring = PassiveSpring("side", np.array([0.0, 0.9, 0.2]), np.array([0.02, 0.03, 0.0]),
                           4.0, 0.2)  # ~2 N sideways on EE1 (weight 3.9 N)
    return (robot, dataclasses.replace(robot, springs=(spring,)),
            example_trajectories("eight_cable")["rest_to_rest"])


@pytest.mark.parametrize(("controller", "orientation"), [("ctc", 1e-2), ("mpc", 2.5e-2)])
def test_a_sprung_plant_is_tracked_when_the_model_holds_the_spring(setting, controller,
                                                                    orientation):
    robot, sprung, tr = setting
    res = track(sprung, tr, controller=controller, lE=(0.2, 0.22))
    s = res.summary()
    assert res.violations() == {"cable_low": 0, "cable_high": 0, "winch_high": 0, "slack": 0}
    assert s["position_error_max_m"] < 3e-3, s
    assert s["orientation_error_max_rad"] < orientation, s
    assert res.position_error[-1] < 1e-3  # EE1 arrives
    blind = track(robot, tr, controller=controller, plant=sprung, lE=(0.2, 0.22)).summary()
    assert blind["position_error_max_m"] > 3e-3 or blind["orientation_error_max_rad"] > orientation
