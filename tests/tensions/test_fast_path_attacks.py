"""Attacks on the tension fast paths (issue 21): threads, the caller's arrays, block edges.

Every answer is checked against the same call made once, single-threaded, on pristine copies of
the inputs (bit for bit), or against CasADi's interpreter where the compiled path is attacked.
"""

from __future__ import annotations

import numpy as np
import pytest

from cdpr.tensions import distribute_batch


def _batch(n: int, m: int = 7, seed: int = 0) -> tuple:
    """N random poses of a 6 x m wrench matrix, bounds [1, 30] N: feasible and infeasible mixed.

    Even poses balance tensions drawn in [5, 25] N (feasible), odd ones a random wrench.
    """
    rng = np.random.default_rng(seed)
    W = rng.normal(size=(n, 6, m))
    w = 5.0 * rng.normal(size=(n, 6))
    w[::2] = -np.einsum("nij,nj->ni", W[::2], rng.uniform(5.0, 25.0, size=(len(w[::2]), m)))
    return W, w, np.full(m, 1.0), np.full(m, 30.0)


def test_batch_result_does_not_alias_the_callers_bounds():
    W, w, lo, hi = _batch(40)
    b = distribute_batch(W, w, lo, hi)
    i = int(np.flatnonzero(b.reason == 1)[0])  # an empty segment: its reason names the bounds
    text, tmin, tmax = b.segment.reason_text(i), b.segment.tmin.copy(), b.segment.tmax.copy()
    lo[:], hi[:], W[:], w[:] = 5.0, 7.0, 0.0, 0.0  # the caller reuses its arrays
    assert b.segment.reason_text(i) == text
    np.testing.assert_array_equal(b.segment.tmin, tmin)
    np.testing.assert_array_equal(b.segment.tmax, tmax)
    assert "30 N" in text or "1 N" in text


def _one_pose_problems() -> list:
    """Single poses of two shapes (6 x 7 free; 6 x 8 with cable 0 fixed): (args, fixed)."""
    W7, w7, lo7, hi7 = _batch(12, 7, seed=1)
    W8, w8, lo8, hi8 = _batch(12, 8, seed=2)
    probs = [((W7[i], w7[i], lo7, hi7), None) for i in range(12)]
    probs += [((W8[i], w8[i], lo8, hi8), {0: 12.5}) for i in range(12)]
    return probs


def _fields(r) -> tuple:
    return (r.tensions.tobytes(), r.feasible, r.reason, r.residual, r.violation, r.margin,
            r.solver)


@pytest.mark.parametrize("attack", ["clear", "evict"])
def test_threads_distribute_while_the_cache_is_cleared(attack, monkeypatch):
    import threading

    from cdpr import cache
    from cdpr.tensions import distribute

    probs = _one_pose_problems()
    want = [_fields(distribute(*a, fixed=f)) for a, f in probs]  # single thread, first
    assert {r[6] for r in want} == {"exact"} and len({r[1] for r in want}) == 2
    if attack == "evict":  # a tiny bound: every new entry evicts another
        monkeypatch.setattr(cache, "MAX_ENTRIES", 2)
    stop, errors, got = threading.Event(), [], {}

    def worker(k: int) -> None:
        try:
            order = probs if k % 2 else probs[::-1]  # the same and different shapes at once
            for _ in range(40):  # past COMPILE_AFTER calls: the buffers switch to compiled
                for a, f in order:
                    got.setdefault(k, set()).add(
                        (id(a[0]), _fields(distribute(*a, fixed=dict(f) if f else None))))
        except BaseException as err:
            errors.append(err)

    def clearer() -> None:
        while not stop.wait(0.01):  # every 10 ms (each clear costs the workers rebuilds)
            cache.clear() if attack == "clear" else cache.cached(("test.evict", object()), object)

    threads = [threading.Thread(target=worker, args=(k,)) for k in range(4)]
    c = threading.Thread(target=clearer)
    c.start()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    stop.set()
    c.join()
    assert not errors, errors
    expect = {(id(a[0]), r) for (a, _), r in zip(probs, want, strict=True)}
    for k in range(4):
        assert got[k] == expect  # every answer bit for bit the single thread's
