"""A warm-started solve for control loops: the solve call's own buffers, judged in the call.

:class:`BufferedSolver` drives one size-1 judged :class:`~cdpr.actuator.call.SolveCall`
(C-compiled ``fast_newton`` by default) in place: each :meth:`~BufferedSolver.solve` writes the
inputs into the call's buffers, evaluates (the solve, every residual, the validity checks and one
verdict, all in the compiled call), and warm-starts the next call from the solution. Python does
one store per input, one call, one read of the verdict and one copy of the solution.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from cdpr.actuator.batch import characteristic_guesses
from cdpr.actuator.call import NOT_FINITE, VALID, SolveCall
from cdpr.actuator.core import ActuatorCore
from cdpr.actuator.results import EquilibriumResult
from cdpr.actuator.start import cold_start
from cdpr.errors import InvalidInputError, UnreachableError
from cdpr.pose import Pose

__all__ = ["BufferedSolver"]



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
        When a warm-started solve fails a validity check (a warm start can follow a wrong branch
        once a noisy reading has pushed it there, and stay on it; a wrong root shows as a slack
        cable, EE2 off balance, eq. 6 or eq. 29 violated, or the spring out of its range), solve
        the same sample again from the characteristic curve's guess
        (:func:`~cdpr.actuator.batch.characteristic_guesses`, the batch's start, one
        interpolation) and, if that fails too and the previous sample was valid, from a full
        cold start (:func:`~cdpr.actuator.start.cold_start`, milliseconds): at most one cold
        start per run of invalid samples (each invalid sample costs one more call and an
        interpolation, ~50 us). Default True; False: one call per solve, whatever its verdict
        (the latency of every solve is then bounded by one call; check :attr:`valid`).

    Notes
    -----
    :meth:`solve` returns a view of the call's solution buffer (copy it to keep it). Every
    validity check of :data:`~cdpr.actuator.results.VALIDITY_FLAGS` is evaluated inside the call:
    :attr:`valid` tells whether the last solve passed them all, :meth:`result` gives the full
    checked :class:`~cdpr.actuator.results.EquilibriumResult` (and its ``reasons()`` why not). A
    solution with a non-finite state or residual never seeds the next solve (that one cold-starts
    instead); with ``recover`` (default) a non-physical warm solve is redone cold. Not for
    sharing between threads: give each thread its own BufferedSolver (the solver
    itself may be shared).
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
        self._warm = False
        self._on = True  # the last solve was valid
        self.solve = self._solver()  # the specialised closure (the method documents it)
        self.set_pose(pose)

    def _solver(self) -> Callable[..., np.ndarray]:
        x0, p, x, flag, ev = self._x0, self._p, self._x, self._flag, self.call.eval
        n, me, recover = self._n_given, self, self.recover
        def cold() -> None:
            x0[:] = cold_start(me.solver, me.mode, p[12:], Pose.from_vector(p[:12]))
            me._warm = True

        def again() -> None:
            """The same sample from the characteristic's guess, then (once per bad run) cold."""
            was_on = me._on
            x0[:] = characteristic_guesses(me.solver, me.mode, p[None, 12:], p[None])[0]
            ev()
            if flag[0] == VALID:
                return
            if not was_on:
                return
            try:
                cold()
            except UnreachableError:
                return
            ev()

        def retry() -> bool:  # invalid: maybe off the branch
            return recover and flag[0] != VALID

        def solve(*given: float) -> np.ndarray:
            if len(given) != n:
                raise InvalidInputError("given", given, f"{n} value(s) for {me.mode}")
            for k in range(n):
                p[12 + k] = given[k]
            warm = me._warm
            if not warm:
                cold()
            ev()
            if warm and retry():  # maybe off the branch
                again()
            me._on = flag[0] == VALID
            if flag[0] != NOT_FINITE:  # the call's verdict: a NaN must not seed the next solve
                x0[:] = x
            else:
                me._warm = False
            return x

        def solve1(*given: float) -> np.ndarray:  # one input (predict, inverse): no loop
            if len(given) != 1:
                raise InvalidInputError("given", given, f"1 value for {me.mode}")
            p[12] = given[0]
            warm = me._warm
            if not warm:
                cold()
            ev()
            if warm and retry():
                again()
            me._on = flag[0] == VALID
            if flag[0] != NOT_FINITE:
                x0[:] = x
            else:
                me._warm = False
            return x

        solve.__doc__ = solve1.__doc__ = BufferedSolver.solve.__doc__
        return solve1 if n == 1 else solve

    @property
    def out(self) -> np.ndarray:
        """The last solution (view of the call's buffer)."""
        return self._x

    @property
    def valid(self) -> bool:
        """Whether the last solve passed every validity check (judged inside the call)."""
        return bool(self._flag[0] == VALID)

    def set_pose(self, pose: Pose | None = None) -> None:
        """Set EE1's pose for the following solves (the next solve cold-starts)."""
        self._p[:12] = self.solver.check_pose(pose).as_vector()
        self._warm = False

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
        row = self.call.row[0].copy()
        row.setflags(write=False)
        return EquilibriumResult.from_row(row, method="buffered", mode=self.mode, time_s=0.0)
