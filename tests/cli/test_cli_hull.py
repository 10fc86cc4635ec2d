"""``cdpr hull``: the JSON and the NPZ describe one hull whose vertices are wrench-feasible and whose
points one bracket further out are not, by one HiGHS LP per point (independent of the hull's
batched criteria); the volume is recomputed from the saved triangles by the divergence theorem.
"""

import json

import numpy as np
import pytest

from cdpr import Pose, load_example
from cdpr.cli import main
from cdpr.kinematics import gravity_wrench, robot_kinematics


def _lp_margin(robot, position, rotation):
    """Largest tau with lo + tau <= t <= hi - tau and W t + w = 0 (HiGHS) [N], -inf if none."""
    from scipy.optimize import linprog

    pose = Pose(position, rotation)
    W = robot_kinematics(robot, pose).W
    w = gravity_wrench(robot.platform.mass, robot.platform.center_of_mass, pose, robot.gravity)
    m = robot.m
    lo = np.array([c.tension_min for c in robot.cables])
    hi = np.array([c.tension_max for c in robot.cables])
    c = np.zeros(m + 1)
    c[-1] = -1.0
    A_ub = np.block([[-np.eye(m), np.ones((m, 1))], [np.eye(m), np.ones((m, 1))]])
    res = linprog(c, A_ub=A_ub, b_ub=np.concatenate([-lo, hi]), A_eq=np.hstack([W, np.zeros((6, 1))]),
                  b_eq=-w, bounds=[(None, None)] * (m + 1), method="highs")
    return res.x[-1] if res.status == 0 else -np.inf


def test_hull_json_npz_and_lp_oracle(tmp_path, capsys):
    robot = load_example("cogiro")
    out = tmp_path / "hull.npz"
    tol = 0.02
    assert main(["hull", "cogiro", "--centre", "0", "0", "2", "--directions", "18", "--tol",
                 str(tol), "--length", "5", "--out", str(out), "--json"]) == 0
    js = json.loads(capsys.readouterr().out)
    assert js["vertices"] == 18 and js["faces"] == 32 and js["criteria"] == ["wrench-feasible"]
    h = np.load(out)
    V, F = h["vertices"], h["faces"]
    assert V.shape == (18, 3)
    # divergence theorem about the origin (not the hull's fan about its centre)
    vol = np.einsum("fi,fi->f", V[F[:, 0]], np.cross(V[F[:, 1]], V[F[:, 2]])).sum() / 6.0
    assert js["volume_m3"] == pytest.approx(vol, rel=1e-12) and vol > 0
    R = robot.pose.rotation
    for v, d, clipped in zip(V, h["directions"], h["clipped"], strict=True):
        assert _lp_margin(robot, v, R) >= -1e-6
        if not clipped:
            assert _lp_margin(robot, v + tol * d, R) < 0
    assert js["clipped"] == int(h["clipped"].sum()) and js["clipped"] < 18


def test_hull_errors_are_one_line(capsys):
    assert main(["hull", "cogiro", "--centre", "0", "0", "40", "--directions", "6"]) == 2
    assert "centre" in capsys.readouterr().err
    assert main(["hull", "cogiro", "--centre", "0", "0", "2", "--directions", "0"]) == 2
    assert "--directions" in capsys.readouterr().err
    assert main(["hull", "eight_cable", "--centre", "0.45", "0.53", "0.3"]) == 2
    assert "--lE" in capsys.readouterr().err
    assert main(["hull", "cogiro", "--centre", "0", "0", "2", "--out", "hull.txt"]) == 2
    assert "--out" in capsys.readouterr().err


def test_hull_with_an_actuator_and_two_criteria(capsys):
    assert main(["hull", "eight_cable", "--centre", "0.4475", "0.526", "0.3", "--lE", "0.15",
                 "--directions", "6", "--tol", "0.02", "--criterion", "wrench", "--criterion",
                 "closure", "--json"]) == 0
    js = json.loads(capsys.readouterr().out)
    assert js["criteria"] == ["wrench-feasible", "wrench-closure"] and js["vertices"] == 6
    assert sum(js["decided_by"].values()) + js["clipped"] == 6
