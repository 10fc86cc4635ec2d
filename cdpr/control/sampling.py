"""Whether a sample period can control the plant: two rules, checked before a run.

A sampled loop holds the winch speed for ``dt`` between samples (zero-order hold). Two rules
follow from the plant's dynamics; a period breaking either is refused with
:class:`~cdpr.errors.InvalidInputError` on ``dt`` before anything is simulated.

1. **The sampled winch loop is stable** (checked by :class:`~cdpr.control.options.ControlOptions`).
   The winch is an exact integrator in the plant (``d lB0 / dt = u``), so with the hold its
   sampled loop is exact: ``lB0_{k+1} = lB0_k + dt u_k`` with the PID
   ``u_k = kp e_k + I_k - kd (lB0_k - lB0_{k-1}) / dt``, ``I_{k+1} = I_k + ki dt e_k``. In the
   deviations ``s = [lB0_k, lB0_{k-1}, I_k]``::

       s_{k+1} = [[1 - kp dt - kd, kd, dt], [1, 0, 0], [-ki dt, 0, 1]] s_k

   and the loop is stable iff the spectral radius of that matrix is <= 1 (:func:`winch_radius`; 1
   is the held integrator of zero gains).
   With the defaults (kp = 40 1/s, ki = 200 1/s^2, kd = 0) that is ``dt < 0.0586 s``: at
   ``dt = 0.1 s`` the radius is 2.41 (the limits then turn the divergence into a limit cycle),
   at 0.5 s it is 16.1.
2. **The sampling theorem on the plant's modes** (checked by
   :func:`cdpr.control.simulate.simulate_control`). Every mode ``lambda`` of the plant linearised
   at rest (the dynamics' Jacobian, :func:`plant_modes`, at the reference's first and last winch
   lengths) either settles within one sample (decays below 1 %: ``-Re(lambda) dt >= ln 100``)
   or, if it oscillates, is sampled more than twice per period of its damped oscillation:
   ``|Im(lambda)| dt < pi``. On sensors2018 with the default damping, EE2's mode on the rod is
   ``-9.5 +- 22.6j`` 1/s, so ``dt < 0.139 s`` unless ``dt >= 0.48 s``; node C's fast modes
   (``|lambda| ~ 250-7300`` 1/s) settle within any period above 1 ms.
"""

from __future__ import annotations

import math
from typing import Any

import casadi as ca
import numpy as np

from cdpr.errors import InvalidInputError

__all__ = ["SETTLED", "check_modes", "plant_modes", "winch_bound", "winch_radius", "winch_stable"]

#: A mode settles within a sample when it decays by this factor, ``exp(Re(lambda) dt)`` [-].
SETTLED = 0.01


def winch_radius(kp: float, ki: float, kd: float, dt: float) -> float:
    """Spectral radius of the sampled winch loop (rule 1 of the module docstring) [-].

    Parameters
    ----------
    kp, ki, kd
        The winch's PID gains [1/s, 1/s^2, -].
    dt
        Sample period [s].
    """
    A = np.array([[1.0 - kp * dt - kd, kd, dt], [1.0, 0.0, 0.0], [-ki * dt, 0.0, 1.0]])
    return float(np.max(np.abs(np.linalg.eigvals(A))))


def winch_bound(kp: float, ki: float, kd: float, dt_max: float = 10.0) -> float:
    """The largest period [s] below which the sampled winch loop is stable (bisection, 1e-6 s).

    ``inf`` when the loop is stable at every period up to ``dt_max`` (e.g. no gains).
    """
    if winch_stable(kp, ki, kd, dt_max):
        return math.inf
    lo, hi = 0.0, dt_max
    while hi - lo > 1e-6:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if winch_stable(kp, ki, kd, mid) else (lo, mid)
    return lo


def winch_stable(kp: float, ki: float, kd: float, dt: float) -> bool:
    """Rule 1: the sampled winch loop's spectral radius is <= 1 (to 1e-9)."""
    return winch_radius(kp, ki, kd, dt) <= 1.0 + 1e-9


def plant_modes(dynamics: Any, lB0: float, lE: float, C: np.ndarray, pose: np.ndarray
                ) -> np.ndarray:
    """Eigenvalues [1/s] of the plant linearised at rest at a static equilibrium, winch held.

    Parameters
    ----------
    dynamics
        The plant's :class:`cdpr.dynamics.model.ActuatorDynamics`.
    lB0, lE, C
        The winch length [m] and the static equilibrium there (EE2's lE [m], node C [m]).
    pose
        EE1's pose (12,).
    """
    x, u, p = ca.SX.sym("x", 9), ca.SX.sym("u"), ca.SX.sym("p", 12)
    jac = ca.Function("plant_jacobian", [x, u, p], [ca.jacobian(dynamics.rhs(x, u, p), x)])
    A = np.array(jac(dynamics.rest_state(lB0, lE, C), 0.0, pose))
    return np.linalg.eigvals(A)


def check_modes(modes: np.ndarray, dt: float) -> None:
    """Refuse ``dt`` if a mode neither settles within a sample nor is sampled twice per period.

    Raises
    ------
    InvalidInputError
        On ``dt``, naming the mode and the largest admissible period.
    """
    settle = -math.log(SETTLED)
    for lam in modes:
        re, im = float(np.real(lam)), abs(float(np.imag(lam)))
        if im == 0.0 or -re * dt >= settle:
            continue
        if im * dt >= math.pi:
            raise InvalidInputError(
                "dt", dt, f"a period that samples the plant's mode {re:.4g} +- {im:.4g}j 1/s more "
                f"than twice per period (dt < pi / {im:.4g} = {math.pi / im:.4g} s; it settles "
                f"within a sample only for dt >= {settle / -re:.4g} s): the loop cannot see it "
                "(sampling theorem)" if re < 0 else f"a period below pi / {im:.4g} s")
