"""The prototype example against the paper's Section 8 data and its measured ranges."""

import numpy as np
import pytest

from cdpr import load_example
from cdpr.actuator import ActuatorSolver
from cdpr.io import robot_to_dict


def test_prototype_differs_from_the_simulation_only_in_its_masses():
    sim = robot_to_dict(load_example("sensors2018"))
    proto = robot_to_dict(load_example("sensors2018_prototype"))
    for d in (sim, proto):
        for key in ("name", "description", "source"):
            d.pop(key)
    a_sim, a_proto = sim.pop("actuators")[0], proto.pop("actuators")[0]
    assert sim == proto  # platform, pose, gravity
    changed = {k for k in a_sim if a_sim[k] != a_proto[k]}
    assert changed == {"mass_EE2", "mass_C"}
    # Table 7's 0.2 kg plus the 2.2 N pull of the EE2 encoder taken as weight (Section 8)
    assert a_proto["mass_EE2"] == pytest.approx(0.2 + 2.2 / 9.81, rel=1e-15)
    assert a_proto["mass_C"] == 0.01
    assert a_proto["F_enc"] == 2.2


def test_prototype_predicts_the_measured_lE_range_from_the_measured_lA_range():
    # Section 8: the prototype's lA covered [54, 94] mm while EE2 was 202 to 237 mm from E
    robot = load_example("sensors2018_prototype")
    res = ActuatorSolver(robot).trajectory(np.linspace(0.61, 0.70, 181))
    ok = np.asarray(res.valid)
    assert ok.all()
    lA, lE = np.asarray(res.lA), np.asarray(res.lE)
    assert np.all(np.diff(lA) < 0) and np.all(np.diff(lE) > 0)  # both monotone over this stretch
    lo, hi = np.interp([0.094, 0.054], lA[::-1], lE[::-1])
    # the paper's repeatability sd reaches 3.7 mm on lE (Table 8): the ends must agree within 5 mm
    assert lo == pytest.approx(0.202, abs=5e-3)
    assert hi == pytest.approx(0.237, abs=5e-3)
