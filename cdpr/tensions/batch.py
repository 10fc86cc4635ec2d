r"""The answer of distribute for many poses at once when one redundancy remains (eq. 5), vectorised."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from cdpr.errors import InvalidInputError, UnknownMethodError
from cdpr.tensions.inputs import DEFAULT_TOL, checked_array
from cdpr.tensions.segment import TensionSegment, feasible_segment

__all__ = ["TensionBatch", "distribute_batch"]

_OBJECTIVES = ("min-norm", "reference", "weighted")


@dataclass(frozen=True)
class TensionBatch:
    """Per-pose answers of :func:`distribute_batch` (N poses, m cables).

    Attributes
    ----------
    tensions
        (N, m) [N]: the objective's minimiser on the feasible segment where feasible (the
        answer of :func:`~cdpr.tensions.qp.distribute`), the minimum-norm particular solution
        ``t_p`` where not, NaN on singular poses.
    feasible
        (N,) bool.
    reason
        (N,) int8 codes indexing :data:`~cdpr.tensions.segment.SEGMENT_REASONS`
        (:meth:`TensionSegment.reason_text` of :attr:`segment` gives the words).
    residual
        (N,) ``|W t + w|_inf`` [N, N m].
    violation
        (N,) largest bound violation [N].
    margin
        (N,) the exact capacity margin along the segment [N] (NaN on singular poses).
    segment
        The :class:`~cdpr.tensions.segment.TensionSegment` the answers come from.
    """

    tensions: np.ndarray
    feasible: np.ndarray
    reason: np.ndarray
    residual: np.ndarray
    violation: np.ndarray
    margin: np.ndarray
    segment: TensionSegment


def distribute_batch(W: Any, w: Any, tmin: Any, tmax: Any, fixed: Any = None, *,
                     objective: str = "min-norm", reference: Any = None, weights: Any = None,
                     tol: float = DEFAULT_TOL) -> TensionBatch:
    r"""The exact answer of distribute for N poses with one free redundancy (``m - 6 - k == 1``).

    On each pose's segment ``t = t_p + lambda n`` (:func:`feasible_segment`) the objective
    ``(t - t_ref)^T D (t - t_ref)`` is minimised at ``lambda = n^T D (t_ref - t_p) / n^T D n``,
    clipped to ``[lambda_min, lambda_max]``: the QP's answer, as
    :func:`~cdpr.tensions.qp.distribute` gives it one pose at a time with ``exact=True``.

    Parameters
    ----------
    W, w, tmin, tmax, fixed, tol
        As :func:`feasible_segment`: W (N, 6, m), w (N, 6) or (6,) [N, N m], bounds (m,) or
        (N, m) [N], ``fixed`` ``(indices, values (k,) or (N, k))`` or ``{index: tension}``.
    objective, reference, weights
        As :func:`~cdpr.tensions.qp.distribute`: ``"min-norm"``, ``"reference"`` (default the
        mid-range) or ``"weighted"`` (``weights`` > 0, ``reference`` default 0); reference and
        weights (m,) or (N, m).

    Returns
    -------
    TensionBatch

    Raises
    ------
    InvalidInputError
        As :func:`feasible_segment`; bad reference or weights.
    UnknownMethodError
        Unknown objective.

    """
    if objective not in _OBJECTIVES:
        raise UnknownMethodError("objective", objective, f"one of {list(_OBJECTIVES)}")
    seg = feasible_segment(W, w, tmin, tmax, fixed, tol=tol)
    tp, n = seg.particular, seg.direction
    lo, hi = seg.tmin, seg.tmax
    if objective == "min-norm":
        lam = -np.einsum("...j,...j->...", n, tp)
    else:
        if objective == "reference":
            ref = (lo + hi) / 2 if reference is None else reference  # broadcast below
            wts = np.ones(tp.shape[-1])
        else:
            if weights is None:
                raise InvalidInputError("weights", None, "positive weights (m,) for 'weighted'")
            wts = checked_array("weights", weights, None, "finite weights > 0")
            if wts.shape[-1:] != tp.shape[-1:] or np.any(wts <= 0):
                raise InvalidInputError("weights", weights, "weights > 0 of shape (m,) or (N, m)")
            ref = 0.0 if reference is None else reference
        ref = np.broadcast_to(checked_array("reference", ref, None,
                                            "finite reference tensions [N]"), tp.shape)
        dn = wts * n
        with np.errstate(invalid="ignore", divide="ignore"):
            lam = (np.einsum("...j,...j->...", dn, ref - tp)
                   / np.einsum("...j,...j->...", dn, n))
    lam = np.minimum(np.maximum(lam, seg.lambda_min), seg.lambda_max)
    lam = np.where(seg.feasible, lam, 0.0)  # infeasible: the particular solution
    t = tp + lam[..., None] * n
    singular = seg.reason == 3
    if singular.any():
        t[singular] = np.nan
    r = np.einsum("...ij,...j->...i", np.asarray(W, dtype=float), t)
    r += np.asarray(w, dtype=float)
    res = np.abs(r).max(axis=-1)
    viol = np.maximum(lo - t, t - hi).max(axis=-1)  # one reduction (NaN propagates the same)
    viol = np.maximum(viol, 0.0, out=viol, where=~np.isnan(viol))
    t.setflags(write=False)
    return TensionBatch(t, seg.feasible, seg.reason, res, viol, seg.margin, seg)
