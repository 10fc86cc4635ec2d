"""Spline properties of cdpr's own trajectories against independent numpy computations.

Oracles: the textbook rest-to-rest polynomials (cubic 3s^2 - 2s^3, quintic 10s^3 - 15s^4 + 6s^5)
written here; central finite differences of the sampled positions for the rates; numpy
polynomial fits of each piece for its degree; the limits from the samples (max |v|, |a| on a
fine grid, which the exact extremes bound from above).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cdpr.errors import InvalidInputError
from cdpr.trajectory import rest_to_rest, via_points

START = np.array([0.30, 0.40, 0.55, 0.0, 0.05, -0.1])
GOAL = np.array([0.42, 0.50, 0.62, 0.08, -0.02, 0.15])


def _profile(kind: str, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    if kind == "cubic":
        return 3 * s**2 - 2 * s**3, 6 * s - 6 * s**2, 6 - 12 * s
    return (10 * s**3 - 15 * s**4 + 6 * s**5, 30 * s**2 - 60 * s**3 + 30 * s**4,
            60 * s - 180 * s**2 + 120 * s**3)


@pytest.mark.parametrize("kind", ["cubic", "quintic"])
def test_rest_to_rest_is_the_textbook_polynomial(kind):
    T = 2.5
    tr = rest_to_rest(START, GOAL, T, kind=kind)
    t = np.linspace(0, T, 301)
    s = tr.sample(t)
    p, dp, ddp = _profile(kind, t / T)
    D = GOAL - START
    np.testing.assert_allclose(s.q, START + np.outer(p, D), atol=1e-14)
    np.testing.assert_allclose(s.q_dot, np.outer(dp, D) / T, atol=1e-13)
    np.testing.assert_allclose(s.q_ddot, np.outer(ddp, D) / T**2, atol=1e-12)


@pytest.mark.parametrize("kind", ["cubic", "quintic", "trapezoidal"])
def test_rest_to_rest_limits_hold_and_one_binds(kind):
    v = np.array([0.1, 0.1, 0.1, 0.5, 0.5, 0.5])
    a = np.array([0.3, 0.3, 0.3, 1.0, 1.0, 1.0])
    tr = rest_to_rest(START, GOAL, kind=kind, velocity_limit=v, acceleration_limit=a)
    s = tr.arrays(1e-4)
    vmax, amax = np.abs(s.q_dot).max(axis=0), np.abs(s.q_ddot).max(axis=0)
    assert np.all(vmax <= v) and np.all(amax <= a)
    # time-optimal under the scaling: one limit is reached (to the sampling's resolution)
    assert max(np.max(vmax / v), np.max(amax / a)) > 1 - 1e-3
    np.testing.assert_array_equal(s.q[0], START)
    np.testing.assert_allclose(s.q[-1], GOAL, atol=1e-15)
    assert np.all(s.q_dot[[0, -1]] == 0)


def _finite_differences(tr, n=2001):
    t = np.linspace(tr.times[0], tr.times[-1], n)
    h = t[1] - t[0]
    s = tr.sample(t)
    v_fd = (s.q[2:] - s.q[:-2]) / (2 * h)
    return s, v_fd, h


points = st.lists(st.lists(st.floats(-0.5, 0.5), min_size=6, max_size=6), min_size=3,
                  max_size=6).map(np.array).filter(
    lambda P: np.all(np.abs(np.diff(P, axis=0)).max(axis=1) > 1e-2))


@settings(max_examples=15, deadline=None)
@given(P=points, kind=st.sampled_from(["cubic", "quintic"]))
def test_via_points_interpolate_within_limits_and_are_smooth(P, kind):
    v = np.array([0.5, 0.5, 0.5, 1.0, 1.0, 1.0])
    a = np.array([2.0, 2.0, 2.0, 4.0, 4.0, 4.0])
    tr = via_points(P, kind=kind, velocity_limit=v, acceleration_limit=a)
    # the points at the knots, rest at both ends
    k = tr.sample(tr.times)
    np.testing.assert_allclose(k.q, P, atol=1e-12)
    assert np.all(k.q_dot[[0, -1]] == 0)
    if kind == "quintic":
        assert np.all(k.q_ddot[[0, -1]] == 0)
    # the limits on a fine grid
    s = tr.arrays(tr.duration / 3000)
    assert np.all(np.abs(s.q_dot).max(axis=0) <= v)
    assert np.all(np.abs(s.q_ddot).max(axis=0) <= a)
    # the rates are the positions' derivatives (central differences)
    s, v_fd, h = _finite_differences(tr)
    scale = np.abs(s.q_ddot).max() + 1
    assert np.abs(v_fd - s.q_dot[1:-1]).max() <= 1e-3 * scale * h * 10
    # continuity at the via points: velocity (cubic) and acceleration (both)
    eps = 1e-9
    left, right = tr.sample(tr.times[1:-1] - eps), tr.sample(tr.times[1:-1] + eps)
    np.testing.assert_allclose(left.q_dot, right.q_dot, atol=1e-6)
    np.testing.assert_allclose(left.q_ddot, right.q_ddot, atol=1e-5 * scale)


@pytest.mark.parametrize("kind,degree", [("cubic", 3), ("quintic", 5)])
def test_each_piece_is_a_polynomial_of_its_degree(kind, degree):
    P = np.array([START, GOAL, START + 0.05, GOAL])
    tr = via_points(P, [0.0, 1.0, 1.7, 3.0], kind=kind)
    for i in range(3):
        t = np.linspace(tr.times[i], tr.times[i + 1], 40)
        q = tr.sample(t).q
        fit = np.polynomial.polynomial.Polynomial.fit(t, q[:, 0], degree)
        assert np.abs(fit(t) - q[:, 0]).max() < 1e-12
        low = np.polynomial.polynomial.Polynomial.fit(t, q[:, 0], degree - 1)
        assert np.abs(low(t) - q[:, 0]).max() > 1e-9  # not of a lower degree


def test_samples_do_not_depend_on_their_order_or_number():
    """Long runs per piece (one product per run), short runs (gathered), times shuffled: the
    same bits; and the positions are numpy's polynomial of each piece's coefficients."""
    P = np.array([START, GOAL, START + 0.05, GOAL, START])
    tr = via_points(P, [0.0, 1.0, 1.7, 3.0, 3.4])
    t = np.linspace(-0.2, 3.6, 2001)  # ~500 samples per piece, and both ends held
    s = tr.sample(t)
    perm = np.random.default_rng(5).permutation(t.size)
    shuffled = tr.sample(t[perm])
    for name in ("q", "q_dot", "q_ddot", "rotation"):
        np.testing.assert_array_equal(getattr(shuffled, name), getattr(s, name)[perm], name)
    few = tr.sample(t[::97])  # 21 samples over 4 pieces: gathered
    for name in ("q", "q_dot", "q_ddot", "rotation"):
        np.testing.assert_array_equal(getattr(few, name), getattr(s, name)[::97], name)
    def rows(tau_):  # d^nu/dt^nu [1, t, ..., t^5] at tau_, nu = 0, 1, 2
        p = np.arange(6)
        return [np.where(p >= nu, np.prod([p - i for i in range(nu)], axis=0)
                         * float(tau_) ** np.maximum(p - nu, 0), 0.0) for nu in range(3)]

    inside = (t >= tr.times[0]) & (t <= tr.times[-1])
    for i in range(4):  # each piece's quintic from its end states, solved by numpy
        h = tr.times[i + 1] - tr.times[i]
        M = np.array(rows(0.0) + rows(h))
        on = inside & (t >= tr.times[i]) & (t <= tr.times[i + 1])
        for j in range(6):
            c = np.linalg.solve(M, np.r_[tr.start[i, :, j], tr.end[i, :, j]])
            np.testing.assert_allclose(s.q[on, j], np.polynomial.polynomial.polyval(
                t[on] - tr.times[i], c), rtol=0, atol=1e-12)


def test_given_times_are_only_stretched():
    tr = via_points([START, GOAL], [0.0, 100.0], velocity_limit=1.0, acceleration_limit=1.0)
    assert tr.duration == 100.0
    tr = via_points([START, GOAL], [0.0, 0.01], velocity_limit=1.0, acceleration_limit=1.0)
    assert tr.duration > 0.01


def test_bad_input_is_refused_by_name():
    with pytest.raises(InvalidInputError, match="points"):
        via_points([START])
    with pytest.raises(InvalidInputError, match=r"points\[1\]"):
        via_points([START, START, GOAL])
    with pytest.raises(InvalidInputError, match="velocity_limit"):
        rest_to_rest(START, GOAL, velocity_limit=-1.0)
    with pytest.raises(InvalidInputError, match="kind"):
        rest_to_rest(START, GOAL, 1.0, kind="septic")
    with pytest.raises(InvalidInputError, match="times"):
        via_points([START, GOAL], [1.0, 0.0])
    with pytest.raises(InvalidInputError, match="limit to time"):
        rest_to_rest(START, GOAL)
    with pytest.raises(InvalidInputError, match="t ="):
        rest_to_rest(START, GOAL, 1.0).sample(np.nan)


def test_outside_the_interval_it_holds_at_rest():
    tr = rest_to_rest(START, GOAL, 1.0)
    s = tr.sample([-1.0, 2.0])
    np.testing.assert_allclose(s.q, [START, GOAL], atol=1e-15)
    assert np.all(s.q_dot == 0) and np.all(s.q_ddot == 0)


def test_angular_velocity_is_the_rotation_rate():
    """omega of the Euler rates (dynamics' map) equals the skew part of R_dot R^T (differences)."""
    tr = via_points([START, GOAL, START + 0.1], [0.0, 1.0, 2.5])
    t, h = np.linspace(0.1, 2.4, 23), 1e-6
    Rd = (tr.sample(t + h).rotation - tr.sample(t - h).rotation) / (2 * h)
    S = Rd @ tr.sample(t).rotation.transpose(0, 2, 1)
    w = np.stack([S[:, 2, 1], S[:, 0, 2], S[:, 1, 0]], axis=1)
    np.testing.assert_allclose(tr.sample(t).angular_velocity, w, atol=1e-8)


def test_a_longer_trapezoid_keeps_its_acceleration_and_cruises_slower():
    v, a = 0.1, 0.3
    fast = rest_to_rest(START, GOAL, kind="trapezoidal", velocity_limit=v, acceleration_limit=a)
    slow = rest_to_rest(START, GOAL, 2 * fast.duration, kind="trapezoidal", velocity_limit=v,
                        acceleration_limit=a)
    assert slow.duration == 2 * fast.duration
    vf, af = fast.limits()
    vs, as_ = slow.limits()
    np.testing.assert_allclose(as_, af, rtol=1e-12)
    assert np.all(vs <= vf) and np.max(vs) < 0.99 * np.max(vf)
    s = slow.sample([0.0, slow.duration])
    np.testing.assert_allclose(s.q, [START, GOAL], atol=1e-15)
