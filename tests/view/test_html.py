"""The interactive HTML view: drawn coordinates are the kinematics', colours follow the tensions,
the page renders in headless Chromium without a script error, a missing plotly is a typed error.
"""

import shutil
import subprocess
import sys

import numpy as np
import pytest

from cdpr import InvalidInputError, Pose, load_example, robot_kinematics
from cdpr.cli import main
from cdpr.statics import solve_robot
from cdpr.view import PlotlyNotInstalledError, html_view

plotly = pytest.importorskip("plotly", reason="the interactive view needs the view extra (plotly)")

from cdpr.view.html import DIV_ID, plotly_figure  # noqa: E402


def _traces(fig):
    return {t.meta: t for t in fig.data}


def test_cables_rod_and_ee2_are_the_kinematics_and_the_equilibrium():
    robot = load_example("eight_cable")
    pose = Pose.from_euler([0.45, 0.53, 0.3], [0.05, -0.03, 0.1])
    tr = _traces(plotly_figure(robot, pose, lE=0.15))
    kin = robot_kinematics(robot, pose)
    for i, c in enumerate(robot.cables):
        t = tr[f"cable:{c.name}"]
        start, end = np.array([t.x[0], t.y[0], t.z[0]]), np.array([t.x[1], t.y[1], t.z[1]])
        np.testing.assert_allclose(start, c.anchor, atol=1e-12)
        np.testing.assert_allclose(end, pose.position + kin.moment_arms[i], atol=1e-12)
    eq = solve_robot(robot, pose, lE=0.15)
    a = robot.actuators[0]
    t = tr["winch:compliant"]
    np.testing.assert_allclose([t.x[0], t.y[0], t.z[0]], a.B, atol=1e-12)
    np.testing.assert_allclose([t.x[1], t.y[1], t.z[1]], np.ravel(eq.state.C), atol=1e-9)
    t = tr["spring:compliant"]
    np.testing.assert_allclose([t.x[1], t.y[1], t.z[1]], pose.to_frame(a.A), atol=1e-12)
    D = pose.to_frame(a.E) + 0.15 * (pose.rotation @ a.rod_axis)  # EE2 at lE along the rod
    t = tr["plain:compliant"]
    np.testing.assert_allclose([t.x[1], t.y[1], t.z[1]], D, atol=1e-9)
    t = tr["EE2:compliant"]
    np.testing.assert_allclose([t.x[0], t.y[0], t.z[0]], D, atol=1e-9)
    t = tr["rod:compliant"]
    assert np.linalg.norm(np.diff([t.x, t.y, t.z], axis=1)) == pytest.approx(a.rod_length)
    assert "EE1" in tr and "anchors" in tr


def test_colours_follow_the_tensions_on_the_colour_bar():
    from plotly.colors import sample_colorscale

    robot = load_example("cogiro")
    tr = _traces(plotly_figure(robot))
    eq = solve_robot(robot)
    t = np.array([eq.cable(c.name).tension for c in robot.cables])
    bar = tr["colorbar"].marker
    assert (bar.cmin, bar.cmax) == pytest.approx((t.min(), t.max()))
    lo, hi = robot.cables[int(np.argmin(t))].name, robot.cables[int(np.argmax(t))].name
    assert tr[f"cable:{lo}"].line.color == sample_colorscale("Viridis", [0.0])[0] == "rgb(68, 1, 84)"
    assert tr[f"cable:{hi}"].line.color == sample_colorscale("Viridis", [1.0])[0]
    for c, ti in zip(robot.cables, t, strict=True):  # each colour is the scale at its tension
        expected = sample_colorscale("Viridis", [(ti - t.min()) / (t.max() - t.min())])[0]
        assert tr[f"cable:{c.name}"].line.color == expected


def test_hull_surface_and_map_points(tmp_path):
    from cdpr.workspace import PoseGrid, compute_map, robot_hull

    robot = load_example("cogiro")
    hull = robot_hull(robot, robot.pose.position, depth=1, tol=0.05, length=4.0)
    wmap = compute_map(robot, PoseGrid.slice(robot, "z", 2.0, 1.0))
    tr = _traces(plotly_figure(robot, hull=hull, wmap=wmap))
    mesh = tr["hull"]
    assert len(mesh.i) == len(hull.faces)
    tri = np.stack([np.column_stack([mesh.x, mesh.y, mesh.z])[np.array(ix)]
                    for ix in (mesh.i, mesh.j, mesh.k)], axis=1)
    np.testing.assert_allclose(tri, hull.vertices[hull.faces], atol=1e-12)  # the same triangles
    pts = np.column_stack([tr["map"].x, tr["map"].y, tr["map"].z])
    feasible = wmap.grid.poses()[wmap.feasible.ravel(), :3]
    assert 0 < len(pts) == len(feasible)
    np.testing.assert_allclose(pts, feasible, atol=0)
    few = _traces(plotly_figure(robot, wmap=wmap, max_points=10))["map"]
    assert 0 < len(few.x) <= 10


def test_bad_inputs_are_typed_errors(tmp_path):
    with pytest.raises(InvalidInputError, match="path"):
        html_view("cogiro", path=tmp_path / "robot.png")
    with pytest.raises(InvalidInputError, match="wmap"):
        plotly_figure("cogiro", wmap=object())
    with pytest.raises(InvalidInputError, match="hull"):
        plotly_figure("cogiro", hull=object())
    with pytest.raises(InvalidInputError, match="max_points"):
        plotly_figure("cogiro", max_points=0)


def test_missing_plotly_names_the_extra(monkeypatch):
    for name in [m for m in sys.modules if m == "plotly" or m.startswith("plotly.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "plotly", None)  # import plotly now raises ImportError
    with pytest.raises(PlotlyNotInstalledError, match=r"cdpr\[view\]"):
        html_view("cogiro", path="unused.html")
    assert issubclass(PlotlyNotInstalledError, ImportError)


def _chromium(url, tmp_path):
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        pytest.skip("no chromium on PATH (Debian's package; .ci/run installs it when missing)")
    run = subprocess.run(
        [exe, "--headless", "--disable-gpu", "--no-sandbox", "--enable-logging=stderr", "--v=0",
         f"--user-data-dir={tmp_path / 'chromium-profile'}", "--dump-dom", url],
        capture_output=True, text=True, timeout=180)
    return run.stdout, run.stderr


def test_the_page_renders_in_headless_chromium(tmp_path):
    robot = load_example("eight_cable")
    path = html_view(robot, Pose.from_euler([0.45, 0.53, 0.3], [0, 0, 0]), lE=0.15,
                     path=tmp_path / "robot.html")
    page = path.read_text(encoding="utf-8")
    assert "<script src=" not in page  # self-contained: plotly.js is embedded, no network
    dom, err = _chromium(path.as_uri(), tmp_path)
    assert "Uncaught" not in err, err[-2000:]
    assert f'id="{DIV_ID}"' in dom
    # plotly built the graph: its container, the WebGL scene, the legend and the colour bar
    for needle in ('class="plot-container plotly"', 'class="gl-container"', "frame anchors",
                   "tension [N]"):
        assert needle in dom, needle
    # the check can fail: a page whose script throws is reported on stderr
    bad = tmp_path / "bad.html"
    bad.write_text("<html><body><script>throw new Error('boom')</script></body></html>")
    _, err = _chromium(bad.as_uri(), tmp_path)
    assert "Uncaught" in err


def test_cli_show_html(tmp_path, capsys):
    out = tmp_path / "robot.html"
    assert main(["show", "sensors2018", "--html", str(out), "--lE", "0.2"]) == 0
    assert str(out) in capsys.readouterr().out
    page = out.read_text(encoding="utf-8")
    assert DIV_ID in page and "plotly" in page
    assert main(["show", "sensors2018", "--html", str(tmp_path / "robot.png")]) == 2
    assert "--html" in capsys.readouterr().err


def test_cli_show_html_draws_a_saved_hull_and_map(tmp_path, capsys):
    import json

    from cdpr.cli.workspace import read_hull

    hull_npz, ws = tmp_path / "hull.npz", tmp_path / "ws"
    assert main(["hull", "cogiro", "--centre", "0", "0", "2", "--directions", "18", "--tol", "0.05",
                 "--out", str(hull_npz), "--json"]) == 0
    volume = json.loads(capsys.readouterr().out)["volume_m3"]
    hull = read_hull(hull_npz)
    assert hull.volume == pytest.approx(volume, rel=1e-12) and len(hull.vertices) == 18
    assert main(["workspace", "cogiro", "--slice", "z=2", "--step", "1.0", "--out", str(ws),
                 "--quiet"]) == 0
    capsys.readouterr()
    page = tmp_path / "view.html"
    assert main(["show", "cogiro", "--html", str(page), "--hull", str(hull_npz), "--map",
                 str(ws / "workspace.npz")]) == 0
    text = page.read_text(encoding="utf-8")
    assert f"hull (volume {volume:.4g} m^3)" in text and "feasible poses (" in text
    assert main(["show", "cogiro", "--hull", str(hull_npz)]) == 2  # --hull needs --html
    assert main(["show", "cogiro", "--html", str(page), "--hull", str(page)]) == 2
    assert "--hull" in capsys.readouterr().err


def test_planar_polygon_is_drawn_in_the_plane_of_the_pose():
    from cdpr.workspace import planar_hull

    planar = load_example("planar4")
    poly = planar_hull(planar, [0.0, 0.0], rays=16, tol=1e-3, length=1.0)
    mesh = _traces(plotly_figure(planar, hull=poly))["hull"]
    P = np.column_stack([mesh.x, mesh.y, mesh.z])
    np.testing.assert_allclose(P[:, :2], poly.vertices, atol=1e-12)
    np.testing.assert_allclose(P[:, 2], planar.pose.position[2], atol=1e-12)
    assert len(mesh.i) == len(poly.vertices) - 2  # a fan over the polygon
