"""The outside baselines of benchmarks/baselines compute what cdpr computes.

The baselines are written from docs/model.md without importing cdpr (numpy, CasADi, qpsolvers);
here each one's answers are compared with cdpr's on the same inputs, so that a benchmark's ratio
compares two ways of computing the same numbers. Cheap: a few poses and samples each.
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

from cdpr import Pose, load_example, robot_kinematics
from cdpr.actuator import ActuatorSolver
from cdpr.statics import external_wrench
from cdpr.tensions import distribute, distribute_batch, feasible_segment
from cdpr.workspace import PoseGrid, compute_map

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from baselines import actuator as act
from baselines import tensions as ten
from baselines.common import actuator_params, cable_params, pose_vector

#: compile the baselines' C where a compiler exists (the interpreted Functions give the same answers)
COMPILED = shutil.which("cc") is not None

TOL = {
    "state": 1e-9,  # [m, N] two rootfinders at 1e-12 on the same equations
    "tension": 1e-8,  # [N] two closed forms of the same segment
    "lambda": 1e-8,  # [N] ends of the segment
}


@pytest.fixture(scope="module")
def sensors():
    return load_example("sensors2018")


def test_actuator_baseline_predict_and_estimate_equal_cdpr(sensors):
    a = sensors.actuators[0]
    params = actuator_params(a, sensors.gravity)
    pose = pose_vector(sensors.pose.position, sensors.pose.rotation)
    solver = ActuatorSolver(sensors)
    lB0 = np.linspace(0.62, 0.70, 9)
    pred = act.warm_ramp(params, pose, lB0, compiled=COMPILED)
    ref = solver.trajectory(lB0)
    assert np.all(ref.converged) and pred["residual"].max() < 1e-9
    for k, name in ((3, "lE"), (4, "tension_B"), (5, "tension_D"), (6, "lA")):
        np.testing.assert_allclose(pred["x"][:, k], np.asarray(getattr(ref, name)), rtol=0,
                                   atol=TOL["state"], err_msg=name)
    np.testing.assert_allclose(pred["x"][:, :3], np.asarray(ref.C), rtol=0, atol=TOL["state"])
    lA = np.asarray(ref.lA) + 1e-4  # a reading off the predicted one: estimate's own answer
    est = act.warm_ramp(params, pose, lB0, lA=lA, compiled=COMPILED)
    for k, (x, y) in enumerate(zip(lB0, lA, strict=True)):
        e = solver.estimate(float(x), float(y))
        np.testing.assert_allclose(est["x"][k, [3, 4, 5]], [e.lE, e.tension_B, e.tension_D],
                                   rtol=0, atol=TOL["state"])
    assert est["residual"].max() < 1e-9


def test_actuator_baseline_consistent_reading_equals_cdpr(sensors):
    # the checked estimate ramp's consistent reading is cdpr's lA_consistent, on readings off the
    # model by up to a few sensor counts (verdicts both ways) and on the exact ones
    params = actuator_params(sensors.actuators[0], sensors.gravity)
    pose = pose_vector(sensors.pose.position, sensors.pose.rotation)
    solver = ActuatorSolver(sensors)
    lB0 = np.linspace(0.62, 0.70, 9)
    exact = np.asarray(solver.trajectory(lB0).lA)
    off = exact + np.random.default_rng(3).normal(0.0, 8e-4, lB0.shape)
    for lA in (exact, off):
        base = act.warm_ramp_checked(params, pose, lB0, lA, compiled=COMPILED)
        assert base["consistent_residual"].max() < 1e-9
        ours = [solver.estimate(float(x), float(y), strict=False) for x, y in zip(lB0, lA,
                                                                                  strict=True)]
        np.testing.assert_allclose(base["lA_consistent"], [float(e.lA_consistent) for e in ours],
                                   rtol=0, atol=TOL["state"])
        if lA is exact:  # (off the model, the estimate's system has other roots a warm chain
            # may follow: its estimates are compared in the test above)
            np.testing.assert_allclose(base["x"][:, 3], [float(e.lE) for e in ours], rtol=0,
                                       atol=TOL["state"])
    sigma = solver.sensor_sigma * solver.n_sigma
    flagged = np.abs(off - base["lA_consistent"]) > sigma
    assert flagged.any() and not flagged.all()  # both verdicts occur: the check is exercised
    assert [not bool(e.valid) for e in ours] == flagged.tolist()


def _eight_cable_problems(n: int, seed: int = 0):
    """W (n, 6, 8): eight_cable's 7 cables at random poses plus a spring column, w, tau."""
    robot = load_example("eight_cable")
    rng = np.random.default_rng(seed)
    W, w, tau = [], [], []
    for _ in range(n):
        pose = Pose.from_euler(robot.pose.position + rng.uniform(-0.05, 0.05, 3),
                               rng.uniform(-0.1, 0.1, 3))
        Wc = robot_kinematics(robot, pose).W
        u = rng.normal(size=3)
        u /= np.linalg.norm(u)
        col = np.concatenate([u, np.cross(rng.uniform(-0.05, 0.05, 3), u)])
        W.append(np.column_stack([Wc, col]))
        w.append(np.concatenate([[0, 0, -9.81 * rng.uniform(0.2, 2.0)], rng.uniform(-0.1, 0.1, 3)]))
        tau.append([rng.uniform(2.0, 10.0)])
    lo = np.array([c.tension_min for c in robot.cables])
    hi = np.array([c.tension_max for c in robot.cables])
    return np.array(W), np.array(w), np.array(tau), lo, hi


def test_tension_baselines_equal_cdpr_segment_and_distribute():
    W, w, tau, lo, hi = _eight_cable_problems(24)
    # the fixed column gets bounds no cable margin can reach, so cdpr's margin is the cables' one
    span = float(np.max(hi - lo)) + 1.0
    lo8 = np.column_stack([np.broadcast_to(lo, (len(W), 7)), tau - span])
    hi8 = np.column_stack([np.broadcast_to(hi, (len(W), 7)), tau + span])
    seg = feasible_segment(W, w, lo8, hi8, ([7], tau))
    batch = distribute_batch(W, w, lo8, hi8, ([7], tau))
    for out in (ten.segment_numpy(W, w, lo, hi, [7], tau),
                ten.segment_compiled(W, w, lo, hi, [7], tau, compiled=COMPILED)):
        np.testing.assert_array_equal(out["feasible"], seg.feasible)
        assert 0 < seg.feasible.sum() < len(W), "want feasible and infeasible poses"
        np.testing.assert_allclose(out["margin"], seg.margin, rtol=0, atol=TOL["tension"])
        np.testing.assert_allclose(out["lambda_min"], seg.lambda_min, rtol=0, atol=TOL["lambda"])
        np.testing.assert_allclose(out["lambda_max"], seg.lambda_max, rtol=0, atol=TOL["lambda"])
        ok = seg.feasible
        np.testing.assert_allclose(out["t"][ok], np.asarray(batch.tensions)[ok, :7], rtol=0,
                                   atol=TOL["tension"])
    k = int(np.flatnonzero(seg.feasible)[0])
    one = distribute(W[k], w[k], lo8[k], hi8[k], {7: float(tau[k, 0])})
    np.testing.assert_allclose(ten.segment_numpy(W[k:k + 1], w[k:k + 1], lo, hi, [7], tau[k:k + 1])
                               ["t"][0], one.tensions[:7], rtol=0, atol=TOL["tension"])


@pytest.mark.parametrize("solver", ["daqp", "quadprog", "proxqp", "osqp", "clarabel"])
def test_raw_qp_baseline_equals_cdpr_distribute(solver):
    from baselines.qp import qp_raw

    from cdpr.tensions import SOLVER_OPTIONS

    opts = SOLVER_OPTIONS.get(solver, {})  # the same backend options on both sides

    cogiro = load_example("cogiro")  # 8 cables, no actuator: two free redundancies, the QP path
    rng = np.random.default_rng(1)
    P = np.array([cogiro.pose.position + rng.uniform(-0.5, 0.5, 3) for _ in range(4)])
    poses = [Pose(p, cogiro.pose.rotation) for p in P]
    W = np.array([robot_kinematics(cogiro, p).W for p in poses])
    w = external_wrench(cogiro, poses)
    lo = np.array([c.tension_min for c in cogiro.cables])
    hi = np.array([c.tension_max for c in cogiro.cables])
    raw = qp_raw(W, w, lo, hi, solver=solver, **opts)
    for k in range(len(W)):
        ref = distribute(W[k], w[k], lo, hi, solver=solver)
        assert ref.feasible
        np.testing.assert_allclose(raw["t"][k], ref.tensions, rtol=0, atol=1e-6)
    # with a fixed tension (eight_cable's spring column), QP path forced
    W8, w8, tau, lo8, hi8 = _eight_cable_problems(6, seed=2)
    span = float(np.max(hi8 - lo8)) + 1.0
    raw8 = qp_raw(W8, w8, lo8, hi8, [7], tau, solver=solver, **opts)
    n_ok = 0
    for k in range(len(W8)):
        ref = distribute(W8[k], w8[k], np.append(lo8, tau[k, 0] - span),
                         np.append(hi8, tau[k, 0] + span), {7: float(tau[k, 0])}, solver=solver,
                         exact=False)
        if ref.feasible:
            n_ok += 1
            np.testing.assert_allclose(raw8["t"][k], ref.tensions[:7], rtol=0, atol=1e-6)
    assert n_ok


def test_eight_cable_map_baselines_equal_compute_map():
    from baselines import eight_cable_map as emap

    robot = load_example("eight_cable")
    grid = PoseGrid.box(robot, 0.1)
    P = grid.poses()
    args = (P, 0.2, actuator_params(robot.actuators[0], robot.gravity), cable_params(robot.cables),
            {"mass": robot.platform.mass, "center_of_mass": robot.platform.center_of_mass})
    ref = compute_map(robot, grid, lE=0.2, progress=False)
    feasible, margin = ref.feasible.reshape(-1), ref.margin.reshape(-1)
    assert 0 < feasible.sum() < len(P)
    for out in (emap.map_numpy(*args), emap.map_compiled(*args, compiled=COMPILED)):
        np.testing.assert_array_equal(out["feasible"], feasible)
        both = np.isfinite(margin) & np.isfinite(out["margin"])
        # the baselines' warm Newton misses the actuator's root at a few edge poses that cdpr's
        # characteristic guesses reach (infeasible by a cable bound in cdpr): at most 1 %
        assert both.sum() >= 0.99 * np.isfinite(margin).sum()
        assert not (np.isfinite(out["margin"]) & ~np.isfinite(margin)).any()
        np.testing.assert_allclose(out["margin"][both], margin[both], rtol=0, atol=TOL["tension"])
        np.testing.assert_allclose(out["lB0"][both], ref.lB0_k.reshape(-1)[both], rtol=0,
                                   atol=TOL["state"])


def test_baselines_do_not_import_cdpr():
    import ast

    folder = Path(__file__).resolve().parents[1] / "benchmarks" / "baselines"
    bad = []
    for f in sorted(folder.glob("*.py")):
        for node in ast.walk(ast.parse(f.read_text())):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            bad += [f"{f.name}:{node.lineno} {n}" for n in names if n.split(".")[0] == "cdpr"]
    assert not bad, bad
