r"""The tension problem of one pose as CasADi expressions, written once (eqs. 2, 4, 5).

Every numeric path of :mod:`cdpr.tensions` evaluates Functions built from these expressions
(:mod:`cdpr.tensions.problem` maps them over N poses, :mod:`cdpr.tensions.line` composes them
with the segment of one free redundancy into the whole answer of a pose):

- :func:`eliminate_sx`: the fixed tensions ``t_K = tau*_K`` (eq. 4) moved to the right-hand side,
  ``W_F t_F = b``, ``b = -(w + W_K t_K)`` (eq. 5), the free cables' bounds and the fixed
  tensions' smallest clearance to their own bounds;
- :func:`force_scale_sx`: the problem's tension scale [N],
  ``max(|t_min|_inf, |t_max|_inf, |t_K|_inf)`` (``|w|_inf`` where those are all zero, 1 where
  everything is), floored at ``1e-200 |w|_inf``;
- :func:`residual_violation_sx`: ``|W t + w|_inf`` [N, N m] and the largest bound violation
  ``max(t_min - t, t - t_max, 0)`` [N] of tensions ``t`` (both NaN for non-finite tensions).

The arguments are lists of scalar expressions (``W`` as d rows of m), so that the expressions
are the same whether a Function takes a pose's matrix row-major or a map takes many.
"""

from __future__ import annotations

from typing import Any

import casadi as ca

from cdpr.cache import cached

__all__ = [
    "eliminate_sx",
    "elimination_function",
    "force_scale_sx",
    "pose_symbols",
    "residual_function",
    "residual_violation_sx",
    "scale_function",
    "smax",
    "smin",
]


def smin(v: list) -> Any:
    """The smallest of the scalar expressions ``v`` (``fmin`` left to right)."""
    out = v[0]
    for x in v[1:]:
        out = ca.fmin(out, x)
    return out


def smax(v: list) -> Any:
    """The largest of the scalar expressions ``v`` (``fmax`` left to right)."""
    out = v[0]
    for x in v[1:]:
        out = ca.fmax(out, x)
    return out


def eliminate_sx(W: list, w: list, lo: list, hi: list, vals: list, idx: tuple[int, ...]
                 ) -> tuple[list, list, list, list, Any]:
    """The free problem of one pose: ``(W_F (d rows of f), b (d), lo_F, hi_F, fixed_clearance)``.

    ``W`` d rows of m entries, ``w`` (d), ``lo``, ``hi`` (m) [N], ``vals`` (k) [N] the tensions
    of the fixed cables ``idx`` (sorted, distinct). ``fixed_clearance`` [N] is
    ``min_K min(t_K - t_min,K, t_max,K - t_K)``, +inf without fixed cables.
    """
    m = len(lo)
    free = [j for j in range(m) if j not in idx]
    WF = [[row[j] for j in free] for row in W]
    if not idx:
        return WF, [-x for x in w], lo, hi, ca.SX(ca.inf)
    b = []
    for i, row in enumerate(W):
        acc = row[idx[0]] * vals[0]
        for q in range(1, len(idx)):
            acc = acc + row[idx[q]] * vals[q]
        b.append(-w[i] - acc)
    clear = smin([ca.fmin(vals[q] - lo[j], hi[j] - vals[q]) for q, j in enumerate(idx)])
    return WF, b, [lo[j] for j in free], [hi[j] for j in free], clear


def force_scale_sx(w: list, lo: list, hi: list, vals: list) -> Any:
    """The tension scale [N] of one pose (see the module); ``w`` (d), bounds (m), ``vals`` (k)."""
    s = smax([ca.fabs(x) for x in (*lo, *hi, *vals)])
    wmax = smax([ca.fabs(x) for x in w]) if w else ca.SX(0.0)  # no rows (a rank-0 W_F's LP)
    s = ca.if_else(s > 0, s, wmax)  # no bound and no fixed tension: the wrench's scale, else 1
    s = ca.if_else(s > 0, s, 1.0)
    # bounds 1e200 times below the wrench (e.g. a subnormal tension_max) would overflow the
    # problem posed at unit scale: such a problem is infeasible, and this floor keeps it finite
    return ca.fmax(s, wmax * 1e-200)


def residual_violation_sx(W: list, w: list, t: list, lo: list, hi: list) -> tuple[Any, Any]:
    """``(|W t + w|_inf, max(t_min - t, t - t_max, 0))`` of one pose, NaN for non-finite ``t``."""
    finite = ca.fabs(t[0]) < ca.inf  # false for inf and NaN
    for x in t[1:]:
        finite = ca.logic_and(finite, ca.fabs(x) < ca.inf)
    r = []
    for i, row in enumerate(W):
        acc = row[0] * t[0]
        for j in range(1, len(t)):
            acc = acc + row[j] * t[j]
        r.append(ca.fabs(acc + w[i]))
    viol = smax([ca.fmax(lo[j] - t[j], t[j] - hi[j]) for j in range(len(t))])
    nan = ca.SX(float("nan"))
    return ca.if_else(finite, smax(r), nan), ca.if_else(finite, ca.fmax(viol, 0.0), nan)


def pose_symbols(d: int, m: int, k: int) -> tuple:
    """Symbols ``(W (d*m, row-major), w (d), lo (m), hi (m), vals (k))`` and their entry lists."""
    Wv, wv = ca.SX.sym("W", d * m), ca.SX.sym("w", d)
    lo, hi, vals = ca.SX.sym("lo", m), ca.SX.sym("hi", m), ca.SX.sym("vals", k)
    W = [[Wv[i * m + j] for j in range(m)] for i in range(d)]
    lists = (W, [wv[i] for i in range(d)], [lo[j] for j in range(m)], [hi[j] for j in range(m)],
             [vals[q] for q in range(k)])
    return (Wv, wv, lo, hi, vals), lists


def elimination_function(d: int, m: int, idx: tuple[int, ...]) -> ca.Function:
    """:func:`eliminate_sx` and :func:`force_scale_sx` of one pose as a Function (built once).

    Inputs ``W`` (d * m, row-major), ``w`` (d), ``lo``, ``hi`` (m), ``vals`` (k) the tensions of
    the fixed cables ``idx``. Output: ``W_F`` (d * f, row-major), ``b`` (d), ``lo_F``, ``hi_F``
    (f), ``fixed_clearance``, ``scale``.
    """
    def build() -> ca.Function:
        syms, (W, w, lo, hi, vals) = pose_symbols(d, m, len(idx))
        WF, b, loF, hiF, clear = eliminate_sx(W, w, lo, hi, vals, idx)
        out = ca.vertcat(*[x for row in WF for x in row], *b, *loF, *hiF, clear,
                         force_scale_sx(w, lo, hi, vals))
        name = f"tension_eliminate_{d}_{m}_" + "_".join(map(str, idx))
        return ca.Function(name, list(syms), [out])
    return cached(("tensions.eliminate", d, m, idx), build)


def scale_function(d: int, m: int, k: int) -> ca.Function:
    """:func:`force_scale_sx` as a Function: inputs ``w`` (d), ``lo``, ``hi`` (m), ``vals`` (k)."""
    def build() -> ca.Function:
        syms, (_, w, lo, hi, vals) = pose_symbols(d, m, k)
        return ca.Function(f"tension_scale_{d}_{m}_{k}", list(syms[1:]),
                           [force_scale_sx(w, lo, hi, vals)])
    return cached(("tensions.scale", d, m, k), build)


def residual_function(d: int, m: int) -> ca.Function:
    """:func:`residual_violation_sx` as a Function (built once).

    Inputs ``W`` (d * m, row-major), ``w`` (d), ``t``, ``lo``, ``hi`` (m); output
    ``[residual, violation]``.
    """
    def build() -> ca.Function:
        syms, (W, w, lo, hi, _) = pose_symbols(d, m, 0)
        t = ca.SX.sym("t", m)
        res, viol = residual_violation_sx(W, w, [t[j] for j in range(m)], lo, hi)
        return ca.Function(f"tension_residual_{d}_{m}", [syms[0], syms[1], t, syms[2], syms[3]],
                           [ca.vertcat(res, viol)])
    return cached(("tensions.residual", d, m), build)
