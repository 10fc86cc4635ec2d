"""Messages of the command line (issue 23.4): each case names what is wrong and what to do."""

from __future__ import annotations

import dataclasses
import json

import numpy as np

import cdpr
from cdpr.cli import main
from cdpr.io.schema import reference_markdown


def test_help_model_file_prints_the_reference(capsys):
    assert main(["help", "model-file"]) == 0
    out = capsys.readouterr().out
    assert out.rstrip("\n") == reference_markdown().rstrip("\n")
    assert main(["help"]) == 0
    assert "model-file" in capsys.readouterr().out
    assert main(["help", "nope"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "topic = 'nope'" in err[0] and "model-file" in err[0]


def test_missing_key_error_names_a_page_a_wheel_user_can_follow(tmp_path, capsys):
    text = cdpr.io.model_file.dumps(cdpr.load_example("sensors2018"))
    lines = [x for x in text.splitlines() if not x.startswith("kA ")]
    assert len(lines) == len(text.splitlines()) - 1
    path = tmp_path / "no_kA.toml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    assert main(["show", str(path)]) == 2
    err = capsys.readouterr().err
    assert "kA" in err and "cdpr help model-file" in err
    assert "https://github.com/cdpr-dev/cdpr/blob/main/docs/model-file.md" in err


def test_solve_on_a_model_without_actuator_says_so_and_what_to_use(capsys):
    assert main(["solve", "cogiro", "--lB0", "0.65"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert "has none" in err[0] and "cdpr tensions" in err[0] and "cdpr workspace" in err[0]
    assert "among []" not in err[0]
    try:
        cdpr.load_example("cogiro").actuator()
    except cdpr.InvalidInputError as e:
        assert "'cogiro' has none" in str(e)
    else:  # pragma: no cover
        raise AssertionError("no error")


def test_a_python_warning_is_one_clean_line(tmp_path, capfd):
    argv = ["workspace", "eight_cable", "--slice", "z=9", "--step", "0.05", "--lE", "0.2",
            "--out", str(tmp_path), "--quiet"]
    assert main(argv) == 0
    err = capfd.readouterr().err.strip().splitlines()
    assert err and all(line.startswith("cdpr workspace: warning: ") for line in err), err
    assert "bounding box along z" in err[0]
    assert not any("UserWarning" in line or "compute_map(" in line for line in err)


def test_workspace_has_one_spelling_of_quiet(tmp_path, capsys):
    try:
        main(["workspace", "--help"])
    except SystemExit:
        pass
    out = capsys.readouterr().out
    assert "--quiet" in out and "--no-progress" not in out
    argv = ["workspace", "cogiro", "--slice", "z=2", "--step", "0.5", "--out", str(tmp_path),
            "--json"]
    assert main([*argv, "--no-progress"]) == 0  # the deprecated alias still parses
    assert json.loads(capsys.readouterr().out)["poses"] > 0


def _rank_numpy(robot: cdpr.Robot) -> int:
    """Rank of W = [u; p x u] (eq. 3) at the nominal pose, written from the equations."""
    pose = robot.pose
    cols = []
    for c in robot.cables:
        b = pose.position + pose.rotation @ c.attachment
        u = (c.anchor - b) / np.linalg.norm(c.anchor - b)
        cols.append(np.r_[u, np.cross(b - pose.position, u)])
    for a in robot.actuators:
        A = pose.position + pose.rotation @ a.A
        u = (a.B - A) / np.linalg.norm(a.B - A)
        cols.append(np.r_[u, np.cross(A - pose.position, u)])
    s = np.linalg.svd(np.array(cols).T, compute_uv=False)
    return int(np.sum(s > 1e-9 * s[0]))


def test_show_reports_the_structure_rank_against_the_motion_pattern(capsys):
    for name in ("eight_cable", "cogiro"):
        assert main(["show", name, "--json"]) == 0
        rank = json.loads(capsys.readouterr().out)["structure_rank"]
        assert rank["n"] == 6 and rank["reachable"] is True
        assert rank["rank"][0] == _rank_numpy(cdpr.load_example(name)) == 6
    assert main(["show", "sensors2018", "--json"]) == 0  # EE1 fixed: nothing to reach
    assert json.loads(capsys.readouterr().out)["structure_rank"]["reachable"] is None


def test_show_warns_when_the_pattern_can_never_be_reached(tmp_path, capsys):
    cogiro = cdpr.load_example("cogiro")
    point = np.zeros(3)  # every cable on one point of EE1: no moment about it, rank 3 < 6
    cables = tuple(dataclasses.replace(c, attachment=point) for c in cogiro.cables)
    bad = dataclasses.replace(cogiro, cables=cables, name="one_point")
    assert _rank_numpy(bad) == 3
    path = tmp_path / "one_point.toml"
    cdpr.save(bad, path)
    assert main(["show", str(path), "--json"]) == 0
    cap = capsys.readouterr()
    rank = json.loads(cap.out)["structure_rank"]
    assert rank["reachable"] is False and max(rank["rank"]) == 3
    assert "cdpr show: warning: the structure matrix has rank 3 < n = 6" in cap.err


def test_inverse_solve_prints_no_casadi_nan_lines(tmp_path, capfd):
    wide = cdpr.load_example("sensors2018").replace_actuator(spring_range=(0.0, 0.25))
    path = tmp_path / "wide.toml"
    cdpr.save(wide, path)
    assert main(["solve", str(path), "--lE", "0.13", "--json"]) == 0
    cap = capfd.readouterr()
    assert json.loads(cap.out)["valid"] is True
    assert "NaN detected" not in cap.out + cap.err
