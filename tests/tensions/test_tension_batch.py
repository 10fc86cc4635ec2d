"""distribute_batch (many poses, one free redundancy) against distribute one pose at a time."""

from __future__ import annotations

import numpy as np
import pytest

from cdpr.errors import InvalidInputError
from cdpr.tensions import distribute, distribute_batch
from cdpr.tensions.segment import SEGMENT_REASONS


def poses(n=120, m=8, seed=0):
    """Random wrench matrices and wrenches: about half of the poses feasible."""
    rng = np.random.default_rng(seed)
    W = rng.normal(size=(n, 6, m))
    t_in = rng.uniform(2.0, 40.0, (n, m))
    w = -np.einsum("nij,nj->ni", W, t_in) + rng.normal(scale=5.0, size=(n, 6))
    return W, w, np.full(m, 1.0), np.full(m, 50.0), t_in[:, -1]


@pytest.mark.parametrize("objective, kw", [
    ("min-norm", {}), ("reference", {}),
    ("weighted", {"weights": np.linspace(1.0, 3.0, 8), "reference": np.full(8, 7.0)})])
def test_batch_equals_distribute_pose_by_pose(objective, kw):
    W, w, lo, hi, spring = poses()
    batch = distribute_batch(W, w, lo, hi, ([7], spring[:, None]), objective=objective, **kw)
    assert 0 < batch.feasible.sum() < len(W)
    for i in range(len(W)):
        one = distribute(W[i].tolist(), w[i], lo, hi, {7: float(spring[i])},
                         objective=objective, **kw)  # the general path
        assert one.feasible == batch.feasible[i]
        np.testing.assert_allclose(batch.tensions[i], one.tensions, rtol=0, atol=1e-9)
        np.testing.assert_allclose(batch.margin[i], one.margin, rtol=0, atol=1e-9)
        np.testing.assert_allclose(batch.residual[i], one.residual, rtol=0, atol=1e-9)
        np.testing.assert_allclose(batch.violation[i], one.violation, rtol=0, atol=1e-9)
        if not one.feasible:
            assert batch.segment.reason_text(i) == one.reason
            assert SEGMENT_REASONS[batch.reason[i]] == "bounds"


def test_batch_singular_pose_and_bad_input():
    W, w, lo, hi, spring = poses(n=4)
    W[2, :, 1] = W[2, :, 0]  # two equal columns in the first six: still rank 6 with the 7th
    W[3, :, :7] = np.outer(np.arange(6.0), np.ones(7))  # rank 1: singular
    batch = distribute_batch(W, w, lo, hi, ([7], spring[:, None]))
    assert batch.reason[3] == 3 and not batch.feasible[3] and np.isnan(batch.tensions[3]).all()
    one = distribute(W[2], w[2], lo, hi, {7: float(spring[2])})
    np.testing.assert_allclose(batch.tensions[2], one.tensions, rtol=0, atol=1e-9)
    W[0, 0, 0] = np.nan
    with pytest.raises(InvalidInputError, match="W"):
        distribute_batch(W, w, lo, hi, ([7], spring[:, None]))
    with pytest.raises(InvalidInputError, match="objective"):
        distribute_batch(W[1:], w[1:], lo, hi, ([7], spring[1:, None]), objective="max")
    with pytest.raises(InvalidInputError, match="weights"):
        distribute_batch(W[1:], w[1:], lo, hi, ([7], spring[1:, None]), objective="weighted",
                         weights=-np.ones(8))


def test_a_pickled_or_copied_batch_keeps_its_tensions_read_only():
    """A batch's tensions are read-only as answered, and again after pickle or deepcopy."""
    import copy
    import pickle

    rng = np.random.default_rng(4)
    W = rng.normal(size=(5, 6, 8))
    w = -np.einsum("nij,nj->ni", W, rng.uniform(5.0, 30.0, (5, 8)))
    b = distribute_batch(W, w, np.full(8, 1.0), np.full(8, 50.0), ([7], [12.0]))
    assert not b.tensions.flags.writeable
    for back in [pickle.loads(pickle.dumps(b, p)) for p in range(pickle.HIGHEST_PROTOCOL + 1)] \
            + [copy.deepcopy(b), copy.copy(b)]:
        assert not back.tensions.flags.writeable
        np.testing.assert_array_equal(back.tensions, b.tensions)
        np.testing.assert_array_equal(back.feasible, b.feasible)
        np.testing.assert_array_equal(back.margin, b.margin)
        np.testing.assert_array_equal(back.segment.lambda_min, b.segment.lambda_min)
