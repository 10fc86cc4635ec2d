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
    """Lower factor L (n, n, N) of SPD G (n, n, N) and the regular mask (N,)."""
    n = G.shape[0]
    L = np.zeros_like(G)
    regular = np.ones(G.shape[2], bool)
    for j in range(n):
        d = G[j, j].copy()
        for k in range(j):
            d -= L[j, k] * L[j, k]
        ok = d > rtol * rtol
        regular &= ok
        L[j, j] = np.sqrt(np.where(ok, d, 1.0))
        inv = 1.0 / L[j, j]
        for i in range(j + 1, n):
            v = G[i, j].copy()
            for k in range(j):
                v -= L[i, k] * L[j, k]
            L[i, j] = v * inv
    return L, regular


def _solve(L: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Solve ``L L^T X = B`` for X (n, k, N), L (n, n, N), B (n, k, N)."""
    n = L.shape[0]
    Y = B.copy()
    for i in range(n):
        for j in range(i):
            Y[i] -= L[i, j] * Y[j]
        Y[i] /= L[i, i]
    for i in range(n - 1, -1, -1):
        for j in range(i + 1, n):
            Y[i] -= L[j, i] * Y[j]
        Y[i] /= L[i, i]
    return Y


def min_norm_null_space(WF: np.ndarray, b: np.ndarray, rtol: float = 1e-7
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Minimum-norm solutions, null-space bases and regularity of N wrench matrices.

    Parameters
    ----------
    WF
        Free cables' wrench matrices (N, d, f), f >= d (with f < d every pose is irregular).
    b
        Right-hand sides (N, d) [N, N m].
    rtol
        Threshold on the Cholesky pivots of the row-equilibrated Gram matrix ``W_F W_F^T``.

    Returns
    -------
    t_p : numpy.ndarray
        (N, f) minimum 2-norm solutions of ``W_F t = b`` [N].
    basis : numpy.ndarray
        (N, f, max(f - d, 0)) orthonormal null-space bases (columns).
    regular : numpy.ndarray
        (N,) bool: rank d to ``rtol``.
    """
    n_pose, _, f = WF.shape
    A = np.ascontiguousarray(WF.transpose(1, 2, 0))  # (d, f, N)
    scale = np.sqrt(np.einsum("ikn,ikn->in", A, A))  # row norms (6, N)
    scale = np.where(scale > 0, scale, 1.0)
    A = A / scale[:, None, :]
    bb = np.ascontiguousarray(b.T) / scale  # (6, N)
    G = np.einsum("ikn,jkn->ijn", A, A)
    L, regular = _cholesky(G, rtol)
    # one solve for the particular solution and the projector's columns
    rhs = np.concatenate([bb[:, None, :], A], axis=1)  # (6, 1 + f, N)
    X = _solve(L, rhs)
    tp = np.einsum("ikn,in->kn", A, X[:, 0])  # (f, N)
    res = bb - np.einsum("ikn,kn->in", A, tp)  # one refinement step
    tp = tp + np.einsum("ikn,in->kn", A, _solve(L, res[:, None, :])[:, 0])
    # projector onto the null space, then pivoted Gram-Schmidt of its columns
    P = np.eye(f)[:, :, None] - np.einsum("ikn,ijn->kjn", A, X[:, 1:], optimize=True)
    r = max(f - WF.shape[1], 0)
    basis = np.empty((f, r, n_pose))
    ar = np.arange(n_pose)
    for k in range(r):
        diag = np.einsum("jjn->jn", P)
        j = np.argmax(diag, axis=0)
        piv = np.sqrt(np.maximum(diag[j, ar], 1e-300))
        v = P[:, j, ar] / piv
        if k:  # re-orthogonalise against the previous columns (rounding)
            v = v - np.einsum("jkn,kn->jn", basis[:, :k], np.einsum("jkn,jn->kn", basis[:, :k], v))
        v = v / np.sqrt(np.einsum("jn,jn->n", v, v))
        basis[:, k] = v
        P = P - v[:, None, :] * v[None, :, :]
    return tp.T, basis.transpose(2, 0, 1), regular
