"""Innovation gating of the filters' readings: reject or de-weight outliers, per reading.

The readings ``z = [lB0_enc, lA_enc]`` are judged in turn, as a sequential update processes them
(``nu = z - h(x-)``, ``S`` the predicted innovation covariance, readings included): the winch
reading by ``d_B = nu_B^2 / S_BB``; the sensor's conditioned on the winch reading when that is
used, ``d_A = (nu_A - S_AB / S_BB nu_B)^2 / (S_AA - S_AB^2 / S_BB)`` (its innovation given the
winch: the prior of lA alone is wide because lB0's random walk is, the winch encoder pins it), else
``nu_A^2 / S_AA``. For a consistent filter each ``d`` is chi-square with one degree of freedom, so
the gate
``gamma = chi2.ppf(probability, 1) = (Phi^-1((1 + probability) / 2))^2`` (closed form, standard
normal quantile) passes a good reading with ``probability``. A reading beyond the gate is

- ``"reject"``: not used at all. The update is the masked one of the accepted readings only
  (``M = diag(accepted)``, ``K = P_xz M (M S M + I - M)^-1``): the rejected reading's column of
  the gain is exactly zero, so the state moves by the accepted readings alone (none accepted:
  ``x+ = x-``, ``P+ = P-``, the prediction);
- ``"inflate"``: used with its variance enlarged so that its ``d`` equals the gate (``R_BB +
  nu_B^2 / gamma - S_BB``, likewise for lA with its conditional terms). The correction it causes,
  in its own units, is then at most ``sqrt(gamma)`` prior standard deviations of the predicted
  reading and falls as ``1 / |nu|`` for a far outlier (a bounded-influence update, as Huber's);
- ``"off"``: used as it is (the plain Kalman update; ``gated`` still reports ``d_i > gamma``).

The joint NIS ``nu^T S^-1 nu`` (2 degrees of freedom, before gating) is reported as before; a
persistent bias shows as a window of large joint NIS values
(:meth:`cdpr.estimation.ekf.FilterResult.inconsistent`). A persistent change beyond the gate (an
undeclared lA offset of many sd) is rejected at every sample: the filter then runs on the winch
reading and the static model alone, and flags every sample; ``"inflate"`` keeps using such
readings, de-weighted; a declared offset (``lA_bias_sd``) is estimated instead.
"""

from __future__ import annotations

from statistics import NormalDist

import casadi as ca

from cdpr.errors import InvalidInputError

__all__ = ["OUTLIERS", "check_outliers", "gate", "gate_threshold", "used_innovation"]

#: What a filter does with a reading beyond its gate (see the module docstring).
OUTLIERS = ("reject", "inflate", "off")


def gate_threshold(probability: float) -> float:
    """The 1-dof chi-square quantile ``gamma`` passing a consistent reading with ``probability``.

    Parameters
    ----------
    probability
        In (0, 1), e.g. 0.9999 (gate at 3.89 sd, gamma = 15.13).

    Raises
    ------
    InvalidInputError
        If ``probability`` is not a number in (0, 1).
    """
    if not (isinstance(probability, (int, float)) and 0.0 < probability < 1.0):
        raise InvalidInputError("gate", probability, "a probability in (0, 1), e.g. 0.9999")
    return NormalDist().inv_cdf(0.5 * (1.0 - float(probability))) ** 2  # the tail: no rounding


def used_innovation(nu: ca.MX, use: ca.MX) -> ca.MX:
    """``nu`` with the rejected readings' entries set to 0 (exactly, whatever their value)."""
    return ca.vertcat(*[ca.if_else(use[i], nu[i], 0) for i in range(2)])


def check_outliers(outliers: str) -> str:
    """``outliers`` itself if it is one of :data:`OUTLIERS`."""
    if outliers not in OUTLIERS:
        raise InvalidInputError("outliers", outliers, f"one of {OUTLIERS}")
    return outliers


def gate(nu: ca.MX, S: ca.MX, gamma: float, outliers: str
         ) -> tuple[ca.MX, ca.MX, ca.MX, ca.MX, ca.MX]:
    """Symbolic gate of a 2-reading innovation (see the module docstring).

    Parameters
    ----------
    nu
        Innovation ``z - h`` (2,).
    S
        Predicted innovation covariance, readings' covariance ``R`` included (2, 2).
    gamma
        The gate (:func:`gate_threshold`).
    outliers
        One of :data:`OUTLIERS`.

    Returns
    -------
    use, S_used, extra, d, gated
        ``use`` the 0/1 mask of the readings used (2,), ``S_used = M S' M + I - M`` with ``S' =
        S + diag(extra)`` (invertible; the identity on rejected readings), ``extra`` the variance
        added to ``R`` per reading [m^2], ``d`` the per-reading normalised innovations squared,
        ``gated`` 1 where ``d > gamma``. The joint update with ``S_used`` is the sequential one.
    """
    check_outliers(outliers)
    zero = ca.MX(0)
    # the winch reading first, by its own prior statistic
    d_B = nu[0] ** 2 / S[0, 0]
    gated_B = d_B > gamma
    extra_B = ca.if_else(gated_B, d_B * S[0, 0] / gamma - S[0, 0], zero) \
        if outliers == "inflate" else zero
    use_B = 1 - gated_B if outliers == "reject" else ca.MX(1)
    # then the sensor's, conditioned on the winch reading when that is used
    S_BB = S[0, 0] + extra_B
    nu_c, S_c = nu[1] - S[0, 1] / S_BB * nu[0], S[1, 1] - S[0, 1] ** 2 / S_BB
    nu_A, S_A = ca.if_else(use_B, nu_c, nu[1]), ca.if_else(use_B, S_c, S[1, 1])
    d_A = nu_A**2 / S_A
    gated_A = d_A > gamma
    extra_A = ca.if_else(gated_A, nu_A**2 / gamma - S_A, zero) if outliers == "inflate" else zero
    use_A = 1 - gated_A if outliers == "reject" else ca.MX(1)
    use, extra = ca.vertcat(use_B, use_A), ca.vertcat(extra_B, extra_A)
    d, gated = ca.vertcat(d_B, d_A), ca.vertcat(gated_B, gated_A)
    M = ca.diag(use)
    S_used = ca.mtimes([M, S + ca.diag(extra), M]) + ca.diag(1 - use)
    return use, S_used, extra, d, gated
