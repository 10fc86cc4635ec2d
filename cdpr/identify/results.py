"""Results of a parameter identification: estimates, uncertainty, residuals, identifiability."""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from cdpr.errors import InvalidInputError
from cdpr.identify.diagnosis import Diagnosis
from cdpr.identify.held import HeldParameter, held_warning
from cdpr.identify.noise import Z95, FitWarning, chi2_p_value, chi2_warning
from cdpr.identify.parameters import FITTABLE, MODEL_PARAMETERS
from cdpr.robot import Robot
from cdpr.sensors.encoder import Sensors
from cdpr.spring import curve_force

if TYPE_CHECKING:  # pragma: no cover
    from cdpr.sensors.data import Experiment

__all__ = ["IdentificationResult", "ParameterEstimate", "SpringCurveEstimate"]



@dataclass(frozen=True)
class ParameterEstimate:
    """One fitted parameter.

    Attributes
    ----------
    name, unit
        The parameter and its SI unit.
    start
        The starting (model or sensor) value [unit].
    value
        The estimate [unit].
    se
        Its standard error from the Fisher matrix [unit].
    """

    name: str
    unit: str
    start: float
    value: float
    se: float

    @property
    def ci95(self) -> tuple[float, float]:
        """The 95 % confidence interval ``value -+ 1.96 se`` [unit] (linearised, Gaussian)."""
        return (self.value - Z95 * self.se, self.value + Z95 * self.se)

    def as_dict(self) -> dict[str, Any]:
        """Plain dict for JSON."""
        lo, hi = self.ci95
        return {"name": self.name, "unit": self.unit, "start": self.start, "value": self.value,
                "se": self.se, "ci95": [lo, hi]}


@dataclass(frozen=True)
class SpringCurveEstimate:
    """The fitted spring curve with its uncertainty.

    Attributes
    ----------
    extensions
        Knot extensions ``lA - lA0`` [m].
    forces
        Fitted spring forces at the knots [N] (without F_enc).
    covariance
        (K, K) covariance of the knot forces [N^2] (Gauss-Newton/Fisher, linearised).
    start
        Forces of the starting law at the knots [N].
    """

    extensions: np.ndarray
    forces: np.ndarray
    covariance: np.ndarray
    start: np.ndarray

    @property
    def se(self) -> np.ndarray:
        """Standard errors of the knot forces [N]."""
        return np.sqrt(np.diag(self.covariance))

    @property
    def ci95(self) -> tuple[np.ndarray, np.ndarray]:
        """The 95 % band at the knots ``forces -+ 1.96 se`` [N]."""
        return self.forces - Z95 * self.se, self.forces + Z95 * self.se

    def band(self, x: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Force, and its 95 % band, at extensions ``x`` [m]: ``(F, low, high)`` [N].

        The curve is linear in the knot forces, ``F(x) = w(x) . F``; its sd is
        ``sqrt(w C w)``.
        """
        x = np.atleast_1d(np.asarray(x, float))
        K = self.extensions.size
        W = np.column_stack([curve_force(x, self.extensions, np.eye(K)[i]) for i in range(K)])
        f = W @ self.forces
        sd = np.sqrt(np.einsum("ij,jk,ik->i", W, self.covariance, W))
        return f, f - Z95 * sd, f + Z95 * sd

    @property
    def table(self) -> np.ndarray:
        """The model file's ``spring_curve`` rows ``(extension, force)`` (forces made monotone)."""
        f = np.r_[self.forces[0], np.cumsum(np.maximum(np.diff(self.forces), 0.0))
                  + self.forces[0]]
        return np.column_stack([self.extensions, f])

    def as_dict(self) -> dict[str, Any]:
        """Plain dict for JSON."""
        lo, hi = self.ci95
        return {"extension_m": self.extensions.tolist(), "force_N": self.forces.tolist(),
                "se_N": self.se.tolist(), "ci95_low_N": lo.tolist(), "ci95_high_N": hi.tolist(),
                "start_force_N": self.start.tolist()}


@dataclass(frozen=True, eq=False)
class IdentificationResult:
    """The outcome of :meth:`cdpr.identify.problem.Identifier.fit`.

    Attributes
    ----------
    names
        The parameters asked for.
    identifiable
        False when the data cannot separate some of them; then ``estimates`` is empty and
        :attr:`diagnosis` names them.
    diagnosis
        The identifiability diagnosis (:class:`cdpr.identify.diagnosis.Diagnosis`).
    checked_at
        ``"start"`` or ``"optimum"``: where the Fisher matrix was diagnosed last.
    estimates
        One :class:`ParameterEstimate` per name, in order (empty if not identifiable).
    covariance, correlation
        (p, p) covariance [units of the parameters] and correlation matrices (NaN if not
        identifiable).
    robot, sensors
        The starting model and encoders with the fitted values in (None if not identifiable;
        ``robot`` is also None if a fitted value is outside its field's valid range).
    chi2, dof
        Weighted sum of squared residuals at the optimum and its degrees of freedom
        (readings - parameters - samples). ``chi2 / dof`` near 1 means the sensor sd explain the
        misfit.
    residuals
        Per experiment name and channel, measured minus predicted reading [m].
    predicted
        Per experiment name and channel, the fitted model's reading [m].
    states
        The fitted equilibrium states (8, N) of all samples.
    iterations
        IPOPT iterations.
    spring_curve
        With ``spring_curve`` fitted: the knot forces and their band
        (:class:`SpringCurveEstimate`), else None. ``names`` then
        holds the curve's variables (``spring_curve.F0``, ``spring_curve.dF1``...).
    noise_sd
        With ``noise="estimate"``: the reading sd [m] of lA and lE estimated from the residuals
        (the intervals use them), else None.
    warnings
        Sentences on what makes the intervals doubtful: chi2/dof far from 1
        (:func:`cdpr.identify.noise.chi2_warning`), also emitted as a
        :class:`~cdpr.identify.noise.FitWarning`.
        The held parameters flagged by :mod:`cdpr.identify.held` are named there too.
    held
        What releasing each held parameter would do (score test, moves of the fitted ones):
        :class:`~cdpr.identify.held.HeldParameter`; ``flagged`` ones are likely misspecified.
    """

    names: tuple[str, ...]
    identifiable: bool
    diagnosis: Diagnosis
    checked_at: str
    estimates: tuple[ParameterEstimate, ...] = ()
    covariance: np.ndarray = field(default_factory=lambda: np.array(np.nan))
    correlation: np.ndarray = field(default_factory=lambda: np.array(np.nan))
    robot: Robot | None = None
    sensors: Sensors | None = None
    chi2: float = float("nan")
    dof: int = 0
    residuals: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)
    predicted: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)
    states: np.ndarray = field(default_factory=lambda: np.zeros((8, 0)))
    iterations: int = 0
    spring_curve: SpringCurveEstimate | None = None
    noise_sd: dict[str, float] | None = None
    warnings: tuple[str, ...] = ()
    held: tuple[HeldParameter, ...] = ()

    @property
    def chi2_per_dof(self) -> float:
        """``chi2 / dof`` (NaN without degrees of freedom): near 1 when the noise explains the fit."""
        return self.chi2 / self.dof if self.dof > 0 else float("nan")

    def __getitem__(self, name: str) -> ParameterEstimate:
        for e in self.estimates:
            if e.name == name:
                return e
        if name in self.names:
            raise InvalidInputError("name", name, "an identifiable parameter: "
                                    + self.diagnosis.message())
        raise InvalidInputError("name", name, f"one of the fitted {list(self.names)}")

    @classmethod
    def unidentifiable(cls, variables: tuple[str, ...], diag: Diagnosis,
                       where: str) -> IdentificationResult:
        """A result that names what cannot be identified among ``variables``, with no estimate."""
        return cls(variables, False, diag, where)

    @classmethod
    def fitted(cls, start: tuple[Robot, str, Sensors], experiments: list[Experiment],
               estimates: tuple[ParameterEstimate, ...], cov: np.ndarray, diag: Diagnosis,
               W: np.ndarray, H: np.ndarray, Y: np.ndarray, winv: np.ndarray, chi2: float,
               iterations: int, curve: SpringCurveEstimate | None = None, *,
               noise_sd: dict[str, float] | None = None,
               held: tuple[HeldParameter, ...] = ()) -> IdentificationResult:
        """A result with estimates (built by the identifier).

        ``start`` is the starting robot, the fitted actuator's name and the starting sensors;
        the other arguments are the fit's estimates, covariance, diagnosis, states (8, N),
        predicted and measured readings and weights (3, N), chi2, iterations and curve.
        """
        robot0, actuator, sensors0 = start
        s = np.sqrt(np.diag(cov))
        corr = cov / np.outer(s, s)
        values = {e.name: e.value for e in estimates}
        model: dict[str, Any] = {k: v for k, v in values.items() if k in MODEL_PARAMETERS}
        if curve is not None:
            model["spring_curve"] = curve.table
        try:
            robot = robot0.replace_actuator(actuator, **model)
        except InvalidInputError:
            robot = None
        chans = dict(sensors0.channels())
        for k, v in values.items():
            par = FITTABLE.get(k)
            if par is not None and par.channel is not None and par.channel in chans:
                chans[par.channel] = chans[par.channel].with_errors(**{par.field: v})
        for ch, sd in (noise_sd or {}).items():  # the white noise that gives the estimated sd
            chans[ch] = chans[ch].with_errors(
                noise_sd=float(np.sqrt(max(sd**2 - chans[ch].quantisation_sd**2, 0.0))))
        sensors = Sensors(chans["lB0"], chans["lA"], chans.get("lE"))
        res: dict[str, dict[str, np.ndarray]] = {}
        pred: dict[str, dict[str, np.ndarray]] = {}
        k0 = 0
        for i, e in enumerate(experiments):
            key = e.name if e.name not in res else f"{e.name}#{i}"
            sl = slice(k0, k0 + e.n_samples)
            k0 += e.n_samples
            res[key], pred[key] = {}, {}
            for j, ch in enumerate(("lB0", "lA", "lE")):
                if getattr(e, ch) is not None:
                    res[key][ch] = Y[j, sl] - H[j, sl]
                    pred[key][ch] = H[j, sl]
        n_readings = int(np.count_nonzero(winv))
        dof = n_readings - len(estimates) - W.shape[1]
        found = [chi2_warning(chi2, dof), held_warning(held)]
        for w in filter(None, found):
            warnings.warn(w, FitWarning, stacklevel=3)
        return cls(tuple(e.name for e in estimates), True, diag, "optimum", estimates, cov, corr,
                   robot, sensors, chi2, dof, res, pred, W, iterations, curve, noise_sd,
                   tuple(filter(None, found)), held)

    def as_dict(self) -> dict[str, Any]:
        """Plain dict for JSON (the report of ``cdpr identify``)."""
        out: dict[str, Any] = {
            "fit": list(self.names), "identifiable": self.identifiable,
            "diagnosis": {
                "message": self.diagnosis.message(), "checked_at": self.checked_at,
                "unidentifiable": list(self.diagnosis.unidentifiable),
                "groups": [{"eigenvalue": lam, "weights": m} for lam, m in self.diagnosis.groups],
                "eigenvalues": list(self.diagnosis.eigenvalues),
                "condition": self.diagnosis.condition, "rank": self.diagnosis.rank},
        }
        if not self.identifiable:
            return out
        out.update({
            "estimates": [e.as_dict() for e in self.estimates],
            "correlation": self.correlation.tolist(),
            "chi2": self.chi2, "dof": self.dof,
            "chi2_per_dof": self.chi2_per_dof, "chi2_p_value": chi2_p_value(self.chi2, self.dof),
            "warnings": list(self.warnings),
            "noise_estimated_sd_m": self.noise_sd,
            "held_checked": [h.name for h in self.held],
            "held_flagged": [h.as_dict() for h in self.held if h.flagged],
            "held_untestable": [{**h.as_dict(), "message": h.caveat()} for h in self.held
                                if h.untestable],
            "iterations": self.iterations,
            "spring_curve": self.spring_curve.as_dict() if self.spring_curve else None,
            "residual_rms_m": {name: {ch: float(np.sqrt(np.mean(r**2))) for ch, r in chans.items()}
                               for name, chans in self.residuals.items()},
            "model_file_written": self.robot is not None,
            "sensors": {ch: {"count_m": enc.count, "offset_m": enc.offset,
                             "scale_error": enc.scale_error, "noise_sd_m": enc.noise_sd,
                             "reading_sd_m": enc.reading_sd}
                        for ch, enc in (self.sensors.channels().items() if self.sensors else ())},
        })
        return out
