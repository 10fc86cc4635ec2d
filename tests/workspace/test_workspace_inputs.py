"""Workspace maps: reason codes, cable names in reasons, bad inputs and CLI errors (issues 10-12)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from cdpr import InvalidInputError, load_example
from cdpr.actuator import VALIDITY_FLAGS
from cdpr.cli import main
from cdpr.io import robot_from_dict, robot_to_dict
from cdpr.workspace import REASONS, PoseGrid, Reason, compute_map
from cdpr.workspace.grid import outside_frame


def test_reason_enum_indexes_the_texts():
    assert [int(r) for r in Reason] == list(range(len(REASONS)))
    assert REASONS[Reason.FEASIBLE] == "feasible"
    assert "lower bound" in REASONS[Reason.LOWER_BOUND]
    assert "upper bound" in REASONS[Reason.UPPER_BOUND]
    # one actuator reason per validity flag: in order after ROD_UPWARDS, rod_balance appended last
    assert Reason.EQ_29 - Reason.ACTUATOR_NOT_CONVERGED + 1 == len(VALIDITY_FLAGS) - 1
    assert VALIDITY_FLAGS[-1] == "rod_balance" and "rod" in REASONS[Reason.ROD_BALANCE]
    assert not any("limit_cable" in text for text in REASONS)


def test_reasons_by_cable_name_the_cable():
    robot = load_example("cogiro")
    grid = PoseGrid.slice(robot, "z", 2.0, 1.0)
    wmap = compute_map(robot, grid)
    counts = wmap.reason_counts(by_cable=True)
    assert sum(counts.values()) == grid.size
    names = [c.name for c in robot.cables]
    bound = np.isin(wmap.reason, (Reason.LOWER_BOUND, Reason.UPPER_BOUND))
    assert bound.any()
    for j in np.unique(wmap.limit_cable[bound]):
        n_j = int(np.sum(bound & (wmap.limit_cable == j)))
        keys = [k for k in counts if f"cable {j} {names[j]!r}" in k]
        assert keys and sum(counts[k] for k in keys) == n_j
    assert wmap.summary()["reasons"] == counts


def test_robot_without_ordinary_cables_is_a_typed_error():
    d = robot_to_dict(load_example("eight_cable"))
    d["cables"] = []
    robot = robot_from_dict(d)
    grid = PoseGrid(0.3, 0.4, 0.6, np.eye(3))
    with pytest.raises(InvalidInputError, match="ordinary cables"):
        compute_map(robot, grid, lE=0.2)


def test_grid_outside_the_frame_warns():
    robot = load_example("eight_cable")
    with pytest.warns(UserWarning, match="outside the frame"):
        compute_map(robot, PoseGrid([5.0, 6.0], 0.4, 0.6, np.eye(3)), lE=0.2)
    # inside: no warning; a suspended robot's grid below its anchors is inside
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        compute_map(robot, PoseGrid.slice(robot, "z", 0.6, 0.2), lE=0.2)
        cog = load_example("cogiro")
        compute_map(cog, PoseGrid.slice(cog, "z", 2.0, 2.0))
    assert outside_frame(load_example("cogiro"), 0.0, 0.0, 9.0)  # above the anchors
    assert not outside_frame(load_example("cogiro"), 0.0, 0.0, 1.0)


@pytest.mark.parametrize("spec", ["processes:0", "processes:abc", "threads:-1", "cluster",
                                  "dask://127.0.0.1:1"])
def test_bad_executor_is_one_line_exit_2(capsys, tmp_path, spec):
    code = main(["workspace", "eight_cable", "--slice", "z=0.6", "--step", "0.2", "--lE", "0.2",
                 "--out", str(tmp_path / "ws"), "--executor", spec])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert err[-1].startswith("cdpr workspace: InvalidInputError: --executor")
    assert not any("Traceback" in line for line in err)


def test_cli_tensions_reports_a_margin_for_two_redundancies(capsys):
    import json

    code = main(["tensions", "cogiro", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    assert out["margin_N"] is not None and np.isfinite(out["margin_N"]) and out["margin_N"] > 0
    t = np.array([c["tension_N"] for c in out["cables"]])
    lo = np.array([c["tension_bounds_N"][0] for c in out["cables"]])
    hi = np.array([c["tension_bounds_N"][1] for c in out["cables"]])
    # the margin is the best uniform clearance: at least the QP answer's own clearance
    assert out["margin_N"] >= np.min(np.minimum(t - lo, hi - t)) - 1e-9


def test_cli_tensions_pose_outside_the_frame_warns(capsys):
    # the CLI turns every Python warning into one stderr line "cdpr CMD: warning: ..."
    main(["tensions", "eight_cable", "--lE", "0.2", "--pose", "5", "0", "0.6", "0", "0", "0"])
    err = capsys.readouterr().err
    assert "cdpr tensions: warning:" in err and "outside the frame" in err

