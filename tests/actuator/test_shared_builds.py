"""One owner per robot: solvers of equal robots share what they build (cdpr.cache), threads too.

Oracles: a solver built after :func:`cdpr.cache.clear` (nothing shared, nothing remembered) gives
the reference answers, bit for bit; the cache's own counters (``cdpr.cache.info()``) tell what was
built; a serial run of the same jobs is the oracle of the threaded runs.
"""

from __future__ import annotations

import threading

import numpy as np
import pytest

from cdpr import Pose, cache, load_example
from cdpr.actuator import ActuatorSolver, BufferedSolver
from cdpr.actuator.start import characteristic

GRID = np.linspace(0.62, 0.68, 7)


def answers(solver):
    """Every path of a solver on the prototype, as plain tuples of floats (bit-exact compare)."""
    out = []
    r = solver.predict(0.65)
    g = np.r_[r.C, r.lE, r.tension_B, r.tension_D, r.lA]
    out.append(r.as_dict()["lE"])
    for b in (0.651, 0.652):
        out.append(solver.predict(b, guess=g).as_dict()["lE"])
        out.append(solver.predict(b, guess=g, method="newton").as_dict()["lE"])
    for e in (solver.estimate(0.6502, float(r.lA), strict=False),
              solver.estimate(0.652, float(r.lA), guess=g[:6], strict=False)):
        out.append((e.as_dict()["lE"], e.as_dict()["lA_consistent"], bool(e.valid)))
    out.append(tuple(solver.batch(GRID).lE.tolist()))
    out.append(tuple(solver.batch(GRID, mode="estimate", lA=np.full(7, float(r.lA))).lE.tolist()))
    out.append(tuple(solver.trajectory(GRID).lE.tolist()))
    out.append(float(solver.inverse(0.2).lB0))
    out.append(float(solver.predict(0.65, method="ipopt").lE))
    for mode, given in (("predict", (0.65,)), ("estimate", (float(r.lA), 0.65))):
        loop = BufferedSolver(solver, mode)
        out.append(tuple(loop.solve(*given).tolist()))
    return out


def test_a_second_solver_on_an_equal_robot_builds_nothing():
    cache.clear()
    first = ActuatorSolver(load_example("sensors2018"))
    reference = answers(first)
    misses = cache.info()["misses"]
    second = ActuatorSolver(load_example("sensors2018"))  # another robot object, equal content
    assert second.robot is not first.robot and second.model is first.model
    assert answers(second) == reference
    assert cache.info()["misses"] == misses  # built nothing: every model, call, curve shared
    cache.clear()  # nothing shared: the answers of a solver on its own are the same bits
    assert answers(ActuatorSolver(load_example("sensors2018"))) == reference


def test_a_changed_robot_shares_nothing_stale():
    base = load_example("sensors2018")
    heavier = base.replace_actuator(mass_EE2=base.actuator().mass_EE2 * 1.5)
    s0, s1 = ActuatorSolver(base), ActuatorSolver(heavier)
    assert s1.model is not s0.model
    r0, r1 = s0.predict(0.65), s1.predict(0.65)
    assert float(r1.tension_D) > float(r0.tension_D)  # EE2's heavier weight hangs on C-D


@pytest.mark.parametrize("same_robot", [True, False])
def test_two_solvers_in_two_threads_give_the_serial_answers(same_robot):
    cache.clear()
    one = load_example("sensors2018")
    robots = (one, one) if same_robot else (one, load_example("sensors2018"))
    serial = answers(ActuatorSolver(robots[0]))
    out: dict[int, list] = {}

    def run(k):
        solver = ActuatorSolver(robots[k])
        out[k] = [answers(solver) for _ in range(2)]

    cache.clear()  # both threads build, concurrently, from nothing
    threads = [threading.Thread(target=run, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert out[0] == [serial] * 2 and out[1] == [serial] * 2


def test_characteristics_are_bounded_by_the_cache(monkeypatch):
    cache.clear()
    solver = ActuatorSolver(load_example("sensors2018"))
    solver.characteristic()
    bound = cache.info()["entries"] + 3
    monkeypatch.setattr(cache, "MAX_ENTRIES", bound)
    base = solver.robot.pose
    poses = [Pose(base.position + np.array([1e-3 * k, 0.0, 0.0]), base.rotation) for k in range(1, 9)]
    first = characteristic(solver, poses[0]).result.lE.tolist()
    for p in poses[1:]:
        characteristic(solver, p)
        assert cache.info()["entries"] <= bound
    misses = cache.info()["misses"]
    again = characteristic(solver, poses[0]).result.lE.tolist()  # dropped, so rebuilt: same
    assert cache.info()["misses"] > misses and again == first


def test_a_batch_between_warm_solves_does_not_leave_its_pose_behind():
    # the warm call stores the pose only when it changes: a batch through the same call
    # (its last chunk of one sample) overwrites the pose, so the next warm solve must store it
    cache.clear()
    solver = ActuatorSolver(load_example("sensors2018"))
    r = solver.predict(0.65)
    g = np.r_[r.C, r.lE, r.tension_B, r.tension_D, r.lA]
    before = solver.predict(0.651, guess=g)
    base = solver.robot.pose
    moved = Pose(base.position + np.array([0.02, 0.0, 0.0]), base.rotation)
    solver.batch([0.651], poses=moved.as_vector()[None, :])  # (an array: no pose checked)
    after = solver.predict(0.651, guess=g)
    np.testing.assert_equal(after.as_dict() | {"time_s": 0}, before.as_dict() | {"time_s": 0})


@pytest.mark.parametrize("mode", ["predict", "estimate"])
def test_buffered_solvers_share_their_function_not_their_buffers(mode):
    solver = ActuatorSolver(load_example("sensors2018"))
    lA = float(solver.predict(0.65).lA)
    given = {"predict": [(0.65,), (0.66,)], "estimate": [(lA, 0.65), (lA + 1e-3, 0.66)]}[mode]
    a, b = BufferedSolver(solver, mode), BufferedSolver(solver, mode)
    assert a.call.function is b.call.function and a.call.x is not b.call.x
    xa = a.solve(*given[0]).copy()
    xb = b.solve(*given[1]).copy()
    assert not np.array_equal(xa, xb)
    np.testing.assert_array_equal(a.out, xa)  # b's solve left a's buffers alone
    np.testing.assert_array_equal(BufferedSolver(solver, mode).solve(*given[1]), xb)
