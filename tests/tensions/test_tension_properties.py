"""Property-based tests of cdpr.tensions (hypothesis): random problems on every backend.

Problems are drawn from a seed: random 6 x m wrench matrices (m = 6..10, up to two fixed
tensions), wrench rows scaled by 1e-6..1e5 (other units), and bounds that are loose, tight
(a window of 1e-5 N around an admissible distribution), coinciding on a cable, or infeasible.
Asserted for every installed qpsolvers backend and the exact path:

- an answer called feasible satisfies ``|W t + w|_inf <= tol`` and the bounds, checked here;
- an answer called infeasible carries a reason, and ``strict=True`` raises a cdpr error;
- bad inputs raise a :class:`cdpr.errors.CdprError` subclass, never another exception;
- every call returns (a thread with a generous deadline; no timing is asserted otherwise).
"""

from __future__ import annotations

import threading

import numpy as np
import pytest
import qpsolvers
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from cdpr import CdprError, InfeasibleTensionError
from cdpr.tensions import DEFAULT_TOL, capacity_margin, distribute

SOLVERS = list(qpsolvers.available_solvers)
DEADLINE_S = 60.0  # generous: a call that hangs (minutes) fails, a slow machine does not
SETTINGS = settings(max_examples=60, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])


def _problem(seed: int, m: int, k: int, scale: float, kind: str):
    rng = np.random.default_rng(seed)
    W = rng.normal(size=(6, m))
    W[3:] *= rng.uniform(0.05, 1.0)
    t_in = rng.uniform(5.0, 45.0, m)
    w = -W @ t_in
    lo, hi = np.full(m, 1.0), np.full(m, 50.0)
    if kind == "tight":
        lo, hi = t_in - 1e-5, t_in + 1e-5
    elif kind == "pinned":
        j = int(rng.integers(m))
        lo[j] = hi[j] = t_in[j]
    elif kind == "infeasible":
        w = w + rng.normal(scale=200.0, size=6)
    fixed = {j: float(t_in[j]) for j in range(m - k, m)}
    return W * scale, w * scale, lo, hi, fixed


def _returns(fn):
    box: dict = {}

    def run():
        try:
            box["out"] = fn()
        except BaseException as err:  # re-raised in the test's thread
            box["err"] = err

    th = threading.Thread(target=run, daemon=True)
    th.start()
    th.join(DEADLINE_S)
    assert not th.is_alive(), f"no answer within {DEADLINE_S} s"
    if "err" in box:
        raise box["err"]
    return box["out"]


@SETTINGS
@given(seed=st.integers(0, 2**31), m=st.integers(6, 10), k=st.integers(0, 2),
       scale=st.sampled_from([1e-6, 1e-3, 1.0, 1e3, 1e5]),
       kind=st.sampled_from(["loose", "tight", "pinned", "infeasible"]),
       solver=st.sampled_from([*SOLVERS, "exact"]),
       objective=st.sampled_from(["min-norm", "reference"]))
# proxqp's answer at a 1e7 N wrench: the projection's normal equations alone left 9.5e-7 N
@example(seed=62610757, m=6, k=0, scale=1e5, kind="tight", solver="proxqp",
         objective="min-norm")
def test_feasible_answers_pass_an_independent_check(seed, m, k, scale, kind, solver,
                                                    objective):
    W, w, lo, hi, fixed = _problem(seed, m, k, scale, kind)
    kw = {"exact": True} if solver == "exact" else {"solver": solver, "exact": False}
    r = _returns(lambda: distribute(W, w, lo, hi, fixed, objective=objective, **kw))
    t = np.asarray(r.tensions)
    if r.feasible:
        assert np.all(np.isfinite(t))
        assert np.abs(W @ t + w).max() <= DEFAULT_TOL
        assert np.all(t >= lo - DEFAULT_TOL) and np.all(t <= hi + DEFAULT_TOL)
        for j, v in fixed.items():
            assert t[j] == v
        assert r.reason == ""
    else:
        assert r.reason
        with pytest.raises(InfeasibleTensionError):
            r.require()
    if kind in ("loose", "tight", "pinned") and m - k >= 6:
        # built around an admissible distribution: the exact margin says feasible, and only a
        # solver failure (named as such) may disagree
        cap = capacity_margin(W[None], w[None], lo[None], hi[None], list(fixed),
                              np.array([list(fixed.values())])) if m - k >= 7 else None
        if cap is not None:
            assert cap["margin"][0] >= -DEFAULT_TOL
        if not r.feasible:
            assert r.reason.startswith("solver failed"), r.reason


_BAD = st.sampled_from([
    {"W": np.full((6, 8), np.nan)},
    {"W": np.ones((5, 8))},
    {"W": "abc"},
    {"w": np.ones(5)},
    {"w": [np.inf] * 6},
    {"tmin": np.full(8, 60.0)},  # above tmax
    {"tmax": np.ones(3)},
    {"fixed": {9: 1.0}},
    {"fixed": {0.5: 1.0}},
    {"fixed": ([1, 1], [2.0, 2.0])},
    {"solver": "no-such-solver"},
    {"objective": "max-norm"},
    {"objective": "weighted"},  # weights missing
    {"objective": "weighted", "weights": -np.ones(8)},
    {"tol": -1.0},
    {"tol": float("nan")},
    {"names": ["a", "b"]},
])


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31), bad=_BAD)
def test_every_refusal_is_a_cdpr_error(seed, bad):
    W, w, lo, hi, fixed = _problem(seed, 8, 1, 1.0, "loose")
    args = {"W": W, "w": w, "tmin": lo, "tmax": hi, "fixed": fixed, **bad}
    with pytest.raises(CdprError):
        distribute(**args)
