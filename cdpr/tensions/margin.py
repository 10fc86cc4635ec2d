r"""Tension feasibility and capacity margin for any number of free redundancies, vectorised.

With ``r = f - d >= 1`` free redundancies (``d`` the rows of ``W``: 6, or fewer in a reduced
motion pattern) the solutions of eq. 5 are ``t_F = t_p + N lambda``
(``N`` an orthonormal null-space basis, :mod:`cdpr.tensions.nullspace`) and the capacity margin
is the linear programme in ``x = (lambda, s)`` (dimension ``r + 1``)

.. math:: \max s \quad\text{s.t.}\quad s - n_j^T\lambda \le t_{p,j} - t_{min,j},\quad
          s + n_j^T\lambda \le t_{max,j} - t_{p,j}\qquad (j \in F)

With two free redundancies (CoGiRo: 8 cables, 6 DoF) the LP is solved exactly in closed form
by :func:`margin_two` (the vertices of its dual: every triple of cables gives one candidate,
the smallest is the margin; the primal point certifies it). Otherwise it is
solved here for all poses at once by a primal active-set method (every pose carries its own
working set of at most ``r + 1`` constraints; numpy over the pose axis). A pose's answer is
accepted only with an optimality certificate: the point satisfies every constraint (to
``1e-9`` relative) and the multipliers of its working set are non-negative with ``C_A^T y = e``
(so ``s`` is the LP optimum by duality). Poses without a certificate within the iteration
budget, and singular poses (rank of ``W_F`` below d), are solved one by one by scipy's HiGHS
LP, the reference formulation; a test checks the two agree on grids of CoGiRo poses.
"""

from __future__ import annotations

import functools
import itertools
from typing import Any

import numpy as np

from cdpr.tensions.nullspace import min_norm_null_space

__all__ = ["capacity_margin", "margin_two"]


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
    if idx.size:
        WF = W[:, :, free]
        b = -w - np.einsum("nij,nj->ni", W[:, :, idx], vals)
        loF, hiF = lo[:, free], hi[:, free]
    else:  # every cable free: no copies
        WF, b, loF, hiF = W, -w, lo, hi
    tp, N, regular = min_norm_null_space(WF, b)
    t = np.empty((n, m))
    if N.shape[2] == 2:  # two free redundancies: exact, by the dual's vertices
        margin, tF, ok = margin_two(tp, N, loF, hiF)
        if idx.size:
            t[:, free] = tF
        else:
            t = tF
        ok &= regular
        rest = np.flatnonzero(~ok & regular)
    else:
        margin, ok = np.empty(n), np.zeros(n, bool)
        rest = np.arange(n)
    if rest.size:  # the batched active set, certified or handed to the per-pose LP below
        tpr, Nr = tp[rest], N[rest]
        C = np.concatenate([np.concatenate([-Nr, np.ones((rest.size, free.size, 1))], axis=2),
                            np.concatenate([Nr, np.ones((rest.size, free.size, 1))], axis=2)],
                           axis=1)
        a = np.concatenate([tpr - loF[rest], hiF[rest] - tpr], axis=1)
        x, ok_r = _active_set(C, a, max_iter)
        ok[rest] = ok_r & regular[rest] & np.all(np.isfinite(x), axis=1)
        margin[rest] = x[:, -1]
        t[rest[:, None], free] = tpr + np.einsum("nfr,nr->nf", Nr, x[:, :-1])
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



#: poses per block of :func:`margin_two` (its (triples, block) arrays stay in the CPU cache)
_BLOCK = 256


@functools.lru_cache(maxsize=16)
def _triples(f: int) -> tuple[np.ndarray, ...]:
    """Pairs (pp, qq) and triples p < q < r of f cables with their pairs' indices pq, qr, pr."""
    pairs = list(itertools.combinations(range(f), 2))
    where = {pq: i for i, pq in enumerate(pairs)}
    tri = list(itertools.combinations(range(f), 3))
    pp = np.array([a for a, _ in pairs], dtype=int)
    qq = np.array([b for _, b in pairs], dtype=int)
    p, q, r = (np.array(v, dtype=int) for v in zip(*tri, strict=True))
    ipq = np.array([where[(a, b)] for a, b, _ in tri], dtype=int)
    iqr = np.array([where[(b, c)] for _, b, c in tri], dtype=int)
    ipr = np.array([where[(a, c)] for a, _, c in tri], dtype=int)
    return pp, qq, p, q, r, ipq, iqr, ipr


def margin_two(tp: np.ndarray, N: np.ndarray, lo: np.ndarray, hi: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""Exact capacity margin with two free redundancies, from the vertices of the dual LP.

    With ``t = t_p + N lambda`` (``lambda`` in R^2, ``n_j`` the rows of N) the margin LP is
    ``max s`` s.t. ``s <= a_j + n_j . lambda`` and ``s <= b_j - n_j . lambda`` (``a_j = t_{p,j}
    - t_{min,j}``, ``b_j = t_{max,j} - t_{p,j}``), i.e. the highest point of the polygon of
    feasible ``lambda`` shrunk uniformly. Its dual, ``min sum_k y_k alpha_k`` over ``y >= 0,
    sum y = 1, sum_k y_k g_k = 0`` (constraint k: ``g = +n_j, alpha = a_j`` or ``g = -n_j,
    alpha = b_j``), has vertices on at most three constraints. Writing ``h_j = (a_j + b_j)/2``
    (half the cable's range), ``e_j = (a_j - b_j)/2`` (its offset from mid-range) and ``D_pq =
    n_p x n_q``, they are

    - one cable's two bounds, value ``h_j``;
    - three cables p < q < r with the signs that make ``0`` a convex combination of ``+-n_p,
      +-n_q, +-n_r`` (weights ``|D_qr|, |D_rp|, |D_pq|``, the barycentric coordinates; a zero
      ``D`` is a pair of parallel bound lines, covered with a zero weight): the lower of the
      two opposite sign patterns is

      .. math:: \frac{|D_{qr}| h_p + |D_{rp}| h_q + |D_{pq}| h_r
                - |D_{qr} e_p + D_{rp} e_q + D_{pq} e_r|}{|D_{qr}| + |D_{rp}| + |D_{pq}|}.

    Each is an upper bound of the margin (weak duality) and the smallest is the margin (strong
    duality; the primal is feasible and bounded since N has rank 2). This is vertex enumeration
    of the feasible polygon done on the dual side: ``C(f, 3) + f`` closed-form candidates, no
    feasibility test of each. The primal ``lambda`` is the intersection of the argmin triple's
    three planes; a pose is *certified* when the tensions there reach the margin (to ``1e-12``
    relative): then the margin is proved optimal from both sides. The others (an optimum along
    a segment of parallel lines, an argmin on one cable's own pair) are left to the caller.

    Parameters
    ----------
    tp
        (n, f) particular solutions [N].
    N
        (n, f, 2) null-space bases (two independent columns; orthonormal is best).
    lo, hi
        (n, f) bounds [N].

    Returns
    -------
    margin : numpy.ndarray
        (n,) [N].
    tensions : numpy.ndarray
        (n, f) at the optimum [N] (meaningful where certified).
    certified : numpy.ndarray
        (n,) bool.
    """
    n, f = tp.shape
    margin, k = np.empty(n), np.empty(n, int)
    for s in range(0, n, _BLOCK):
        sl = slice(s, min(s + _BLOCK, n))
        margin[sl], k[sl] = _candidates(tp[sl], N[sl], lo[sl], hi[sl])
    # the primal point of the argmin triple: sigma_p = +1 pattern, flipped for the other one
    _, _, p, q, r, *_ = _triples(f)
    T = p.size
    kt = np.minimum(k, T - 1)
    cols = np.arange(n)
    jp, jq, jr = p[kt], q[kt], r[kt]
    n0, n1 = N[:, :, 0], N[:, :, 1]
    h, e = 0.5 * (hi - lo), tp - 0.5 * (hi + lo)

    def cross(i: np.ndarray, j: np.ndarray) -> np.ndarray:
        return n0[cols, i] * n1[cols, j] - n1[cols, i] * n0[cols, j]

    Dqr, Drp, Dpq = cross(jq, jr), cross(jr, jp), cross(jp, jq)
    sg = np.where(Dqr >= 0.0, 1.0, -1.0)
    E = sg * (Dqr * e[cols, jp] + Drp * e[cols, jq] + Dpq * e[cols, jr])
    flip = np.where(E > 0.0, -1.0, 1.0)  # the lower of the two patterns: h - |E|
    sp = flip
    sq = flip * sg * np.where(Drp >= 0.0, 1.0, -1.0)
    sr = flip * sg * np.where(Dpq >= 0.0, 1.0, -1.0)

    def plane(j: np.ndarray, sj: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        # s <= alpha + g . lambda with g = sigma n_j, alpha = h_j + sigma e_j (a_j or b_j)
        return sj * n0[cols, j], sj * n1[cols, j], h[cols, j] + sj * e[cols, j]

    (g00, g01, al0), (g10, g11, al1), (g20, g21, al2) = (plane(jp, sp), plane(jq, sq),
                                                         plane(jr, sr))
    m00, m01, c0 = g00 - g10, g01 - g11, al1 - al0
    m10, m11, c1 = g00 - g20, g01 - g21, al2 - al0
    det = m00 * m11 - m01 * m10
    good = (det != 0.0) & (k < T)
    det = np.where(good, det, 1.0)
    lam0 = (c0 * m11 - m01 * c1) / det
    lam1 = (m00 * c1 - c0 * m10) / det
    t = tp + n0 * lam0[:, None] + n1 * lam1[:, None]
    clear = np.minimum(t - lo, hi - t).min(axis=1)
    scale = np.maximum(np.abs(h).max(axis=1) + np.abs(e).max(axis=1), 1.0)
    certified = good & np.isfinite(margin) & (np.abs(clear - margin) <= 1e-12 * scale)
    return margin, t, certified


def _candidates(tp: np.ndarray, N: np.ndarray, lo: np.ndarray, hi: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
    """:func:`margin_two`'s dual candidates on one block: the smallest and its index (n,)."""
    n, f = tp.shape
    pp, qq, p, q, r, ipq, iqr, ipr = _triples(f)
    # (f, n) C-ordered copies: the gathers below run along the first axis
    const = bool(np.all(lo == lo[:1]) and np.all(hi == hi[:1]))  # the same bounds at every pose
    h = np.ascontiguousarray(0.5 * (hi - lo).T)
    e = np.ascontiguousarray((tp - 0.5 * (hi + lo)).T)
    n0, n1 = np.ascontiguousarray(N[:, :, 0].T), np.ascontiguousarray(N[:, :, 1].T)
    D = n0[pp] * n1[qq]
    D -= n1[pp] * n0[qq]  # (pairs, n): n_p x n_q
    aD = np.abs(D)
    wp, wq, wr = aD[iqr], aD[ipr], aD[ipq]
    S = wp + wq
    S += wr
    E = D[iqr] * e[p]  # D_qr e_p + D_rp e_q + D_pq e_r, with D_rp = -D_pr
    E -= D[ipr] * e[q]
    E += D[ipq] * e[r]
    np.abs(E, out=E)
    tiny = S <= 1e-10 * aD.max(axis=0)  # three (nearly) parallel rows: no vertex of their own
    S[tiny] = 1.0
    if const and np.all(h[:, 0] == h[0, 0]):  # one range for every cable: h - |E| / S
        E /= S
        E -= h[0, 0]
        np.negative(E, out=E)
        cand = E
    else:
        hs = h[:, :1] if const else h  # (f, 1) when the bounds do not depend on the pose
        cand = wp * hs[p]
        cand += wq * hs[q]
        cand += wr * hs[r]
        cand -= E
        cand /= S
    cand[tiny] = np.inf
    cand = np.concatenate([cand, h], axis=0)  # (T + f, n): triples, then one cable's pair
    k = np.argmin(cand, axis=0)
    return cand[k, np.arange(n)], k
