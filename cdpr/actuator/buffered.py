"""A warm-started solve for control loops: the solve call's own buffers, no copies, no checks.

:class:`BufferedSolver` drives one size-1 :class:`~cdpr.actuator.call.SolveCall` (C-compiled
``fast_newton`` by default) in place: each :meth:`~BufferedSolver.solve` writes the inputs into
the call's buffers, evaluates, and warm-starts the next call from the solution.
"""

from __future__ import annotations

import numpy as np

from cdpr.actuator.call import SolveCall
from cdpr.actuator.core import ActuatorCore
from cdpr.actuator.model import MODES
from cdpr.actuator.results import EquilibriumResult
from cdpr.actuator.start import cold_start
from cdpr.errors import InvalidInputError
from cdpr.pose import Pose

__all__ = ["BufferedSolver"]


class BufferedSolver:
    """A warm-started solve-and-check call with preallocated buffers, for repeated single solves.

    Parameters
    ----------
    solver
        The :class:`~cdpr.actuator.solver.ActuatorSolver` (or any core).
    mode
        ``"predict"``, ``"estimate"`` or ``"inverse"``.
    method
        Rootfinder plugin; ``"fast_newton"`` (default) also code-generates.
    compiled
        Use the C-compiled call when a compiler is present.
    pose
        EE1's pose (default: the model's); change it with :meth:`set_pose`.

    Notes
    -----
    :meth:`solve` returns a view of the call's solution buffer (copy it to keep it) and does
    **not** run the validity checks: it is the inner loop of a controller that already knows it
    stays in the valid range. :meth:`result` checks the last solve. Not for sharing between
    threads: give each thread its own BufferedSolver (the solver itself may be shared).
    """

    def __init__(self, solver: ActuatorCore, mode: str = "predict", *,
                 method: str = "fast_newton", compiled: bool = True, pose: Pose | None = None
                 ) -> None:
        self.solver = solver
        self.mode = solver.check_mode(mode).name
        self.call = SolveCall(  # its own call and buffers, not the solver's shared one
            solver.model, self.mode, method, compiled=compiled)
        self.compiled = self.call.compiled
        self.method = method
        self._x0, self._p, self._x = self.call.x0[0], self.call.p[0], self.call.x[0]
        self._eval = self.call.eval  # one attribute lookup less per solve
        self._n_given = self._p.size - 12
        self._ilE = MODES[self.mode].x("lE") if self.mode != "inverse" else MODES[self.mode].x("lB0")
        self._warm = False
        self.set_pose(pose)

    @property
    def out(self) -> np.ndarray:
        """The last solution (view of the call's buffer)."""
        return self._x

    def set_pose(self, pose: Pose | None = None) -> None:
        """Set EE1's pose for the following solves (the next solve cold-starts)."""
        self._p[:12] = self.solver.check_pose(pose).as_vector()
        self._warm = False

    def solve(self, *given: float) -> np.ndarray:
        """Solve for the mode's inputs (``lB0``; ``lA, lB0``; or ``lE``), warm-started.

        Returns
        -------
        numpy.ndarray
            The mode's unknowns (view of the solution buffer).
        """
        if len(given) != self._n_given:
            raise InvalidInputError("given", given, f"{self._n_given} value(s) for {self.mode}")
        p = self._p
        for k, v in enumerate(given):  # scalar stores: cheaper than a slice from a tuple
            p[12 + k] = v
        if not self._warm:
            self._x0[:] = cold_start(self.solver, self.mode, p[12:], Pose.from_vector(p[:12]))
            self._warm = True
        self._eval()
        x = self._x
        if x[self._ilE] == x[self._ilE]:  # not NaN: a NaN solution must not seed the next solve
            self._x0[:] = x
        else:
            self._warm = False
        return x

    def result(self) -> EquilibriumResult:
        """The checked :class:`~cdpr.actuator.results.EquilibriumResult` of the last solve."""
        c = self.call
        return self.solver.assemble(self.mode, c.x.copy(), c.p.copy(), np.array([True]),
                                    np.array([-1]), method="buffered", time_s=0.0, single=True,
                                    W=c.w.copy(), R_all=c.r.copy())
