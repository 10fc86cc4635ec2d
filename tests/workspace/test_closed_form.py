"""Pott's closed-form criteria and the hull's vertex placement, against independent numpy / HiGHS.

The published value: WiPy's unit example (WireX, github.com/gldkhoward/WireX, README.md, commit
8a0db466: ``applyModel("IPAnema1Design"); calculateWorkspace(); calculateWorkspaceProperties()``
gives volume 5.731436529861277 m^3, surface 17.789244457956457 m^2). Its settings, read from
WireX's sources: IPAnema1Design's geometry (frame 4 x 3 x 2 m, flat platform 0.12 x 0.12 m, the
numbers of tests/interop/data/IPAnema.wcrfx), no pulleys, force limits 1..10 N, zero wrench,
closed-form distribution with the feasible test, centre (0, 0, 1), identity orientation,
IterationDepth 3, eps 1e-4, searchMax 12, the vertex at the final bracket's midpoint.
"""

from __future__ import annotations

import numpy as np
import pytest
from closed_form_reference import improved_closed_form as _improved
from closed_form_reference import pott_closed_form as _pott
from scipy.optimize import linprog

from cdpr.cable import Cable
from cdpr.errors import InvalidInputError
from cdpr.io.examples import load_example
from cdpr.pose import Pose
from cdpr.robot import Platform, Robot
from cdpr.statics.wrench import robot_wrench_matrices
from cdpr.tensions.closed_batch import closed_form_tensions
from cdpr.workspace.closed_form import ClosedFormFeasible, ImprovedClosedFormFeasible
from cdpr.workspace.hull import ray_hull, robot_hull


@pytest.fixture(scope="module")
def ipanema():
    """WireX's IPAnema1Design (WireLib/GeometryGenerator.cpp): frame 4 x 3 x 2 m, platform 0.12 m."""
    corners = [(-1, 1), (1, 1), (1, -1), (-1, -1)]
    anchors = [(2.0 * x, 1.5 * y, z) for z in (2.0, 0.0) for x, y in corners]
    attach = [(0.06 * x, 0.06 * y, 0.0) for _ in (0, 1) for x, y in corners]
    cables = tuple(Cable(f"c{i}", np.array(a), np.array(b), tension_min=1.0, tension_max=10.0)
                   for i, (a, b) in enumerate(zip(anchors, attach, strict=True)))
    pose = Pose(np.array([0.0, 0.0, 1.0]), np.eye(3))
    return Robot("IPAnema1Design", cables, Platform(1.0, np.zeros(3), np.eye(3), pose))


def _poses(points):
    P = np.zeros((len(points), 12))
    P[:, :3] = points
    P[:, 3:] = np.eye(3).reshape(-1)
    return P


def test_wipy_hull_volume(ipanema):
    h = robot_hull(ipanema, [0, 0, 1], [ClosedFormFeasible(wrench=np.zeros(6))],
                   rotation=np.eye(3), depth=3, tol=1e-4, length=12.0, vertex="midpoint")
    assert h.volume == pytest.approx(5.731436529861277, rel=1e-9)
    assert h.surface == pytest.approx(17.789244457956457, rel=1e-9)
    assert len(h.radius) == 258


def _lp_feasible(W, w, lo, hi):
    res = linprog(np.zeros(W.shape[1]), A_eq=W, b_eq=-w, bounds=list(zip(lo, hi, strict=True)),
                  method="highs")
    return res.status == 0


def test_hull_inclusions(ipanema):
    # closed form inside improved inside wrench-feasible (the exact criterion), ray by ray
    import dataclasses

    from cdpr.workspace.criteria import WrenchFeasible

    weightless = dataclasses.replace(ipanema, gravity=np.zeros(3))
    kw = dict(rotation=np.eye(3), depth=2, tol=1e-3, length=12.0)
    cf, imp = (robot_hull(ipanema, [0, 0, 1], [c(wrench=np.zeros(6))], **kw)
               for c in (ClosedFormFeasible, ImprovedClosedFormFeasible))
    wf = robot_hull(weightless, [0, 0, 1], [WrenchFeasible()], **kw)
    assert np.all(cf.radius <= imp.radius + 1e-3) and np.all(imp.radius <= wf.radius + 1e-3)
    assert cf.volume < 0.7 * imp.volume
    assert imp.volume == pytest.approx(wf.volume, rel=1e-3)  # on this robot, the same hull


def test_tensions_against_numpy_and_lp(ipanema):
    rng = np.random.default_rng(3)
    P = _poses(rng.uniform([-1.8, -1.3, 0.1], [1.8, 1.3, 1.9], (60, 3)))
    W = robot_wrench_matrices(ipanema, P)
    w = rng.normal(0, 3, (60, 6)) * [1, 1, 1, 0.1, 0.1, 0.1]
    lo, hi = np.ones(8), np.full(8, 10.0)
    t1, f1 = closed_form_tensions(W, w, lo, hi)
    t2, f2 = closed_form_tensions(W, w, lo, hi, improved=True)
    n_cf = n_imp = 0
    for k in range(60):
        ref = _pott(W[k], w[k], lo, hi)
        np.testing.assert_allclose(t1[k], ref, atol=1e-9)
        assert f1[k] == bool(np.all((ref >= lo - 1e-9) & (ref <= hi + 1e-9)))
        ti, ok = _improved(W[k], w[k], lo, hi)
        assert f2[k] == ok
        if ok:
            np.testing.assert_allclose(t2[k], ti, atol=1e-8)
            np.testing.assert_allclose(W[k] @ t2[k] + w[k], 0, atol=1e-9)
        # inclusions: closed form => improved => some admissible distribution (HiGHS)
        assert not f1[k] or f2[k]
        assert not f2[k] or _lp_feasible(W[k], w[k], lo, hi)
        n_cf, n_imp = n_cf + f1[k], n_imp + f2[k]
    assert 0 < n_cf < n_imp < 60  # the sample exercises all three outcomes


def test_criteria_on_a_map_of_poses(ipanema):
    P = _poses(np.array([[0, 0, 1], [1.5, 1.0, 1.0], [1.9, 1.4, 1.9]]))
    cf = ClosedFormFeasible(wrench=np.zeros(6)).evaluate(ipanema, P)
    imp = ImprovedClosedFormFeasible(wrench=np.zeros(6)).evaluate(ipanema, P)
    assert cf[0] and imp[0] and not imp[2]
    assert np.all(imp >= cf)


def test_bad_inputs(ipanema):
    P = _poses(np.array([[0, 0, 1.0]]))
    with pytest.raises(InvalidInputError, match="wrench"):
        ClosedFormFeasible(wrench=np.zeros(3)).evaluate(ipanema, P)
    eight = load_example("eight_cable")  # a compliant actuator: its tension is not the closed form's
    with pytest.raises(InvalidInputError, match="no compliant actuator"):
        ClosedFormFeasible().evaluate(eight, _poses(eight.pose.position[None]))
    with pytest.raises(InvalidInputError, match="vertex"):
        robot_hull(ipanema, [0, 0, 1], [ClosedFormFeasible(wrench=np.zeros(6))], depth=0,
                   vertex="outside")


def test_vertex_midpoint_on_a_ball():
    # a ball of radius 0.7: the inside end is below it, within tol; the midpoint tol/2 further
    def inside(p):
        return np.linalg.norm(p, axis=1) <= 0.7
    a = ray_hull(inside, [0, 0, 0], depth=2, tol=1e-2, length=1.0)
    b = ray_hull(inside, [0, 0, 0], depth=2, tol=1e-2, length=1.0, vertex="midpoint")
    assert np.all((a.radius <= 0.7) & (a.radius > 0.7 - 1e-2))
    d = b.radius - a.radius
    assert np.all((d > 0) & (d <= 0.5e-2))
    c = ray_hull(inside, [0, 0, 0], depth=1, tol=1e-2, length=0.5, vertex="midpoint")
    assert np.all(c.clipped) and np.all(c.radius == 0.5)  # a clipped ray stays at the length
