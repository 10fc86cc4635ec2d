"""The QP answer's candidates (:mod:`cdpr.tensions.qpcheck`) against numpy written from the equations.

- the re-solve on the active set equals numpy's minimum-norm least squares (``lstsq``) on the
  moving cables with the held ones at their bounds, for the minimum norm and a weighted
  objective, on random poses with a random active set, rank-deficient ``W_F`` included;
- the projection equals ``t + lstsq(W_F, b - W_F t_F)``;
- the re-solve with the bounds the first re-solve crossed held too, likewise;
- the choice is the admissible candidate of smallest ``max(residual, violation)`` (numpy), the
  backend's own answer only when it reported success, except that a re-solve within
  ``max(100 least, 1e-6 residual bound)`` of the least comes first; none when none passes.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cdpr.tensions.evaluation import evaluate_one
from cdpr.tensions.qpcheck import candidates_function

REL = 1e-9  # normal equations against an SVD least squares: conditioning, not tolerance


def _inputs(seed, m, k, deficient, weighted):
    rng = np.random.default_rng(seed)
    d = 6
    W = rng.normal(size=(d, m))
    if deficient:
        W[5] = 0.0
    t_in = rng.uniform(5.0, 40.0, m)
    w = -W @ t_in
    lo, hi = np.full(m, 2.0), np.full(m, 45.0)
    idx = tuple(range(m - k, m))
    vals = t_in[m - k:]
    t = t_in + rng.normal(scale=1e-6, size=m)  # a backend's answer, off by its tolerance
    free = [j for j in range(m) if j not in idx]
    held = rng.choice(free, size=2, replace=False)  # two cables on their bounds
    t[held[0]], t[held[1]] = lo[held[0]], hi[held[1]] - 1e-12
    t[list(idx)] = vals
    ref = rng.uniform(0.0, 30.0, m) if weighted else np.zeros(m)
    wts = rng.uniform(0.5, 3.0, m) if weighted else np.ones(m)
    return W, w, lo, hi, idx, vals, t, ref, wts, free


def _numpy_candidates(W, w, lo, hi, idx, vals, t, ref, wts, free, atol):
    """The polish and the projection, written from the equations with numpy's lstsq."""
    WF = W[:, free]
    b = -(w + W[:, list(idx)] @ vals)
    tF, loF, hiF = t[free], lo[free], hi[free]
    r, s = ref[free], 1.0 / np.sqrt(wts[free])

    def resolve(at_lo, at_hi):
        x = np.where(at_lo, loF, np.where(at_hi, hiF, tF))
        mv = ~(at_lo | at_hi)
        if mv.any():
            c = b - WF[:, ~mv] @ x[~mv] - WF[:, mv] @ r[mv]
            x[mv] = r[mv] + s[mv] * np.linalg.lstsq(WF[:, mv] * s[mv], c, rcond=None)[0]
        return x

    at_lo, at_hi = tF - loF <= atol, hiF - tF <= atol
    x = resolve(at_lo, at_hi)
    x2 = resolve(at_lo | (x < loF), at_hi | (x > hiF))  # the bounds the first one crossed held
    polish, grown, project = t.copy(), t.copy(), t.copy()
    polish[free], grown[free] = x, x2
    project[free] += np.linalg.lstsq(WF, b - WF @ tF, rcond=None)[0]
    return polish, grown, project


def _call(W, w, lo, hi, idx, vals, t, ref, wts, s):
    d, m = W.shape
    return evaluate_one(candidates_function(d, m, idx), W, w, lo, hi, np.asarray(vals, float),
                        t, ref, wts, np.asarray(s, float)).copy()


def _residual_violation(W, w, t, lo, hi):
    return np.abs(W @ t + w).max(), max(np.max(lo - t), np.max(t - hi), 0.0)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), m=st.sampled_from([8, 9, 10]), k=st.integers(0, 1),
       deficient=st.booleans(), weighted=st.booleans())
def test_candidates_equal_numpy_least_squares_and_the_choice_numpys(seed, m, k, deficient,
                                                                    weighted):
    W, w, lo, hi, idx, vals, t, ref, wts, free = _inputs(seed, m, k, deficient, weighted)
    atol = 1e-9 * 45.0
    polish, grown, project = _numpy_candidates(W, w, lo, hi, idx, vals, t, ref, wts, free, atol)
    scale = np.abs(t).max()
    rw, rv = 1e-7 * 45.0 * np.abs(W).max(), 1e-7 * 45.0
    for raw in (0.0, 1.0):
        out = _call(W, w, lo, hi, idx, vals, t, ref, wts, [atol, rw, rv, raw])
        m_ = W.shape[1]
        got, res, viol, ok, choice = out[:m_], out[m_], out[m_ + 1], out[m_ + 2], out[m_ + 3]
        cands = [polish, grown, project] + ([t] if raw else [])
        rvs = [_residual_violation(W, w, c, lo, hi) for c in cands]
        good = [r <= rw and v <= rv for r, v in rvs]
        assert bool(ok) == any(good)
        if not any(good):
            assert choice == -1 and np.isnan(got).all()
            continue
        acc = [max(r, v) if g else np.inf for (r, v), g in zip(rvs, good, strict=True)]
        close = max(100 * min(acc), 1e-6 * rw)
        tier = [c for c in (0, 1) if acc[c] <= close]  # a re-solve as accurate comes first
        tier = tier or [c for c in range(len(cands)) if good[c]]
        assert int(choice) in tier
        want = min(tier, key=lambda c: acc[c])
        # the chosen tensions are the numpy candidate (to the conditioning of the solves);
        # where two candidates tie at rounding, either is the most accurate of its tier
        np.testing.assert_allclose(got, cands[int(choice)], rtol=0, atol=REL * scale)
        assert good[int(choice)]
        best = min(max(rvs[c]) for c in tier if good[c])
        assert max(res, viol) <= best + 1e-12 * scale, (choice, want)
        np.testing.assert_allclose([res, viol], _residual_violation(W, w, got, lo, hi),
                                   rtol=0, atol=1e-12 * scale)


@pytest.mark.parametrize("deficient", [False, True])
def test_an_answer_far_from_the_equalities_has_only_its_corrections(deficient):
    """The backend's answer off the equalities is not admissible; the corrections are."""
    W, w, lo, hi, idx, vals, t, ref, wts, free = _inputs(3, 9, 1, deficient, False)
    t = t.copy()
    t[free[0]] += 0.5
    out = _call(W, w, lo, hi, idx, vals, t, ref, wts, [1e-9 * 45, 1e-7 * 45 * 3, 1e-7 * 45, 1.0])
    assert out[9 + 2] == 1.0 and out[9 + 3] in (0.0, 1.0, 2.0)
    r, v = _residual_violation(W, w, out[:9], lo, hi)
    assert r <= 1e-7 * 45 * 3 and v <= 1e-7 * 45
