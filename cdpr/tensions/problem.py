r"""The tension problem of N poses, defined once: elimination, free solutions, span, admissibility.

Every path of :mod:`cdpr.tensions` (:func:`~cdpr.tensions.qp.distribute`,
:func:`~cdpr.tensions.batch.distribute_batch`, :func:`~cdpr.tensions.segment.feasible_segment`,
:func:`~cdpr.tensions.margin.capacity_margin`) and the workspace maps build on these steps, for
one pose as for many (a single pose is a batch of one):

- :func:`eliminate`: the fixed tensions ``t_K = tau*_K`` (eq. 4) moved to the right-hand side,
  ``W_F t_F = b``, ``b = -(w + W_K t_K)`` (eq. 5), with the free cables' bounds, the fixed
  cables' clearance to their own bounds and the problem's force scale;
- :func:`free_solutions`: the free cables' minimum-norm solution ``t_p`` and an orthonormal
  null-space basis ``N`` (eq. 2), by the normal equations where well conditioned and an SVD
  elsewhere, with the *regular* flag (rank d);
- :func:`deficient`: a pose whose ``W_F`` has rank below d: the wrench is outside the span of the
  cables (no solution of the equalities: :data:`OUTSIDE_SPAN`) or inside it, and then the capacity
  margin is the LP of :func:`lp_margin` over the larger null space;
- :func:`admissible`: the one admissibility check of an answer.

**Tolerances are relative.** ``tol`` is a fraction of the problem's tension scale
(:func:`force_scale`: the largest of ``|t_min|``, ``|t_max|`` and the fixed tensions, per pose) for
the bounds and the margin, and of its wrench scale (:func:`wrench_scale`: ``|w|`` or the tension
scale times the largest entry of ``W``) for the wrench residual, so that a problem whose forces
are scaled by any factor gets the same verdict, and tensions, margins and residuals scaled by
that factor.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cdpr.cache import cached
from cdpr.tensions.evaluation import SMALL, buffers, evaluate
from cdpr.tensions.formulas import elimination_function, residual_function, scale_function
from cdpr.tensions.nullspace import min_norm_null_space

__all__ = ["OUTSIDE_SPAN", "RANK_RTOL", "Eliminated", "admissible", "eliminate", "force_scale",
           "residual_violation", "wrench_scale"]

#: The reason of a pose whose wrench no tension distribution balances (every path uses it).
OUTSIDE_SPAN = "wrench outside the span of the cables"

#: A singular value of ``W_F`` below this fraction of the largest counts as zero (rank).
RANK_RTOL = 1e-10

#: Cholesky pivot of the row-equilibrated Gram matrix above which the normal equations are used;
#: poses below it (ill conditioned) are solved by an SVD.
NE_RTOL = 1e-2


def force_scale(w: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                vals: np.ndarray | None = None) -> np.ndarray:
    """The tension scale [N] of N problems: ``max(|t_min|_inf, |t_max|_inf, |t_K|_inf)``.

    Bounds (N, m), fixed tensions (N, k); ``|w|_inf`` (``w`` (N, d)) where those are all zero,
    1 where everything is (:func:`cdpr.tensions.formulas.force_scale_sx`, mapped over the
    leading axes). The bounds' tolerance is ``tol`` times it, the wrench residual's ``tol``
    times :func:`wrench_scale`.
    """
    if vals is None:
        vals = np.zeros((*lo.shape[:-1], 0))
    lead, flat = _rows(w, lo, hi, vals)
    fn = scale_function(w.shape[-1], lo.shape[-1], vals.shape[-1])
    return evaluate(fn, *flat)[:, 0].reshape(lead)


def _rows(*args: np.ndarray) -> tuple[tuple[int, ...], list[np.ndarray]]:
    """The arguments' common leading shape and each as (N, last) rows (broadcast if needed)."""
    lead = args[0].shape[:-1]
    if any(a.shape[:-1] != lead for a in args[1:]):
        lead = np.broadcast_shapes(*(a.shape[:-1] for a in args))
        args = tuple(a if a.shape[:-1] == lead else np.broadcast_to(a, (*lead, a.shape[-1]))
                     for a in args)
    n = math.prod(lead)
    return lead, [a.reshape(n, a.shape[-1]) for a in args]


def wrench_scale(W: np.ndarray, w: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """The wrench scale [N, N m]: ``max(|w|_inf, scale * max |W_ij|)`` (``scale`` the tensions')."""
    return np.maximum(np.abs(w).max(axis=-1), scale * np.abs(W).max(axis=(-2, -1)))


@dataclass(frozen=True)
class Eliminated:
    """N problems with their fixed tensions eliminated (eq. 5).

    Attributes
    ----------
    free, idx
        Free and fixed cable indices (f,), (k,).
    WF
        Free cables' wrench matrices (N, d, f).
    b
        Right-hand sides ``-(w + W_K t_K)`` (N, d) [N, N m].
    loF, hiF
        Free cables' bounds (N, f) [N].
    vals
        Fixed tensions (N, k) [N].
    fixed_clearance
        (N,) smallest clearance of a fixed tension to its own bounds [N] (inf when none).
    scale
        (N,) force scale [N] (:func:`force_scale`).
    """

    free: np.ndarray
    idx: np.ndarray
    WF: np.ndarray
    b: np.ndarray
    loF: np.ndarray
    hiF: np.ndarray
    vals: np.ndarray
    fixed_clearance: np.ndarray
    scale: np.ndarray

    def embed(self, tF: np.ndarray) -> np.ndarray:
        """Full tensions (N, m) [N]: ``tF`` (N, f) on the free cables, the fixed values."""
        n, m = tF.shape[0], self.free.size + self.idx.size
        t = np.empty((n, m))
        t[:, self.free] = tF
        t[:, self.idx] = self.vals
        return t


def eliminate(W: np.ndarray, w: np.ndarray, lo: np.ndarray, hi: np.ndarray, idx: np.ndarray,
              vals: np.ndarray) -> Eliminated:
    """The free problem ``W_F t_F = -(w + W_K t_K)`` of N poses (inputs already checked).

    ``W`` (N, d, m), ``w`` (N, d), bounds broadcastable to (N, m), ``idx`` (k,) fixed cables,
    ``vals`` broadcastable to (N, k) [N].
    """
    n, d, m = W.shape
    k = idx.size
    if n == 1:  # one pose: through the thread's buffers of the elimination Function
        return _eliminate_one(W, w, lo, hi, idx, vals)
    vals = np.broadcast_to(vals, (n, k))
    if k:
        free = free_cables(m, idx)
        f = free.size
        out = evaluate(elimination_function(d, m, tuple(idx.tolist())), W.reshape(n, d * m), w,
                       _rows_of(lo, n), _rows_of(hi, n), vals)
        WF, b = out[:, :d * f].reshape(n, d, f), out[:, d * f:d * f + d]
        loF, hiF = out[:, d * f + d:d * f + d + f], out[:, d * f + d + f:d * f + d + 2 * f]
        return Eliminated(free, idx, WF, b, loF, hiF, vals, out[:, -2], out[:, -1])
    # every cable free: no copies
    lo, hi = _rows_of(lo, n), _rows_of(hi, n)
    return Eliminated(np.arange(m), idx, W, -w, lo, hi, vals, np.full(n, np.inf),
                      force_scale(w, lo, hi))


def _eliminate_one(W: np.ndarray, w: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                   idx: np.ndarray, vals: np.ndarray) -> Eliminated:
    """:func:`eliminate` of one pose (``W`` (1, d, m)): :func:`elimination_function` on it.

    The same Function :func:`eliminate` maps over poses (every cable free included: its
    ``W_F = W``, ``b = -w``, the same force scale), called once through the thread's buffers;
    the arrays of the answer are the pose's own (views of one copy of the output).
    """
    _, d, m = W.shape
    k = idx.size
    b = buffers(elimination_function(d, m, tuple(idx.tolist())))
    ins = b.ins
    ins[0][:] = W.reshape(-1)
    ins[1][:] = w.reshape(-1)
    ins[2][:] = lo.reshape(-1)
    ins[3][:] = hi.reshape(-1)
    ins[4][:] = vals.reshape(-1)
    b.run()
    out = b.out.copy()
    f = m - k
    e = d * f
    return Eliminated(free_cables(m, idx), idx, out[:e].reshape(1, d, f), out[None, e:e + d],
                      out[None, e + d:e + d + f], out[None, e + d + f:e + d + 2 * f],
                      vals.reshape(1, k), out[-2:-1], out[-1:])


def _rows_of(a: np.ndarray, n: int) -> np.ndarray:
    """``a`` (m,) or (N, m) as (n, m) rows (broadcast only when needed)."""
    return a if a.shape[:-1] == (n,) else np.broadcast_to(a, (n, a.shape[-1]))


def free_cables(m: int, idx: np.ndarray) -> np.ndarray:
    """The (read-only) indices of the cables not in ``idx`` among ``m`` (built once, :mod:`cdpr.cache`)."""
    def build() -> np.ndarray:
        free = np.setdiff1d(np.arange(m), idx)
        free.setflags(write=False)
        return free
    return cached(("tensions.free", m, idx.dtype.str, idx.tobytes()), build)


def free_solutions(WF: np.ndarray, b: np.ndarray, rtol: float = RANK_RTOL
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Minimum-norm ``t_p`` (N, f), orthonormal null-space basis (N, f, f - d) and regularity (N,).

    The normal equations (:func:`~cdpr.tensions.nullspace.min_norm_null_space`) where the Gram
    matrix is well conditioned, an SVD elsewhere; a pose is regular when ``W_F`` has rank d
    (singular values above ``rtol`` of the largest). Irregular poses get the least-squares
    minimum-norm ``t_p`` and a zero basis (see :func:`deficient`).
    """
    n, d, f = WF.shape
    if f == 0:  # no free cable: nothing to solve (deficient decides the span)
        return np.zeros((n, 0)), np.zeros((n, 0, 0)), np.zeros(n, bool)
    tp, N, regular = min_norm_null_space(WF, b, rtol=NE_RTOL)
    hard = np.flatnonzero(~regular)
    if hard.size:
        U, s, Vt = np.linalg.svd(WF[hard], full_matrices=True)
        k = min(d, f)
        ok = (s[:, k - 1] > rtol * np.maximum(s[:, 0], 1e-300)) & (f >= d)
        keep = s[:, :k] > rtol * np.maximum(s[:, :1], 1e-300)
        inv = np.where(keep, 1.0 / np.where(keep, s[:, :k], 1.0), 0.0)
        y = np.einsum("nik,ni->nk", U[:, :, :k], b[hard]) * inv
        tp[hard] = np.einsum("nkf,nk->nf", Vt[:, :k], y)
        N[hard] = np.where(ok[:, None, None], Vt[:, d:].transpose(0, 2, 1), 0.0)
        regular[hard] = ok
    return tp, N, regular


def deficient(WF: np.ndarray, b: np.ndarray, loF: np.ndarray, hiF: np.ndarray, tol: float,
              scale: float, rtol: float = RANK_RTOL) -> tuple[bool, float, np.ndarray, int]:
    """One pose whose ``W_F`` (d, f) has rank below d: ``(outside, margin, t_F, rank)``.

    ``outside``: the least-squares residual ``|W_F t_p - b|_inf`` exceeds ``tol`` times the
    wrench scale (:func:`wrench_scale` of ``scale``, the tension scale [N]): no tension
    distribution balances the wrench (margin NaN, ``t_F`` the least-squares compromise).
    Otherwise the capacity margin over the (larger) solution set, by :func:`lp_margin` on an
    independent set of rows.
    """
    if WF.shape[1] == 0:  # no free cable: the margin over none is +inf
        outside = not np.abs(b).max(initial=0.0) <= tol * max(float(np.abs(b).max(initial=0.0)),
                                                              scale)
        return outside, float("nan") if outside else float("inf"), np.zeros(0), 0
    tp, _, rank, rows = svd_solutions(WF, b, rtol)
    if not np.abs(WF @ tp - b).max(initial=0.0) <= tol * wrench_scale(WF, b, scale):
        return True, float("nan"), tp, rank
    margin, tF = lp_margin(rows @ WF, rows @ b, loF, hiF)
    return False, margin, (tp if tF is None else tF), rank


def svd_solutions(WF: np.ndarray, b: np.ndarray, rtol: float = RANK_RTOL
                  ) -> tuple[np.ndarray, np.ndarray, int, np.ndarray]:
    """One pose of any rank, by the SVD: ``(t_p, N, rank, rows)``.

    ``t_p`` (f,) the minimum-norm least-squares solution of ``W_F t = b`` (eq. 2), ``N``
    (f, f - rank) an orthonormal null-space basis, ``rank`` (singular values above ``rtol`` of the
    largest) and ``rows`` (rank, d) an orthonormal basis of the range of ``W_F`` (its
    independent equations are ``rows @ W_F t = rows @ b``).
    """
    U, s, Vt = np.linalg.svd(WF)
    rank = int(np.sum(s > rtol * max(s.max(initial=0.0), 1e-300)))
    tp = Vt[:rank].T @ ((U[:, :rank].T @ b) / s[:rank])
    return tp, Vt[rank:].T, rank, U[:, :rank].T


def lp_margin(A: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray
              ) -> tuple[float, np.ndarray | None]:
    """Capacity margin of one pose by scipy's HiGHS LP: ``max s`` s.t. ``A t = b``, clearances >= s.

    Solved on the problem divided by its force scale (HiGHS's tolerances are absolute), the
    answer multiplied back. Returns ``(margin [N], t [N])``, ``(nan, None)`` when the LP fails.
    """
    from scipy.optimize import linprog

    sc = float(force_scale(b, lo, hi))  # the problem at unit tension scale
    nf = A.shape[1]
    c = np.zeros(nf + 1)
    c[-1] = -1.0
    eye = np.eye(nf)
    ones = np.ones((nf, 1))
    res = linprog(c, A_ub=np.block([[-eye, ones], [eye, ones]]),
                  b_ub=np.concatenate([-lo, hi]) / sc,
                  A_eq=np.hstack([A, np.zeros((A.shape[0], 1))]), b_eq=b / sc,
                  bounds=[(None, None)] * (nf + 1), method="highs")
    if res.status != 0:
        return float("nan"), None
    return float(res.x[-1]) * sc, res.x[:nf] * sc


def clearance(t: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Smallest clearance ``min_j min(t_j - t_{min,j}, t_{max,j} - t_j)`` [N] along the last axis."""
    return np.minimum(t - lo, hi - t).min(axis=-1, initial=np.inf)


def residual_violation(W: np.ndarray, w: np.ndarray, t: np.ndarray, lo: np.ndarray,
                       hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``|W t + w|_inf`` [N, N m] and ``max(t_min - t, t - t_max, 0)`` [N] of tensions ``t`` (N, m).

    Both NaN for non-finite tensions (:func:`cdpr.tensions.formulas.residual_violation_sx`,
    mapped over the leading axes). The measures :func:`admissible` judges.
    """
    fn = residual_function(*W.shape[-2:])
    if W.ndim == 2 and w.ndim == lo.ndim == hi.ndim == 1 and t.ndim <= 2 and t.size <= SMALL * W.shape[1]:
        # one pose, a few tension vectors (a QP answer's candidates): its data copied in once,
        # each vector through the thread's buffers as :func:`evaluate` does (the same numbers)
        b = buffers(fn)
        ins = b.ins
        ins[0][:] = W.reshape(-1)
        ins[1][:] = w
        ins[3][:] = lo
        ins[4][:] = hi
        rows = t.reshape(-1, W.shape[1])
        out = np.empty((rows.shape[0], 2))
        for i in range(rows.shape[0]):
            ins[2][:] = rows[i]
            b.run()
            out[i] = b.out
        return out[:, 0].reshape(t.shape[:-1]), out[:, 1].reshape(t.shape[:-1])
    lead, flat = _rows(W.reshape(*W.shape[:-2], -1), w, t, lo, hi)
    out = evaluate(fn, *flat)
    return out[:, 0].reshape(lead), out[:, 1].reshape(lead)


def admissible(W: np.ndarray, w: np.ndarray, t: np.ndarray, lo: np.ndarray, hi: np.ndarray,
               tol: float, scale: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The admissibility check of tensions ``t`` (N, m): ``(residual, violation, admissible)``.

    ``residual = |W t + w|_inf`` [N, N m], ``violation = max(t_min - t, t - t_max, 0)`` [N] (NaN
    for non-finite tensions, :func:`residual_violation`); admissible: the violation at most
    ``tol * scale`` (``scale`` the tension scale, :func:`force_scale`) and the residual at most
    ``tol`` times the wrench scale (:func:`wrench_scale`).
    """
    res, viol = residual_violation(W, w, t, lo, hi)
    ok = (res <= tol * wrench_scale(W, w, scale)) & (viol <= tol * scale)
    return res, viol, ok
