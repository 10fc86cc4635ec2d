r"""Exact feasible segment when one redundancy remains (eq. 5), vectorised over poses."""

from __future__ import annotations

import functools
import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from cdpr.errors import InvalidInputError
from cdpr.tensions.inputs import (
    DEFAULT_TOL,
    bound_text,
    checked_array,
    checked_bounds,
    checked_fixed,
    checked_names,
    checked_wrench_matrix,
)
from cdpr.tensions.nullspace import min_norm_null_space

__all__ = ["SEGMENT_REASONS", "TensionSegment", "feasible_segment"]

SEGMENT_REASONS = (
    "feasible",
    "bounds",
    "fixed tension outside its bounds",
    "singular: the free cables' wrench matrix has rank < 6 (the wrench may be outside their span)",
    "non-finite input",
)
"""Meaning of :attr:`TensionSegment.reason` codes."""

_CHUNK = 32_768

#: Cholesky pivot (of the row-equilibrated Gram matrix) above which the normal equations are used;
#: poses below it (nearly singular) are solved by a complete QR
_NE_RTOL = 1e-2

#: poses per block of :func:`line_margin`
_BLOCK = 1024



@dataclass(frozen=True)
class TensionSegment:
    r"""Exact feasible segment ``t(lambda) = t_p + lambda n`` of :func:`feasible_segment`.

    Shapes are given for a batch of N poses; a single pose (W of shape 6 x m) gives the same
    fields without the leading N.

    Attributes
    ----------
    lambda_min, lambda_max
        Ends of the feasible interval of ``lambda`` [N] (``lambda_min > lambda_max`` when
        infeasible; ``n`` is a unit vector, so ``lambda`` is in newtons).
    feasible
        ``margin >= -tol`` and the pose is regular (bool).
    margin
        :math:`\max_\lambda \min_j \min(t_j(\lambda) - t_{min,j},\ t_{max,j} - t_j(\lambda))` [N]
        over every cable, fixed ones included: the largest uniform clearance to the bounds; when
        negative, minus the smallest achievable worst violation. NaN on singular poses.
    lambda_margin
        A ``lambda`` achieving the margin [N].
    particular
        ``t_p`` (N, m) [N]: fixed tensions and the free cables' minimum-norm solution (eq. 5).
    direction
        Unit null-space direction ``n`` (N, m) of the free cables, zero on the fixed ones, signed
        so that its components sum to a non-negative value.
    reason
        Codes (N,) int8 indexing :data:`SEGMENT_REASONS`.
    limit_low, limit_high
        Cable whose bound sets ``lambda_min`` / ``lambda_max`` (N,) int (-1 when none).
    tmin, tmax
        The bounds used, broadcastable to (N, m) [N].

    """

    lambda_min: np.ndarray
    lambda_max: np.ndarray
    feasible: np.ndarray
    margin: np.ndarray
    lambda_margin: np.ndarray
    particular: np.ndarray
    direction: np.ndarray
    reason: np.ndarray
    limit_low: np.ndarray
    limit_high: np.ndarray
    tmin: np.ndarray
    tmax: np.ndarray

    def tensions(self, lam: Any) -> np.ndarray:
        """Tensions ``t_p + lambda n`` [N] at ``lambda`` [N] (scalar or shape (N,))."""
        lam = np.asarray(lam, dtype=float)
        return self.particular + lam[..., None] * self.direction

    @property
    def tensions_min(self) -> np.ndarray:
        """Tensions at ``lambda_min`` [N], (N, m)."""
        return self.tensions(self.lambda_min)

    @property
    def tensions_max(self) -> np.ndarray:
        """Tensions at ``lambda_max`` [N], (N, m)."""
        return self.tensions(self.lambda_max)

    def reason_text(self, i: int | None = None, names: Sequence[str] | None = None) -> str:
        """Reason in words for pose ``i`` (None for a single pose): ``"bound j (name) ..."``."""
        sel = () if i is None else (i,)
        code = int(self.reason[sel])
        m = self.particular.shape[-1]
        nm = checked_names(names, m)
        tmin = np.broadcast_to(self.tmin, self.particular.shape)[sel]
        tmax = np.broadcast_to(self.tmax, self.particular.shape)[sel]
        if code == 2:  # the fixed cables are those off the null direction
            t = self.particular[sel]
            viol = np.where(self.direction[sel] == 0, np.maximum(tmin - t, t - tmax), -np.inf)
            j = int(np.argmax(viol))
            return bound_text(j, "fixed", float(t[j]), nm) + (
                f" outside [{tmin[j]:g}, {tmax[j]:g}] N")
        if code != 1:
            return "" if code == 0 else SEGMENT_REASONS[code]
        lo_j, hi_j = int(self.limit_low[sel]), int(self.limit_high[sel])
        n = self.direction[sel]
        return segment_text(lo_j, hi_j, bool(n[lo_j] > 0), bool(n[hi_j] < 0), tmin, tmax,
                            float(self.lambda_min[sel]), float(self.lambda_max[sel]),
                            float(self.margin[sel]), nm)


def segment_text(lo_j: int, hi_j: int, lo_lower: bool, hi_lower: bool, tmin: Any, tmax: Any,
                 lam_min: float, lam_max: float, margin: float, names: Sequence[str]) -> str:
    """The reason of an empty segment: cable ``lo_j`` sets ``lambda_min``, ``hi_j`` ``lambda_max``.

    ``lo_lower`` / ``hi_lower``: whether the lower bound of that cable is the limiting one
    (``n_j > 0`` for ``lo_j``, ``n_j < 0`` for ``hi_j``); ``tmin``, ``tmax`` the bounds (m,) [N],
    ``lam_min``, ``lam_max``, ``margin`` [N].
    """
    s_lo = ("lower", tmin[lo_j]) if lo_lower else ("upper", tmax[lo_j])
    s_hi = ("lower", tmin[hi_j]) if hi_lower else ("upper", tmax[hi_j])
    return (
        f"bound {lo_j} ({names[lo_j]}): its {s_lo[0]} bound {s_lo[1]:g} N and the"
        f" {s_hi[0]} bound {s_hi[1]:g} N of cable {hi_j} ({names[hi_j]}) cannot both hold"
        f" (lambda_min {lam_min:.6g} > lambda_max {lam_max:.6g} N, margin {margin:.3g} N)"
    )


def _segment_chunk(W, w, lo, hi, idx, vals, tol, rtol):
    """Core of the exact segment for a chunk: W (n,6,m), w (n,6), lo/hi (n|1,m), vals (n,k)."""
    n_pose, _, m = W.shape
    free = np.setdiff1d(np.arange(m), idx)
    WF = W[:, :, free]
    b = -w
    if idx.size:
        b = b - np.einsum("nij,nj->ni", W[:, :, idx], vals)
    # normal equations (min_norm_null_space: t_p = W_F^T G^-1 b and the unit null direction),
    # well-conditioned poses only; the others by a complete QR, W_F^T = Q R, whose first 6
    # columns of Q span the rows of W_F and the 7th is the null direction (eq. 2)
    tp, N, good = min_norm_null_space(WF, b, rtol=_NE_RTOL)
    tF, nF = tp, N[:, :, 0]
    regular = good.copy()
    hard = np.flatnonzero(~good)
    if hard.size:
        tF[hard], nF[hard], regular[hard] = _qr_segment(WF[hard], b[hard], rtol)
    sign = np.where(nF.sum(axis=1) < 0, -1.0, 1.0)
    nF *= sign[:, None]
    lam_min, lam_max, j_lo, j_hi, margin, lam_margin = line_interval(
        tF, nF, lo[:, free], hi[:, free]
    )
    reason = np.where(lam_min <= lam_max, 0, 1).astype(np.int8)
    if idx.size:
        fdist = np.minimum(vals - lo[:, idx], hi[:, idx] - vals)
        fmin = fdist.min(axis=1)
        margin = np.minimum(margin, fmin)
        reason = np.where(fmin < -tol, np.int8(2), reason)
    feasible = regular & (margin >= -tol)
    reason = np.where(feasible, np.int8(0), reason)
    reason = np.where((reason == 0) & ~feasible, np.int8(1), reason)
    reason = np.where(regular, reason, np.int8(3))
    margin = np.where(regular, margin, np.nan)
    t_p = np.zeros((n_pose, m))
    t_p[:, free] = tF
    direction = np.zeros((n_pose, m))
    direction[:, free] = nF
    if idx.size:
        t_p[:, idx] = vals
    return (lam_min, lam_max, feasible, margin, lam_margin, t_p, direction, reason,
            free[j_lo], free[j_hi])


def _qr_segment(WF: np.ndarray, b: np.ndarray, rtol: float
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Minimum-norm solution, null direction and regularity by a complete QR (any conditioning)."""
    Q, R = np.linalg.qr(WF.transpose(0, 2, 1), mode="complete")
    R6 = R[:, :6, :]
    d = np.abs(np.diagonal(R6, axis1=1, axis2=2))
    regular = d.min(axis=1) > rtol * np.maximum(d.max(axis=1), 1.0)
    R6 = np.where(regular[:, None, None], R6, np.eye(6))
    y = np.linalg.solve(R6.transpose(0, 2, 1), b[..., None])
    return (Q[:, :, :6] @ y)[..., 0], Q[:, :, 6], regular


def line_interval(tF, nF, loF, hiF):
    """Feasible interval and margin along lines ``tF + lambda nF`` (n, f), bounds (n|1, f).

    Returns ``lambda_min, lambda_max`` [N], the (local) indices of the cables setting them, the
    margin [N] and a ``lambda`` achieving it.
    """
    n_pose = tF.shape[0]
    # one increasing and one decreasing line of lambda per cable:
    # t_j - tmin_j = (tF_j - tmin_j) + n_j lambda,  tmax_j - t_j = (tmax_j - tF_j) - n_j lambda
    pos = nF > 0
    b_abs = np.abs(nF)
    a_inc = np.where(pos, tF - loF, hiF - tF)
    a_dec = np.where(pos, hiF - tF, tF - loF)
    ar = np.arange(n_pose)
    with np.errstate(divide="ignore", invalid="ignore"):
        low = np.where(b_abs > 0, -a_inc / b_abs, np.where(a_inc >= 0, -np.inf, np.inf))
        high = np.where(b_abs > 0, a_dec / b_abs, np.where(a_dec >= 0, np.inf, -np.inf))
        j_lo = np.argmax(low, axis=1)
        j_hi = np.argmin(high, axis=1)
        lam_min = low[ar, j_lo]
        lam_max = high[ar, j_hi]
    margin, lam_margin = line_margin(tF, nF, loF, hiF)
    return lam_min, lam_max, j_lo, j_hi, margin, lam_margin


def line_margin(tF: np.ndarray, nF: np.ndarray, loF: np.ndarray, hiF: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
    r"""Margin along lines ``tF + lambda nF`` (n, f) within bounds (n|1, f), by the dual's vertices.

    The margin ``max_lambda min_j min(a_j + n_j lambda, b_j - n_j lambda)`` (``a = tF - lo``,
    ``b = hi - tF``) is, by LP duality, the smallest value at a pair of constraints with
    opposite slopes: with ``h = (a + b) / 2`` and ``e = (a - b) / 2``, one cable's own pair
    gives ``h_j`` and two cables p < q give

    .. math:: \frac{|n_q| h_p + |n_p| h_q - |n_q e_p - n_p e_q|}{|n_p| + |n_q|}

    (``f (f - 1) / 2 + f`` candidates; a cable with ``n_j = 0`` gives ``min(a_j, b_j)`` there).

    Returns
    -------
    margin : numpy.ndarray
        (n,) [N].
    lambda_margin : numpy.ndarray
        (n,) a ``lambda`` achieving it [N] (where the argmin pair's two lines cross).
    """
    n_pose, f = tF.shape
    lo2 = np.broadcast_to(loF, (n_pose, f))
    hi2 = np.broadcast_to(hiF, (n_pose, f))
    if n_pose > _BLOCK:  # in blocks: the (pairs, block) arrays stay in the CPU cache
        margin, lam = np.empty(n_pose), np.empty(n_pose)
        for s in range(0, n_pose, _BLOCK):
            sl = slice(s, min(s + _BLOCK, n_pose))
            margin[sl], lam[sl] = line_margin(tF[sl], nF[sl], lo2[sl], hi2[sl])
        return margin, lam
    pp, qq = _pairs(f)
    h = np.ascontiguousarray(0.5 * (hi2 - lo2).T)  # (f, n)
    e = np.ascontiguousarray((tF - 0.5 * (hi2 + lo2)).T)
    nn = np.ascontiguousarray(nF.T)
    an = np.abs(nn)
    S = an[pp] + an[qq]
    num = an[qq] * h[pp]
    num += an[pp] * h[qq]
    E = nn[qq] * e[pp]
    E -= nn[pp] * e[qq]
    num -= np.abs(E)
    zero = S == 0.0
    S[zero] = 1.0
    num /= S
    num[zero] = np.inf
    cand = np.concatenate([num, h], axis=0)  # (pairs + f, n)
    k = np.argmin(cand, axis=0)
    cols = np.arange(n_pose)
    margin = cand[k, cols]
    # the two lines of the argmin: s = h_j + sigma_j e_j + sigma_j n_j lambda, opposite slopes
    npair = pp.size
    own = k >= npair
    kp = np.where(own, k - npair, pp[np.minimum(k, npair - 1)])
    kq = np.where(own, kp, qq[np.minimum(k, npair - 1)])
    n_p, n_q = nn[kp, cols], nn[kq, cols]
    e_p, e_q, h_p, h_q = e[kp, cols], e[kq, cols], h[kp, cols], h[kq, cols]
    sq_ = np.where(n_q >= 0.0, 1.0, -1.0)
    sp = np.where(sq_ * (n_q * e_p - n_p * e_q) > 0.0, -1.0, 1.0)
    sq = np.where(own, -sp, -sp * np.where(n_p * n_q >= 0.0, 1.0, -1.0))
    sq = np.where(n_q == 0.0, np.where(e_q > 0.0, -1.0, 1.0), sq)  # a flat line: its lower one
    gp, gq = sp * n_p, sq * n_q
    den = gp - gq
    with np.errstate(divide="ignore", invalid="ignore"):
        lam = np.where(den != 0.0, ((h_q + sq * e_q) - (h_p + sp * e_p)) / den, 0.0)
    return margin, lam


@functools.lru_cache(maxsize=16)
def _pairs(f: int) -> tuple[np.ndarray, np.ndarray]:
    """Index arrays (p, q) of the pairs p < q of f cables."""
    pairs = np.array(list(itertools.combinations(range(f), 2)), dtype=int).reshape(-1, 2)
    return pairs[:, 0], pairs[:, 1]


def feasible_segment(
    W: Any,
    w: Any,
    tmin: Any,
    tmax: Any,
    fixed: Any = None,
    *,
    tol: float = DEFAULT_TOL,
    rtol: float = 1e-10,
    chunk: int = _CHUNK,
) -> TensionSegment:
    r"""Exact feasible interval of ``lambda`` when one redundancy remains (eq. 5), vectorised.

    With ``k`` fixed tensions and ``m - 6 - k == 1`` (the paper's 8-cable robot with the spring
    tension ``tau*`` fixed), the solutions of eq. 5 form the line ``t(lambda) = t_p + lambda n``
    (``t_p`` the minimum-norm solution of the free cables, ``n`` the unit null direction of their
    wrench matrix ``W_F``). The bounds give one interval per cable; their intersection is

    .. math:: \lambda_{min} = \max_j \frac{t_{b,j} - t_{p,j}}{n_j}, \qquad
              \lambda_{max} = \min_j \frac{t_{b',j} - t_{p,j}}{n_j}

    (``t_b`` the lower bound where ``n_j > 0``, the upper one where ``n_j < 0``), and the margin
    (see :class:`TensionSegment`) is the exact 1-D max-min of the clearances. Everything is
    computed in numpy over all poses at once (a batched complete QR of ``W_F^T`` gives both
    ``t_p`` and ``n``), in chunks of ``chunk`` poses to bound the memory.

    Parameters
    ----------
    W
        Wrench matrices, N x 6 x m, or one 6 x m.
    w
        External wrenches, N x 6 (or 6,) [N, N m] about O'.
    tmin, tmax
        Tension bounds, (m,) or (N, m) [N].
    fixed
        ``(indices, values)`` with values (k,) or (N, k) [N], or ``{index: tension}``.
    tol
        Feasibility tolerance on the margin [N].
    rtol
        Relative threshold on the diagonal of R below which a pose is singular.
    chunk
        Poses per chunk.

    Returns
    -------
    TensionSegment

    Raises
    ------
    InvalidInputError
        Wrong shapes, NaN / inf, ``tmin > tmax``, fixed index out of range, or
        ``m - 6 - k != 1``.

    """
    W = checked_wrench_matrix(W, batch=True)
    single = W.ndim == 2
    Wb = W[None] if single else W
    n_pose, _, m = Wb.shape
    w = checked_array("w", w, None, "finite external wrenches [N, N m]")
    if w.shape not in ((6,), (n_pose, 6)) or (single and w.shape != (6,)):
        raise InvalidInputError("w", w, f"wrenches of shape (6,) or ({n_pose}, 6) [N, N m]"
                                f" (got {w.shape})")
    wb = np.broadcast_to(w, (n_pose, 6))
    lead = () if single else (n_pose,)
    lo, hi = checked_bounds(tmin, tmax, m, lead)
    idx, vals = checked_fixed(fixed, m, lead)
    if m - 6 - idx.size != 1:
        raise InvalidInputError(
            "fixed", idx.tolist(), f"m - 6 - k == 1 free redundancy (m = {m}, k = {idx.size});"
            " use closed_form or distribute otherwise"
        )
    if not (isinstance(chunk, int) and chunk > 0):
        raise InvalidInputError("chunk", chunk, "a positive integer number of poses")
    lo2, hi2 = np.broadcast_to(lo, (n_pose, m)), np.broadcast_to(hi, (n_pose, m))
    vals2 = np.broadcast_to(vals, (n_pose, idx.size))
    if n_pose <= chunk:  # one chunk: its fresh arrays are the answer (no copies)
        outs = list(_segment_chunk(Wb, wb, lo2, hi2, idx, vals2, tol, rtol))
    else:
        outs = [np.empty(n_pose), np.empty(n_pose), np.empty(n_pose, bool), np.empty(n_pose),
                np.empty(n_pose), np.empty((n_pose, m)), np.empty((n_pose, m)),
                np.empty(n_pose, np.int8), np.empty(n_pose, np.intp), np.empty(n_pose, np.intp)]
        for s in range(0, n_pose, chunk):
            sl = slice(s, min(s + chunk, n_pose))
            part = _segment_chunk(Wb[sl], wb[sl], lo2[sl], hi2[sl], idx, vals2[sl], tol, rtol)
            for o, p in zip(outs, part, strict=True):
                o[sl] = p
    if single:
        outs = [o[0] for o in outs]
    return TensionSegment(*outs, tmin=lo, tmax=hi)
