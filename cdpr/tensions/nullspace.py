r"""Minimum-norm solution and null space of many small wrench matrices at once (eqs. 2, 5).

For N free-cable wrench matrices ``W_F`` (d x f, f >= d; d = 6 for a spatial robot, fewer in a
reduced motion pattern) and right-hand sides ``b`` this computes
the minimum 2-norm solution ``t_p = W_F^T (W_F W_F^T)^{-1} b`` of ``W_F t = b`` (eq. 2), refined
once against its own residual, and an orthonormal basis of the null space of ``W_F`` (``r = f -
d`` columns), from the normal equations. The d x d Cholesky factorisation, the substitutions and
the pivoted Gram-Schmidt are written out entry by entry once, as CasADi expressions
(:func:`null_space_function`), and mapped over the poses by :func:`cdpr.tensions.evaluation.evaluate`
(compiled to C for batches): for matrices this small that is several times cheaper than numpy's
batched LAPACK calls, and one pose costs one call.

A pose is *regular* when the row-equilibrated Gram matrix has every Cholesky pivot above
``rtol`` (about its smallest singular value ratio); elsewhere the outputs are NaN-free but
meaningless and callers treat the pose as singular.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from cdpr.cache import cached
from cdpr.tensions.evaluation import evaluate

__all__ = ["interior_function", "min_norm_null_space", "null_space_function"]


def _dot(x: list, y: list) -> ca.SX:
    acc = x[0] * y[0]
    for a, c in zip(x[1:], y[1:], strict=True):
        acc = acc + a * c
    return acc


def _forward(L: list, B: list) -> list:
    """Solve ``L Y = B`` (L lower triangular, d rows; B d rows of k): Y, d rows of k."""
    Y: list = []
    for i, row in enumerate(B):
        if i:
            Y.append([(row[c] - _dot(L[i][:i], [Y[j][c] for j in range(i)])) / L[i][i]
                      for c in range(len(row))])
        else:
            Y.append([x / L[0][0] for x in row])
    return Y


def _null_space_sx(WF: list, b: list, rtol: ca.SX) -> tuple[list, list, ca.SX]:
    """One pose: ``(t_p (f), basis (f rows of r), regular)`` of ``W_F`` (d rows of f), ``b`` (d)."""
    d, f = len(WF), len(WF[0])
    scale = [ca.sqrt(_dot(row, row)) for row in WF]  # row equilibration
    scale = [ca.if_else(x > 0, x, 1.0) for x in scale]
    A = [[x / scale[i] for x in row] for i, row in enumerate(WF)]
    bb = [b[i] / scale[i] for i in range(d)]
    L = [[ca.SX(0.0)] * d for _ in range(d)]  # Cholesky of G = A A^T (lower)
    regular = ca.SX(1.0)
    for j in range(d):
        piv = _dot(A[j], A[j]) - (_dot(L[j][:j], L[j][:j]) if j else 0.0)
        ok = piv > rtol * rtol
        regular = ca.logic_and(regular, ok)
        L[j][j] = ca.sqrt(ca.if_else(ok, piv, 1.0))
        for i in range(j + 1, d):
            v = _dot(A[i], A[j]) - (_dot(L[i][:j], L[j][:j]) if j else 0.0)
            L[i][j] = v / L[j][j]
    # one forward substitution: B = L^-1 A has orthonormal rows spanning A's rows (B B^T = I),
    # so t_p = A^T G^-1 b = B^T (L^-1 b) and the null-space projector is I - B^T B
    Y = _forward(L, [[bb[i], *A[i]] for i in range(d)])
    B = [row[1:] for row in Y]
    col = [[B[i][k] for i in range(d)] for k in range(f)]  # B's columns
    y0 = [Y[i][0] for i in range(d)]
    tp = [_dot(col[k], y0) for k in range(f)]
    res = [bb[i] - _dot(A[i], tp) for i in range(d)]  # one refinement step
    z = [r[0] for r in _forward(L, [[x] for x in res])]
    tp = [tp[k] + _dot(col[k], z) for k in range(f)]
    diag = [1.0 - _dot(c, c) for c in col]  # the projector's diagonal
    basis: list = []  # pivoted Gram-Schmidt of the projector's columns, formed one at a time
    for _ in range(max(f - d, 0)):
        best, j = diag[0], ca.SX(0.0)
        for q in range(1, f):  # the first largest diagonal entry, as numpy's argmax
            up = diag[q] > best
            best, j = ca.if_else(up, diag[q], best), ca.if_else(up, q, j)
        piv = ca.sqrt(ca.fmax(best, 1e-300))
        bj = [sum(ca.if_else(j == q, B[i][q], 0.0) for q in range(f)) for i in range(d)]
        v = [ca.if_else(j == k, 1.0, 0.0) - _dot(col[k], bj) for k in range(f)]  # P e_j
        for u in basis:  # minus the previous columns' part (P - sum u u^T) e_j
            uj = sum(ca.if_else(j == q, u[q], 0.0) for q in range(f))
            v = [v[k] - u[k] * uj for k in range(f)]
        v = [x / piv for x in v]
        for u in basis:  # re-orthogonalise against the previous columns (rounding)
            c = _dot(u, v)
            v = [v[k] - u[k] * c for k in range(f)]
        nv = ca.sqrt(_dot(v, v))
        v = [x / nv for x in v]
        basis.append(v)
        diag = [diag[k] - v[k] * v[k] for k in range(f)]
    return tp, [[u[k] for u in basis] for k in range(f)], regular


def null_space_function(d: int, f: int) -> ca.Function:
    """:func:`min_norm_null_space` of one pose as a Function (built once per shape).

    Inputs ``W_F`` (d * f, row-major), ``b`` (d), ``rtol`` (1); output ``t_p`` (f), the basis
    (f * r, row-major (f, r), ``r = max(f - d, 0)``), ``regular``.
    """
    def build() -> ca.Function:
        Wv, bv, rtol = ca.SX.sym("WF", d * f), ca.SX.sym("b", d), ca.SX.sym("rtol")
        WF = [[Wv[i * f + k] for k in range(f)] for i in range(d)]
        tp, basis, regular = _null_space_sx(WF, [bv[i] for i in range(d)], rtol)
        out = ca.vertcat(*tp, *[x for row in basis for x in row], regular)
        return ca.Function(f"tension_null_space_{d}_{f}", [Wv, bv, rtol], [out])
    return cached(("tensions.null_space", d, f), build)


def interior_function(f: int, r: int) -> ca.Function:
    r"""The objective's minimiser on the equalities alone and its clearance, as a Function.

    ``t = t_p + N N^T (t_ref - t_p)``: the point of the solution set ``{t_p + N y}`` of ``W_F
    t = b`` (eq. 5) nearest ``t_ref`` (N orthonormal, :func:`null_space_function`), i.e. the
    QP's answer when it keeps every bound; and ``min_j min(t_j - t_{min,j}, t_{max,j} - t_j)``
    [N], >= 0 exactly when it does. Built once per shape; the one copy of the formula,
    evaluated by :func:`cdpr.tensions.qp.distribute` and embedded in the CTC's step.

    Inputs ``t_p`` (f) [N], the basis (f * r, row-major (f, r), as
    :func:`null_space_function` returns it), ``t_ref`` (f) [N], ``t_min`` (f), ``t_max`` (f)
    [N]; output ``t`` (f) [N] followed by the clearance (1) [N] (one output, for
    :func:`cdpr.tensions.evaluation.evaluate_one`).
    """
    def build() -> ca.Function:
        tp, Nv, ref = ca.SX.sym("t_p", f), ca.SX.sym("N", f * r), ca.SX.sym("t_ref", f)
        lo, hi = ca.SX.sym("t_min", f), ca.SX.sym("t_max", f)
        N = ca.reshape(Nv, r, f).T
        t = tp + ca.mtimes(N, ca.mtimes(N.T, ref - tp)) if r else tp
        gap = ca.mmin(ca.vertcat(t - lo, hi - t)) if f else ca.SX(ca.inf)
        return ca.Function(f"tension_interior_{f}_{r}", [tp, Nv, ref, lo, hi],
                           [ca.vertcat(t, gap)])
    return cached(("tensions.interior", f, r), build)


#: poses per block (the working arrays of a block stay in the CPU cache)
BLOCK = 1024


def min_norm_null_space(WF: np.ndarray, b: np.ndarray, rtol: float = 1e-7, *,
                        block: int = BLOCK) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Minimum-norm solutions, null-space bases and regularity of N wrench matrices.

    :func:`null_space_function` mapped over the poses (:func:`cdpr.tensions.evaluation.evaluate`).

    Parameters
    ----------
    WF
        Free cables' wrench matrices (N, d, f), f >= d (with f < d every pose is irregular).
    b
        Right-hand sides (N, d) [N, N m].
    rtol
        Threshold on the Cholesky pivots of the row-equilibrated Gram matrix ``W_F W_F^T``.
    block
        Poses per block (memory locality only; the results do not depend on it).

    Returns
    -------
    t_p : numpy.ndarray
        (N, f) minimum 2-norm solutions of ``W_F t = b`` [N].
    basis : numpy.ndarray
        (N, f, max(f - d, 0)) orthonormal null-space bases (columns).
    regular : numpy.ndarray
        (N,) bool: rank d to ``rtol``.
    """
    n_pose, d, f = WF.shape
    r = max(f - d, 0)
    fn = null_space_function(d, f)
    out = np.empty((n_pose, f + f * r + 1))
    for s in range(0, n_pose, block):
        sl = slice(s, min(s + block, n_pose))
        k = sl.stop - s
        out[sl] = evaluate(fn, WF[sl].reshape(k, d * f), b[sl], np.full((k, 1), float(rtol)))
    return out[:, :f], out[:, f:f + f * r].reshape(n_pose, f, r), out[:, -1] == 1
