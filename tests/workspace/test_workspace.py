"""Workspace maps (cdpr.workspace.map): batched map vs a per-pose loop, chunk/executor independence,
NPZ round trip, CLI, robots without actuators (CoGiRo) and a symmetry invariant.

The per-pose reference is built independently of cdpr.statics.equilibrium: the wrench matrix from
cdpr.kinematics.robot_kinematics plus a hand-made spring column at A towards C, EE2's reaction
on the rod ``f = tD u_DC + m2 g`` at D, EE1's weight from cdpr.kinematics.gravity_wrench, the
actuator from ActuatorSolver.inverse (cold start at that pose) and the tensions from the QP
cdpr.tensions.distribute with the spring tension fixed.
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import numpy as np
import pytest

from cdpr import InvalidInputError, Pose, load_example
from cdpr.actuator import ActuatorSolver
from cdpr.cli import main
from cdpr.io import robot_from_dict, robot_to_dict
from cdpr.kinematics import gravity_wrench, robot_kinematics
from cdpr.tensions import distribute
from cdpr.workspace import REASONS, PoseGrid, WorkspaceMap, compute_map, plot_map

TOL = {
    "margin_vs_qp": 1e-6,  # [N] exact segment / LP margin vs distribute's exact diagnosis
    "same_arithmetic": 1e-12,  # [N] one pose solved in different chunks / processes
}
LE = 0.2  # target position of EE2 along the rod [m]


@pytest.fixture(scope="module")
def eight():
    return load_example("eight_cable")


@pytest.fixture(scope="module")
def small_grid(eight):
    return PoseGrid.slice(eight, "z", 0.6, 0.04)


@pytest.fixture(scope="module")
def small_map(eight, small_grid):
    return compute_map(eight, small_grid, lE=LE, chunk=10_000)


def _reference(robot, solver, P, lE):
    """Per-pose loop: (feasible, margin [N] or NaN, actuator valid)."""
    pose = Pose(P[:3], P[3:12].reshape(3, 3, order="F"))
    a = robot.actuator()
    try:
        res = solver.inverse(lE, pose=pose, strict=False)
    except Exception:  # unreachable lE, slack...: no equilibrium at this pose
        return False, np.nan, False
    if not bool(res.valid):
        return False, np.nan, False
    kin = robot_kinematics(robot, pose)
    A = pose.to_frame(a.A)
    u = (res.C - A) / np.linalg.norm(res.C - A)
    W = np.hstack([kin.W, np.r_[u, np.cross(A - pose.position, u)][:, None]])
    f = res.tension_D * (res.C - res.D) / np.linalg.norm(res.C - res.D) + a.mass_EE2 * robot.gravity
    w = gravity_wrench(robot.platform.mass, robot.platform.center_of_mass, pose, robot.gravity)
    w = w + np.r_[f, np.cross(res.D - pose.position, f)]
    tA = float(res.tension_A)
    span = max(c.tension_max - c.tension_min for c in robot.cables) + 1.0
    lo = [c.tension_min for c in robot.cables] + [tA - span]
    hi = [c.tension_max for c in robot.cables] + [tA + span]
    out = distribute(W, w, lo, hi, fixed={len(robot.cables): tA})
    return out.feasible, out.margin, True


def test_batched_map_matches_per_pose_loop(eight, small_grid, small_map):
    rng = np.random.default_rng(1)
    solver = ActuatorSolver(eight)
    flat = np.flatnonzero(np.ones(small_grid.size, bool))
    # a random sample, plus feasible poses and poses where the actuator has no valid equilibrium
    feas = np.flatnonzero(small_map.feasible.ravel())
    act = np.flatnonzero(np.isin(small_map.reason.ravel(), range(2, 9)))
    idx = np.unique(np.r_[rng.choice(flat, 30, replace=False), rng.choice(feas, 15, replace=False),
                          rng.choice(act, min(8, act.size), replace=False)])
    assert act.size > 0
    P = small_grid.poses()
    n_feasible = 0
    for i in idx:
        feasible, margin, valid = _reference(eight, solver, P[i], LE)
        assert bool(small_map.feasible.ravel()[i]) == feasible, (i, small_map.reason.ravel()[i])
        assert (small_map.reason.ravel()[i] in range(2, 9)) == (not valid)
        if valid:
            assert abs(small_map.margin.ravel()[i] - margin) <= TOL["margin_vs_qp"]
        n_feasible += feasible
    assert 0 < n_feasible < len(idx)  # the sample holds both kinds


def test_reasons_and_lE_range(eight):
    grid = PoseGrid.slice(eight, "z", 0.6, 0.06)
    wmap = compute_map(eight, grid, lE_range=(0.12, 0.25), samples=4)
    assert wmap.feasible_k.shape == (*grid.shape, 4)
    assert np.array_equal(wmap.feasible, wmap.feasible_k.any(axis=-1))
    f = wmap.feasible
    lE = np.array(wmap.settings.lE)
    assert np.all(wmap.lE_min[f] >= lE[0]) and np.all(wmap.lE_max[f] <= lE[-1])
    assert np.all(np.isnan(wmap.lE_min[~f]))
    assert np.all(wmap.reason[f] == 0) and np.all(wmap.reason[~f] > 0)
    bound = np.isin(wmap.reason, (9, 10))
    assert np.all(wmap.limit_cable[bound] >= 0) and np.all(wmap.limit_cable[~bound] == -1)
    assert set(wmap.reason_counts()) <= set(REASONS)
    # the actuator's own limits appear over the lE range (spring range at the low end)
    assert np.any(np.isin(wmap.reason_k, range(2, 9)))


def test_results_do_not_depend_on_chunk_or_executor(eight, small_grid, small_map):
    runs = [compute_map(eight, small_grid, lE=LE, chunk=37)]
    with ThreadPoolExecutor(2) as ex:
        runs.append(compute_map(eight, small_grid, lE=LE, chunk=100, executor=ex))
    with ProcessPoolExecutor(2) as ex:
        runs.append(compute_map(eight, small_grid, lE=LE, chunk=150, executor=ex, max_pending=2))
    for run in runs:
        _assert_same(run, small_map)


def _assert_same(a: WorkspaceMap, b: WorkspaceMap) -> None:
    for name in ("feasible", "reason", "limit_cable", "feasible_k", "reason_k"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    for name in ("margin", "lB0_k"):
        x, y = getattr(a, name), getattr(b, name)
        assert np.array_equal(np.isnan(x), np.isnan(y))
        assert np.nanmax(np.abs(x - y), initial=0.0) <= TOL["same_arithmetic"]


@pytest.mark.dask
def test_dask_local_cluster(eight, small_grid, small_map):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        _assert_same(compute_map(eight, small_grid, lE=LE, chunk=120, executor=client), small_map)


def test_npz_round_trip(small_map, tmp_path):
    path = small_map.save(tmp_path / "map.npz")
    back = WorkspaceMap.load(path)
    _assert_same(back, small_map)
    assert back.model_text == small_map.model_text
    assert back.settings == small_map.settings
    assert np.array_equal(back.grid.x, small_map.grid.x)
    assert np.array_equal(back.grid.rotations, small_map.grid.rotations)
    with pytest.raises(InvalidInputError):
        WorkspaceMap.load(tmp_path / "missing.npz")


def test_cli_workspace(tmp_path, capsys):
    import json

    code = main(["workspace", "eight_cable", "--slice", "z=0.6", "--step", "0.05", "--lE", "0.2",
                 "--out", str(tmp_path), "--json"])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert out["poses"] == out["grid_shape"][1] * out["grid_shape"][2]
    assert (tmp_path / "workspace.png").stat().st_size > 0
    assert WorkspaceMap.load(tmp_path / "workspace.npz").grid.size == out["poses"]
    assert main(["workspace", "eight_cable", "--slice", "w=1", "--lE", "0.2", "--json"]) == 2


def test_input_errors(eight, small_grid):
    with pytest.raises(InvalidInputError):
        compute_map(eight, small_grid)  # an actuator needs lE
    with pytest.raises(InvalidInputError):
        compute_map(eight, small_grid, lE=0.2, lE_range=(0.1, 0.2))
    with pytest.raises(InvalidInputError):
        compute_map(eight, small_grid, lE=0.2, chunk=0)
    with pytest.raises(InvalidInputError):
        PoseGrid.slice(eight, "q", 0.6, 0.01)


# ----------------------------------------------------------------------------------------------
# Robots without a compliant actuator: CoGiRo (r = 2, LP per pose)


def test_cogiro_lp_map_matches_qp(tmp_path):
    robot = load_example("cogiro")
    grid = PoseGrid.slice(robot, "z", 2.0, 1.0)
    wmap = compute_map(robot, grid)
    P = grid.poses()
    lo = [c.tension_min for c in robot.cables]
    hi = [c.tension_max for c in robot.cables]
    for i in range(0, grid.size, 3):
        pose = Pose(P[i, :3], P[i, 3:].reshape(3, 3, order="F"))
        W = robot_kinematics(robot, pose).W
        w = gravity_wrench(robot.platform.mass, robot.platform.center_of_mass, pose, robot.gravity)
        ref = distribute(W, w, lo, hi)
        assert bool(wmap.feasible.ravel()[i]) == ref.feasible, i
        if not ref.feasible:  # distribute's LP diagnosis gives the margin of infeasible poses
            assert abs(wmap.margin.ravel()[i] - ref.margin) <= TOL["margin_vs_qp"]
    assert 0.0 < wmap.fraction < 1.0
    plot_map(wmap, tmp_path / "cogiro.png")


def _symmetric_cogiro():
    """CoGiRo with cables 5-8 replaced by the half-turn image about z of cables 1-4."""
    d = robot_to_dict(load_example("cogiro"))
    half = [np.array([-1.0, -1.0, 1.0]) * np.array(c[k]) for c in d["cables"][:4]
            for k in ("anchor", "attachment")]
    for j, c in enumerate(d["cables"][4:]):
        c["anchor"], c["attachment"] = half[2 * j].tolist(), half[2 * j + 1].tolist()
    d["platform"]["center_of_mass"] = [0.0, 0.0, 0.264]
    return robot_from_dict(d)


def test_symmetric_robot_gives_a_symmetric_map():
    robot = _symmetric_cogiro()
    grid = PoseGrid.slice(robot, "z", 2.5, 0.9, bounds=[(-7.4, 7.4), (-5.3, 5.3), (0, 6)])
    assert np.allclose(grid.x, -grid.x[::-1]) and np.allclose(grid.y, -grid.y[::-1])
    wmap = compute_map(robot, grid)
    f = wmap.feasible[0, :, :, 0]
    assert np.array_equal(f, f[::-1, ::-1])  # (x, y) -> (-x, -y)
    m = wmap.margin[0, :, :, 0]
    assert np.nanmax(np.abs(m - m[::-1, ::-1])) <= 1e-6
    assert 0 < f.sum() < f.size


def test_robot_without_actuator_and_one_redundancy_uses_the_segment():
    d = robot_to_dict(load_example("eight_cable"))
    d["actuators"] = []
    robot = robot_from_dict(d)  # 7 cables: r = 1
    grid = PoseGrid.slice(robot, "z", 0.5, 0.08)
    wmap = compute_map(robot, grid)
    P = grid.poses()
    lo = [c.tension_min for c in robot.cables]
    hi = [c.tension_max for c in robot.cables]
    for i in range(grid.size):
        pose = Pose(P[i, :3], P[i, 3:].reshape(3, 3, order="F"))
        W = robot_kinematics(robot, pose).W
        w = gravity_wrench(robot.platform.mass, robot.platform.center_of_mass, pose, robot.gravity)
        ref = distribute(W, w, lo, hi)
        assert bool(wmap.feasible.ravel()[i]) == ref.feasible
        assert abs(wmap.margin.ravel()[i] - ref.margin) <= TOL["margin_vs_qp"]


def test_limit_cable_rule_commutes_with_the_robot_symmetry():
    """Mirrored pose (-x, -y) of the half-turn-symmetric CoGiRo -> the mirrored cable (j +- 4).

    The rule (tied worst violations, largest dual weight, lowest index) is checked against an
    independent LP: HiGHS's own marginals of the margin LP at each infeasible pose.
    """
    from scipy.optimize import linprog

    from cdpr.statics import external_wrench, robot_wrench_matrices

    robot = _symmetric_cogiro()
    grid = PoseGrid.slice(robot, "z", 2.5, 0.9, bounds=[(-7.4, 7.4), (-5.3, 5.3), (0, 6)])
    wmap = compute_map(robot, grid)
    j = wmap.limit_cable[0, :, :, 0].astype(int)
    rs = wmap.reason[0, :, :, 0]
    bound = np.isin(rs, (9, 10))
    mirror = bound[::-1, ::-1]
    assert np.array_equal(bound, mirror)
    own = np.zeros_like(bound)  # the pose (0, 0) is its own mirror image: excluded
    own[np.ix_(np.isclose(grid.x, 0.0), np.isclose(grid.y, 0.0))] = True
    check = bound & ~own
    assert check.sum() >= 20
    assert np.array_equal(((j + 4) % 8)[check], j[::-1, ::-1][check])
    assert np.array_equal(rs[check], rs[::-1, ::-1][check])
    # the named cable carries the largest dual weight of the LP (HiGHS's marginals)
    P = grid.poses()
    W, w = robot_wrench_matrices(robot, P), external_wrench(robot, P)
    lo = np.array([c.tension_min for c in robot.cables])
    hi = np.array([c.tension_max for c in robot.cables])
    c = np.zeros(9)
    c[-1] = -1.0
    A_ub = np.block([[-np.eye(8), np.ones((8, 1))], [np.eye(8), np.ones((8, 1))]])
    checked = 0
    for i in np.flatnonzero(check.ravel()):
        res = linprog(c, A_ub=A_ub, b_ub=np.concatenate([-lo, hi]),
                      A_eq=np.hstack([W[i], np.zeros((6, 1))]), b_eq=-w[i],
                      bounds=[(None, None)] * 9, method="highs")
        y = -res.ineqlin.marginals  # >= 0: rows 0-7 lower bounds, 8-15 upper bounds
        k = int(np.argmax(y))
        if y[k] <= (1 + 1e-6) * np.sort(y)[-2]:
            continue  # two bounds weigh the same: the rule's lowest-index tie break
        assert k % 8 == j.ravel()[i], i
        assert (k >= 8) == (rs.ravel()[i] == 10), i
        checked += 1
    assert checked >= 20


@pytest.mark.parametrize("n", [1, 2, 8191, 8193])
def test_odd_sizes_give_the_same_answers_as_other_chunkings(n):
    """One line of n CoGiRo poses: one chunk, two, many; and the first poses alone."""
    robot = load_example("cogiro")
    grid = PoseGrid(np.linspace(-6.5, 6.5, n), np.array([0.7]), np.array([2.2]),
                    PoseGrid.slice(robot, "z", 2.2, 1.0).rotations)
    ref = compute_map(robot, grid, chunk=max(n, 1))
    assert ref.stats["n_chunks"] == 1
    for chunk in (max(1, n // 2), 1000, 37):
        run = compute_map(robot, grid, chunk=chunk)
        _assert_same(run, ref)
    if n > 2:
        assert 0.0 < ref.fraction < 1.0
        head = PoseGrid(grid.x[:3], grid.y, grid.z, grid.rotations)
        part = compute_map(robot, head)
        for name in ("feasible", "reason", "limit_cable"):
            assert np.array_equal(getattr(part, name), getattr(ref, name)[:, :3]), name
        assert np.nanmax(np.abs(part.margin - ref.margin[:, :3]), initial=0.0) <= 1e-12


def test_cogiro_3d_rotated_map_equals_one_lp_per_pose():
    """compute_map on a tilted 3-D CoGiRo grid: verdicts and margins of one HiGHS LP per pose.

    The LP is written here in tension space on wrench matrices from cdpr.kinematics (one pose at
    a time), independent of the map's batched wrench build, null space and dual vertices.
    """
    from scipy.optimize import linprog

    robot = load_example("cogiro")
    rot = Pose.from_euler([0, 0, 0], [0.12, -0.08, 0.25]).rotation
    grid = PoseGrid.box(robot, 1.3, rotation=rot, bounds=[(-7, 7), (-5, 5), (0.5, 5.5)])
    wmap = compute_map(robot, grid, chunk=150)
    P = grid.poses()
    lo = np.array([c.tension_min for c in robot.cables])
    hi = np.array([c.tension_max for c in robot.cables])
    c = np.zeros(9)
    c[-1] = -1.0
    A_ub = np.block([[-np.eye(8), np.ones((8, 1))], [np.eye(8), np.ones((8, 1))]])
    ref = np.empty(grid.size)
    for i in range(grid.size):
        pose = Pose(P[i, :3], P[i, 3:].reshape(3, 3, order="F"))
        W = robot_kinematics(robot, pose).W
        w = gravity_wrench(robot.platform.mass, robot.platform.center_of_mass, pose, robot.gravity)
        res = linprog(c, A_ub=A_ub, b_ub=np.concatenate([-lo, hi]),
                      A_eq=np.hstack([W, np.zeros((6, 1))]), b_eq=-w,
                      bounds=[(None, None)] * 9, method="highs",
                      options={"primal_feasibility_tolerance": 1e-10,
                               "dual_feasibility_tolerance": 1e-10})
        assert res.status == 0, i
        ref[i] = res.x[-1]
    assert min(np.sum(ref >= 0), np.sum(ref < 0)) >= 10  # both verdicts exercised
    assert np.array_equal(wmap.feasible.ravel(), ref >= -1e-7)
    assert np.abs(wmap.margin.ravel() - ref).max() <= 1e-9
