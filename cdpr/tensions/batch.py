r"""The answer of distribute for many poses at once when one redundancy remains (eq. 5), vectorised.

:func:`distribute_batch` is also :func:`cdpr.tensions.qp.distribute`'s exact path: a single
pose with one free redundancy is a batch of one.
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass
from typing import Any

import numpy as np

from cdpr.tensions.evaluation import Buffers, PerThread
from cdpr.tensions.inputs import DEFAULT_TOL, checked_objective, default_name
from cdpr.tensions.line import POSE_OUT, pose_function
from cdpr.tensions.result import LazyText, TensionResult, new_result
from cdpr.tensions.segment import (
    CHUNK,
    TensionSegment,
    checked_segment,
    segment_text,
    solve_segments,
)

__all__ = ["PoseBuffers", "TensionBatch", "distribute_batch", "exact_one", "pose_entry"]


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

    def __reduce__(self) -> tuple:
        """Pickled (and copied) by its fields, its tensions read-only again when restored."""
        return (_restored_batch, (self.tensions, self.feasible, self.reason, self.residual,
                                  self.violation, self.margin, self.segment))


def _restored_batch(tensions: np.ndarray, *rest: Any) -> TensionBatch:
    """A :class:`TensionBatch` from its pickled fields: the tensions read-only, as answered."""
    t = np.array(tensions, dtype=float)
    t.setflags(write=False)
    return TensionBatch(t, *rest)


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


def exact_one(b: PoseBuffers, tol: float, start: float, solver: str = "exact"
              ) -> TensionResult | None:
    """The exact minimum-norm answer of one plain pose with one free redundancy, or None.

    :func:`segment_answer` on one pose without its array plumbing: the same compiled Function
    (:func:`cdpr.tensions.line.pose_function`) called through the thread's buffers ``b``
    (:class:`PoseBuffers`, the pose copied in by :func:`~cdpr.tensions.evaluation.plain_buffers`),
    which checks the inputs itself (its ``valid`` output: every entry finite,
    ``tmin <= tmax``). Returns the :class:`TensionResult` (``solver``, objective
    ``"min-norm"``, its time since ``start``, a :func:`time.perf_counter` reading; its tensions
    a copy, never the caller's or the buffers' memory), or None when an entry is not finite or
    a ``tmin > tmax`` (the caller's checks then raise), when the elimination is ill conditioned
    or a fixed tension is outside its bounds (the general path answers those).
    """
    b.s[0] = tol
    b.run()
    o = b.tail.tolist()  # the scalars of POSE_OUT
    if not (o[-1] and o[_OK]) or o[_CODE] == 2.0:  # invalid input, SVD or fixed outside
        return None
    t = _frombuffer(b.t.tobytes())  # a read-only copy (bytes), in one step
    if o[_FEASIBLE] == 1.0:
        return new_result(t, True, "", o[_RESIDUAL], o[_VIOLATION], o[_MARGIN], solver,
                          "min-norm", _perf() - start)
    # code 1: the two cables whose bounds cross (TensionSegment.reason_text)
    jl, jh = int(o[_J_LO]), int(o[_J_HI])
    d, m = b.mat.shape
    free, n = b.free, b.out[m + d + 1:m + 2 * d + 2].tolist()
    margin = o[_MARGIN]
    reason = LazyText(segment_text, free[jl], free[jh], n[jl] > 0, n[jh] < 0, b.lo.copy(),
                      b.hi.copy(), o[_LAMBDA_MIN], o[_LAMBDA_MAX], margin,
                      _DEFAULT_NAMES)  # the bounds copied: the next call refills the buffers
    return new_result(t, False, reason, o[_RESIDUAL], o[_VIOLATION], margin, solver, "min-norm",
                      _perf() - start)


class PoseBuffers(Buffers):
    """One thread's :class:`~cdpr.tensions.evaluation.Buffers` of :func:`~cdpr.tensions.line.pose_function`.

    Named views of its inputs (``mat`` the input ``W`` as (d, m), ``w``, ``lo``, ``hi``,
    ``vals``, ``s``) and of its output's tensions (``t``, m), the free cables (``free``) and
    where each fixed tension of the caller's ``fixed`` (in its order) goes in ``vals``
    (``pos``). The objective inputs (``t_ref = 0``, weights one: the minimum norm's) are set
    once; :func:`exact_one` sets ``tol`` (``s[0]``).
    """

    __slots__ = ("__weakref__", "free", "hi", "lo", "mat", "pos", "s", "t", "tail", "vals", "w")


def pose_entry(d: int, m: int, keys: tuple[int, ...]) -> PerThread | None:
    """Each thread's :class:`PoseBuffers` of the fixed cables ``keys`` (ints, in the caller's order).

    None when ``keys`` are not cable indices of ``m`` cables leaving ``d + 1`` free.
    """
    if not (all(0 <= j < m for j in keys) and m - len(keys) == d + 1):
        return None
    idx = tuple(sorted(keys))
    return PerThread(_pose_buffers, d, m, idx, tuple(idx.index(j) for j in keys))


def _pose_buffers(d: int, m: int, idx: tuple[int, ...], pos: tuple[int, ...]) -> PoseBuffers:
    """New :class:`PoseBuffers` (one thread's) of the sorted fixed cables ``idx``."""
    b = PoseBuffers(pose_function(d, m, idx))
    ins = b.ins
    b.mat, b.w, b.lo, b.hi, b.vals, b.s = ins[0].reshape(d, m), *ins[1:]
    b.s[1 + m:] = 1.0
    b.t, b.tail = b.out[:m], b.out[-len(POSE_OUT):]
    b.free, b.pos = tuple(j for j in range(m) if j not in idx), pos
    return b


#: Offsets of :func:`exact_one`'s scalars from the end of its output (:data:`POSE_OUT` last).
(_OK, _FEASIBLE, _CODE, _MARGIN, _LAMBDA_MIN, _LAMBDA_MAX, _J_LO, _J_HI, _RESIDUAL,
 _VIOLATION) = (POSE_OUT.index(k) - len(POSE_OUT)
                for k in ("ok", "feasible", "code", "margin", "lambda_min", "lambda_max", "j_lo",
                          "j_hi", "residual", "violation"))
assert POSE_OUT[-1] == "valid"
_perf = _time.perf_counter
_frombuffer = np.frombuffer
