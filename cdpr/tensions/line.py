r"""The segment of one free redundancy (eq. 5), defined once as CasADi Functions, map-able over poses.

With ``f = d + 1`` free cables the solutions of ``W_F t_F = b`` are the line
``t_F = t_p + lambda n`` (``t_p`` minimum-norm, ``n`` the unit null direction, oriented with
``sum(n) >= 0``). Two symbolic pieces, composed:

- *A* (:func:`_line_of`): ``t_p`` and ``n`` of a well-conditioned ``W_F`` (Gaussian elimination of
  its first d columns with the right-hand sides ``b`` and the last column; the pivots and the null
  residual checked: ``ok``);
- *B* (:func:`_segment_of`): on the line, every cable's increasing and decreasing clearance, the
  interval ``[lambda_min, lambda_max]`` where all are >= 0 and the cables setting it, the capacity
  margin ``max_lambda min_j`` clearance (the lowest crossing of an increasing and a decreasing
  clearance) with a ``lambda`` reaching it, the verdict (margin and the fixed tensions' clearance
  at least ``-tol``) and the objective's minimiser
  ``lambda = n^T D (t_ref - t_p) / n^T D n`` clipped to the interval (min-norm: ``D = I``,
  ``t_ref = 0``).

:func:`line_function` is B after A (the segment of a regular pose), :func:`segment_function`
B alone (for poses whose ``t_p``, ``n`` come from an SVD, or from
:func:`cdpr.tensions.problem.free_solutions`), :func:`pose_function` the whole answer of a pose
from its data: the elimination and the force scale of :mod:`cdpr.tensions.formulas`, A, B, the
full tensions and their residual and violation (what :func:`~cdpr.tensions.qp.distribute` and
:func:`~cdpr.tensions.batch.distribute_batch` return). Each is built once per shape through
:mod:`cdpr.cache`; :func:`evaluate` runs one on N poses (a map, compiled to C by :func:`compiled`
from :data:`COMPILE_AFTER` poses on), :class:`Buffers` on one pose through the thread's buffers
(interpreted for its first :data:`COMPILE_AFTER` calls, then compiled: the same numbers).
"""

from __future__ import annotations

from typing import Any

import casadi as ca

from cdpr.cache import cached
from cdpr.tensions.formulas import (
    eliminate_sx,
    force_scale_sx,
    pose_symbols,
    residual_violation_sx,
    smax,
    smin,
)

__all__ = [
    "OUT",
    "POSE_OUT",
    "line_function",
    "pose_function",
    "segment_function",
]

#: A pivot of the elimination below this fraction of the largest: not ``ok`` (the SVD decides).
PIVOT_RATIO = 1e-8
#: ``|W_F n|_inf`` above this fraction of the largest pivot: not ``ok``.
NULL_RESIDUAL = 1e-10

#: Scalar outputs after the f answer tensions (and, for the line Function, ``t_p`` and ``n``).
OUT = ("ok", "feasible", "code", "margin", "lambda_min", "lambda_max", "lambda_margin", "j_lo",
       "j_hi", "lo_lower", "hi_lower")


def _line_of(WF: list, b: list) -> tuple[list, list, Any]:
    """A: ``t_p``, the unit ``n`` (lists of f SX) and ``ok`` of ``W_F`` (d lists of d + 1)."""
    d = len(b)
    M = [[*WF[i][:d], b[i], WF[i][d]] for i in range(d)]
    piv = []
    for c in range(d):
        inv = 1.0 / M[c][c]
        piv.append(M[c][c])
        for r in range(c + 1, d):
            lr = M[r][c] * inv
            for j in range(c + 1, d + 2):
                M[r][j] = M[r][j] - lr * M[c][j]
    X = [[None, None] for _ in range(d)]
    for r in reversed(range(d)):
        for col in (0, 1):
            acc = M[r][d + col]
            for j in range(r + 1, d):
                acc = acc - M[r][j] * X[j][col]
            X[r][col] = acc / M[r][r]
    apiv = [ca.fabs(p) for p in piv]
    pmax = smax(apiv)
    ok = smin(apiv) > PIVOT_RATIO * pmax
    n = [-X[i][1] for i in range(d)] + [ca.SX(1.0)]
    nn = ca.sqrt(sum(v * v for v in n))
    scale = ca.if_else(sum(n) >= 0, 1.0, -1.0) / nn
    n = [v * scale for v in n]
    t0 = [X[i][0] for i in range(d)] + [ca.SX(0.0)]
    c0 = sum(a * v for a, v in zip(t0, n, strict=True))
    tp = [a - c0 * v for a, v in zip(t0, n, strict=True)]
    rn = smax([ca.fabs(sum(WF[i][j] * n[j] for j in range(d + 1))) for i in range(d)])
    ok = ca.logic_and(ok, rn <= NULL_RESIDUAL * pmax)
    return tp, n, ok


def _segment_of(tp: list, n: list, lo: list, hi: list, s: Any) -> list:
    """B: the answer tensions (f) and the scalars of :data:`OUT` after ``ok`` (see the module)."""
    f = len(tp)
    tol, fixed_clear = s[0], s[1]
    ref, wts = [s[2 + j] for j in range(f)], [s[2 + f + j] for j in range(f)]
    pos = [v > 0 for v in n]
    bb = [ca.fabs(v) for v in n]
    flat = [v == 0 for v in bb]
    c_lo = [tp[j] - lo[j] for j in range(f)]
    c_hi = [hi[j] - tp[j] for j in range(f)]
    a_inc = [ca.if_else(pos[j], c_lo[j], c_hi[j]) for j in range(f)]
    a_dec = [ca.if_else(pos[j], c_hi[j], c_lo[j]) for j in range(f)]
    inf = ca.inf
    own = [ca.fmin(c_lo[j], c_hi[j]) for j in range(f)]  # a flat cable's constant clearance
    safe = [ca.if_else(flat[j], 1.0, bb[j]) for j in range(f)]
    low = [ca.if_else(flat[j], ca.if_else(own[j] >= 0, -inf, inf), -a_inc[j] / safe[j])
           for j in range(f)]
    high = [ca.if_else(flat[j], ca.if_else(own[j] >= 0, inf, -inf), a_dec[j] / safe[j])
            for j in range(f)]
    lam_min, j_lo, lo_lower = low[0], ca.SX(0.0), pos[0]
    lam_max, j_hi, hi_lower = high[0], ca.SX(0.0), ca.logic_not(pos[0])
    for j in range(1, f):  # the first argmax / argmin, as numpy's
        up, down = low[j] > lam_min, high[j] < lam_max
        lam_min, j_lo = ca.if_else(up, low[j], lam_min), ca.if_else(up, j, j_lo)
        lo_lower = ca.if_else(up, pos[j], lo_lower)
        lam_max, j_hi = ca.if_else(down, high[j], lam_max), ca.if_else(down, j, j_hi)
        hi_lower = ca.if_else(down, ca.logic_not(pos[j]), hi_lower)
    # the margin: the lowest crossing of an increasing clearance (i) and a decreasing one (q)
    margin, lam_margin = inf, ca.SX(0.0)
    for i in range(f):
        for q in range(f):
            den = safe[i] + safe[q]
            val = (a_inc[i] * safe[q] + a_dec[q] * safe[i]) / den
            val = ca.if_else(ca.logic_or(flat[i], flat[q]), inf, val)
            at = (a_dec[q] - a_inc[i]) / den
            lower = val < margin
            margin, lam_margin = ca.if_else(lower, val, margin), ca.if_else(lower, at, lam_margin)
    for j in range(f):
        val = ca.if_else(flat[j], own[j], inf)
        margin = ca.fmin(margin, val)
    feasible = ca.logic_and(margin >= -tol, fixed_clear >= -tol)
    code = ca.if_else(feasible, 0.0, ca.if_else(fixed_clear < -tol, 2.0, 1.0))
    lam = (sum(n[j] * wts[j] * (ref[j] - tp[j]) for j in range(f))
           / sum(n[j] * wts[j] * n[j] for j in range(f)))
    lam = ca.fmin(ca.fmax(lam, lam_min), lam_max)
    t = [ca.if_else(feasible, tp[j] + lam * n[j], tp[j]) for j in range(f)]
    return [*t, feasible, code, margin, lam_min, lam_max, lam_margin, j_lo, j_hi, lo_lower,
            hi_lower]


def _symbols(f: int) -> tuple:
    lo, hi = ca.SX.sym("lo", f), ca.SX.sym("hi", f)
    s = ca.SX.sym("s", 2 + 2 * f)
    return lo, hi, s, [lo[j] for j in range(f)], [hi[j] for j in range(f)]


def line_function(d: int) -> ca.Function:
    """The whole segment of a regular pose (A then B), ``f = d + 1`` free cables.

    Inputs ``W_F`` (d * f, row-major), ``b`` (d,), ``lo``, ``hi`` (f,),
    ``s = [tol, fixed clearance, t_ref (f), weights (f)]`` (absolute tolerance [N]). Output:
    the answer (f), ``t_p`` (f), ``n`` (f), then :data:`OUT`.
    """
    def build() -> ca.Function:
        f = d + 1
        WFv, b = ca.SX.sym("WF", d * f), ca.SX.sym("b", d)
        lo, hi, s, lol, hil = _symbols(f)
        WF = [[WFv[i * f + j] for j in range(f)] for i in range(d)]
        tp, n, ok = _line_of(WF, [b[i] for i in range(d)])
        seg = _segment_of(tp, n, lol, hil, s)
        out = ca.vertcat(*seg[:f], *tp, *n, ok, *seg[f:])
        return ca.Function(f"tension_line_{d}", [WFv, b, lo, hi, s], [out])
    return cached(("tensions.line", d), build)


def segment_function(f: int) -> ca.Function:
    """B alone: inputs ``t_p``, ``n``, ``lo``, ``hi`` (f,) and ``s`` as :func:`line_function`.

    Output: the answer (f), then :data:`OUT` (``ok`` always 1).
    """
    def build() -> ca.Function:
        tp, n = ca.SX.sym("tp", f), ca.SX.sym("n", f)
        lo, hi, s, lol, hil = _symbols(f)
        seg = _segment_of([tp[j] for j in range(f)], [n[j] for j in range(f)], lol, hil, s)
        out = ca.vertcat(*seg[:f], ca.SX(1.0), *seg[f:])
        return ca.Function(f"tension_segment_{f}", [tp, n, lo, hi, s], [out])
    return cached(("tensions.segment", f), build)


#: Scalar outputs of :func:`pose_function` after the m tensions, ``t_p`` and ``n`` (f each).
POSE_OUT = (*OUT, "residual", "violation", "scale", "fixed_clearance", "valid")


def pose_function(d: int, m: int, idx: tuple[int, ...]) -> ca.Function:
    """The whole answer of one pose with one free redundancy (``m - k == d + 1``), from its data.

    The elimination and the force scale (:mod:`cdpr.tensions.formulas`), the segment (A then B),
    the full tensions and their residual and violation, in one Function. Inputs ``W`` (d * m,
    row-major), ``w`` (d,), ``lo``, ``hi`` (m,), ``vals`` (k,) the tensions of the fixed cables
    ``idx`` (sorted), ``s = [tol, t_ref (m), weights (m)]`` (``tol`` relative to the force scale).
    Output: the answer (m, the fixed tensions at their values), ``t_p`` (f), ``n`` (f), then
    :data:`POSE_OUT` (``valid``: every input finite and ``lo <= hi``; where not, the answer
    means nothing and the caller's checks decide).
    """
    def build() -> ca.Function:
        syms, (W, w, lol, hil, vl) = pose_symbols(d, m, len(idx))
        s = ca.SX.sym("s", 1 + 2 * m)
        WF, b, loF, hiF, clear = eliminate_sx(W, w, lol, hil, vl, idx)
        scale = force_scale_sx(w, lol, hil, vl)
        free = [j for j in range(m) if j not in idx]
        obj = [s[1 + j] for j in free] + [s[1 + m + j] for j in free]
        tp, n, ok = _line_of(WF, b)
        seg = _segment_of(tp, n, loF, hiF, ca.vertcat(s[0] * scale, clear, *obj))
        t = [ca.SX(0.0)] * m
        for q, j in enumerate(idx):
            t[j] = vl[q]
        for q, j in enumerate(free):
            t[j] = seg[q]
        res, viol = residual_violation_sx(W, w, t, lol, hil)
        valid = smin([ca.fabs(x) < ca.inf for x in ca.vertsplit(ca.vertcat(*syms, s))]
                     + [lol[j] <= hil[j] for j in range(m)])
        f = len(free)
        out = ca.vertcat(*t, *tp, *n, ok, *seg[f:], res, viol, scale, clear, valid)
        name = f"tension_pose_{d}_{m}_" + "_".join(map(str, idx))
        return ca.Function(name, [*syms, s], [out])
    return cached(("tensions.pose", d, m, idx), build)
