"""The cascade controller of EE2: outer PI on the estimated lE, the winch's PID on lB0.

One call of :meth:`CascadeController.outer` then :meth:`CascadeController.inner` per sample:

1. outer: ``e = lE_ref - lE_est``, ``c = kp e + I`` [m], ``lB0_raw = lB0_ff + g c`` with ``g = d
   lB0 / d lE`` of the model; the caller's ``limit`` maps ``lB0_raw`` to an admissible command
   (winch tension, EE1's feasibility) and says which limit was active;
2. inner (the winch's own PID): ``u_raw = u_ff + kp (lB0_cmd - lB0) + I_w - kd dlB0/dt``, then
   ``|u| <= v_max`` and ``|u - u_prev| <= a_max dt``.

Anti-windup on both integrators (:data:`cdpr.control.options.ANTI_WINDUP`):

- ``"back-calculation"``: ``dI/dt = ki e + (sat - raw) / T_t`` (the outer loop's in lE units,
  ``(lB0_cmd - lB0_raw) / g``);
- ``"clamping"``: no integration while the output is saturated and the error drives it further;
- ``"none"``: the plain integrators (a saturated loop winds up).

The outer integrator is also held (both schemes) while the winch is at its speed limit in the
direction its error asks for: the inner loop cannot follow a larger command anyway.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from cdpr.control.options import ControlOptions

__all__ = ["CascadeController", "ControlStep"]


@dataclass(frozen=True)
class ControlStep:
    """One sample's command and the limits active on it.

    Attributes
    ----------
    lB0_cmd
        Winch length command after the limits [m].
    u
        Winch speed applied until the next sample [m/s].
    speed_limited, accel_limited
        The speed or acceleration limit clipped ``u``.
    limits
        Names of the limits that changed ``lB0_cmd`` (from the caller's ``limit``).
    """

    lB0_cmd: float
    u: float
    speed_limited: bool
    accel_limited: bool
    limits: tuple[str, ...]


class CascadeController:
    """Outer PI on lE, inner PID on lB0, with speed/acceleration limits and anti-windup.

    Parameters
    ----------
    options
        Gains, limits, sample period and anti-windup scheme.
    """

    def __init__(self, options: ControlOptions) -> None:
        self.options = options
        self.I_outer = 0.0  # [m] of lE
        self.I_winch = 0.0  # [m/s]
        self.u_prev = 0.0
        self.lB0_prev: float | None = None
        self._saturated = 0.0  # sign of the last speed saturation (0: none)

    def outer(self, lE_ref: float, lE_est: float, lB0_ff: float, gain: float,
              limit: Callable[[float], tuple[float, tuple[str, ...]]] | None = None
              ) -> tuple[float, tuple[str, ...]]:
        """The winch length command [m] and the active limits' names.

        Parameters
        ----------
        lE_ref, lE_est
            Desired and estimated lE [m].
        lB0_ff
            Feedforward winch length (the inverse model at ``lE_ref``) [m].
        gain
            ``d lB0 / d lE`` of the model at ``lB0_ff`` [-].
        limit
            Maps a raw command to an admissible one and the names of the limits that changed it.
        """
        o = self.options
        e = lE_ref - lE_est
        raw = lB0_ff + gain * (o.kp_outer * e + self.I_outer)
        cmd, names = (raw, ()) if limit is None else limit(raw)
        dI = o.ki_outer * e * o.dt
        if o.anti_windup != "none":
            # the winch already at its speed limit in the direction this error asks for
            if self._saturated != 0.0 and np.sign(gain * e) == self._saturated:
                dI = 0.0
            if o.anti_windup == "back-calculation":
                dI += (cmd - raw) / gain * o.dt / o.tracking_time if gain != 0 else 0.0
            elif cmd != raw and np.sign(gain * e) == np.sign(raw - cmd):
                dI = 0.0
        self.I_outer += dI
        return cmd, names

    def inner(self, lB0_cmd: float, lB0_meas: float, u_ff: float) -> tuple[float, bool, bool]:
        """The winch speed [m/s] for a command and a winch encoder reading [m].

        Returns ``(u, speed_limited, accel_limited)``.
        """
        o = self.options
        e = lB0_cmd - lB0_meas
        d = 0.0 if self.lB0_prev is None else (lB0_meas - self.lB0_prev) / o.dt
        self.lB0_prev = lB0_meas
        raw = u_ff + o.kp_winch * e + self.I_winch - o.kd_winch * d
        u = float(np.clip(raw, -o.v_max, o.v_max))
        speed_limited = u != raw
        lo, hi = self.u_prev - o.a_max * o.dt, self.u_prev + o.a_max * o.dt
        accel_limited = not lo <= u <= hi
        u = float(np.clip(u, lo, hi))
        dI = o.ki_winch * e * o.dt
        if o.anti_windup == "back-calculation":
            dI += (u - raw) * o.dt / o.tracking_time
        elif o.anti_windup == "clamping" and u != raw and np.sign(e) == np.sign(raw - u):
            dI = 0.0
        self.I_winch += dI
        self._saturated = float(np.sign(raw)) if speed_limited else 0.0
        self.u_prev = u
        return u, speed_limited, accel_limited

    def step(self, lE_ref: float, lE_est: float, lB0_ff: float, gain: float, u_ff: float,
             lB0_meas: float,
             limit: Callable[[float], tuple[float, tuple[str, ...]]] | None = None
             ) -> ControlStep:
        """:meth:`outer` then :meth:`inner` for one sample."""
        cmd, names = self.outer(lE_ref, lE_est, lB0_ff, gain, limit)
        u, sl, al = self.inner(cmd, lB0_meas, u_ff)
        return ControlStep(lB0_cmd=cmd, u=u, speed_limited=sl, accel_limited=al, limits=names)
