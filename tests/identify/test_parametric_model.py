"""ActuatorModel.expressions: the model's residual with chosen parameters made symbolic."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from cdpr import InvalidInputError, load_example
from cdpr.actuator import ActuatorModel, ActuatorSolver

FIELDS = ("EA_B", "EA_D", "lD0", "kA", "lA0", "F_enc", "mass_EE2", "mass_C")


def test_symbolic_parameters_at_other_values_equal_the_other_robots_residual():
    robot = load_example("sensors2018_prototype")
    other = robot.replace_actuator(EA_B=800.0, EA_D=900.0, lD0=0.23, kA=55.0, lA0=0.004,
                                   F_enc=2.0, mass_EE2=0.35, mass_C=0.02)
    theta = ca.SX.sym("theta", len(FIELDS))
    s = ActuatorModel(robot).expressions({k: theta[i] for i, k in enumerate(FIELDS)})
    f = ca.Function("f", [s["w"], s["pose"], theta], [s["r"]])
    values = [getattr(other.actuator(), k) for k in FIELDS]
    ref = ActuatorModel(other).residual
    pose = robot.pose.as_vector()
    rng = np.random.default_rng(0)
    sol = ActuatorSolver(other).predict(0.65)
    w_eq = np.r_[sol.C, sol.lE, sol.tension_B, sol.tension_D, sol.lA, sol.lB0]
    for w in [w_eq, *(w_eq + rng.normal(0, 0.01, 8) for _ in range(5))]:
        np.testing.assert_allclose(np.asarray(f(w, pose, values)).ravel(),
                                   np.asarray(ref(w, pose)).ravel(), rtol=1e-13, atol=1e-13)
    # at the other robot's equilibrium every equation holds
    assert np.max(np.abs(np.asarray(f(w_eq, pose, values)))) < 1e-9


def test_no_parameters_is_the_model_itself():
    model = ActuatorModel(load_example("sensors2018"))
    s = model.expressions()
    f = ca.Function("f", [s["w"], s["pose"]], [s["r"]])
    w = np.array([0.2, 0.6, 0.5, 0.2, 8.0, 3.0, 0.07, 0.65])
    pose = model.robot.pose.as_vector()
    np.testing.assert_array_equal(np.asarray(f(w, pose)), np.asarray(model.residual(w, pose)))
    with pytest.raises(InvalidInputError):
        model.expressions({"rod_length": 0.3})
