"""Tension distribution (cdpr.tensions): QP through every installed solver, closed form, segment.

Reference problem: the eight_cable example at its nominal pose, 7 ordinary cables
(cdpr.kinematics.robot_kinematics) plus an 8th column for the compliant actuator's spring branch
pulling EE1 at A = pose.to_frame(actuator.A) towards the node C = (0.193, 0.358, 0.642) m (paper
Table 3), with the spring tension fixed at 5 N (eqs. 4-5). One redundancy remains free.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import qpsolvers
from scipy.linalg import null_space as scipy_null_space
from scipy.optimize import linprog

from cdpr import InfeasibleTensionError, InvalidInputError, Pose, UnknownMethodError, load_example
from cdpr.kinematics import gravity_wrench, robot_kinematics
from cdpr.tensions import DEFAULT_TOL, OBJECTIVES, distribute, feasible_segment
from cdpr.tensions.closed_form import closed_form

# One tolerance table for the whole file.
TOL = {
    "admissible": DEFAULT_TOL,  # [N] bounds / [N, N m] residual, the library's own check
    "agree": 1e-6,  # [N] two solvers' tensions on the same QP
    "exact": 1e-9,  # [N] QP vs closed form / segment end when the answer is unique
    "batch": 1e-12,  # [N] batch vs per-pose segment (same arithmetic)
    "near": 1e-4,  # [N] distance to the feasibility boundary of the near-boundary cases
}

SOLVERS = list(qpsolvers.available_solvers)
C_NODE = np.array([0.193, 0.358, 0.642])  # paper Table 3 [m]
SPRING = 7  # column of the compliant actuator's spring branch
TAU_STAR = 5.0  # fixed spring tension [N] (eq. 4)


def _problem(pose: Pose | None = None):
    robot = load_example("eight_cable")
    pose = robot.pose if pose is None else pose
    kin = robot_kinematics(robot, pose)
    A = pose.to_frame(robot.actuator().A)
    u = (C_NODE - A) / np.linalg.norm(C_NODE - A)
    col = np.concatenate([u, np.cross(A - pose.position, u)])
    W = np.hstack([kin.W, col[:, None]])
    w = gravity_wrench(robot.platform.mass, robot.platform.center_of_mass, pose, robot.gravity)
    tmin = np.array([c.tension_min for c in robot.cables] + [0.0])
    tmax = np.array([c.tension_max for c in robot.cables] + [9.7])  # spring: 7.5 + 2.2 N
    names = [*kin.names, "spring_A"]
    return W, w, tmin, tmax, names


def _poses(n: int, seed: int = 0) -> list[Pose]:
    robot = load_example("eight_cable")
    rng = np.random.default_rng(seed)
    p0 = robot.pose.position
    return [
        Pose.from_euler(p0 + rng.uniform(-0.03, 0.03, 3), rng.uniform(-0.1, 0.1, 3))
        for _ in range(n)
    ]


@pytest.fixture(scope="module")
def prob():
    return _problem()


FIXED = {SPRING: TAU_STAR}


def _check_admissible(W, w, tmin, tmax, t, fixed=FIXED):
    assert np.abs(W @ t + w).max() <= TOL["admissible"]
    assert np.all(t >= tmin - TOL["admissible"])
    assert np.all(t <= tmax + TOL["admissible"])
    for j, v in (fixed or {}).items():
        assert abs(t[j] - v) <= TOL["admissible"]


def _independent_interval(W, w, tmin, tmax):
    """Feasible lambda interval along scipy's null vector, from scratch (no cdpr code)."""
    free = [j for j in range(W.shape[1]) if j != SPRING]
    b = -(w + W[:, SPRING] * TAU_STAR)
    tp = np.linalg.lstsq(W[:, free], b, rcond=None)[0]
    n = scipy_null_space(W[:, free])[:, 0]
    lo_j = np.where(n > 0, (tmin[free] - tp) / n, (tmax[free] - tp) / n)
    hi_j = np.where(n > 0, (tmax[free] - tp) / n, (tmin[free] - tp) / n)
    return lo_j.max(), hi_j.min()


# ---------------------------------------------------------------------------------------------
# QP: equality, bounds, residual; agreement between solvers


@pytest.mark.parametrize("objective", OBJECTIVES)
@pytest.mark.parametrize("solver", SOLVERS)
def test_qp_satisfies_equality_bounds_and_wrench(prob, solver, objective):
    W, w, tmin, tmax, names = prob
    weights = np.linspace(1.0, 3.0, 8) if objective == "weighted" else None
    r = distribute(W, w, tmin, tmax, FIXED, objective=objective, weights=weights,
                   solver=solver, names=names, exact=False)
    assert r.feasible, r.reason
    assert r.reason == ""
    assert r.solver == solver and r.objective == objective
    _check_admissible(W, w, tmin, tmax, r.tensions)
    assert r.residual <= TOL["admissible"] and r.violation <= TOL["admissible"]
    assert not r.tensions.flags.writeable


@pytest.mark.parametrize("fixed", [FIXED, None], ids=["one_free", "two_free"])
@pytest.mark.parametrize("objective", OBJECTIVES)
def test_solvers_agree(prob, objective, fixed):
    W, w, tmin, tmax, _ = prob
    weights = np.linspace(3.0, 1.0, 8) if objective == "weighted" else None
    sols = {
        s: distribute(W, w, tmin, tmax, fixed, objective=objective, weights=weights, solver=s, exact=False)
        for s in SOLVERS
    }
    first = sols[SOLVERS[0]]
    for s, r in sols.items():
        assert r.feasible, (s, r.reason)
        np.testing.assert_allclose(r.tensions, first.tensions, rtol=0, atol=TOL["agree"],
                                   err_msg=s)


# ---------------------------------------------------------------------------------------------
# Closed forms (eqs. 2, 5) against the QP where no bound is active


@pytest.mark.parametrize("solver", SOLVERS)
def test_mid_range_objective_equals_improved_closed_form(prob, solver):
    W, w, _, _, _ = prob
    tmin = np.array([1.0] * 7 + [0.0])
    tmax = np.array([20.0] * 7 + [9.7])
    cf = closed_form(W, w, FIXED, reference=(tmin + tmax) / 2)
    # premise: no bound active at the closed form (checked, not assumed)
    assert np.min(np.minimum(cf.particular - tmin, tmax - cf.particular)) > 1.0
    assert cf.particular[SPRING] == TAU_STAR
    r = distribute(W, w, tmin, tmax, FIXED, objective="reference", solver=solver, exact=False)
    assert r.feasible, r.reason
    np.testing.assert_allclose(r.tensions, cf.particular, rtol=0, atol=TOL["exact"])


@pytest.mark.parametrize("solver", SOLVERS)
def test_min_norm_equals_pseudo_inverse_when_no_bound_active(prob, solver):
    W, w, _, _, _ = prob
    tmin, tmax = np.full(8, -50.0), np.full(8, 50.0)
    for fixed in (FIXED, None):
        cf = closed_form(W, w, fixed)
        r = distribute(W, w, tmin, tmax, fixed, solver=solver, exact=False)
        assert r.feasible, r.reason
        np.testing.assert_allclose(r.tensions, cf.particular, rtol=0, atol=TOL["exact"])
    # without fixed tensions this is the paper's -A^+ W of eq. 2
    np.testing.assert_allclose(closed_form(W, w).particular, -np.linalg.pinv(W) @ w,
                               rtol=0, atol=1e-12)


def test_closed_form_structure(prob):
    W, w, _, _, _ = prob
    cf = closed_form(W, w, FIXED)
    assert cf.rank == 6 and cf.null_space.shape == (8, 1)
    assert cf.residual <= 1e-12
    np.testing.assert_allclose(W @ cf.null_space, 0.0, atol=1e-12)
    assert cf.null_space[SPRING, 0] == 0.0
    t = cf.tensions([3.0])
    assert np.abs(W @ t + w).max() <= 1e-12 and t[SPRING] == TAU_STAR
    # the particular solution is orthogonal to the null space (minimum norm on the free cables)
    assert abs(cf.null_space[:, 0] @ cf.particular) <= 1e-12
    assert closed_form(W, w).null_space.shape == (8, 2)


# ---------------------------------------------------------------------------------------------
# Exact segment


def test_segment_matches_independent_interval(prob):
    W, w, tmin, tmax, _ = prob
    seg = feasible_segment(W, w, tmin, tmax, FIXED)
    lo, hi = _independent_interval(W, w, tmin, tmax)
    # scipy's null vector may have the other sign
    assert (abs(seg.lambda_min - lo) < 1e-9 and abs(seg.lambda_max - hi) < 1e-9) or (
        abs(seg.lambda_min + hi) < 1e-9 and abs(seg.lambda_max + lo) < 1e-9
    )
    assert seg.feasible and seg.reason == 0 and seg.margin > 0
    for t in (seg.tensions_min, seg.tensions_max):
        _check_admissible(W, w, tmin, tmax, t)
    # each end touches the bound of the cable named as its limit
    for t, j in ((seg.tensions_min, seg.limit_low), (seg.tensions_max, seg.limit_high)):
        assert min(abs(t[j] - tmin[j]), abs(t[j] - tmax[j])) <= 1e-9


@pytest.mark.parametrize("solver", SOLVERS)
def test_segment_ends_equal_qp_extremes(prob, solver):
    """The QP closest to a reference far beyond one end returns that end of the segment."""
    W, w, tmin, tmax, _ = prob
    seg = feasible_segment(W, w, tmin, tmax, FIXED)
    for lam, t_end in ((seg.lambda_min - 1e3, seg.tensions_min),
                       (seg.lambda_max + 1e3, seg.tensions_max)):
        r = distribute(W, w, tmin, tmax, FIXED, objective="reference",
                       reference=seg.tensions(lam), solver=solver, exact=False)
        assert r.feasible, r.reason
        np.testing.assert_allclose(r.tensions, t_end, rtol=0, atol=TOL["agree"])


def test_segment_margin_is_the_max_min_clearance(prob):
    W, w, tmin, tmax, _ = prob
    seg = feasible_segment(W, w, tmin, tmax, FIXED)
    lam = np.linspace(seg.lambda_min - 5, seg.lambda_max + 5, 200_001)
    t = seg.tensions(lam)
    clearance = np.minimum(t - tmin, tmax - t).min(axis=1)
    step = lam[1] - lam[0]
    assert clearance.max() <= seg.margin + 1e-12
    assert clearance.max() >= seg.margin - step  # |n_j| <= 1: clearance is 1-Lipschitz
    t_star = seg.tensions(seg.lambda_margin)
    assert abs(np.minimum(t_star - tmin, tmax - t_star).min() - seg.margin) <= 1e-12
    # the QP solvers report the same exact margin
    assert abs(distribute(W, w, tmin, tmax, FIXED).margin - seg.margin) <= 1e-12


def test_batch_segment_equals_per_pose():
    poses = _poses(40)
    probs = [_problem(p) for p in poses]
    W = np.stack([p[0] for p in probs])
    w = np.stack([p[1] for p in probs])
    tmin, tmax = probs[0][2], probs[0][3]
    tau = np.linspace(3.0, 7.0, len(poses))[:, None]
    batch = feasible_segment(W, w, tmin, tmax, ([SPRING], tau), chunk=7)  # several chunks
    assert batch.lambda_min.shape == (40,) and batch.particular.shape == (40, 8)
    for i in range(len(poses)):
        one = feasible_segment(W[i], w[i], tmin, tmax, {SPRING: float(tau[i, 0])})
        for f in ("lambda_min", "lambda_max", "margin", "lambda_margin", "particular",
                  "direction"):
            np.testing.assert_allclose(getattr(batch, f)[i], getattr(one, f), rtol=0,
                                       atol=TOL["batch"], err_msg=f)
        for f in ("feasible", "reason", "limit_low", "limit_high"):
            assert getattr(batch, f)[i] == getattr(one, f), f
        np.testing.assert_allclose(W[i] @ batch.particular[i] + w[i], 0.0, atol=1e-12)
        np.testing.assert_allclose(W[i] @ batch.direction[i], 0.0, atol=1e-12)
    assert batch.feasible.any()


def test_batch_per_pose_bounds():
    W, w, tmin, tmax, _ = _problem()
    Wb, wb = np.stack([W, W]), np.stack([w, w])
    tmax2 = np.stack([tmax, np.where(np.arange(8) < 7, 2.0, 9.7)])
    seg = feasible_segment(Wb, wb, tmin, tmax2, ([SPRING], [TAU_STAR]))
    assert seg.feasible.tolist() == [True, False]
    assert seg.reason_text(1).startswith("bound ")


# ---------------------------------------------------------------------------------------------
# Infeasibility is an answer, reported identically by every method


def _all_methods(W, w, tmin, tmax, fixed, names=None):
    out = {s: distribute(W, w, tmin, tmax, fixed, solver=s, exact=False, names=names).feasible
           for s in SOLVERS}
    out |= {f"{s}/reference": distribute(W, w, tmin, tmax, fixed, objective="reference",
                                         solver=s, exact=False).feasible for s in SOLVERS}
    k = 0 if fixed is None else len(fixed)
    if W.shape[1] - 6 - k == 1:
        out["segment"] = bool(feasible_segment(W, w, tmin, tmax, fixed).feasible)
    return out


def test_wrench_far_too_large_is_infeasible(prob):
    """|f_z| = 1e4 N, while 8 cables of at most 95 N give at most 8 * 95 = 760 N along z."""
    W, _, tmin, tmax, names = prob
    big = np.array([0.0, 0.0, -1e4, 0.0, 0.0, 0.0])
    assert 8 * tmax.max() < 1e4
    for fixed in (FIXED, None):
        res = _all_methods(W, big, tmin, tmax, fixed, names)
        assert not any(res.values()), res
    r = distribute(W, big, tmin, tmax, FIXED, names=names)
    assert r.reason.startswith("bound ") and r.margin < 0
    r2 = distribute(W, big, tmin, tmax, None, names=names)
    assert r2.reason.startswith("bound ") and r2.margin < 0


def test_tmax_too_small_is_infeasible(prob):
    """With t <= 0.1 N on the 7 cables, their lift is <= 0.7 N; the spring's 5 N gives
    5 u_z < 2.5 N; together below EE1's weight 0.4 * 9.81 = 3.92 N."""
    W, w, _, _, _ = prob
    tmin, tmax = np.zeros(8), np.array([0.1] * 7 + [9.7])
    assert 0.7 + TAU_STAR * W[2, SPRING] < -w[2]
    res = _all_methods(W, w, tmin, tmax, FIXED)
    assert not any(res.values()), res


def test_fixed_tension_outside_its_bounds(prob):
    W, w, tmin, tmax, names = prob
    res = _all_methods(W, w, tmin, tmax, {SPRING: 12.0}, names)
    assert not any(res.values()), res
    r = distribute(W, w, tmin, tmax, {SPRING: 12.0}, names=names)
    assert r.reason.startswith("bound 7 (spring_A)")
    seg = feasible_segment(W, w, tmin, tmax, {SPRING: 12.0})
    assert seg.reason == 2 and seg.reason_text(names=names).startswith("bound 7 (spring_A)")


@pytest.mark.parametrize("sign", [+1, -1], ids=["feasible_by_1e-4", "infeasible_by_1e-4"])
def test_near_boundary(prob, sign):
    """Shrink every bound by s: the margin drops by exactly s (each clearance does)."""
    W, w, tmin, tmax, _ = prob
    d0 = feasible_segment(W, w, tmin, tmax, FIXED).margin
    s = d0 - sign * TOL["near"]
    lo, hi = tmin + s, tmax - s
    seg = feasible_segment(W, w, lo, hi, FIXED)
    assert abs(seg.margin - sign * TOL["near"]) <= 1e-12
    a, b = _independent_interval(W, w, lo, hi)
    if sign > 0:
        assert a < b  # independent proof of feasibility: a non-empty interval
        t = seg.tensions(seg.lambda_margin)
        assert np.all(t >= lo + 0.99 * TOL["near"]) and np.all(t <= hi - 0.99 * TOL["near"])
    else:
        assert a > b  # independent proof of infeasibility: the interval is empty
    res = _all_methods(W, w, lo, hi, FIXED)
    assert all(v == (sign > 0) for v in res.values()), res


@pytest.mark.parametrize("sign", [+1, -1], ids=["feasible_by_1e-4", "infeasible_by_1e-4"])
def test_near_boundary_two_free_redundancies(prob, sign):
    """No fixed tension (r = 2): the margin from an independent LP, every QP solver both sides."""
    W, w, tmin, tmax, _ = prob
    # max d  s.t.  W t + w = 0,  tmin + d <= t <= tmax - d   (variables t (8), d)
    c = np.zeros(9)
    c[-1] = -1.0
    A_ub = np.block([[-np.eye(8), np.ones((8, 1))], [np.eye(8), np.ones((8, 1))]])
    lp = linprog(c, A_ub=A_ub, b_ub=np.concatenate([-tmin, tmax]),
                 A_eq=np.hstack([W, np.zeros((6, 1))]), b_eq=-w,
                 bounds=[(None, None)] * 9, method="highs")
    assert lp.status == 0
    s = -lp.fun - sign * TOL["near"]
    lo, hi = tmin + s, tmax - s
    got = {sv: distribute(W, w, lo, hi, solver=sv, exact=False) for sv in SOLVERS}
    assert all(r.feasible == (sign > 0) for r in got.values()), {
        sv: r.reason for sv, r in got.items()}
    if sign < 0:
        for r in got.values():
            assert r.reason.startswith("bound ")
            assert abs(r.margin + TOL["near"]) <= 1e-6


def test_wrench_outside_span_of_cables():
    """Cables through O' (no moment arms) cannot resist a pure moment."""
    rng = np.random.default_rng(1)
    U = rng.normal(size=(3, 8))
    W = np.vstack([U / np.linalg.norm(U, axis=0), np.zeros((3, 8))])
    w = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 1.0])
    tmin, tmax = np.zeros(8), np.full(8, 100.0)
    for s in SOLVERS:
        r = distribute(W, w, tmin, tmax, FIXED, solver=s, exact=False)
        assert not r.feasible and "wrench outside the span" in r.reason
    cf = closed_form(W, w, FIXED)
    assert cf.rank == 3 and cf.residual > 0.5
    seg = feasible_segment(W, w, tmin, tmax, FIXED)
    assert not seg.feasible and seg.reason == 3


def test_strict_and_require_raise(prob):
    W, w, tmin, tmax, _ = prob
    big = np.array([0.0, 0.0, -1e4, 0.0, 0.0, 0.0])
    with pytest.raises(InfeasibleTensionError) as err:
        distribute(W, big, tmin, tmax, FIXED, strict=True)
    assert err.value.reason.startswith("bound ")
    r = distribute(W, big, tmin, tmax, FIXED)
    with pytest.raises(InfeasibleTensionError):
        r.require()
    ok = distribute(W, w, tmin, tmax, FIXED, strict=True)
    assert ok.require() is ok


# ---------------------------------------------------------------------------------------------
# Bad input


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"W": np.zeros((5, 8))}, "W"),
        ({"W": np.full((6, 8), np.nan)}, "W"),
        ({"w": np.array([0, 0, np.nan, 0, 0, 0])}, "w"),
        ({"w": np.zeros(5)}, "w"),
        ({"tmin": np.full(8, 10.0), "tmax": np.full(8, 5.0)}, "tmin"),
        ({"tmin": np.zeros(7)}, "tmin"),
        ({"tmax": np.array([np.inf] * 8)}, "tmax"),
        ({"fixed": {8: 5.0}}, "fixed"),
        ({"fixed": {-1: 5.0}}, "fixed"),
        ({"fixed": ([7, 7], [5.0, 5.0])}, "fixed"),
        ({"fixed": ([7], [np.nan])}, "fixed"),
        ({"fixed": [7, 5.0]}, "fixed"),
        ({"objective": "weighted"}, "weights"),
        ({"objective": "weighted", "weights": -np.ones(8)}, "weights"),
        ({"reference": np.ones(8)}, "reference"),
        ({"tol": 0.0}, "tol"),
        ({"names": ["a"]}, "names"),
    ],
)
def test_bad_input_raises_named_error(prob, kwargs, name):
    W, w, tmin, tmax, _ = prob
    args = {"W": W, "w": w, "tmin": tmin, "tmax": tmax, "fixed": FIXED, **kwargs}
    with pytest.raises(InvalidInputError) as err:
        distribute(**args)
    assert err.value.name == name
    assert name in str(err.value) and "expected" in str(err.value)


@pytest.mark.parametrize("bad", ["not_a_solver", "gurobi_unlikely", 3])
def test_unknown_solver(prob, bad):
    W, w, tmin, tmax, _ = prob
    with pytest.raises(UnknownMethodError) as err:
        distribute(W, w, tmin, tmax, FIXED, solver=bad)
    msg = str(err.value)
    assert err.value.name == "solver" and "pip install qpsolvers[" in msg
    assert all(s in msg for s in SOLVERS)


def test_unknown_objective(prob):
    W, w, tmin, tmax, _ = prob
    with pytest.raises(UnknownMethodError):
        distribute(W, w, tmin, tmax, FIXED, objective="max-norm")


def test_segment_bad_input(prob):
    W, w, tmin, tmax, _ = prob
    with pytest.raises(InvalidInputError, match="m - 6 - k == 1"):
        feasible_segment(W, w, tmin, tmax)  # two free redundancies
    with pytest.raises(InvalidInputError) as err:
        feasible_segment(np.stack([W, W]), np.zeros((3, 6)), tmin, tmax, FIXED)
    assert err.value.name == "w"
    with pytest.raises(InvalidInputError) as err:
        feasible_segment(np.stack([W, W]), np.stack([w, w]), tmin, tmax, ([SPRING], [[1.0]]))
    assert err.value.name == "fixed"
    with pytest.raises(InvalidInputError) as err:
        feasible_segment(np.stack([W, W]), np.stack([w, w]), np.zeros((3, 8)), tmax, FIXED)
    assert err.value.name == "tmin"
    with pytest.raises(InvalidInputError) as err:
        closed_form(W, w, {9: 1.0})
    assert err.value.name == "fixed"


def _outcome(**args):
    """``distribute``'s answer, or the (type, argument, expectation) of the error it raised."""
    try:
        r = distribute(**args)
    except InvalidInputError as err:
        return type(err), err.name, err.expected
    return np.asarray(r.tensions), r.feasible, r.reason, r.residual, r.violation, r.margin


def _as_lists(args):
    return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in args.items()}


@pytest.mark.parametrize(
    "kwargs",
    [
        {},
        {"W": np.vstack([np.full((1, 8), np.inf), -np.full((1, 8), np.inf), np.ones((4, 8))])},
        {"w": np.array([np.inf, -np.inf, 0, 0, 0, 0])},
        {"tmin": np.array([-np.inf, np.inf] * 4)},
        {"tmax": np.full(8, 1e308)},  # finite, but the sum overflows: the full checks accept
        {"tmin": np.full(8, 50.0)},
        {"fixed": {True: 5.0}},
        {"fixed": {np.int64(SPRING): TAU_STAR}},
        {"fixed": {SPRING: 5}},
        {"fixed": {SPRING: float("nan")}},
        {"fixed": {SPRING: float("inf")}},
        {"fixed": {9: 5.0}},
        {"fixed": {}},
    ],
)
def test_fast_input_checks_are_the_full_checks(prob, kwargs):
    """Finite float64 arrays and ``{int: float}`` fixed tensions take the fast checks; the same
    problem as Python lists (and object arrays) takes the full ones: same answer, or the
    same error (type, argument and expectation)."""
    W, w, tmin, tmax, _ = prob
    args = {"W": W, "w": w, "tmin": tmin, "tmax": tmax, "fixed": FIXED, **kwargs}
    # C-ordered, as np.asarray makes a list (numpy's sums follow the memory layout)
    args = {k: np.ascontiguousarray(v) if isinstance(v, np.ndarray) else v
            for k, v in args.items()}
    with warnings.catch_warnings():  # the fast checks warn of nothing (overflow, inf - inf)
        warnings.simplefilter("error", RuntimeWarning)
        fast = _outcome(**args)
    for other in (_as_lists(args),
                  {k: (v.astype(object) if isinstance(v, np.ndarray) else v)
                   for k, v in args.items()}):
        full = _outcome(**other)
        assert len(fast) == len(full)
        for a, b in zip(fast, full, strict=True):
            if isinstance(a, np.ndarray):
                np.testing.assert_array_equal(a, b)
            elif isinstance(a, float) and np.isnan(a):
                assert np.isnan(b)
            else:
                assert a == b
