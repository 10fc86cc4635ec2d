"""``cdpr import`` of CASPR's passive springs: modelled by default (the file's K and l0, read here
with ElementTree independently of the importer), refused with ``--passive-springs refuse`` (the
flag named), or omitted with ``--passive-springs omit``; the cables kept are the file's active
ones."""

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from cdpr import load
from cdpr.cli import main

CASPR = Path(__file__).parents[1] / "interop" / "data" / "caspr"
BODIES = CASPR / "Passive_springs_planar_bodies.xml"
CABLES = CASPR / "Passive_springs_planar_cables.xml"


def _file_cables():
    """(active, passive) cable names of the file's default cable set, straight from the XML."""
    root = ET.parse(CABLES).getroot()
    default = root.get("default_cable_set")
    sets = {s.get("id"): s for s in root.findall("cable_set")}
    elements = list(sets[default] if default in sets else root.findall("cable_set")[0])
    passive = [e.get("name") for e in elements if e.tag == "cable_passive_linear_spring"]
    return [e.get("name") for e in elements if e.get("name") not in passive], passive


def test_passive_springs_refused_naming_the_flag(capsys):
    assert main(["import", str(BODIES), "--cables", str(CABLES), "--EA", "100",
                 "--passive-springs", "refuse"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in err[0]
    assert err[0].startswith("cdpr import: ModelFileError: ")
    assert "cable_passive_linear_spring" in err[0] and "--passive-springs model" in err[0]


def test_passive_springs_modelled_by_default(capsys, tmp_path):
    active, passive = _file_cables()
    out = tmp_path / "springs.toml"
    assert main(["import", str(BODIES), "--cables", str(CABLES), "--EA", "100",
                 "--out", str(out), "--json"]) == 0
    js = json.loads(capsys.readouterr().out)
    assert js["cables"] == active and js["springs"] == passive and js["m"] == 4
    robot = load(out)
    root = ET.parse(CABLES).getroot()
    sets = {s.get("id"): s for s in root.findall("cable_set")}
    rows = [e for e in sets[root.get("default_cable_set")]
            if e.tag == "cable_passive_linear_spring"]
    assert [s.name for s in robot.springs] == passive
    for s, e in zip(robot.springs, rows, strict=True):
        assert s.stiffness == float(e.find("properties/K").text)
        assert s.rest_length == float(e.find("properties/l0").text)
        assert f"passive spring {s.name!r} modelled" in robot.source
    # cdpr show lists each spring with its length and force K (l - l0) at the pose
    assert main(["show", str(out), "--json"]) == 0
    shown = json.loads(capsys.readouterr().out)["springs"]
    for s, row in zip(robot.springs, shown, strict=True):
        length = np.linalg.norm(s.anchor - robot.pose.position - robot.pose.rotation @ s.attachment)
        assert row["name"] == s.name and abs(row["length_m"] - length) < 1e-12
        assert abs(row["force_N"] - s.stiffness * (length - s.rest_length)) < 1e-12


def test_passive_springs_omitted_on_request(capsys, tmp_path):
    active, passive = _file_cables()
    assert len(active) == 4 and len(passive) == 4
    out = tmp_path / "springs.toml"
    assert main(["import", str(BODIES), "--cables", str(CABLES), "--EA", "100",
                 "--passive-springs", "omit", "--out", str(out), "--json"]) == 0
    captured = capsys.readouterr()
    js = json.loads(captured.out)
    assert js["cables"] == active and js["m"] == 4
    for name in passive:  # each spring is warned about and recorded in the model's source
        assert f"passive spring {name!r} omitted" in captured.err
        assert f"passive spring {name!r} omitted" in js["source"]
    robot = load(out)
    assert [c.name for c in robot.cables] == active and robot.motion_pattern == "1R2T"
    assert np.all([c.EA == 100.0 for c in robot.cables])


def test_passive_springs_flag_takes_only_model_omit_or_refuse(capsys):
    with pytest.raises(SystemExit) as info:
        main(["import", str(BODIES), "--cables", str(CABLES), "--passive-springs", "keep"])
    assert info.value.code == 2
    assert "--passive-springs" in capsys.readouterr().err
