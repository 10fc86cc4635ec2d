"""A filter's updates through preallocated buffers: one compiled call per sample, no copy.

The filters' step Function is ``(x, P, z, guess, pose) -> (x+, P+, y, sigma, guess+, nis,
d, gated)`` (:attr:`cdpr.estimation.ekf.QuasiStaticEKF.step`). :class:`FilterStepper` binds it to
two slots of buffers used in turn: an update reads slot ``s`` and writes every output into slot
``1 - s``, and only a good update makes ``1 - s`` current. So a refused update (a reading that is
not finite, or a rootfinder that failed) leaves the stepper exactly as it was: the state,
covariance, guess and the last outputs are those of the update before.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from cdpr.errors import ConvergenceError, InvalidInputError

__all__ = ["FilterStepper"]


class FilterStepper:
    """One filter's updates through preallocated buffers, evaluated in place (one thread).

    Between updates write the readings ``[lB0, lA]`` [m] into :attr:`z` (and EE1's pose into
    :attr:`pose` when it moves); read :attr:`x`, :attr:`P`, :attr:`y`, :attr:`sigma`,
    :attr:`nis`, :attr:`d` and :attr:`gated` after it.

    Parameters
    ----------
    step
        The filter's step Function (see the module docstring).
    """

    def __init__(self, step: ca.Function) -> None:
        def pair(*shape: int) -> tuple[np.ndarray, np.ndarray]:
            return np.zeros(shape), np.zeros(shape)

        nx = step.size1_in(0)
        self._x, self._P, self._guess = pair(nx), pair(nx, nx), pair(7)
        self._y, self._sigma, self._nis, self._d, self._gated = (pair(7), pair(7), pair(1),
                                                                  pair(2), pair(2))
        self.z, self.pose = np.zeros(2), np.zeros(12)
        self._evals = []
        for s in (0, 1):
            buf, ev = step.buffer()
            for i, a in enumerate((self._x[s], self._P[s], self.z, self._guess[s], self.pose)):
                buf.set_arg(i, memoryview(a))  # P is symmetric: its memory order is irrelevant
            for i, a in enumerate((self._x, self._P, self._y, self._sigma, self._guess, self._nis,
                                   self._d, self._gated)):
                buf.set_res(i, memoryview(a[1 - s]))
            self._evals.append((buf, ev))
        self._slot = 0

    def reset(self, x: np.ndarray, P: np.ndarray, guess: np.ndarray, pose: np.ndarray) -> None:
        """Set the state ``x`` [m], covariance ``P`` [m^2], rootfinder guess and EE1's pose."""
        s = self._slot
        self._x[s][:], self._P[s][:], self._guess[s][:] = x, P, guess
        self.pose[:] = pose

    @property
    def x(self) -> np.ndarray:
        """The current state ``[lB0, e, b]`` [m] (after the last update)."""
        return self._x[self._slot]

    @property
    def P(self) -> np.ndarray:
        """The current covariance [m^2]."""
        return self._P[self._slot]

    @property
    def guess(self) -> np.ndarray:
        """The rootfinders' warm start for the next update (predict-mode unknowns)."""
        return self._guess[self._slot]

    @property
    def y(self) -> np.ndarray:
        """The last update's outputs (:data:`cdpr.estimation.ekf.OUTPUTS`) [m, N]."""
        return self._y[self._slot]

    @property
    def sigma(self) -> np.ndarray:
        """Their standard deviations [m, N]."""
        return self._sigma[self._slot]

    @property
    def nis(self) -> np.ndarray:
        """The last update's joint normalised innovation squared (2 dof), shape (1,)."""
        return self._nis[self._slot]

    @property
    def d(self) -> np.ndarray:
        """Per reading ``[lB0, lA]``: its normalised innovation squared (1 dof)."""
        return self._d[self._slot]

    @property
    def gated(self) -> np.ndarray:
        """Per reading ``[lB0, lA]``: 1.0 if it was beyond the gate (rejected or inflated)."""
        return self._gated[self._slot]

    def update(self) -> None:
        """One update on :attr:`z`: one call of the step Function, no copy.

        Raises
        ------
        InvalidInputError
            If a reading in :attr:`z` or EE1's :attr:`pose` is not finite (NaN, inf): refused
            before the call, the stepper unchanged.
        ConvergenceError
            If the update failed (a rootfinder did not converge: non-finite state); the stepper
            is unchanged (the failed outputs are not made current).
        """
        if not (np.isfinite(self.z).all() and np.isfinite(self.pose).all()):
            bad = "pose" if np.isfinite(self.z).all() else "z"
            raise InvalidInputError(bad, getattr(self, bad).tolist(), "finite values (readings "
                                    "[lB0, lA] [m] and EE1's pose); the reading was refused and "
                                    "the filter's state is unchanged")
        self._evals[self._slot][1]()
        nxt = 1 - self._slot
        if not (np.isfinite(self._x[nxt]).all() and np.isfinite(self._P[nxt]).all()):
            raise ConvergenceError(f"the filter update failed at z = {self.z.tolist()} (a "
                                   "rootfinder did not converge); the state is unchanged")
        self._slot = nxt
