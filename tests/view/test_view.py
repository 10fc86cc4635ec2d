"""The 3-D view: drawn coordinates are the kinematics', colours follow the tensions, CLI PNG."""

import numpy as np
import pytest
from matplotlib.colors import to_rgba

from cdpr import InvalidInputError, Pose, load_example, robot_kinematics
from cdpr.cli import main
from cdpr.figures import plt
from cdpr.statics import solve_robot
from cdpr.view.robot3d import overlay_robot, plot_robot


def _lines(fig):
    ax = fig.axes[0]
    return {ln.get_gid(): ln for ln in ax.get_lines() if ln.get_gid()}


def test_cable_segments_are_the_kinematics_anchors_and_attachments():
    robot = load_example("eight_cable")
    pose = Pose.from_euler([0.36, 0.45, 0.6], [0.05, -0.03, 0.1])
    fig = plot_robot(robot, pose, lE=0.15)
    lines = _lines(fig)
    kin = robot_kinematics(robot, pose)
    for i, c in enumerate(robot.cables):
        xs, ys, zs = lines[f"cable:{c.name}"].get_data_3d()
        start, end = np.array([xs[0], ys[0], zs[0]]), np.array([xs[1], ys[1], zs[1]])
        np.testing.assert_allclose(start, c.anchor, atol=1e-12)
        # the attachment is O' + p_i, with p_i the kinematics' moment arm
        np.testing.assert_allclose(end, pose.position + kin.moment_arms[i], atol=1e-12)
        assert np.linalg.norm(start - end) == pytest.approx(kin.lengths[i], abs=1e-12)
    eq = solve_robot(robot, pose, lE=0.15)
    st = eq.state
    a = robot.actuators[0]
    xs, ys, zs = lines["winch:compliant"].get_data_3d()
    np.testing.assert_allclose([xs[0], ys[0], zs[0]], a.B, atol=1e-12)
    np.testing.assert_allclose([xs[1], ys[1], zs[1]], np.ravel(st.C), atol=1e-9)
    xs, ys, zs = lines["spring:compliant"].get_data_3d()
    np.testing.assert_allclose([xs[1], ys[1], zs[1]], pose.to_frame(a.A), atol=1e-12)
    # the plain cable ends at D = E + lE V on the rod
    xs, ys, zs = lines["plain:compliant"].get_data_3d()
    D = pose.to_frame(a.E) + 0.15 * (pose.rotation @ a.rod_axis)
    np.testing.assert_allclose([xs[1], ys[1], zs[1]], D, atol=1e-9)
    xs, ys, zs = lines["rod:compliant"].get_data_3d()
    assert np.hypot.reduce(np.diff([xs, ys, zs], axis=1).ravel()) == pytest.approx(a.rod_length)
    plt.close(fig)


def test_colours_map_tensions_monotonically():
    robot = load_example("cogiro")
    fig = plot_robot(robot)
    sm = fig.tension_mappable
    eq = solve_robot(robot)
    lines = _lines(fig)
    t = np.array([eq.cable(c.name).tension for c in robot.cables])
    assert np.all(np.isfinite(t))
    for c, ti in zip(robot.cables, t, strict=True):
        assert to_rgba(lines[f"cable:{c.name}"].get_color()) == pytest.approx(sm.to_rgba(ti))
    # the colour bar's normalisation is increasing in the tension and spans the tensions
    order = np.argsort(t)
    s = sm.norm(t[order])
    assert np.all(np.diff(s) >= 0) and s[0] == pytest.approx(0) and s[-1] == pytest.approx(1)
    assert len(fig.axes) == 2  # the 3-D axes and the colour bar
    plt.close(fig)


def test_actuator_only_robot_and_overlay():
    robot = load_example("sensors2018")
    fig = plot_robot(robot, lE=0.2)
    gids = set(_lines(fig))
    assert {"winch:compliant", "spring:compliant", "plain:compliant", "rod:compliant"} <= gids
    plt.close(fig)
    fig, ax = plt.subplots()
    segs = overlay_robot(ax, "eight_cable", plane="xz", lE=0.15)
    lines = {ln.get_gid(): ln for ln in ax.get_lines()}
    c = load_example("eight_cable").cables[0]
    x, z = lines[f"cable:{c.name}"].get_data()
    assert (x[0], z[0]) == (c.anchor[0], c.anchor[2])
    assert len(segs.segments) == 7 + 3 and "EE1" in lines
    with pytest.raises(InvalidInputError, match="plane"):
        overlay_robot(ax, "eight_cable", plane="xx")
    plt.close(fig)


def test_cli_show_plot_writes_png(tmp_path, capsys):
    out = tmp_path / "robot.png"
    assert main(["show", "eight_cable", "--plot", str(out), "--lE", "0.15"]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert str(out) in capsys.readouterr().out


def test_overlay_on_a_workspace_slice(tmp_path):
    from cdpr.workspace import PoseGrid, compute_map, plot_map

    robot = load_example("cogiro")
    wmap = compute_map(robot, PoseGrid.slice(robot, "z", 2.0, 2.0))
    fig = plot_map(wmap)
    ax = fig.axes[0]
    segs = overlay_robot(ax, robot, plane="xy")
    lines = {ln.get_gid(): ln for ln in ax.get_lines() if ln.get_gid()}
    kin = robot_kinematics(robot)
    for i, c in enumerate(robot.cables):
        x, y = lines[f"cable:{c.name}"].get_data()
        np.testing.assert_allclose([x[1], y[1]], (robot.pose.position + kin.moment_arms[i])[:2],
                                   atol=1e-12)
    assert len(segs.segments) == 8
    fig.savefig(tmp_path / "slice.png")
    plt.close(fig)


def test_robot_over_a_hull_surface_and_a_planar_polygon(tmp_path):
    from cdpr.view import plot_hull
    from cdpr.workspace import planar_hull, robot_hull

    robot = load_example("cogiro")
    hull = robot_hull(robot, robot.pose.position, depth=1, tol=0.05, length=4.0)
    fig = plot_hull(hull, robot, path=tmp_path / "hull.png")
    ax = fig.axes[0]
    surf = [c for c in ax.collections if c.get_gid() == "hull"]
    assert len(surf) == 1 and fig.hull_artist is surf[0]
    fig.canvas.draw()
    assert len(surf[0].get_paths()) == len(hull.faces)  # one drawn triangle per face
    lines = {ln.get_gid() for ln in ax.get_lines()}
    assert {f"cable:{c.name}" for c in robot.cables} <= lines
    lo, hi = hull.vertices.min(axis=0), hull.vertices.max(axis=0)  # the hull is in view
    assert ax.get_xlim()[0] <= lo[0] and ax.get_xlim()[1] >= hi[0]
    assert ax.get_zlim()[0] <= lo[2] and ax.get_zlim()[1] >= hi[2]
    assert (tmp_path / "hull.png").stat().st_size > 0
    plt.close(fig)

    planar = load_example("planar4")
    poly = planar_hull(planar, [0.0, 0.0], rays=32, tol=1e-3, length=1.0)
    fig = plot_hull(poly, planar)
    ax = fig.axes[0]
    patch = [p for p in ax.patches if p.get_gid() == "hull"]
    assert len(patch) == 1
    np.testing.assert_allclose(patch[0].get_xy()[:-1], poly.vertices, atol=1e-12)
    lines = {ln.get_gid(): ln for ln in ax.get_lines() if ln.get_gid()}
    kin = robot_kinematics(planar)
    for i, c in enumerate(planar.cables):  # the robot is drawn in the polygon's plane
        x, y = lines[f"cable:{c.name}"].get_data()
        np.testing.assert_allclose([x[1], y[1]], (planar.pose.position + kin.moment_arms[i])[:2],
                                   atol=1e-12)
    plt.close(fig)


def test_plot_hull_rejects_a_non_hull():
    with pytest.raises(InvalidInputError, match="hull"):
        from cdpr.view import plot_hull

        plot_hull(object(), "cogiro")


def test_robot_segments_refuses_a_pose_for_an_equilibrium():
    """A careless call with a Pose (not its equilibrium) gets a typed error naming the argument."""
    from cdpr.view.robot3d import robot_segments

    robot = load_example("cogiro")
    with pytest.raises(InvalidInputError, match="equilibrium"):
        robot_segments(robot, robot.pose)
