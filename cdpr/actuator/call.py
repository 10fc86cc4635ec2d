"""The one way into the rootfinder: a compiled, buffered solve-and-check call.

:class:`SolveCall` owns one ``solve_<mode>_<method>`` Function of the symbolic model
(:meth:`cdpr.actuator.model.ActuatorModel.solve_and_check`: rootfinder, full state and every
residual in one call), mapped over ``size`` samples and C-compiled where possible, with
preallocated numpy buffers that CasADi reads and writes in place (a C-ordered (K, n) array is the
column-major (n, K) matrix a mapped Function expects, so no ``DM`` conversion happens). Single
solves, control-loop solves, batches, trajectories, continuation and the planner's polish all go
through it; :func:`residual_ok` is the one "finite and within tolerance" check.

A *judged* call (``judge=(tol, sensor_sigma, n_sigma)``) also evaluates, inside the same compiled
call, the one judge (:func:`cdpr.actuator.judge.judge_function`): every field of an
:class:`~cdpr.actuator.results.EquilibriumResult` in the layout of
:data:`~cdpr.actuator.results.ROW_FIELDS` and one verdict per sample (:data:`NOT_FINITE`,
:data:`FINITE`, :data:`VALID`), so a single solve needs no numpy work to be checked.
"""

from __future__ import annotations

import numbers
import threading

import casadi as ca
import numpy as np

from cdpr import cache
from cdpr.actuator.judge import FINITE, NOT_FINITE, VALID, judge_function
from cdpr.actuator.model import EQUATIONS, MODES, STATE, ActuatorModel
from cdpr.actuator.results import ROW_SIZE
from cdpr.codegen import compile_function
from cdpr.errors import InvalidInputError

__all__ = ["CHUNK", "FINITE", "NOT_FINITE", "VALID", "SolveCall", "chunk_sizes", "judged_function",
           "residual_ok", "solve_function"]

#: Samples per mapped call of a batch: large enough to amortise the call, small enough to keep
#: memory flat (a few MB per chunk).
CHUNK = 8192


def chunk_sizes(n: int) -> list[int]:
    """Sizes of the mapped calls for ``n`` samples, without padding.

    Full chunks of :data:`CHUNK`, then the rest in calls of 1024, 64 and 1 samples: at most four
    compiled sizes per mode and method.
    """
    if not isinstance(n, numbers.Integral) or n < 0:
        raise InvalidInputError("n", n, "a number of samples >= 0")
    sizes = []
    for size in (CHUNK, 1024, 64, 1):
        sizes += [size] * (n // size)
        n %= size
    return sizes

def residual_ok(R: np.ndarray, mode: str, tol: float) -> np.ndarray:
    """Per sample: every equation finite and every *solved* equation within ``tol``.

    Parameters
    ----------
    R
        Residuals of all equations, (N, 7) [N or m per equation].
    mode
        The mode whose solved equations are checked (:data:`cdpr.actuator.model.MODES`).
    tol
        Largest accepted residual [N, m].
    """
    R = np.atleast_2d(R)
    solved = R[:, list(MODES[mode].equations)]
    return np.all(np.isfinite(R), axis=1) & (np.max(np.abs(solved), axis=1) <= tol)


def judged_function(model: ActuatorModel, mode: str, method: str, tol: float,
                    sensor_sigma: float, n_sigma: float, *, size: int = 1,
                    compiled: bool = False) -> tuple[ca.Function, bool]:
    """``judged_<mode>_<method>(x0, p) -> (x, w, r, row, flag)`` and whether it is compiled.

    The rootfinder of ``method`` followed by the judgement (:data:`ROW_FIELDS` row and verdict)
    with the tolerance ``tol`` [N, m] and the estimation's ``sensor_sigma`` [m] / ``n_sigma``,
    mapped over ``size`` samples. ``compiled`` C-compiles the whole call when the plugin can be
    code-generated; otherwise the call is interpreted.
    """
    rf = model.rootfinder(mode, method)
    judge = judge_function(model, mode, tol, sensor_sigma, n_sigma)
    x0 = ca.MX.sym("x0", rf.size1_in(0))
    p = ca.MX.sym("p", rf.size1_in(1))
    x = rf(x0, p)
    f = ca.Function(f"judged_{mode}_{method}", [x0, p], [x, *judge(x, p, 1.0, np.nan)],
                    ["x0", "p"], ["x", "w", "r", "row", "flag"])
    if size > 1:
        f = f.map(size)
    fc = compile_function(f) if compiled and method == "fast_newton" else None
    return (fc, True) if fc is not None else (f, False)


def solve_function(model: ActuatorModel, mode: str, method: str, *, size: int = 1,
                   compiled: bool = False, judge: tuple[float, float, float] | None = None
                   ) -> tuple[ca.Function, bool]:
    """The Function a :class:`SolveCall` evaluates, and whether it is compiled (built once).

    ``solve_<mode>_<method>`` (:meth:`ActuatorModel.solve_and_check
    <cdpr.actuator.model.ActuatorModel.solve_and_check>`), or with ``judge`` the judged call
    (:func:`judged_function`), mapped over ``size`` samples and C-compiled where possible. Pure
    (every call has its own buffers and memory), so it is kept in :mod:`cdpr.cache` under the
    robot's content and the actuator's name and shared by every call object and thread.
    """
    def build() -> tuple[ca.Function, bool]:
        if judge is not None:
            return judged_function(model, mode, method, *judge, size=size, compiled=compiled)
        f = model.solve_and_check(mode, method)
        if size > 1:
            f = f.map(size)
        fc = compile_function(f) if compiled else None
        return (fc, True) if fc is not None else (f, False)

    key = ("actuator.solve_function", model.robot.fingerprint, model.actuator.name, mode, method,
           size, bool(compiled), judge)
    return cache.cached(key, build)


class SolveCall:
    """A solve-and-check Function of one mode with its own input/output buffers.

    Parameters
    ----------
    model
        The actuator's symbolic model.
    mode
        ``"predict"``, ``"estimate"`` or ``"inverse"``.
    method
        Rootfinder plugin (``"newton"``, ``"fast_newton"``, ``"kinsol"``).
    size
        Samples per call (``Function.map``).
    compiled
        C-compile the Function when the plugin supports code generation (``fast_newton``) and a
        compiler is present; otherwise the interpreted Function is used (:attr:`compiled` says).
    judge
        ``(tol, sensor_sigma, n_sigma)``: also judge each sample in the call
        (:func:`judged_function`), filling :attr:`row` and :attr:`flag`.

    Attributes
    ----------
    x0, p
        Input buffers: guesses (size, nx) and parameters ``[pose(12), given]`` (size, np).
    x, w, r
        Output buffers: solutions (size, nx), full states (size, 8), all residuals (size, 7).
    row, flag
        Judged calls only: result rows (size, :data:`~cdpr.actuator.results.ROW_SIZE`) and
        verdicts (size, 1), else None.
    trigger
        The Function's buffer evaluation itself (no argument): :meth:`eval` without its Python
        frame, for a caller's hot loop.
    pose
        The pose vector (an array object) whose values the first row of :attr:`p` holds, for a
        caller that stores the pose only when it changes (:meth:`judged_row`); None when
        unknown (any other store resets it).

    Notes
    -----
    One call at a time: :meth:`__call__` holds the instance's lock while it fills the inputs,
    evaluates and copies the outputs, so a call object shared between threads is safe; the
    solvers keep one per thread anyway (:meth:`ActuatorCore.call
    <cdpr.actuator.core.ActuatorCore.call>`). The Function is shared (:func:`solve_function`).
    """

    def __init__(self, model: ActuatorModel, mode: str, method: str = "newton", *, size: int = 1,
                 compiled: bool = False, judge: tuple[float, float, float] | None = None
                 ) -> None:
        m = MODES[model.mode(mode).name]
        self.row: np.ndarray | None = None
        self.flag: np.ndarray | None = None
        outputs = []
        self.function, self.compiled = solve_function(model, m.name, method, size=size,
                                                      compiled=compiled, judge=judge)
        if judge is not None:
            self.row, self.flag = np.zeros((size, ROW_SIZE)), np.zeros((size, 1))
            outputs = [self.row, self.flag]
        self.mode, self.method, self.size = m.name, method, size
        self.x0 = np.zeros((size, len(m.unknowns)))
        self.p = np.zeros((size, 12 + len(m.given)))
        self.x = np.zeros((size, len(m.unknowns)))
        self.w = np.zeros((size, len(STATE)))
        self.r = np.zeros((size, len(EQUATIONS)))
        self._buf, self.trigger = self.function.buffer()
        for i, a in enumerate((self.x0, self.p)):
            self._buf.set_arg(i, memoryview(a))
        for i, a in enumerate((self.x, self.w, self.r, *outputs)):
            self._buf.set_res(i, memoryview(a))
        self._lock = threading.Lock()
        self.pose: np.ndarray | None = None  # the pose row last stored by a warm solve
        self._views = (self.x0[0], self.p[0, :12], self.p[0, 12:],
                       None if self.row is None else self.row[0])

    def eval(self) -> None:
        """Evaluate in place: read :attr:`x0`, :attr:`p`, write :attr:`x`, :attr:`w`, :attr:`r`.

        For a caller that owns this call object (one thread) and fills the buffers itself.
        """
        self.trigger()

    def __call__(self, X0: np.ndarray, P: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Solve ``k <= size`` samples from guesses ``X0`` (k, nx) at parameters ``P`` (k, np).

        Returns copies of the solutions (k, nx), full states (k, 8) and residuals (k, 7). Rows
        beyond ``k`` (when ``k < size``) repeat the first sample and are discarded.
        """
        with self._lock:
            k = self._solve(X0, P)
            return self.x[:k].copy(), self.w[:k].copy(), self.r[:k].copy()

    def judged_rows(self, X0: np.ndarray, P: np.ndarray) -> np.ndarray:
        """Judged calls: solve ``k <= size`` samples (as :meth:`__call__`); a copy of their rows.

        Returns the (k, :data:`~cdpr.actuator.results.ROW_SIZE`) result rows.
        """
        with self._lock:
            k = self._solve(X0, P)
            return self.row[:k].copy()  # type: ignore[index]

    def _solve(self, X0: np.ndarray, P: np.ndarray) -> int:
        """Store ``k`` samples (the first repeated beyond them), evaluate, return ``k`` (locked)."""
        X0, P = np.atleast_2d(X0), np.atleast_2d(P)
        k = X0.shape[0]
        self.x0[:k], self.p[:k] = X0, P
        self.pose = None  # the pose row is overwritten: a warm solve must store its own
        if k < self.size:
            self.x0[k:], self.p[k:] = X0[0], P[0]
        self.trigger()
        return k

    def judged_row(self, x0: np.ndarray, p: np.ndarray, given: np.ndarray | None = None
                   ) -> np.ndarray:
        """Judged calls: solve one sample and return a read-only copy of its result row.

        ``p`` is the parameter row ``[pose(12), given]``, or, with ``given``, the pose's 12
        values alone (stored only when they are another array than the last call's).
        """
        x0_, pose_, given_, row_ = self._views
        with self._lock:
            x0_[:] = x0
            if given is None:
                self.p[0] = p
                self.pose = None
            else:
                if p is not self.pose:
                    pose_[:] = p
                    self.pose = p
                given_[:] = given
            self.trigger()
            row = row_.copy()
        row.setflags(write=False)
        return row
