r"""Geometric calibration: anchors, attachments and length offsets from measured poses and lengths.

Each measured length of cable i at the measured pose k is modelled by the inverse kinematics of
:func:`cdpr.kinematics.cable_kinematics` (eqs. 7-8; with the cable's swivel pulley where the
model has one) plus a constant offset:

.. math:: L_{ik} = l(a_i, b_i; O'_k, R_k) + o_i
          \quad\bigl(= |a_i - O'_k - R_k b_i| + o_i \text{ without a pulley}\bigr)

with the anchor ``a_i`` in {F}, the attachment ``b_i`` in {M} and the offset ``o_i`` (a length
encoder's zero, the cable's unmodelled length) [m]. The parameters asked for minimise
:math:`\sum_{ik} (L_{ik} - L^{meas}_{ik})^2` by Gauss-Newton on the CasADi Jacobian of that one
expression (a :class:`casadi.Function` per pulley geometry, mapped over the poses). The cables
decouple (each one's parameters change only its own lengths), so the Jacobian is block diagonal
and each cable is solved by itself.

Frames (the gauge). The measured poses fix both frames: {F} is the frame they are measured in
and {M} the frame they locate, so a rigid motion of all anchors changes the lengths and there is
no gauge freedom left: the poses are the reference points. (Calibrating without measured poses
would leave the six of a rigid motion of anchors and poses together undetermined.) What the data
can still fail to determine is named by the Fisher matrix's diagnosis
(:func:`cdpr.identify.diagnosis.fisher_diagnosis`): e.g. with poses that never rotate, an anchor
and its attachment move together unseen (``a_i - b_i`` alone enters); with planar poses, the
out-of-plane coordinates; with cable directions that hardly vary, an offset and the anchor's
shift along the cable. Such a request returns a :class:`~cdpr.calibrate.result.Calibration` with
``identifiable=False`` and no estimates.

Uncertainty. The lengths are taken as independent with one sd ``noise_sd`` (declared, or
estimated from the residuals as :math:`\sqrt{RSS/(n - p)}`), the poses as exact; the covariance
is ``noise_sd^2 (J^T J)^{-1}`` (linearised at the optimum) and the 95 % intervals are
``value -+ 1.96 se``.
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Sequence

import casadi as ca
import numpy as np

from cdpr import cache
from cdpr.calibrate.data import CalibrationData
from cdpr.calibrate.result import Calibration
from cdpr.errors import ConvergenceError, InvalidInputError
from cdpr.identify.diagnosis import fisher_diagnosis
from cdpr.identify.noise import CHI2_P, FitWarning, chi2_p_value
from cdpr.identify.results import ParameterEstimate
from cdpr.kinematics import cable_kinematics
from cdpr.robot import Robot
from cdpr.rotations import euler_to_matrix

__all__ = ["COMPONENTS", "GROUPS", "calibrate", "length_function", "parameter_names"]

#: The parameter groups and the columns of one cable's parameter vector
#: ``[a_x, a_y, a_z, b_x, b_y, b_z, o]`` each group holds.
GROUPS = {"anchors": (0, 1, 2), "attachments": (3, 4, 5), "offsets": (6,)}
#: Names of the seven entries of one cable's parameter vector.
COMPONENTS = ("anchor[{}].x", "anchor[{}].y", "anchor[{}].z", "attachment[{}].x",
              "attachment[{}].y", "attachment[{}].z", "offset[{}]")


def length_function(pulley: tuple[np.ndarray, float] | None) -> ca.Function:
    """``(z, O', R) -> (L, dL/dz)`` of one cable, ``z = [a (3), b (3), o]`` [m].

    The length is :func:`cdpr.kinematics.cable_kinematics`'s (the swivel pulley ``pulley``,
    ``(axis, radius)``, held fixed) plus the offset ``o``; ``R`` enters as 9 numbers
    (column-major). Built once per pulley geometry (:mod:`cdpr.cache`).
    """
    key = None if pulley is None else (tuple(float(v) for v in pulley[0]), float(pulley[1]))

    def build() -> ca.Function:
        z, O, Rv = ca.SX.sym("z", 7), ca.SX.sym("O", 3), ca.SX.sym("R", 9)
        R = ca.reshape(Rv, 3, 3)
        L = cable_kinematics(z[0:3], z[3:6], O, R, pulley)[1] + z[6]
        return ca.Function("calibration_length", [z, O, Rv], [L, ca.jacobian(L, z)])

    return cache.cached(("calibrate.length", key), build)


def parameter_names(cables: Sequence[str], fit: Sequence[str]) -> tuple[str, ...]:
    """The names of the fitted parameters, cable by cable (``anchor[<cable>].x`` ...)."""
    cols = _columns(fit)
    return tuple(COMPONENTS[j].format(c) for c in cables for j in cols)


def _columns(fit: Sequence[str]) -> list[int]:
    return sorted(j for g in fit for j in GROUPS[g])


def _fit_groups(fit: str | Sequence[str]) -> tuple[str, ...]:
    items = [s.strip() for s in fit.split(",")] if isinstance(fit, str) else list(fit)
    if (not items or any(not isinstance(g, str) or g not in GROUPS for g in items)
            or len(set(items)) != len(items)):
        raise InvalidInputError("fit", fit, f"one or more of {list(GROUPS)}, each once")
    return tuple(g for g in GROUPS if g in items)


def _evaluate(funs: list[ca.Function], Z: np.ndarray, O: np.ndarray, Rv: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray]:
    """Model lengths (N, m) [m] and Jacobians (m, N, 7) of every cable at every pose."""
    n = O.shape[1]
    L, J = np.zeros((n, len(funs))), np.zeros((len(funs), n, 7))
    for i, f in enumerate(funs):
        li, ji = f.map(n)(Z[i], O, Rv)
        L[:, i] = np.asarray(li).ravel()
        J[i] = np.asarray(ji).reshape(n, 7)
    return L, J


def _positive(value: object) -> bool:
    return (isinstance(value, (int, float)) and not isinstance(value, bool)
            and bool(np.isfinite(value)) and value > 0)


def _check(robot: Robot, data: CalibrationData, k: int, noise_sd: float | None, tol: float,
           max_iter: int) -> list[int]:
    if not isinstance(robot, Robot):
        raise InvalidInputError("robot", robot, "a cdpr.Robot")
    if not isinstance(data, CalibrationData):
        raise InvalidInputError("data", data, "a cdpr.calibrate.CalibrationData")
    names = [c.name for c in robot.cables]
    unknown = [c for c in data.cables if c not in names]
    if unknown:
        raise InvalidInputError("data.cables", unknown[0], f"a name among the robot's ordinary"
                                f" cables {names} (compliant actuators are not calibrated)")
    if data.n_poses <= k:
        raise InvalidInputError("data.poses", f"{data.n_poses} poses", f"more than {k} poses:"
                                f" each cable's {k} parameters are determined by its own"
                                f" {data.n_poses} lengths alone, and at least one more is needed"
                                " to see the noise")
    if noise_sd is not None and not _positive(noise_sd):
        raise InvalidInputError("noise_sd", noise_sd, "a finite sd > 0 [m] of the length"
                                " readings, or None to estimate it from the residuals")
    if not _positive(tol):
        raise InvalidInputError("tol", tol, "a finite step tolerance > 0 [m]")
    if not (isinstance(max_iter, int) and not isinstance(max_iter, bool) and max_iter >= 1):
        raise InvalidInputError("max_iter", max_iter, "an iteration limit, an integer >= 1")
    return [names.index(c) for c in data.cables]


def calibrate(robot: Robot, data: CalibrationData,
              fit: str | Sequence[str] = ("anchors", "attachments", "offsets"), *,
              noise_sd: float | None = None, tol: float = 1e-13,
              max_iter: int = 50) -> Calibration:
    """Identify anchors, attachments and length offsets from measured poses and lengths.

    Parameters
    ----------
    robot
        The model: its anchors and attachments are the start, its pulleys are held.
    data
        Measured poses and the lengths of some or all of the robot's ordinary cables
        (:class:`~cdpr.calibrate.data.CalibrationData`).
    fit
        Groups to fit among ``"anchors"`` (in {F}), ``"attachments"`` (in {M}) and
        ``"offsets"`` (measured minus model length), as a sequence or a comma-separated
        string; the others are held at the model's values (offsets at 0).
    noise_sd
        Sd of the length readings [m]; None estimates it from the residuals.
    tol
        Gauss-Newton stops when no parameter moves more than this [m].
    max_iter
        Iteration limit.

    Returns
    -------
    Calibration
        With ``identifiable=False`` (no estimates) when the poses cannot determine the request;
        its diagnosis names the parameters.

    Raises
    ------
    InvalidInputError
        Bad ``fit``, ``noise_sd``, ``tol`` or ``max_iter``, a measured cable the robot lacks,
        or no more poses than parameters per cable. Bad data are refused when
        :class:`~cdpr.calibrate.data.CalibrationData` is built
        (:class:`~cdpr.errors.DataFileError`).
    ConvergenceError
        A non-finite length (an attachment on its anchor) or no convergence in ``max_iter``.
    """
    groups = _fit_groups(fit)
    cols = _columns(groups)
    idx = _check(robot, data, len(cols), noise_sd, tol, max_iter)
    names = parameter_names(data.cables, groups)
    cables = [robot.cables[i] for i in idx]
    funs = [length_function(c.pulley) for c in cables]
    Z = np.array([[*c.anchor, *c.attachment, 0.0] for c in cables])
    rot = np.array([euler_to_matrix(e) for e in data.poses[:, 3:]])
    O, Rv = data.poses[:, :3].T.copy(), rot.transpose(0, 2, 1).reshape(-1, 9).T.copy()
    y = data.lengths
    L, J = _evaluate(funs, Z, O, Rv)
    diag = fisher_diagnosis(names, _fisher(J, cols))
    if not diag.identifiable:
        return Calibration(names, False, diag, "start")
    iterations = 0
    for iterations in range(1, max_iter + 1):  # noqa: B007 (the count is reported)
        if not np.all(np.isfinite(L)) or not np.all(np.isfinite(J)):
            raise ConvergenceError("calibration: a cable length is not finite (an attachment on"
                                   " its anchor, or a cable along its pulley's axis)")
        step = np.zeros_like(Z)
        for i in range(len(cables)):  # the cables decouple: one small least squares each
            step[i, cols] = np.linalg.lstsq(J[i][:, cols], y[:, i] - L[:, i], rcond=None)[0]
        cost = float(np.sum((y - L) ** 2))
        for _ in range(30):  # halve a step that does not lower the misfit
            L1, J1 = _evaluate(funs, Z + step, O, Rv)
            if np.all(np.isfinite(L1)) and float(np.sum((y - L1) ** 2)) <= cost * (1 + 1e-12):
                break
            step = step / 2
        Z, L, J = Z + step, L1, J1
        if float(np.abs(step).max()) <= tol:
            break
    else:
        raise ConvergenceError(f"calibration: Gauss-Newton did not converge in {max_iter}"
                               f" iterations (last step {float(np.abs(step).max()):.3g} m)")
    F = _fisher(J, cols)
    diag = fisher_diagnosis(names, F)
    if not diag.identifiable:
        return Calibration(names, False, diag, "optimum")
    res = y - L
    rss = float(np.sum(res**2))
    dof = res.size - len(names)
    sd = float(np.sqrt(rss / dof)) if noise_sd is None else float(noise_sd)
    cov = sd**2 * np.linalg.inv(F)
    se = np.sqrt(np.diag(cov))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(se, se)
    start = np.array([[*c.anchor, *c.attachment, 0.0] for c in cables])[:, cols].ravel()
    estimates = tuple(ParameterEstimate(n, "m", float(s), float(v), float(e)) for n, s, v, e
                      in zip(names, start, Z[:, cols].ravel(), se, strict=True))
    chi2 = rss / sd**2 if sd > 0 else float("nan")
    found = () if noise_sd is None else _chi2_warning(chi2, dof)
    for w in found:
        warnings.warn(w, FitWarning, stacklevel=2)
    new = list(robot.cables)
    for i, z in zip(idx, Z, strict=True):
        new[i] = dataclasses.replace(new[i], anchor=z[0:3].copy(), attachment=z[3:6].copy())
    return Calibration(names, True, diag, "optimum", estimates, cov, corr,
                       dataclasses.replace(robot, cables=tuple(new)),
                       {c: float(z[6]) for c, z in zip(data.cables, Z, strict=True)}, res,
                       data.cables, sd, noise_sd is None, chi2, dof, iterations, found)


def _chi2_warning(chi2: float, dof: int) -> tuple[str, ...]:
    """A sentence when the declared sd does not explain the residuals (two-sided p < CHI2_P)."""
    p = chi2_p_value(chi2, dof)
    if not p < CHI2_P:
        return ()
    why = ("the lengths scatter more than the declared noise_sd (or the model misses something:"
           " a pose error, a pulley, cable stretch): the intervals are too narrow"
           if chi2 > dof else "the lengths scatter less than the declared noise_sd: the"
           " intervals are too wide")
    return (f"chi2/dof = {chi2 / dof:.3g} with {dof} degrees of freedom (p = {p:.2g}): {why};"
            " leave noise_sd unset (no --noise) to estimate it from the residuals",)


def _fisher(J: np.ndarray, cols: list[int]) -> np.ndarray:
    """Block-diagonal ``J^T J`` (p, p) of the fitted columns (unit noise) [1/m^0]."""
    blocks = [Ji[:, cols].T @ Ji[:, cols] for Ji in J]
    k = len(cols)
    F = np.zeros((k * len(blocks), k * len(blocks)))
    for i, b in enumerate(blocks):
        F[i * k:(i + 1) * k, i * k:(i + 1) * k] = b
    return F
