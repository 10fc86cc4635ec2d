r"""The thin single-pose paths of :func:`cdpr.tensions.qp.distribute`: inputs and the exact line.

- :func:`fast_inputs`: the input checks of one pose for the common case (float64 arrays of the
  right shapes, a mapping or ``None`` of fixed tensions) in a few vectorised calls; None sends the
  caller to the full checks of :mod:`cdpr.tensions.inputs` (which then name the bad argument).
- :func:`exact_line`: with one free redundancy, the particular (minimum-norm) solution and the
  unit null direction of the free cables' ``W_F`` (d x (d + 1)) without an SVD: one LU solve with
  two right-hand sides. None when the square block is (nearly) singular: the caller then uses
  the SVD.
- :func:`line_clearances`: the feasible interval of ``lambda`` along ``t_F + lambda n`` and the
  exact 1-D max-min margin of one pose (one pose of :func:`cdpr.tensions.segment.line_interval`).
- :func:`exact_answer`: distribute's answer without a QP when at most one redundancy is free.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from functools import lru_cache
from typing import Any

import numpy as np
from scipy.linalg.lapack import dgesv

from cdpr.tensions.inputs import bound_text
from cdpr.tensions.segment import TensionSegment, line_interval

#: The line's helpers are public; fast_inputs, free_cables and exact_answer are distribute's
#: own steps (like the checks of cdpr.tensions.inputs).
__all__ = ["RANK_RATIO", "exact_line", "exact_square", "line_clearances"]

#: A square block is treated as singular when an LU pivot is below this fraction of the largest.
RANK_RATIO = 1e-10


def fast_inputs(W: Any, w: Any, tmin: Any, tmax: Any, fixed: Any, dof: int
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                           np.ndarray] | None:
    """``(W, w, lo, hi, idx, vals)`` checked in a few calls, or None for the full checks."""
    f64 = np.float64
    if not (type(W) is np.ndarray and type(w) is np.ndarray and type(tmin) is np.ndarray
            and type(tmax) is np.ndarray and W.dtype == w.dtype == tmin.dtype == tmax.dtype == f64
            and W.ndim == 2):
        return None
    d, m = W.shape
    if d != dof or m < 1 or w.shape != (dof,) or tmin.shape != (m,) or tmax.shape != (m,):
        return None
    # one reduction per array: a NaN or inf anywhere makes the sum non-finite (an overflow of
    # finite entries too: then the full checks decide)
    if not (math.isfinite(W.sum()) and math.isfinite(w.sum()) and math.isfinite(tmin.sum())
            and math.isfinite(tmax.sum())) or not (tmin <= tmax).all():
        return None
    if fixed is None:
        return W, w, tmin, tmax, _EMPTY_INT, _EMPTY
    if not isinstance(fixed, Mapping) or not fixed:
        return None
    keys = sorted(fixed)
    vals = []
    for k in keys:
        v = fixed[k]
        if (type(k) is not int or not 0 <= k < m or isinstance(v, bool)
                or not isinstance(v, (int, float, np.floating, np.integer))
                or not math.isfinite(v)):
            return None
        vals.append(float(v))
    return W, w, tmin, tmax, np.array(keys), np.array(vals)


_EMPTY_INT = np.zeros(0, dtype=int)
_EMPTY_INT.setflags(write=False)
_EMPTY = np.zeros(0)
_EMPTY.setflags(write=False)


@lru_cache(maxsize=256)
def _free(m: int, fixed: tuple[int, ...]) -> np.ndarray:
    free = np.array([j for j in range(m) if j not in fixed], dtype=int)
    free.setflags(write=False)
    return free


def free_cables(m: int, idx: np.ndarray) -> np.ndarray:
    """The (read-only, cached) indices of the cables not in ``idx`` among ``m``."""
    return _free(m, tuple(idx.tolist()))


def _solve(A: np.ndarray, B: np.ndarray) -> np.ndarray | None:
    """LAPACK ``gesv`` (LU, partial pivoting) of ``A X = B``; None when ``A`` is nearly singular.

    Nearly singular: an LU pivot below ``RANK_RATIO`` of the largest (the caller then uses an SVD).
    """
    lu, _, x, info = dgesv(A, B)
    if info != 0:
        return None
    piv = np.abs(lu.diagonal())
    if not piv.min() > RANK_RATIO * piv.max():
        return None
    return x


def exact_line(WF: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """Minimum-norm solution ``t_F`` of ``W_F t_F = b`` and the unit null direction ``n``.

    ``W_F = [A | a]`` is d x (d + 1). One LU solve of ``A [x, y] = [b, a]`` gives a particular
    solution ``[x; 0]`` and the null direction ``[-y; 1]`` (normalised, oriented with
    ``sum(n) >= 0``); the particular solution is then projected orthogonally to ``n`` (the
    minimum-norm solution). None when ``A`` is nearly singular (see :func:`_solve`).
    """
    d = WF.shape[0]
    B = np.empty((d, 2))
    B[:, 0] = b
    B[:, 1] = WF[:, d]
    xy = _solve(WF[:, :d], B)
    if xy is None:
        return None
    n = np.empty(d + 1)
    n[:d] = -xy[:, 1]
    n[d] = 1.0
    nn = math.sqrt(n @ n)
    n /= nn if n.sum() >= 0 else -nn
    t = np.empty(d + 1)
    t[:d] = xy[:, 0]
    t[d] = 0.0
    t -= (t @ n) * n
    return t, n


def exact_square(WF: np.ndarray, b: np.ndarray) -> np.ndarray | None:
    """The unique solution of a square ``W_F t_F = b``; None when ``W_F`` is nearly singular."""
    return _solve(WF, b)


def line_clearances(tF: np.ndarray, n: np.ndarray, lo: np.ndarray, hi: np.ndarray
                    ) -> tuple[float, float, int, int, float]:
    """``lambda_min, lambda_max`` [N], the cables setting them and the margin [N], one pose.

    Along ``t = tF + lambda n`` each cable gives an increasing and a decreasing clearance; the
    interval is where all are >= 0, the margin the largest over ``lambda`` of the smallest
    clearance. One pose of :func:`cdpr.tensions.segment.line_interval` (the same formulas).
    """
    lam_min, lam_max, j_lo, j_hi, margin, _ = line_interval(tF[None], n[None], lo[None],
                                                            hi[None])
    return (float(lam_min[0]), float(lam_max[0]), int(j_lo[0]), int(j_hi[0]),
            float(margin[0]))


def exact_answer(W, w, WF, b, lo, hi, t0, free, ref, wts, tol, fixed_dist, nm):
    r"""The QP's answer without a QP when at most one redundancy is free (None if singular).

    Returns ``(t, feasible, reason, margin)`` for :func:`cdpr.tensions.qp.distribute` (``W``,
    ``w`` the problem, ``WF``, ``b`` its free part, ``t0`` the fixed tensions embedded, ``free``
    the free cables, ``ref``/``wts`` the objective or None for min-norm, ``fixed_dist`` the fixed
    cables' clearances, ``nm`` a callable giving the cable names).

    On the segment ``t_F = t_p + lambda n`` the objective
    ``(t - t_ref)^T D (t - t_ref)`` is a parabola in ``lambda`` minimised at
    ``n^T D (t_ref - t_p) / n^T D n``; the QP's answer is that value clipped to
    ``[lambda_min, lambda_max]`` (a 1-D convex problem on an interval). ``t_p`` and ``n`` come
    from :func:`~cdpr.tensions.exact.exact_line` (minors and one square solve), from an SVD only
    when ``W_F`` is nearly rank deficient.
    """
    t = t0.copy()
    d = WF.shape[0]
    if free.size == d:
        tF = exact_square(WF, b)
        if tF is None:
            return None
        t[free] = tF
        dist = np.minimum(t - lo, hi - t)
        j = int(np.argmin(dist))
        if dist[j] < -tol:
            side = "lower" if t[j] - lo[j] <= hi[j] - t[j] else "upper"
            return t, False, (bound_text(j, "unique", float(t[j]), nm()) + f" violates its"
                              f" {side} bound {lo[j] if side == 'lower' else hi[j]:g} N"), dist[j]
        return t, True, "", float(dist[j])
    line = exact_line(WF, b)
    if line is None:
        U, s, Vt = np.linalg.svd(WF)
        if s[-1] <= 1e-10 * max(s[0], 1.0):
            return None
        tF, n = Vt[:d].T @ ((U.T @ b) / s), Vt[d]
        if n.sum() < 0:
            n = -n
    else:
        tF, n = line
    loF, hiF = lo[free], hi[free]
    lam_min, lam_max, j_lo, j_hi, margin = line_clearances(tF, n, loF, hiF)
    if fixed_dist.size:
        margin = min(margin, float(fixed_dist.min()))
    if margin < -tol:
        seg = TensionSegment(np.float64(lam_min), np.float64(lam_max), np.bool_(False),
                             np.float64(margin), np.float64(0.0), _embed(tF, free, t0),
                             _embed(n, free, 0 * t0), np.int8(1), free[j_lo], free[j_hi], lo, hi)
        t[free] = tF
        return t, False, seg.reason_text(names=nm()), margin
    if wts is None:  # min-norm: t_p is orthogonal to the unit n, the minimiser is lambda = 0
        lam = -float(n @ tF)
    else:
        dw = wts[free]
        lam = float(n @ (dw * (ref[free] - tF)) / (n @ (dw * n)))
    lam = min(max(lam, lam_min), lam_max)
    t[free] = tF + lam * n
    return t, True, "", margin


def _embed(v, free, base):
    out = np.array(base, dtype=float)
    out[free] = v
    return out
