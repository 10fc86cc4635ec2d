"""Every path that forms EE1's balance holds the passive springs, or refuses them with a typed error.

The paths not covered by tests/statics/test_passive_springs.py (CASPR's planar spring robot: the
numpy wrench, solve_robot without actuators, elastic FK, stiffness, the map without actuators):
a robot with a compliant actuator (solve_robot, the map's actuator path, elastic FK and the
stiffness matrix), Pott's closed-form criterion, the sagging capacity margin and sagging FK, the
planner's feasibility and its kept-feasible IPOPT plans (one actuator held too), the trajectory
check in motion, the hull, ``cdpr tensions``, the control loop's whole-robot plant; a spring
whose two ends meet (no direction) and careless springs in code and model files.

Oracles, none of them cdpr code: the springs' pull ``K (l - l0) [u; (R b) x u]``, EE1's weight
(eq. 34), the ordinary cables' columns (eq. 3) and EE2's push through the rod (eq. 36) written
here in numpy from the model's numbers; scipy's HiGHS for tension feasibility and the capacity
margin (an LP: the largest s with ``lo + s <= t <= hi - s``, ``W t + w = 0``); Pott's closed form
``t_m - W^+ (w + W t_m)`` by numpy's pseudo-inverse.
"""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.optimize import linprog

import cdpr
from cdpr import InvalidInputError, Pose
from cdpr.passive import PassiveSpring
from cdpr.statics import external_wrench, solve_robot

#: A spring above CoGiRo's platform, stretched at every pose of the tests: it carries ~60 % of
#: EE1's weight (91 kg) at the nominal pose.
COGIRO_SPRING = PassiveSpring("lift", np.array([0.3, -0.2, 5.4]), np.array([0.0, 0.0, 1.0]),
                              200.0, 0.4)
#: A spring from the frame's corner to eight_cable's EE1 (0.4 kg): a few newtons, sideways.
EIGHT_SPRING = PassiveSpring("side", np.array([0.0, 0.9, 0.2]), np.array([0.02, 0.03, 0.0]),
                             15.0, 0.2)


def _with(robot, *springs):
    return dataclasses.replace(robot, springs=tuple(springs))


def _spring_np(springs, O, R):
    """The springs' wrench about O' [N, N m], from the force law (numpy)."""
    w = np.zeros(6)
    for s in springs:
        v = s.anchor - O - R @ s.attachment
        length = np.linalg.norm(v)
        u = v / length
        w += s.stiffness * (length - s.rest_length) * np.r_[u, np.cross(R @ s.attachment, u)]
    return w


def _weight_np(robot, R):
    f = robot.platform.mass * robot.gravity
    return np.r_[f, np.cross(R @ robot.platform.center_of_mass, f)]


def _column(anchor, attachment, O, R):
    v = anchor - O - R @ attachment
    u = v / np.linalg.norm(v)
    return np.r_[u, np.cross(R @ attachment, u)]


def _cables_np(robot, O, R):
    """The ordinary cables' wrench matrix (6, nc) (eq. 3, point anchors)."""
    return np.array([_column(c.anchor, c.attachment, O, R) for c in robot.cables]).T


# --------------------------------------------------------------------------------------------
# a spring whose anchor and attachment meet: a typed error, not NaN


@pytest.mark.parametrize("name", ["cogiro", "eight_cable"])
def test_a_spring_of_zero_length_is_a_typed_error_not_nan(name):
    base = cdpr.load_example(name)
    pose = base.pose
    b = np.array([0.01, -0.02, 0.005])
    meet = PassiveSpring("meet", pose.position + pose.rotation @ b, b, 50.0, 0.0)
    robot = _with(base, meet)
    lE = 0.2 if base.actuators else None
    with pytest.raises(InvalidInputError, match="spring 'meet' has a non-zero length"):
        external_wrench(robot, pose)
    with pytest.raises(InvalidInputError, match="spring 'meet'"):
        solve_robot(robot, pose, lE=lE)
    if not base.actuators:  # the stiffness names the spring, not the tensions
        from cdpr.statics import stiffness_matrix
        with pytest.raises(InvalidInputError, match="spring 'meet'"):
            stiffness_matrix(robot, pose, np.full(len(base.cables), 200.0))
    # a millimetre away the wrench is finite and the force law's
    near = Pose(pose.position + np.array([0.0, 0.0, 1e-3]), pose.rotation)
    w = external_wrench(robot, near)[0]
    ref = _weight_np(robot, near.rotation) + _spring_np([meet], near.position, near.rotation)
    np.testing.assert_allclose(w, ref, rtol=0, atol=1e-12 * np.abs(ref).max())


def test_the_map_marks_a_zero_length_spring_pose_and_maps_the_others():
    from cdpr.workspace import PoseGrid, Reason, compute_map

    base = cdpr.load_example("cogiro")
    robot = _with(base, PassiveSpring("meet", np.array([0.0, 0.0, 3.0]), np.zeros(3), 50.0, 0.0))
    grid = PoseGrid(np.array([0.0, 0.5]), np.array([0.0]), np.array([3.0]), np.eye(3))
    wmap = compute_map(robot, grid, progress=False)
    assert wmap.reason[0, 0, 0, 0] == Reason.ZERO_LENGTH and not wmap.feasible[0, 0, 0, 0]
    assert wmap.reason[0, 1, 0, 0] != Reason.ZERO_LENGTH
    alone = compute_map(robot, PoseGrid(np.array([0.5]), np.array([0.0]), np.array([3.0]),
                                        np.eye(3)), progress=False)  # the other pose by itself
    assert wmap.feasible[0, 1, 0, 0] == alone.feasible[0, 0, 0, 0]
    assert wmap.margin[0, 1, 0, 0] == alone.margin[0, 0, 0, 0]


# --------------------------------------------------------------------------------------------
# a robot with a compliant actuator: the symbolic balance and the map's actuator path


def _loaded_np(robot, pose, state):
    """(W (6, nc + 1), w (6,)): the cables and the spring branch at A, the weight, the springs'
    pull and EE2's push (eq. 36) at the actuator's equilibrium ``state`` (numpy)."""
    a = robot.actuators[0]
    O, R = pose.position, pose.rotation
    C, D, tD = (np.asarray(x, dtype=float) for x in (state.C, state.D, state.tension_D))
    A = O + R @ a.A
    u_A = (C - A) / np.linalg.norm(C - A)
    W = np.column_stack([_cables_np(robot, O, R), np.r_[u_A, np.cross(R @ a.A, u_A)]])
    f2 = tD * (C - D) / np.linalg.norm(C - D) + a.mass_EE2 * robot.gravity
    w = _weight_np(robot, R) + np.r_[f2, np.cross(D - O, f2)] + _spring_np(robot.springs, O, R)
    return W, w


def test_solve_robot_with_an_actuator_balances_the_springs_pull():
    base = cdpr.load_example("eight_cable")
    robot = _with(base, EIGHT_SPRING)
    eq = solve_robot(robot, robot.pose, lE=0.2)
    assert eq.feasible
    W, w = _loaded_np(robot, robot.pose, eq.actuators[0])
    assert np.abs(W @ eq.tensions + w).max() < 1e-9
    spring = _spring_np(robot.springs, robot.pose.position, robot.pose.rotation)
    assert np.abs(spring[:3]).max() > 1.0  # a pull of newtons against EE1's 3.9 N weight
    bare = solve_robot(base, base.pose, lE=0.2)
    assert np.abs(bare.tensions - eq.tensions).max() > 0.5  # the pull is not ignored


def test_the_map_of_a_robot_with_an_actuator_holds_the_springs_against_highs():
    from cdpr.workspace import PoseGrid, compute_map

    base = cdpr.load_example("eight_cable")
    robot = _with(base, EIGHT_SPRING)
    x0, y0, z0 = base.pose.position
    xs, ys = x0 + np.array([-0.1, 0.0, 0.1]), y0 + np.array([-0.1, 0.0, 0.1])
    grid = PoseGrid(xs, ys, np.array([z0]), np.eye(3))
    verdicts = [compute_map(r, grid, lE=0.2, progress=False).feasible.reshape(3, 3)
                for r in (robot, base)]  # one rotation, one z, one lE sample
    differ = 0
    for i, x in enumerate(xs):
        for j, y in enumerate(ys):
            pose = Pose([x, y, z0], np.eye(3))
            a = base.actuators[0]
            # EE2's equilibrium holds EE1 fixed: the springs do not change it (cdpr's state)
            state = solve_robot(base, pose, lE=0.2).actuators[0]
            for r, verdict in zip((robot, base), verdicts, strict=True):
                W, w = _loaded_np(r, pose, state)
                tA = float(a.tension_A(state.lA))
                lo = [c.tension_min for c in r.cables] + [tA]
                hi = [c.tension_max for c in r.cables] + [tA]
                res = linprog(np.zeros(W.shape[1]), A_eq=W, b_eq=-w,
                              bounds=list(zip(lo, hi, strict=True)), method="highs")
                assert bool(verdict[i, j]) == (res.status == 0), (r.springs, x, y)
            differ += bool(verdicts[0][i, j]) != bool(verdicts[1][i, j])
    assert differ > 0  # the springs change which poses are feasible


# --------------------------------------------------------------------------------------------
# Pott's closed-form criterion


def test_the_closed_form_criterion_holds_the_springs_pull():
    from cdpr.workspace.closed_form import ClosedFormFeasible

    base = cdpr.load_example("cogiro")
    robot = _with(base, COGIRO_SPRING)
    rng = np.random.default_rng(7)
    poses = [Pose([x, y, z], np.eye(3)) for x, y, z in
             np.c_[rng.uniform(-2, 2, (6, 2)), rng.uniform(1.0, 3.0, 6)]]
    P = np.array([p.as_vector() for p in poses])
    t, _ = ClosedFormFeasible().tensions(robot, P)
    lo = np.array([c.tension_min for c in robot.cables])
    hi = np.array([c.tension_max for c in robot.cables])
    tm = (lo + hi) / 2
    for k, p in enumerate(poses):
        W = _cables_np(robot, p.position, p.rotation)
        w = _weight_np(robot, p.rotation) + _spring_np(robot.springs, p.position, p.rotation)
        ref = tm - np.linalg.pinv(W) @ (w + W @ tm)  # Pott's closed form
        np.testing.assert_allclose(t[k], ref, rtol=0, atol=1e-9 * hi.max())
    t_bare, _ = ClosedFormFeasible().tensions(base, P)
    assert np.abs(t_bare - t).max() > 10.0


# --------------------------------------------------------------------------------------------
# the sagging capacity margin (sag_margins, SagFeasible)


def _margin_lp(W, w, lo, hi):
    """Capacity margin [N]: max s with lo + s <= t <= hi - s and W t + w = 0 (HiGHS)."""
    m = W.shape[1]
    c = np.r_[np.zeros(m), -1.0]
    A_ub = np.block([[-np.eye(m), np.ones((m, 1))], [np.eye(m), np.ones((m, 1))]])
    b_ub = np.r_[-lo, hi]
    res = linprog(c, A_ub=A_ub, b_ub=b_ub, A_eq=np.c_[W, np.zeros(6)], b_eq=-w,
                  bounds=[(None, None)] * (m + 1), method="highs")
    assert res.status == 0
    return -res.fun


def test_the_sagging_margin_of_light_cables_holds_the_springs_pull():
    from cdpr.workspace.sag import sag_margins

    base = cdpr.load_example("cogiro")
    light = dataclasses.replace(base, cables=tuple(
        dataclasses.replace(c, model="catenary", mass_per_length=1e-7) for c in base.cables))
    robot = _with(light, COGIRO_SPRING)
    poses = [Pose([0.0, 0.0, 2.0], np.eye(3)), Pose([1.0, -0.5, 2.5], np.eye(3))]
    P = np.array([p.as_vector() for p in poses])
    got = sag_margins(robot, P)["margin"]
    bare = sag_margins(light, P)["margin"]
    lo = np.array([c.tension_min for c in base.cables])
    hi = np.array([c.tension_max for c in base.cables])
    for k, p in enumerate(poses):
        W = _cables_np(base, p.position, p.rotation)
        w = _weight_np(base, p.rotation) + _spring_np(robot.springs, p.position, p.rotation)
        # 1e-7 kg/m of cable over ~10 m: its sag moves the margin by far less than 1e-3 N
        assert abs(got[k] - _margin_lp(W, w, lo, hi)) < 1e-3
        assert abs(bare[k] - _margin_lp(W, _weight_np(base, p.rotation), lo, hi)) < 1e-3
    assert np.abs(got - bare).min() > 10.0


def test_sagging_fk_of_light_cables_returns_to_the_equilibrium_with_springs():
    from cdpr.fk import sagging_fk
    from cdpr.kinematics import robot_kinematics

    base = cdpr.load_example("cogiro")
    light = dataclasses.replace(base, cables=tuple(
        dataclasses.replace(c, model="catenary", mass_per_length=1e-7) for c in base.cables))
    pose = Pose([0.5, -0.3, 2.2], np.eye(3))
    eq = solve_robot(_with(base, COGIRO_SPRING), pose)
    assert eq.feasible
    W = _cables_np(base, pose.position, pose.rotation)
    w = _weight_np(base, pose.rotation) + _spring_np([COGIRO_SPRING], pose.position, pose.rotation)
    assert np.abs(W @ eq.tensions + w).max() < 1e-9 * np.abs(w).max()  # the springs' balance
    EA = np.array([c.EA for c in base.cables])
    L0 = robot_kinematics(base, pose).lengths / (1 + eq.tensions / EA)  # eq. 32
    fk = sagging_fk(_with(light, COGIRO_SPRING), L0)
    assert np.abs(fk.pose.position - pose.position).max() < 1e-6  # 1e-7 kg/m: sag ~ 1e-7 m
    assert np.abs(fk.pose.rotation - pose.rotation).max() < 1e-6
    # without the spring the same lengths cannot hold EE1 there
    assert np.abs(sagging_fk(light, L0).pose.position - pose.position).max() > 0.1


# --------------------------------------------------------------------------------------------
# the planner's whole-robot feasibility


def test_the_planners_feasibility_margin_holds_the_springs_against_highs():
    from cdpr.planning import robot_feasibility

    base = cdpr.load_example("eight_cable")
    robot = _with(base, EIGHT_SPRING)
    pose = base.pose
    state = solve_robot(base, pose, lE=0.2).actuators[0]  # EE2's equilibrium: EE1 held
    tA = float(base.actuators[0].tension_A(state.lA))
    lo = np.array([c.tension_min for c in base.cables])
    hi = np.array([c.tension_max for c in base.cables])
    margins = []
    for r in (robot, base):
        feasible, margin = robot_feasibility(r, pose.as_vector()[None], state)
        W, w = _loaded_np(r, pose, state)
        ref = _margin_lp(W[:, :-1], w + W[:, -1] * tA, lo, hi)  # the branch's tA fixed
        assert abs(margin[0] - ref) < 1e-9 * hi.max()
        assert bool(feasible[0]) == (ref >= 0)
        margins.append(margin[0])
    assert abs(margins[0] - margins[1]) > 1.0


# --------------------------------------------------------------------------------------------
# the trajectory check in motion (at rest: tests/interop/test_springs.py)


def test_the_trajectory_check_in_motion_holds_the_springs():
    from cdpr.trajectory import check_trajectory, rest_to_rest

    robot = _with(cdpr.load_example("cogiro"), COGIRO_SPRING)
    start = np.r_[0.0, 0.0, 2.0, 0.0, 0.0, 0.0]
    goal = np.r_[1.0, -0.6, 2.4, 0.0, 0.0, 0.0]  # a translation: no rate, no angular terms
    check = check_trajectory(robot, rest_to_rest(start, goal, 1.5))
    s = check.sample
    m, c = robot.platform.mass, robot.platform.center_of_mass
    for k in range(0, len(s.t), 10):
        O, acc = s.q[k, :3], s.q_ddot[k, :3]
        f = m * (acc - robot.gravity)  # Newton-Euler about O' of a translating body, in numpy
        need = np.r_[f, np.cross(c, f)] - _spring_np(robot.springs, O, np.eye(3))
        np.testing.assert_allclose(check.wrench[k], need, rtol=0, atol=1e-9 * np.abs(need).max())
    assert np.abs(s.q_ddot[:, :3]).max() > 0.5  # it does move


# --------------------------------------------------------------------------------------------
# the hull by ray bisection and the command line


def _feasible_lp(robot, O):
    """Tension feasibility of EE1 at O (identity rotation) with its springs (HiGHS)."""
    R = np.eye(3)
    W = _cables_np(robot, O, R)
    w = _weight_np(robot, R) + _spring_np(robot.springs, O, R)
    bounds = [(c.tension_min, c.tension_max) for c in robot.cables]
    return linprog(np.zeros(W.shape[1]), A_eq=W, b_eq=-w, bounds=bounds,
                   method="highs").status == 0


def test_the_hull_with_springs_bisects_the_highs_boundary():
    from cdpr.workspace import robot_hull

    robot = _with(cdpr.load_example("cogiro"), COGIRO_SPRING)
    centre = np.array([0.0, 0.0, 2.5])
    hull = robot_hull(robot, centre, depth=1, tol=1e-3, length=8.0)
    checked = 0
    for d, r, clipped in zip(hull.directions, hull.radius, hull.clipped, strict=True):
        if clipped:
            continue
        assert _feasible_lp(robot, centre + (r - 2e-3) * d), (d, r)
        assert not _feasible_lp(robot, centre + (r + 2e-3) * d), (d, r)
        checked += 1
    assert checked >= 6
    bare = robot_hull(cdpr.load_example("cogiro"), centre, depth=1, tol=1e-3, length=8.0)
    assert abs(bare.volume - hull.volume) > 0.05 * hull.volume  # the springs move the boundary


def test_the_tensions_command_holds_the_springs(tmp_path, capsys):
    import json

    from cdpr.cli import main

    robot = _with(cdpr.load_example("cogiro"), COGIRO_SPRING)
    path = tmp_path / "sprung.toml"
    cdpr.save(robot, path)
    assert main(["tensions", str(path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    t = np.array([c["tension_N"] for c in out["cables"] if c["kind"] == "cable"])
    O, R = robot.pose.position, robot.pose.rotation
    w = _weight_np(robot, R) + _spring_np(robot.springs, O, R)
    assert np.abs(_cables_np(robot, O, R) @ t + w).max() < 1e-6 * np.abs(w).max()
    (row,) = out["springs"]  # the spring's pull is printed with the tensions
    length = np.linalg.norm(COGIRO_SPRING.anchor - O - R @ COGIRO_SPRING.attachment)
    assert row["name"] == "lift"
    assert row["force_N"] == pytest.approx(200.0 * (length - 0.4), rel=1e-12)
    assert main(["tensions", "cogiro", "--json"]) == 0
    assert "springs" not in json.loads(capsys.readouterr().out)  # the key only with springs


# --------------------------------------------------------------------------------------------
# careless springs in code and in model files: typed errors naming the entry


def test_duplicate_and_malformed_springs_are_named():
    from cdpr import ModelFileError
    from cdpr.io import dumps, loads

    base = cdpr.load_example("cogiro")
    with pytest.raises(InvalidInputError, match=r"springs\[1\]\.name"):
        _with(base, COGIRO_SPRING, COGIRO_SPRING)
    with pytest.raises(InvalidInputError, match="springs"):
        dataclasses.replace(base, springs=COGIRO_SPRING)  # one spring, not a sequence
    text = dumps(_with(base, COGIRO_SPRING))
    block = text[text.index("[[springs]]"):]
    bad = {
        r"springs\[1\]\.name": text + "\n" + block,  # the same spring twice
        r"springs\[0\]\.anchor": text.replace("anchor = [0.3, -0.2, 5.4]", "anchor = [0.3, 5.4]"),
        r"springs\[0\]\.name": text.replace('name = "lift"', "name = 3"),
        r"springs\[0\]\.rest_length": text.replace("rest_length = 0.4", "rest_length = nan"),
        r"springs\[0\] ": "springs = [1]\n" + text.replace(block, ""),  # top level
        r"springs = ": text.replace("[[springs]]", "[springs]"),
    }
    for match, t in bad.items():
        assert t != text
        with pytest.raises(ModelFileError, match=match):
            loads(t)


# --------------------------------------------------------------------------------------------
# the optimal planner keeping the whole robot feasible (its IPOPT balance is the symbolic one)


def test_the_kept_feasible_winch_plan_balances_the_springs_pull():
    from cdpr.actuator import ActuatorSolver
    from cdpr.planning import LEProfile, plan_optimal

    base = cdpr.load_example("eight_cable")
    robot = _with(base, EIGHT_SPRING)
    n = 8
    p0, p1 = np.array([0.45, 0.40, 0.6]), np.array([0.52, 0.36, 0.6])
    poses = [Pose.from_euler(p0 + (p1 - p0) * k / (n - 1)) for k in range(n)]
    solver = ActuatorSolver(robot)
    plan = plan_optimal(solver, "track", profile=LEProfile(np.linspace(0.0, 2.0, n),
                                                           np.full(n, 0.20)),
                        samples=n, poses=poses, robot=robot, keep_feasible=True, margin=0.5)
    assert plan.robot_feasible.all()
    back = solver.trajectory(plan.lB0, poses=poses)  # EE2's states of the planned winch
    worst = 0.0
    for k, pose in enumerate(poses):
        state = SimpleNamespace(**{f: np.asarray(getattr(back, f))[k]
                                   for f in ("C", "D", "tension_D")})
        W, w = _loaded_np(robot, pose, state)
        t = np.r_[plan.cable_tensions[k], np.asarray(back.tension_A)[k]]
        worst = max(worst, float(np.abs(W @ t + w).max()))
    assert worst < 1e-6


# --------------------------------------------------------------------------------------------
# elastic FK and the stiffness matrix of a robot with an actuator and a spring


def test_elastic_fk_and_stiffness_with_an_actuator_hold_the_spring():
    """The FK of an equilibrium's unstretched lengths returns to its pose; 1 g more on EE1 moves
    it by ``K^-1 dw`` (the stiffness matrix against finite differences of elastic_fk)."""
    from scipy.spatial.transform import Rotation

    from cdpr.fk import elastic_fk
    from cdpr.kinematics import robot_kinematics
    from cdpr.statics import stiffness_matrix

    base = cdpr.load_example("eight_cable")
    stiff = dataclasses.replace(EIGHT_SPRING, stiffness=150.0, rest_length=0.66)  # ~7 N
    robot = _with(base, stiff)
    pose = base.pose
    eq = solve_robot(robot, pose, lE=0.2)
    nc = len(robot.cables)
    W, w = _loaded_np(robot, pose, eq.actuators[0])
    assert np.abs(W @ eq.tensions + w).max() < 1e-9  # the spring's balance, in numpy
    EA = np.array([c.EA for c in robot.cables])
    L0 = robot_kinematics(robot, pose).lengths / (1 + eq.tensions[:nc] / EA)  # eq. 32
    lB0 = float(eq.actuators[0].lB0)
    fk = elastic_fk(robot, L0, lB0)
    assert np.abs(fk.pose.position - pose.position).max() < 1e-9
    assert np.abs(fk.pose.rotation - pose.rotation).max() < 1e-9
    assert np.abs(elastic_fk(base, L0, lB0).pose.position - pose.position).max() > 1e-4
    K = stiffness_matrix(robot, pose, eq.tensions[:nc], eq.actuators, unstretched=L0)
    dm = 1e-3  # [kg]
    heavy = dataclasses.replace(robot, platform=dataclasses.replace(
        robot.platform, mass=robot.platform.mass + dm))
    moved = elastic_fk(heavy, L0, lB0, start=fk.pose).pose
    d = np.r_[moved.position - fk.pose.position,
              Rotation.from_matrix(moved.rotation @ fk.pose.rotation.T).as_rotvec()]
    f = dm * robot.gravity
    dw = np.r_[f, np.cross(pose.rotation @ robot.platform.center_of_mass, f)]  # in numpy
    tol = 1e-4 * np.abs(dw).max()
    assert np.abs(K @ d - dw).max() < tol
    # the spring's own stiffness (K_s u u^T + f / l (I - u u^T), translation, numpy) is seen
    v = stiff.anchor - pose.position - pose.rotation @ stiff.attachment
    length = np.linalg.norm(v)
    u = v / length
    force = stiff.stiffness * (length - stiff.rest_length)
    Ks = stiff.stiffness * np.outer(u, u) + force / length * (np.eye(3) - np.outer(u, u))
    assert np.abs(Ks @ d[:3]).max() > 10 * tol


# --------------------------------------------------------------------------------------------
# the control loop's whole-robot plant (EE1's cables on the static plan)


def test_the_whole_robot_plant_rests_at_the_plans_margin_with_a_spring():
    from cdpr.control import ControlOptions, simulate_control

    base = cdpr.load_example("eight_cable")
    robot = _with(base, EIGHT_SPRING)
    res = simulate_control(robot, 0.21, 0.211, 0.018, seed=None, plant_model="robot",
                           options=ControlOptions(dt=0.02, hold=0.1))
    assert res.ee1_offset[0] < 1e-9  # the plan's lengths hold EE1 at rest, spring included
    state = solve_robot(robot, robot.pose, lB0=float(res.lB0_ff[0])).actuators[0]
    tA = float(base.actuators[0].tension_A(state.lA))
    W, w = _loaded_np(robot, robot.pose, state)
    lo = np.array([c.tension_min for c in base.cables])
    hi = np.array([c.tension_max for c in base.cables])
    ref = _margin_lp(W[:, :-1], w + W[:, -1] * tA, lo, hi)  # HiGHS, the spring in numpy
    assert abs(res.cable_margin[0] - ref) < 1e-6
    bare_w = w - _spring_np(robot.springs, robot.pose.position, robot.pose.rotation)
    assert abs(_margin_lp(W[:, :-1], bare_w + W[:, -1] * tA, lo, hi) - ref) > 0.5


def test_the_kept_feasible_plan_with_a_held_actuator_counts_the_spring_once():
    """Two actuators, one held: the held one's wrench is the loaded system minus the external
    wrench (planning.feasibility.held_wrench), both with the springs; the spring must be in the
    planned balance exactly once (numpy spring on top of the springless wrenches)."""
    from cdpr.actuator import ActuatorSolver
    from cdpr.planning import plan_optimal
    from cdpr.statics import actuator_wrench, robot_wrench_matrices

    base = cdpr.load_example("two_actuators")
    spring = dataclasses.replace(EIGHT_SPRING, stiffness=4.0)  # ~2 N
    robot = _with(base, spring)
    solver = ActuatorSolver(robot, "left")
    plan = plan_optimal(solver, "smooth", lE_from=0.12, lE_to=0.2, duration=4.0, samples=5,
                        robot=robot, hold=0.15, keep_feasible=True, margin=5.0)
    assert plan.success and plan.robot_feasible.all()
    P = np.tile(robot.pose.as_vector(), (plan.lE.size, 1))
    left = solver.batch(plan.lB0, mode="predict", poses=P)
    right = ActuatorSolver(robot, "right").batch(np.full(plan.lE.size, 0.15), mode="inverse",
                                                 poses=P)
    W = robot_wrench_matrices(base, P, [np.asarray(left.C), np.asarray(right.C)])
    w = (external_wrench(base, P) + actuator_wrench(base, P, left, "left")
         + actuator_wrench(base, P, right, "right"))  # the springless robot's wrenches
    ws = _spring_np([spring], robot.pose.position, robot.pose.rotation)
    t = np.column_stack([plan.cable_tensions, left.tension_A, right.tension_A])
    r = np.einsum("nij,nj->ni", W, t) + w
    assert np.abs(r + ws).max() < 1e-6  # once
    assert np.abs(r).max() > 1.0 and np.abs(r + 2 * ws).max() > 1.0  # not zero, not twice
