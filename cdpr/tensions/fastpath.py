r"""The single-pose fast path of :func:`cdpr.tensions.qp.distribute` (buffered Functions).

:func:`fast_distribute` answers the common case (float64 arrays of the right shapes,
fixed tensions as a mapping or None, a valid ``tol``, an installed solver) through the Functions
of :mod:`cdpr.tensions.fastcall`: with one free redundancy and ``exact=True`` one line Function
call; otherwise one QP Function call (elimination, row scaling), the qpsolvers call and one check
Function call (the independent admissibility re-check). It returns None whenever a flag fails
or the case is not one of these (bad input, coinciding bounds, a nearly singular ``W_F``, a QP
answer that is not admissible and not explained by the segment): distribute's general path then
decides, names a bad argument and diagnoses. Same answers as that path (tests hold them equal).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import qpsolvers

from cdpr.tensions.fastcall import Buffers, buffers
from cdpr.tensions.inputs import checked_names
from cdpr.tensions.qpcall import qp_call
from cdpr.tensions.result import TensionResult
from cdpr.tensions.segment import segment_text

#: distribute's own step (like the checks of cdpr.tensions.inputs)
__all__: list[str] = []

_F64 = np.dtype(np.float64)


def _fill(W, w, tmin, tmax, tol, idx, vals) -> Buffers:
    buf = buffers(W.shape[0], W.shape[1], idx)
    np.copyto(buf.W, W)
    np.copyto(buf.w, w)
    np.copyto(buf.lo, tmin)
    np.copyto(buf.hi, tmax)
    s = buf.s
    s[1] = tol
    if vals:
        s[2:2 + len(vals)] = vals
    return buf


def fast_distribute(W: Any, w: Any, tmin: Any, tmax: Any, fixed: Any, objective: str,
                    ref: np.ndarray | None, wts: np.ndarray | None, solver: str,
                    solver_options: Mapping[str, Any] | None, tol: Any,
                    names: Sequence[str] | None, strict: bool, exact: bool, dof: int,
                    start: float) -> TensionResult | None:
    """The answer of distribute through the buffered Functions, or None for the general path.

    ``ref`` / ``wts``: the checked reference tensions and weights (m,), both None for the
    min-norm objective; ``start``: the call's :func:`time.perf_counter` at entry.
    """
    if not (type(W) is np.ndarray and type(w) is np.ndarray and type(tmin) is np.ndarray
            and type(tmax) is np.ndarray and W.dtype == _F64 and w.dtype == _F64
            and tmin.dtype == _F64 and tmax.dtype == _F64 and W.ndim == 2
            and type(tol) is float and 0.0 < tol < math.inf):
        return None
    d, m = W.shape
    if d != dof or w.shape != (d,) or tmin.shape != (m,) or tmax.shape != (m,):
        return None
    if fixed is None:
        idx: tuple[int, ...] = ()
        vals: list = []
    elif type(fixed) is dict and fixed:
        idx = tuple(sorted(fixed))
        vals = [fixed[j] for j in idx]
        for j, v in zip(idx, vals, strict=True):
            if (type(j) is not int or not 0 <= j < m or isinstance(v, bool)
                    or not isinstance(v, (float, int, np.floating, np.integer))):
                return None
    else:
        return None
    if names is not None and len(names) != m:
        return None
    if solver not in qpsolvers.available_solvers:
        return None
    nf = m - len(idx)
    if nf == d + 1 and exact:
        out = _line(_fill(W, w, tmin, tmax, tol, idx, vals), tmin, tmax, ref, wts)
        if out is None:
            return None
        t, feasible, res, viol, margin, reason = out
        used = "exact"
    elif nf > d:
        out = _qp_path(_fill(W, w, tmin, tmax, tol, idx, vals), tmin, tmax, ref, wts, solver,
                       solver_options)
        if out is None:
            return None
        t, feasible, res, viol, margin, reason = out
        used = solver
    else:
        return None
    if not feasible:
        reason = reason(checked_names(names, m))
    t.setflags(write=False)
    result = TensionResult._fast(t, feasible, "" if feasible else reason, res, viol, margin,
                                 used, objective, time.perf_counter() - start)
    return result.require() if strict else result


def _line(buf, tmin, tmax, ref, wts, diagnosis=False):
    """The line Function's answer ``(t, feasible, res, viol, margin, reason)`` or None.

    ``diagnosis``: only an infeasible verdict is returned (the caller keeps its QP's tensions),
    else None. ``reason`` is a callable of the cable names.
    """
    m = buf.m
    if wts is None:
        ev, o = buf.function("line")
    else:
        k = len(buf.idx)
        buf.s[2 + k:2 + k + m] = ref
        buf.s[2 + k + m:] = wts
        ev, o = buf.function("weighted")
    ev()
    ok, feasible, res, viol, margin, lam_min, lam_max, j_lo, j_hi, lo_low, hi_low = \
        o[m:].tolist()
    if not ok:
        return None
    if feasible:
        return None if diagnosis else (o[:m].copy(), True, res, viol, margin, "")
    lo_j, hi_j = int(j_lo), int(j_hi)

    def reason(nm):
        return segment_text(lo_j, hi_j, bool(lo_low), bool(hi_low), tmin, tmax, lam_min,
                            lam_max, margin, nm)

    return o[:m].copy(), False, res, viol, margin, reason


def _qp_path(buf, tmin, tmax, ref, wts, solver, solver_options):
    """The QP path's answer ``(t, feasible, res, viol, margin, reason)`` or None."""
    d, m, idx = buf.dof, buf.m, buf.idx
    nf = m - len(idx)
    ev, o, A, b, lb, ub = buf.qp_views()
    ev()
    if not o[0]:
        return None
    if wts is None:
        P, q = buf.P, buf.q
    else:
        free = np.setdiff1d(np.arange(m), idx)
        P, q = np.diag(wts[free]), -wts[free] * ref[free]
    x, status = qp_call(P, q, A, b, lb, ub, solver, solver_options)
    np.copyto(buf.x, x)
    ev, c = buf.function("check")
    ev()
    res, viol, admissible = c[m:].tolist()
    if admissible and not status:
        return c[:m].copy(), True, res, viol, math.nan, ""
    if nf != d + 1:
        return None
    # the segment decides at once: an infeasible verdict keeps the QP's tensions
    t = c[:m].copy()
    line = _line(buf, tmin, tmax, ref, wts, diagnosis=True)
    if line is None:
        return None
    if not math.isfinite(sum(x.tolist())):  # no answer: NaN errors, as the general path's
        res = viol = math.nan
    return t, False, res, viol, line[4], line[5]
