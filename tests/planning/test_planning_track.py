"""'track' success means the reference is tracked (issue 11 item 2), and its bad arguments."""

import csv

import numpy as np
import pytest

from cdpr import InvalidInputError, load_example
from cdpr.actuator import ActuatorSolver
from cdpr.cli import main
from cdpr.planning import plan_optimal, ramp
from cdpr.planning.optimal import TRACK_TOL


@pytest.fixture(scope="module")
def solver():
    return ActuatorSolver(load_example("sensors2018"))


def test_track_past_the_fold_reaches_the_target(solver):
    # IPOPT used to stop at lE = 0.240263 m (flat lE(lB0) near the fold) and report success
    plan = plan_optimal(solver, "track", profile=ramp(0.24, 0.244, speed=0.001))
    # independent check: predict the equilibria at the planned winch lengths
    back = solver.trajectory(plan.lB0)
    assert back.valid.all()
    err = np.max(np.abs(back.lE - plan.lE_ref))
    assert plan.success == (err <= TRACK_TOL + 1e-9)
    assert plan.success
    assert back.lE[-1] == pytest.approx(0.244, abs=TRACK_TOL)


def test_plan_success_is_never_claimed_short_of_the_target(solver):
    # the target end is unreachable at this winch speed limit within the duration
    from cdpr.planning import WinchLimits

    plan = plan_optimal(solver, "track", profile=ramp(0.2, 0.244, speed=0.01), samples=40,
                        limits=WinchLimits(v_max=0.005, a_max=0.5))
    err = float(np.max(np.abs(plan.lE - plan.lE_ref)))
    assert plan.violations["tracking"] == pytest.approx(err, abs=1e-15)
    assert err > TRACK_TOL and not plan.success


@pytest.mark.parametrize("samples", [1, 3, 10.5, True, "10"])
def test_bad_sample_counts_are_one_typed_error(solver, samples):
    with pytest.raises(InvalidInputError) as info:
        plan_optimal(solver, "track", profile=ramp(0.2, 0.21, speed=0.01), samples=samples)
    assert info.value.name == "samples"
    assert "integer >= 4" in info.value.expected


def test_cli_plan_speed_reports_tracking_and_ipopt_status(tmp_path, capsys):
    code = main(["plan", "sensors2018", "--lE-from", "0.24", "--lE-to", "0.244", "--speed",
                 "0.001", "--out", str(tmp_path / "p"), "--quiet"])
    out = capsys.readouterr().out
    assert code == 0
    assert "success: True" in out
    assert "status_meaning: IPOPT converged" in out
    assert "tracking:" in out
    with open(tmp_path / "p" / "plan.csv") as f:
        rows = list(csv.DictReader(f))
    assert float(rows[-1]["lE_m"]) == pytest.approx(0.244, abs=TRACK_TOL)


def test_plan_csv_carries_the_cable_tensions_and_margins_by_name(tmp_path):
    robot = load_example("eight_cable")
    s = ActuatorSolver(robot)
    plan = plan_optimal(s, "track", profile=ramp(0.2, 0.205, speed=0.005), samples=20,
                        robot=robot, keep_feasible=True, margin=0.5)
    path = plan.save_csv(tmp_path / "plan.csv")
    with open(path) as f:
        rows = list(csv.DictReader(f))
    for i, c in enumerate(robot.cables):
        col = np.array([float(r[f"tension_{c.name}_N"]) for r in rows])
        np.testing.assert_allclose(col, plan.cable_tensions[:, i], rtol=1e-9)
    summary = plan.summary()
    assert summary["cable_min_margin_N"] >= 0.5 - 1e-6
    a = robot.actuator()
    spring = a.kA * np.minimum(plan.lA - a.lA_range[0], a.lA_range[1] - plan.lA)
    assert summary["spring_range_min_margin_N"] == pytest.approx(float(spring.min()), abs=1e-9)
    assert "robot_min_margin_N" not in summary  # no margin under an ambiguous name
