r"""Exact feasible segment when one redundancy remains (eq. 5), vectorised over poses."""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from cdpr.cache import cached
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
from cdpr.tensions.problem import OUTSIDE_SPAN, deficient, eliminate, free_solutions

__all__ = ["SEGMENT_REASONS", "TensionSegment", "feasible_segment"]

SEGMENT_REASONS = (
    "feasible",
    "bounds",
    "fixed tension outside its bounds",
    f"{OUTSIDE_SPAN} (the free cables' wrench matrix has rank < d)",
    "non-finite input",
    "bounds (the free cables' wrench matrix has rank < d: no single segment, the LP's margin)",
)
"""Meaning of :attr:`TensionSegment.reason` codes."""

_CHUNK = 32_768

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
        ``margin >= -tol * scale`` (``scale`` the problem's force scale,
        :func:`cdpr.tensions.problem.force_scale`), every fixed tension inside its bounds to the
        same tolerance, and the wrench inside the span of the cables (bool).
    margin
        The capacity margin (docs/model.md):
        :math:`\max_\lambda \min_{j \in F} \min(t_j(\lambda) - t_{min,j},\ t_{max,j} -
        t_j(\lambda))` [N] over the free cables (a fixed tension's own clearance is not part of
        it: outside its bounds the pose is infeasible, code 2): the largest uniform clearance to
        the bounds; when negative, minus the smallest achievable worst violation. NaN where the
        wrench is outside the span of the cables (code 3); where ``W_F`` has rank below d (no
        single segment, ``lambda_min = lambda_max = NaN``) the LP's margin.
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
        if code == 5:
            return f"{SEGMENT_REASONS[5]} {float(self.margin[sel]):.3g} N"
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
    """Core of the exact segment for a chunk: W (n,d,m), w (n,d), lo/hi (n|1,m), vals (n,k).

    The elimination and the free solutions are :mod:`cdpr.tensions.problem`'s; a pose whose
    ``W_F`` has rank below d has no single segment: :func:`~cdpr.tensions.problem.deficient`
    decides it (outside the span: code 3; inside: the LP's margin, code 0 or 5, lambda NaN).
    """
    n_pose, _, m = W.shape
    E = eliminate(W, w, lo, hi, idx, np.broadcast_to(vals, (n_pose, idx.size)))
    free = E.free
    tF, N, regular = free_solutions(E.WF, E.b, rtol)
    nF = N[:, :, 0]
    sign = np.where(nF.sum(axis=1) < 0, -1.0, 1.0)
    nF *= sign[:, None]
    lam_min, lam_max, j_lo, j_hi, margin, lam_margin = line_interval(tF, nF, E.loF, E.hiF)
    tol_e = tol * E.scale
    bad_fixed = E.fixed_clearance < -tol_e
    feasible = regular & (margin >= -tol_e) & ~bad_fixed
    reason = np.where(feasible, np.int8(0), np.where(bad_fixed, np.int8(2), np.int8(1)))
    for i in np.flatnonzero(~regular):
        outside, mg, t_i, _ = deficient(E.WF[i], E.b[i], E.loF[i], E.hiF[i], tol,
                                        E.scale[i], rtol)
        tF[i], nF[i], margin[i], lam_margin[i] = t_i, 0.0, mg, 0.0
        lam_min[i] = lam_max[i] = np.nan
        feasible[i] = not outside and mg >= -tol_e[i] and not bad_fixed[i]
        reason[i] = 3 if outside else 0 if feasible[i] else 2 if bad_fixed[i] else 5
    t_p = E.embed(tF)
    direction = np.zeros((n_pose, m))
    direction[:, free] = nF
    return (lam_min, lam_max, feasible, margin, lam_margin, t_p, direction, reason,
            free[j_lo], free[j_hi])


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


def _pairs(f: int) -> tuple[np.ndarray, np.ndarray]:
    """Index arrays (p, q) of the pairs p < q of f cables (built once per f, :mod:`cdpr.cache`)."""
    def build() -> tuple[np.ndarray, np.ndarray]:
        pairs = np.array(list(itertools.combinations(range(f), 2)), dtype=int).reshape(-1, 2)
        p, q = pairs[:, 0].copy(), pairs[:, 1].copy()
        p.setflags(write=False)
        q.setflags(write=False)
        return p, q
    return cached(("tensions.pairs", f), build)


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
        Wrench matrices, N x d x m, or one d x m (d = 6, or a reduced motion pattern's n).
    w
        External wrenches, N x d (or d,) [N, N m] about O'.
    tmin, tmax
        Tension bounds, (m,) or (N, m) [N].
    fixed
        ``(indices, values)`` with values (k,) or (N, k) [N], or ``{index: tension}``.
    tol
        Relative feasibility tolerance: the margin and the fixed tensions' clearances may be
        down to ``-tol`` times the problem's force scale
        (:func:`cdpr.tensions.problem.force_scale`).
    rtol
        Relative threshold on the singular values of ``W_F`` below which a pose is rank
        deficient.
    chunk
        Poses per chunk.

    Returns
    -------
    TensionSegment

    Raises
    ------
    InvalidInputError
        Wrong shapes, NaN / inf, ``tmin > tmax``, fixed index out of range, or
        ``m - d - k != 1``, bad ``tol``.

    """
    W = checked_wrench_matrix(W, batch=True, rows=None)
    single = W.ndim == 2
    Wb = W[None] if single else W
    n_pose, d, m = Wb.shape
    w = checked_array("w", w, None, "finite external wrenches [N, N m]")
    if w.shape not in ((d,), (n_pose, d)) or (single and w.shape != (d,)):
        raise InvalidInputError("w", w, f"wrenches of shape ({d},) or ({n_pose}, {d}) [N, N m]"
                                f" (got {w.shape})")
    if not (isinstance(tol, (int, float)) and np.isfinite(tol) and tol > 0):
        raise InvalidInputError("tol", tol, "a finite relative tolerance > 0")
    wb = np.broadcast_to(w, (n_pose, d))
    lead = () if single else (n_pose,)
    lo, hi = checked_bounds(tmin, tmax, m, lead)
    idx, vals = checked_fixed(fixed, m, lead)
    if m - d - idx.size != 1:
        raise InvalidInputError(
            "fixed", idx.tolist(), f"m - {d} - k == 1 free redundancy (m = {m}, d = {d},"
            f" k = {idx.size});"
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
