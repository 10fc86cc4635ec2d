"""Planar hulls (ray bisection in the x-y plane): hand-computed polygons and a fine grid map."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from cdpr.errors import InvalidInputError
from cdpr.io import load_example
from cdpr.workspace import PoseGrid, WrenchFeasible, compute_map, planar_hull
from cdpr.workspace.hull2d import ray_polygon


def test_square_with_rays_through_its_corners_is_exact():
    # |x|, |y| <= 1 seen from the origin with 8 rays: the vertices are the 4 corners and the 4
    # mid-sides, so the polygon is the square itself: area 4, perimeter 8, centroid 0
    def inside(p):
        return np.all(np.abs(p) <= 1.0 + 1e-12, axis=1)

    h = ray_polygon(inside, [0.0, 0.0], rays=8, tol=1e-9, length=2.0)
    assert h.area == pytest.approx(4.0, abs=1e-8)
    assert h.perimeter == pytest.approx(8.0, abs=1e-8)
    assert np.allclose(h.centroid, 0.0, atol=1e-8)
    assert not h.clipped.any()


def test_disc_gives_the_inscribed_regular_polygon():
    # a disc of radius 0.7 centred at (1, 2), from an off-centre point: the polygon's vertices
    # are on the circle; from its centre, the regular N-gon: A = N/2 r^2 sin(2 pi / N)
    r, c, N = 0.7, np.array([1.0, 2.0]), 12

    def inside(p):
        return np.linalg.norm(p - c, axis=1) <= r

    h = ray_polygon(inside, c, rays=N, tol=1e-10, length=1.0)
    assert h.area == pytest.approx(0.5 * N * r**2 * np.sin(2 * np.pi / N), abs=1e-8)
    assert h.perimeter == pytest.approx(2 * N * r * np.sin(np.pi / N), abs=1e-8)
    assert np.allclose(h.centroid, c, atol=1e-8)
    off = ray_polygon(inside, c + np.array([0.3, -0.2]), rays=N, tol=1e-10, length=2.0)
    assert np.allclose(np.linalg.norm(off.vertices - c, axis=1), r, atol=1e-9)


@dataclass(frozen=True)
class InsideBox:
    """A test criterion: O' inside |x|, |y| <= half [m]."""

    half: float
    name: str = "inside box"

    def evaluate(self, robot, P):
        return np.all(np.abs(P[:, :2]) <= self.half, axis=1)


def test_planar_robot_polygon_against_a_fine_grid_map():
    robot = load_example("planar4")
    crit = [WrenchFeasible(), InsideBox(0.95)]  # the workspace inside the frame
    h = planar_hull(robot, [0.0, 0.0], crit, rays=256, tol=1e-5, length=1.5)
    assert not h.clipped.any()
    assert set(np.unique(h.decided)) <= {0, 1}
    n = 160
    step = 2.0 / n
    xs = -1.0 + step * (np.arange(n) + 0.5)
    mp = compute_map(robot, PoseGrid(xs, xs, np.array([0.0]), np.eye(3)), criteria=crit)
    grid_area = mp.feasible.sum() * step**2
    # cells cut by the boundary: at most sqrt(2) L / h + 4 of area h^2; the polygon's chords and
    # brackets: at most L (tol + longest edge)
    edges = np.linalg.norm(np.roll(h.vertices, -1, axis=0) - h.vertices, axis=1)
    bound = np.sqrt(2) * h.perimeter * step + 4 * step**2 + h.perimeter * (1e-5 + edges.max())
    assert abs(grid_area - h.area) <= bound
    # the grid's centroid agrees within the same resolution; the robot is symmetric in x
    X, Y = np.meshgrid(xs, xs, indexing="ij")
    f = mp.feasible[0, :, :, 0]
    assert np.allclose(h.centroid, [X[f].mean(), Y[f].mean()], atol=2 * step)
    assert abs(h.centroid[0]) < 1e-6


def test_polygon_errors():
    def inside(p):
        return np.linalg.norm(p, axis=1) < 1.0

    with pytest.raises(InvalidInputError, match="centre"):
        ray_polygon(inside, [2.0, 0.0])
    with pytest.raises(InvalidInputError, match="centre"):
        ray_polygon(inside, [0.0, 0.0, 0.0])
    with pytest.raises(InvalidInputError, match="rays"):
        ray_polygon(inside, [0.0, 0.0], rays=2)
    with pytest.raises(InvalidInputError, match="tol"):
        ray_polygon(inside, [0.0, 0.0], tol=0.0)
    with pytest.raises(InvalidInputError, match="angle"):
        planar_hull(load_example("planar4"), [0.0, 0.0], angle=float("nan"))
