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

from typing import Any

import numpy as np

from cdpr.cache import cached
from cdpr.tensions.inputs import DEFAULT_TOL
from cdpr.tensions.problem import Eliminated, clearance, deficient, eliminate, free_solutions, lp_margin
from cdpr.tensions.segment import line_margins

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


def capacity_margin(W: np.ndarray, w: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                    fixed_idx: Any = (), fixed_values: Any = None, *, max_iter: int = 60,
                    tol: float = DEFAULT_TOL) -> dict[str, np.ndarray]:
    r"""Capacity margin and the tensions achieving it at N poses, any number of redundancies.

    .. math:: \text{margin} = \max_{t:\ W t + w = 0,\ t_K = \tau^*_K}\ \min_{j \in F}
              \min(t_j - t_{min,j},\ t_{max,j} - t_j)

    over the free cables F (docs/model.md: a fixed tension's clearance to its own bounds is not
    part of the margin; see ``fixed_clearance``); negative: minus the least worst violation.
    The problem is divided by its force scale (:func:`cdpr.tensions.problem.force_scale`) and the
    answers multiplied back, so that they scale exactly with the problem. With no free
    redundancy the unique solution's clearance; with one the exact line margin of
    :func:`cdpr.tensions.segment.line_margins` (the segment's own Function); with two
    :func:`margin_two`; beyond, the batched active set; a pose without a certificate by scipy's
    HiGHS, and a pose whose free cables' wrench matrix has rank below d by
    :func:`cdpr.tensions.problem.deficient`.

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
    tol
        Relative tolerance of the span test (a least-squares residual above ``tol`` times the
        force scale: the wrench is outside the span of the cables).

    Returns
    -------
    dict
        ``margin`` (N,) [N] (NaN where singular), ``tensions`` (N, m) [N] at the optimum (the
        least-squares compromise where singular), ``singular`` (N,) bool (the wrench is outside
        the span of the cables: the equalities have no solution), ``failed`` (N,) bool (the LP
        fallback failed), ``fallback`` (N,) bool (solved by the per-pose LP), ``basis`` (N, f, r)
        the free cables' orthonormal null-space bases (f = m - k free cables in index order,
        r = f - d; zero where rank deficient), ``fixed_clearance`` (N,) [N] the fixed tensions'
        smallest clearance to their bounds (inf when none), ``scale`` (N,) the force scale [N],
        ``regular`` (N,) bool (the free cables' wrench matrix has rank d). Every array is the
        answer's own: none views the caller's (which may be changed after the call).
    """
    n = W.shape[0]
    idx = np.asarray(fixed_idx, dtype=int).reshape(-1)
    vals = np.zeros((n, 0)) if fixed_values is None else np.asarray(fixed_values, float)
    E = eliminate(W, w, lo, hi, idx, vals)
    return margin_of(E, unit_solutions(E), max_iter=max_iter, tol=tol)


def unit_solutions(E: Eliminated) -> tuple[np.ndarray, ...]:
    """The eliminated problems ``E`` at unit force scale and their free solutions (eq. 2).

    ``(b, loF, hiF, t_p, N, regular, margin, t_F)``: right-hand sides and bounds divided by the
    force scale, the minimum-norm solutions, null-space bases and regularity; ``margin`` and
    ``t_F`` the exact line margin and its tensions with one free redundancy (the line Function
    of :func:`cdpr.tensions.segment.line_margins`), else None and a copy of ``t_p``. The first
    step of :func:`capacity_margin`, which :func:`margin_of` completes (it fills ``t_F``).
    """
    sc = E.scale[:, None]
    b, loF, hiF = E.b / sc, E.loF / sc, E.hiF / sc  # the problem at unit scale
    d, f = E.WF.shape[1:]
    if f == d + 1:  # the exact line margin: the line Function (cdpr.tensions.line) on each pose
        tp, N, regular, margin, tF = line_margins(E.WF, b, loF, hiF)
        return b, loF, hiF, tp, N, regular, margin, tF
    tp, N, regular = free_solutions(E.WF, b)
    return b, loF, hiF, tp, N, regular, None, tp.copy()


def margin_of(E: Eliminated, sol: tuple[np.ndarray, ...], *, max_iter: int = 60,
              tol: float = DEFAULT_TOL) -> dict[str, np.ndarray]:
    """:func:`capacity_margin` of the eliminated problems ``E`` and their :func:`unit_solutions`."""
    b, loF, hiF, tp, N, regular, margin, tF = sol
    n = tp.shape[0]
    r = 1 if margin is not None else N.shape[2]
    ok = regular.copy()
    if r == 0:  # the unique solution
        margin = clearance(tp, loF, hiF)
    elif r == 2:  # exact, by the dual's vertices; the uncertified to the active set
        margin, tF, ok = margin_two(tp, N, loF, hiF)
        ok &= regular
    elif r > 2:
        margin, ok = np.empty(n), np.zeros(n, bool)
    rest = np.flatnonzero(~ok & regular) if r >= 2 else np.zeros(0, int)
    if rest.size:  # the batched active set, certified or handed to the per-pose LP below
        tpr, Nr = tp[rest], N[rest]
        ones = np.ones((rest.size, tp.shape[1], 1))
        C = np.concatenate([np.concatenate([-Nr, ones], axis=2),
                            np.concatenate([Nr, ones], axis=2)], axis=1)
        a = np.concatenate([tpr - loF[rest], hiF[rest] - tpr], axis=1)
        x, ok_r = _active_set(C, a, max_iter)
        ok[rest] = ok_r & np.all(np.isfinite(x), axis=1)
        margin[rest] = x[:, -1]
        tF[rest] = tpr + np.einsum("nfr,nr->nf", Nr, x[:, :-1])
    singular = np.zeros(n, bool)
    failed = np.zeros(n, bool)
    fallback = ~ok
    for i in np.flatnonzero(fallback):
        if regular[i]:
            mg, t_i = lp_margin(E.WF[i], b[i], loF[i], hiF[i])
            failed[i] = t_i is None
        else:
            singular[i], mg, t_i, _ = deficient(E.WF[i], b[i], loF[i], hiF[i], tol, 1.0)
        margin[i] = mg
        tF[i] = np.nan if t_i is None else t_i
    t = E.embed(tF * E.scale[:, None])
    margin = margin * E.scale
    if r and (~regular).any():
        N = np.where(regular[:, None, None], N, 0.0)
    return {"margin": margin, "tensions": t, "singular": singular, "failed": failed,
            "fallback": fallback, "basis": N, "fixed_clearance": E.fixed_clearance,
            "scale": E.scale, "regular": regular}


#: poses per block of :func:`margin_two` (its (triples, block) arrays stay in the CPU cache)
_BLOCK = 1024


def _triples(f: int) -> tuple[np.ndarray, ...]:
    """Pairs and triples of f cables (:func:`_build_triples`, built once per f by :mod:`cdpr.cache`)."""
    return cached(("tensions.triples", f), lambda: _build_triples(f))


def _build_triples(f: int) -> tuple[np.ndarray, ...]:
    """Pairs and triples of f cables in colexicographic order (by largest index, then the rest).

    Pair ``(p, q)``, p < q, has index ``q (q - 1) / 2 + p``: the pairs below r are the first
    ``r (r - 1) / 2`` and the pairs ``(p, r)`` the next r. Triple ``(p, q, r)`` has index
    ``r (r - 1) (r - 2) / 6`` plus its pair ``(p, q)``'s index. Returns ``pp, qq`` (pairs') and
    ``p, q, r`` (triples') cable indices.
    """
    pairs = [(a, b) for b in range(f) for a in range(b)]
    tri = [(a, b, c) for c in range(f) for b in range(c) for a in range(b)]
    pp = np.array([a for a, _ in pairs], dtype=int)
    qq = np.array([b for _, b in pairs], dtype=int)
    if not tri:
        return pp, qq, *(np.zeros(0, int),) * 3
    p, q, r = (np.array(v, dtype=int) for v in zip(*tri, strict=True))
    return pp, qq, p, q, r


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
    # (f, n) C-ordered rows: every operation below runs along the pose axis
    h = np.ascontiguousarray(0.5 * (hi - lo).T)
    e = np.ascontiguousarray((tp - 0.5 * (hi + lo)).T)
    n0, n1 = np.ascontiguousarray(N[:, :, 0].T), np.ascontiguousarray(N[:, :, 1].T)
    uniform = bool(np.all(h == h[:1, :1]))  # one range for every cable and pose (CoGiRo)
    margin, k = np.empty(n), np.empty(n, int)
    for s in range(0, n, _BLOCK):
        sl = slice(s, min(s + _BLOCK, n))
        margin[sl], k[sl] = _candidates(h[:, sl], e[:, sl], n0[:, sl], n1[:, sl], uniform)
    # the primal point of the argmin triple: sigma_p = +1 pattern, flipped for the other one
    _, _, p, q, r = _triples(f)
    T = p.size
    kt = np.minimum(k, max(T - 1, 0))
    cols = np.arange(n)
    J = np.stack([p[kt], q[kt], r[kt]]) if T else np.zeros((3, n), int)  # (3, n)
    g0, g1, ge, gh = n0[J, cols], n1[J, cols], e[J, cols], h[J, cols]  # (3, n) each
    Dqr = g0[1] * g1[2] - g1[1] * g0[2]
    Drp = g0[2] * g1[0] - g1[2] * g0[0]
    Dpq = g0[0] * g1[1] - g1[0] * g0[1]
    sg = np.where(Dqr >= 0.0, 1.0, -1.0)
    E = sg * (Dqr * ge[0] + Drp * ge[1] + Dpq * ge[2])
    flip = np.where(E > 0.0, -1.0, 1.0)  # the lower of the two patterns: h - |E|
    sj = np.stack([flip, flip * sg * np.where(Drp >= 0.0, 1.0, -1.0),
                   flip * sg * np.where(Dpq >= 0.0, 1.0, -1.0)])
    # s <= alpha + g . lambda with g = sigma n_j, alpha = h_j + sigma e_j (a_j or b_j)
    G0, G1, AL = sj * g0, sj * g1, gh + sj * ge
    m00, m01, c0 = G0[0] - G0[1], G1[0] - G1[1], AL[1] - AL[0]
    m10, m11, c1 = G0[0] - G0[2], G1[0] - G1[2], AL[2] - AL[0]
    det = m00 * m11 - m01 * m10
    good = (det != 0.0) & (k < T)
    det = np.where(good, det, 1.0)
    lam0 = (c0 * m11 - m01 * c1) / det
    lam1 = (m00 * c1 - c0 * m10) / det
    t = tp + N[:, :, 0] * lam0[:, None]
    t += N[:, :, 1] * lam1[:, None]
    clear = clearance(t, lo, hi)
    scale = np.maximum(np.abs(h).max(axis=0) + np.abs(e).max(axis=0), 1.0)
    certified = good & np.isfinite(margin) & (np.abs(clear - margin) <= 1e-12 * scale)
    return margin, t, certified


def _candidates(h: np.ndarray, e: np.ndarray, n0: np.ndarray, n1: np.ndarray, uniform: bool
                ) -> tuple[np.ndarray, np.ndarray]:
    """:func:`margin_two`'s dual candidates on one block of (f, n) rows: the smallest, its index.

    Index ``k < T`` (the number of triples) is triple k of :func:`_triples`; ``T + j``: cable
    j's own pair of bounds. Triple (p, q, r)'s sum ``E = D_qr e_p + D_rp e_q + D_pq e_r`` is the
    determinant of the rows ``x_j = (n_j, e_j)``, expanded along ``x_r``: ``x_r . (x_p x x_q)``,
    so each pair's cross product is formed once and the triples of one r are one slice of the
    pairs below r (no gathers of their rows).
    """
    f, n = h.shape
    pp, qq, *_ = _triples(f)
    P = pp.size
    # the pairs' cross products x_p x x_q = (c0, c1, D), filled one q (a slice of p < q) at a time
    D, c0, c1 = np.empty((P, n)), np.empty((P, n)), np.empty((P, n))
    for b in range(1, f):
        s = slice(b * (b - 1) // 2, b * (b + 1) // 2)
        np.multiply(n0[:b], n1[b], out=D[s])
        D[s] -= n1[:b] * n0[b]
        np.multiply(n1[:b], e[b], out=c0[s])
        c0[s] -= e[:b] * n1[b]
        np.multiply(e[:b], n0[b], out=c1[s])
        c1[s] -= n0[:b] * e[b]
    aD = np.abs(D)
    floor = 1e-10 * aD.max(axis=0)  # below: three (nearly) parallel rows, no vertex of their own
    T = f * (f - 1) * (f - 2) // 6
    cand = np.empty((T + f, n))
    for c in range(2, f):
        k = c * (c - 1) // 2  # the triples (p, q, c): the pairs below c
        out = cand[c * (c - 1) * (c - 2) // 6: c * (c - 1) * (c - 2) // 6 + k]
        np.multiply(c0[:k], n0[c], out=out)
        out += c1[:k] * n1[c]
        out += D[:k] * e[c]
        np.abs(out, out=out)  # |E|
        ac = aD[k: k + c]  # |D_pc|, p < c
        S = aD[:k] + ac[pp[:k]]
        S += ac[qq[:k]]  # |D_pq| + |D_pc| + |D_qc|
        if uniform:  # one range h for every cable: the largest |E| / S gives h - |E| / S
            with np.errstate(divide="ignore", invalid="ignore"):
                out /= S  # tiny S: checked on the largest only, below
        else:
            tiny = S <= floor
            hc = h[:c]
            out -= ac[qq[:k]] * hc[pp[:k]]  # minus |D_qc| h_p + |D_pc| h_q + |D_pq| h_c
            out -= ac[pp[:k]] * hc[qq[:k]]
            out -= aD[:k] * h[c]
            np.negative(out, out=out)  # weights . h - |E|
            np.divide(out, S, out=out, where=~tiny)
            out[tiny] = np.inf  # no vertex of their own
    ar = np.arange(n)
    if not uniform:
        cand[T:] = h
        k = np.argmin(cand, axis=0)
        return cand[k, ar], k
    cand[T:] = 0.0  # a cable's own pair: h
    k = np.argmax(cand, axis=0)  # the first largest ratio (NaN first): the first smallest h - it
    val = cand[k, ar]
    kt = np.minimum(k, max(T - 1, 0))
    _, _, p, q, r = _triples(f)
    ipq, ipr, iqr = q * (q - 1) // 2 + p, r * (r - 1) // 2 + p, r * (r - 1) // 2 + q
    S = aD[ipq[kt], ar] + aD[ipr[kt], ar] + aD[iqr[kt], ar] if T else np.ones(n)
    redo = np.flatnonzero(~np.isfinite(val) | ((k < T) & ~(S > floor)))
    out_m = h[0] - val
    if redo.size:  # the largest is a (nearly) parallel triple: the masked enumeration there
        out_m[redo], k[redo] = _candidates(h[:, redo], e[:, redo], n0[:, redo], n1[:, redo],
                                           False)
    return out_m, k
