r"""Pott's closed-form and improved closed-form tension distributions of N poses (eq. 2).

The *closed form* (Pott, Bruckmann, Mikelsons 2009) is the point of the solution set of
``W t + w = 0`` nearest the mid-range tension ``t_m = (t_min + t_max) / 2``:

.. math:: t = t_m - W^{+} (w + W t_m)

and a pose is feasible when that one point is inside the bounds (a sufficient, not necessary,
condition). The *improved* closed form (Pott 2014) repeats it: while the answer violates a bound
and a redundancy remains, the cable with the largest violation is fixed at the bound it crosses
(its tension moved to the right-hand side, as a fixed tension of eq. 5) and the closed form is
solved again on the remaining cables; infeasible when no redundancy is left.

Both build on :mod:`cdpr.tensions.problem`: each step is the minimum-norm solution
(:func:`~cdpr.tensions.problem.free_solutions`) of the free cables' equalities, taken about the
reference, and the verdict is :func:`~cdpr.tensions.problem.admissible`. The fixed cables differ
from pose to pose, so a fixed cable's column is zeroed (the minimum-norm solution then leaves it
at zero) rather than removed.
"""

from __future__ import annotations

import numpy as np

from cdpr.tensions.inputs import DEFAULT_TOL
from cdpr.tensions.problem import admissible, force_scale, free_solutions

__all__ = ["closed_form_tensions"]


def closed_form_tensions(W: np.ndarray, w: np.ndarray, lo: np.ndarray, hi: np.ndarray, *,
                         improved: bool = False, reference: np.ndarray | None = None,
                         tol: float = DEFAULT_TOL) -> tuple[np.ndarray, np.ndarray]:
    r"""Closed-form (or improved closed-form) tensions of N poses and their verdict.

    Parameters
    ----------
    W
        Wrench matrices (N, d, m) (eq. 3), already checked.
    w
        External wrenches (N, d) [N, N m].
    lo, hi
        Tension bounds (N, m) or (m,) [N].
    improved
        False: one closed-form step. True: fix the largest violation at its bound and repeat
        while a redundancy remains.
    reference
        Reference tensions (N, m) or (m,) [N]; default the mid-range ``(lo + hi) / 2``.
    tol
        Relative admissibility tolerance (:func:`cdpr.tensions.problem.admissible`).

    Returns
    -------
    tensions, feasible
        (N, m) [N] (NaN where ``W`` has rank below d) and (N,) bool.
    """
    n, d, m = W.shape
    lo, hi = np.broadcast_to(lo, (n, m)), np.broadcast_to(hi, (n, m))
    ref = (lo + hi) / 2 if reference is None else np.broadcast_to(reference, (n, m))
    scale = force_scale(w, lo, hi)
    free = np.ones((n, m), bool)
    t = np.full((n, m), np.nan)
    feasible = np.zeros(n, bool)
    live = np.arange(n)
    while live.size:
        fr = free[live]
        Wm = W[live] * fr[:, None, :]  # the fixed cables' columns zeroed
        fixed_t = np.where(fr, 0.0, t[live])
        b = -w[live] - np.einsum("nij,nj->ni", W[live], fixed_t)
        tp, _, regular = free_solutions(Wm, b - np.einsum("nij,nj->ni", Wm, ref[live]))
        tl = np.where(fr, ref[live] + tp, t[live])
        tl[~regular] = np.nan
        t[live] = tl
        _, _, ok = admissible(W[live], w[live], tl, lo[live], hi[live], tol, scale[live])
        ok &= regular
        feasible[live[ok]] = True
        viol = np.where(fr, np.maximum(lo[live] - tl, tl - hi[live]), -np.inf)
        go = ~ok & regular & (fr.sum(axis=1) > d) & improved
        if not go.any():
            break
        live, viol, tl = live[go], viol[go], tl[go]
        j = np.argmax(viol, axis=1)  # the largest violation (the first of equal ones)
        rows = np.arange(live.size)
        at_lo = tl[rows, j] < lo[live, j]
        t[live, j] = np.where(at_lo, lo[live, j], hi[live, j])
        free[live, j] = False
    return t, feasible
