"""A map too large for memory is a typed error before anything is allocated.

Oracles: the pose count from the box's extent and the step, written here; the estimate against
the bytes of a computed map's own arrays.
"""

from __future__ import annotations

import dataclasses
import re
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cdpr import load_example
from cdpr.errors import InvalidInputError
from cdpr.workspace.grid import PoseGrid, check_map_memory, map_memory_limit
from cdpr.workspace.hull import orientation_workspace
from cdpr.workspace.map import compute_map

EIGHT = load_example("eight_cable")


def _box_poses(robot, step):
    pts = np.array([c.anchor for c in robot.cables] + [a.B for a in robot.actuators])
    ext = pts.max(axis=0) - pts.min(axis=0)
    return int(np.prod(np.floor(ext / step + 1e-9)))


def test_a_grid_of_billions_of_poses_is_refused_at_once(monkeypatch):
    monkeypatch.setenv("CDPR_MAX_MAP_BYTES", str(8 << 30))
    t0 = time.perf_counter()
    with pytest.raises(InvalidInputError) as info:
        PoseGrid.box(EIGHT, 5e-4)
    assert time.perf_counter() - t0 < 1.0  # nothing of the grid's size was allocated
    n = _box_poses(EIGHT, 5e-4)
    assert n > 1e9
    msg = str(info.value)
    assert info.value.name == "grid" and f"{n:,} poses" in msg
    assert f"{n * 53 / 2**30:.3g} GiB" in msg and "limit of 8 GiB" in msg  # 53 bytes a pose
    assert "CDPR_MAX_MAP_BYTES" in msg and "bounds=" in msg


def test_a_step_of_a_nanometre_does_not_build_its_axes():
    with pytest.raises(InvalidInputError, match="grid"):
        PoseGrid.slice(EIGHT, "z", 1.0, 1e-9)


@pytest.mark.parametrize(("model", "options"), [
    ("eight_cable", {"lE": 0.2}),
    ("eight_cable", {"lE_range": (0.15, 0.22), "samples": 3}),
    ("two_actuators", {"lE": 0.2}),
    ("cogiro", {}),
])
def test_the_estimate_is_the_bytes_of_the_map_arrays(model, options):
    robot = load_example(model)
    grid = PoseGrid(np.array([robot.pose.position[0]]), np.array([robot.pose.position[1]]),
                    np.array([robot.pose.position[2], robot.pose.position[2] + 0.01]),
                    robot.pose.rotation)
    mp = compute_map(robot, grid, progress=False, **options)
    arrays = sum(v.nbytes for f in dataclasses.fields(mp)
                 if isinstance(v := getattr(mp, f.name), np.ndarray))
    assert grid.map_memory(mp.settings.K, len(robot.actuators)) == arrays


def test_the_limit_is_an_environment_setting(monkeypatch):
    grid = PoseGrid.box(EIGHT, 0.5)
    need = grid.map_memory()
    monkeypatch.setenv("CDPR_MAX_MAP_BYTES", str(need - 1))
    assert map_memory_limit() == need - 1
    with pytest.raises(InvalidInputError) as info:
        compute_map(EIGHT, grid, lE=0.2, progress=False)
    assert re.search(rf"{need - 1} bytes", str(info.value))
    with pytest.raises(InvalidInputError, match="grid"):
        orientation_workspace(EIGHT, EIGHT.pose.position, np.zeros(30), np.zeros(30),
                              np.zeros(30), lE=0.2)
    monkeypatch.setenv("CDPR_MAX_MAP_BYTES", str(need))
    assert check_map_memory(grid.size) == need
    monkeypatch.setenv("CDPR_MAX_MAP_BYTES", "lots")
    with pytest.raises(InvalidInputError, match="CDPR_MAX_MAP_BYTES"):
        map_memory_limit()


@settings(max_examples=40, deadline=None)
@given(poses=st.integers(1, 10**15), samples=st.integers(1, 200), actuators=st.integers(0, 4),
       limit=st.integers(1, 10**12))
def test_property_refused_exactly_above_the_limit(poses, samples, actuators, limit):
    need = poses * (31 + samples * (14 + 8 * max(actuators, 1)))
    import os

    old = os.environ.get("CDPR_MAX_MAP_BYTES")
    os.environ["CDPR_MAX_MAP_BYTES"] = str(limit)
    try:
        if need > limit:
            with pytest.raises(InvalidInputError, match=f"{poses:,} poses"):
                check_map_memory(poses, samples, actuators)
        else:
            assert check_map_memory(poses, samples, actuators) == need
    finally:
        if old is None:
            del os.environ["CDPR_MAX_MAP_BYTES"]
        else:
            os.environ["CDPR_MAX_MAP_BYTES"] = old
