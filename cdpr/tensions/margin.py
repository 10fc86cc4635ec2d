r"""Tension feasibility and capacity margin for any number of free redundancies, vectorised.

With ``r = f - d >= 1`` free redundancies (``d`` the rows of ``W``: 6, or fewer in a reduced
motion pattern) the solutions of eq. 5 are ``t_F = t_p + N lambda``
(``N`` an orthonormal null-space basis, :mod:`cdpr.tensions.nullspace`) and the capacity margin
is the linear programme in ``x = (lambda, s)`` (dimension ``r + 1``)

.. math:: \max s \quad\text{s.t.}\quad s - n_j^T\lambda \le t_{p,j} - t_{min,j},\quad
          s + n_j^T\lambda \le t_{max,j} - t_{p,j}\qquad (j \in F)

solved here for all poses at once by a primal active-set method (every pose carries its own
working set of at most ``r + 1`` constraints; numpy over the pose axis). A pose's answer is
accepted only with an optimality certificate: the point satisfies every constraint (to
``1e-9`` relative) and the multipliers of its working set are non-negative with ``C_A^T y = e``
(so ``s`` is the LP optimum by duality). Poses without a certificate within the iteration
budget, and singular poses (rank of ``W_F`` below d), are solved one by one by scipy's HiGHS
LP, the reference formulation; a test checks the two agree on grids of CoGiRo poses.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from cdpr.tensions.nullspace import min_norm_null_space

__all__ = ["capacity_margin"]


def _active_set(C: np.ndarray, a: np.ndarray, max_iter: int) -> tuple[np.ndarray, np.ndarray]:
    """Batched primal active-set LP ``max x_d s.t. C x <= a``: (x (n, d), certified (n,))."""
    n, _, d = C.shape
    ar = np.arange(n)
    x = np.zeros((n, d))
    j0 = np.argmin(a, axis=1)
    x[:, -1] = a[ar, j0]  # lambda = 0, s at its largest value there: feasible, one active row
    slots = np.full((n, d), -1)
    slots[:, 0] = j0
    done = np.zeros(n, bool)
    e = np.zeros(d)
    e[-1] = 1.0
    eye = np.eye(d)
    scale = np.maximum(np.abs(a).max(axis=1), 1.0)
    for _ in range(max_iter):
        live = np.flatnonzero(~done)
        if live.size == 0:
            break
        S = slots[live]
        used = S >= 0
        CA = np.where(used[..., None], C[live[:, None], np.maximum(S, 0)], 0.0)  # (l, d, d)
        M = CA @ CA.transpose(0, 2, 1) + eye * (~used)[:, None, :]
        y = np.linalg.solve(M, used.astype(float)[..., None])[..., 0]  # C_A e = 1 on used rows
        p = e - np.einsum("lkd,lk->ld", CA, y)
        moving = np.abs(p).max(axis=1) > 1e-12
        # stationary: optimal when every multiplier is >= 0, else drop the most negative one
        stat = ~moving
        ymin = np.where(used, y, np.inf)
        k_drop = np.argmin(ymin, axis=1)
        optimal = stat & (ymin[np.arange(live.size), k_drop] >= -1e-12)
        drop = stat & ~optimal
        lv = live[drop]
        slots[lv, k_drop[drop]] = -1
        done[live[optimal]] = True
        # moving: ratio test along p, add the blocking row in a free slot
        mv = np.flatnonzero(moving)
        if mv.size:
            rows = live[mv]
            Cp = np.einsum("lmd,ld->lm", C[rows], p[mv])
            slack = a[rows] - np.einsum("lmd,ld->lm", C[rows], x[rows])
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = np.where(Cp > 1e-12, np.maximum(slack, 0.0) / Cp, np.inf)
            inactive = np.ones_like(ratio, bool)
            Sm = slots[rows]
            for k in range(d):
                inactive[np.arange(rows.size), np.maximum(Sm[:, k], 0)] &= Sm[:, k] < 0
            ratio = np.where(inactive, ratio, np.inf)
            jb = np.argmin(ratio, axis=1)
            step = ratio[np.arange(rows.size), jb]
            bounded = np.isfinite(step)
            x[rows[bounded]] += step[bounded, None] * p[mv][bounded]
            free_slot = np.argmax(Sm < 0, axis=1)
            slots[rows[bounded], free_slot[bounded]] = jb[bounded]
    # certificate: primal feasible and a finished, non-negative multiplier set
    viol = (np.einsum("nmd,nd->nm", C, x) - a).max(axis=1)
    certified = done & (viol <= 1e-9 * scale)
    return x, certified


def _lp_margin(WF: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray
               ) -> tuple[float, np.ndarray | None, bool]:
    """One pose by HiGHS: (margin [N], t_F at the optimum, singular = equalities infeasible)."""
    from scipy.optimize import linprog

    nf = WF.shape[1]
    c = np.zeros(nf + 1)
    c[-1] = -1.0
    eye = np.eye(nf)
    A_ub = np.block([[-eye, np.ones((nf, 1))], [eye, np.ones((nf, 1))]])
    res = linprog(c, A_ub=A_ub, b_ub=np.concatenate([-lo, hi]),
                  A_eq=np.hstack([WF, np.zeros((WF.shape[0], 1))]), b_eq=b,
                  bounds=[(None, None)] * (nf + 1), method="highs")
    if res.status == 0:
        return float(res.x[-1]), res.x[:nf], False
    return float("nan"), None, res.status == 2


def capacity_margin(W: np.ndarray, w: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                    fixed_idx: Any = (), fixed_values: Any = None, *, max_iter: int = 60
                    ) -> dict[str, np.ndarray]:
    r"""Capacity margin and the tensions achieving it at N poses, any number of redundancies.

    .. math:: \text{margin} = \max_{t:\ W t + w = 0,\ t_K = \tau^*_K}\ \min_j
              \min(t_j - t_{min,j},\ t_{max,j} - t_j)

    over every cable (fixed ones included); negative: minus the least worst violation.

    Parameters
    ----------
    W
        Wrench matrices (N, d, m), already checked (finite); d = 6, or fewer in a reduced
        motion pattern.
    w
        External wrenches (N, d) [N, N m].
    lo, hi
        Bounds (N, m) [N].
    fixed_idx, fixed_values
        Fixed cables (k,) and their tensions (N, k) [N].
    max_iter
        Active-set iterations before a pose is handed to the per-pose LP.

    Returns
    -------
    dict
        ``margin`` (N,) [N] (NaN where singular), ``tensions`` (N, m) [N] at the optimum (NaN
        where singular), ``singular`` (N,) bool (the equalities have no solution), ``failed``
        (N,) bool (the LP fallback failed), ``fallback`` (N,) bool (solved by the per-pose LP).
    """
    n, _, m = W.shape
    idx = np.asarray(fixed_idx, dtype=int).reshape(-1)
    free = np.setdiff1d(np.arange(m), idx)
    vals = np.zeros((n, 0)) if fixed_values is None else np.asarray(fixed_values, float)
    WF = W[:, :, free]
    b = -w - (np.einsum("nij,nj->ni", W[:, :, idx], vals) if idx.size else 0.0)
    loF, hiF = lo[:, free], hi[:, free]
    tp, N, regular = min_norm_null_space(WF, b)
    # constraints C x <= a with x = (lambda, s)
    C = np.concatenate([np.concatenate([-N, np.ones((n, free.size, 1))], axis=2),
                        np.concatenate([N, np.ones((n, free.size, 1))], axis=2)], axis=1)
    a = np.concatenate([tp - loF, hiF - tp], axis=1)
    x, ok = _active_set(C, a, max_iter)
    ok &= regular & np.all(np.isfinite(x), axis=1)
    margin = x[:, -1].copy()
    t = np.empty((n, m))
    t[:, free] = tp + np.einsum("nfr,nr->nf", N, x[:, :-1])
    t[:, idx] = vals
    singular = np.zeros(n, bool)
    failed = np.zeros(n, bool)
    fallback = ~ok
    for i in np.flatnonzero(fallback):
        mg, tF, sing = _lp_margin(WF[i], b[i], loF[i], hiF[i])
        margin[i], singular[i], failed[i] = mg, sing, not sing and tF is None
        t[i, free] = np.nan if tF is None else tF
    if idx.size:
        fmin = np.minimum(vals - lo[:, idx], hi[:, idx] - vals).min(axis=1)
        margin = np.minimum(margin, fmin)
    return {"margin": margin, "tensions": t, "singular": singular, "failed": failed,
            "fallback": fallback}
