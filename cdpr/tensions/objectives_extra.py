r"""Tension distributions besides the QP's: minimum infinity-norm, puncture, barycentre (eq. 5).

At one pose, on the free cables' solution set ``t_F = t_p + N lambda`` of ``W_F t_F = b``
(:func:`cdpr.tensions.problem.eliminate`, :func:`~cdpr.tensions.problem.svd_solutions`), inside
the bounds (the *feasible polytope*, of dimension ``r = f - rank``):

- ``"min-inf"``: the smallest largest free tension magnitude, ``min |t_F|_inf`` (an LP in
  ``(lambda, s)``: ``-s <= t_j <= s``, solved by scipy's HiGHS on the problem at unit scale);
- ``"puncture"`` (Mikelsons, Bruckmann et al. 2008, as WireX computes it): on the line of the
  solution set from the minimum-norm tensions ``t_0 = t_p`` through the improved closed form
  ``t_c`` (:func:`cdpr.tensions.closed_batch.closed_form_tensions`: Pott's
  ``t_m - W_F^+ (W_F t_m - b)``, saturated cables fixed at their bounds while a redundancy
  remains), the point where the line enters the bounds (the lowest tensions of the feasible part
  of that line). Where the improved closed form fails, its last iterate (still a solution of
  the equalities) gives the line, which may then miss the bounds: no answer;
- ``"barycentre"``: the centroid of the feasible polytope, exact for ``r <= 2`` (the segment's
  midpoint, the polygon's area centroid from its vertices); refused for ``r > 2``.

:func:`distribute_extra` is :func:`cdpr.tensions.qp.distribute`'s path for them: the capacity
margin decides feasibility first (:func:`cdpr.tensions.margin.capacity_margin`, the same number
as every path), the answer is re-checked by :func:`cdpr.tensions.problem.admissible`.
"""

from __future__ import annotations

import numpy as np

from cdpr.errors import InvalidInputError
from cdpr.tensions.closed_batch import closed_form_tensions
from cdpr.tensions.problem import admissible, eliminate, force_scale, svd_solutions

__all__ = ["EXTRA_OBJECTIVES", "distribute_extra", "extra_tensions"]

#: The objectives of :func:`cdpr.tensions.qp.distribute` answered here (no QP).
EXTRA_OBJECTIVES = ("min-inf", "puncture", "barycentre")


def _halfplanes(tp: np.ndarray, N: np.ndarray, lo: np.ndarray, hi: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
    """The bounds as ``A lambda <= c`` on the null-space coordinates (2f rows)."""
    return np.vstack([N, -N]), np.concatenate([hi - tp, tp - lo])


def _min_inf(tp, N, lo, hi):
    from scipy.optimize import linprog

    f, r = N.shape
    sc = float(force_scale(tp, lo, hi))
    A, c = _halfplanes(tp / sc, N, lo / sc, hi / sc)
    # |t_j| <= s:  N lambda - s <= -tp,  -N lambda - s <= tp
    A_ub = np.block([[A, np.zeros((2 * f, 1))], [N, -np.ones((f, 1))], [-N, -np.ones((f, 1))]])
    b_ub = np.concatenate([c, -tp / sc, tp / sc])
    cost = np.zeros(r + 1)
    cost[-1] = 1.0
    res = linprog(cost, A_ub=A_ub, b_ub=b_ub, bounds=[(None, None)] * (r + 1), method="highs")
    return None if res.status != 0 else tp + N @ (res.x[:r] * sc)


def _line_entry(t0, d, lo, hi, atol):
    """The smallest ``s`` with ``lo <= t0 + s d <= hi`` (None when the line misses the box)."""
    flat = np.abs(d) <= 1e-14 * max(float(np.abs(d).max(initial=0.0)), 1e-300)
    if np.any(flat & ((t0 < lo - atol) | (t0 > hi + atol))):
        return None
    dd = np.where(flat, 1.0, d)
    a, b = (lo - t0) / dd, (hi - t0) / dd
    s_lo = np.where(flat, -np.inf, np.minimum(a, b)).max()
    s_hi = np.where(flat, np.inf, np.maximum(a, b)).min()
    return None if s_lo > s_hi + atol / max(float(np.abs(d).max()), 1e-300) else float(s_lo)


def _polygon_centroid(tp, N, lo, hi, atol):
    A, c = _halfplanes(tp, N, lo, hi)
    V = []
    for i in range(len(A)):
        for j in range(i + 1, len(A)):
            M = A[[i, j]]
            if abs(np.linalg.det(M)) < 1e-12:
                continue
            x = np.linalg.solve(M, c[[i, j]])
            if np.all(A @ x <= c + atol):
                V.append(x)
    if not V:
        return None
    V = np.array(V)  # (repeated vertices add zero-length edges: no harm to the sums below)
    m = V.mean(axis=0)
    V = V[np.argsort(np.arctan2(V[:, 1] - m[1], V[:, 0] - m[0]))]
    x, y = V[:, 0], V[:, 1]
    cross = x * np.roll(y, -1) - np.roll(x, -1) * y
    area = cross.sum() / 2
    if abs(area) <= atol * atol:  # a degenerate polygon (a segment or a point): its vertices' mean
        return tp + N @ m
    cx = ((x + np.roll(x, -1)) * cross).sum() / (6 * area)
    cy = ((y + np.roll(y, -1)) * cross).sum() / (6 * area)
    return tp + N @ np.array([cx, cy])


def extra_tensions(WF: np.ndarray, b: np.ndarray, loF: np.ndarray, hiF: np.ndarray,
                   objective: str, scale: float) -> np.ndarray | None:
    """The free tensions (f,) [N] of ``objective`` on ``W_F t_F = b`` within the bounds.

    None when the objective's construction finds no admissible point (e.g. the puncture
    line misses the bounds although the polytope is not empty).

    Raises
    ------
    InvalidInputError
        ``"barycentre"`` with more than two free redundancies.
    """
    tp, N, _, _ = svd_solutions(WF, b)
    atol = 1e-9 * scale
    r = N.shape[1]
    if objective == "min-inf":
        return _min_inf(tp, N, loF, hiF)
    if objective == "puncture":
        tc = closed_form_tensions(WF[None], -b[None], loF, hiF, improved=True)[0][0]
        if not np.all(np.isfinite(tc)):
            return None
        d = tc - tp
        if np.abs(d).max(initial=0.0) <= atol:  # t_0 = t_c: the line is a point
            return tp
        s = _line_entry(tp, d, loF, hiF, atol)
        return None if s is None else tp + s * d
    if r == 0:
        return tp
    if r == 1:
        n = N[:, 0]
        s0 = _line_entry(tp, n, loF, hiF, atol)
        s1 = _line_entry(tp, -n, loF, hiF, atol)
        return None if s0 is None else tp + 0.5 * (s0 - s1) * n
    if r == 2:
        return _polygon_centroid(tp, N, loF, hiF, atol)
    raise InvalidInputError("objective", objective, "'barycentre' with at most two free"
                            f" redundancies (this problem has {r}); use 'min-inf' or 'reference'")


def distribute_extra(W: np.ndarray, w: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                     idx: np.ndarray, vals: np.ndarray, objective: str, tol: float
                     ) -> tuple[np.ndarray, bool, str, float, str]:
    """One pose (inputs checked): ``(tensions, feasible, reason, margin, solver)``.

    The margin and the verdict of infeasible problems are the capacity margin's
    (:func:`~cdpr.tensions.margin.capacity_margin`), as every path of
    :func:`~cdpr.tensions.qp.distribute`.
    """
    from cdpr.tensions.margin import capacity_margin

    cap = capacity_margin(W[None], w[None], lo[None], hi[None], idx, vals[None], tol=tol)
    margin, tc, sc = float(cap["margin"][0]), cap["tensions"][0], float(cap["scale"][0])
    used = "highs" if objective == "min-inf" else "exact"
    if cap["singular"][0] or not margin >= -tol * sc or cap["fixed_clearance"][0] < -tol * sc:
        why = ("the wrench is outside the span of the cables" if cap["singular"][0] else
               f"no distribution respects every bound (capacity margin {margin:.3g} N)")
        return tc, False, why, margin, used
    E = eliminate(W[None], w[None], lo[None], hi[None], idx, vals[None])
    tF = extra_tensions(E.WF[0], E.b[0], E.loF[0], E.hiF[0], objective, sc)
    if tF is None:
        return tc, False, f"{objective}: its construction found no admissible point", margin, used
    t = E.embed(tF[None])[0]
    # the construction's rounding (vertices, line ends) clipped to the bounds it lies on
    t[E.free] = np.clip(t[E.free], E.loF[0], E.hiF[0])
    ok = bool(admissible(W, w, t, lo, hi, tol, sc)[2])
    return t, ok, "" if ok else f"{objective}: answer not admissible", margin, used
