r"""The QP of one pose through the thread's buffers.

The path of :func:`cdpr.tensions.qp.distribute` for a well-conditioned pose on which a
distribution within every bound is known (so the capacity margin is >= 0 and the QP is
feasible): one call of :func:`~cdpr.tensions.qpcheck.prep_function` (the elimination of the
fixed tensions, eq. 5, the inside test and the QP's data at unit scale), the
:class:`qpsolvers.Problem` built on those data and solved (:func:`~cdpr.tensions.qpcall.solve_qp`),
then one call of the answer's check (:func:`~cdpr.tensions.qpcheck.check_function`: polished,
unless the backend is active-set, and judged by the one admissibility rule). The two Functions
share their pose inputs (:class:`QPBuffers`), so a pose is copied in once. The capacity margin
is computed when the result's ``margin`` is first read.

:func:`qp_pose` answers, or returns None when the pose is not that case (ill conditioned, no
distribution known within the bounds, a free cable pinned at ``tmin == tmax``, an entry not
finite, no admissible candidate): the caller's general path then decides it, the margin first.
"""

from __future__ import annotations

import time as _time
from collections.abc import Mapping
from typing import Any

import numpy as np
import qpsolvers

from cdpr.cache import cached, thread_key
from cdpr.tensions.evaluation import Buffers, PerThread, thread_object
from cdpr.tensions.margin import margin_of, unit_solutions
from cdpr.tensions.problem import free_cables
from cdpr.tensions.qpcall import solve_qp
from cdpr.tensions.qpcheck import ACTIVE_SET, candidates_function, prep_eliminated, prep_function
from cdpr.tensions.result import LazyMargin, TensionResult, new_result

__all__ = ["ACTIVE_TOL", "QP_RANGE", "CheckBuffers", "QPBuffers", "check_answer", "check_buffers",
           "qp_buffers", "qp_entry", "qp_pose"]

#: The QP is posed with its largest force at this value (the backends' tolerances are absolute:
#: a problem of any scale is sent to them at the scale where they are accurate, 1-100 N).
QP_RANGE = 100.0

#: A free tension within this fraction of the force scale of a bound is on the QP's active set.
ACTIVE_TOL = 1e-9


class CheckBuffers(Buffers):
    """One thread's :class:`~cdpr.tensions.evaluation.Buffers` of an answer's check.

    :func:`~cdpr.tensions.qpcheck.candidates_function`'s inputs: the pose (``W``, ``w``,
    ``lo``, ``hi``, ``vals``, set by the caller or shared with the pose's prep), then ``t``,
    ``ref``, ``wts``, ``s`` (:func:`check_answer` sets them). ``min_norm``: the objective
    inputs hold the minimum norm's (``t_ref = 0``, ``D = I``).
    """

    __slots__ = ("min_norm",)

    def __init__(self, fn: Any, shared: list | tuple = ()) -> None:
        super().__init__(fn, shared)
        self.ins[7][:] = 1.0
        self.min_norm = True


def check_buffers(fn: Any) -> CheckBuffers:
    """The calling thread's :class:`CheckBuffers` of the check Function ``fn`` (no shared inputs)."""
    return cached(thread_key("tensions.check_buffer", fn.name()), lambda: CheckBuffers(fn))


def check_answer(c: CheckBuffers, x: np.ndarray, sc: float, free: np.ndarray, idx: np.ndarray,
                 vals: np.ndarray, ref: np.ndarray | None, wts: np.ndarray | None, ws: float,
                 tol: float, status: str) -> tuple[float, float, float]:
    """A backend's answer checked (polished first unless active-set): ``(residual, violation, ok)``.

    ``c`` holds the pose's inputs; ``x`` the backend's free tensions at unit scale (NaN: none),
    ``sc`` the scale [N], ``free``, ``idx``, ``vals`` the free and fixed cables and the fixed
    tensions [N]; ``ref``, ``wts`` the objective (None: the minimum norm); ``ws`` the wrench
    scale [N, N m] (:func:`cdpr.tensions.problem.wrench_scale`); ``status`` the backend's ("":
    success, its answer a candidate). ``ok`` 1.0 when a candidate is admissible: then
    ``c.out[:m]`` are its tensions [N], residual [N, N m] and violation [N] returned.
    """
    ins = c.ins
    if idx.size:
        t = ins[5]
        t[free] = x * sc
        t[idx] = vals
    else:
        np.multiply(x, sc, out=ins[5])
    if wts is not None:  # the objective's inputs; the minimum norm's (0, 1) restored after
        ins[6][:], ins[7][:] = ref, wts
        c.min_norm = False
    elif not c.min_norm:
        ins[6][:], ins[7][:] = 0.0, 1.0
        c.min_norm = True
    ts = sc * QP_RANGE
    s = ins[8]
    s[0], s[1], s[2], s[3] = ACTIVE_TOL * ts, tol * ws, tol * ts, 0.0 if status else 1.0
    c.run()
    m = ins[2].size  # the cables (lo)
    return tuple(c.out[m:m + 3].tolist())


class QPBuffers:
    """One thread's buffers of a pose's QP (d rows, m cables, the fixed cables ``idx``).

    ``prep`` the :class:`~cdpr.tensions.evaluation.Buffers` of
    :func:`~cdpr.tensions.qpcheck.prep_function`, with named views of its inputs (``mat`` (d,
    m), ``w``, ``lo``, ``hi``, ``vals``) and of its output (the QP's data ``A``, ``b``, ``lb``,
    ``ub``); ``pos`` where each fixed tension of the caller's ``fixed`` (in its order) goes in
    ``vals``; the answer checks (:meth:`check`) share the pose inputs. ``P``, ``q``: the
    minimum norm's objective at unit scale (never written).
    """

    __slots__ = ("A", "P", "__weakref__", "b", "checks", "d", "eliminated", "fixed_at", "free",
                 "hi", "idx", "lb", "lo", "m", "mat", "pos", "prep", "q", "ub",
                 "vals", "w")

    def __init__(self, d: int, m: int, idx: tuple[int, ...], pos: tuple[int, ...]) -> None:
        self.d, self.m, self.idx, self.pos = d, m, idx, pos
        self.free = free_cables(m, np.array(idx, dtype=int))
        self.fixed_at = np.array(idx, dtype=int)
        f = m - len(idx)
        r, e = f - d, d * f
        self.prep = p = Buffers(prep_function(d, m, idx, QP_RANGE))
        self.mat, self.w, self.lo, self.hi, self.vals = p.ins[0].reshape(d, m), *p.ins[1:]
        self.eliminated = e + d + 2 * f + 2  # the elimination's outputs (W_F, ..., scale)
        q = self.eliminated + f + f * r  # the QP's data
        o = p.out
        self.A, self.b = o[q:q + e].reshape(d, f), o[q + e:q + e + d]
        self.lb, self.ub = o[q + e + d:q + e + d + f], o[q + e + d + f:q + e + d + 2 * f]
        self.P, self.q = np.eye(f), np.zeros(f)
        #: the answer's checks (unpolished, polished), made on first use (:meth:`check`), and
        #: whether each holds another objective than the minimum norm's
        self.checks: list[CheckBuffers | None] = [None, None]

    def check(self, polish: bool) -> Buffers:
        """The :class:`~cdpr.tensions.evaluation.Buffers` of the answer's check, built on first use.

        Inputs after the shared pose data: ``t`` (m), ``ref`` (m, 0), ``wts`` (m, 1), ``s`` (4)
        of :func:`~cdpr.tensions.qpcheck.candidates_function`.
        """
        c = self.checks[polish]
        if c is None:
            c = CheckBuffers(candidates_function(self.d, self.m, self.idx, polish),
                             self.prep.ins[:5])
            self.checks[polish] = c
        return c


def qp_buffers(d: int, m: int, keys: tuple[int, ...]) -> QPBuffers | None:
    """The calling thread's :class:`QPBuffers` of the fixed cables ``keys`` (in the caller's order).

    None when ``keys`` are not distinct cable indices of ``m`` cables leaving ``d + 1`` or more
    free.
    """
    return thread_object(("tensions.qp_call", d, m, keys), qp_entry, d, m, keys)


def qp_entry(d: int, m: int, keys: tuple[int, ...]) -> PerThread | None:
    """Each thread's :class:`QPBuffers` of the fixed cables ``keys`` (the cache's entry), or None."""
    if not (all(0 <= j < m for j in keys) and len(set(keys)) == len(keys)
            and m - len(keys) >= d + 1):
        return None
    idx = tuple(sorted(keys))
    return PerThread(QPBuffers, d, m, idx, tuple(idx.index(j) for j in keys))


def qp_pose(b: QPBuffers, solver: str, options: Mapping[str, Any] | None,
            ref: np.ndarray | None, wts: np.ndarray | None, tol: float, objective: str,
            start: float) -> TensionResult | None:
    """The QP's answer of the pose in ``b``'s inputs, or None (see the module).

    Parameters
    ----------
    b
        The thread's :class:`QPBuffers`, the pose copied in.
    solver, options
        The qpsolvers backend and its options over :data:`~cdpr.tensions.qpcall.SOLVER_OPTIONS`.
    ref, wts
        The objective ``(t - t_ref)^T D (t - t_ref)``: ``t_ref`` [N] and ``D``'s diagonal (m,),
        or None and None (minimum norm).
    tol
        Relative admissibility tolerance (:func:`cdpr.tensions.problem.admissible`).
    objective, start
        The objective's name and the call's :func:`time.perf_counter` start, for the result.
    """
    p = b.prep
    p.run()
    out = p.out
    regular, inside, valid, clear, scale, w_max, W_max, spread = out[-8:].tolist()  # PREP_TAIL
    if not (valid and regular and inside and spread) or clear < -tol * scale:
        return None
    sc = scale / QP_RANGE
    if wts is None:
        P, q = b.P, b.q
    else:
        P, q = np.diag(wts[b.free]), -wts[b.free] * ref[b.free] / sc
    x, status = solve_qp(qpsolvers.Problem(P, q, A=b.A, b=b.b, lb=b.lb, ub=b.ub), solver,
                         options)  # x NaN when the backend gave none: not admissible below
    polish = solver not in ACTIVE_SET
    c = b.checks[polish] or b.check(polish)
    res, viol, ok = check_answer(c, x, sc, b.free, b.fixed_at, b.vals, ref, wts,
                                 max(w_max, sc * QP_RANGE * W_max), tol, status)
    if not ok:  # none admissible (or no answer): the general path decides
        return None
    m = b.m
    o = c.out
    tensions = np.frombuffer(o[:m].tobytes())  # a read-only copy, not the buffer's memory
    margin = LazyMargin(_margin, out[:b.eliminated].copy(), b.d, b.free, b.fixed_at,
                        b.vals.copy() if b.idx else _NONE, tol)
    return new_result(tensions, True, "", res, viol, margin, solver, objective,
                      _time.perf_counter() - start)


def _margin(E: np.ndarray, d: int, free: np.ndarray, idx: np.ndarray, vals: np.ndarray,
            tol: float) -> float:
    """The capacity margin [N] of the pose whose elimination is ``E`` (prep's first outputs)."""
    el = prep_eliminated(E, d, free, idx, vals)
    return float(margin_of(el, unit_solutions(el), tol=tol)["margin"][0])


_NONE = np.zeros(0)
_NONE.setflags(write=False)
