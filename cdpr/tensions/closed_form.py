r"""Closed form of the tension distribution (eqs. 2 and 5): particular + null-space solution."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from cdpr.errors import InvalidInputError, SingularGeometryError
from cdpr.tensions.inputs import checked_array, checked_fixed, checked_wrench_matrix
from cdpr.tensions.problem import RANK_RTOL, eliminate, svd_solutions

__all__ = ["ClosedForm", "closed_form", "null_space", "particular_solution"]


@dataclass(frozen=True)
class ClosedForm:
    r"""Particular + null-space solution ``t = t_p + N lambda`` of eqs. 2 / 5 at one pose.

    Attributes
    ----------
    particular
        Particular solution ``t_p`` [N], shape (m,): the fixed tensions at their values and, on
        the free cables, ``-W_F^+ b'`` (minimum 2-norm, eq. 2) or the reference projected onto
        the solution set (``t_ref - W_F^+ (W_F t_ref - b)``, improved closed form).
    null_space
        Orthonormal basis N of what remains free, shape (m, r_free), zero on the fixed rows.
    free, fixed
        Indices of the free and fixed cables.
    rank
        Rank of the free cables' wrench matrix ``W_F``.
    residual
        ``|W t_p + w|_inf`` [N, N m]: above tolerance when the wrench is outside the span of the
        free cables (then ``t_p`` is the least-squares compromise).

    """

    particular: np.ndarray
    null_space: np.ndarray
    free: np.ndarray
    fixed: np.ndarray
    rank: int
    residual: float

    def tensions(self, lam: Any) -> np.ndarray:
        """Tensions ``t_p + N lambda`` [N] for a null-space coordinate ``lambda`` (r_free,)."""
        return self.particular + self.null_space @ np.asarray(lam, dtype=float)


def closed_form_solution(W, w, idx, vals, reference, rtol=RANK_RTOL) -> ClosedForm:
    """:func:`closed_form` on checked inputs: the elimination of :mod:`cdpr.tensions.problem`."""
    m = W.shape[1]
    zero = np.zeros(m)
    E = eliminate(W[None], w[None], zero, zero, idx, vals[None])
    free = E.free
    t = E.embed(np.zeros((1, free.size)))[0]
    if free.size == 0:
        return ClosedForm(t, np.zeros((m, 0)), free, idx, 0, float(np.abs(W @ t + w).max()))
    WF, b = E.WF[0], E.b[0]
    # t_F = t_ref - W_F^+ (W_F t_ref - b)  (t_ref = 0: the minimum-norm -W^+ w of eq. 2)
    ref = np.zeros(free.size) if reference is None else reference[free]
    tp, NF, rank, _ = svd_solutions(WF, b - WF @ ref, rtol)
    t[free] = ref + tp
    N = np.zeros((m, NF.shape[1]))
    N[free] = NF
    return ClosedForm(t, N, free, idx, rank, float(np.abs(W @ t + w).max()))


def closed_form(
    W: Any, w: Any, fixed: Any = None, reference: Any = None
) -> ClosedForm:
    r"""Particular + null-space solution of ``W t + w = 0`` with fixed tensions (eqs. 2, 5).

    .. math:: t_F = t_{ref,F} - W_F^{+} (W_F t_{ref,F} - b) + N \lambda, \qquad
              b = -(w + W_K \tau^*_K), \qquad t_K = \tau^*_K

    With ``reference=None`` (``t_ref = 0``) this is the paper's eq. 2 restricted to the free cables
    (eq. 5): ``-W_F^+ b'`` is the free tensions' minimum 2-norm solution. With a reference (e.g.
    the mid-range ``(tmin + tmax) / 2``) the particular solution is Pott's *improved closed form*,
    the point of the solution set closest to the reference. Bounds are not considered.

    Parameters
    ----------
    W
        Wrench matrix, 6 x m (columns ``[u_i; p_i x u_i]``, eq. 3).
    w
        External wrench on EE1 (6,) [N, N m] about O'.
    fixed
        Fixed tensions (eq. 4): ``{index: tension [N]}`` or ``(indices, values [N])``.
    reference
        Reference tensions (m,) [N], or None.

    Returns
    -------
    ClosedForm
        Particular solution, null-space basis of the free cables, rank and wrench residual.

    Raises
    ------
    InvalidInputError
        Wrong shapes, non-finite entries, fixed index out of range.

    """
    W = checked_wrench_matrix(W, batch=False)
    m = W.shape[1]
    w = checked_array("w", w, (6,), "a finite external wrench [N, N m]")
    idx, vals = checked_fixed(fixed, m)
    ref = None if reference is None else checked_array("reference", reference, (m,), "tensions [N]")
    return closed_form_solution(W, w, idx, vals, ref)


def null_space(W: Any, rtol: float = 1e-10) -> np.ndarray:
    """Orthonormal basis N (m x r) of the null space of a full-rank W (eq. 2), from its SVD.

    The same computation as :func:`closed_form` with no fixed tensions (one eq. 2 in cdpr).

    Raises
    ------
    InvalidInputError
        If W is not a finite 2-D matrix.
    SingularGeometryError
        If W has rank below its row count (the cables do not span the wrench space).
    """
    cf = _no_fixed(W, None, rtol)
    return cf.null_space


def particular_solution(W: Any, w: Any) -> np.ndarray:
    """Minimum 2-norm tensions ``-W^+ w`` solving ``W t + w = 0`` (left term of eq. 2) [N].

    Raises
    ------
    InvalidInputError
        If W is not a finite 2-D matrix or ``w`` not a finite vector matching W's rows.
    SingularGeometryError
        If W has rank below its row count.
    """
    return _no_fixed(W, w, 1e-10).particular


def _no_fixed(W: Any, w: Any, rtol: float) -> ClosedForm:
    W = np.asarray(W, dtype=float)
    if W.ndim != 2 or not np.all(np.isfinite(W)):
        raise InvalidInputError("W", W, "a finite 2-D wrench matrix")
    if w is None:
        w = np.zeros(W.shape[0])
    w = np.asarray(w, dtype=float)
    if w.shape != (W.shape[0],) or not np.all(np.isfinite(w)):
        raise InvalidInputError("w", w, f"a finite wrench of length {W.shape[0]} [N, N m]")
    none = np.zeros(0, dtype=int)
    cf = closed_form_solution(W, w, none, np.zeros(0), None, rtol)
    if cf.rank < W.shape[0]:
        s = np.linalg.svd(W, compute_uv=False)
        raise SingularGeometryError(
            f"the wrench matrix has rank {cf.rank} < {W.shape[0]}: the cables do not span the"
            f" wrench space (singular values {np.array2string(s, precision=3)})")
    return cf
