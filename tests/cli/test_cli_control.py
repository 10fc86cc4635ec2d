"""``cdpr control``: the closed loop from the command line (summary, JSON, files, refusals)."""

from __future__ import annotations

import json

import numpy as np

from cdpr.cli import main


def test_control_json_and_files(capsys, tmp_path) -> None:
    png, csv = tmp_path / "c.png", tmp_path / "c.csv"
    code = main(["control", "sensors2018", "--lE-from", "0.2", "--lE-to", "0.205", "--speed",
                 "0.018", "--hold", "0.1", "--seed", "4", "--plot", str(png), "--csv", str(csv),
                 "--json", "--quiet"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    assert out["violations"] == {"tension_B_predicted": 0, "speed": 0, "acceleration": 0, "ee1": 0,
                                 "tension_B": 0, "spring_range": 0, "slack_B": 0, "slack_D": 0, "rod_end": 0}
    assert png.stat().st_size > 0
    data = np.genfromtxt(csv, delimiter=",", names=True)
    err = data["lE_true"] - data["lE_ref"]
    assert out["samples"] == data.size
    assert np.isclose(out["rms_error_m"], np.sqrt(np.mean(err**2)), rtol=1e-12)
    assert np.isclose(out["max_error_m"], np.max(np.abs(err)), rtol=1e-12)


def test_control_text_output(capsys) -> None:
    assert main(["control", "sensors2018", "--lE-from", "0.2", "--lE-to", "0.2", "--speed",
                 "0", "--hold", "0.05", "--seed", "-1", "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "rms_error_m:" in text and "limit_active_samples:" in text


def test_control_refusals_are_one_typed_line(capsys) -> None:
    for argv, kind, word in (
            (["--lE-to", "0.3", "--speed", "0.018"], "UnreachableError", "lE_to = 0.3"),
            (["--lE-to", "0.225", "--speed", "0.5"], "InvalidInputError", "speed = 0.5"),
            (["--lE-to", "0.21", "--speed", "0.018", "--v-max", "-1"], "InvalidInputError",
             "v_max")):
        code = main(["control", "sensors2018", "--lE-from", "0.2", *argv, "--quiet"])
        err = capsys.readouterr().err.strip().splitlines()
        assert code == 2 and len(err) == 1
        assert err[0].startswith(f"cdpr control: {kind}: ") and word in err[0], err


def test_control_refuses_to_overwrite(capsys, tmp_path) -> None:
    csv = tmp_path / "c.csv"
    csv.write_text("x")
    code = main(["control", "sensors2018", "--lE-from", "0.2", "--lE-to", "0.21", "--speed",
                 "0.018", "--csv", str(csv), "--quiet"])
    assert code == 2 and "--csv" in capsys.readouterr().err
    assert csv.read_text() == "x"


def test_control_plant_mismatch(capsys) -> None:
    base = ["control", "sensors2018", "--lE-from", "0.2", "--lE-to", "0.2", "--speed", "0",
            "--hold", "0.05", "--seed", "-1", "--json", "--quiet"]
    assert main([*base, "--plant-set", "mass_EE2=0.45", "--feedforward-only"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["plant"] == {"model": "sensors2018", "mass_EE2": 0.45}
    assert main([*base, "--feedforward-only"]) == 0
    matched = json.loads(capsys.readouterr().out)
    assert "plant" not in matched
    # the heavier plant starts away from the reference, the matched one at it
    assert out["max_error_m"] > 10 * matched["max_error_m"]
    for bad in ("mass=1", "EA_B=soft", "kA"):
        assert main([*base, "--plant-set", bad]) == 2
        cap = capsys.readouterr()
        err = cap.out + cap.err  # with --json the refusal is a JSON line
        assert "--plant-set" in err and "InvalidInputError" in err


def test_control_one_of_two_actuators(capsys) -> None:
    base = ["control", "two_actuators", "--actuator", "left", "--lE-from", "0.14", "--lE-to",
            "0.14", "--speed", "0", "--hold", "0.04", "--dt", "0.04", "--quiet"]
    assert main([*base, "--others-lE", "right=0.15", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["violations"]["ee1"] == 0
    for extra, word in (([], "hold"), (["--others-lE", "right"], "--others-lE")):
        assert main([*base, *extra]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "InvalidInputError" in err[0] and word in err[0], err


def test_control_refuses_a_coarse_period_and_warns_of_a_limit_cycle(capsys) -> None:
    base = ["control", "sensors2018", "--lE-from", "0.19", "--lE-to", "0.2", "--speed", "0.018",
            "--quiet", "--json"]
    assert main([*base, "--dt", "0.5"]) == 2
    cap = capsys.readouterr()
    assert "InvalidInputError" in cap.out + cap.err and "dt = 0.5" in cap.out + cap.err
    assert main([*base, "--dt", "0.05", "--hold", "1.0"]) == 0
    cap = capsys.readouterr()
    out = json.loads(cap.out)
    assert out["limit_cycle"] is True and any("limit cycle" in w for w in out["warnings"])
    assert "cdpr control: warning: limit cycle" in cap.err
