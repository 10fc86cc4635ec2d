"""The demo's Tables 4-6 analogues, its figures, and the paper's numbers it states."""

import csv
import math

import numpy as np
import pytest

from cdpr import UnreachableError, load_example
from cdpr.actuator import ActuatorSolver, plot_sweep
from cdpr.actuator.plots import FAINT_NOTE
from cdpr.paper import paper_experiment, paper_scheme, paper_scheme_report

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
    np.testing.assert_array_equal(compared, est["quasi_static_compared"] == 1)
    np.testing.assert_allclose(est["quasi_static_truth_lE_m"], sim["lE"])
    # the dynamic reference: compared where both cables pull and EE2 is on its 0.26 m rod
    lE_d = est["dynamic_truth_lE_m"]
    np.testing.assert_array_equal(
        est["dynamic_compared"] == 1, (est["dynamic_truth_tension_B_N"] > 0)
        & (est["dynamic_truth_tension_D_N"] > 0) & (lE_d >= 0) & (lE_d <= 0.26))
    assert set(res.comparisons) == {"quasi-static", "dynamic"}
    for ref, comp in res.comparisons.items():
        tag = ref.replace("-", "_")
        rows = {r["method"]: r for r in comp.table}
        assert set(rows) == {"paper", "fixed-point", "newton", "newton-predict"}
        ok_ref = est[f"{tag}_compared"] == 1
        for method, row in rows.items():
            ok = ok_ref & (est[f"{tag}_{method}_valid"] == 1)
            for key, col, truth_col, unit, scale in (
                    ("lE", "lE_m", "lE_m", "mm", 1e3), ("tB", "tension_B_N", "tension_B_N", "N", 1.0),
                    ("tD", "tension_D_N", "tension_D_N", "N", 1.0),
                    ("tD_triangle", "tension_D_triangle_N", "tension_D_N", "N", 1.0)):
                truth = est[f"{tag}_truth_{truth_col}"][ok]
                e = est[f"{tag}_{method}_{col}"][ok] - truth  # eq. 40: calculated - simulated
                assert row[f"{key}_mean_{unit}"] == pytest.approx(e.mean() * scale, rel=1e-9,
                                                                   abs=1e-12)
                assert row[f"{key}_std_{unit}"] == pytest.approx(e.std() * scale, rel=1e-9,
                                                                  abs=1e-12)
                assert row[f"{key}_max_{unit}"] == pytest.approx(np.abs(e).max() * scale, rel=1e-9)
                assert row[f"{key}_abs_{unit}"] == pytest.approx(np.abs(e).mean() * scale, rel=1e-9)
                assert row[f"{key}_abs_std_{unit}"] == pytest.approx(np.abs(e).std() * scale,
                                                                      rel=1e-9, abs=1e-12)
                rel = np.mean(e / truth) * 100  # eq. 42, signed
                assert row[f"{key}_rel_pct"] == pytest.approx(rel, rel=1e-9, abs=1e-12)
        # the same equations: the converged fixed point and Newton's estimate agree
        assert rows["fixed-point"]["tD_abs_N"] == pytest.approx(rows["newton"]["tD_abs_N"],
                                                                abs=1e-6)


#: The paper's printed Tables 4-6 (Section 7), typed from the paper: (mean, std) per quantity.
PAPER_TABLE_4 = {"LD": ("-1.53", "1.71"), "tau_B": ("-0.05", "0.27"), "tau_D": ("0.01", "0.01")}
PAPER_TABLE_5 = {"LD": ("2.09", "0.95"), "tau_B": ("0.24", "0.13"), "tau_D": ("0.01", "0.01")}
PAPER_TABLE_6 = {"LD": "0.63", "tau_B": "-1.74", "tau_D": "0.34"}


def _md_tables(text):
    """{title: [row cells]} of every Markdown table preceded by a bold title."""
    tables, title = {}, None
    for line in text.splitlines():
        if line.startswith("**") and line.endswith("**"):
            title = line.strip("*")
            tables[title] = []
        elif line.startswith("|") and title is not None and not line.startswith("|---"):
            tables[title].append([c.strip() for c in line.strip("|").split("|")])
        elif not line.strip() and title is not None and tables[title]:
            title = None  # a blank line ends the table
    return tables


def test_summary_has_the_papers_tables_4_to_6_with_its_numbers_against_both_references(demo):
    res, out = demo
    tables = _md_tables((out / "summary.md").read_text())
    for ref in ("quasi-static reference (a)", "dynamic reference (b)"):
        for number, printed in (("4", PAPER_TABLE_4), ("5", PAPER_TABLE_5), ("6", PAPER_TABLE_6)):
            [title] = [t for t in tables if t.startswith(f"Table {number}:") and ref in t]
            head, *rows = tables[title]
            assert head[:3] == ["quantity", "unit", "paper vs ADAMS" + (": mean" if number != "6"
                                                                         else "")]
            assert [r[0].split()[0] for r in rows] == ["LD", "tau_B", "tau_D"]  # the paper's rows
            for r in rows:
                want = printed[r[0].split()[0]]
                assert (r[2:4] == list(want)) if number != "6" else (r[2] == want)
            # cdpr's columns: the table's numbers are the comparison's rows
            comp = res.comparisons[ref.split()[0]]
            key = {"4": "lE_mean_mm", "5": "lE_abs_mm", "6": "lE_rel_pct"}[number]
            col = head.index("cdpr newton" + (": mean" if number != "6" else ""))
            row_newton = next(r for r in comp.table if r["method"] == "newton")
            assert float(rows[0][col]) == pytest.approx(row_newton[key], abs=6e-4)
    summary = (out / "summary.md").read_text()
    assert "pulley" in summary and "0.05 N" in summary  # what differs from ADAMS is named


def test_eq39_tD_is_the_rod_balance_of_each_state(demo):
    res, out = demo
    est = read_csv(out / "methods.csv")
    pred = res.methods["newton-predict"]
    # a full equilibrium balances EE2 on the rod: eq. 39 and eq. 30 give the same tD
    np.testing.assert_allclose(est["quasi_static_newton-predict_tension_D_N"], pred.tension_D,
                               atol=1e-7)
    # independently: the rod balance along the axis for the Newton estimate's own C and D
    new = res.methods["newton"]
    a = ROBOT.pose.rotation @ ROBOT.actuator().rod_axis
    u = (new.C - new.D) / np.linalg.norm(new.C - new.D, axis=1, keepdims=True)
    weight_along = ROBOT.actuator().mass_EE2 * (ROBOT.gravity @ a)
    np.testing.assert_allclose(est["quasi_static_newton_tension_D_N"] * (u @ a) + weight_along, 0,
                               atol=1e-9)
    # the paper's scheme (fast path in the demo): the same eq. 39 as the reference
    # implementation's own tC = G_L / cos (eqs. 35-39), on the first samples
    k = 8
    report = paper_scheme_report(ROBOT, res.lB0[:k], res.reference.lA[:k], method="paper")
    np.testing.assert_allclose(est["quasi_static_paper_tension_D_N"][:k], report.tension_C_rod,
                               rtol=1e-9)
    summary = (out / "summary.md").read_text()
    assert "eq. 39" in summary and "Table 6:" in summary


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


def test_demo_figures_are_the_papers_figs_12_to_15_over_the_sample_number(demo):
    res, out = demo
    from cdpr.paper import plot_experiment
    from cdpr.paper.plots import METHOD_COLORS, SPRING_NOTE

    assert (out / "figures_12_15.png").stat().st_size > 0
    assert (out / "figures_12_15_dynamic.png").stat().st_size > 0
    est_csv = read_csv(out / "methods.csv")
    for ref, comp in res.comparisons.items():
        fig = plot_experiment(comp)
        titles = [ax.get_title() for ax in fig.axes]
        for name in ("Fig. 12", "Fig. 13(a)", "Fig. 13(b)", "Fig. 14", "Fig. 15"):
            assert sum(name in t for t in titles) == 1, (name, titles)
        n = len(res.lB0)
        colors = {}
        for ax in fig.axes:
            assert ax.get_legend() is None  # one legend, below the panels, over no data
            for line in ax.get_lines():
                x = np.asarray(line.get_xdata(), float)
                if x.size == n:
                    np.testing.assert_array_equal(x, np.arange(n))  # over the sample number
        # one colour per method in every panel: each method's lE error in (f) and its tB in (d)
        # (recomputed from the CSV) are drawn in the same colour, and only in that colour
        tag = ref.replace("-", "_")
        ok = (est_csv[f"{tag}_compared"] == 1)
        for method, color in METHOD_COLORS.items():
            ok_m = ok & (est_csv[f"{tag}_{method}_valid"] == 1)
            err = (est_csv[f"{tag}_{method}_lE_m"] - est_csv[f"{tag}_truth_lE_m"]) * 1e3
            tB = est_csv[f"{tag}_{method}_tension_B_N"]
            for ax, want in ((fig.axes[5], err), (fig.axes[3], tB)):
                [line] = [line for line in ax.get_lines() if line.get_gid() == method]
                assert line.get_color() == color, (ref, method)
                np.testing.assert_allclose(np.asarray(line.get_ydata(), float)[ok_m], want[ok_m],
                                           atol=1e-9)
            colors[method] = color
        assert len(set(colors.values())) == len(colors)
        # Fig. 15's tD is a tension (about 3-4 N), not a residual at 0
        tD_lines = [np.asarray(line.get_ydata(), float) for line in fig.axes[4].get_lines()]
        assert all(np.nanmin(y) > 1.0 for y in tD_lines if np.isfinite(y).any())
        # every legend entry is a line one can see: a method drawn on top of another is drawn
        # with markers and its entry names the one it hides under
        [legend] = fig.legends
        labels = [t.get_text() for t in legend.get_texts()]
        assert SPRING_NOTE in labels and "flagged" not in " ".join(labels)
        for line in fig.axes[0].get_lines():
            if "(= " in line.get_label():
                assert line.get_marker() not in (None, "", "None") and line.get_linestyle() == "None"
        assert sum("(= fixed-point" in lab for lab in labels) == 1  # newton == fixed point
        # the grey bands are the samples with the spring beyond its linear range
        shaded = np.zeros(n, bool)
        for patch in fig.axes[0].patches:
            x0 = patch.get_x() if hasattr(patch, "get_x") else patch.get_xy()[0][0]
            w = patch.get_width() if hasattr(patch, "get_width") else 0
            shaded |= (np.arange(n) > x0) & (np.arange(n) < x0 + w)
        ref_obj = comp.reference
        np.testing.assert_array_equal(shaded, ref_obj.compared & ~ref_obj.spring_linear)
    assert "flagged" not in (out / "summary.md").read_text().split("## Where")[0]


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


def test_fixed_point_gain_at_the_start_of_the_ramp_is_close_to_one():
    # docs/model.md 4.3 item 2, as measured by an independent check (issue 23)
    s = ActuatorSolver(ROBOT)
    for lB0, gain in ((0.545, 0.978), (0.546, 0.957), (0.548, 0.916)):
        assert _gain(s, lB0) == pytest.approx(gain, abs=2e-3), lB0


def test_estimation_sensitivity_grows_at_the_start_of_the_ramp():
    """d lE / d lA by central differences of the estimate (docs/model.md 4.3 item 7)."""
    s = ActuatorSolver(ROBOT)
    for lB0, slope, tol in ((0.65, 2.9, 0.05), (0.55, 51.0, 1.0), (0.545, 299.0, 5.0)):
        p = s.predict(lB0, strict=False)
        g = np.r_[np.asarray(p.C).ravel(), float(p.lE), float(p.tension_B), float(p.tension_D)]
        h = 1e-8
        up, down = (s.estimate(lB0, float(p.lA) + d, strict=False, guess=g) for d in (h, -h))
        assert bool(up.converged) and bool(down.converged)
        assert (float(up.lE) - float(down.lE)) / (2 * h) == pytest.approx(slope, abs=tol), lB0


def _is_solution(lB0, lA, r):
    """The estimation equations and the paper's selection rules, in plain numpy."""
    act, pose = ROBOT.actuator(), ROBOT.pose
    A, E = pose.to_frame(act.A), pose.to_frame(act.E)
    B, C = act.B, np.asarray(r.C, float).ravel()
    D = E + float(r.lE) * (pose.rotation @ act.rod_axis)
    tB, tD = float(r.tension_B), float(r.tension_D)
    tA = act.F_enc + act.kA * (lA - act.lA0)
    u = [(p - C) / np.linalg.norm(p - C) for p in (B, D, A)]
    force = tB * u[0] + tD * u[1] + tA * u[2]  # massless node (Hypothesis 2)
    d = np.linalg.norm(A - B)
    C_star = B + (np.linalg.norm(C - B) ** 2 - lA ** 2 + d ** 2) / (2 * d) * (A - B) / d
    return (np.abs(force).max() < 1e-6
            and abs(np.linalg.norm(C - B) - lB0 * (1 + tB / act.EA_B)) < 1e-9
            and abs(np.linalg.norm(C - D) - act.lD0 * (1 + tD / act.EA_D)) < 1e-9
            and abs(np.linalg.norm(C - A) - lA) < 1e-9
            and tB > 0 and tD > 0  # taut
            and D[2] < C[2] and C[2] < C_star[2]  # eq. 6; C below C*
            and 0 <= float(r.lE) <= act.rod_length)


def test_two_estimation_solutions_on_both_sides_of_the_divergence():
    """With the 0.01 kg node's readings, two taut solutions pass the rules below and above 0.544 m."""
    s = ActuatorSolver(ROBOT)
    sim = ActuatorSolver(ROBOT.replace_actuator(mass_C=0.01))
    starts = [s.predict(lg, strict=False) for lg in np.linspace(0.50, 0.66, 17)]
    guesses = [np.r_[np.asarray(p.C).ravel(), float(p.lE), float(p.tension_B), float(p.tension_D)]
               for p in starts if bool(p.converged)]
    for lB0 in (0.540, 0.560):
        lA = float(sim.predict(lB0, strict=False).lA)
        found = []
        for g in guesses:
            r = s.estimate(lB0, lA, strict=False, guess=g)
            if bool(r.converged) and _is_solution(lB0, lA, r):
                if all(abs(float(r.lE) - q) > 1e-4 for q in found):
                    found.append(float(r.lE))
        assert len(found) == 2, (lB0, found)
