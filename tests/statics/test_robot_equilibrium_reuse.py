"""solve_robot reuses what it builds (cdpr.cache): warm answers equal cold ones, threads, the bound.

A warm call (a robot seen before, near the last answer) must give the cold call's answer: the cold
one is computed after :func:`cdpr.cache.clear`, so nothing built or remembered survives. The
physics of the warm answers is checked independently by the net wrench on EE1 + EE2
(``net_wrench`` of the whole-robot tests, summed from the returned points and tensions).
"""

from __future__ import annotations

import dataclasses
import threading

import numpy as np
import pytest
from test_robot_equilibrium import BALANCE_TOL, net_wrench

from cdpr import InvalidInputError, Pose, cache, load_example
from cdpr.actuator.core import ActuatorCore
from cdpr.statics import actuator_wrench, external_wrench, robot_wrench_matrices, solve_robot
from cdpr.statics.balance import loaded_wrench_function

#: Warm against cold [m] and relative to the largest tension: both end on the same root.
SAME = 1e-12


@pytest.fixture(scope="module")
def eight():
    return load_example("eight_cable")


@pytest.fixture(scope="module")
def two():
    return load_example("two_actuators")


def path(robot, n, step=(2e-3, -1e-3, 1.5e-3), turn=(1e-3, -5e-4, 8e-4)):
    """n poses of EE1 moving away from the nominal pose in small steps (a control loop's)."""
    p0 = robot.pose
    return [Pose.from_euler(p0.position + k * np.array(step), p0.euler + k * np.array(turn))
            for k in range(n)]


def winch(robot, lE=0.2):
    """Every actuator's lB0 [m] at the nominal pose for ``lE`` (a prediction's input)."""
    eq = solve_robot(robot, lE=lE)
    return {a.name: float(s.lB0) for a, s in zip(robot.actuators, eq.actuators, strict=True)}


def assert_same(a, b):
    assert (a.feasible, a.reason) == (b.feasible, b.reason)
    scale = max(1.0, float(np.nanmax(np.abs(b.tensions))))
    np.testing.assert_allclose(a.tensions, b.tensions, rtol=0, atol=SAME * scale)
    np.testing.assert_allclose(a.margin, b.margin, rtol=0, atol=SAME * scale)
    for sa, sb in zip(a.actuators, b.actuators, strict=True):
        for f in ("lE", "lA", "lB0", "C", "D"):
            np.testing.assert_allclose(getattr(sa, f), getattr(sb, f), rtol=0, atol=SAME)
        assert bool(sa.valid) == bool(sb.valid)
    np.testing.assert_allclose([c.length for c in a.cables], [c.length for c in b.cables],
                               rtol=0, atol=SAME)


@pytest.mark.parametrize("name", ["eight_cable", "two_actuators"])
def test_warm_predictions_equal_cold_ones_and_balance(name, monkeypatch):
    robot = load_example(name)
    lB0 = winch(robot)
    poses = path(robot, 12)
    values = [{k: v + 1e-3 * j for k, v in lB0.items()} for j in range(len(poses))]
    cache.clear()
    colds = []
    real = ActuatorCore.cold_guess

    def counted(self, *args, **kwargs):
        colds.append(1)
        return real(self, *args, **kwargs)

    monkeypatch.setattr(ActuatorCore, "cold_guess", counted)
    warm = [solve_robot(robot, p, lB0=v) for p, v in zip(poses, values, strict=True)]
    assert len(colds) == len(robot.actuators)  # only the first pose started cold
    assert all(eq.feasible for eq in warm)
    for p, v, w in zip(poses, values, warm, strict=True):
        cache.clear()
        assert_same(w, solve_robot(robot, p, lB0=v))
        force, moment = net_wrench(robot, w)  # independent: summed from points and tensions
        assert np.abs(force).max() < BALANCE_TOL and np.abs(moment).max() < BALANCE_TOL
    assert len(colds) == len(robot.actuators) * (1 + len(poses))


def test_far_and_slack_inputs_equal_cold_ones(eight):
    lB0 = next(iter(winch(eight).values()))
    far = Pose.from_euler(eight.pose.position + np.array([0.3, 0.0, 0.0]), eight.pose.euler)
    cache.clear()
    solve_robot(eight, lB0=lB0)
    warm = solve_robot(eight, far, lB0=lB0)
    cache.clear()
    assert_same(warm, solve_robot(eight, far, lB0=lB0))
    slack = solve_robot(eight, lB0=lB0 * 1.5)  # a slack winch cable: flagged, never warm-kept
    cache.clear()
    assert_same(slack, solve_robot(eight, lB0=lB0 * 1.5))
    assert not slack.feasible


def test_inverse_calls_equal_cold_ones(eight):
    poses = path(eight, 3)
    warm = [solve_robot(eight, p, lE=0.2) for p in poses] + [solve_robot(eight, poses[0], lE=0.21)]
    for p, lE, w in zip(poses + poses[:1], (0.2, 0.2, 0.2, 0.21), warm, strict=True):
        cache.clear()
        assert_same(w, solve_robot(eight, p, lE=lE))


def test_a_robot_seen_before_builds_nothing(eight):
    lB0 = next(iter(winch(eight).values()))
    solve_robot(eight, lB0=lB0)
    before = cache.info()["misses"]
    solve_robot(load_example("eight_cable"), lB0=lB0)  # an equal robot: the same content key
    solve_robot(eight, path(eight, 2)[1], lB0=lB0 + 1e-3)
    assert cache.info()["misses"] == before


def test_threads_give_the_sequential_answers(eight, two):
    jobs = [(r, p, v) for r in (eight, two) for p, v in zip(
        path(r, 6), [{k: x + 2e-3 * j for k, x in winch(r).items()} for j in range(6)],
        strict=True)]
    cache.clear()
    serial = [solve_robot(r, p, lB0=v) for r, p, v in jobs]
    out: dict[int, list] = {}
    barrier = threading.Barrier(2)

    def run(k, order):
        barrier.wait()
        out[k] = [(i, solve_robot(jobs[i][0], jobs[i][1], lB0=jobs[i][2])) for i in order]

    orders = (list(range(len(jobs))), list(reversed(range(len(jobs)))))  # same and other robots
    threads = [threading.Thread(target=run, args=(k, o)) for k, o in enumerate(orders)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for k in range(2):
        assert len(out[k]) == len(jobs)
        for i, eq in out[k]:
            assert_same(eq, serial[i])


def test_bounded_cache_still_answers_right(eight, two, monkeypatch):
    heavy = dataclasses.replace(eight, platform=dataclasses.replace(
        eight.platform, mass=eight.platform.mass * 1.1))
    robots = (eight, two, heavy)
    lB0 = [winch(r) for r in robots]
    cache.clear()
    reference = [solve_robot(r, lB0=v) for r, v in zip(robots, lB0, strict=True)]
    monkeypatch.setattr(cache, "MAX_ENTRIES", 3)
    cache.clear()
    for _ in range(2):
        for r, v, ref in zip(robots, lB0, reference, strict=True):
            assert_same(solve_robot(r, lB0=v), ref)
            assert cache.info()["entries"] <= 3
    assert cache.info()["evictions"] > 0


@pytest.mark.parametrize("pulley", [0.0, 0.02])
def test_wrench_function_equals_the_vectorised_wrenches(two, pulley):
    robot = two if not pulley else dataclasses.replace(two, cables=tuple(
        dataclasses.replace(c, pulley_radius=pulley, pulley_axis=(0.0, 0.0, 1.0))
        for c in two.cables))
    eqs = [solve_robot(robot, p, lE=0.2) for p in path(robot, 3, step=(1e-2, 5e-3, -5e-3))]
    f = loaded_wrench_function(robot)
    for eq in eqs:
        P = eq.pose.as_vector()[None, :]
        x = np.concatenate([np.r_[np.asarray(s.C), float(s.lE), float(s.tension_B),
                                  float(s.tension_D), float(s.lA)] for s in eq.actuators])
        W, w, L = (np.asarray(v) for v in f(x, P[0]))
        W_ref = robot_wrench_matrices(robot, P, [np.asarray(s.C)[None] for s in eq.actuators])[0]
        w_ref = external_wrench(robot, P)[0] + sum(
            actuator_wrench(robot, P, s, a)[0]
            for a, s in zip(robot.actuators, eq.actuators, strict=True))
        np.testing.assert_allclose(W, W_ref, rtol=0, atol=1e-13)
        np.testing.assert_allclose(w.ravel(), w_ref, rtol=0, atol=1e-12)
        nc = len(robot.cables)
        np.testing.assert_allclose(L.ravel()[:nc], [c.length for c in eq.cables[:nc]], atol=1e-14)
        spring = [np.linalg.norm(np.asarray(s.C) - eq.pose.to_frame(a.A))
                  for a, s in zip(robot.actuators, eq.actuators, strict=True)]
        np.testing.assert_allclose(L.ravel()[nc:], spring, rtol=0, atol=1e-14)


def test_degenerate_geometry_keeps_its_typed_error():
    robot = load_example("cogiro")  # no actuator: the wrench Function alone gives W and w
    c = robot.cables[0]
    on_anchor = Pose(c.anchor - c.attachment, np.eye(3))  # cable 1 of zero length
    with pytest.raises(InvalidInputError, match=r"cable 1.*non-zero length"):
        solve_robot(robot, on_anchor)


def test_inverse_solves_at_many_poses_stay_bounded(eight, monkeypatch):
    # each new pose of an inverse solve keeps a characteristic (cdpr.cache): the cache's bound,
    # not the solver, limits them, the oldest dropped first
    cache.clear()
    poses = path(eight, 6)
    solve_robot(eight, poses[0], lE=0.2)
    base = cache.info()["entries"]
    monkeypatch.setattr(cache, "MAX_ENTRIES", base + 2)
    evictions = cache.info()["evictions"]
    warm = [solve_robot(eight, p, lE=0.2) for p in poses]
    info = cache.info()
    assert info["entries"] <= base + 2 and info["evictions"] > evictions
    for p, w in zip(poses, warm, strict=True):
        cache.clear()
        assert_same(w, solve_robot(eight, p, lE=0.2))
