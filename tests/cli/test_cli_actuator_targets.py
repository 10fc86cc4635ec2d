"""``cdpr workspace --lE``: one value for every actuator, or NAME=LE per actuator."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cdpr.cli import main
from cdpr.io import load_example
from cdpr.workspace import PoseGrid, WorkspaceMap, compute_map

ROBOT = load_example("two_actuators")


@pytest.mark.parametrize("lE", [{"left": 0.15, "right": 0.2}, 0.18])
def test_named_lE_gives_the_map_of_the_api(lE, tmp_path, capsys) -> None:
    argv = ["--lE", str(lE)] if not isinstance(lE, dict) else [
        x for k, v in lE.items() for x in ("--lE", f"{k}={v}")]
    code = main(["workspace", "two_actuators", "--slice", "z=0.6", "--step", "0.1", *argv,
                 "--out", str(tmp_path), "--quiet", "--json"])
    assert code == 0
    json.loads(capsys.readouterr().out)
    cli = WorkspaceMap.load(tmp_path / "workspace.npz")
    api = compute_map(ROBOT, PoseGrid.slice(ROBOT, "z", 0.6, 0.1), lE=lE, progress=False)
    np.testing.assert_array_equal(cli.feasible, api.feasible)
    np.testing.assert_array_equal(np.isnan(cli.margin), np.isnan(api.margin))


def test_named_lE_changes_the_answer(tmp_path, capsys) -> None:
    maps = []
    for i, lE in enumerate((("left=0.12", "right=0.22"), ("left=0.22", "right=0.12"))):
        out = tmp_path / str(i)
        assert main(["workspace", "two_actuators", "--slice", "z=0.6", "--step", "0.1",
                     "--lE", lE[0], "--lE", lE[1], "--out", str(out), "--quiet",
                     "--json"]) == 0
        maps.append(WorkspaceMap.load(out / "workspace.npz"))
    capsys.readouterr()
    assert not np.array_equal(np.nan_to_num(maps[0].margin), np.nan_to_num(maps[1].margin))


@pytest.mark.parametrize("argv, word", [
    (["--lE", "left=x"], "--lE = 'left=x'"),
    (["--lE", "0.2", "--lE", "right=0.1"], "--lE"),
    (["--lE", "nan"], "--lE = 'nan'"),
    (["--lE", "=0.2"], "--lE = '=0.2'"),
])
def test_bad_lE_is_one_typed_line(argv, word, capsys) -> None:
    code = main(["workspace", "two_actuators", "--slice", "z=0.6", "--step", "0.1", *argv,
                 "--quiet"])
    assert code == 2
    err = capsys.readouterr().err
    assert "InvalidInputError" in err and word in err
