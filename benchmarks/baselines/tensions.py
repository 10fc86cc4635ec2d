r"""Baseline (b): the tension distribution with one free redundancy, in closed form.

Written from docs/model.md section 2.3 (no cdpr import). The fixed tensions ``K`` (the spring
branches, ``t_K = tau*``) are eliminated: ``W_F t_F = b``, ``b = -(w + W_K tau*)``. With one free
redundancy (``W_F`` of shape 6 x 7, rank 6) the solutions are the line
``t(lambda) = t_p + lambda n``: ``t_p = W_F^T (W_F W_F^T)^{-1} b`` (minimum norm) and ``n`` the
unit null direction (a column of the projector ``I - W_F^T (W_F W_F^T)^{-1} W_F``, signed so that
``sum(n) >= 0``). The bounds ``tmin <= t_p + lambda n <= tmax`` give the feasible segment
``[lambda_min, lambda_max]``; the minimum-norm tensions on it are ``lambda = clip(0, lambda_min,
lambda_max)`` (``t_p`` is orthogonal to ``n``), or, with a reference ``t_ref``,
``clip(n . (t_ref - t_p), ...)``. The capacity margin is the largest uniform clearance
``max_lambda min_i min(t_i - tmin_i, tmax_i - t_i)`` of the free cables, exact from the lines'
pairwise intersections (one increasing and one decreasing clearance line; the dual of the 1-D LP
has two active lines). Both a numpy function vectorised over poses and a compiled CasADi Function
called once per pose.
"""

from __future__ import annotations

import time
from typing import Any

import casadi as ca
import numpy as np

from baselines.common import compile_function


def eliminate(W: np.ndarray, w: np.ndarray, fixed: np.ndarray, tau: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Free cables' ``W_F`` (N, 6, f), right-hand side ``b`` (N, 6) and the free indices (f,)."""
    m = W.shape[-1]
    free = np.array([j for j in range(m) if j not in set(np.atleast_1d(fixed).tolist())])
    WK = W[..., np.atleast_1d(fixed)]
    b = -(w + np.einsum("nik,nk->ni", WK, np.atleast_2d(tau).reshape(len(W), -1)))
    return W[..., free], b, free


def segment_numpy(W: np.ndarray, w: np.ndarray, tmin: np.ndarray, tmax: np.ndarray,
                  fixed: Any, tau: np.ndarray, reference: np.ndarray | None = None,
                  tol: float = 1e-7) -> dict[str, np.ndarray]:
    """The closed form for N poses at once.

    Parameters
    ----------
    W, w
        Wrench matrices (N, 6, m) and external wrenches (N, 6) [N, N m] (``W t + w = 0``).
    tmin, tmax
        Bounds of the free cables (f,) or (N, f) [N].
    fixed, tau
        Indices of the fixed tensions and their values (N, k) [N].
    reference
        Reference tensions of the free cables (f,) or (N, f) [N]; None: minimum norm.

    Returns
    -------
    dict
        ``t`` (N, f) tensions of the free cables on the segment, ``lambda_min``,
        ``lambda_max``, ``margin`` (N,) [N], ``feasible`` (N,) bool (regular pose and
        ``margin >= -tol``), ``particular`` and ``direction`` (N, f).
    """
    WF, b, _ = eliminate(W, w, fixed, tau)
    N, _, f = WF.shape
    G = WF @ WF.transpose(0, 2, 1)
    Y = np.linalg.solve(G, np.concatenate([b[..., None], WF], axis=2))
    tp = np.einsum("nif,ni->nf", WF, Y[..., 0])
    P = np.eye(f) - WF.transpose(0, 2, 1) @ Y[..., 1:]
    j = np.argmax(np.einsum("nii->ni", P), axis=1)
    n = P[np.arange(N), :, j]
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    n *= np.where(n.sum(axis=1, keepdims=True) < 0, -1.0, 1.0)
    lo, hi = np.broadcast_to(tmin, (N, f)), np.broadcast_to(tmax, (N, f))
    with np.errstate(divide="ignore", invalid="ignore"):
        a, c = (lo - tp) / n, (hi - tp) / n
    lam_min = np.max(np.where(n > 0, a, c), axis=1)
    lam_max = np.min(np.where(n > 0, c, a), axis=1)
    target = 0.0 if reference is None else np.einsum("nf,nf->n", np.broadcast_to(reference, (N, f))
                                                     - tp, n)
    lam = np.clip(target, lam_min, np.maximum(lam_min, lam_max))
    margin = _margin(np.concatenate([tp - lo, hi - tp], 1), np.concatenate([n, -n], 1))
    # rank 6: the Gram matrix's determinant against its scale (cheaper than an SVD per pose)
    regular = np.linalg.det(G) > 1e-12 * (np.einsum("nii->n", G) / 6) ** 6
    return {"t": tp + lam[:, None] * n, "lambda_min": lam_min, "lambda_max": lam_max,
            "margin": np.where(regular, margin, np.nan), "feasible": regular & (margin >= -tol),
            "particular": tp, "direction": n}


def _margin(a: np.ndarray, s: np.ndarray) -> np.ndarray:
    """``max_lambda min_j (a_j + s_j lambda)`` (N,) of N sets of lines (N, L), exact."""
    up, down = s[:, :, None] > 0, s[:, None, :] < 0
    with np.errstate(divide="ignore", invalid="ignore"):
        meet = (a[:, :, None] * -s[:, None, :] + a[:, None, :] * s[:, :, None]) / (
            s[:, :, None] - s[:, None, :])
    meet = np.where(up & down, meet, np.inf).min(axis=(1, 2))
    flat = np.where(s == 0, a, np.inf).min(axis=1)
    return np.minimum(meet, flat)


def segment_sx(W: Any, w: Any, tau: Any, lo: Any, hi: Any, fixed: Any) -> tuple[Any, ...]:
    """CasADi expressions ``(t (f), lambda_min, lambda_max, margin)`` of one pose (eq. 5).

    ``W`` (6, m), ``w`` (6), ``tau`` (k) the fixed tensions of the columns ``fixed``, ``lo``,
    ``hi`` (f) the free cables' bounds; minimum-norm tensions on the segment.
    """
    fixed = [int(j) for j in np.atleast_1d(fixed)]
    free = [j for j in range(W.shape[1]) if j not in fixed]
    f = len(free)
    WF, b = W[:, free], -(w + W[:, fixed] @ tau)
    G = WF @ WF.T
    tp = WF.T @ ca.solve(G, b)
    P = ca.SX.eye(f) - WF.T @ ca.solve(G, WF)
    n, best = P[:, 0], P[0, 0]
    for j in range(1, f):
        n = ca.if_else(P[j, j] > best, P[:, j], n)
        best = ca.fmax(best, P[j, j])
    n = n / ca.norm_2(n)
    n = ca.if_else(ca.sum1(n) < 0, -n, n)
    a, c = (lo - tp) / n, (hi - tp) / n
    lam_min = ca.mmax(ca.if_else(n > 0, a, c))
    lam_max = ca.mmin(ca.if_else(n > 0, c, a))
    lam = ca.fmin(ca.fmax(0, lam_min), ca.fmax(lam_min, lam_max))
    A, S = ca.vertcat(tp - lo, hi - tp), ca.vertcat(n, -n)
    margin = ca.inf
    for i in range(2 * f):
        for k in range(2 * f):
            meet = (A[i] * -S[k] + A[k] * S[i]) / (S[i] - S[k])
            margin = ca.fmin(margin, ca.if_else(ca.logic_and(S[i] > 0, S[k] < 0), meet, ca.inf))
    return tp + lam * n, lam_min, lam_max, margin


def segment_function(m: int, fixed: Any, compiled: bool = True) -> ca.Function:
    """``(W (6, m), w (6), tau (k), tmin (f), tmax (f)) -> (t (f), lambda_min, lambda_max, margin)``.

    The elimination of the fixed columns ``fixed`` is part of the Function (eq. 5).
    """
    k = len(np.atleast_1d(fixed))
    W, w, tau = ca.SX.sym("W", 6, m), ca.SX.sym("w", 6), ca.SX.sym("tau", k)
    lo, hi = ca.SX.sym("tmin", m - k), ca.SX.sym("tmax", m - k)
    fn = ca.Function("baseline_segment", [W, w, tau, lo, hi], list(segment_sx(W, w, tau, lo, hi, fixed)))
    return compile_function(fn) if compiled else fn



def segment_compiled(W: np.ndarray, w: np.ndarray, tmin: np.ndarray, tmax: np.ndarray,
                     fixed: Any, tau: np.ndarray, tol: float = 1e-7,
                     compiled: bool = True) -> dict[str, Any]:
    """:func:`segment_numpy`'s answers (minimum norm) from the compiled Function, one call per pose.

    The loop times one buffered call per pose, inputs copied in as a user would (``W``, ``w``
    and ``tau`` of the pose). Returns the answers plus ``seconds`` and ``per_pose``.
    """
    N, _, m = W.shape
    fixed = np.atleast_1d(fixed)
    f = m - len(fixed)
    fn = segment_function(m, fixed, compiled)
    lo, hi = np.broadcast_to(tmin, (N, f)), np.broadcast_to(tmax, (N, f))
    tau = np.asarray(tau, float).reshape(N, -1)
    Wc = np.ascontiguousarray(W.transpose(0, 2, 1))  # column-major (6, m) per pose
    ins = [np.zeros(6 * m), np.zeros(6), np.zeros(len(fixed)), np.zeros(f), np.zeros(f)]
    outs = [np.zeros(f), np.zeros(1), np.zeros(1), np.zeros(1)]
    buf, trigger = fn.buffer()
    for k, arr in enumerate(ins):
        buf.set_arg(k, memoryview(arr))
    for k, arr in enumerate(outs):
        buf.set_res(k, memoryview(arr))
    T, L = np.empty((N, f)), np.empty((N, 3))
    t0 = time.perf_counter()
    for i in range(N):
        ins[0][:] = Wc[i].ravel()
        ins[1][:] = w[i]
        ins[2][:] = tau[i]
        ins[3][:] = lo[i]
        ins[4][:] = hi[i]
        trigger()
        T[i] = outs[0]
        L[i] = outs[1][0], outs[2][0], outs[3][0]
    seconds = time.perf_counter() - t0
    return {"t": T, "lambda_min": L[:, 0], "lambda_max": L[:, 1], "margin": L[:, 2],
            "feasible": L[:, 2] >= -tol, "seconds": seconds, "per_pose": seconds / N}


def segment_numpy_timed(*args: Any, **kwargs: Any) -> dict[str, Any]:
    """:func:`segment_numpy` with its wall time (``seconds``, ``per_pose``)."""
    t0 = time.perf_counter()
    out = segment_numpy(*args, **kwargs)
    out["seconds"] = time.perf_counter() - t0
    out["per_pose"] = out["seconds"] / len(args[0])
    return out
