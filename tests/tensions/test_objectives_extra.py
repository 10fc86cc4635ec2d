"""distribute's min-inf, puncture and barycentre objectives against independent oracles.

min-inf: scipy's HiGHS LP on the full problem (tensions and the norm bound as variables, the
equalities kept); barycentre: brute-force enumeration of the polytope's vertices (every choice of
r cables at a bound, the rest solved), their centroid by scipy's ConvexHull; puncture: the
definition's construction (the line from numpy's minimum-norm solution through the improved
closed form of tests/closed_form_reference.py, the smallest parameter inside the bounds by a
1-D LP).
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from closed_form_reference import improved_closed_form
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import null_space
from scipy.optimize import linprog
from scipy.spatial import ConvexHull

from cdpr.errors import InvalidInputError, UnknownMethodError
from cdpr.tensions import distribute


def _problem(seed, m):
    rng = np.random.default_rng(seed)
    W = rng.normal(size=(6, m))
    lo, hi = rng.uniform(0.5, 2, m), rng.uniform(8, 12, m)
    t_star = rng.uniform(lo + 0.5, hi - 0.5)
    return W, -W @ t_star, lo, hi


def _vertices(W, w, lo, hi):
    """Brute force: r cables at a bound, the other m - r solved exactly; the feasible ones."""
    d, m = W.shape
    r = m - d
    out = []
    for act in itertools.combinations(range(m), r):
        rest = [j for j in range(m) if j not in act]
        for side in itertools.product((0, 1), repeat=r):
            t = np.empty(m)
            t[list(act)] = [hi[j] if s else lo[j] for j, s in zip(act, side, strict=True)]
            A = W[:, rest]
            if abs(np.linalg.det(A)) < 1e-10:
                continue
            t[rest] = np.linalg.solve(A, -w - W[:, list(act)] @ t[list(act)])
            if np.all(t >= lo - 1e-9) and np.all(t <= hi + 1e-9):
                out.append(t)
    return np.array(out)


def _centroid(V, W):
    r = W.shape[1] - W.shape[0]
    Z = null_space(W)
    X = (V - V[0]) @ Z
    if r == 1:
        return V[np.argmin(X[:, 0])] / 2 + V[np.argmax(X[:, 0])] / 2
    hull = ConvexHull(X)
    P = X[hull.vertices]  # counter-clockwise
    c, a = np.zeros(2), 0.0
    for i in range(1, len(P) - 1):
        (ax, ay), (bx, by) = P[i] - P[0], P[i + 1] - P[0]
        ai = 0.5 * abs(ax * by - ay * bx)
        c += ai * (P[0] + P[i] + P[i + 1]) / 3
        a += ai
    return V[0] + Z @ (c / a)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000), st.sampled_from([7, 8]))
def test_barycentre_against_vertex_enumeration(seed, m):
    W, w, lo, hi = _problem(seed, m)
    res = distribute(W, w, lo, hi, objective="barycentre")
    assert res.feasible
    expect = _centroid(_vertices(W, w, lo, hi), W)
    np.testing.assert_allclose(res.tensions, expect, atol=1e-7 * hi.max())


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000), st.sampled_from([7, 8, 9]), st.booleans())
def test_min_inf_against_full_lp(seed, m, fix):
    W, w, lo, hi = _problem(seed, m)
    fixed = {0: float((lo[0] + hi[0]) / 2)} if fix else None
    if fix:  # a feasible problem with cable 0 at its mid-range
        rng = np.random.default_rng(seed + 1)
        t = rng.uniform(lo + 0.5, hi - 0.5)
        t[0] = fixed[0]
        w = -W @ t
    res = distribute(W, w, lo, hi, fixed=fixed, objective="min-inf")
    assert res.feasible and res.solver == "highs"
    free = np.arange(1 if fix else 0, m)
    # oracle: variables (t, s); min s; W t = -w; |t_j| <= s on the free cables
    nf = free.size
    A_ub = np.zeros((2 * nf, m + 1))
    A_ub[np.arange(nf), free], A_ub[nf + np.arange(nf), free] = 1.0, -1.0
    A_ub[:, -1] = -1.0
    bounds = [*zip(lo, hi, strict=True), (None, None)]
    if fix:
        bounds[0] = (fixed[0], fixed[0])
    c = np.zeros(m + 1)
    c[-1] = 1.0
    ref = linprog(c, A_ub=A_ub, b_ub=np.zeros(2 * nf), A_eq=np.hstack([W, np.zeros((6, 1))]),
                  b_eq=-w, bounds=bounds, method="highs")
    assert ref.status == 0
    assert np.abs(res.tensions[free]).max() == pytest.approx(ref.fun, abs=1e-7 * hi.max())
    np.testing.assert_allclose(W @ res.tensions + w, 0, atol=1e-8 * hi.max())


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000), st.sampled_from([7, 8, 9]))
def test_puncture_against_its_construction(seed, m):
    W, w, lo, hi = _problem(seed, m)
    res = distribute(W, w, lo, hi, objective="puncture")
    t0 = np.linalg.pinv(W) @ -w
    tc, _ = improved_closed_form(W, w, lo, hi)  # WireX's line: through its improved closed form
    d = tc - t0
    # smallest s with lo <= t0 + s d <= hi: a 1-D LP
    lp = linprog([1.0], A_ub=np.concatenate([d, -d])[:, None],
                 b_ub=np.concatenate([hi - t0, t0 - lo]), bounds=[(None, None)], method="highs")
    if lp.status != 0:  # the line misses the bounds: the method has no answer
        assert not res.feasible
        return
    assert res.feasible
    np.testing.assert_allclose(res.tensions, t0 + lp.x[0] * d, atol=1e-7 * hi.max())


def test_barycentre_with_a_fixed_tension():
    # 9 cables, one fixed: two free redundancies; the oracle enumerates the reduced problem's
    W, _, lo, hi = _problem(5, 9)
    t = np.random.default_rng(6).uniform(lo + 0.5, hi - 0.5)
    w = -W @ t
    res = distribute(W, w, lo, hi, fixed={4: float(t[4])}, objective="barycentre")
    free = np.arange(9) != 4
    WF, wF = W[:, free], w + W[:, 4] * t[4]
    expect = _centroid(_vertices(WF, wF, lo[free], hi[free]), WF)
    assert res.feasible and res.tensions[4] == t[4]
    np.testing.assert_allclose(res.tensions[free], expect, atol=1e-7 * hi.max())


def test_refusals_and_infeasible():
    W, w, lo, hi = _problem(1, 10)  # four redundancies: no exact barycentre
    with pytest.raises(InvalidInputError, match="barycentre"):
        distribute(W, w, lo, hi, objective="barycentre")
    with pytest.raises(InvalidInputError, match="reference"):
        distribute(W, w, lo, hi, objective="min-inf", reference=lo)
    with pytest.raises(UnknownMethodError, match="puncture"):
        distribute(W, w, lo, hi, objective="centre")
    res = distribute(W, w * 100, lo, hi, objective="min-inf")
    assert not res.feasible and res.margin < 0
