"""The cdpr command line: show, ik, export, examples, --json, and error exit codes."""

import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from cdpr import example_names, load, load_example
from cdpr.cli import main


def run_json(capsys, argv):
    code = main([*argv, "--json"])
    out = capsys.readouterr().out
    assert code == 0, out
    return json.loads(out)


def test_examples_text(capsys):
    assert main(["examples"]) == 0
    out = capsys.readouterr().out
    for name in example_names():
        assert name in out


def test_examples_json(capsys):
    data = run_json(capsys, ["examples"])
    assert set(data) == set(example_names())
    assert data["cogiro"] == load_example("cogiro").description


def test_show_text(capsys):
    assert main(["show", "eight_cable"]) == 0
    out = capsys.readouterr().out
    assert "eight_cable" in out
    assert "redundancy: 2" in out
    assert "top_x0y0" in out


def test_show_json(capsys):
    data = run_json(capsys, ["show", "eight_cable"])
    assert data["m"] == 8
    assert data["n"] == 6
    assert data["redundancy"] == 2
    assert len(data["cables"]) == 7
    assert len(data["actuators"]) == 1
    np.testing.assert_allclose(data["actuators"][0]["B_m"], [0.023, 0.953, 0.902])
    # cable 0 joins (0, 0, 1) to O' + b = (0.355 - 0.08, 0.447 - 0.08, 0.622)
    expected = np.linalg.norm(np.array([0.0, 0.0, 1.0]) - [0.275, 0.367, 0.622])
    assert data["cables"][0]["length_m"] == pytest.approx(expected, abs=1e-12)


def test_show_sensors2018_json(capsys):
    data = run_json(capsys, ["show", "sensors2018"])
    act = data["actuators"][0]
    np.testing.assert_allclose(act["A_F_m"], [0.310, 0.377, 0.575], atol=1e-12)
    np.testing.assert_allclose(act["E_F_m"], [0.355, 0.417, 0.592], atol=1e-12)
    expected = np.linalg.norm(np.array([0.023, 0.953, 0.902]) - [0.310, 0.377, 0.575])
    assert act["distance_BA_m"] == pytest.approx(expected, abs=1e-12)


def test_ik_json_against_independent_computation(capsys):
    pose = [2.0, 1.0, 0.2, 0.1, -0.05, 0.3]
    data = run_json(capsys, ["ik", "cogiro", "--pose", *map(str, pose)])
    robot = load_example("cogiro")
    R = Rotation.from_euler("XYZ", pose[3:]).as_matrix()
    x = np.array(pose[:3])
    np.testing.assert_allclose(data["pose"]["position_m"], x)
    np.testing.assert_allclose(data["pose"]["euler_rad"], pose[3:], atol=1e-12)
    assert [c["name"] for c in data["cables"]] == [c.name for c in robot.cables]
    for row, cab in zip(data["cables"], robot.cables, strict=True):
        v = cab.anchor - x - R @ cab.attachment
        assert row["length_m"] == pytest.approx(np.linalg.norm(v), abs=1e-12)
        np.testing.assert_allclose(row["unit_vector"], v / np.linalg.norm(v), atol=1e-12)


def test_ik_text(capsys):
    assert main(["ik", "eight_cable", "--pose", "0.36", "0.45", "0.6", "0", "0", "0"]) == 0
    out = capsys.readouterr().out
    assert "bottom_x1y1" in out


def test_ik_requires_pose(capsys):
    with pytest.raises(SystemExit) as info:
        main(["ik", "eight_cable"])
    assert info.value.code == 2
    assert "--pose" in capsys.readouterr().err


def test_export_then_load(capsys, tmp_path):
    path = tmp_path / "cogiro.toml"
    assert main(["export", "cogiro", str(path)]) == 0
    capsys.readouterr()
    assert load(path) == load_example("cogiro")
    # the exported file is itself a valid MODEL argument
    data = run_json(capsys, ["show", str(path)])
    assert data["name"] == "cogiro"
    assert data["m"] == 8


def test_export_json(capsys, tmp_path):
    path = tmp_path / "e.toml"
    data = run_json(capsys, ["export", "eight_cable", str(path)])
    assert data == {"example": "eight_cable", "path": str(path)}
    assert load(path) == load_example("eight_cable")


def test_unknown_model_exits_2_with_message(capsys):
    assert main(["show", "no_such_model"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert "no_such_model" in captured.err
    assert "InvalidInputError" in captured.err
    assert "eight_cable" in captured.err  # lists what exists


def test_unknown_model_json_error(capsys):
    assert main(["ik", "no_such_model", "--pose", "0", "0", "0", "0", "0", "0", "--json"]) == 2
    data = json.loads(capsys.readouterr().out)
    assert data["error"] == "InvalidInputError"
    assert "no_such_model" in data["message"]


def test_invalid_model_file_exits_2(capsys, tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('name = "bad"\n[platform]\nmass = -1.0\nposition = [0.0, 0.0, 0.0]\n')
    assert main(["show", str(path)]) == 2
    err = capsys.readouterr().err
    assert "ModelFileError" in err
    assert "platform.mass" in err


def test_export_unknown_example_exits_2(capsys, tmp_path):
    assert main(["export", "no_such_model", str(tmp_path / "x.toml")]) == 2
    assert "no_such_model" in capsys.readouterr().err
    assert not (tmp_path / "x.toml").exists()
