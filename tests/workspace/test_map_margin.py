"""The map's margin and its colour bar are the capacity margin of every other path (docs/model.md).

Oracle: the whole-robot equilibrium (:func:`solve_robot`, the path of ``cdpr tensions``) at the
same poses, and scipy's HiGHS LP written here on the wrench of the ordinary cables with the
spring branch fixed at ``solve_robot``'s tension.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linprog

from cdpr import Pose, load_example
from cdpr.statics.equilibrium import solve_robot
from cdpr.workspace import PoseGrid, compute_map, plot_map


def _lp_margin(W, w, lo, hi, k, tau):
    """max s: W_F t_F = -(w + W_k tau), lo + s <= t_F <= hi - s (the ordinary cables only)."""
    nf = k
    b = -w - W[:, k] * tau
    A_ub = np.block([[-np.eye(nf), np.ones((nf, 1))], [np.eye(nf), np.ones((nf, 1))]])
    res = linprog(np.r_[np.zeros(nf), -1.0], A_ub=A_ub, b_ub=np.r_[-lo, hi],
                  A_eq=np.hstack([W[:, :k], np.zeros((6, 1))]), b_eq=b,
                  bounds=[(None, None)] * (nf + 1), method="highs")
    assert res.status == 0
    return float(res.x[-1])


@pytest.fixture(scope="module")
def eight_map():
    robot = load_example("eight_cable")
    grid = PoseGrid.slice(robot, "z", 0.622, 0.06)
    return robot, grid, compute_map(robot, grid, lE=0.2, progress=False)


def test_the_map_margin_is_the_whole_robots_and_the_lps(eight_map):
    robot, grid, wmap = eight_map
    P = grid.poses()
    feas, margin = wmap.feasible.ravel(), wmap.margin.ravel()
    picked = np.flatnonzero(feas)[:: max(1, int(feas.sum()) // 6)]
    assert picked.size >= 3
    for i in picked:
        eq = solve_robot(robot, Pose(P[i, :3], P[i, 3:12].reshape(3, 3).T), lE=0.2)
        assert eq.feasible
        assert eq.margin == pytest.approx(margin[i], abs=1e-9)
        nc = len(robot.cables)
        ref = _lp_margin(eq.W, eq.w, np.array([c.tension_min for c in robot.cables]),
                         np.array([c.tension_max for c in robot.cables]), nc,
                         float(eq.tensions[nc]))
        assert eq.margin == pytest.approx(ref, abs=1e-6)
        # the spring's clearance to its range has its own name and is not the margin
        assert eq.spring_clearance != pytest.approx(eq.margin)


def test_the_colour_bar_shows_the_capacity_margin(eight_map):
    wmap = eight_map[2]
    fig = plot_map(wmap)
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert "capacity margin [N]" in labels
    im = fig.axes[0].get_images()[-1]
    shown = np.asarray(im.get_array(), dtype=float).T.ravel()
    expected = np.where(wmap.feasible.ravel(), wmap.margin.ravel(), np.nan)
    np.testing.assert_array_equal(np.isnan(shown), np.isnan(expected))
    np.testing.assert_allclose(shown[~np.isnan(shown)], expected[~np.isnan(expected)])
