r"""The QP of one pose around its backend call: one Function before, one after, per shape.

Before (:func:`prep_function`): the pose's elimination, its free solutions at unit scale, the
test that a distribution within every bound is known, and the QP's data at unit scale
(:func:`rows_function`). After (:func:`candidates_function`), as follows.

:func:`~cdpr.tensions.qp.distribute` sends the QP of a pose to a backend, then keeps an admissible
one of four candidates: the answer re-solved on its active set (the free cables
within ``atol`` [N] of a bound held there, the others minimising the objective
``(t - t_ref)^T D (t - t_ref)`` on the equalities ``W_F t_F = b``), the same re-solve with the
bounds the first one crossed held too (an interior-point backend stops short of an active bound,
by more than ``atol``: one active-set step then lands on the optimum), the answer projected onto
the equalities (the minimum-norm correction) and, when the backend reported success, the answer
itself. A re-solve as accurate as the best to rounding comes first (the projection and the
backend's answer are off the optimum by the backend's tolerance).
:func:`candidates_function` is that step as one CasADi Function of the pose's data and the
answer, built once per shape (:mod:`cdpr.cache`) and called through the thread's buffers
(compiled once used often): the elimination of :mod:`~cdpr.tensions.formulas`
(:func:`~cdpr.tensions.formulas.elimination_function`), the least-squares corrections by their
normal equations, and each candidate's residual and violation
(:func:`~cdpr.tensions.formulas.residual_violation_sx`), judged by the one admissibility rule
of :func:`cdpr.tensions.problem.admissible` (its two thresholds are inputs).

A correction whose normal equations are singular (fewer moving cables than rows, or a rank
deficient ``W_F``) is solved with a Tikhonov term ``1e-12 * trace`` and two steps of iterated
Tikhonov refinement (the minimum-norm least-squares solution, to rounding where the system is
consistent); a candidate that is not finite is not admissible.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from cdpr.cache import cached
from cdpr.tensions.formulas import elimination_function, pose_symbols, residual_violation_sx, smax, smin
from cdpr.tensions.line import OUT, segment_function
from cdpr.tensions.nullspace import interior_function, null_space_function
from cdpr.tensions.problem import NE_RTOL, Eliminated

__all__ = ["ACTIVE_SET", "CANDIDATES_OUT", "PREP_FLAGS", "PREP_TAIL", "candidates_function",
           "check_function", "prep_eliminated", "prep_function", "rows_function"]

#: Scalar outputs of :func:`candidates_function` after the chosen tensions (m).
CANDIDATES_OUT = ("residual", "violation", "admissible", "choice")

#: Relative Tikhonov term of a singular correction (times the trace of its normal matrix).
_RIDGE = 1e-12


def _min_norm(A: ca.SX, c: ca.SX) -> ca.SX:
    """``A^+ c`` of a d x f ``A``: by its normal equations, regularised where they are singular."""
    G = A @ A.T
    y = A.T @ ca.solve(G, c)
    R = G + _RIDGE * ca.fmax(ca.trace(G), 1e-300) * ca.SX.eye(G.shape[0])
    ridge = A.T @ ca.solve(R, c)
    for _ in range(2):  # iterated Tikhonov: each step divides the term's bias by ~1e12
        ridge = ridge + A.T @ ca.solve(R, c - A @ ridge)
    err = ca.mmax(ca.fabs(A @ y - c))
    good = ca.logic_and(err <= 1e-9 * (ca.mmax(ca.fabs(c)) + 1e-300), err == err)
    return ca.if_else(good, y, ridge)


def _eliminated(syms: tuple, d: int, m: int, idx: tuple[int, ...]) -> tuple:
    """:func:`~cdpr.tensions.formulas.elimination_function` on the pose's symbols, as lists."""
    out = elimination_function(d, m, idx)(*syms)
    f = m - len(idx)
    e = d * f
    WF = [[out[i * f + j] for j in range(f)] for i in range(d)]
    return (WF, [out[e + i] for i in range(d)], [out[e + d + j] for j in range(f)],
            [out[e + d + f + j] for j in range(f)], out[e + d + 2 * f], out[e + d + 2 * f + 1])


def candidates_function(d: int, m: int, idx: tuple[int, ...], polish: bool = True) -> ca.Function:
    """The candidates of a QP answer of one pose and the most accurate admissible one.

    Inputs ``W`` (d * m, row-major), ``w`` (d), ``lo``, ``hi`` (m), ``vals`` (k) the tensions
    of the fixed cables ``idx`` (sorted), ``t`` (m) the backend's answer (the fixed cables at
    their values), ``ref``, ``wts`` (m) the objective (``t_ref``, ``D``'s diagonal: 0 and 1 for
    the minimum norm), ``s = [atol, residual bound, violation bound, raw]``: the active-set
    tolerance [N], the admissibility thresholds (``tol`` times the wrench scale and the tension
    scale) and 1 when the backend reported success (its answer is a candidate). Output: the
    chosen tensions (m, NaN when none is admissible), then :data:`CANDIDATES_OUT` (``choice``
    0 the re-solved answer, 1 the re-solve with the bounds the first one crossed held too, 2 the
    projected, 3 the backend's, -1 none): the most accurate admissible one (smallest
    ``max(residual, violation)``), except that an admissible re-solve within
    ``max(100 least, 1e-6 s[1])`` of the least (as accurate, to rounding) comes first.

    ``polish`` False: the backend's answer is the only candidate (the same inputs and outputs,
    ``choice`` 3 or -1): its admissibility alone, for the backends of :data:`ACTIVE_SET`.
    """
    def build() -> ca.Function:
        syms, (W, w, lo, hi, vals) = pose_symbols(d, m, len(idx))
        t, ref, wts = ca.SX.sym("t", m), ca.SX.sym("ref", m), ca.SX.sym("wts", m)
        s = ca.SX.sym("s", 4)
        WF, b, loF, hiF, _, _ = _eliminated(syms, d, m, idx)
        free = [j for j in range(m) if j not in idx]
        f = len(free)
        A0, bv = ca.SX(d, f), ca.vertcat(*b)
        for i in range(d):
            for j in range(f):
                A0[i, j] = WF[i][j]
        tF = ca.vertcat(*[t[j] for j in free])
        r = ca.vertcat(*[ref[j] for j in free])
        sc = ca.vertcat(*[1.0 / ca.sqrt(wts[j]) for j in free])
        lF, hF = ca.vertcat(*loF), ca.vertcat(*hiF)
        atol = s[0]

        def resolve(at_lo: ca.SX, at_hi: ca.SX) -> ca.SX:
            """The objective's minimiser on the equalities with the flagged cables held."""
            x0 = ca.if_else(at_lo, lF, ca.if_else(at_hi, hF, tF))
            mv = ca.logic_not(ca.logic_or(at_lo, at_hi))
            held = ca.if_else(mv, r, x0)
            A = A0 @ ca.diag(ca.if_else(mv, sc, 0.0))
            rhs = bv - A0 @ held
            y = _min_norm(A, rhs)
            y = y + _min_norm(A, rhs - A @ y)  # one refinement: normal equations square cond(A)
            x = ca.if_else(mv, r + sc * y, x0)
            return ca.if_else(ca.sum1(mv) > 0, x, x0)

        at_lo, at_hi = tF - lF <= atol, hF - tF <= atol
        polish_x = resolve(at_lo, at_hi)
        # an interior-point backend stops short of a bound that is active: the re-solve then
        # crosses it; held there too, the re-solve lands on the optimum (one active-set step)
        grown = resolve(ca.logic_or(at_lo, polish_x < lF), ca.logic_or(at_hi, polish_x > hF))
        project = tF + _min_norm(A0, bv - A0 @ tF)
        project = project + _min_norm(A0, bv - A0 @ project)  # one refinement, as resolve's
        nan = ca.SX(float("nan"))
        best, res_b, viol_b, metric, choice = [nan] * m, nan, nan, ca.SX(ca.inf), ca.SX(-1.0)
        cands = []
        for c, xF in enumerate((polish_x, grown, project, tF)):
            if not polish and c < 3:
                continue
            full = [t[j] for j in range(m)]
            for q, j in enumerate(free):
                full[j] = xF[q]
            for q, j in enumerate(idx):
                full[j] = vals[q]
            res, viol = residual_violation_sx(W, w, full, lo, hi)
            ok = ca.logic_and(res <= s[1], viol <= s[2])
            if c == 3:
                ok = ca.logic_and(ok, s[3] == 1)
            cands.append((full, res, viol, ca.if_else(ok, smax([res, viol]), ca.inf)))
        # the most accurate admissible one; but a re-solve (the minimiser on its active set) as
        # accurate to rounding comes first: the projection and the backend's answer are off the
        # optimum by the backend's tolerance
        least = smin([val for *_, val in cands])
        close = ca.fmax(100 * least, 1e-6 * s[1])
        for c, (full, res, viol, val) in enumerate(cands, start=0 if polish else 3):
            if c < 2:
                val = ca.if_else(ca.logic_and(val < ca.inf, val <= close),
                                 -1.0 + val / (close + 1e-300), val)
            better = val < metric
            best = [ca.if_else(better, x, y_) for x, y_ in zip(full, best, strict=True)]
            res_b, viol_b = ca.if_else(better, res, res_b), ca.if_else(better, viol, viol_b)
            choice = ca.if_else(better, float(c), choice)
            metric = ca.if_else(better, val, metric)
        out = ca.vertcat(*best, res_b, viol_b, metric < ca.inf, choice)
        name = (f"tension_candidates_{d}_{m}_" if polish else f"tension_answer_{d}_{m}_") \
            + "_".join(map(str, idx))
        return ca.Function(name, [*syms, t, ref, wts, s], [out])
    return cached(("tensions.candidates", d, m, idx, polish), build)


#: qpsolvers backends whose answer is a solution of its final working set's KKT equations (dual
#: active-set methods): at rounding of the optimum, so only its admissibility is checked
#: (:func:`check_function`). The others (interior point, ADMM, augmented Lagrangian) stop
#: within their tolerances of it and are polished.
ACTIVE_SET = frozenset({"daqp", "quadprog", "qpoases"})


def check_function(solver: str, d: int, m: int, idx: tuple[int, ...]) -> ca.Function:
    """The check of ``solver``'s answer: :func:`candidates_function`, polished unless active-set.

    Polished unless ``solver`` is in :data:`ACTIVE_SET`.
    """
    return candidates_function(d, m, idx, solver not in ACTIVE_SET)


def _rows_sx(WF: list, b: list, lo: list, hi: list, scale: Any) -> list:
    """The QP's data at unit scale: ``A`` (W_F's rows scaled to unit norm), ``b``, bounds."""
    out_A, out_b = [], []
    for row, bi in zip(WF, b, strict=True):
        acc = row[0] * row[0]
        for x in row[1:]:
            acc = acc + x * x
        n = ca.sqrt(acc)
        n = ca.if_else(n == 0.0, 1.0, n)
        out_A += [x / n for x in row]
        out_b.append(bi / (n * scale))
    return [*out_A, *out_b, *[x / scale for x in lo], *[x / scale for x in hi]]


def rows_function(d: int, f: int) -> ca.Function:
    r"""The QP of a regular eliminated pose at unit scale: ``A x = b / s``, ``lo / s <= x <= hi / s``.

    Inputs ``W_F`` (d * f, row-major), ``b`` (d) [N, N m], ``lo``, ``hi`` (f) [N], ``s`` (1) the
    scale [N]; output ``A`` (d * f, row-major: ``W_F``'s rows scaled to unit norm, a zero row
    kept), its right-hand side (d), ``lb``, ``ub`` (f).
    """
    def build() -> ca.Function:
        Wv, bv = ca.SX.sym("WF", d * f), ca.SX.sym("b", d)
        lo, hi, s = ca.SX.sym("lo", f), ca.SX.sym("hi", f), ca.SX.sym("s")
        WF = [[Wv[i * f + j] for j in range(f)] for i in range(d)]
        out = _rows_sx(WF, [bv[i] for i in range(d)], [lo[j] for j in range(f)],
                       [hi[j] for j in range(f)], s)
        return ca.Function(f"tension_qp_rows_{d}_{f}", [Wv, bv, lo, hi, s], [ca.vertcat(*out)])
    return cached(("tensions.qp_rows", d, f), build)


#: The flags among :data:`PREP_TAIL`.
PREP_FLAGS = ("regular", "inside", "valid")
#: The last outputs of :func:`prep_function`, its scalars (one read).
PREP_TAIL = (*PREP_FLAGS, "fixed_clearance", "scale", "w_max", "W_max", "spread")


def prep_function(d: int, m: int, idx: tuple[int, ...], qp_range: float) -> ca.Function:
    """Everything :func:`~cdpr.tensions.qp.distribute` needs of a pose before its QP, one Function.

    Inputs as :func:`~cdpr.tensions.formulas.elimination_function` (``W`` (d * m, row-major),
    ``w``, ``lo``, ``hi``, ``vals``); ``f = m - k >= d + 1`` free cables, ``r = f - d``. Output:
    the elimination's outputs (W_F, b, lo_F, hi_F, fixed clearance, force scale ``c``), the
    free solutions of the problem at unit scale (``b / c``, ``lo_F / c``, ``hi_F / c``:
    :func:`~cdpr.tensions.nullspace.null_space_function`'s ``t_p`` (f) and basis (f * r)), the
    QP's data at the scale ``c / qp_range`` (:func:`rows_function`: A (d * f), b (d), lb, ub
    (f)), then the scalars :data:`PREP_TAIL`, read at once: :data:`PREP_FLAGS` (``regular``
    as :func:`~cdpr.tensions.nullspace.min_norm_null_space` says it, where False the caller
    takes the general path; ``inside``: ``t_p`` or the
    mid-range's projection onto the solutions within every free bound
    (:func:`~cdpr.tensions.nullspace.interior_function`'s clearance), a sufficient test that
    the margin is >= 0, and with one free redundancy also the segment's exact margin >= 0
    (:func:`~cdpr.tensions.line.segment_function`); ``valid``: every input finite and
    ``lo <= hi``), the clearance and the
    scale again, ``max |w|`` [N, N m], ``max |W_ij|`` (the wrench scale's terms,
    :func:`cdpr.tensions.problem.wrench_scale`) and ``spread`` (1 when every free cable's
    bounds differ: none pinned at ``tmin == tmax``).
    """
    def build() -> ca.Function:
        syms, (_, _, lo, hi, _) = pose_symbols(d, m, len(idx))
        WF, b, loF, hiF, clear, scale = _eliminated(syms, d, m, idx)
        f = len(loF)
        r = f - d
        flat = [x for row in WF for x in row]
        bu = [x / scale for x in b]
        lu, hu = [x / scale for x in loF], [x / scale for x in hiF]
        ns = null_space_function(d, f)(ca.vertcat(*flat), ca.vertcat(*bu), NE_RTOL)
        tp, N, regular = ns[:f], ns[f:f + f * r], ns[-1]
        lU, hU = ca.vertcat(*lu), ca.vertcat(*hu)
        interior = interior_function(f, r)  # t_p itself (t_ref = t_p), the mid-range's point
        own, gap = interior(tp, N, tp, lU, hU)[-1], interior(tp, N, 0.5 * (lU + hU), lU, hU)[-1]
        inside = ca.logic_or(own >= 0.0, gap >= 0.0)
        if r == 1:  # one free redundancy: the segment's exact capacity margin decides (>= 0)
            sv = ca.vertcat(0.0, ca.inf, ca.DM.zeros(f), ca.DM.ones(f))
            seg = segment_function(f)(tp, N, lU, hU, sv)
            inside = ca.logic_or(inside, seg[f + OUT.index("margin")] >= 0.0)
        valid = smin([ca.fabs(x) < ca.inf for x in ca.vertsplit(ca.vertcat(*syms))]
                     + [lo[j] <= hi[j] for j in range(m)])
        qp = _rows_sx(WF, b, loF, hiF, scale / qp_range)
        W, w = syms[0], syms[1]
        spread = smin([hi[j] > lo[j] for j in range(m) if j not in idx])
        tail = [regular, inside, valid, clear, scale, smax([ca.fabs(x) for x in ca.vertsplit(w)]),
                smax([ca.fabs(x) for x in ca.vertsplit(W)]), spread]
        out = ca.vertcat(*flat, *b, *loF, *hiF, clear, scale, tp, N, *qp, *tail)
        name = f"tension_qp_prep_{d}_{m}_" + "_".join(map(str, idx))
        return ca.Function(name, list(syms), [out])
    return cached(("tensions.qp_prep", d, m, idx, qp_range), build)


def prep_eliminated(out: np.ndarray, d: int, free: np.ndarray, idx: np.ndarray,
                    vals: np.ndarray) -> Eliminated:
    """The :class:`~cdpr.tensions.problem.Eliminated` pose of :func:`prep_function`'s output.

    ``out`` the output (or its first ``d f + d + 2 f + 2`` entries), ``free``, ``idx`` the free
    and fixed cables, ``vals`` (k) the fixed tensions [N]; its arrays view ``out``.
    """
    f = free.size
    e = d * f
    return Eliminated(free, idx, out[:e].reshape(1, d, f), out[None, e:e + d],
                      out[None, e + d:e + d + f], out[None, e + d + f:e + d + 2 * f],
                      vals.reshape(1, -1), out[e + d + 2 * f:e + d + 2 * f + 1],
                      out[e + d + 2 * f + 1:e + d + 2 * f + 2])
