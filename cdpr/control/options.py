"""Options of the closed-loop control of EE2 (gains, sample period, winch limits, anti-windup)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from cdpr.control.sampling import winch_bound, winch_radius, winch_stable
from cdpr.errors import InvalidInputError
from cdpr.estimation.gating import check_outliers, gate_threshold

__all__ = ["ANTI_WINDUP", "ControlOptions"]

#: Anti-windup schemes of both integrators: back-calculation, clamping (conditional
#: integration) or none (for comparison).
ANTI_WINDUP = ("back-calculation", "clamping", "none")


@dataclass(frozen=True)
class ControlOptions:
    """Gains, limits and timing of the cascade controller (SI units).

    Outer loop (EE2): a PI on the EKF's lE error, ``c = kp_outer e + ki_outer int(e)`` [m], mapped
    to the winch through the model's local sensitivity: ``lB0_ref = lB0_ff + (d lB0 / d lE) c``.
    Inner loop (the winch's PID on lB0, the prototype's): ``u = u_ff + kp_winch (lB0_ref - lB0)
    + ki_winch int(lB0_ref - lB0) - kd_winch d lB0/dt`` [m/s], then the speed and acceleration
    limits.

    Attributes
    ----------
    dt
        Sample period of the loop [s] (readings, filter, controller; zero-order hold on the winch
        speed between samples). Refused when the sampled winch loop is unstable with the winch
        gains (:mod:`cdpr.control.sampling`, rule 1: ``dt < 0.0586 s`` with the defaults); the
        plant's modes are checked by :func:`~cdpr.control.simulate.simulate_control` (rule 2).
    hold
        Time simulated after the ramp, the reference held [s].
    kp_outer, ki_outer
        Outer PI gains: proportional [-] and integral [1/s] on the lE error.
    kp_winch, ki_winch, kd_winch
        The winch's PID on lB0: [1/s], [1/s^2] and [-] (derivative on the measurement).
    v_max
        Winch speed limit ``|d lB0/dt|`` [m/s]. The default 0.25 m/s differs on purpose from the
        planner's :class:`cdpr.planning.results.WinchLimits` (0.05 m/s, a planning envelope for
        the paper's 18 mm/s experiment): the closed loop must pass the issue's 5x speed (90 mm/s
        of EE2 needs ~170 mm/s of winch) plus the feedback's corrections. Neither is a datasheet
        value; give the real motor's limits to both.
    a_max
        Winch acceleration limit ``|d^2 lB0/dt^2|`` [m/s^2] (default 5, the planner's 0.5: same
        reason as ``v_max``).
    tension_max
        Winch cable tension limit tB [N]; None: the actuator's ``tension_max`` (95 N).
    anti_windup
        One of :data:`ANTI_WINDUP`, for both integrators.
    tracking_time
        Back-calculation time constant [s] (the integrator is pulled back towards the saturated
        output at rate ``(sat - raw) / tracking_time``).
    q_e
        The EKF's random walk of EE2's departure from the static model, per sample [m].
    gate, outliers
        The EKF's innovation gate (probability of passing a consistent reading) and what it does
        with a reading beyond it (:mod:`cdpr.estimation.gating`; default ``"inflate"``: the loop
        keeps de-weighted readings during fast transients rather than dropping them).
    """

    dt: float = 0.01
    hold: float = 0.5
    kp_outer: float = 0.3
    ki_outer: float = 3.0
    kp_winch: float = 40.0
    ki_winch: float = 200.0
    kd_winch: float = 0.0
    v_max: float = 0.25
    a_max: float = 5.0
    tension_max: float | None = None
    anti_windup: str = "back-calculation"
    tracking_time: float = 0.05
    q_e: float = 2e-5
    gate: float = 0.9999
    outliers: str = "inflate"

    def __post_init__(self) -> None:
        for name in ("dt", "v_max", "a_max", "tracking_time", "q_e"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise InvalidInputError(name, v, "a finite number > 0")
        for name in ("hold", "kp_outer", "ki_outer", "kp_winch", "ki_winch", "kd_winch"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise InvalidInputError(name, v, "a finite number >= 0")
        if self.tension_max is not None and not (
                isinstance(self.tension_max, (int, float)) and math.isfinite(self.tension_max)
                and self.tension_max > 0):
            raise InvalidInputError("tension_max", self.tension_max, "a tension > 0 [N] or None")
        if self.anti_windup not in ANTI_WINDUP:
            raise InvalidInputError("anti_windup", self.anti_windup, f"one of {ANTI_WINDUP}")
        gate_threshold(self.gate)
        check_outliers(self.outliers)
        gains = (self.kp_winch, self.ki_winch, self.kd_winch)
        if not winch_stable(*gains, self.dt):
            raise InvalidInputError(
                "dt", self.dt, f"a period at which the sampled winch loop is stable with kp_winch = "
                f"{gains[0]:g}, ki_winch = {gains[1]:g}, kd_winch = {gains[2]:g}: dt < "
                f"{winch_bound(*gains):.4g} s (at {self.dt:g} s its spectral radius is "
                f"{winch_radius(*gains, self.dt):.3g} > 1; cdpr.control.sampling)")
