r"""Buffered CasADi Functions of :func:`cdpr.tensions.qp.distribute`'s single-pose fast path.

One SX Function per problem structure ``(dof, m, fixed indices, kind)``, built once (a lock
around the module's cache) and evaluated through preallocated numpy buffers that belong to one
thread (:class:`threading.local`), like the actuator's solve call:

- the *line* Function (one free redundancy, eq. 5): the checks as flags (finite entries,
  ``tmin < tmax``, fixed tensions inside their bounds), the elimination of the fixed tensions,
  the particular (minimum-norm) solution and unit null direction of the free cables' ``W_F``
  (Gaussian elimination of its first ``dof`` columns with two right-hand sides, the conditioning
  checked by the pivots and the null direction's residual), the segment ``[lambda_min,
  lambda_max]`` with the cables setting it, the exact margin along the line, the objective's
  minimiser clipped to the segment, the residual and the violation;
- the *QP* Function: the same checks, the eliminated QP's equality rows scaled to unit norm and
  the free cables' bounds (what :func:`cdpr.tensions.qpcall.qp_call` sends);
- the *check* Function: the tensions embedding the QP's answer, ``|W t + w|_inf``, the bound
  violation and the admissibility flag (the independent re-check).

Any failed flag sends the caller back to the general numpy path (which names a bad argument,
handles coinciding bounds, rank deficiency and the diagnosis of failures). The formulas are those
of :func:`cdpr.tensions.exact.exact_line` and :func:`cdpr.tensions.exact.line_clearances`.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any

import casadi as ca
import numpy as np

#: distribute's own step (like the checks of cdpr.tensions.inputs): nothing public here
__all__: list[str] = []

#: A pivot of the Gaussian elimination below this fraction of the largest sends the pose to the
#: general path (LU with partial pivoting, then an SVD).
PIVOT_RATIO = 1e-8
#: ``|W_F n|_inf`` above this fraction of the largest pivot sends the pose to the general path.
NULL_RESIDUAL = 1e-10

#: Line outputs after the m tensions: flag, feasible, residual, violation, margin, lambda_min,
#: lambda_max, cable setting lambda_min, cable setting lambda_max, whether their lower bounds
#: are the limiting ones.
LINE_FIELDS = 11

_LOCK = threading.Lock()
_FUNCTIONS: dict[tuple, ca.Function] = {}
_LOCAL = threading.local()


def _smin(v: list) -> Any:
    out = v[0]
    for x in v[1:]:
        out = ca.fmin(out, x)
    return out


def _smax(v: list) -> Any:
    out = v[0]
    for x in v[1:]:
        out = ca.fmax(out, x)
    return out


def _inputs(dof: int, m: int, k: int):
    """Symbols: W^T (m, dof) (a C-ordered W), w, tmin, tmax, s (see :class:`Buffers`)."""
    WT = ca.SX.sym("WT", m, dof)
    w = ca.SX.sym("w", dof)
    lo = ca.SX.sym("lo", m)
    hi = ca.SX.sym("hi", m)
    s = ca.SX.sym("s", 2 + k + 2 * m)
    return WT, w, lo, hi, s


def _checks(WT, w, lo, hi, s, idx):
    """Flag of the common checks, ``b`` (dof,) and the free cables' ``W_F`` as lists."""
    m, dof = WT.shape
    zero, tol = s[0], s[1]
    total = ca.sum1(ca.vertcat(ca.vec(WT), w, lo, hi, s[1:2 + len(idx)]))
    ok = total * zero == 0  # NaN / inf anywhere (or an overflow: the general path decides)
    ok = ca.logic_and(ok, _smin([hi[j] - lo[j] for j in range(m)]) > 0)  # tmin < tmax
    Wl = [[WT[j, i] for j in range(m)] for i in range(dof)]
    b = [-w[i] for i in range(dof)]
    for c, j in enumerate(idx):
        v = s[2 + c]
        ok = ca.logic_and(ok, ca.fmin(v - lo[j], hi[j] - v) >= -tol)
        b = [b[i] - Wl[i][j] * v for i in range(dof)]
    free = [j for j in range(m) if j not in idx]
    WF = [[Wl[i][j] for j in free] for i in range(dof)]
    return ok, b, WF, free, Wl


def _errors(Wl, w, t, lo, hi):
    """``|W t + w|_inf`` and the bound violation of the symbolic tensions ``t`` (list)."""
    dof, m = len(Wl), len(t)
    res = _smax([ca.fabs(w[i] + sum(Wl[i][j] * t[j] for j in range(m))) for i in range(dof)])
    viol = ca.fmax(_smax([ca.fmax(lo[j] - t[j], t[j] - hi[j]) for j in range(m)]), 0.0)
    return res, viol


def build_line(dof: int, m: int, idx: tuple[int, ...], weighted: bool) -> ca.Function:
    """The line Function of one structure (``m - k == dof + 1``); see the module docstring.

    Inputs ``W^T (m, dof), w, tmin, tmax, s`` (:class:`Buffers`; the reference and the weights
    are read only when ``weighted``). Output: the m tensions and
    :data:`LINE_FIELDS` scalars.
    """
    k, d = len(idx), dof
    WT, w, lo, hi, s = _inputs(dof, m, k)
    ok, b, WF, free, Wl = _checks(WT, w, lo, hi, s, idx)
    tol = s[1]
    # Gaussian elimination of [A | b | a], A = W_F[:, :d], a = W_F[:, d]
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
    pmax = _smax(apiv)
    ok = ca.logic_and(ok, _smin(apiv) > PIVOT_RATIO * pmax)
    # null direction [-y; 1], unit, components summing to >= 0; t_p = [x; 0] minus its n part
    n = [-X[i][1] for i in range(d)] + [ca.SX(1.0)]
    nn = ca.sqrt(sum(v * v for v in n))
    scale = ca.if_else(sum(n) >= 0, 1.0, -1.0) / nn
    n = [v * scale for v in n]
    t0 = [X[i][0] for i in range(d)] + [ca.SX(0.0)]
    c0 = sum(a * v for a, v in zip(t0, n, strict=True))
    tF = [a - c0 * v for a, v in zip(t0, n, strict=True)]
    rn = _smax([ca.fabs(sum(WF[i][j] * n[j] for j in range(d + 1))) for i in range(d)])
    ok = ca.logic_and(ok, rn <= NULL_RESIDUAL * pmax)
    # the segment: one increasing and one decreasing clearance per free cable
    loF, hiF = [lo[j] for j in free], [hi[j] for j in free]
    pos = [v > 0 for v in n]
    bb = [ca.fabs(v) for v in n]
    ok = ca.logic_and(ok, _smin(bb) > 0)
    c_lo = [tF[j] - loF[j] for j in range(d + 1)]
    c_hi = [hiF[j] - tF[j] for j in range(d + 1)]
    a_inc = [ca.if_else(pos[j], c_lo[j], c_hi[j]) for j in range(d + 1)]
    a_dec = [ca.if_else(pos[j], c_hi[j], c_lo[j]) for j in range(d + 1)]
    low = [-a_inc[j] / bb[j] for j in range(d + 1)]
    high = [a_dec[j] / bb[j] for j in range(d + 1)]
    lam_min, j_lo, lo_lower = low[0], ca.SX(float(free[0])), pos[0]
    lam_max, j_hi, hi_lower = high[0], ca.SX(float(free[0])), ca.logic_not(pos[0])
    for j in range(1, d + 1):  # first argmax / argmin, as numpy's
        up, down = low[j] > lam_min, high[j] < lam_max
        lam_min, j_lo = ca.if_else(up, low[j], lam_min), ca.if_else(up, free[j], j_lo)
        lo_lower = ca.if_else(up, pos[j], lo_lower)
        lam_max, j_hi = ca.if_else(down, high[j], lam_max), ca.if_else(down, free[j], j_hi)
        hi_lower = ca.if_else(down, ca.logic_not(pos[j]), hi_lower)
    margin = _smin([(a_inc[i] * bb[q] + a_dec[q] * bb[i]) / (bb[i] + bb[q])
                    for i in range(d + 1) for q in range(d + 1)])
    for c, j in enumerate(idx):
        v = s[2 + c]
        margin = ca.fmin(margin, ca.fmin(v - lo[j], hi[j] - v))
    feasible = margin >= -tol
    if weighted:
        ref = [s[2 + k + j] for j in free]
        wts = [s[2 + k + m + j] for j in free]
        lam = (sum(n[j] * wts[j] * (ref[j] - tF[j]) for j in range(d + 1))
               / sum(n[j] * wts[j] * n[j] for j in range(d + 1)))
    else:  # min-norm: t_p is orthogonal to the unit n, the minimiser is (about) lambda = 0
        lam = -sum(n[j] * tF[j] for j in range(d + 1))
    lam = ca.fmin(ca.fmax(lam, lam_min), lam_max)
    t: list = [None] * m
    for j, a, v in zip(free, tF, n, strict=True):
        t[j] = ca.if_else(feasible, a + lam * v, a)
    for c, j in enumerate(idx):
        t[j] = s[2 + c]
    res, viol = _errors(Wl, w, t, lo, hi)
    ok = ca.logic_and(ok, res <= tol)
    out = ca.vertcat(*t, ok, feasible, res, viol, margin, lam_min, lam_max, j_lo, j_hi,
                     lo_lower, hi_lower)
    return ca.Function("tension_line", [WT, w, lo, hi, s], [out])


def build_qp(dof: int, m: int, idx: tuple[int, ...]) -> ca.Function:
    """The QP Function: ``[flag, A (dof, nf) C-ordered, b (dof,), lb (nf,), ub (nf,)]``.

    ``A x = b`` is ``W_F x = -(w + W_K t_K)`` with each row scaled to unit norm (a zero row kept).
    """
    WT, w, lo, hi, s = _inputs(dof, m, len(idx))
    ok, b, WF, free, _ = _checks(WT, w, lo, hi, s, idx)
    rows = [ca.sqrt(sum(v * v for v in row)) for row in WF]
    rows = [ca.if_else(r == 0, 1.0, r) for r in rows]
    A = [WF[i][j] / rows[i] for i in range(dof) for j in range(len(free))]
    out = ca.vertcat(ok, *A, *[b[i] / rows[i] for i in range(dof)], *[lo[j] for j in free],
                     *[hi[j] for j in free])
    return ca.Function("tension_qp", [WT, w, lo, hi, s], [out])


def build_check(dof: int, m: int, idx: tuple[int, ...]) -> ca.Function:
    """The check Function of a QP answer ``x`` (nf,): ``[t (m,), residual, violation, flag]``."""
    WT, w, lo, hi, s = _inputs(dof, m, len(idx))
    free = [j for j in range(m) if j not in idx]
    x = ca.SX.sym("x", len(free))
    t: list = [None] * m
    for c, j in enumerate(free):
        t[j] = x[c]
    for c, j in enumerate(idx):
        t[j] = s[2 + c]
    Wl = [[WT[j, i] for j in range(m)] for i in range(dof)]
    res, viol = _errors(Wl, w, t, lo, hi)
    tol = s[1]
    finite = ca.sum1(x) * s[0] == 0
    ok = ca.logic_and(finite, ca.logic_and(res <= tol, viol <= tol))
    return ca.Function("tension_check", [WT, w, lo, hi, s, x], [ca.vertcat(*t, res, viol, ok)])


class Buffers:
    """One thread's buffers of one problem structure ``(dof, m, fixed indices)``.

    The inputs are shared by the structure's Functions (filled once per call); each Function
    has its own output vector.

    Attributes
    ----------
    W, w, lo, hi, s, x
        Inputs: W (dof, m) (CasADi reads it as ``W^T``), w (dof,), tmin, tmax (m,),
        ``s = [0, tol, fixed values (k,), reference (m,), weights (m,)]`` and a QP's answer
        x (m - k,) for the check Function.
    P, q
        The min-norm QP's ``P = I``, ``q = 0`` (the backends do not write into them).
    qp
        After :meth:`qp_views`: ``(flag, A, b, lb, ub)`` views of the QP Function's output.
    """

    __slots__ = ("P", "W", "_evals", "dof", "hi", "idx", "lo", "m", "q", "qp", "s", "w", "x")

    def __init__(self, dof: int, m: int, idx: tuple[int, ...]) -> None:
        self.dof, self.m, self.idx = dof, m, idx
        self.W = np.zeros((dof, m))
        self.w = np.zeros(dof)
        self.lo = np.zeros(m)
        self.hi = np.zeros(m)
        self.s = np.zeros(2 + len(idx) + 2 * m)
        self.x = np.zeros(m - len(idx))
        #: the min-norm QP's ``P = I``, ``q = 0`` (writable, as daqp and quadprog ask; no
        #: qpsolvers backend writes into its inputs)
        self.P, self.q = np.eye(m - len(idx)), np.zeros(m - len(idx))
        #: the QP Function's flag and views of its output: ``(A, b, lb, ub)``
        self.qp: tuple | None = None
        self._evals: dict[str, tuple[Callable[[], None], np.ndarray, Any]] = {}

    def function(self, kind: str) -> tuple[Callable[[], None], np.ndarray]:
        """``(evaluate, output)`` of the ``kind`` Function ("line", "weighted", "qp", "check")."""
        e = self._evals.get(kind)
        if e is None:
            key = (kind, self.dof, self.m, self.idx)
            with _LOCK:
                f = _FUNCTIONS.get(key)
                if f is None:
                    f = _FUNCTIONS[key] = _BUILDERS[kind](self.dof, self.m, self.idx)
            out = np.zeros(f.nnz_out(0))
            buf, ev = f.buffer()
            for i, a in enumerate((self.W, self.w, self.lo, self.hi, self.s, self.x)[:f.n_in()]):
                buf.set_arg(i, memoryview(a))
            buf.set_res(0, memoryview(out))
            e = self._evals[kind] = (ev, out, buf)
        return e[0], e[1]


    def qp_views(self) -> tuple:
        """``(evaluate, output, A, b, lb, ub)`` of the QP Function (views of its output)."""
        if self.qp is None:
            ev, o = self.function("qp")
            d, nf = self.dof, self.m - len(self.idx)
            e = 1 + d * nf
            self.qp = (ev, o, o[1:e].reshape(d, nf), o[e:e + d], o[e + d:e + d + nf],
                       o[e + d + nf:])
        return self.qp


def buffers(dof: int, m: int, idx: tuple[int, ...]) -> Buffers:
    """The calling thread's :class:`Buffers` of a structure (built on first use)."""
    try:
        calls = _LOCAL.calls
    except AttributeError:
        calls = _LOCAL.calls = {}
    buf = calls.get((dof, m, idx))
    if buf is None:
        buf = calls[(dof, m, idx)] = Buffers(dof, m, idx)
    return buf


_BUILDERS: dict[str, Callable[[int, int, tuple[int, ...]], ca.Function]] = {
    "line": lambda dof, m, idx: build_line(dof, m, idx, False),
    "weighted": lambda dof, m, idx: build_line(dof, m, idx, True),
    "qp": build_qp,
    "check": build_check,
}
