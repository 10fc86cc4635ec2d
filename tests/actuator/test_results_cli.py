"""Results round trips and the solve / sweep / demo commands."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from cdpr.actuator import EquilibriumResult, plot_sweep
from cdpr.cli import main


def test_trajectory_saves_and_plots(solver, tmp_path):
    res = solver.trajectory(np.linspace(0.6, 0.7, 20))
    back = EquilibriumResult.load_npz(res.save_npz(tmp_path / "r.npz"))
    for name in ("lE", "C", "tension_B", "valid"):
        np.testing.assert_array_equal(getattr(back, name), getattr(res, name))
    assert back.method == res.method and back.mode == res.mode
    with open(res.save_csv(tmp_path / "r.csv")) as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 20 and float(rows[3]["lE"]) == pytest.approx(float(res.lE[3]), abs=1e-15)
    assert {"C_x", "C_y", "C_z", "tension_D", "valid"} <= set(rows[0])
    plot_sweep(res, tmp_path / "r.png")
    assert (tmp_path / "r.png").stat().st_size > 10_000


def test_cli_solve_modes_agree(capsys):
    assert main(["solve", "sensors2018", "--lB0", "0.65", "--json"]) == 0
    fwd = json.loads(capsys.readouterr().out)
    assert fwd["valid"] and fwd["mode"] == "predict"
    assert main(["solve", "sensors2018", "--lE", str(fwd["lE_m"]), "--json"]) == 0
    inv = json.loads(capsys.readouterr().out)
    assert inv["lB0_m"] == pytest.approx(0.65, abs=1e-9)
    assert main(["solve", "sensors2018", "--lB0", "0.65", "--lA", str(fwd["lA_m"]),
                 "--method", "fixed-point", "--json"]) == 0
    est = json.loads(capsys.readouterr().out)
    assert est["method"] == "fixed-point" and abs(est["lE_m"] - fwd["lE_m"]) < 1e-9
    # the paper's one iteration from its default pre-tension is not a solution: it lags behind
    # the elastic laws, and is refused as Newton would be
    assert main(["solve", "sensors2018", "--lB0", "0.65", "--lA", str(fwd["lA_m"]),
                 "--method", "paper", "--json"]) == 2
    err = json.loads(capsys.readouterr().out)
    assert err["error"] == "ConvergenceError" and "residual" in err["message"]
    for key in ("C_m", "D_m", "tension_A_N", "tension_B_N", "tension_D_N", "residual"):
        assert key in fwd


def test_cli_errors_are_typed_and_exit_2(capsys):
    assert main(["solve", "sensors2018", "--lB0", "0.8"]) == 2
    assert "SlackCableError" in capsys.readouterr().err
    assert main(["solve", "sensors2018", "--lB0", "0.65", "--method", "nope", "--json"]) == 2
    assert json.loads(capsys.readouterr().out)["error"] == "UnknownMethodError"


def test_cli_sweep_and_demo_write_files(tmp_path, capsys):
    out = tmp_path / "sweep"
    assert main(["sweep", "sensors2018", "--lB0-from", "0.6", "--lB0-to", "0.74",
                 "--samples", "30", "--out", str(out), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert "taut_B" in info["failed_checks"]  # 0.74 m is past the slack end
    assert (out / "sweep.csv").exists() and (out / "sweep.png").exists()
    demo = tmp_path / "demo"
    assert main(["demo", "--samples", "40", "--out", str(demo), "--json"]) == 0
    table = json.loads(capsys.readouterr().out)["summary_table"]
    methods = {row["method"]: row for row in table}
    assert set(methods) == {"paper", "fixed-point", "newton", "newton-predict"}
    # the fixed point and the square Newton estimate solve the same equations
    assert methods["fixed-point"]["lE_abs_mm"] == pytest.approx(methods["newton"]["lE_abs_mm"],
                                                                abs=1e-6)
    assert (demo / "summary.md").exists() and (demo / "figures_12_15.png").exists()
