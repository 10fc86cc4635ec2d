"""Hulls, orientation workspaces and criteria (issue 15, part 3).

Independent references: sets with an analytic volume (an octahedron, whose faces the subdivided
rays triangulate exactly, and a ball), brute-force sampling of segment distances, hand-built
crossing / non-crossing cables, direct per-pose wrench feasibility, and the invariants of maps
with criteria (no criteria = today's map bit for bit; a criterion only removes poses).
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from cdpr import Cable, InvalidInputError, Platform, Pose, Robot, load_example
from cdpr.rotations import euler_to_matrix
from cdpr.statics import external_wrench, robot_wrench_matrices
from cdpr.tensions import box_wrench_set, wrench_feasible
from cdpr.workspace import (
    CableInterference,
    PlatformInterference,
    PoseGrid,
    Reason,
    WorkspaceMap,
    WrenchClosure,
    WrenchFeasible,
    compute_map,
    orientation_workspace,
    robot_hull,
    total_workspace,
)
from cdpr.workspace.criteria import segment_distance
from cdpr.workspace.hull import ray_hull, sphere_directions


def cube8(tmax=300.0):
    """A fully constrained 8-cable robot in a 2 m cube (anchors at the corners)."""
    corners = [(1, 1, 1), (-1, 1, 1), (-1, -1, 1), (1, -1, 1),
               (1, 1, -1), (-1, 1, -1), (-1, -1, -1), (1, -1, -1)]
    cables = [Cable(f"c{i}", list(c), [-c[0] * 0.1, c[1] * 0.1, c[2] * 0.05], tension_min=5.0,
                    tension_max=tmax) for i, c in enumerate(corners)]
    return Robot("cube8", cables, Platform(2.0, [0, 0, 0], [0.01, 0.01, 0.01],
                                           Pose.from_euler([0, 0, 0])))


def test_sphere_directions():
    for depth in range(4):
        D, F = sphere_directions(depth)
        assert len(D) == 4 * 4**depth + 2 and len(F) == 8 * 4**depth
        assert np.allclose(np.linalg.norm(D, axis=1), 1.0)
        # Euler: V - E + F = 2, every edge in two triangles
        edges = {tuple(sorted(e)) for f in F for e in ((f[0], f[1]), (f[1], f[2]), (f[2], f[0]))}
        assert len(D) - len(edges) + len(F) == 2
    with pytest.raises(InvalidInputError, match="depth"):
        sphere_directions(-1)


@pytest.mark.parametrize("depth", [0, 2, 3])
def test_octahedron_hull_is_exact(depth):
    """|x - c|_1 <= a: every subdivided triangle lies in a face, so the hull is the set."""
    c, a, tol = np.array([0.3, -0.2, 1.0]), 0.8, 1e-7
    h = ray_hull(lambda p: np.abs(p - c).sum(axis=1) <= a, c, depth=depth, tol=tol, length=2.0)
    assert abs(h.volume - 4 / 3 * a**3) < 10 * tol
    assert abs(h.surface - 4 * np.sqrt(3) * a**2) < 20 * tol
    assert np.allclose(h.centroid, c, atol=10 * tol)
    assert not h.clipped.any()


def test_ball_hull_converges_from_inside():
    c, r0 = np.array([0.0, 0.0, 0.0]), 0.5
    off = np.array([0.1, 0.05, 0.0])  # ball not centred on the rays' origin
    errs = []
    for depth in (2, 3, 4, 5):
        h = ray_hull(lambda p: np.linalg.norm(p - off, axis=1) <= r0, c, depth=depth, tol=1e-6)
        exact = 4 / 3 * np.pi * r0**3
        assert h.volume < exact  # inscribed polyhedron
        errs.append(exact - h.volume)
        assert np.allclose(np.linalg.norm(h.vertices - off, axis=1), r0, atol=2e-6)
    # second order in the ray spacing: each subdivision divides the error by about 4
    assert all(3.5 < a / b < 4.5 for a, b in itertools.pairwise(errs))
    assert errs[-1] / exact < 2e-3
    assert np.allclose(h.centroid, off, atol=2e-4)
    assert abs(h.surface - 4 * np.pi * r0**2) / (4 * np.pi * r0**2) < 2e-3


def test_hull_clips_and_refuses_outside_centre():
    h = ray_hull(lambda p: np.abs(p[:, 2]) < 0.1, np.zeros(3), depth=1, tol=1e-4, length=0.5)
    assert h.clipped.any() and np.all(h.radius <= 0.5)
    with pytest.raises(InvalidInputError, match="centre"):
        ray_hull(lambda p: np.zeros(len(p), bool), np.zeros(3))


def test_robot_hull_records_the_deciding_criterion():
    robot = cube8()
    crit = [WrenchFeasible(), WrenchFeasible(box_wrench_set(force=40.0), name="+-40 N")]
    h = robot_hull(robot, [0.0, 0.0, 0.0], crit, depth=2, tol=1e-3, length=1.5)
    P = np.empty((len(h.vertices), 12))
    P[:, :3], P[:, 3:] = h.vertices, np.eye(3).reshape(-1)
    assert all(c.evaluate(robot, P).all() for c in crit)  # every vertex passes
    assert set(h.decided.tolist()) <= {0, 1} and h.criteria_names == ("wrench-feasible", "+-40 N")
    # just outside, the recorded criterion fails and the ones before it pass
    Po = P.copy()
    Po[:, :3] = h.centre + (h.radius + 1e-3)[:, None] * h.directions
    for k in (0, 1):
        sel = h.decided == k
        if sel.any():
            assert not crit[k].evaluate(robot, Po[sel]).any()
            if k:
                assert crit[0].evaluate(robot, Po[sel]).all()
    # the hull of the bigger set is inside the hull of gravity alone
    h0 = robot_hull(robot, [0.0, 0.0, 0.0], crit[:1], depth=2, tol=1e-3, length=1.5)
    assert np.all(h.radius <= h0.radius + 1e-9) and h.volume < h0.volume
    # a grid count of the same constant-orientation workspace agrees with the hull's volume
    # (to the 0.1 m cells and the rays' spacing)
    h4 = robot_hull(robot, [0.0, 0.0, 0.0], crit[:1], depth=4, tol=1e-3, length=1.8)
    step = 0.1
    grid = PoseGrid.box(robot, step, bounds=((-1, 1), (-1, 1), (-1, 1)))
    mp = compute_map(robot, grid, progress=False)
    assert abs(mp.feasible.sum() * step**3 - h4.volume) / h4.volume < 0.06


def test_segment_distance_hand_cases_and_sampling():
    d = segment_distance
    assert d([0, 0, 0], [1, 0, 0], [0.5, -1, 0], [0.5, 1, 0]) == pytest.approx(0.0)  # crossing
    assert d([0, 0, 0], [1, 0, 0], [0.5, -1, 0.3], [0.5, 1, 0.3]) == pytest.approx(0.3)  # skew
    assert d([0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0]) == pytest.approx(1.0)  # collinear
    assert d([0, 0, 0], [1, 0, 0], [0.2, 0.4, 0], [0.7, 0.4, 0]) == pytest.approx(0.4)  # parallel
    assert d([0, 0, 0], [1, 0, 0], [1.5, 1, 0], [1.5, -1, 0]) == pytest.approx(0.5)  # end point
    assert d([0, 0, 0], [0, 0, 0], [1, 1, 0], [1, -1, 0]) == pytest.approx(1.0)  # a point
    rng = np.random.default_rng(1)
    S = rng.normal(size=(200, 4, 3))
    got = d(S[:, 0], S[:, 1], S[:, 2], S[:, 3])
    s = np.linspace(0, 1, 401)
    for i in range(200):
        A = S[i, 0] + s[:, None] * (S[i, 1] - S[i, 0])
        B = S[i, 2] + s[:, None] * (S[i, 3] - S[i, 2])
        brute = np.linalg.norm(A[:, None] - B[None], axis=-1).min()
        assert got[i] <= brute + 1e-12
        assert brute - got[i] < 2e-2 * max(np.linalg.norm(S[i, 1] - S[i, 0]),
                                           np.linalg.norm(S[i, 3] - S[i, 2]))


def _two_cables(dz):
    """Cables from (-1, 0, 1) and (1, 0, 1) crossing above EE1 (attachments swapped in x)."""
    cables = [Cable("a", [-1.0, 0.0, 1.0], [0.2, 0.0, dz]), Cable("b", [1.0, 0.0, 1.0],
                                                               [-0.2, 0.0, 0.0]),
              Cable("c", [0.0, 1.0, -1.0], [0.0, 0.1, 0.0])]
    return Robot("cross", cables, Platform(1.0, [0, 0, 0], [0, 0, 0], Pose.from_euler([0, 0, 0])))


def test_cable_interference_crossing_and_not():
    P = Pose.from_euler([0.0, 0.0, 0.0]).as_vector()[None]
    crossing = _two_cables(0.0)  # a and b intersect at (0, 0, 0.5 / 1.2 * ...) in the plane y = 0
    assert not CableInterference(0.001).evaluate(crossing, P)[0]
    # lift a's attachment out of the plane: a pair of skew cables, distance known by hand
    off = Robot("off", [Cable("a", [-1.0, 0.5, 1.0], [0.2, 0.5, 0.0]),
                        Cable("b", [1.0, -0.5, 1.0], [-0.2, -0.5, 0.0])],
                Platform(1.0, [0, 0, 0], [0, 0, 0], Pose.from_euler([0, 0, 0])))
    # both segments cross x = 0 at the same z; they lie in the planes y = 0.5 and y = -0.5
    assert CableInterference(0.99).evaluate(off, P)[0]
    assert not CableInterference(1.01).evaluate(off, P)[0]
    assert CableInterference(0.0).distances(off, P)[0, 0, 1] == pytest.approx(1.0)


def test_cable_platform_interference():
    # EE1 a bar from (-0.3, 0, 0) to (0.3, 0, 0); a cable from the bar's end over the bar
    robot = Robot("bar", [Cable("over", [-1.0, 0.0, 0.05], [0.3, 0.0, 0.05]),
                          Cable("up", [0.3, 0.0, 2.0], [0.3, 0.0, 0.0])],
                  Platform(1.0, [0, 0, 0], [0, 0, 0], Pose.from_euler([0, 0, 0])))
    bar = [[[-0.3, 0.0, 0.0], [0.3, 0.0, 0.0]]]
    P = Pose.from_euler([0.0, 0.0, 0.0]).as_vector()[None]
    # "over" passes 5 cm above the bar: touches with a 12 cm cable, not with 8 cm;
    # "up" is attached on the bar (its own edge is skipped)
    assert PlatformInterference(bar, 0.08).evaluate(robot, P)[0]
    assert not PlatformInterference(bar, 0.12).evaluate(robot, P)[0]
    # tilt EE1 by 0.2 rad about y: the bar's far end rises towards the cable
    P2 = Pose.from_euler([0.0, 0.0, 0.0], [0.0, -0.2, 0.0]).as_vector()[None]
    R = np.asarray(euler_to_matrix([0.0, -0.2, 0.0]))
    tip = R @ np.array([-0.3, 0.0, 0.0])
    # the cable's line at the tip's x (hand formula for the segment from anchor to attachment)
    att = R @ np.array([0.3, 0.0, 0.05])
    s = (tip[0] - (-1.0)) / (att[0] + 1.0)
    z_line = 0.05 + s * (att[2] - 0.05)
    assert z_line - tip[2] > 0  # still above
    assert not PlatformInterference(bar, 2.2 * (z_line - tip[2])).evaluate(robot, P2)[0]


def test_map_criteria_default_unchanged_and_only_remove():
    robot = cube8()
    grid = PoseGrid.slice(robot, "z", 0.1, 0.25, bounds=((-1, 1), (-1, 1), (-1, 1)))
    base = compute_map(robot, grid, progress=False)
    same = compute_map(robot, grid, progress=False, criteria=None)
    for k in WorkspaceMap._ARRAYS:
        assert np.array_equal(getattr(base, k), getattr(same, k), equal_nan=True)
    assert same.criterion is None
    crit = [WrenchClosure(), WrenchFeasible(box_wrench_set(force=30.0), name="+-30 N"),
            CableInterference(0.01)]
    mp = compute_map(robot, grid, progress=False, criteria=crit)
    assert not np.any(mp.feasible & ~base.feasible)
    assert np.array_equal(mp.criterion == 0, ~base.feasible)
    assert np.array_equal(mp.criterion < 0, mp.feasible)
    assert np.all(mp.reason[mp.criterion > 0] == Reason.CRITERION)
    assert np.array_equal(mp.reason[mp.criterion == 0], base.reason[mp.criterion == 0])
    # the criterion recorded is the first that fails, checked directly
    P = grid.poses()
    flat = mp.criterion.ravel()
    W, w = robot_wrench_matrices(robot, P), external_wrench(robot, P)
    lo, hi = np.full(8, 5.0), np.full(8, 300.0)
    direct = wrench_feasible(W, w, lo, hi, box_wrench_set(force=30.0))["feasible"]
    assert np.array_equal(flat == 2, base.feasible.ravel() & crit[0].evaluate(robot, P)
                          & ~direct)
    assert (flat == 2).any()
    # at a pure translation cables c0 and c1 are the diagonals of the planar trapezoid
    # (a0, b0, b1, a1) (a0 - a1 parallel to b1 - b0): they cross, so interference decides every
    # pose that passes the first two criteria
    assert np.array_equal(flat == 3, base.feasible.ravel() & crit[0].evaluate(robot, P) & direct)
    assert not (flat == -1).any()
    two = compute_map(robot, grid, progress=False, criteria=crit[:2])
    assert np.array_equal(two.criterion.ravel() == -1, flat == 3)


def test_map_with_criteria_save_load(tmp_path):
    robot = cube8()
    grid = PoseGrid.slice(robot, "z", 0.0, 0.5, bounds=((-1, 1), (-1, 1), (-1, 1)))
    mp = compute_map(robot, grid, progress=False, criteria=[WrenchClosure()])
    back = WorkspaceMap.load(mp.save(tmp_path / "m.npz"))
    assert np.array_equal(back.criterion, mp.criterion)
    assert back.criteria_names == ("wrench-closure",)


def test_orientation_and_total_workspace():
    robot = cube8()
    ang = np.linspace(-0.8, 0.8, 5)
    ow = orientation_workspace(robot, [0.1, 0.0, 0.0], ang, ang, [0.0, 0.5], progress=False)
    assert ow.feasible.shape == (5, 5, 2) and 0 < ow.fraction < 1
    # direct: wrench feasibility of each orientation at that position
    poses = [Pose(np.array([0.1, 0.0, 0.0]), np.asarray(euler_to_matrix([a, b, c])))
             for a in ang for b in ang for c in (0.0, 0.5)]
    W, w = robot_wrench_matrices(robot, poses), external_wrench(robot, poses)
    direct = wrench_feasible(W, w, np.full(8, 5.0), np.full(8, 300.0))["feasible"]
    assert ow.feasible.ravel().tolist() == direct.tolist()
    # total workspace = AND of the constant-orientation maps
    Rs = np.array([np.asarray(euler_to_matrix([0.1 * i, -0.1 * i, 0.05])) for i in range(3)])
    grid = PoseGrid.slice(robot, "z", 0.0, 0.2, rotation=Rs, bounds=((-1, 1), (-1, 1), (-1, 1)))
    total, mp = total_workspace(robot, grid, progress=False)
    each = [compute_map(robot, PoseGrid(grid.x, grid.y, grid.z, R), progress=False).feasible[0]
            for R in Rs]
    assert np.array_equal(total, each[0] & each[1] & each[2])
    assert np.array_equal(mp.feasible, np.stack(each))
    assert total.any() and not total.all()


def test_criteria_need_lE_on_actuator_robots_and_bad_input():
    robot = load_example("eight_cable")
    P = robot.pose.as_vector()[None]
    with pytest.raises(InvalidInputError, match="lE"):  # actuators are solved: their lE
        WrenchFeasible().evaluate(robot, P)
    with pytest.raises(InvalidInputError, match="diameter"):
        CableInterference(-1.0)
    with pytest.raises(InvalidInputError, match="criteria"):
        compute_map(cube8(), PoseGrid.slice(cube8(), "z", 0.0, 0.5), criteria=[object()])
