r"""Exact feasible segment when one redundancy remains (eq. 5), vectorised over poses."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from cdpr.errors import InvalidInputError
from cdpr.tensions.evaluation import evaluate
from cdpr.tensions.inputs import (
    DEFAULT_TOL,
    bound_text,
    checked_array,
    checked_bounds,
    checked_fixed,
    checked_names,
    checked_wrench_matrix,
)
from cdpr.tensions.line import OUT, line_function, pose_function, segment_function
from cdpr.tensions.problem import (
    OUTSIDE_SPAN,
    RANK_RTOL,
    deficient,
    eliminate,
    free_cables,
    free_solutions,
    residual_violation,
)

__all__ = ["SEGMENT_REASONS", "TensionSegment", "feasible_segment", "line_margins"]

SEGMENT_REASONS = (
    "feasible",
    "bounds",
    "fixed tension outside its bounds",
    f"{OUTSIDE_SPAN} (the free cables' wrench matrix has rank < d)",
    "non-finite input",
    "bounds (the free cables' wrench matrix has rank < d: no single segment, the LP's margin)",
)
"""Meaning of :attr:`TensionSegment.reason` codes."""

CHUNK = 32_768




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


def _segment_chunk(W, w, lo, hi, idx, vals, tol, rtol, ref, wts):
    """The segments of a chunk: W (n,d,m), w (n,d), lo/hi (n,m), vals (n,k); ref/wts (n,m) or None.

    Every pose through :func:`cdpr.tensions.line.pose_function` (the elimination, the force
    scale, the segment, the residual and the violation in one compiled Function); where its
    elimination is ill conditioned, the elimination of :mod:`cdpr.tensions.problem`, ``t_p`` and
    ``n`` from :func:`~cdpr.tensions.problem.free_solutions` into the segment Function; a pose
    whose ``W_F`` has rank below d has no single segment:
    :func:`~cdpr.tensions.problem.deficient` decides it (outside the span: code 3, no tensions;
    inside: the LP's margin, code 0 or 5, lambda NaN). Returns the fields of
    :class:`TensionSegment` up to ``limit_high``, then the objective's minimiser on each segment
    (n, m), its residual and its violation (n,).
    """
    n_pose, d, m = W.shape
    free = free_cables(m, idx)
    f = free.size
    s = np.empty((n_pose, 1 + 2 * m))
    s[:, 0] = tol
    s[:, 1:1 + m] = 0.0 if ref is None else ref
    s[:, 1 + m:] = 1.0 if wts is None else wts
    out = evaluate(pose_function(d, m, tuple(idx.tolist())), W.reshape(n_pose, d * m), w, lo, hi,
                   vals, s)
    ans, tF, nF = out[:, :m], out[:, m:m + f], out[:, m + f:m + 2 * f]
    sc = out[:, m + 2 * f:]
    res, viol = sc[:, len(OUT)], sc[:, len(OUT) + 1]
    bad = np.zeros(0, int) if sc[:, 0].all() else np.flatnonzero(sc[:, 0] == 0)
    if bad.size:  # ill conditioned for the elimination: t_p and n by free_solutions
        E = eliminate(W[bad], w[bad], lo[bad], hi[bad], idx, vals[bad])
        tol_e = tol * E.scale
        sb = np.empty((bad.size, 2 + 2 * f))
        sb[:, 0], sb[:, 1], sb[:, 2:] = tol_e, E.fixed_clearance, s[bad][:, 1:].reshape(
            bad.size, 2, m)[:, :, free].reshape(bad.size, 2 * f)
        tpb, Nb, regular = free_solutions(E.WF, E.b, rtol)
        nb = Nb[:, :, 0] * np.where(Nb[:, :, 0].sum(axis=1) < 0, -1.0, 1.0)[:, None]
        ansb, scb = np.empty((bad.size, f)), np.empty((bad.size, len(OUT)))
        reg = np.flatnonzero(regular)
        if reg.size:
            o = evaluate(segment_function(f), tpb[reg], nb[reg], E.loF[reg], E.hiF[reg], sb[reg])
            ansb[reg], scb[reg] = o[:, :f], o[:, f:]
        for i in np.flatnonzero(~regular):
            outside, mg, t_i, _ = deficient(E.WF[i], E.b[i], E.loF[i], E.hiF[i], tol,
                                            E.scale[i], rtol)
            ok = not outside and mg >= -tol_e[i] and E.fixed_clearance[i] >= -tol_e[i]
            code = 3 if outside else 0 if ok else 2 if E.fixed_clearance[i] < -tol_e[i] else 5
            tpb[i], ansb[i], nb[i] = t_i, t_i, 0.0
            scb[i, :7] = 1, ok, code, mg, np.nan, np.nan, 0.0
            scb[i, 7:] = 0
        tF[bad], nF[bad], sc[bad, :len(OUT)] = tpb, nb, scb
        ans[bad] = E.embed(ansb)
        ans[bad[scb[:, 2] == 3]] = np.nan  # outside the span: no tensions
        res[bad], viol[bad] = residual_violation(W[bad], w[bad], ans[bad], lo[bad], hi[bad])
    feasible = sc[:, 1] == 1
    reason = sc[:, 2].astype(np.int8)
    direction = np.zeros((n_pose, m))
    direction[:, free] = nF
    particular = np.empty((n_pose, m))
    particular[:, free], particular[:, idx] = tF, vals
    j_lo, j_hi = free[sc[:, 7:9].astype(int)].T
    return (sc[:, 4], sc[:, 5], feasible, sc[:, 3], sc[:, 6], particular, direction, reason,
            j_lo, j_hi, ans, res, viol)


def line_margins(WF: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple:
    """One free redundancy: ``(t_p, N (n, f, 1), regular, margin, t at the margin)``.

    :func:`cdpr.tensions.line.line_function` on every pose (the elimination of ``W_F`` and the
    segment in one compiled call); where that elimination is ill conditioned, ``t_p`` and ``N``
    from :func:`~cdpr.tensions.problem.free_solutions` into the segment Function. Irregular poses
    (rank below d) keep a zero basis and NaN margin (the caller's LP decides them).
    """
    n, d, f = WF.shape
    s = np.zeros((n, 2 + 2 * f))
    s[:, 1], s[:, 2 + f:] = np.inf, 1.0
    o = evaluate(line_function(d), WF.reshape(n, d * f), b, lo, hi, s)
    tp, nd, sc = o[:, f:2 * f], o[:, 2 * f:3 * f], o[:, 3 * f:]
    regular = sc[:, 0] == 1
    bad = np.flatnonzero(~regular)
    if bad.size:
        tpb, Nb, reg = free_solutions(WF[bad], b[bad])
        tp[bad], nd[bad] = tpb, Nb[:, :, 0]
        regular[bad] = reg
        if reg.any():
            g = bad[reg]
            sc[g, 1:] = evaluate(segment_function(f), tp[g], nd[g], lo[g], hi[g], s[g])[:, f + 1:]
        sc[bad[~reg], OUT.index("margin")] = np.nan
        sc[bad[~reg], OUT.index("lambda_margin")] = 0.0
    tF = tp + sc[:, OUT.index("lambda_margin"), None] * nd
    return tp, nd[:, :, None], regular, sc[:, OUT.index("margin")], tF


def solve_segments(W: np.ndarray, w: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                   idx: np.ndarray, vals: np.ndarray, tol: float, rtol: float = RANK_RTOL,
                   chunk: int = CHUNK, ref: np.ndarray | None = None,
                   wts: np.ndarray | None = None
                   ) -> tuple[list, np.ndarray, np.ndarray, np.ndarray]:
    """The segments of N checked poses (W (N,d,m), w (N,d), lo/hi/ref/wts (N,m), vals (N,k)).

    Returns the fields of :class:`TensionSegment` up to ``limit_high`` (per pose arrays), the
    objective's minimiser (N, m) [N] (``ref``/``wts`` None: min-norm; NaN where the wrench is
    outside the span), its residual [N, N m] and its violation [N] (N,), in chunks of ``chunk``
    poses.
    """
    n_pose, _, m = W.shape
    if n_pose <= chunk:  # one chunk: its fresh arrays are the answer (no copies)
        outs = list(_segment_chunk(W, w, lo, hi, idx, vals, tol, rtol, ref, wts))
        return outs[:-3], *outs[-3:]
    outs = [np.empty(n_pose), np.empty(n_pose), np.empty(n_pose, bool), np.empty(n_pose),
            np.empty(n_pose), np.empty((n_pose, m)), np.empty((n_pose, m)),
            np.empty(n_pose, np.int8), np.empty(n_pose, np.intp), np.empty(n_pose, np.intp),
            np.empty((n_pose, m)), np.empty(n_pose), np.empty(n_pose)]
    for s in range(0, n_pose, chunk):
        sl = slice(s, min(s + chunk, n_pose))
        part = _segment_chunk(W[sl], w[sl], lo[sl], hi[sl], idx, vals[sl], tol, rtol,
                              None if ref is None else ref[sl], None if wts is None else wts[sl])
        for o, p in zip(outs, part, strict=True):
            o[sl] = p
    return outs[:-3], *outs[-3:]


def feasible_segment(
    W: Any,
    w: Any,
    tmin: Any,
    tmax: Any,
    fixed: Any = None,
    *,
    tol: float = DEFAULT_TOL,
    rtol: float = RANK_RTOL,
    chunk: int = CHUNK,
) -> TensionSegment:
    r"""Exact feasible interval of ``lambda`` when one redundancy remains (eq. 5), vectorised.

    With ``k`` fixed tensions and ``m - 6 - k == 1`` (the paper's 8-cable robot with the spring
    tension ``tau*`` fixed), the solutions of eq. 5 form the line ``t(lambda) = t_p + lambda n``
    (``t_p`` the minimum-norm solution of the free cables, ``n`` the unit null direction of their
    wrench matrix ``W_F``). The bounds give one interval per cable; their intersection is

    .. math:: \lambda_{min} = \max_j \frac{t_{b,j} - t_{p,j}}{n_j}, \qquad
              \lambda_{max} = \min_j \frac{t_{b',j} - t_{p,j}}{n_j}

    (``t_b`` the lower bound where ``n_j > 0``, the upper one where ``n_j < 0``), and the margin
    (see :class:`TensionSegment`) is the exact 1-D max-min of the clearances. The segment is
    :mod:`cdpr.tensions.line`'s CasADi Function, mapped over the poses (in chunks of ``chunk``
    poses to bound the memory).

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
    Wb, wb, lo, hi, idx, vals, single = checked_segment(W, w, tmin, tmax, fixed, tol, chunk)
    n_pose, _, m = Wb.shape
    outs, *_ = solve_segments(Wb, wb, np.broadcast_to(lo, (n_pose, m)),
                             np.broadcast_to(hi, (n_pose, m)), idx, vals, tol, rtol, chunk)
    if single:
        outs = [o[0] for o in outs]
    return TensionSegment(*outs, tmin=lo, tmax=hi)


def checked_segment(W: Any, w: Any, tmin: Any, tmax: Any, fixed: Any, tol: Any, chunk: Any
                    ) -> tuple:
    """:func:`feasible_segment`'s checks: ``(W (N,d,m), w (N,d), lo, hi, idx, vals (N,k), single)``.

    ``lo``, ``hi`` as given ((m,) or (N, m)), copies (the segment keeps them, the caller may
    reuse its arrays); InvalidInputError naming a bad argument.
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
    lead = () if single else (n_pose,)
    lo, hi = checked_bounds(tmin, tmax, m, lead)
    lo, hi = lo.copy(), hi.copy()  # kept in the TensionSegment: never the caller's arrays
    idx, vals = checked_fixed(fixed, m, lead)
    if m - d - idx.size != 1:
        raise InvalidInputError(
            "fixed", idx.tolist(), f"m - {d} - k == 1 free redundancy (m = {m}, d = {d},"
            f" k = {idx.size}); use closed_form or distribute otherwise")
    if not (isinstance(chunk, int) and chunk > 0):
        raise InvalidInputError("chunk", chunk, "a positive integer number of poses")
    return (Wb, np.broadcast_to(w, (n_pose, d)), lo, hi, idx,
            np.broadcast_to(vals, (n_pose, idx.size)), single)
