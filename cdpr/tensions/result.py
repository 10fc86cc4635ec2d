"""The answer of a tension distribution: tensions, feasibility with its reason, margin."""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from cdpr.errors import InfeasibleTensionError

__all__ = ["LazyMargin", "LazyText", "TensionResult", "new_result"]

#: Guards the making of a :class:`LazyMargin`'s lock on its first read.
_NEW_LOCK = threading.Lock()


class LazyMargin:
    """A capacity margin [N] computed when first read, once, thread-safely.

    ``compute(*args)`` (returns the margin [N]) runs on the first :meth:`value` only; a
    concurrent first read waits for it instead of computing it twice. The lock is made on the
    first read (most results are never asked their margin).
    """

    __slots__ = ("_args", "_compute", "_lock", "_value")

    def __init__(self, compute: Callable[..., float], *args: Any) -> None:
        self._compute: Callable[..., float] | None = compute
        self._args, self._lock, self._value = args, None, float("nan")

    def value(self) -> float:
        """The margin [N], computed on the first call."""
        if self._compute is not None:
            lock = self._lock
            if lock is None:
                with _NEW_LOCK:  # one lock per margin, made once even by two first readers
                    if self._lock is None:
                        self._lock = threading.Lock()
                    lock = self._lock
            with lock:
                if self._compute is not None:
                    self._value = float(self._compute(*self._args))
                    self._compute, self._args = None, ()
        return self._value

    def __reduce__(self) -> tuple:
        """Pickled (and deep-copied) as the margin itself, computed then (a lock does not pickle)."""
        return (float, (self.value(),))

    @property
    def computed(self) -> bool:
        """True once the margin has been computed."""
        return self._compute is None


class LazyText:
    """A text (an infeasible answer's reason) written when first read, once.

    ``fn(*args)`` (returns the text) runs on the first :meth:`value` only: building the words
    of a reason costs more than the answer it explains, and most callers read only the verdict.
    Two threads reading it first may both write it (the same text); no lock is needed.
    """

    __slots__ = ("_args", "_fn", "_text")

    def __init__(self, fn: Callable[..., str], *args: Any) -> None:
        self._fn: Callable[..., str] | None = fn
        self._args, self._text = args, ""

    def value(self) -> str:
        """The text, written on the first call."""
        fn = self._fn
        if fn is not None:
            self._text = fn(*self._args)
            self._fn, self._args = None, ()
        return self._text

    def __reduce__(self) -> tuple:
        """Pickled (and deep-copied) as the text itself."""
        return (str, (self.value(),))


@dataclass(frozen=True, slots=True, init=False)
class TensionResult:
    """Outcome of :func:`distribute` at one pose.

    Attributes
    ----------
    tensions
        Tensions (m,) [N] (the solver's answer, NaN when it gave none). Read-only.
    feasible
        True when the tensions are admissible (wrench residual and bound violation at most
        ``tol`` times the problem's force scale) and the solver reported success; never with a
        margin below ``-tol`` times that scale.
    reason
        ``""`` when feasible, else ``"bound i (name) ..."``, ``"wrench outside the span of the
        cables ..."`` (:data:`cdpr.tensions.segment.SEGMENT_REASONS` code 3) or
        ``"solver failed ..."`` (written when first read: :class:`LazyText`).
    reason_value
        What :attr:`reason` reads: the text, or the :class:`LazyText` writing it.
    residual
        ``|W t + w|_inf`` [N, N m] (NaN when no tensions).
    violation
        Largest bound violation ``max(tmin - t, t - tmax, 0)`` [N].
    margin
        The capacity margin (docs/model.md): the largest, over the tension distributions
        satisfying the equalities, of the smallest clearance of a free tension to its bounds [N]
        (a fixed tension's own clearance is not part of it); negative when infeasible (minus the
        smallest achievable worst violation); NaN when the wrench is outside the span of the
        cables. The same number as every other path (:func:`cdpr.tensions.margin.capacity_margin`,
        the segment's with one free redundancy); the verdict does not depend on it, so a feasible
        QP answer computes it only when it is first read (:class:`LazyMargin`, cached).
    margin_value
        What :attr:`margin` reads: the margin [N], or the :class:`LazyMargin` computing it.
    solver, objective
        Names used (``solver`` is ``"exact"`` when the exact path answered).
    time
        Wall-clock time of the whole call [s].

    """

    tensions: np.ndarray
    feasible: bool
    reason_value: str | LazyText = field(repr=False)
    residual: float
    violation: float
    margin_value: float | LazyMargin = field(repr=False)
    solver: str
    objective: str
    time: float

    def __init__(self, tensions: np.ndarray, feasible: bool, reason_value: str | LazyText,
                 residual: float,
                 violation: float, margin_value: float | LazyMargin, solver: str, objective: str,
                 time: float) -> None:
        # the frozen fields set through their slots (a frozen dataclass' own __init__ goes
        # through object.__setattr__ per field: twice the cost of this, on every call)
        _SET[0](self, tensions)
        _SET[1](self, feasible)
        _SET[2](self, reason_value)
        _SET[3](self, residual)
        _SET[4](self, violation)
        _SET[5](self, margin_value)
        _SET[6](self, solver)
        _SET[7](self, objective)
        _SET[8](self, time)

    @property
    def reason(self) -> str:
        """Why the answer is infeasible (``""`` when feasible; written when first read)."""
        r: Any = self.reason_value
        return r if type(r) is str else r.value()

    @property
    def margin(self) -> float:
        """The capacity margin [N] (see the class' attributes; computed when first read)."""
        m: Any = self.margin_value
        return m.value() if type(m) is LazyMargin else m

    def __repr__(self) -> str:
        return (f"TensionResult(tensions={self.tensions!r}, feasible={self.feasible!r},"
                f" reason={self.reason!r}, residual={self.residual!r},"
                f" violation={self.violation!r}, margin={self.margin!r},"
                f" solver={self.solver!r}, objective={self.objective!r}, time={self.time!r})")

    def __reduce__(self) -> tuple:
        """Pickled (and copied) by its fields, its tensions read-only again when restored."""
        return (_restored, (self.tensions, self.feasible, self.reason_value, self.residual,
                            self.violation, self.margin_value, self.solver, self.objective,
                            self.time))

    def require(self) -> TensionResult:
        """Return self if feasible.

        Raises
        ------
        InfeasibleTensionError
            If no admissible tensions were found (``reason`` attached).

        """
        if not self.feasible:
            raise InfeasibleTensionError(
                f"no admissible tension distribution ({self.solver}, {self.objective}):"
                f" {self.reason}", reason=self.reason
            )
        return self


def _restored(tensions: np.ndarray, *rest: Any) -> TensionResult:
    """A pickled :class:`TensionResult` restored, its tensions a read-only copy.

    (Unpickled arrays are writeable; the answer's tensions are read-only wherever it is.)
    """
    t = np.array(tensions, dtype=float)
    t.setflags(write=False)
    return TensionResult(t, *rest)


#: The slots' setters of :class:`TensionResult`'s fields, in order (its ``__init__``).
_SET = tuple(getattr(TensionResult, f.name).__set__ for f in fields(TensionResult))



def new_result(tensions: np.ndarray, feasible: bool, reason_value: str | LazyText,
               residual: float, violation: float, margin_value: float | LazyMargin,
               solver: str, objective: str, time: float, _new: Any = object.__new__,
               _cls: type = TensionResult, _s0: Any = _SET[0], _s1: Any = _SET[1],
               _s2: Any = _SET[2], _s3: Any = _SET[3], _s4: Any = _SET[4], _s5: Any = _SET[5],
               _s6: Any = _SET[6], _s7: Any = _SET[7], _s8: Any = _SET[8]) -> TensionResult:
    """A :class:`TensionResult` of these fields, as its ``__init__`` makes it, with fewer steps.

    The object made and its slots set by their setters bound once as defaults (no
    ``__init__`` frame, no lookups): the per-call answer of
    :func:`cdpr.tensions.batch.exact_one` (about 10 % of the object's cost).
    """
    r = _new(_cls)
    _s0(r, tensions)
    _s1(r, feasible)
    _s2(r, reason_value)
    _s3(r, residual)
    _s4(r, violation)
    _s5(r, margin_value)
    _s6(r, solver)
    _s7(r, objective)
    _s8(r, time)
    return r
