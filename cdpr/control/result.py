"""The closed loop's samples: command, estimate, truth, tensions, active limits, EE1 feasibility."""

from __future__ import annotations

import csv
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from cdpr.figures import plt, save_figure

__all__ = ["CYCLE_MIN_SAMPLES", "ControlResult"]

_FLAGS = ("tension_limited", "speed_limited", "accel_limited", "ee1_limited")
#: Fewest samples in the rest window for :attr:`ControlResult.limit_cycle` to judge.
CYCLE_MIN_SAMPLES = 6


@dataclass(frozen=True)
class ControlResult:
    """A closed-loop run, one row per sample (SI units).

    Attributes
    ----------
    t
        Sample times [s].
    lE_ref, lE_true, lE_est, lE_sigma
        Desired, true (dynamic model), estimated (EKF) lE and the estimate's sd [m].
    lB0_ff, lB0_cmd, lB0_true
        Feedforward, commanded (after the limits) and true winch length [m].
    u
        Winch speed applied after the sample [m/s].
    tension_B, tension_A, tension_D
        True branch tensions of the dynamic model [N].
    tension_B_predicted
        The model's predicted tB at the command (the clamped quantity) [N].
    tension_limited, speed_limited, accel_limited, ee1_limited
        Per sample: the winch tension clamp, the speed limit, the acceleration limit, EE1's
        feasibility limited the command.
    ee1_feasible, ee1_margin
        EE1's tension feasibility and margin [N] at the command (``solve_robot``); True / NaN when
        the robot has no ordinary cables.
    tension_max, v_max, a_max
        The limits in force [N, m/s, m/s^2].
    lE_sensor_sd
        The lA encoder's lE uncertainty at the end state, ``|d lE / d lA| sd(lA)`` [m].
    lB0_gated, lA_gated
        Per sample: the EKF's innovation gate flagged the winch / spring-branch reading
        (:mod:`cdpr.estimation.gating`).
    lA_true
        The plant's spring-branch length [m].
    lA_range
        The plant's spring linear range in lA [m] (:attr:`CompliantActuator.lA_range`).
    rod_length
        The plant's rod length [m] (EE2's travel ``0 <= lE <= rod_length``).
    cable_margin
        The whole-robot plant's ordinary cables: their smallest distance to their tension bounds
        [N] per sample (:meth:`cdpr.control.plant.RobotPlant.cable_margin`; negative: a cable
        out of bounds; NaN without ordinary cables); None with EE1 held (the actuator plant).
    ee1_offset
        The whole-robot plant's EE1: its distance from the path's position [m] per sample; None
        with EE1 held at the path's pose (the actuator plant).
    """

    t: np.ndarray
    lE_ref: np.ndarray
    lE_true: np.ndarray
    lE_est: np.ndarray
    lE_sigma: np.ndarray
    lB0_ff: np.ndarray
    lB0_cmd: np.ndarray
    lB0_true: np.ndarray
    u: np.ndarray
    tension_B: np.ndarray
    tension_A: np.ndarray
    tension_D: np.ndarray
    tension_B_predicted: np.ndarray
    tension_limited: np.ndarray
    speed_limited: np.ndarray
    accel_limited: np.ndarray
    ee1_limited: np.ndarray
    ee1_feasible: np.ndarray
    ee1_margin: np.ndarray
    tension_max: float
    v_max: float
    a_max: float
    lE_sensor_sd: float
    lB0_gated: np.ndarray
    lA_gated: np.ndarray
    lA_true: np.ndarray
    lA_range: tuple[float, float]
    rod_length: float
    cable_margin: np.ndarray | None = None
    ee1_offset: np.ndarray | None = None

    @property
    def error(self) -> np.ndarray:
        """Tracking error ``lE_true - lE_ref`` [m]."""
        return self.lE_true - self.lE_ref

    @property
    def rms_error(self) -> float:
        """RMS tracking error [m]."""
        return float(np.sqrt(np.mean(self.error**2)))

    @property
    def max_error(self) -> float:
        """Largest absolute tracking error [m]."""
        return float(np.max(np.abs(self.error)))

    @property
    def estimation_error(self) -> np.ndarray:
        """``lE_est - lE_true`` [m]."""
        return self.lE_est - self.lE_true

    def limit_counts(self) -> dict[str, int]:
        """Number of samples on which each limit was active."""
        return {name: int(np.sum(getattr(self, name))) for name in _FLAGS}

    def violations(self, tension_tol: float = 1e-6, length_tol: float = 1e-9) -> dict[str, int]:
        """Samples breaking a limit (all zero when the limits held).

        The controller's limits: predicted tB above the limit (+ ``tension_tol`` [N]), ``|u| >
        v_max``, acceleration above ``a_max``, EE1 infeasible at the command. The plant's: its
        true tB above the limit (``"tension_B"``), its spring beyond its linear range
        (``"spring_range"``, lA outside :attr:`lA_range` by more than ``length_tol`` [m]), a slack
        winch or plain cable (``"slack_B"``, ``"slack_D"``: tension <= 0), EE2 past a rod end
        (``"rod_end"``), with EE1 in motion an ordinary cable out of its tension bounds by more
        than ``tension_tol`` (``"cables"``, :attr:`cable_margin`; only for a run with EE1 in the
        plant).
        """
        out = self._violations(tension_tol, length_tol)
        if self.cable_margin is not None:
            out["cables"] = int(np.sum(self.cable_margin < -tension_tol))
        return out

    def _violations(self, tension_tol: float, length_tol: float) -> dict[str, int]:
        """The limits every run has (:meth:`violations` without EE1's cables)."""
        dt = np.diff(self.t)
        acc = np.abs(np.diff(np.r_[0.0, self.u])) / np.r_[dt[:1], dt] if self.t.size > 1 else \
            np.zeros(self.t.size)
        return {"tension_B_predicted": int(np.sum(self.tension_B_predicted
                                                  > self.tension_max + tension_tol)),
                "speed": int(np.sum(np.abs(self.u) > self.v_max * (1 + 1e-12))),
                "acceleration": int(np.sum(acc > self.a_max * (1 + 1e-9))),
                "ee1": int(np.sum(~self.ee1_feasible)),
                "tension_B": int(np.sum(self.tension_B > self.tension_max + tension_tol)),
                "spring_range": int(np.sum(self.spring_out_of_range(length_tol))),
                "slack_B": int(np.sum(self.tension_B <= 0.0)),
                "slack_D": int(np.sum(self.tension_D <= 0.0)),
                "rod_end": int(np.sum((self.lE_true < -length_tol)
                                      | (self.lE_true > self.rod_length + length_tol)))}

    def spring_out_of_range(self, length_tol: float = 1e-9) -> np.ndarray:
        """Per sample: the plant's spring beyond its linear range (lA outside :attr:`lA_range`)."""
        lo, hi = self.lA_range
        return (self.lA_true < lo - length_tol) | (self.lA_true > hi + length_tol)

    def rest_window(self) -> slice:
        """The samples of the second half of the time the reference is at rest (after its ramp)."""
        moving = np.nonzero(np.diff(self.lE_ref) != 0.0)[0]
        rest = int(moving[-1]) + 2 if moving.size else 0
        return slice(rest + (self.t.size - rest) // 2, self.t.size)

    @property
    def limit_cycle(self) -> bool:
        """A sustained oscillation after the reference is at rest (:meth:`rest_window`).

        In that window (>= :data:`CYCLE_MIN_SAMPLES` samples) the winch speed reverses direction
        on at least half of the steps (``sign(du)`` alternates) while a speed or acceleration
        limit is active on at least a quarter of the samples: a loop whose linearisation
        diverges, held in a bounded oscillation by the limits. A settled loop's noise-driven
        corrections reverse too, but stay far inside the limits.
        """
        w = self.rest_window()
        u = self.u[w]
        if u.size < CYCLE_MIN_SAMPLES:
            return False
        du = np.sign(np.diff(u))
        reversals = np.mean(du[1:] * du[:-1] < 0)
        limited = np.mean(self.speed_limited[w] | self.accel_limited[w])
        return bool(reversals >= 0.5 and limited >= 0.25)

    def warnings(self) -> list[str]:
        """What the run flags: plant limits broken, a limit cycle, readings the EKF gated."""
        out = []
        for name, n in self.violations().items():
            if n:
                out.append(f"{name}: {n} of {self.t.size} samples beyond the limit")
        if self.spring_out_of_range().any():
            lo, hi = self.lA_range
            out.append(f"the plant's spring beyond its linear range [{lo:g}, {hi:g}] m: lA from "
                       f"{self.lA_true.min():.4g} to {self.lA_true.max():.4g} m, tA up to "
                       f"{self.tension_A.max():.4g} N")
        if self.limit_cycle:
            e = self.error[self.rest_window()]
            out.append(f"limit cycle after the reference is at rest: the winch oscillates at its "
                       f"limits, tracking error {np.ptp(e) * 1e3:.3g} mm peak to peak")
        for name in ("lB0", "lA"):
            n = int(np.sum(getattr(self, f"{name}_gated")))
            if n:
                out.append(f"{n} {name} readings beyond the EKF's gate")
        return out

    def summary(self) -> dict[str, Any]:
        """Headline numbers (errors in m, tensions in N)."""
        return {"samples": int(self.t.size), "duration_s": float(self.t[-1]),
                "rms_error_m": self.rms_error, "max_error_m": self.max_error,
                "final_error_m": float(self.error[-1]),
                "rms_estimation_error_m": float(np.sqrt(np.mean(self.estimation_error**2))),
                "lE_sensor_sd_m": self.lE_sensor_sd,
                "max_tension_B_N": float(np.max(self.tension_B)),
                "tension_max_N": self.tension_max,
                "max_speed_m_s": float(np.max(np.abs(self.u))), "v_max_m_s": self.v_max,
                "limit_active_samples": self.limit_counts(), "violations": self.violations(),
                "ee1_infeasible_samples": int(np.sum(~self.ee1_feasible)),
                "limit_cycle": self.limit_cycle, "warnings": self.warnings()}

    def save_csv(self, path: str | Path) -> Path:
        """Every per-sample field as a CSV column (SI units); returns the path."""
        path = Path(path)
        cols = [f.name for f in fields(self) if isinstance(getattr(self, f.name), np.ndarray)]
        with path.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(cols)
            for k in range(self.t.size):
                w.writerow([repr(float(getattr(self, c)[k])) for c in cols])
        return path

    def plot(self, path: str | Path | None = None, *, title: str = "") -> Any:
        """Command, estimate, truth and tensions with their limits; saved when ``path`` is given.

        Returns the matplotlib Figure.
        """
        fig, ax = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
        mm = 1e3
        ax[0].plot(self.t, self.lE_ref * mm, "k--", label="lE reference")
        ax[0].plot(self.t, self.lE_true * mm, label="lE true")
        ax[0].plot(self.t, self.lE_est * mm, label="lE estimate (EKF)")
        ax[0].fill_between(self.t, (self.lE_est - 2 * self.lE_sigma) * mm,
                           (self.lE_est + 2 * self.lE_sigma) * mm, alpha=0.2, label="+-2 sigma")
        ax[0].set_ylabel("lE [mm]")
        ax[0].legend(fontsize=8)
        ax[1].plot(self.t, self.lB0_ff * mm, "k--", label="lB0 feedforward")
        ax[1].plot(self.t, self.lB0_cmd * mm, label="lB0 command")
        ax[1].plot(self.t, self.lB0_true * mm, label="lB0 true")
        flagged = self.tension_limited | self.speed_limited | self.accel_limited | self.ee1_limited
        if flagged.any():
            ax[1].plot(self.t[flagged], self.lB0_cmd[flagged] * mm, "r.", ms=3,
                       label="a limit active")
        ax[1].set_ylabel("lB0 [mm]")
        ax[1].legend(fontsize=8)
        ax[2].plot(self.t, self.tension_B, label="tB")
        ax[2].plot(self.t, self.tension_A, label="tA")
        ax[2].plot(self.t, self.tension_D, label="tD")
        ax[2].axhline(self.tension_max, color="r", ls=":", label=f"tB limit {self.tension_max:g} N")
        ax[2].set_ylabel("tension [N]")
        ax[2].set_xlabel("t [s]")
        ax[2].legend(fontsize=8)
        if title:
            fig.suptitle(title)
        fig.tight_layout()
        if path is not None:
            save_figure(fig, path)
        return fig
