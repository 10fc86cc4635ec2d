"""The QP's preparation of one pose (:func:`cdpr.tensions.qpcheck.prep_function`) against numpy.

Run as :func:`~cdpr.tensions.qp.distribute` runs it, through the thread's
:class:`~cdpr.tensions.qpone.QPBuffers`:

- its elimination is :func:`cdpr.tensions.problem.eliminate`'s, bit for bit;
- the inside test equals numpy written from the equations on the margin's free solutions
  (:func:`cdpr.tensions.margin.unit_solutions`): ``t_p`` within every bound, or
  ``t_p + N N^T (c - t_p)`` with ``c`` the mid-range;
- the QP's data equal ``W_F`` with its rows scaled to unit norm, the right-hand side and the
  bounds divided by the scale (numpy, to rounding);
- an ill-conditioned pose (a row of W nearly proportional to another) is not ``regular``:
  left to the general path.
"""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cdpr.tensions.margin import unit_solutions
from cdpr.tensions.problem import eliminate
from cdpr.tensions.qpcheck import PREP_TAIL, prep_eliminated
from cdpr.tensions.qpone import qp_buffers


def prep_one(W, w, lo, hi, idx, vals):
    """The prep Function on one pose: (Eliminated, tail as a dict, the QP's data), copies."""
    d, m = W.shape
    b = qp_buffers(d, m, tuple(int(j) for j in idx))
    b.mat[...], b.w[...], b.lo[...], b.hi[...], b.vals[...] = W, w, lo, hi, vals
    b.prep.run()
    out = b.prep.out.copy()
    tail = dict(zip(PREP_TAIL, out[-len(PREP_TAIL):].tolist(), strict=True))
    E = prep_eliminated(out, d, b.free, b.fixed_at, vals.copy())
    return E, tail, (b.A.copy(), b.b.copy(), b.lb.copy(), b.ub.copy())


def _problem(seed, m, k, noise):
    rng = np.random.default_rng(seed)
    W = rng.normal(size=(6, m))
    t_in = rng.uniform(2.0, 40.0, m)
    w = -W @ t_in + rng.normal(scale=noise, size=6)
    lo, hi = rng.uniform(0.5, 1.5, m), rng.uniform(45.0, 60.0, m)
    idx = np.arange(m - k, m)
    return W, w, lo, hi, idx, t_in[m - k:].copy()


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), m=st.sampled_from([8, 9, 10]), k=st.integers(0, 2),
       noise=st.sampled_from([0.0, 5.0, 60.0]))
def test_prep_equals_the_numpy_steps(seed, m, k, noise):
    W, w, lo, hi, idx, vals = _problem(seed, m, k, noise)
    if m - k < 8:
        return  # fewer than two free redundancies: not prep's case
    E, tail, (A, bb, lb, ub) = prep_one(W, w, lo, hi, idx, vals)
    assert tail["regular"] and tail["valid"] and tail["spread"]
    inside = tail["inside"]
    assert tail["fixed_clearance"] == E.fixed_clearance[0] and tail["scale"] == E.scale[0]
    assert tail["w_max"] == np.abs(w).max() and tail["W_max"] == np.abs(W).max()
    ref = eliminate(W[None], w[None], lo[None], hi[None], idx, vals[None])
    for name in ("free", "idx", "WF", "b", "loF", "hiF", "vals", "fixed_clearance", "scale"):
        assert np.array_equal(getattr(E, name), getattr(ref, name)), name
    sol = unit_solutions(ref)
    _, lu, hu, tp, N, regular = (x[0] for x in sol[:6])
    assert regular
    c = 0.5 * (lu + hu)
    mid = tp + N @ (N.T @ (c - tp))
    clear = lambda t: np.min(np.minimum(t - lu, hu - t))  # noqa: E731
    assert inside == (clear(tp) >= 0.0 or clear(mid) >= 0.0)
    s = float(ref.scale[0]) / 100.0
    rows = np.linalg.norm(ref.WF[0], axis=1)
    np.testing.assert_allclose(A, ref.WF[0] / rows[:, None], rtol=1e-14, atol=0)
    np.testing.assert_allclose(bb, ref.b[0] / (rows * s), rtol=1e-13, atol=0)
    np.testing.assert_array_equal(lb, ref.loF[0] / s)
    np.testing.assert_array_equal(ub, ref.hiF[0] / s)


def test_an_ill_conditioned_pose_is_left_to_the_general_path():
    W, w, lo, hi, idx, vals = _problem(1, 8, 0, 0.0)
    W[5] = 1e-9 * W[4]  # two rows nearly proportional: W_F's Gram matrix ill conditioned
    assert not prep_one(W, w, lo, hi, idx, vals)[1]["regular"]


def test_a_pinned_free_cable_or_a_nan_is_flagged():
    W, w, lo, hi, idx, vals = _problem(2, 8, 0, 0.0)
    hi[3] = lo[3]
    assert not prep_one(W, w, lo, hi, idx, vals)[1]["spread"]
    w[0] = np.nan
    assert not prep_one(W, w, lo, hi, idx, vals)[1]["valid"]
