"""The spring's force-extension law: the force table, and the hook in the one symbolic model."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from cdpr import InvalidInputError, ModelFileError, load_example
from cdpr.actuator import ActuatorSolver
from cdpr.dynamics import ActuatorDynamics, DynamicsOptions
from cdpr.io import dumps, loads
from cdpr.spring import check_curve, curve_energy, curve_force, curve_slope

BASE = load_example("sensors2018_prototype")
KA = BASE.actuator().kA
#: a stiffening spring: linear (kA) up to 60 mm, then 1.5 kA, then 2.5 kA beyond 90 mm
STIFF = np.array([[0.0, 0.0], [0.06, 0.06 * KA], [0.09, 0.06 * KA + 0.03 * 1.5 * KA],
                  [0.12, 0.06 * KA + 0.045 * KA + 0.03 * 2.5 * KA]])


def _reference_force(x, table):
    """np.interp inside the table, the end segments' lines outside (an independent formula)."""
    xs, fs = table[:, 0], table[:, 1]
    lo = fs[0] + (fs[1] - fs[0]) / (xs[1] - xs[0]) * (x - xs[0])
    hi = fs[-1] + (fs[-1] - fs[-2]) / (xs[-1] - xs[-2]) * (x - xs[-1])
    return np.where(x < xs[0], lo, np.where(x > xs[-1], hi, np.interp(x, xs, fs)))


def test_curve_force_is_the_linear_interpolation_continued_linearly():
    x = np.linspace(-0.05, 0.2, 501)
    np.testing.assert_allclose(curve_force(x, STIFF[:, 0], STIFF[:, 1]),
                               _reference_force(x, STIFF), rtol=0, atol=1e-12)
    xs = ca.SX.sym("x")
    f = ca.Function("f", [xs], [curve_force(xs, STIFF[:, 0], STIFF[:, 1])])
    np.testing.assert_allclose(np.array(f(x[None, :])).ravel(), _reference_force(x, STIFF),
                               atol=1e-12)


def test_energy_is_the_integral_of_the_force_and_slope_its_derivative():
    x = np.linspace(-0.03, 0.15, 37) + 1e-4  # off the knots
    h = 1e-6
    U = lambda v: curve_energy(v, STIFF[:, 0], STIFF[:, 1])  # noqa: E731
    F = lambda v: curve_force(v, STIFF[:, 0], STIFF[:, 1])  # noqa: E731
    np.testing.assert_allclose((U(x + h) - U(x - h)) / (2 * h), F(x), atol=1e-6)
    np.testing.assert_allclose((F(x + h) - F(x - h)) / (2 * h),
                               curve_slope(x, STIFF[:, 0], STIFF[:, 1]), rtol=1e-6)
    assert U(0.0) == 0.0


@pytest.mark.parametrize("table", [[[0.0, 0.0]], [[0.0, 0.0], [0.0, 1.0]],
                                   [[0.0, 1.0], [0.1, 0.5]], [[0.0, np.nan], [0.1, 1.0]],
                                   [[0.0, 1.0, 2.0], [0.1, 2.0, 3.0]], "steep"])
def test_bad_tables_are_refused(table):
    with pytest.raises(InvalidInputError, match="spring_curve"):
        check_curve("spring_curve", table)
    with pytest.raises(InvalidInputError, match="spring_curve"):
        BASE.replace_actuator(spring_curve=table)


def test_a_linear_table_gives_the_linear_answers_to_1e_12():
    # zero nonlinearity: rows on kA x, so F(x) = kA x everywhere (continued linearly)
    lin = BASE.replace_actuator(spring_curve=[[0.0, 0.0], [0.05, 0.05 * KA], [0.11, 0.11 * KA]])
    lB0 = np.linspace(0.6276, 0.6742, 9)
    a, b = ActuatorSolver(BASE).trajectory(lB0), ActuatorSolver(lin).trajectory(lB0)
    for key in ("lE", "lA", "tension_A", "tension_B", "tension_D"):
        np.testing.assert_allclose(getattr(b, key), getattr(a, key), rtol=0, atol=1e-12)
    ea = ActuatorSolver(BASE).estimate(lB0[3], a.lA[3] + 1e-4)
    eb = ActuatorSolver(lin).estimate(lB0[3], a.lA[3] + 1e-4)
    assert abs(float(ea.lE) - float(eb.lE)) < 1e-12
    opts = DynamicsOptions(damping_A=0.5, friction_coulomb=0.1)
    x = np.r_[np.asarray(a.C)[4], a.lE[4], 0.01, -0.02, 0.003, 0.004, lB0[4]]
    pose = BASE.pose.as_vector()
    fa = ActuatorDynamics(BASE, options=opts).rhs(x, 0.018, pose)
    fb = ActuatorDynamics(lin, options=opts).rhs(x, 0.018, pose)
    np.testing.assert_allclose(np.array(fb), np.array(fa), rtol=1e-12, atol=1e-9)


def test_a_stiffening_spring_is_seen_by_the_equilibrium():
    stiff = BASE.replace_actuator(spring_curve=STIFF)
    res = ActuatorSolver(stiff).trajectory(np.linspace(0.6276, 0.6742, 7))
    assert np.all(res.converged)
    a = stiff.actuator()
    # the branch tension is the table's force at the solved extension (the model's own tA)
    np.testing.assert_allclose(res.tension_A, a.F_enc + _reference_force(res.lA - a.lA0, STIFF),
                               atol=1e-9)
    lin = ActuatorSolver(BASE).trajectory(np.linspace(0.6276, 0.6742, 7))
    beyond = lin.lA > 0.06 + 1e-3  # a stiffer spring stretches less where it is stiffer
    assert np.all(res.lA[beyond] < lin.lA[beyond])


def test_model_file_round_trip_and_bad_rows():
    stiff = BASE.replace_actuator(spring_curve=STIFF)
    text = dumps(stiff)
    assert "spring_curve = [[0.0, 0.0], [0.06," in text
    assert loads(text) == stiff
    assert "spring_curve" not in dumps(BASE)
    with pytest.raises(ModelFileError, match="spring_curve"):
        loads(text.replace("spring_curve = [[0.0, 0.0],", "spring_curve = [0.0,"))
    with pytest.raises(ModelFileError, match="spring_curve"):
        loads(text.replace("spring_curve = [[0.0, 0.0], [0.06,", "spring_curve = [[0.0, 9.0], [0.06,"))


def test_the_static_equilibrium_of_a_curved_spring_is_a_rest_point_of_its_dynamics():
    stiff = BASE.replace_actuator(spring_curve=STIFF)
    dyn = ActuatorDynamics(stiff, options=DynamicsOptions(damping_A=0.5, friction_coulomb=0.1))
    for lB0 in (0.63, 0.645):
        st = ActuatorSolver(stiff).predict(lB0)
        assert float(st.lA) > 0.06  # on the stiffer part of the curve
        x = dyn.rest_state(lB0, float(st.lE), np.asarray(st.C))
        xdot = np.array(dyn.rhs(x, 0.0, stiff.pose.as_vector())).ravel()
        assert np.abs(xdot).max() <= 1e-6  # as tests/dynamics: 1e-10 N on a 1e-2 kg node
        # and the linear spring's equilibrium is not one
        lin = ActuatorSolver(BASE).predict(lB0)
        x = dyn.rest_state(lB0, float(lin.lE), np.asarray(lin.C))
        assert np.abs(np.array(dyn.rhs(x, 0.0, stiff.pose.as_vector()))).max() > 1e-3


def test_spring_damping_needs_a_rising_curve():
    flat = BASE.replace_actuator(spring_curve=[[0.0, 0.0], [0.05, 3.0], [0.08, 3.0], [0.12, 6.0]])
    with pytest.raises(InvalidInputError, match="damping_A"):
        ActuatorDynamics(flat, options=DynamicsOptions(damping_A=0.5))
    ActuatorDynamics(flat, options=DynamicsOptions(friction_coulomb=0.1))  # no spring damping: fine
