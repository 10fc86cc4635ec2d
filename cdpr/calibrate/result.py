"""The outcome of a geometric calibration: estimates, intervals, identifiability, residuals."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from cdpr.errors import InvalidInputError
from cdpr.identify.diagnosis import Diagnosis
from cdpr.identify.noise import chi2_p_value
from cdpr.identify.results import ParameterEstimate
from cdpr.robot import Robot

__all__ = ["Calibration"]


@dataclass(frozen=True, eq=False)
class Calibration:
    """A geometric calibration (:func:`cdpr.calibrate.problem.calibrate`).

    Attributes
    ----------
    names
        The parameters asked for: ``anchor[<cable>].x`` ... [m] (in {F}),
        ``attachment[<cable>].x`` ... [m] (in {M}), ``offset[<cable>]`` [m] (measured length
        minus the model's length).
    identifiable
        False when the poses cannot determine some of them; then ``estimates`` is empty and
        :attr:`diagnosis` names them.
    diagnosis
        The identifiability diagnosis of the lengths' Jacobian
        (:class:`cdpr.identify.diagnosis.Diagnosis`: rank, condition, the near-null
        combinations).
    checked_at
        ``"start"`` or ``"optimum"``: where the Jacobian was diagnosed last.
    estimates
        One :class:`~cdpr.identify.results.ParameterEstimate` per name, in order, with its
        standard error and 95 % interval from the Fisher matrix (empty if not identifiable).
    covariance, correlation
        (p, p) covariance [m^2] and correlation of the estimates (NaN if not identifiable).
    robot
        The model with the fitted anchors and attachments (None if not identifiable).
    offsets
        Per measured cable, the fitted length offset [m] (0 where offsets are not fitted). The
        model file has no offset: apply it to the length readings (``reading - offset``).
    residuals
        (N, m) measured minus fitted lengths [m], columns as ``cables``.
    cables
        The measured cables.
    noise_sd
        The length sd [m] the intervals use: the declared one, or the residuals' own.
    noise_estimated
        True if ``noise_sd`` was estimated from the residuals.
    chi2, dof
        ``sum(residual^2) / noise_sd^2`` and the degrees of freedom (lengths - parameters).
    iterations
        Gauss-Newton iterations.
    warnings
        Sentences on what makes the intervals doubtful (chi2/dof far from 1).
    """

    names: tuple[str, ...]
    identifiable: bool
    diagnosis: Diagnosis
    checked_at: str
    estimates: tuple[ParameterEstimate, ...] = ()
    covariance: np.ndarray = field(default_factory=lambda: np.array(np.nan))
    correlation: np.ndarray = field(default_factory=lambda: np.array(np.nan))
    robot: Robot | None = None
    offsets: dict[str, float] = field(default_factory=dict)
    residuals: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    cables: tuple[str, ...] = ()
    noise_sd: float = float("nan")
    noise_estimated: bool = False
    chi2: float = float("nan")
    dof: int = 0
    iterations: int = 0
    warnings: tuple[str, ...] = ()

    def __getitem__(self, name: str) -> ParameterEstimate:
        """The estimate of the parameter ``name`` (e.g. ``"anchor[cable 1].x"``).

        Raises
        ------
        InvalidInputError
            An unknown name, or a calibration that is not identifiable.
        """
        found = {e.name: e for e in self.estimates}
        if name not in found:
            raise InvalidInputError("name", name, "an identifiable parameter: "
                                    + self.diagnosis.message() if name in self.names else
                                    f"one of the fitted {list(self.names)}")
        return found[name]

    @property
    def values(self) -> np.ndarray:
        """The estimates [m], in the order of :attr:`names` (empty if not identifiable)."""
        return np.array([e.value for e in self.estimates])

    @property
    def se(self) -> np.ndarray:
        """Their standard errors [m]."""
        return np.array([e.se for e in self.estimates])

    @property
    def rms(self) -> float:
        """Root mean square of the residuals [m] (NaN if not identifiable)."""
        return float(np.sqrt(np.mean(self.residuals**2))) if self.residuals.size else float("nan")

    def as_dict(self) -> dict[str, Any]:
        """Plain dict for JSON (the report of ``cdpr calibrate``)."""
        d = self.diagnosis
        out: dict[str, Any] = {
            "fit": list(self.names), "identifiable": self.identifiable,
            "diagnosis": {
                "message": d.message(), "checked_at": self.checked_at,
                "unidentifiable": list(d.unidentifiable),
                "groups": [{"eigenvalue": lam, "weights": m} for lam, m in d.groups],
                "condition": d.condition, "rank": d.rank, "parameters": len(d.names)},
        }
        if not self.identifiable:
            return out
        out.update({
            "estimates": [e.as_dict() for e in self.estimates],
            "offsets_m": self.offsets,
            "noise_sd_m": self.noise_sd, "noise_estimated": self.noise_estimated,
            "chi2": self.chi2, "dof": self.dof,
            "chi2_per_dof": self.chi2 / self.dof if self.dof > 0 else float("nan"),
            "chi2_p_value": chi2_p_value(self.chi2, self.dof) if not self.noise_estimated
            else float("nan"),
            "residual_rms_m": {c: float(np.sqrt(np.mean(self.residuals[:, j] ** 2)))
                               for j, c in enumerate(self.cables)},
            "iterations": self.iterations, "warnings": list(self.warnings),
        })
        return out
