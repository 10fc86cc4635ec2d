"""The demo's Tables 4-6 analogues, its figures, and the paper's numbers it states."""

import csv
import math

import numpy as np
import pytest

from cdpr import UnreachableError, load_example
from cdpr.actuator import ActuatorSolver, plot_sweep
from cdpr.actuator.plots import FAINT_NOTE
from cdpr.paper import paper_experiment, paper_scheme

ROBOT = load_example("sensors2018")


def _value(text):
    return {"True": 1.0, "False": 0.0, "": np.nan}.get(text, None) if text in (
        "True", "False", "") else float(text)


def read_csv(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([_value(r[k]) for r in rows]) for k in rows[0]}


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    return paper_experiment(samples=30, out=out), out


def test_tables_match_an_independent_recomputation_from_the_csvs(demo):
    res, out = demo
    sim = read_csv(out / "simulation.csv")
    est = read_csv(out / "methods.csv")
    np.testing.assert_allclose(est["lB0_m"], sim["lB0"])
    compared = ((sim["converged"] == 1) & (sim["taut_B"] == 1) & (sim["taut_D"] == 1)
                & (sim["on_rod"] == 1))
    np.testing.assert_array_equal(compared, est["compared"] == 1)
    rows = {r["method"]: r for r in res.table}
    assert set(rows) == {"paper", "fixed-point", "newton", "newton-predict"}
    for method, row in rows.items():
        ok = compared & (est[f"{method}_valid"] == 1)
        for key, col, truth_col, unit, scale in (
                ("lE", "lE_m", "lE", "mm", 1e3), ("tB", "tension_B_N", "tension_B", "N", 1.0),
                ("tD", "tension_D_N", "tension_D", "N", 1.0),
                ("tD_triangle", "tension_D_triangle_N", "tension_D", "N", 1.0)):
            e = est[f"{method}_{col}"][ok] - sim[truth_col][ok]  # eq. 40: calculated - simulated
            assert row[f"{key}_mean_{unit}"] == pytest.approx(e.mean() * scale, rel=1e-9, abs=1e-12)
            assert row[f"{key}_std_{unit}"] == pytest.approx(e.std() * scale, rel=1e-9, abs=1e-12)
            assert row[f"{key}_max_{unit}"] == pytest.approx(np.abs(e).max() * scale, rel=1e-9)
            assert row[f"{key}_abs_{unit}"] == pytest.approx(np.abs(e).mean() * scale, rel=1e-9)
            rel = np.mean(e / sim[truth_col][ok]) * 100  # eq. 42, signed
            assert row[f"{key}_rel_pct"] == pytest.approx(rel, rel=1e-9, abs=1e-12)
    # the same equations: the converged fixed point and Newton's estimate agree
    assert rows["fixed-point"]["tD_abs_N"] == pytest.approx(rows["newton"]["tD_abs_N"], abs=1e-6)


def test_eq39_tD_is_the_rod_balance_of_each_state(demo):
    res, out = demo
    est = read_csv(out / "methods.csv")
    pred = res.methods["newton-predict"]
    # a full equilibrium balances EE2 on the rod: eq. 39 and eq. 30 give the same tD
    np.testing.assert_allclose(est["newton-predict_tension_D_N"], pred.tension_D, atol=1e-7)
    # independently: the rod balance along the axis for the Newton estimate's own C and D
    new = res.methods["newton"]
    a = ROBOT.pose.rotation @ ROBOT.actuator().rod_axis
    u = (new.C - new.D) / np.linalg.norm(new.C - new.D, axis=1, keepdims=True)
    weight_along = ROBOT.actuator().mass_EE2 * (ROBOT.gravity @ a)
    np.testing.assert_allclose(est["newton_tension_D_N"] * (u @ a) + weight_along, 0, atol=1e-9)
    summary = (out / "summary.md").read_text()
    assert "eq. 39" in summary and "Table 6 analogue" in summary


def test_sweep_figure_draws_no_negative_tension_past_slack():
    s = ActuatorSolver(ROBOT)
    res = s.trajectory(np.linspace(0.70, 0.74, 60))  # B-C goes slack near 0.727 m
    assert np.nanmin(res.tension_B) < 0  # the solver's samples past slack do have tB < 0
    fig = plot_sweep(res, title="a title that must not hide the legend's note")
    tB_ax = fig.axes[2]
    assert "tB" in tB_ax.get_ylabel()
    drawn = np.concatenate([np.asarray(line.get_ydata(), float) for line in tB_ax.get_lines()])
    assert np.isfinite(drawn).any()
    assert np.nanmin(drawn) >= 0.0
    for ax in fig.axes:  # nothing past the slack point, on any panel
        for line in ax.get_lines():
            x = np.asarray(line.get_xdata(), float)
            y = np.asarray(line.get_ydata(), float)
            if x.size == res.n_samples:
                assert not np.any(np.isfinite(y) & (np.asarray(res.tension_B) <= 0))
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert FAINT_NOTE in labels


def test_demo_figure_draws_errors_not_the_shared_input(demo):
    res, out = demo
    from cdpr.paper import plot_experiment

    fig = plot_experiment(res.lB0, res.reference, res.estimates)
    assert (out / "figures_12_15.png").stat().st_size > 0
    ylabels = " ".join(ax.get_ylabel() for ax in fig.axes)
    assert "lA" not in ylabels and "error" in ylabels
    lE_err_ax = fig.axes[1]
    lines = {line.get_label(): np.asarray(line.get_ydata(), float)
             for line in lE_err_ax.get_lines()}
    ok = res.mask & res.estimates["newton"]["valid"]
    expect = (res.estimates["newton"]["lE"] - res.reference.lE) * 1e3
    np.testing.assert_allclose(lines["newton"][ok], expect[ok], atol=1e-12)


def _gain(solver, lB0):
    """Spectral radius of one paper iteration (tB, tD) -> (tB', tD') at its fixed point."""
    lA = float(solver.predict(lB0, strict=False).lA)  # consistent readings
    fix = solver.estimate(lB0, lA, strict=False)  # the fixed point of the same equations
    t = np.array([float(fix.tension_B), float(fix.tension_D)])

    def step(tt):
        r = paper_scheme(ROBOT, lB0, lA, method="paper", pretension=tuple(tt))
        return np.array([float(r.tension_B), float(r.tension_D)])

    assert np.allclose(step(t), t, atol=1e-6)  # it is a fixed point of the paper's step
    h = 1e-6
    J = np.column_stack([(step(t + h * e) - step(t - h * e)) / (2 * h) for e in np.eye(2)])
    return float(np.max(np.abs(np.linalg.eigvals(J))))


def test_fixed_point_gain_crosses_one_near_0_544_m():
    s = ActuatorSolver(ROBOT)  # massless node
    assert _gain(s, 0.5430) > 1.0
    assert _gain(s, 0.5450) < 1.0


def test_the_papers_270_mm_is_beyond_the_slack_point_and_the_rod():
    sim = ActuatorSolver(ROBOT.replace_actuator(mass_C=0.01))
    before, after = sim.predict(0.7276, strict=False), sim.predict(0.72762, strict=False)
    assert float(before.tension_B) > 0 and bool(before.taut_B)
    assert not bool(after.taut_B)  # 0.02 mm more and B-C is slack
    assert float(before.lE) == pytest.approx(0.2466, abs=1e-4)
    assert ROBOT.actuator().rod_length == 0.26
    with pytest.raises(UnreachableError):
        sim.inverse(0.27)


def test_example_EA_is_the_rounded_cable_stiffness():
    exact = 3.9e9 * math.pi * 0.6e-3 ** 2 / 4
    assert exact == pytest.approx(1102.699, abs=5e-4)
    assert ROBOT.actuator().EA_B == round(exact, 1) == 1102.7
    assert "1102.699" in ROBOT.source
