"""``cdpr identify`` on synthetic experiment files: fitted model file, report, typed errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cdpr import load, load_example
from cdpr.cli import main
from cdpr.identify.synthetic import measure, paper_sweep, simulate
from cdpr.sensors.encoder import Sensors


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("runs")
    true = load_example("sensors2018_prototype").replace_actuator(EA_B=900.0, kA=61.0)
    paths = []
    for i, direction in enumerate(("up", "down")):
        e = measure(simulate(true, paper_sweep(direction)[::3]), Sensors.prototype(), i,
                    name=direction)
        paths.append(e.save_csv(d / f"{direction}.csv") if i == 0 else e.save_npz(d / "down.npz"))
    return paths


def test_identify_writes_model_report_and_plot(capsys, tmp_path, runs):
    out_model, report, plot = tmp_path / "fit.toml", tmp_path / "r.json", tmp_path / "r.png"
    code = main(["identify", "sensors2018_prototype", *map(str, runs), "--fit", "EA_B,kA",
                 "--out", str(out_model), "--report", str(report), "--plot", str(plot), "--json"])
    data = json.loads(capsys.readouterr().out)
    assert code == 0 and data["identifiable"]
    est = {e["name"]: e for e in data["estimates"]}
    for name, want in (("EA_B", 900.0), ("kA", 61.0)):
        lo, hi = est[name]["ci95"]
        assert lo - 2 * est[name]["se"] <= want <= hi + 2 * est[name]["se"]
    fitted = load(out_model).actuator()
    assert fitted.EA_B == pytest.approx(est["EA_B"]["value"])
    assert fitted.kA == pytest.approx(est["kA"]["value"])
    assert json.loads(report.read_text())["estimates"] == data["estimates"]
    assert plot.is_file()
    assert set(data["deviation_tables_m"]) == {str(runs[0]), str(runs[1])}
    assert np.shape(data["correlation"]) == (2, 2)


def test_identify_names_what_cannot_be_separated(capsys, runs):
    code = main(["identify", "sensors2018_prototype", str(runs[0]), "--fit", "kA,lA0,F_enc",
                 "--json"])
    data = json.loads(capsys.readouterr().out)
    assert code == 0
    assert data["identifiable"] is False
    assert {"lA0", "F_enc"} <= set(data["diagnosis"]["unidentifiable"])
    assert "estimates" not in data


def test_identify_bad_file_is_a_typed_error(capsys, tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("time [s],lB0 [m],lA [m]\n0,0.63,0.09\n0.1,0.631,nan\n")
    code = main(["identify", "sensors2018_prototype", str(bad), "--fit", "kA", "--json"])
    data = json.loads(capsys.readouterr().out)
    assert code == 2 and data["error"] == "DataFileError"
    assert "row 1" in data["message"] and "lA [m]" in data["message"]


@pytest.mark.parametrize("case", ["one_row", "millimetres", "bom"])
def test_identify_refuses_bad_data_in_one_line(capsys, tmp_path, runs, case):
    lines = runs[0].read_text(encoding="utf-8").splitlines()
    head = next(i for i, ln in enumerate(lines) if ln.startswith("time"))
    f = tmp_path / f"{case}.csv"
    if case == "one_row":
        f.write_text("\n".join(lines[:head + 2]) + "\n", encoding="utf-8")
    elif case == "millimetres":
        cols = lines[head].split(",")
        k = cols.index("lA [m]")
        rows = [",".join(f"{float(v) * 1000!r}" if j == k else v
                         for j, v in enumerate(r.split(","))) for r in lines[head + 1:]]
        f.write_text("\n".join([*lines[:head + 1], *rows]) + "\n", encoding="utf-8")
    else:  # a spreadsheet's byte-order mark: read as the file without it
        f.write_bytes(b"\xef\xbb\xbf" + runs[0].read_bytes())
    code = main(["identify", "sensors2018_prototype", str(f), "--fit", "EA_B,kA"])
    err = capsys.readouterr().err
    if case == "bom":
        assert code == 0 and err == ""
        return
    assert code == 2 and err.count("\n") == 1 and err.startswith("cdpr identify: DataFileError")
    assert str(f) in err
    assert ("distinct samples" if case == "one_row" else "millimetres") in err
