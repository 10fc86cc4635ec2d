r"""The answer of distribute for many poses at once when one redundancy remains (eq. 5), vectorised.

:func:`distribute_batch` is also :func:`cdpr.tensions.qp.distribute`'s exact path: a single
pose with one free redundancy is a batch of one.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from cdpr.tensions.inputs import DEFAULT_TOL, checked_objective
from cdpr.tensions.problem import residual_violation
from cdpr.tensions.segment import CHUNK, TensionSegment, checked_segment, solve_segments

__all__ = ["TensionBatch", "distribute_batch"]


@dataclass(frozen=True)
class TensionBatch:
    """Per-pose answers of :func:`distribute_batch` (N poses, m cables).

    Attributes
    ----------
    tensions
        (N, m) [N]: the objective's minimiser on the feasible segment where feasible (the
        answer of :func:`~cdpr.tensions.qp.distribute`), the minimum-norm particular solution
        ``t_p`` where not, NaN where the wrench is outside the span of the cables (code 3).
        Where the free cables' wrench matrix has rank below d (no single segment: the segment's
        ``lambda_min`` is NaN) the tensions at the LP's margin (admissible where feasible, but
        not the objective's minimiser: :func:`~cdpr.tensions.qp.distribute`'s QP gives that).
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
        (N,) the capacity margin [N] (docs/model.md; NaN where the wrench is outside the span).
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
    r"""The exact answer of distribute for N poses with one free redundancy (``m - d - k == 1``).

    On each pose's segment ``t = t_p + lambda n`` (:func:`feasible_segment`) the objective
    ``(t - t_ref)^T D (t - t_ref)`` is minimised at ``lambda = n^T D (t_ref - t_p) / n^T D n``,
    clipped to ``[lambda_min, lambda_max]``: the QP's answer, as
    :func:`~cdpr.tensions.qp.distribute` gives it one pose at a time with ``exact=True``.

    Parameters
    ----------
    W, w, tmin, tmax, fixed, tol
        As :func:`feasible_segment`: W (N, d, m), w (N, d) or (d,) [N, N m], bounds (m,) or
        (N, m) [N], ``fixed`` ``(indices, values (k,) or (N, k))`` or ``{index: tension}``,
        ``tol`` relative to the problem's force scale.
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
    Wb, wb, lo, hi, idx, vals, single = checked_segment(W, w, tmin, tmax, fixed, tol, CHUNK)
    n_pose, _, m = Wb.shape
    ref, wts = checked_objective(objective, reference, weights, lo, hi, (n_pose, m))
    return segment_answer(Wb, wb, np.broadcast_to(lo, (n_pose, m)),
                          np.broadcast_to(hi, (n_pose, m)), idx, vals, tol, ref, wts, single)


def segment_answer(W: np.ndarray, w: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                   idx: np.ndarray, vals: np.ndarray, tol: float, ref: np.ndarray | None,
                   wts: np.ndarray | None, single: bool = False) -> TensionBatch:
    """:func:`distribute_batch` on checked inputs (W (N,d,m), w (N,d), lo/hi/ref/wts (N,m)).

    The segments and the objective's minimisers of :func:`~cdpr.tensions.segment.solve_segments`;
    the residual and the violation of :func:`~cdpr.tensions.problem.residual_violation`. ``single``:
    the segment without the pose axis (the tensions keep it).
    """
    outs, t = solve_segments(W, w, lo, hi, idx, vals, tol, ref=ref, wts=wts)
    t[outs[7] == 3] = np.nan  # outside the span: no tensions
    res, viol = residual_violation(W, w, t, lo, hi)
    if single:  # one pose given without the pose axis: answers without it
        outs, t, res, viol, lo, hi = [o[0] for o in outs], t[0], res[0], viol[0], lo[0], hi[0]
    t.setflags(write=False)
    seg = TensionSegment(*outs, tmin=lo, tmax=hi)
    return TensionBatch(t, seg.feasible, seg.reason, res, viol, seg.margin, seg)
