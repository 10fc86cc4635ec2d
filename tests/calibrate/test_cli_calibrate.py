"""``cdpr calibrate`` on synthetic files from independent numpy kinematics."""

from __future__ import annotations

import json

import numpy as np
from calibration_oracle import cogiro_case

import cdpr
from cdpr.calibrate import CalibrationData
from cdpr.cli import main


def test_calibrate_writes_the_model_file(capsys, tmp_path):
    _, data, truth = cogiro_case(0)
    csv = data.save_csv(tmp_path / "calib.csv")
    out = tmp_path / "calibrated.toml"
    assert main(["calibrate", "cogiro", str(csv), "--out", str(out), "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["identifiable"] and rep["poses"] == 30 and len(rep["estimates"]) == 56
    got = np.array([e["value"] for e in rep["estimates"]])
    assert np.abs(got - truth).max() < 1e-9
    lo, hi = np.array([e["ci95"] for e in rep["estimates"]]).T
    assert np.all(lo <= got) and np.all(got <= hi)
    model = cdpr.load(out)
    T = truth.reshape(8, 7)
    assert np.abs(np.array([c.anchor for c in model.cables]) - T[:, :3]).max() < 1e-9
    assert abs(rep["offsets_m"]["cable 5"] - T[4, 6]) < 1e-9
    # text output, a subset of groups, a declared noise
    assert main(["calibrate", str(out), str(csv), "--fit", "offsets", "--noise", "1e-4"]) == 0
    text = capsys.readouterr().out
    assert "offset[cable 1]" in text and "identifiable: True" in text


def test_calibrate_names_what_the_poses_cannot_determine(capsys, tmp_path):
    _, data, _ = cogiro_case(1, rotate=False)
    csv = data.save_csv(tmp_path / "calib.csv")
    out = tmp_path / "calibrated.toml"
    assert main(["calibrate", "cogiro", str(csv), "--out", str(out), "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert not rep["identifiable"] and "estimates" not in rep and not out.exists()
    assert "anchor[cable 3].x" in rep["diagnosis"]["unidentifiable"]
    assert "attachment[cable 3].x" in rep["diagnosis"]["unidentifiable"]


def test_calibrate_refuses_bad_input_in_one_line(capsys, tmp_path):
    _, data, _ = cogiro_case(2, n=10)
    lengths = np.array(data.lengths)
    bad = tmp_path / "bad.csv"
    CalibrationData(data.poses, lengths, data.cables).save_csv(bad)
    bad.write_text(bad.read_text().replace(f"{lengths[3, 2]:.17g}", "nan"))
    assert main(["calibrate", "cogiro", str(bad), "--json"]) == 2
    err = json.loads(capsys.readouterr().out)
    assert err["error"] == "DataFileError" and "row 3 column 'cable 3'" in err["message"]
    good = CalibrationData(data.poses, lengths, data.cables).save_csv(tmp_path / "good.csv")
    assert main(["calibrate", "cogiro", str(good), "--fit", "anchors,winches"]) == 2
    assert "InvalidInputError" in capsys.readouterr().err
    assert main(["calibrate", "cogiro", str(good), "--out", str(tmp_path / "x.txt")]) == 2
    assert "--out" in capsys.readouterr().err
    few = CalibrationData(data.poses[:5], lengths[:5], data.cables).save_csv(tmp_path / "f.csv")
    assert main(["calibrate", "cogiro", str(few)]) == 2
    assert "more than 7 poses" in capsys.readouterr().err
