"""Desired EE2 motions lE(t) for path planning: ramps, waypoints and the paper's winch sweep."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from cdpr.actuator.results import VALIDITY_FLAGS
from cdpr.errors import ConvergenceError, InvalidInputError

if TYPE_CHECKING:
    from cdpr.actuator.solver import ActuatorSolver
    from cdpr.pose import Pose

__all__ = ["DT", "PAPER_WINCH_SPEED", "LEProfile", "from_waypoints", "paper_sweep", "ramp"]

#: Sample period of the paper's simulation [s] (Section 9: 400 samples every 0.025 s).
DT = 0.025
#: The paper's winch speed [m/s] (Sections 7, 9: lB at about 18 mm/s).
PAPER_WINCH_SPEED = 0.018


# ----------------------------------------------------------------------------------------------
# Profiles lE(t)


@dataclass(frozen=True)
class LEProfile:
    """A desired EE2 motion: time stamps and positions along the rod.

    Attributes
    ----------
    t
        Time stamps [s], strictly increasing, (N,).
    lE
        Desired ``|E D|`` [m], (N,).
    label
        What the profile is (for plots and reports).
    """

    t: np.ndarray
    lE: np.ndarray
    label: str = ""

    def __post_init__(self) -> None:
        t = np.asarray(self.t, dtype=float).ravel()
        lE = np.asarray(self.lE, dtype=float).ravel()
        if t.size < 1 or t.shape != lE.shape:
            raise InvalidInputError("lE", lE.shape, f"one value per time stamp ({t.size}) [m]")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(lE))):
            raise InvalidInputError("lE_profile", "NaN/inf", "finite t [s] and lE [m]")
        if t.size > 1 and np.any(np.diff(t) <= 0):
            raise InvalidInputError("t", t[:5].tolist(), "strictly increasing time stamps [s]")
        for name, v in (("t", t), ("lE", lE)):
            v.setflags(write=False)
            object.__setattr__(self, name, v)

    @property
    def duration(self) -> float:
        """``t[-1] - t[0]`` [s]."""
        return float(self.t[-1] - self.t[0])


def ramp(lE_from: float, lE_to: float, *, speed: float | None = None,
         duration: float | None = None, samples: int | None = None, dt: float = DT) -> LEProfile:
    """EE2 at constant speed from ``lE_from`` to ``lE_to``.

    Parameters
    ----------
    lE_from, lE_to
        Start and end positions along the rod [m].
    speed
        EE2's speed along the rod [m/s] (> 0); exclusive with ``duration``.
    duration
        Duration of the ramp [s] (> 0).
    samples
        Number of samples (>= 2); default: one every ``dt``.
    dt
        Sample period [s] when ``samples`` is not given.

    Raises
    ------
    InvalidInputError
        Neither or both of ``speed`` / ``duration``, non-positive values, ``samples < 2``.
    """
    a, b = _finite("lE_from", lE_from, "m"), _finite("lE_to", lE_to, "m")
    if (speed is None) == (duration is None):
        raise InvalidInputError("speed", speed, "exactly one of speed [m/s] or duration [s]")
    if speed is not None:
        v = _positive("speed", speed, "m/s")
        T = abs(b - a) / v
    else:
        T = _positive("duration", duration, "s")
    if samples is None:
        samples = max(int(np.ceil(T / _positive("dt", dt, "s") - 1e-9)) + 1, 2)
    if not isinstance(samples, (int, np.integer)) or samples < 2:
        raise InvalidInputError("samples", samples, "an integer >= 2")
    t = np.linspace(0.0, T, int(samples))
    return LEProfile(t, a + (b - a) * (t / T if T > 0 else t), f"ramp {a:g} -> {b:g} m")


def from_waypoints(t_waypoints: Sequence[float], lE_waypoints: Sequence[float], *,
                   dt: float = DT, kind: str = "pchip") -> LEProfile:
    """lE(t) interpolated through waypoints, sampled every ``dt``.

    Parameters
    ----------
    t_waypoints
        Waypoint times [s], strictly increasing.
    lE_waypoints
        Waypoint positions along the rod [m].
    dt
        Sample period [s].
    kind
        ``"linear"`` or ``"pchip"`` (shape-preserving cubic: no overshoot beyond the waypoints,
        so the path stays inside the waypoints' range).

    Raises
    ------
    InvalidInputError
        Fewer than 2 waypoints, mismatched sizes, unknown ``kind``.
    """
    tw = np.asarray(t_waypoints, dtype=float).ravel()
    lw = np.asarray(lE_waypoints, dtype=float).ravel()
    if tw.size < 2 or tw.shape != lw.shape:
        raise InvalidInputError("lE_waypoints", lw.tolist(), f"{tw.size} >= 2 positions [m]")
    LEProfile(tw, lw)  # validates
    n = max(int(np.ceil((tw[-1] - tw[0]) / _positive("dt", dt, "s") - 1e-9)) + 1, 2)
    t = np.linspace(tw[0], tw[-1], n)
    if kind == "linear":
        lE = np.interp(t, tw, lw)
    elif kind == "pchip":
        from scipy.interpolate import PchipInterpolator

        lE = PchipInterpolator(tw, lw)(t)
    else:
        raise InvalidInputError("kind", kind, "'linear' or 'pchip'")
    return LEProfile(t, lE, f"{kind} through {tw.size} waypoints")


def paper_sweep(solver: ActuatorSolver, *, lB0_from: float | None = None,
                lB0_to: float | None = None, speed: float = PAPER_WINCH_SPEED, dt: float = DT,
                pose: Pose | None = None) -> LEProfile:
    """The paper's sweep: the lE(t) produced by a winch ramp at about 18 mm/s (Sections 7, 9).

    The winch ramp is predicted with the model (``trajectory(mode="predict")``); by default it
    spans the valid part of the characteristic (spring in range, cables taut), fold included, so
    the profile lE(t) turns back twice near the slack end.

    Parameters
    ----------
    solver
        The actuator's solver.
    lB0_from, lB0_to
        Winch range [m] (default: the valid range of :func:`cdpr.actuator.start.characteristic`).
    speed
        Winch speed [m/s].
    dt
        Sample period [s].
    pose
        EE1's pose (default: the model's).

    Raises
    ------
    ConvergenceError
        If a sample of the winch ramp is not a valid equilibrium.
    """
    lim = solver.characteristic(pose).limits()
    lo = lim["lB0_min"] if lB0_from is None else _finite("lB0_from", lB0_from, "m")
    hi = lim["lB0_max"] if lB0_to is None else _finite("lB0_to", lB0_to, "m")
    v = _positive("speed", speed, "m/s")
    n = max(int(np.floor(abs(hi - lo) / v / _positive("dt", dt, "s") + 1e-9)) + 1, 2)
    t = np.arange(n) * dt
    lB0 = lo + np.sign(hi - lo) * v * t
    res = solver.trajectory(lB0, mode="predict", poses=pose)
    if not np.all(res.valid):
        k = int(np.flatnonzero(~res.valid)[0])
        failed = [f for f in VALIDITY_FLAGS if not np.asarray(getattr(res, f))[k]]
        raise ConvergenceError(f"the paper's sweep is not valid at sample {k} (lB0 = {lB0[k]} m,"
                               f" failed: {failed})")
    return LEProfile(t, np.asarray(res.lE), f"winch ramp {lo:.4g} -> {lB0[-1]:.4g} m at {v:g} m/s")


def as_profile(lE_profile: Any, t: Any) -> LEProfile:
    if isinstance(lE_profile, LEProfile):
        if t is not None:
            raise InvalidInputError("t", "given", "None with an LEProfile (it has its times)")
        return lE_profile
    if callable(lE_profile):
        if t is None:
            raise InvalidInputError("t", None, "time stamps [s] to evaluate a callable profile")
        tt = np.asarray(t, dtype=float).ravel()
        return LEProfile(tt, np.asarray(lE_profile(tt), dtype=float).ravel(), "callable")
    lE = np.atleast_1d(np.asarray(lE_profile, dtype=float))
    if lE.ndim != 1:
        raise InvalidInputError("lE_profile", lE.shape, "a 1-D array of lE [m]")
    tt = np.arange(lE.size) * DT if t is None else np.asarray(t, dtype=float).ravel()
    return LEProfile(tt, lE, "samples")


def _finite(name: str, value: Any, unit: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InvalidInputError(name, value, f"a finite number [{unit}]") from None
    if not np.isfinite(v):
        raise InvalidInputError(name, value, f"a finite number [{unit}]")
    return v


def _positive(name: str, value: Any, unit: str) -> float:
    v = _finite(name, value, unit)
    if v <= 0:
        raise InvalidInputError(name, value, f"a finite number > 0 [{unit}]")
    return v
