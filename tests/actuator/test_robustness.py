"""Issue 11's classes of defects, each as a regression test: estimation validity, flags that
depend on the scene's orientation, batches that must retry like single solves, threads, the
compile cache, and inputs a careless user gives."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace

import numpy as np
import pytest
from conftest import rz

import cdpr
from cdpr import CdprError, InvalidInputError, Pose, SingularGeometryError, UnreachableError
from cdpr.actuator import ActuatorSolver
from cdpr.codegen import c_compiler

# -- estimation: valid means EE2 is in equilibrium -------------------------------------------

def test_inconsistent_reading_is_flagged_not_valid(solver):
    truth = solver.predict(0.65)
    res = solver.estimate(0.65, 0.09, strict=False)  # the case: truth lA = 0.0709 m
    assert not res.valid and "rod_balance" in res.reasons()
    assert float(res.lA_inconsistency) > 40  # 19 mm off = ~47 counts of the 0.4 mm encoder
    with pytest.raises(UnreachableError, match="inconsistent sensor reading") as err:
        solver.estimate(0.65, 0.09)
    assert err.value.limit == "rod_balance"
    ok = solver.estimate(0.65, float(truth.lA))
    assert ok.valid and abs(float(ok.lE - truth.lE)) < 1e-9


@pytest.mark.parametrize("method", ["ipopt"])
def test_lsq_estimate_with_large_misfit_is_flagged(solver, method):
    res = solver.estimate(0.65, 0.09, method=method, strict=False)
    assert float(res.misfit) > 3 and not res.valid and "rod_balance" in res.reasons()


def test_batch_and_trajectory_estimates_flag_what_they_cannot_explain(solver):
    poses = [Pose.from_euler(solver.robot.pose.position, e) for e in
             [(-0.25, 0, 0), (-0.25, 0, -0.3125)]]
    lB0 = np.array([0.625, 0.59375])
    truth = [solver.predict(float(b), pose=p) for b, p in zip(lB0, poses, strict=True)]
    lA = np.array([float(t.lA) for t in truth])
    for res in (solver.batch(lB0, mode="estimate", lA=lA, poses=poses),
                solver.trajectory(lB0, mode="estimate", lA=lA, poses=poses)):
        for k, t in enumerate(truth):
            if res.valid[k]:
                assert abs(res.lE[k] - float(t.lE)) < 1e-9
        assert np.all(res.valid)  # consistent readings: the physical root is found
    bad = solver.batch(lB0, mode="estimate", lA=lA + 0.01, poses=poses)
    assert not np.any(bad.valid)


# -- eq. 6 measured along gravity ---------------------------------------------------------------

def _rotate_scene(robot: cdpr.Robot, Q: np.ndarray) -> cdpr.Robot:
    """The same robot in a frame rotated by Q: B, EE1's pose and gravity rotated (no cables)."""
    a = robot.actuator()
    pose = Pose(Q @ robot.pose.position, Q @ robot.pose.rotation)
    return replace(robot.replace_actuator(B=Q @ a.B), gravity=Q @ robot.gravity,
                   platform=replace(robot.platform, pose=pose))


def test_hypothesis_1_uses_the_gravity_direction(prototype):
    Q = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])  # z up -> gravity +x
    turned = _rotate_scene(prototype, Q)
    assert np.allclose(turned.gravity, [9.81, 0, 0])
    a, b = ActuatorSolver(prototype).predict(0.65), ActuatorSolver(turned).predict(0.65)
    assert b.valid and bool(b.hypothesis_1)
    assert abs(float(a.lE - b.lE)) < 1e-9 and np.allclose(Q @ a.C, b.C, atol=1e-9)


# -- batches retry like a single predict -------------------------------------------------------

def test_batch_on_rotated_poses_agrees_with_single_predicts(solver):
    rng = np.random.default_rng(7)
    poses = [Pose.from_euler(solver.robot.pose.position, rng.uniform(-0.3, 0.3, 3))
             for _ in range(40)]
    lB0 = rng.uniform(0.57, 0.70, len(poses))
    res = solver.batch(lB0, poses=poses)
    for k, (b, p) in enumerate(zip(lB0, poses, strict=True)):
        single = solver.predict(float(b), pose=p, strict=False)
        assert bool(res.valid[k]) == bool(single.valid), k
        if single.valid:
            assert abs(res.lE[k] - float(single.lE)) < 1e-9


# -- threads ------------------------------------------------------------------------------------

def test_one_solver_shared_by_threads_gives_the_serial_answers(prototype):
    solver = ActuatorSolver(prototype)
    grid = np.linspace(0.60, 0.70, 12)
    jobs = ([("predict", float(b)) for b in grid] + [("estimate", float(b)) for b in grid]
            + [("batch", None), ("trajectory", None), ("ipopt", 0.65)] * 3)

    def run(job):
        kind, b = job
        if kind == "predict":
            return float(solver.predict(b).lE)
        if kind == "estimate":
            return float(solver.estimate(b, float(solver.predict(b).lA)).lE)
        if kind == "ipopt":
            return float(solver.predict(b, method="ipopt").lE)
        f = solver.batch if kind == "batch" else solver.trajectory
        return tuple(np.asarray(f(grid).lE).tolist())

    serial = [run(j) for j in jobs]
    with ThreadPoolExecutor(max_workers=4) as pool:
        threaded = list(pool.map(run, jobs * 2))
    assert threaded == serial * 2


# -- the compile cache ---------------------------------------------------------------------------

_CHILD = textwrap.dedent("""
    import warnings, numpy as np
    from cdpr.actuator import ActuatorSolver
    s = ActuatorSolver("sensors2018")
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        r = s.batch(np.linspace(0.6, 0.7, 70))
    print(repr(float(np.sum(r.lE))), int(np.all(r.valid)), len([x for x in w if "cache" in str(x.message)]))
""")


def _child(cache: str) -> tuple[str, int, int]:
    env = dict(os.environ, CDPR_CACHE=cache)
    out = subprocess.run([sys.executable, "-c", _CHILD], env=env, capture_output=True, text=True,
                         timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    total, valid, warned = out.stdout.split()
    return total, int(valid), int(warned)


@pytest.mark.skipif(c_compiler() is None, reason="needs a C compiler")
def test_corrupted_cache_is_rebuilt_and_unwritable_cache_falls_back(tmp_path):
    cache = tmp_path / "cache"
    reference = _child(str(cache))
    libs = sorted(cache.glob("*.so"))
    assert libs and reference[1] == 1
    libs[0].write_bytes(libs[0].read_bytes()[: len(libs[0].read_bytes()) // 3])  # truncated
    libs[-1].write_bytes(b"")  # zero bytes
    assert _child(str(cache)) == reference  # verified, rebuilt, same answers, no crash
    blocker = tmp_path / "a_file"  # a cache path below a file cannot be created, even by root
    blocker.write_text("not a folder")
    total, valid, warned = _child(str(blocker / "cache"))
    assert warned == 1  # one warning, then the interpreted Functions
    assert (total, valid) == reference[:2]


# -- careless inputs: one typed error each ---------------------------------------------------

@pytest.mark.parametrize("call", [
    lambda s: s.characteristic(n=0),
    lambda s: s.batch([0.6, 0.65], guesses=np.zeros((3, 7))),
    lambda s: s.batch("abc"),
    lambda s: s.batch([0.6, -0.65]),
    lambda s: s.predict("0.65"),
    lambda s: s.predict(True),
    lambda s: s.predict(float("nan")),
    lambda s: s.estimate(0.65, "0.07"),
    lambda s: s.inverse([0.2]),
    lambda s: s.predict(0.65, method="simplex"),
    lambda s: s.predict(0.65, guess=[1, 2]),
    lambda s: s.trajectory([0.6, 0.65], mode="sideways"),
])
def test_careless_inputs_get_typed_errors(solver, call):
    with pytest.raises(InvalidInputError):
        call(solver)


@pytest.mark.parametrize("tol", [float("nan"), -1.0, 0.0, "1e-9", True])
def test_bad_tolerance_is_refused_at_construction(prototype, tol):
    with pytest.raises(InvalidInputError, match="tol"):
        ActuatorSolver(prototype, tol=tol)


def test_geometry_and_gravity_errors(prototype):
    a = prototype.actuator()
    with pytest.raises(SingularGeometryError, match="coincides"):
        ActuatorSolver(prototype.replace_actuator(B=prototype.pose.to_frame(a.A))).predict(0.6)
    with pytest.raises(InvalidInputError, match="gravity"):
        ActuatorSolver(replace(prototype, gravity=[0.0, 0.0, 0.0])).predict(0.6)
    with pytest.raises(InvalidInputError, match="spring_range"):
        prototype.replace_actuator(spring_range=["0", "0.12"])


def test_short_winch_reports_the_rod_end_not_a_residual(solver):
    with pytest.raises(UnreachableError) as err:
        solver.predict(0.01)
    assert err.value.limit == "rod_end" and "residual" not in str(err.value)


def test_every_refusal_is_a_cdpr_error(solver):
    for bad in (0.0, -1.0, 1e9, 0.01, 0.8):
        try:
            solver.predict(bad)
        except CdprError:
            pass


def test_pose_vector_round_trip():
    p = Pose.from_euler([0.1, 0.2, 0.3], [0.3, -0.2, 0.1])
    q = Pose.from_vector(p.as_vector())
    assert np.array_equal(q.position, p.position) and np.array_equal(q.rotation, p.rotation)
    assert np.allclose(Pose(p.position, rz(0.3)).rotation, rz(0.3))
    with pytest.raises(InvalidInputError):
        Pose.from_vector(np.zeros(11))
