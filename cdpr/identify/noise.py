"""Whether the declared noise explains the residuals: a fit's chi-square test, the noise estimate.

With correct reading sd, the weighted sum of squared residuals at the optimum, ``chi2``, follows
a chi-square law with ``dof = readings - parameters - samples`` degrees of freedom, so
``chi2 / dof`` is near 1 (within a few ``sqrt(2 / dof)``). Far from 1 the intervals are wrong:
too narrow above (the readings are noisier than declared, or the model misses something), too
wide below. :func:`chi2_p_value` gives the two-sided probability of a value as far from
``dof``; below :data:`CHI2_P` the fit warns (:class:`FitWarning`) and says so in its
report.

``noise="estimate"`` (``cdpr identify --estimate-noise``) replaces the declared sd of the lA and
lE readings by the residuals' own: each channel ``c`` with ``n_c`` readings gets the factor
``sqrt(chi2_c / dof_c)``, ``dof_c = dof n_c / (n_lA + n_lE)`` (its share of the degrees of
freedom; each sample's winch reading goes to its own unknown lB0), applied to its sd, and the
fit is repeated (on the same cached NLP, from the start) until the factors are 1 to
:data:`NOISE_RTOL`. The intervals then follow the estimated noise; the winch's sd (the
nuisance scale of every sample's lB0) stays as declared.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["CHI2_P", "NOISE_RTOL", "Z95", "FitWarning", "chi2_p_value", "chi2_warning",
           "noise_factors"]

#: Two-sided 95 % quantile of the standard normal distribution.
Z95 = 1.959963984540054

#: Two-sided probability below which chi2/dof is "far from 1".
CHI2_P = 1e-3
#: Relative change of the estimated sd at which the re-weighted fits stop.
NOISE_RTOL = 1e-4


class FitWarning(UserWarning):
    """The declared noise does not explain a fit's residuals (chi2/dof far from 1)."""


def chi2_p_value(chi2: float, dof: int) -> float:
    """Two-sided probability of a chi-square value at least as far from ``dof`` as ``chi2``.

    ``2 min(P(X <= chi2), P(X >= chi2))`` for ``X`` chi-square with ``dof`` degrees of freedom
    (NaN without degrees of freedom).
    """
    if dof < 1 or not math.isfinite(chi2):
        return float("nan")
    from scipy.special import chdtr, chdtrc  # lazily: scipy is not needed to import cdpr

    x = max(float(chi2), 0.0)
    return float(min(1.0, 2.0 * min(chdtr(dof, x), chdtrc(dof, x))))


def chi2_warning(chi2: float, dof: int) -> str:
    """A sentence when ``chi2 / dof`` is far from 1 (two-sided p below :data:`CHI2_P`), else ``""``."""
    p = chi2_p_value(chi2, dof)
    if not p < CHI2_P:
        return ""
    ratio = chi2 / dof
    why = ("the readings scatter more than the declared sensor noise says (or the model misses"
           " something): the intervals are too narrow" if ratio > 1 else
           "the readings scatter less than the declared sensor noise says: the intervals are"
           " too wide")
    return (f"chi2/dof = {ratio:.3g} with {dof} degrees of freedom (p = {p:.2g}): {why}; declare"
            " the readings' noise (Sensors noise_sd, --lA-noise/--lE-noise) or estimate it from"
            " the residuals (noise='estimate', --estimate-noise)")


def noise_factors(Y: np.ndarray, H: np.ndarray, winv: np.ndarray, n_parameters: int
                  ) -> np.ndarray:
    """Factors (3,) on the sd of the lB0, lA, lE readings that make each channel's chi2 its dof.

    Parameters
    ----------
    Y, H, winv
        Readings, the fit's predictions (3, N) [m] and the weights 1/sd (3, N), 0 where a
        channel is not recorded.
    n_parameters
        Fitted variables.

    Returns
    -------
    np.ndarray
        ``sqrt(chi2_c / dof_c)`` for lA and lE where recorded, 1 for the winch and the channels
        not recorded.
    """
    # each sample's lB0 reading goes to its own unknown lB0: the degrees of freedom are those of
    # the lA and lE readings, shared between them by their number
    readings = int(np.count_nonzero(winv[1:]))
    dof = readings - n_parameters
    out = np.ones(3)
    for c in (1, 2):
        on = winv[c] > 0
        if np.any(on) and dof > 0:
            chi2_c = float(np.sum(((Y[c] - H[c]) * winv[c])[on] ** 2))
            out[c] = math.sqrt(max(chi2_c, 1e-300) / (dof * np.count_nonzero(on) / readings))
    return out
