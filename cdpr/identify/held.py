"""Misspecification check of the parameters a fit holds fixed: a score test per held parameter.

A parameter held at a wrong value biases the fitted ones while chi2/dof can stay near 1 (the
fitted parameters absorb most of the error: EA_D held at 1102.7 N while the truth is 850 N
moves kA out of its interval). For each held parameter ``h`` the check asks what releasing it
would do, linearised at the optimum (no new fit):

- the score statistic ``S = (a_h' r)^2 / (a_h' a_h)``, with ``r`` the whitened residuals and
  ``a_h`` the whitened readings' sensitivity to ``h``, both with each sample's lB0 (a nuisance)
  and the fitted parameters projected out: the drop of chi2 if ``h`` were fitted too. Under a
  correct held value ``S`` is chi-square with one degree of freedom;
- the shift ``dh = (a_h' r) / (a_h' a_h)`` it would take and the move of every fitted parameter
  with it, ``-F^-1 A' a_h dh`` (``A`` the fitted parameters' sensitivities, ``F = A' A``), in
  units of that parameter's standard error.

A held parameter is named (:attr:`HeldParameter.flagged`) when its score test's p-value,
Bonferroni-corrected for the number of held parameters tested, is below
:data:`cdpr.identify.noise.CHI2_P` and its release would move a fitted parameter beyond
its 95 % interval (by more than :data:`cdpr.identify.noise.Z95` standard errors).

Some wrong held values cannot be detected at all: when the data determine the held parameter
only poorly once the others are fitted (EA_D beside EA_B and kA: +- 310 N), its error is
absorbed by the fitted ones and the score test has no power. Such a parameter is named as
:attr:`HeldParameter.untestable` when a plausible error of it (:data:`PLAUSIBLE` of its value)
would move a fitted parameter beyond its interval: the intervals are then conditional on a value
the data cannot check.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from cdpr.identify.diagnosis import jacobians, whitened_jacobians, without_nuisance
from cdpr.identify.noise import CHI2_P, Z95
from cdpr.identify.parameters import FITTABLE

__all__ = ["PLAUSIBLE", "HeldParameter", "check_held", "held_warning"]

#: A plausible relative error of a held value (for :attr:`HeldParameter.sensitivity`).
PLAUSIBLE = 0.1


@dataclass(frozen=True)
class HeldParameter:
    """What releasing one held parameter would do (linearised at the optimum).

    Attributes
    ----------
    name, unit
        The parameter and its unit.
    value
        Its held value [unit].
    shift
        The change releasing it would make [unit], with ``shift_se`` its standard error.
    score
        The score statistic: the drop of chi2 if it were fitted too (linearised).
    p_value
        The score test's p-value (chi-square, one degree of freedom), times the number of held
        parameters tested (Bonferroni: the chance that any of them looks this wrong by chance).
    moves
        Per fitted parameter, its move with the release in its own standard errors.
    plausible
        A plausible error of the held value [unit]: :data:`PLAUSIBLE` of it, or its fit scale
        (:data:`cdpr.identify.parameters.FITTABLE`) when it is 0.
    sensitivity
        Per fitted parameter, its move in its own standard errors if the held value were off by
        ``plausible``.
    """

    name: str
    unit: str
    value: float
    shift: float
    shift_se: float
    score: float
    p_value: float
    moves: dict[str, float]
    plausible: float
    sensitivity: dict[str, float]

    @property
    def flagged(self) -> bool:
        """The held value is likely wrong and matters: significant, and moves a fitted one."""
        return bool(self.p_value < CHI2_P and max(map(abs, self.moves.values()), default=0) > Z95)

    @property
    def untestable(self) -> bool:
        """The fit depends on the held value and the data cannot check it.

        A plausible error moves a fitted parameter beyond its interval, while the data would
        determine the held value only to more than that error.
        """
        return bool(not self.flagged and self.shift_se > self.plausible
                    and max(map(abs, self.sensitivity.values()), default=0) > Z95)

    def message(self) -> str:
        """A sentence on a flagged held value."""
        worst = max(self.moves, key=lambda k: abs(self.moves[k]))
        return (f"{self.name} is held at {self.value:.6g} {self.unit}, but the data ask for"
                f" {self.shift:+.3g} {self.unit} (+- {self.shift_se:.2g}, score test p ="
                f" {self.p_value:.2g}); releasing it would move {worst} by"
                f" {self.moves[worst]:+.2f} standard errors")


    def caveat(self) -> str:
        """A sentence for an :attr:`untestable` held value."""
        worst = max(self.sensitivity, key=lambda k: abs(self.sensitivity[k]))
        return (f"{worst} depends on the held {self.name} = {self.value:.6g} {self.unit}: an error"
                f" of {self.plausible:.3g} {self.unit} in it moves {worst} by"
                f" {self.sensitivity[worst]:+.2f} standard errors, and these data cannot check it"
                f" (they determine it only to +- {self.shift_se:.3g} {self.unit}): its value must"
                " come from elsewhere")

    def as_dict(self) -> dict[str, Any]:
        """Plain dict for JSON."""
        return {"name": self.name, "unit": self.unit, "value": self.value, "shift": self.shift,
                "shift_se": self.shift_se, "score": self.score, "p_value": self.p_value,
                "moves_se": self.moves,
                "plausible_error": self.plausible, "sensitivity_se": self.sensitivity,
                "flagged": self.flagged, "untestable": self.untestable}


def held_warning(held: Sequence[HeldParameter]) -> str:
    """One sentence naming the flagged held parameters, most significant first, or ``""``."""
    flagged = sorted((h for h in held if h.flagged), key=lambda h: h.p_value)
    if not flagged:
        return ""
    others = [h.name for h in flagged[1:]]
    also = (f"; releasing {', '.join(others)} would do much the same (they act alike on these"
            " data, so one of them, or what they stand for, is likely wrong)") if others else ""
    return (f"a held value is likely wrong: {flagged[0].message()}{also}. Fit it or correct its"
            " value: the intervals assume the held values")


def check_held(jacs: tuple[Any, Any], W: np.ndarray, P: np.ndarray, z: np.ndarray,
               winv: np.ndarray, residual: np.ndarray,
               fitted: tuple[Sequence[str], np.ndarray, np.ndarray],
               held: tuple[Sequence[str], np.ndarray], dispersion: float = 1.0
               ) -> tuple[HeldParameter, ...]:
    """The score test and the moves of every held parameter (module docstring).

    Parameters
    ----------
    jacs
        One sample's CasADi Functions ``(w, pose, z) -> (dr/dw, dr/dz, dh/dw, dh/dz)`` and
        ``(w, pose, z) -> (dr/dzh, dh/dzh)`` (held parameters scaled by :data:`FITTABLE`'s
        scale, at their held values).
    W, P, z, winv
        States (8, N) and poses (12, N) at the optimum, the scaled fitted variables, the
        weights 1/sd (3, N).
    residual
        Readings minus predictions (3, N) [m] at the optimum.
    fitted
        The fitted variables' names, scales and standard errors [units].
    held
        The held parameters' names and values.
    dispersion
        ``max(1, chi2 / dof)``: residuals scattering more than the declared noise make every
        score larger by that factor, which the test divides out (a conservative test: the
        chi2 warning says the rest).
    """
    names, scale, se = fitted
    if not len(held[0]):
        return ()
    Jrw, Jrz, Jhw, Jhz = jacobians(jacs[0], W, P, z)
    Jrh, Jhh = jacobians(jacs[1], W, P, z)
    A, b = whitened_jacobians(Jrw, np.concatenate([Jrz, Jrh], axis=2), Jhw,
                              np.concatenate([Jhz, Jhh], axis=2), winv)
    Ap = without_nuisance(A, b).reshape(-1, A.shape[2])
    r = without_nuisance(residual.T * winv.T, b).ravel()
    p = len(names)
    return _score_tests(names, Ap[:, :p], scale, se, held[0], held[1], Ap[:, p:],
                        r / np.sqrt(max(dispersion, 1.0)))


def _score_tests(names: Sequence[str], A: np.ndarray, scale: np.ndarray, se: np.ndarray,
                 held: Sequence[str], held_values: np.ndarray, Ah: np.ndarray, r: np.ndarray
                 ) -> tuple[HeldParameter, ...]:
    """Score tests from stacked whitened sensitivities and residuals, nuisances projected out.

    ``A`` (M, p) of the scaled fitted variables, ``Ah`` (M, q) of the scaled held ones, ``r``
    (M,) the residuals.
    """
    from scipy.special import chdtrc  # lazily: scipy is not needed to import cdpr

    F = A.T @ A
    out = []
    for j, h in enumerate(held):
        a = Ah[:, j]
        back = np.linalg.solve(F, A.T @ a)  # the fitted variables' response to a unit of h
        a_perp = a - A @ back
        info = float(a_perp @ a_perp)
        if not info > 1e-12 * max(float(a @ a), 1e-300):  # no information: nothing to test
            continue
        dz = float(a_perp @ r) / info
        S = dz**2 * info
        unit = FITTABLE[h].unit
        moves = {n: float(-back[i] * dz * scale[i] / se[i]) for i, n in enumerate(names)}
        value = float(held_values[j])
        plausible = PLAUSIBLE * abs(value) if value != 0 else FITTABLE[h].scale
        step = plausible / FITTABLE[h].scale
        sens = {n: float(-back[i] * step * scale[i] / se[i]) for i, n in enumerate(names)}
        out.append(HeldParameter(h, unit, value, dz * FITTABLE[h].scale,
                                 float(FITTABLE[h].scale / np.sqrt(info)), S,
                                 min(1.0, len(held) * float(chdtrc(1, S))), moves, plausible, sens))
    return tuple(out)
