"""Path planning of EE2's position lE: inverse paths, folds, limits, optimal plans, CLI.

Every plan is checked independently of the planner's own flags: the winch command is fed back
into the *prediction* solver, and each constraint is recomputed from the returned arrays.
"""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from cdpr import InvalidInputError, Pose, UnreachableError, load_example
from cdpr.actuator import ActuatorSolver
from cdpr.cli import main
from cdpr.planning import (
    WinchLimits,
    fold_structure,
    from_waypoints,
    paper_sweep,
    plan_optimal,
    plan_path,
    plot_plan,
    ramp,
)
from cdpr.planning.optimal import IPOPT_OK, TRACK_TOL, naive_duration

#: lE reproduced by the prediction solver from a planned lB0 [m] (the issue's target).
LE_TOL = 1e-6
#: Constraint slack accepted in the independent checks [m, m/s, m/s^2, N]: IPOPT relaxes bounds
#: by its bound_relax_factor (1e-8, relative), far below this.
BOUND_TOL = 1e-7


def _predict_lE(solver, lB0, poses=None, first=None):
    """lE from the prediction solver at the winch lengths (warm-started trajectory)."""
    guess = None
    if first is not None:
        guess = np.r_[first.C[0], first.lE[0], first.tension_B[0], first.tension_D[0],
                      first.lA[0]]
    res = solver.trajectory(np.asarray(lB0), mode="predict", poses=poses, guess=guess)
    assert np.all(res.converged)
    return res


def _check_constraints(plan, solver, limits):
    a = solver.actuator
    dt = np.diff(plan.t)
    assert np.allclose(dt, dt[0])
    v = np.diff(plan.lB0) / dt[0]
    acc = np.diff(plan.lB0, 2) / dt[0] ** 2
    assert np.max(np.abs(v)) <= limits.v_max + BOUND_TOL
    assert np.max(np.abs(acc)) <= limits.a_max + BOUND_TOL
    tmax = limits.tension_max if limits.tension_max is not None else a.tension_max
    assert np.all(plan.tension_B >= limits.tension_min - BOUND_TOL)
    assert np.all(plan.tension_B <= tmax + BOUND_TOL)
    assert np.all(plan.tension_D >= limits.tension_min - BOUND_TOL)
    lo, hi = a.lA_range
    assert np.all((plan.lA >= lo - BOUND_TOL) & (plan.lA <= hi + BOUND_TOL))
    assert np.all((plan.lE >= -BOUND_TOL) & (plan.lE <= a.rod_length + BOUND_TOL))


# ----------------------------------------------------------------------------------------------
# folds and inverse paths


def test_fold_structure_has_a_max_then_a_min(solver):
    fs = fold_structure(solver)
    assert [f[2] for f in fs.folds] == ["max", "min"]
    (b_max, lE_max, _), (b_min, lE_min, _) = fs.folds
    assert b_max < b_min and lE_min < lE_max
    assert [b.increasing for b in fs.branches] == [True, False, True]
    # the refined turning points are extrema of the prediction lE(lB0)
    for b, lE, kind in fs.folds:
        near = [float(solver.predict(b + d).lE) for d in (-1e-4, 1e-4)]
        assert all((x < lE) if kind == "max" else (x > lE) for x in near)
    mid = 0.5 * (lE_min + lE_max)
    assert len(fs.candidates(mid)) == 3


def test_inverse_path_reproduced_by_prediction(solver):
    plan = plan_path(solver, ramp(0.18, 0.235, speed=0.02))
    assert np.all(plan.valid) and not plan.crossings
    res = _predict_lE(solver, plan.lB0)
    assert np.max(np.abs(res.lE - plan.lE_target)) <= LE_TOL
    assert np.max(np.abs(res.tension_B - plan.result.tension_B)) <= 1e-6
    assert np.all(np.diff(plan.lB0) > 0)  # lE(lB0) increasing on branch 0


def test_waypoints_and_callable_profiles(solver):
    prof = from_waypoints([0.0, 1.0, 2.0], [0.18, 0.22, 0.19], dt=0.05)
    plan = plan_path(solver, prof)
    assert plan.t.size == 41 and np.all(plan.valid)
    assert np.max(np.abs(plan.lE - prof.lE)) <= LE_TOL
    t = np.linspace(0, 1, 11)
    plan2 = plan_path(solver, lambda s: 0.2 + 0.01 * s, t)
    assert np.allclose(plan2.lE, 0.2 + 0.01 * t, atol=LE_TOL)


def test_path_through_the_fold_is_reported_and_keeps_a_branch(solver):
    fs = fold_structure(solver)
    hi = fs.lE_band[1]
    plan = plan_path(solver, ramp(0.2, 0.244, speed=0.01))  # lE monotone through the fold
    assert np.all(plan.valid)
    assert plan.in_fold_band.any() and np.all(plan.n_candidates[plan.in_fold_band] == 3)
    assert len(plan.crossings) == 1 and plan.crosses_fold
    c = plan.crossings[0]
    assert (c.from_branch, c.to_branch, c.jump) == (0, 2, True)
    assert plan.lE_target[c.index - 1] <= hi < plan.lE_target[c.index]  # past the maximum
    # consistent: branch 0 up to the crossing, branch 2 after, never the decreasing branch 1
    assert np.all(plan.branch[: c.index] == 0) and np.all(plan.branch[c.index:] == 2)
    assert np.all(np.diff(plan.lB0[: c.index]) > 0) and np.all(np.diff(plan.lB0[c.index:]) > 0)
    assert c.lB0_after - c.lB0_before > 5e-3  # the winch would have to jump
    res = _predict_lE(solver, plan.lB0)
    assert np.max(np.abs(res.lE - plan.lE_target)) <= LE_TOL


def test_paper_sweep_followed_through_the_fold(solver):
    sweep = paper_sweep(solver)
    assert np.any(np.diff(sweep.lE) < 0)  # the winch ramp's lE turns back at the fold
    plan = plan_path(solver, sweep, branch="continue")
    assert np.all(plan.valid)
    assert [(c.from_branch, c.to_branch, c.jump) for c in plan.crossings] == [
        (0, 1, False), (1, 2, False)]
    v = np.diff(plan.lB0) / np.diff(plan.t)  # the winch ramp is recovered: ~18 mm/s throughout
    assert np.max(np.abs(v - 0.018)) <= 1e-4
    stay = plan_path(solver, sweep, branch="stay")  # same lE, other branch choice: a jump
    assert stay.crosses_fold and np.max(np.abs(stay.lE - sweep.lE)) <= LE_TOL


@pytest.mark.parametrize(("lE_to", "limit"), [
    (0.2465, "slack_B"),      # past the slack end of the characteristic
    (0.165, "spring_range"),  # below lE ~ 0.17 m the spring leaves 0..120 mm
    (0.27, "rod_end"),        # beyond the 0.26 m rod
    (-0.01, "rod_end"),
])
def test_unreachable_targets_name_the_limit(solver, lE_to, limit):
    with pytest.raises(UnreachableError) as info:
        plan_path(solver, ramp(0.2, lE_to, speed=0.01))
    err = info.value
    assert err.limit == limit
    assert f"sample {err.index}" in str(err) and "t = " in str(err)
    assert 0 < err.index and err.value == pytest.approx(0.2 + (lE_to - 0.2) * err.time
                                                        / (abs(lE_to - 0.2) / 0.01))


def test_winch_tension_limit(prototype):
    a = prototype.actuators[0]
    weak = ActuatorSolver(replace(prototype, actuators=(replace(a, tension_max=10.0),)))
    with pytest.raises(UnreachableError) as info:
        plan_path(weak, ramp(0.22, 0.18, speed=0.01))
    assert info.value.limit == "winch_tension"
    flagged = plan_path(weak, ramp(0.22, 0.18, speed=0.01), strict=False)
    assert not flagged.valid.all() and flagged.valid[0]
    assert np.all(flagged.result.tension_B[~flagged.valid] > 10.0)


def test_bad_inputs(solver):
    with pytest.raises(InvalidInputError):
        plan_path(solver, ramp(0.2, 0.21, speed=0.01), branch="random")
    with pytest.raises(InvalidInputError):
        ramp(0.2, 0.21)
    with pytest.raises(InvalidInputError):
        plan_optimal(solver, "fastest", lE_from=0.2, lE_to=0.21)
    with pytest.raises(InvalidInputError):
        plan_optimal(solver, "smooth", lE_from=0.2, lE_to=0.21)  # no duration


# ----------------------------------------------------------------------------------------------
# optimal plans


@pytest.mark.parametrize(("objective", "kwargs"), [
    ("track", {"profile": ramp(0.18, 0.235, speed=0.01)}),
    ("min-time", {"lE_from": 0.18, "lE_to": 0.235}),
    ("smooth", {"lE_from": 0.235, "lE_to": 0.18, "duration": 3.0}),
    ("smooth", {"lE_from": 0.18, "lE_to": 0.235, "duration": 3.0, "smooth": "jerk"}),
])
def test_optimal_plan_reproduced_and_feasible(solver, objective, kwargs):
    limits = WinchLimits(v_max=0.04, a_max=0.3)
    plan = plan_optimal(solver, objective, samples=40, limits=limits, **kwargs)
    assert plan.success, (plan.status, plan.violations)
    res = _predict_lE(solver, plan.lB0)
    assert np.max(np.abs(res.lE - plan.lE)) <= LE_TOL
    _check_constraints(plan, solver, limits)
    if objective != "track":
        assert abs(plan.lE[0] - kwargs["lE_from"]) <= LE_TOL
        assert abs(plan.lE[-1] - kwargs["lE_to"]) <= LE_TOL
    else:
        assert plan.objective_value <= 1e-6  # a slow ramp (winch <= 25 mm/s) is tracked exactly
    if objective == "smooth":  # at rest at both ends
        assert plan.lB0[1] == pytest.approx(plan.lB0[0], abs=1e-9)
        assert plan.lB0[-1] == pytest.approx(plan.lB0[-2], abs=1e-9)


def test_min_time_not_slower_than_naive(solver):
    limits = WinchLimits(v_max=0.03, a_max=0.5)
    plan = plan_optimal(solver, "min-time", lE_from=0.18, lE_to=0.235, samples=40,
                        limits=limits)
    assert plan.success
    naive = naive_duration(plan.initial, limits.v_max)
    assert plan.duration <= naive
    assert np.max(np.abs(np.diff(plan.lB0) / np.diff(plan.t))) <= limits.v_max + BOUND_TOL
    # the bound: the winch cannot cover the lB0 distance faster than at v_max
    assert plan.duration >= abs(plan.lB0[-1] - plan.lB0[0]) / (limits.v_max + BOUND_TOL)


def test_track_through_the_fold_with_a_speed_limit(solver):
    limits = WinchLimits(v_max=0.03, a_max=0.5)
    prof = ramp(0.2, 0.244, speed=0.01)
    plan = plan_optimal(solver, "track", profile=prof, samples=60, limits=limits)
    # IPOPT converges, but the winch cannot jump across the fold at 30 mm/s: lE lags the
    # reference there, and a plan short of its target by more than TRACK_TOL is not a success
    assert plan.status in IPOPT_OK
    err = float(np.max(np.abs(plan.lE - plan.lE_ref)))
    assert plan.violations["tracking"] == pytest.approx(err, abs=1e-15)
    assert err > TRACK_TOL and not plan.success
    assert plan.initial.crosses_fold  # the exact inverse would need a winch jump
    _check_constraints(plan, solver, limits)
    res = _predict_lE(solver, plan.lB0)
    assert np.max(np.abs(res.lE - plan.lE)) <= LE_TOL
    assert plan.objective_value > 1e-6  # not exact across the fold
    # no worse than a feasible alternative: the straight winch ramp between the inverse ends
    ends = plan.initial.lB0[[0, -1]]
    straight = np.linspace(ends[0], ends[1], plan.t.size)
    assert abs(ends[1] - ends[0]) / plan.duration < limits.v_max
    alt = _predict_lE(solver, straight)
    rms_alt = float(np.sqrt(np.mean((alt.lE - plan.lE_ref) ** 2)))
    assert plan.objective_value <= rms_alt


def test_winch_plan_files(solver, tmp_path):
    plan = plan_optimal(solver, "min-time", lE_from=0.19, lE_to=0.22, samples=20)
    csv = plan.save_csv(tmp_path / "p.csv").read_text().splitlines()
    assert csv[0].startswith("t_s,lB0_m,") and len(csv) == 21
    plot_plan(plan, tmp_path / "p.png")
    assert (tmp_path / "p.png").stat().st_size > 0


# ----------------------------------------------------------------------------------------------
# EE1 moving: per-sample poses and whole-robot feasibility


def test_moving_EE1_plan_and_robot_feasibility():
    robot = load_example("eight_cable")
    solver = ActuatorSolver(robot)
    n = 12
    x0 = robot.pose.position
    poses = [Pose.from_euler(x0 + np.array([0.0, 0.0, dz]), [0.0, 0.0, 0.0])
             for dz in np.linspace(0.0, 0.02, n)]
    plan = plan_optimal(solver, "smooth", lE_from=0.19, lE_to=0.22, duration=2.0, samples=n,
                        poses=poses, robot=robot)
    assert plan.success
    P = np.array([p.as_vector() for p in poses])
    res = solver.trajectory(plan.lB0, mode="predict", poses=P)
    assert np.max(np.abs(res.lE - plan.lE)) <= LE_TOL
    assert plan.robot_feasible.shape == (n,) and plan.robot_margin.shape == (n,)
    # independent check of one sample with the whole-robot solver (QP + segment)
    from cdpr.statics import solve_robot

    k = n // 2
    full = solve_robot(robot, poses[k], lB0=float(plan.lB0[k]))
    assert full.margin == pytest.approx(plan.robot_margin[k], abs=1e-6)
    assert bool(plan.robot_feasible[k]) == (full.margin >= 0)


# ----------------------------------------------------------------------------------------------
# command line


def test_cli_plan(tmp_path, capsys):
    out = tmp_path / "plan"
    code = main(["plan", "sensors2018", "--lE-from", "0.18", "--lE-to", "0.23", "--speed",
                 "0.02", "--objective", "min-time", "--samples", "30", "--out", str(out),
                 "--json"])
    assert code == 0
    data = json.loads(capsys.readouterr().out)
    assert data["success"] and data["objective"] == "min-time"
    assert (out / "plan.csv").exists() and (out / "plan.png").exists()
    code = main(["plan", "sensors2018", "--lE-from", "0.2", "--lE-to", "0.25", "--time", "2",
                 "--samples", "20", "--out", str(out), "--json"])
    assert code == 2
    err = json.loads(capsys.readouterr().out)
    assert err["error"] == "UnreachableError" and "slack_B" in err["message"]
