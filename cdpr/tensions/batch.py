r"""The answer of distribute for many poses at once when one redundancy remains (eq. 5), vectorised.

:func:`distribute_batch` is also :func:`cdpr.tensions.qp.distribute`'s exact path: a single
pose with one free redundancy is a batch of one.
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass
from typing import Any

import numpy as np

from cdpr.tensions.inputs import DEFAULT_TOL, checked_objective, default_name
from cdpr.tensions.line import POSE_OUT, pose_buffers
from cdpr.tensions.result import LazyText, TensionResult
from cdpr.tensions.segment import (
    CHUNK,
    TensionSegment,
    checked_segment,
    segment_text,
    solve_segments,
)

__all__ = ["TensionBatch", "distribute_batch", "exact_one"]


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

    The segments, the objective's minimisers, their residuals and violations of
    :func:`~cdpr.tensions.segment.solve_segments` (one compiled Function per pose). ``single``:
    the segment without the pose axis (the tensions keep it).
    """
    outs, t, res, viol = solve_segments(W, w, lo, hi, idx, vals, tol, ref=ref, wts=wts)
    if single:  # one pose given without the pose axis: answers without it
        outs, t, res, viol, lo, hi = [o[0] for o in outs], t[0], res[0], viol[0], lo[0], hi[0]
    t.setflags(write=False)
    seg = TensionSegment(*outs, tmin=lo, tmax=hi)
    return TensionBatch(t, seg.feasible, seg.reason, res, viol, seg.margin, seg)


class _DefaultNames:
    """The default cable names (:func:`~cdpr.tensions.inputs.default_name`), made when read."""

    def __getitem__(self, i: int) -> str:
        return default_name(i)


_DEFAULT_NAMES = _DefaultNames()


def exact_one(W: Any, w: Any, tmin: Any, tmax: Any, fixed: Any, tol: Any, dof: Any,
              start: float) -> TensionResult | None:
    """The exact minimum-norm answer of one pose with one free redundancy, or None.

    :func:`segment_answer` on one pose without its array plumbing: the same compiled Function
    (:func:`cdpr.tensions.line.pose_function`) called through the thread's buffers; the inputs
    are copied in as they are and checked by the Function itself (its ``valid`` output: every
    entry finite, ``tmin <= tmax``). Returns the :class:`TensionResult` (solver ``"exact"``,
    objective ``"min-norm"``, its time since ``start``, a :func:`time.perf_counter` reading),
    or None when the inputs are not the plain case (float64 arrays of the right shapes,
    ``fixed`` None or ``{int: float}``, ``m - k == dof + 1``, a float ``tol``), when one is not
    finite or a ``tmin > tmax`` (the caller's checks then raise), when the elimination is ill
    conditioned or a fixed tension is outside its bounds (the general path answers those).
    """
    if not (type(W) is np.ndarray and type(w) is np.ndarray and type(tmin) is np.ndarray
            and type(tmax) is np.ndarray and type(tol) is float and W.dtype is _F8
            and w.dtype is _F8 and tmin.dtype is _F8 and tmax.dtype is _F8 and W.ndim == 2):
        return None  # a dtype equal to float64 but not numpy's own object: the general path
    d, m = W.shape
    if not (d == dof and type(dof) is int and w.shape == (d,) and tmin.shape == (m,)
            and tmax.shape == (m,) and 0.0 < tol < _INF):
        return None
    if fixed is None:
        idx: tuple = ()
    elif type(fixed) is dict:
        idx = tuple(sorted(fixed))
        for j in idx:
            if not (type(j) is int and 0 <= j < m and type(fixed[j]) is float):
                return None
    else:
        return None
    if m - len(idx) != d + 1:
        return None
    buf = pose_buffers(d, m, idx)  # objective inputs: the minimum norm's
    ins = buf.ins
    buf.mat[:] = W
    ins[1][:] = w
    ins[2][:] = tmin
    ins[3][:] = tmax
    if idx:
        vals = ins[4]
        for q, j in enumerate(idx):
            vals[q] = fixed[j]
    ins[5][0] = tol
    buf.run()
    out = buf.out
    o = out.tolist()
    base = m + 2 * d + 2  # the scalars of POSE_OUT after the tensions, t_p and n
    if not (o[-1] and o[base + _OK]) or o[base + _CODE] == 2.0:  # invalid input, SVD or fixed outside
        return None
    t = out[:m].copy()
    t.setflags(write=False)
    margin = o[base + _MARGIN]
    if o[base + _FEASIBLE] == 1.0:
        return TensionResult(t, True, "", o[base + _RESIDUAL], o[base + _VIOLATION], margin, "exact",
                             "min-norm", _time.perf_counter() - start)
    # code 1: the two cables whose bounds cross (TensionSegment.reason_text)
    jl, jh = int(o[base + _J_LO]), int(o[base + _J_HI])
    free, n = buf.free, o[m + d + 1:base]
    reason = LazyText(segment_text, free[jl], free[jh], n[jl] > 0, n[jh] < 0, tmin.copy(),
                      tmax.copy(), o[base + _LAMBDA_MIN], o[base + _LAMBDA_MAX], margin,
                      _DEFAULT_NAMES)  # the bounds copied: the caller may reuse its arrays
    return TensionResult(t, False, reason, o[base + _RESIDUAL], o[base + _VIOLATION], margin, "exact",
                         "min-norm", _time.perf_counter() - start)


#: Offsets of :func:`exact_one`'s scalars in :data:`~cdpr.tensions.line.POSE_OUT` (``valid`` last).
(_OK, _FEASIBLE, _CODE, _MARGIN, _LAMBDA_MIN, _LAMBDA_MAX, _J_LO, _J_HI, _RESIDUAL,
 _VIOLATION) = (POSE_OUT.index(k) for k in ("ok", "feasible", "code", "margin", "lambda_min",
                                            "lambda_max", "j_lo", "j_hi", "residual", "violation"))
assert POSE_OUT[-1] == "valid"
_F8 = np.dtype(np.float64)
_INF = float("inf")
