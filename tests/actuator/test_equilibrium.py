"""The compliant actuator's equilibrium against an independent formulation and invariants."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import TOL
from energy_reference import energy_equilibrium

from cdpr import (
    ConvergenceError,
    InvalidInputError,
    Pose,
    SlackCableError,
    UnknownMethodError,
    UnreachableError,
    load_example,
)
from cdpr.actuator import ActuatorSolver


def _geometries():
    base = load_example("sensors2018")
    rotated = base.with_pose(Pose.from_euler([0.36, 0.45, 0.63], [0.12, -0.18, 0.35]))
    other_B = base.replace_actuator(B=[0.62, 0.95, 0.98])
    return {"prototype": base, "rotated_EE1": rotated, "other_B": other_B}


GEOMETRIES = _geometries()


@pytest.mark.parametrize("mass_C", [0.0, 0.01])
@pytest.mark.parametrize("geometry", sorted(GEOMETRIES))
def test_predict_matches_minimum_potential_energy(geometry, mass_C):
    robot = GEOMETRIES[geometry].replace_actuator(mass_C=mass_C)
    solver = ActuatorSolver(robot)
    lim = solver.characteristic().limits()
    assert lim["lB0_max"] - lim["lB0_min"] > 0.02, lim
    for lB0 in np.linspace(lim["lB0_min"], lim["lB0_max"], 5):
        res = solver.predict(lB0)  # cold start, no guess
        ref = energy_equilibrium(robot, lB0)
        assert ref["grad"] < 1e-9
        assert abs(res.lE - ref["lE"]) < TOL["lE_vs_energy"]
        for ours, theirs in ((res.tension_A, "tA"), (res.tension_B, "tB"), (res.tension_D, "tD")):
            assert abs(ours - ref[theirs]) < TOL["tension_vs_energy"]
        np.testing.assert_allclose(res.C, ref["C"], atol=1e-6)
        assert res.residual < TOL["force_residual"]
        assert res.valid


def test_whole_reachable_range_cold_and_batch(solver):
    """Every lB0 of the prototype's range: cold starts, mapped batch and trajectory agree."""
    lim = solver.characteristic().limits()
    grid = np.linspace(lim["lB0_min"], lim["lB0_max"], 25)
    cold = [solver.predict(v) for v in grid]
    b = solver.batch(grid)
    t = solver.trajectory(grid)
    assert b.valid.all() and t.valid.all()
    lE_cold = np.array([float(c.lE) for c in cold])
    np.testing.assert_allclose(b.lE, lE_cold, atol=TOL["solver_vs_solver"])
    np.testing.assert_allclose(t.lE, lE_cold, atol=TOL["solver_vs_solver"])
    assert np.max(b.residual) < TOL["force_residual"]


def test_prototype_behaviour_matches_model_md(prototype):
    """docs/model.md: lE ~ 0.10 m at lB0 ~ 0.53 m, ~0.245 m near 0.73 m, spring linear above ~0.6 m."""
    solver = ActuatorSolver(prototype)
    low = solver.predict(0.53, strict=False)
    assert 0.09 < low.lE < 0.11 and not low.spring_linear
    high = solver.predict(0.72)
    assert 0.235 < high.lE < 0.245
    # the node's 0.01 kg moves lE by up to about 1.5 mm
    heavy = ActuatorSolver(prototype.replace_actuator(mass_C=0.01))
    grid = np.linspace(0.6, 0.71, 12)
    d = np.abs(heavy.batch(grid).lE - solver.batch(grid).lE)
    assert 5e-4 < d.max() < 3e-3
    # the B-C stretch reaches millimetres
    assert np.max(solver.batch(grid).lB - grid) > 2e-3


@pytest.mark.parametrize("method", ["fast_newton", "kinsol", "ipopt"])
def test_backends_agree(solver, method):
    for lB0 in (0.61, 0.66, 0.70):
        ref = solver.predict(lB0)
        res = solver.predict(lB0, method=method)
        assert abs(res.lE - ref.lE) < TOL["solver_vs_solver"]
        assert abs(res.tension_B - ref.tension_B) < 1e-7
        assert res.residual < TOL["force_residual"]


def test_estimation_square_and_lsq_recover_the_state(solver):
    truth = solver.predict(0.65)
    sq = solver.estimate(0.65, float(truth.lA))
    assert abs(sq.lE - truth.lE) < TOL["solver_vs_solver"]
    assert abs(sq.rod_residual) < 1e-9  # consistent data: the rod balance holds too
    lsq = solver.estimate(0.65, float(truth.lA), method="ipopt")
    assert abs(lsq.lE - truth.lE) < 1e-7 and lsq.misfit < 1e-2
    assert sq.valid and lsq.valid
    # an inconsistent sensor reading (2 mm = 5 sigma of the 0.4 mm encoder): the square mode
    # reports a rod residual, lsq a misfit, and both flag it (issue 11: never valid)
    off = solver.estimate(0.65, float(truth.lA) + 2e-3, strict=False)
    assert abs(off.rod_residual) > 1e-3
    assert not off.valid and off.reasons() == ["rod_balance"] and off.lA_inconsistency > 3
    near = solver.estimate(0.65, float(truth.lA) + 4e-4)  # one count off: consistent, valid
    assert near.valid and near.lA_inconsistency < 3
    # IPOPT weighs lA by one count (0.4 mm) too: 2 mm is beyond 3 sigma for both
    fused = solver.estimate(0.65, float(truth.lA) + 2e-3, method="ipopt", strict=False)
    assert fused.misfit > 3.0 and not fused.valid and "rod_balance" in fused.reasons()
    for method in ("newton", "ipopt"):
        with pytest.raises(UnreachableError) as err:
            solver.estimate(0.65, float(truth.lA) + 2e-3, method=method)
        assert err.value.limit == "rod_balance"


def test_inverse_round_trip_and_fold(solver):
    for lE in (0.18, 0.21, 0.235):
        inv = solver.inverse(lE)
        assert abs(inv.lE - lE) < 1e-12
        fwd = solver.predict(float(inv.lB0))
        assert abs(fwd.lE - lE) < TOL["solver_vs_solver"]
    curve = solver.characteristic()
    # lE(lB0) turns back near the slack end (docs/model.md): a local max, then a local min
    assert curve.fold_lB0.size == 2
    r = curve.result
    lE_at_folds = np.interp(curve.fold_lB0, r.lB0, r.lE)
    target = float(np.mean(lE_at_folds))  # between the two turning values: three lB0 give it
    hits = curve.crossings(target)
    assert len(hits) == 3
    lB0s = []
    for branch in range(3):
        inv = solver.inverse(target, guess=curve.inverse_guess(target, branch=branch))
        assert abs(inv.lE - target) < 1e-12 and inv.valid
        assert abs(solver.predict(float(inv.lB0), guess=None).lE - target) < 1e-9
        lB0s.append(float(inv.lB0))
    assert np.all(np.diff(lB0s) > 1e-3)


def test_sensitivities_match_central_differences(solver):
    h = 1e-6
    s = solver.sensitivity(0.65)
    fd = (solver.predict(0.65 + h).lE - solver.predict(0.65 - h).lE) / (2 * h)
    assert s.dlE_dlB0 == pytest.approx(fd, rel=TOL["ad_vs_fd_rel"])
    truth = solver.predict(0.65)
    lA = float(truth.lA)
    s2 = solver.sensitivity(0.65, lA)
    fdA = (solver.estimate(0.65, lA + h).lE - solver.estimate(0.65, lA - h).lE) / (2 * h)
    fdB = (solver.estimate(0.65 + h, lA).lE - solver.estimate(0.65 - h, lA).lE) / (2 * h)
    assert s2.dlE_dlA == pytest.approx(fdA, rel=TOL["ad_vs_fd_rel"])
    assert s2.dlE_dlB0 == pytest.approx(fdB, rel=TOL["ad_vs_fd_rel"])
    assert s2.sigma_lE == pytest.approx(
        np.hypot(s2.dlE_dlA * 4e-4, s2.dlE_dlB0 * 9.7e-6) / np.sqrt(12), rel=1e-12)


def test_invalid_inputs_give_typed_errors(solver, prototype):
    with pytest.raises(SlackCableError) as e:
        solver.predict(0.76)
    assert e.value.limit == "slack_B"
    with pytest.raises(UnreachableError) as e:
        solver.predict(0.45)
    assert e.value.limit == "rod_end"
    with pytest.raises(UnreachableError) as e:
        solver.predict(0.55)
    assert e.value.limit == "spring_range"
    with pytest.raises(InvalidInputError, match="lA"):
        solver.estimate(0.65, 0.2)
    with pytest.raises(InvalidInputError, match="lB0"):
        solver.predict(float("nan"))
    with pytest.raises(InvalidInputError, match="lB0"):
        solver.predict([0.6, 0.7])
    with pytest.raises(InvalidInputError, match="values"):
        solver.batch(np.array([[0.6, 0.7]]))
    with pytest.raises(InvalidInputError, match="guess"):
        solver.predict(0.65, guess=[1, 2, 3])
    with pytest.raises(UnknownMethodError):
        solver.predict(0.65, method="bisection")
    with pytest.raises(UnreachableError) as e:
        solver.inverse(0.3)
    assert e.value.limit == "rod_end"
    up = Pose.from_euler(prototype.pose.position, [np.pi, 0.0, 0.0])
    with pytest.raises(InvalidInputError, match="rod"):
        solver.predict(0.65, pose=up)


def test_batch_flags_bad_samples_instead_of_failing(solver):
    res = solver.batch(np.array([0.45, 0.65, 0.76]))
    assert list(res.valid) == [False, True, False]
    assert not res.on_rod[0] and not res.taut_B[2]


def test_paper_fixed_point_agrees_with_newton_and_one_iteration_error_is_measured(solver):
    """Issue 3: the fixed-point paper scheme agrees with Newton to 1e-9 m; the one-iteration
    scheme's error on the paper's ramp (0.45 mm per sample) is measured, not hidden."""
    lB0 = 0.62 + 0.00045 * np.arange(100)
    truth = solver.trajectory(lB0)
    newton = solver.trajectory(lB0, mode="estimate", lA=truth.lA)
    from cdpr.paper import paper_scheme

    fixed = paper_scheme(solver.robot, lB0, truth.lA, method="fixed-point")
    one = paper_scheme(solver.robot, lB0, truth.lA, method="paper")
    assert fixed.converged.all() and newton.converged.all()
    assert np.max(np.abs(fixed.lE - newton.lE)) < TOL["paper_fixed_point_vs_newton"]
    assert np.max(np.abs(fixed.tension_B - newton.tension_B)) < 1e-7
    err = np.abs(one.lE - truth.lE)[10:]  # after the pre-tension transient
    # the one-iteration scheme lags by a fraction of a millimetre at the paper's spacing
    assert 1e-6 < err.max() < 1e-3, err.max()
    assert not one.converged[10:].any()  # ... and is judged as Newton: not a solution
    exact = float(solver.predict(0.65).lA)
    res = solver.estimate(0.65, exact, method="fixed-point")
    assert res.method == "fixed-point" and res.converged
    # one iteration from the default pre-tension lags behind the elastic laws: it is flagged
    # (its lE is off by more than a millimetre), strictly as a ConvergenceError naming the lag
    lag = solver.estimate(0.65, exact, method="paper", strict=False)
    assert lag.method == "paper" and not lag.converged and float(lag.residual) > solver.tol
    assert abs(float(lag.lE) - float(res.lE)) > 1e-3
    with pytest.raises(ConvergenceError, match="residual"):
        solver.estimate(0.65, exact, method="paper")


def test_inconsistent_sample_does_not_seed_the_next(solver):
    """A sensor glitch gives a root with a large rod misfit; the next samples must not start
    from it (they cold-start) and must recover the exact state."""
    lB0 = 0.62 + 0.00045 * np.arange(30)
    truth = solver.trajectory(lB0)
    lA = np.array(truth.lA, copy=True)
    lA[0] += 0.03  # a 30 mm glitch on the first reading
    est = solver.trajectory(lB0, mode="estimate", lA=lA)
    assert abs(est.rod_residual[0]) > 0.25 * 0.3 * 9.81 or not est.converged[0]
    np.testing.assert_allclose(est.lE[1:], truth.lE[1:], atol=1e-9)
    assert np.all(np.abs(est.rod_residual[1:]) < 1e-8)
