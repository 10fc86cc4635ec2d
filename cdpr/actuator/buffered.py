"""A warm-started solve for control loops: the solve call's own buffers, judged in the call.

:class:`BufferedSolver` drives one size-1 judged :class:`~cdpr.actuator.call.SolveCall`
(C-compiled ``fast_newton`` by default) in place: each :meth:`~BufferedSolver.solve` writes the
inputs into the call's buffers, evaluates (the solve, every residual, the validity checks and one
verdict, all in the compiled call), and warm-starts the next call from the solution. Python does
one store per input, one call, one read of the verdict and one copy of the solution. A sample
whose warm start cannot be trusted starts, as in the batch, from the characteristic's guess,
interpolated in a table built once per robot content, tolerance and mode (:mod:`cdpr.cache`; the
characteristic is computed on the first BufferedSolver of an equal robot). Its call object and
buffers are its own; the compiled Function is shared.
"""

from __future__ import annotations

from bisect import bisect_right
from collections.abc import Callable

import numpy as np

from cdpr.actuator.batch import characteristic_guesses, seedable
from cdpr.actuator.call import NOT_FINITE, VALID, SolveCall
from cdpr.actuator.core import ActuatorCore
from cdpr.actuator.results import EquilibriumResult, row_index
from cdpr.actuator.start import characteristic, cold_start
from cdpr.errors import InvalidInputError, UnreachableError
from cdpr.pose import Pose

__all__ = ["BufferedSolver"]


_CONVERGED, _TB, _TD, _ROD = (row_index(n) for n in ("converged", "tension_B", "tension_D",
                                                       "rod_residual"))


def _curve_table(solver: ActuatorCore, mode: str) -> tuple[np.ndarray, np.ndarray]:
    """The characteristic's guesses at its own abscissae, at the model's pose (cached).

    Returns ``(q, X)``: the abscissae (lB0, or lE for the inverse) [m], ascending and unique, and
    :func:`~cdpr.actuator.batch.characteristic_guesses` at each (N, nx). The guesses are piecewise
    linear in q with their knots among these abscissae, so a linear interpolation of this table
    is :func:`characteristic_guesses` itself (to rounding), without its numpy work per call.
    """
    def build() -> tuple[np.ndarray, np.ndarray]:
        curve = characteristic(solver, None)
        r, ok = curve.result, curve.usable
        q = np.unique(np.asarray(r.lE if mode == "inverse" else r.lB0, dtype=float)[ok])
        G = np.column_stack([np.zeros_like(q), q]) if mode == "estimate" else q[:, None]
        P = np.column_stack([np.tile(solver.robot.pose.as_vector(), (q.size, 1)), G])
        X = characteristic_guesses(solver, mode, G, P)
        q.setflags(write=False)
        X.setflags(write=False)
        return q, X

    return solver.cached(("buffered-curve-table", mode), build, judged=False)


class BufferedSolver:
    """A warm-started, judged solve call with preallocated buffers, for repeated single solves.

    Parameters
    ----------
    solver
        The :class:`~cdpr.actuator.solver.ActuatorSolver` (or any core); its tolerances judge.
    mode
        ``"predict"``, ``"estimate"`` or ``"inverse"``.
    method
        Rootfinder plugin; ``"fast_newton"`` (default) also code-generates.
    compiled
        Use the C-compiled call when a compiler is present.
    pose
        EE1's pose (default: the model's); change it with :meth:`set_pose`.
    recover
        Solve like the batch wherever the warm start cannot be trusted (default True). A valid
        previous sample seeds the next solve (one call). The first sample after
        :meth:`set_pose`, every sample after an invalid one, and a warm solve that fails a
        validity check (a warm start can follow a wrong branch once a noisy reading has pushed
        it there; a wrong root shows as a slack cable, EE2 off balance, eq. 6 or eq. 29
        violated, or the spring out of its range) are solved from the batch's start, the
        characteristic curve's guess (:func:`~cdpr.actuator.batch.characteristic_guesses`,
        interpolated in a table cached per robot content, about a microsecond), and, where the batch
        retries (not converged, a cable slack, EE2's rod balance off by more than
        :data:`~cdpr.actuator.batch.WARM_START_ROD_FRACTION` of its weight), from a cold start
        (:func:`~cdpr.actuator.start.cold_start`, milliseconds). So outside a run of valid
        samples the verdicts are the batch's by construction. False: one call per solve,
        warm from the previous finite solution (from the curve's guess when there is none),
        whatever its verdict (check :attr:`valid`).

    Notes
    -----
    :meth:`solve` returns a view of the call's solution buffer (copy it to keep it). Every
    validity check of :data:`~cdpr.actuator.results.VALIDITY_FLAGS` is evaluated inside the call:
    :attr:`valid` tells whether the last solve passed them all, :meth:`result` gives the full
    checked :class:`~cdpr.actuator.results.EquilibriumResult` (and its ``reasons()`` why not). A
    solution with a non-finite state or residual never seeds the next solve. Not for sharing
    between threads: give each thread its own BufferedSolver (the solver itself may be shared).
    ``iterations`` of :meth:`result` is -1: the compiled call does not report them.
    """

    def __init__(self, solver: ActuatorCore, mode: str = "predict", *,
                 method: str = "fast_newton", compiled: bool = True, pose: Pose | None = None,
                 recover: bool = True) -> None:
        self.solver = solver
        self.mode = solver.check_mode(mode).name
        self.call = SolveCall(  # its own call and buffers, not the solver's shared one
            solver.model, self.mode, method, compiled=compiled,
            judge=(solver.tol, solver.sensor_sigma, solver.n_sigma))
        self.compiled = self.call.compiled
        self.method = method
        self.recover = bool(recover)
        self._x0, self._p, self._x = self.call.x0[0], self.call.p[0], self.call.x[0]
        self._flag = self.call.flag[0]
        self._n_given = self._p.size - 12
        self._q, self._X0 = _curve_table(solver, self.mode)
        self._keys = self._q.tolist()
        self._rows: list[list[float]] = []  # the table at this pose, and its slopes per interval
        self._slopes: list[list[float]] = []
        self._pose_row: np.ndarray | None = None
        self._seed = False  # x0 holds a solution fit to warm-start the next solve
        self.n_curve_starts = 0
        """Solves started from the characteristic's guess so far (diagnostics)."""
        self.n_cold_starts = 0
        """Solves started from a cold start so far (diagnostics)."""
        self.solve = self._solver()  # the specialised closure (the method documents it)
        self.set_pose(pose)

    def _solver(self) -> Callable[..., np.ndarray]:
        # memoryviews of the call's buffers (item and slice stores without numpy's per-call
        # cost), the call's trigger (no Python frame around it); every name the common path
        # reads is a local of this closure, none an attribute or a global
        x0, p, x, ev = memoryview(self._x0), memoryview(self._p), memoryview(self._x), \
            self.call.trigger
        flag, row, out, valid = memoryview(self._flag), memoryview(self.call.row[0]), self._x, \
            VALID
        n, nx, me, recover = self._n_given, self._x0.size, self, self.recover
        keys, last, iq = self._keys, len(self._keys) - 1, 11 + n  # iq: p's index of lB0 or lE
        a, estimate = self.solver.actuator, self.mode == "estimate"
        lo, hi, lA0 = *a.spring_range, a.lA0
        cols = range(nx)

        def reading_ok() -> bool:
            """False when the sensor's reading alone leaves the spring's linear range.

            Estimation only (lA is given): then no root is valid (``spring_linear`` fails
            whatever the state), so a cold start cannot change the verdict and is skipped.
            """
            return not estimate or lo <= p[12] - lA0 <= hi

        def interpolate(q: float, out: memoryview) -> None:
            """Write the characteristic's guess at q (lB0, or lE for the inverse) [m] into out."""
            i = bisect_right(keys, q) - 1
            if i < 0 or i >= last:
                xi = me._rows[0 if i < 0 else last]
                for j in cols:
                    out[j] = xi[j]
            else:
                xi, si, d = me._rows[i], me._slopes[i], q - keys[i]
                for j in cols:
                    out[j] = xi[j] + si[j] * d

        def curve() -> None:
            """x0 = the characteristic's guess at this sample (the batch's start)."""
            interpolate(p[iq], x0)
            me.n_curve_starts += 1

        self._interpolate = interpolate

        def batch_way() -> None:
            """Solve the sample as the batch does: from the curve, retried cold where it does."""
            curve()
            ev()
            if recover and not seedable(me.solver, row[_CONVERGED] != 0.0, row[_TB], row[_TD],
                                        row[_ROD]) and reading_ok():
                try:
                    x0[:] = memoryview(cold_start(me.solver, me.mode, me._p[12:],
                                                  Pose.from_vector(me._p[:12])))
                except UnreachableError:
                    return
                me.n_cold_starts += 1
                ev()

        def store(given: tuple[float, ...]) -> None:
            if len(given) != n:
                raise InvalidInputError("given", given, f"{n} value(s) for {me.mode}")
            try:
                for k in range(n):
                    p[12 + k] = given[k]
            except TypeError:  # not a Python or numpy float: numpy converts it
                try:
                    me._p[12:] = given
                except (TypeError, ValueError):
                    raise InvalidInputError("given", given, f"{n} number(s) [m] for {me.mode}"
                                            ) from None

        two = n == 2

        def solve(*given: float) -> np.ndarray:
            try:  # unpacking checks the count (ValueError), the memoryview the type (TypeError)
                if two:
                    p[12], p[13] = given
                else:
                    p[12], = given
            except (TypeError, ValueError):
                store(given)  # numpy converts, or the typed error
            if me._seed:
                ev()
                if flag[0] == valid:  # the common case: one call
                    x0[:] = x
                    return out
                if recover:  # warm, maybe off the branch: as the batch
                    batch_way()
            else:
                batch_way()
            f = flag[0]
            me._seed = f == valid if recover else f != NOT_FINITE  # NaN must not seed
            if me._seed:
                x0[:] = x
            return out

        solve.__doc__ = BufferedSolver.solve.__doc__
        return solve

    def curve_guess(self, value: float) -> np.ndarray:
        """The start of a solve without a trusted warm start: the characteristic's guess.

        Equal (to rounding) to :func:`~cdpr.actuator.batch.characteristic_guesses` at this
        solver's pose, read from its table.

        Parameters
        ----------
        value
            lB0 (predict, estimate) or lE (inverse) [m].

        Returns
        -------
        numpy.ndarray
            The mode's unknowns (a new array).
        """
        out = np.empty(self._x0.size)
        self._interpolate(float(value), memoryview(out))
        return out

    @property
    def out(self) -> np.ndarray:
        """The last solution (view of the call's buffer)."""
        return self._x

    @property
    def valid(self) -> bool:
        """Whether the last solve passed every validity check (judged inside the call)."""
        return bool(self._flag[0] == VALID)

    def set_pose(self, pose: Pose | None = None) -> None:
        """Set EE1's pose for the following solves (the next one starts from the curve's guess).

        The characteristic's guesses move with EE1's point A
        (:func:`~cdpr.actuator.batch.characteristic_guesses`); the shift is taken from it.
        """
        row = self.solver.check_pose(pose).as_vector()
        self._p[:12] = row
        self._seed = False
        if self._pose_row is None or not np.array_equal(row, self._pose_row):
            q, X0 = self._q, self._X0
            G = np.array([[0.0, q[0]]]) if self.mode == "estimate" else q[:1, None]
            shift = characteristic_guesses(self.solver, self.mode, G, np.c_[row[None], G])[0] \
                - X0[0]
            X = X0 + np.r_[shift[:3], np.zeros(X0.shape[1] - 3)]
            self._rows = X.tolist()
            self._slopes = (np.diff(X, axis=0) / np.diff(q)[:, None]).tolist() if q.size > 1 \
                else []
            self._pose_row = row

    def solve(self, *given: float) -> np.ndarray:  # replaced per instance by _solver()
        """Solve for the mode's inputs (``lB0``; ``lA, lB0``; or ``lE``), warm-started.

        Returns
        -------
        numpy.ndarray
            The mode's unknowns (view of the solution buffer); :attr:`valid` judges them.

        Raises
        ------
        InvalidInputError
            For a wrong number of inputs.
        """
        return self._solver()(*given)

    def result(self) -> EquilibriumResult:
        """The checked :class:`~cdpr.actuator.results.EquilibriumResult` of the last solve."""
        return EquilibriumResult.from_row(self.call.row[0].tobytes(), method="buffered",
                                          mode=self.mode, time_s=0.0, valid=self.valid)
