r"""Minimum-norm solution and null space of many small wrench matrices at once (eqs. 2, 5).

For N free-cable wrench matrices ``W_F`` (d x f, f >= d; d = 6 for a spatial robot, fewer in a
reduced motion pattern) and right-hand sides ``b`` this computes
the minimum 2-norm solution ``t_p = W_F^T (W_F W_F^T)^{-1} b`` of ``W_F t = b`` (eq. 2), refined
once against its own residual, and an orthonormal basis of the null space of ``W_F`` (``r = f -
d`` columns), from the normal equations. The d x d Cholesky factorisation and the substitutions
are written out entry by entry with numpy operating along the pose axis: for matrices this small
that is several times cheaper than numpy's batched LAPACK calls (one library call per pose).

A pose is *regular* when the row-equilibrated Gram matrix has every Cholesky pivot above
``rtol`` (about its smallest singular value ratio); elsewhere the outputs are NaN-free but
meaningless and callers treat the pose as singular.
"""

from __future__ import annotations

import numpy as np

__all__ = ["min_norm_null_space"]


def _cholesky(G: np.ndarray, rtol: float) -> tuple[np.ndarray, np.ndarray]:
    """Lower factor L (n, n, N) of SPD G (n, n, N; only its lower triangle is read), regular mask."""
    n = G.shape[0]
    L = np.zeros_like(G)
    regular = np.ones(G.shape[2], bool)
    for j in range(n):
        Lj = L[j, :j]  # (j, N): row j's entries left of the diagonal
        d = G[j, j] - np.einsum("kn,kn->n", Lj, Lj) if j else G[j, j].copy()
        ok = d > rtol * rtol
        regular &= ok
        L[j, j] = np.sqrt(np.where(ok, d, 1.0))
        if j + 1 < n:  # the column below the diagonal, all rows at once
            v = G[j + 1:, j] - np.einsum("ikn,kn->in", L[j + 1:, :j], Lj) if j else G[j + 1:, j]
            L[j + 1:, j] = v / L[j, j]
    return L, regular


def _forward(L: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Solve ``L Y = B`` for Y (n, k, N), L (n, n, N) lower triangular, B (n, k, N)."""
    Y = np.empty_like(B)
    for i in range(L.shape[0]):
        if i:
            Y[i] = (B[i] - np.einsum("jn,jkn->kn", L[i, :i], Y[:i])) / L[i, i]
        else:
            Y[0] = B[0] / L[0, 0]
    return Y


#: poses per block (the working arrays of a block stay in the CPU cache)
BLOCK = 1024


def min_norm_null_space(WF: np.ndarray, b: np.ndarray, rtol: float = 1e-7, *,
                        block: int = BLOCK) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Minimum-norm solutions, null-space bases and regularity of N wrench matrices.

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
    if n_pose > block:
        tp, basis = np.empty((n_pose, f)), np.empty((n_pose, f, max(f - d, 0)))
        regular = np.empty(n_pose, bool)
        for s in range(0, n_pose, block):
            sl = slice(s, min(s + block, n_pose))
            tp[sl], basis[sl], regular[sl] = min_norm_null_space(WF[sl], b[sl], rtol, block=block)
        return tp, basis, regular
    if n_pose == 1:  # as two equal poses: einsum then sums in the same order as in a batch
        tp, basis, regular = min_norm_null_space(np.concatenate([WF, WF]),
                                                 np.concatenate([b, b]), rtol, block=block)
        return tp[:1], basis[:1], regular[:1]
    A = np.ascontiguousarray(WF.transpose(1, 2, 0))  # (d, f, N)
    scale = np.sqrt(np.einsum("ikn,ikn->in", A, A))  # row norms (d, N)
    scale = np.where(scale > 0, scale, 1.0)
    A = A / scale[:, None, :]
    bb = np.ascontiguousarray(b.T) / scale  # (d, N)
    G = np.empty((d, d, n_pose))  # lower triangle only (all _cholesky reads)
    for i in range(d):
        G[i, :i + 1] = np.einsum("kn,ikn->in", A[i], A[:i + 1])
    L, regular = _cholesky(G, rtol)
    # one forward substitution: B = L^-1 A has orthonormal rows spanning A's rows (B B^T = I),
    # so t_p = A^T G^-1 b = B^T (L^-1 b) and the null-space projector is I - B^T B
    Y = _forward(L, np.concatenate([bb[:, None, :], A], axis=1))  # (d, 1 + f, N)
    B = Y[:, 1:]
    tp = _times_t(B, Y[:, 0])  # (f, N)
    res = bb - np.einsum("ikn,kn->in", A, tp)  # one refinement step
    tp += _times_t(B, _forward(L, res[:, None, :])[:, 0])
    diag = 1.0 - np.einsum("ikn,ikn->kn", B, B)  # (f, N): the projector's diagonal
    r = max(f - d, 0)
    basis = np.empty((f, r, n_pose))
    ar = np.arange(n_pose)
    for k in range(r):  # pivoted Gram-Schmidt of the projector's columns, formed one at a time
        j = np.argmax(diag, axis=0)
        piv = np.sqrt(np.maximum(diag[j, ar], 1e-300))
        v = -_times_t(B, B[:, j, ar])  # P e_j = e_j - B^T B e_j
        v[j, ar] += 1.0
        for q in range(k):  # minus the previous columns' part (P - sum v_q v_q^T) e_j
            v -= basis[:, q] * basis[j, q, ar]
        v /= piv
        for q in range(k):  # re-orthogonalise against the previous columns (rounding)
            v -= basis[:, q] * np.einsum("kn,kn->n", basis[:, q], v)
        v /= np.sqrt(np.einsum("kn,kn->n", v, v))
        basis[:, k] = v
        diag = diag - v * v
    return tp.T, basis.transpose(2, 0, 1), regular


def _times_t(A: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``A^T x`` for A (d, f, N), x (d, N): (f, N)."""
    return np.einsum("ikn,in->kn", A, x)
