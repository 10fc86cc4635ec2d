r"""A QP answer's polished candidates and their admissibility: one Function per problem shape.

:func:`~cdpr.tensions.qp.distribute` sends the QP of a pose to a backend, then keeps the most
accurate admissible of three candidates: the answer re-solved on its active set (the free cables
within ``atol`` [N] of a bound held there, the others minimising the objective
``(t - t_ref)^T D (t - t_ref)`` on the equalities ``W_F t_F = b``), the answer projected onto
the equalities (the minimum-norm correction) and, when the backend reported success, the answer
itself. :func:`candidates_function` is that step as one CasADi Function of the pose's data and
the answer, built once per shape (:mod:`cdpr.cache`) and called through the thread's buffers
(compiled once used often): the elimination of :mod:`~cdpr.tensions.formulas`
(:func:`~cdpr.tensions.formulas.eliminate_sx`), the two least-squares corrections by their
normal equations, and each candidate's residual and violation
(:func:`~cdpr.tensions.formulas.residual_violation_sx`), judged by the one admissibility rule
of :func:`cdpr.tensions.problem.admissible` (its two thresholds are inputs).

A correction whose normal equations are singular (fewer moving cables than rows, or a rank
deficient ``W_F``) is solved with a Tikhonov term ``1e-12 * trace`` and two steps of iterated
Tikhonov refinement (the minimum-norm least-squares solution, to rounding where the system is
consistent); a candidate that is not finite is not admissible.
"""

from __future__ import annotations

import casadi as ca

from cdpr.cache import cached
from cdpr.tensions.formulas import eliminate_sx, pose_symbols, residual_violation_sx, smax

__all__ = ["CANDIDATES_OUT", "candidates_function"]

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


def candidates_function(d: int, m: int, idx: tuple[int, ...]) -> ca.Function:
    """The candidates of a QP answer of one pose and the most accurate admissible one.

    Inputs ``W`` (d * m, row-major), ``w`` (d), ``lo``, ``hi`` (m), ``vals`` (k) the tensions
    of the fixed cables ``idx`` (sorted), ``t`` (m) the backend's answer (the fixed cables at
    their values), ``ref``, ``wts`` (m) the objective (``t_ref``, ``D``'s diagonal: 0 and 1 for
    the minimum norm), ``s = [atol, residual bound, violation bound, raw]``: the active-set
    tolerance [N], the admissibility thresholds (``tol`` times the wrench scale and the tension
    scale) and 1 when the backend reported success (its answer is a candidate). Output: the
    chosen tensions (m, NaN when none is admissible), then :data:`CANDIDATES_OUT` (``choice``
    0 the re-solved answer, 1 the projected, 2 the backend's, -1 none).
    """
    def build() -> ca.Function:
        syms, (W, w, lo, hi, vals) = pose_symbols(d, m, len(idx))
        t, ref, wts = ca.SX.sym("t", m), ca.SX.sym("ref", m), ca.SX.sym("wts", m)
        s = ca.SX.sym("s", 4)
        WF, b, loF, hiF, _ = eliminate_sx(W, w, lo, hi, vals, idx)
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
        at_lo, at_hi = tF - lF <= atol, hF - tF <= atol
        x0 = ca.if_else(at_lo, lF, ca.if_else(at_hi, hF, tF))
        mv = ca.logic_not(ca.logic_or(at_lo, at_hi))
        held = ca.if_else(mv, r, x0)
        A = A0 @ ca.diag(ca.if_else(mv, sc, 0.0))
        y = _min_norm(A, bv - A0 @ held)
        polish = ca.if_else(mv, r + sc * y, x0)
        polish = ca.if_else(ca.sum1(mv) > 0, polish, x0)
        project = tF + _min_norm(A0, bv - A0 @ tF)
        nan = ca.SX(float("nan"))
        best, res_b, viol_b, metric, choice = [nan] * m, nan, nan, ca.SX(ca.inf), ca.SX(-1.0)
        for c, xF in enumerate((polish, project, tF)):
            full = [t[j] for j in range(m)]
            for q, j in enumerate(free):
                full[j] = xF[q]
            for q, j in enumerate(idx):
                full[j] = vals[q]
            res, viol = residual_violation_sx(W, w, full, lo, hi)
            ok = ca.logic_and(res <= s[1], viol <= s[2])
            if c == 2:
                ok = ca.logic_and(ok, s[3] == 1)
            val = ca.if_else(ok, smax([res, viol]), ca.inf)
            better = val < metric
            best = [ca.if_else(better, x, y_) for x, y_ in zip(full, best, strict=True)]
            res_b, viol_b = ca.if_else(better, res, res_b), ca.if_else(better, viol, viol_b)
            choice = ca.if_else(better, float(c), choice)
            metric = ca.if_else(better, val, metric)
        out = ca.vertcat(*best, res_b, viol_b, metric < ca.inf, choice)
        name = f"tension_candidates_{d}_{m}_" + "_".join(map(str, idx))
        return ca.Function(name, [*syms, t, ref, wts, s], [out])
    return cached(("tensions.candidates", d, m, idx), build)
