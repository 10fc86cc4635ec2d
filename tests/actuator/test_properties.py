"""Property-based tests (hypothesis) of the actuator's solvers against an independent oracle.

Random valid robots (the prototype's geometry, stiffnesses and masses perturbed), random EE1
orientations and winch lengths: every answer called valid must be a minimum of the independent
potential-energy formulation (tests/energy_reference.py: scipy, no cdpr code) to 1e-6 m and
1e-6 N; every estimate called valid must be explained by such an equilibrium within the sensor's
stated uncertainty; every refusal must be a cdpr error.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from conftest import TOL
from energy_reference import energy_equilibrium
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cdpr import CdprError, Pose, load_example
from cdpr.actuator import ActuatorSolver

BASE = load_example("sensors2018")
SETTINGS = settings(max_examples=25, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])


@st.composite
def robots(draw):
    """The prototype with its geometry, stiffnesses and masses perturbed, EE1 tilted."""
    a = BASE.actuator()
    d = st.floats(-1.0, 1.0)
    B = a.B + 0.03 * np.array([draw(d), draw(d), draw(d)])
    A = a.A + 0.01 * np.array([draw(d), draw(d), draw(d)])
    act = replace(a, B=B, A=A, lD0=a.lD0 * draw(st.floats(0.9, 1.1)),
                  kA=a.kA * draw(st.floats(0.7, 1.4)), mass_EE2=draw(st.floats(0.2, 0.5)),
                  mass_C=draw(st.sampled_from([0.0, 0.01])))
    euler = [0.2 * draw(d), 0.2 * draw(d), 0.3 * draw(d)]
    pose = Pose.from_euler(BASE.pose.position, euler)
    return replace(BASE, actuators=(act,), platform=replace(BASE.platform, pose=pose))


def _valid_lB0(solver: ActuatorSolver, u: float) -> float | None:
    """A winch length inside the valid range of the characteristic, at fraction u of it."""
    curve = solver.characteristic()
    ok = np.flatnonzero(curve.result.valid)
    if ok.size < 2:
        return None
    lo, hi = curve.result.lB0[ok[0]], curve.result.lB0[ok[-1]]
    return float(lo + u * (hi - lo))


def _energy_check(robot, res, lB0):
    ref = energy_equilibrium(robot, lB0, x0=np.r_[res.C, res.lE])
    assert ref["grad"] < 1e-6
    assert abs(float(res.lE) - ref["lE"]) < TOL["lE_vs_energy"]
    assert np.linalg.norm(np.asarray(res.C) - ref["C"]) < TOL["lE_vs_energy"]
    for ours, theirs in ((res.tension_B, "tB"), (res.tension_D, "tD"), (res.tension_A, "tA")):
        assert abs(float(ours) - ref[theirs]) < TOL["tension_vs_energy"]
    return ref


@SETTINGS
@given(robot=robots(), u=st.floats(0.02, 0.98), method=st.sampled_from(["newton", "ipopt"]))
def test_valid_predictions_are_energy_minima(robot, u, method):
    solver = ActuatorSolver(robot)
    lB0 = _valid_lB0(solver, u)
    if lB0 is None:
        return
    try:
        res = solver.predict(lB0, method=method, strict=False)
    except CdprError:
        return
    if res.valid:
        _energy_check(robot, res, lB0)


@SETTINGS
@given(robot=robots(), u=st.floats(0.02, 0.98), offset=st.sampled_from([0.0, 0.3, -0.3, 15, -15]))
def test_valid_estimates_are_explained_by_an_equilibrium(robot, u, offset):
    """A reading ``offset`` sensor sigmas off the truth: valid only if an equilibrium explains it."""
    solver = ActuatorSolver(robot)
    lB0 = _valid_lB0(solver, u)
    if lB0 is None:
        return
    truth = solver.predict(lB0, strict=False)
    if not truth.valid:
        return
    lA = float(truth.lA) + offset * solver.sensor_sigma
    try:
        res = solver.estimate(lB0, lA, strict=False)
    except CdprError:
        return
    if offset == 0.0:
        assert res.valid and abs(float(res.lE - truth.lE)) < TOL["solver_vs_solver"]
    if res.valid:
        # the estimate's state relaxed in the independent formulation at the same winch length
        ref = energy_equilibrium(robot, lB0, x0=np.r_[res.C, res.lE])
        assert abs(ref["lA"] - lA) <= (solver.n_sigma + 0.5) * solver.sensor_sigma
    if abs(offset) >= 10:  # far outside the sensor's noise: no equilibrium nearby explains it
        assert not res.valid or abs(float(res.lA_inconsistency)) <= solver.n_sigma


@SETTINGS
@given(robot=robots(), us=st.lists(st.floats(0.0, 1.0), min_size=3, max_size=8))
def test_batches_agree_with_single_solves(robot, us):
    solver = ActuatorSolver(robot)
    lB0 = [_valid_lB0(solver, u) for u in us]
    if lB0[0] is None:
        return
    # compiled = interpreted: tests/actuator/test_rootfinder_methods.py
    res = solver.batch(np.array(lB0), compiled=False)
    a = solver.actuator
    for k, b in enumerate(lB0):
        single = solver.predict(b, strict=False)
        # a sample on a validity boundary (to solver precision) may fall either side of it
        margins = [float(single.lA) - a.lA_range[0], a.lA_range[1] - float(single.lA),
                   float(single.tension_B), float(single.tension_D), float(single.lE),
                   a.rod_length - float(single.lE)]
        if min(abs(m) for m in margins) < 1e-8:
            continue
        assert bool(res.valid[k]) == bool(single.valid)
        if single.valid:
            assert abs(res.lE[k] - float(single.lE)) < TOL["solver_vs_solver"]
