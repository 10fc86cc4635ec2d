"""Input checks and shared constants of :mod:`cdpr.tensions` (one convention, one tolerance)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import qpsolvers

from cdpr.errors import InvalidInputError, UnknownMethodError

DEFAULT_TOL = 1e-7
"""Relative admissibility tolerance: a fraction of the problem's force scale
(:func:`cdpr.tensions.problem.force_scale`) for the bounds [N] and the wrench residual [N, N m]."""


def checked_array(name: str, value: Any, shape: tuple[int, ...] | None, what: str) -> np.ndarray:
    """``value`` as a finite float array of ``shape`` (any if None); InvalidInputError naming ``name``.

    A finite float64 array of the right shape is returned at once; anything else goes through
    the full checks (the same errors).
    """
    if (type(value) is np.ndarray and value.dtype == np.float64
            and (shape is None or value.shape == shape) and np.isfinite(value).all()):
        return value
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError(name, value, what) from None
    if shape is not None and a.shape != shape:
        raise InvalidInputError(name, value, f"{what} of shape {shape} (got {a.shape})")
    if not np.all(np.isfinite(a)):
        raise InvalidInputError(name, value, f"{what} with finite entries (no NaN / inf)")
    return a


def checked_wrench_matrix(W: Any, batch: bool, rows: int | None = 6) -> np.ndarray:
    """Checked wrench matrix: ``rows`` rows (6; a reduced motion pattern's n), None: 1..6."""
    if (type(W) is np.ndarray and W.dtype == np.float64 and W.ndim in ((2, 3) if batch else (2,))
            and W.shape[-1] >= 1 and (W.shape[-2] == rows if rows is not None
                                      else 1 <= W.shape[-2] <= 6)
            and np.isfinite(W).all()):  # fast path: a finite float array of a good shape
        return W
    d = "d" if rows is None else str(rows)
    what = (f"a finite wrench matrix W, {d} x m" + (f" or N x {d} x m" if batch else "")
            + (" (d = 1..6 rows)" if rows is None else ""))
    try:
        a = np.asarray(W, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError("W", W, what) from None
    ok_dims = (2, 3) if batch else (2,)
    ok_rows = 1 <= a.shape[-2] <= 6 if rows is None and a.ndim >= 2 else \
        a.ndim >= 2 and a.shape[-2] == rows
    if a.ndim not in ok_dims or not ok_rows or a.shape[-1] < 1:
        raise InvalidInputError("W", W, f"{what} (got shape {a.shape})")
    if not np.all(np.isfinite(a)):
        raise InvalidInputError("W", W, f"{what} with finite entries (no NaN / inf)")
    return a


def checked_bounds(tmin: Any, tmax: Any, m: int, lead: tuple[int, ...] = ()) -> tuple:
    """Tension bounds [N] broadcast to ``lead + (m,)``, checked finite with ``tmin <= tmax``."""
    if (not lead and type(tmin) is np.ndarray and type(tmax) is np.ndarray
            and tmin.shape == tmax.shape == (m,) and tmin.dtype == tmax.dtype == np.float64):
        # fast path (one pose, float arrays): one vectorised test for finiteness and order
        if np.isfinite(tmin).all() and np.isfinite(tmax).all() and (tmin <= tmax).all():
            return tmin, tmax
    shapes = ((m,), (*lead, m)) if lead else ((m,),)
    lo = checked_array("tmin", tmin, None, "finite lower tension bounds [N]")
    hi = checked_array("tmax", tmax, None, "finite upper tension bounds [N]")
    for name, a, raw in (("tmin", lo, tmin), ("tmax", hi, tmax)):
        if a.shape not in shapes:
            raise InvalidInputError(
                name, raw, f"tension bounds [N] of shape {' or '.join(map(str, shapes))}"
                f" (got {a.shape})"
            )
    bad = np.broadcast_to(lo > hi, np.broadcast_shapes(lo.shape, hi.shape))
    if np.any(bad):
        at = tuple(np.argwhere(bad)[0])
        raise InvalidInputError(
            "tmin", tmin, f"tmin <= tmax for every cable (cable {at[-1]}: tmin ="
            f" {np.broadcast_to(lo, bad.shape)[at]:g} > tmax ="
            f" {np.broadcast_to(hi, bad.shape)[at]:g} [N])"
        )
    return lo, hi


def checked_fixed(fixed: Any, m: int, lead: tuple[int, ...] = ()) -> tuple[np.ndarray, np.ndarray]:
    """Parse ``fixed`` into indices (k,) and values (k,) or (N, k) [N]."""
    expected = (
        "None, a mapping {cable index: tension [N]} or a tuple (indices, values [N])"
        + (" with values of shape (k,) or (N, k)" if lead else "")
    )
    if fixed is None:
        return np.zeros(0, dtype=int), np.zeros((*lead, 0))
    if (not lead and type(fixed) is dict and all(type(j) is int and 0 <= j < m for j in fixed)
            and all(type(v) is float and math.isfinite(v) for v in fixed.values())):
        # fast path (one pose, {int: float}): the sorted indices and their tensions
        idx = sorted(fixed)
        return np.array(idx, dtype=int), np.array([fixed[j] for j in idx], dtype=float)
    if isinstance(fixed, Mapping):
        items = sorted(fixed.items())
        idx_raw, val_raw = [k for k, _ in items], [v for _, v in items]
    elif isinstance(fixed, tuple) and len(fixed) == 2:
        idx_raw, val_raw = fixed
    else:
        raise InvalidInputError("fixed", fixed, expected)
    try:
        idx = np.asarray(idx_raw).reshape(-1)
    except (TypeError, ValueError):
        raise InvalidInputError("fixed", fixed, expected) from None
    if idx.size and not np.issubdtype(idx.dtype, np.integer):
        raise InvalidInputError("fixed", fixed, f"integer cable indices in 0..{m - 1}")
    idx = idx.astype(int)
    if np.any((idx < 0) | (idx >= m)):
        raise InvalidInputError("fixed", idx.tolist(), f"cable indices in 0..{m - 1}")
    if len(set(idx.tolist())) != idx.size:
        raise InvalidInputError("fixed", idx.tolist(), "distinct cable indices")
    k = idx.size
    vals = checked_array("fixed", val_raw, None, "finite fixed tensions [N]")
    if vals.shape == (k,) or (k == 1 and vals.shape == ()):
        vals = np.broadcast_to(vals.reshape(k), (*lead, k))
    elif not (lead and vals.shape == (*lead, k)):
        raise InvalidInputError(
            "fixed", val_raw, f"{k} fixed tensions [N] of shape ({k},)"
            + (f" or {(*lead, k)}" if lead else "") + f" (got {vals.shape})"
        )
    order = np.argsort(idx)
    return idx[order], vals[..., order]


def default_name(i: int) -> str:
    """The name of cable ``i`` in reasons and errors when the caller gave none."""
    return f"cable {i}"


def checked_names(names: Sequence[str] | None, m: int) -> tuple[str, ...]:
    """``m`` cable names (``cable i`` by default) for reasons and errors."""
    if names is None:
        return tuple(default_name(i) for i in range(m))
    names = tuple(str(n) for n in names)
    if len(names) != m:
        raise InvalidInputError("names", names, f"{m} cable names, one per column of W")
    return names


def checked_solver(solver: Any) -> str:
    """``solver`` if it is an installed qpsolvers backend (UnknownMethodError listing them otherwise)."""
    if type(solver) is str and solver in qpsolvers.available_solvers:
        return solver
    installed = list(qpsolvers.available_solvers)
    if not isinstance(solver, str) or solver not in installed:
        raise UnknownMethodError(
            "solver", solver,
            f"one of the installed QP solvers {installed}; a solver listed in"
            " https://github.com/qpsolvers/qpsolvers#solvers can be installed with"
            f" `pip install qpsolvers[{solver if isinstance(solver, str) else '<name>'}]`",
        )
    return solver


def bound_text(j: int, side: str, value: float, names: Sequence[str]) -> str:
    """A reason's words for cable ``j`` at a ``side`` ("lower"/"upper"/"fixed") tension [N]."""
    return f"bound {j} ({names[j]}): {side} tension {value:.6g} N"


#: The objectives of :func:`cdpr.tensions.qp.distribute` and :func:`cdpr.tensions.batch.distribute_batch`.
OBJECTIVES = ("min-norm", "reference", "weighted")


def checked_objective(objective: Any, reference: Any, weights: Any, lo: np.ndarray,
                      hi: np.ndarray, shape: tuple[int, ...], extra: tuple[str, ...] = ()
                      ) -> tuple[np.ndarray | None, np.ndarray | None]:
    """``(reference, weights)`` of ``objective`` checked against ``shape`` ((m,) or (N, m)).

    ``(None, None)`` for ``"min-norm"`` (``D = I``, ``t_ref = 0``); ``"reference"``: weights one,
    reference default the mid-range ``(tmin + tmax) / 2``; ``"weighted"``: weights > 0 required,
    reference default 0. Reference and weights (m,) or ``shape``. ``extra``: the caller's further
    objectives, named in the unknown objective's error (they are checked as ``"min-norm"``).
    """
    if objective == "min-norm":
        if reference is not None or weights is not None:
            raise InvalidInputError(
                "reference" if reference is not None else "weights",
                reference if reference is not None else weights,
                "None with objective='min-norm' (use 'reference' or 'weighted')")
        return None, None
    if objective not in OBJECTIVES:
        raise UnknownMethodError("objective", objective, f"one of {list(OBJECTIVES + extra)}")
    m = shape[-1]
    shapes = {(m,), tuple(shape)}
    what = " or ".join(map(str, sorted(shapes)))

    def array(name: str, value: Any, expected: str) -> np.ndarray:
        a = checked_array(name, value, None, expected)
        if a.shape not in shapes:
            raise InvalidInputError(name, value, f"{expected} of shape {what} (got {a.shape})")
        return a

    if objective == "reference":
        ref = (lo + hi) / 2 if reference is None else array(
            "reference", reference, "finite reference tensions [N]")
        return np.broadcast_to(ref, shape), np.broadcast_to(np.ones(m), shape)
    if weights is None:
        raise InvalidInputError("weights", None, "positive weights (m,) for 'weighted'")
    wts = array("weights", weights, "finite weights > 0")
    if np.any(wts <= 0):
        raise InvalidInputError("weights", weights, "weights > 0 (a positive-definite norm)")
    ref = np.zeros(m) if reference is None else array(
        "reference", reference, "finite reference tensions [N]")
    return np.broadcast_to(ref, shape), np.broadcast_to(wts, shape)
