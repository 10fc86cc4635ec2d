"""Parameter identification as one IPOPT least-squares problem over every sample's equilibrium.

For experiments with N samples in all and a chosen set of p parameters theta, the decision
variables are theta and every sample's full actuator state ``w_k`` (8 entries, docs/model.md
section 2.5), and the problem is::

    min   sum_k sum_c ((y_kc - h_c(w_k, theta)) / sigma_c)^2
    s.t.  r(w_k, pose_k; theta) = 0        (the 7 equations of the actuator model, each k)
          tB_k, tD_k >= 0

where the channels c are the winch (lB0), the spring-branch encoder (lA) and, when recorded, the
EE2 encoder (lE); ``h_c = (1 + scale_error_c) x_c + offset_c`` is the encoder model of
:mod:`cdpr.sensors.encoder` and ``sigma_c`` its reading sd. The residual ``r`` is the actuator
model's own (:meth:`cdpr.actuator.model.ActuatorModel.expressions`, with the fitted fields as
symbols), so there is no second copy of the equations. The true lB0 of each sample is a nuisance
unknown, measured by the winch encoder.

Uncertainty: the Gauss-Newton (Fisher) matrix of the whitened residuals, with each sample's
state eliminated through the implicit function theorem (``dw/dtheta`` from ``r = 0``) and each
sample's lB0 eliminated as a nuisance (a Schur complement), gives the covariance of theta.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import casadi as ca
import numpy as np

from cdpr.actuator.model import ActuatorModel
from cdpr.actuator.solver import ActuatorSolver
from cdpr.cache import cached, thread_key
from cdpr.checks import content_key
from cdpr.errors import ConvergenceError, InvalidInputError, UnreachableError
from cdpr.identify.data_checks import check_ranges, check_samples, check_start, stack
from cdpr.identify.diagnosis import fisher_diagnosis, fisher_matrix
from cdpr.identify.held import check_held
from cdpr.identify.noise import NOISE_RTOL, noise_factors
from cdpr.identify.parameters import FITTABLE, MODEL_PARAMETERS, check_fit
from cdpr.identify.results import IdentificationResult, ParameterEstimate, SpringCurveEstimate
from cdpr.identify.spring_fit import (
    FORCE_SCALE,
    SPRING_CURVE,
    CurveParameters,
    check_knots,
    knots_from_readings,
)
from cdpr.pose import Pose
from cdpr.robot import Robot
from cdpr.sensors.data import Experiment
from cdpr.sensors.encoder import Sensors

__all__ = ["CHANNELS", "Identifier", "identify"]

#: Measured channels and their index in the actuator state (docs/model.md section 2.5).
CHANNELS = {"lB0": 7, "lA": 6, "lE": 3}


class Identifier:
    """Fits a chosen set of parameters of one robot's compliant actuator and its encoders.

    Parameters
    ----------
    robot
        The starting model (its values are the fit's starting point and the values of every
        parameter not fitted).
    fit
        Names to fit (:data:`cdpr.identify.parameters.FITTABLE`, or ``spring_curve`` for the
        spring's monotone force table, :mod:`cdpr.identify.spring_fit`), a sequence or
        ``"kA,EA_B"``.
    sensors
        The encoders with their starting offsets and scale errors, whose reading sd weight the
        residuals (default: :meth:`cdpr.sensors.encoder.Sensors.prototype`).
    actuator
        Name or index of the compliant actuator (default: the only one).
    knots
        For ``spring_curve``: the number of knots, spread evenly over the extensions
        ``lA - lA0`` the lA readings cover, or the knot extensions [m] themselves.

    Notes
    -----
    The fit's Functions and its NLP (the data are the NLP's parameters) live in :mod:`cdpr.cache`,
    keyed by the robot's fingerprint, the actuator, the fitted names, the encoders' offsets and
    scale errors, the knots and (for the NLP) the total number of samples: a refit on the same
    robot, parameter set and sample count, by this identifier or a new one, reuses them and
    costs one IPOPT solve.
    """

    def __init__(self, robot: Robot, fit: str | Sequence[str], sensors: Sensors | None = None,
                 actuator: str | int | None = None, knots: int | Sequence[float] = 5) -> None:
        self.robot = robot
        self.names = check_fit(fit)
        self.sensors = Sensors.prototype() if sensors is None else sensors
        if not isinstance(self.sensors, Sensors):
            raise InvalidInputError("sensors", sensors, "a cdpr.sensors.Sensors")
        self.model = ActuatorModel(robot, actuator)
        self.solver = ActuatorSolver(robot, actuator)
        self.knots = check_knots(knots)
        # what the fit's functions are built from besides the robot: the fitted names and the
        # encoders' offsets and scale errors (their noise only weights the data)
        self._key = (robot.fingerprint, self.model.actuator.name, self.names, content_key(
            tuple((ch, e.offset, e.scale_error) for ch, e in self.sensors.channels().items())))
        if SPRING_CURVE not in self.names:
            self._build(None)
        else:  # the curve's knots may come from the data: built in fit()
            self._build(self.knots if isinstance(self.knots, np.ndarray) else
                        np.linspace(*self.model.actuator.spring_range, self.knots))

    def _build(self, knots: np.ndarray | None) -> None:
        """The fit's variables and symbolic functions (with the spring curve at ``knots``).

        Sets ``variables`` (the fitted scalars, the curve expanded into its variables),
        ``start``, ``scale``, ``lower`` (bounds of the scaled variables) and ``curve``; built
        once per robot, fitted names, encoder errors and knot set (:mod:`cdpr.cache`).
        """
        key = (*self._key, () if knots is None else tuple(float(k) for k in knots))
        self._fkey = key
        b = cached(("identify.functions", *key), lambda: self._functions(knots))
        self.variables: tuple[str, ...] = b["variables"]
        self.start, self.scale, self.lower = b["start"], b["scale"], b["lower"]
        self.curve: CurveParameters | None = b["curve"]
        self._r, self._h, self._jac = b["_r"], b["_h"], b["_jac"]
        self.held: tuple[str, ...] = b["held"]
        self._held_start, self._jac_held = b["held_start"], b["_jac_held"]

    def _functions(self, knots: np.ndarray | None) -> dict[str, Any]:
        """The fit's variables and its CasADi Functions (residual, readings, Jacobians)."""
        curve = None if knots is None else CurveParameters.from_actuator(
            self.model.actuator, np.asarray(knots, float))
        names: list[str] = []
        start: list[float] = []
        scale: list[float] = []
        lower: list[float] = []
        for n in self.names:
            if n == SPRING_CURVE and curve is not None:
                names += curve.names
                start += list(curve.start)
                scale += [FORCE_SCALE] * len(curve.names)
                lower += list(curve.lower)
            else:
                names.append(n)
                start.append(self._start_value(n))
                scale.append(FITTABLE[n].scale)
                lower.append(-np.inf)
        st, sc = np.array(start), np.array(scale)
        z = ca.SX.sym("z", len(names))
        value = {n: st[i] + sc[i] * z[i] for i, n in enumerate(names)}
        params: dict[str, Any] = {n: v for n, v in value.items() if n in MODEL_PARAMETERS}
        if curve is not None:  # the spring-law hook of the one model
            params["spring"] = curve.law([value[n] for n in curve.names])
        s = self.model.expressions(params)
        w, pose = s["w"], s["pose"]
        h = []
        for ch, idx in CHANNELS.items():
            enc = self._encoder(ch)
            offset = value.get(f"{ch}_offset", enc.offset if enc else 0.0)
            gain = 1 + value.get(f"{ch}_scale", enc.scale_error if enc else 0.0)
            h.append(gain * w[idx] + offset)
        return {
            "variables": tuple(names), "start": st, "scale": sc, "lower": np.array(lower),
            "curve": curve, **self._held_functions(z, value, params),
            "_r": ca.Function("r_fit", [w, pose, z], [s["r"]]),
            "_h": ca.Function("h_fit", [w, z], [ca.vertcat(*h)]),
            "_jac": ca.Function("jac_fit", [w, pose, z], [
                ca.jacobian(s["r"], w), ca.jacobian(s["r"], z),
                ca.jacobian(ca.vertcat(*h), w), ca.jacobian(ca.vertcat(*h), z)])}

    def _held_functions(self, z: Any, value: dict[str, Any], params: dict[str, Any]
                        ) -> dict[str, Any]:
        """The held parameters and their Jacobians, for :mod:`cdpr.identify.held`.

        Held: every fittable parameter not fitted (a sensor's only with its encoder; not kA
        when a spring curve replaces the linear law). Returns their names, start values and
        ``(w, pose, z) -> (dr/dzh, dh/dzh)`` at the held values (``zh = 0``).
        """
        held = [n for n in FITTABLE if n not in self.names
                and (FITTABLE[n].channel is None or self._encoder(FITTABLE[n].channel))
                and not (n == "kA" and "spring" in params)]
        zh = ca.SX.sym("zh", len(held))
        start = np.array([self._start_value(n) for n in held])
        hv = {n: start[i] + FITTABLE[n].scale * zh[i] for i, n in enumerate(held)}
        s = self.model.expressions({**params, **{n: v for n, v in hv.items()
                                                 if n in MODEL_PARAMETERS}})
        h = []
        for ch, idx in CHANNELS.items():
            enc = self._encoder(ch)
            both = {**value, **hv}
            offset = both.get(f"{ch}_offset", enc.offset if enc else 0.0)
            gain = 1 + both.get(f"{ch}_scale", enc.scale_error if enc else 0.0)
            h.append(gain * s["w"][idx] + offset)
        at = ca.substitute([ca.jacobian(s["r"], zh), ca.jacobian(ca.vertcat(*h), zh)], [zh],
                           [ca.SX.zeros(len(held))])
        return {"held": tuple(held), "held_start": start,
                "_jac_held": ca.Function("jac_held", [s["w"], s["pose"], z], at)}

    def _encoder(self, channel: str) -> Any:
        return self.sensors.channels().get(channel)

    def _start_value(self, name: str) -> float:
        par = FITTABLE[name]
        if par.channel is None:
            return float(getattr(self.model.actuator, name))
        enc = self._encoder(par.channel)
        return float(getattr(enc, par.field)) if enc is not None else 0.0

    def _nlp(self, n: int) -> ca.Function:
        """The IPOPT problem of ``n`` samples, the data its parameters (:mod:`cdpr.cache`).

        Built once per robot, fit and sample count, per thread (IPOPT's linear solver and
        ``stats()`` belong to one call at a time).
        """
        return cached(thread_key("identify.nlp", *self._fkey, n), lambda: self._build_nlp(n))

    def _build_nlp(self, n: int) -> ca.Function:
        p = len(self.variables)
        z = ca.SX.sym("z", p)
        X = ca.SX.sym("X", 7, n)  # C, lE, tB, tD, lA of every sample
        U = ca.SX.sym("U", 1, n)  # lB0 = L0 + sB U: the winch length in winch-sd units
        L0 = ca.SX.sym("L0", 1, n)
        sB = ca.SX.sym("sB")
        Y = ca.SX.sym("Y", 3, n)
        P = ca.SX.sym("P", 12, n)
        winv = ca.SX.sym("winv", 3, n)
        W = ca.vertcat(X, L0 + sB * U)
        Z = ca.repmat(z, 1, n)
        R = self._r.map(n)(W, P, Z)
        H = self._h.map(n)(W, Z)
        f = ca.sumsqr((Y - H) * winv)
        nlp = {"x": ca.vertcat(z, ca.vec(X), ca.vec(U)),
               "p": ca.vertcat(ca.vec(Y), ca.vec(P), ca.vec(winv), ca.vec(L0), sB),
               "f": f, "g": ca.vec(R)}
        opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                "ipopt.tol": 1e-10, "ipopt.max_iter": 300, "error_on_fail": False,
                # variables scaled by hand: theta by its scale, lB0 by the winch's sd, the
                # rest are SI lengths and tensions of order 0.01-10
                "ipopt.nlp_scaling_method": "none", "ipopt.mu_strategy": "adaptive"}
        return ca.nlpsol(f"identify_{n}", "ipopt", nlp, opts)

    def _initial_states(self, Y: np.ndarray, P: np.ndarray) -> np.ndarray:
        """Every sample's equilibrium at the starting values, from the winch readings."""
        enc = self.sensors.lB0
        lB0 = (Y[0] - enc.offset) / enc.gain
        if np.all(P == P[:, :1]):  # one pose for every sample (no pose column): built once
            poses = [Pose.from_vector(P[:, 0])] * P.shape[1]
        else:
            poses = [Pose.from_vector(P[:, k]) for k in range(P.shape[1])]
        res = self.solver.trajectory(lB0, poses=poses)
        bad = np.flatnonzero(~np.asarray(res.converged) | ~np.asarray(res.taut_B)
                             | ~np.asarray(res.taut_D))
        if bad.size:
            raise UnreachableError(
                f"the starting model has no equilibrium with both cables taut at {bad.size} "
                f"sample(s) (first: sample {bad[0]}, lB0 = {lB0[bad[0]]:.6g} m); nothing is "
                "dropped: remove those samples or start from a closer model", "slack_B",
                float(lB0[bad[0]]), index=int(bad[0]))
        C = np.asarray(res.C)
        return np.column_stack([C, res.lE, res.tension_B, res.tension_D, res.lA, res.lB0]).T

    def fisher(self, W: np.ndarray, P: np.ndarray, z: np.ndarray, winv: np.ndarray
               ) -> np.ndarray:
        """Fisher matrix of the scaled parameters ``z`` (:func:`~.diagnosis.fisher_matrix`).

        ``W`` (8, N) states, ``P`` (12, N) poses, ``winv`` (3, N) weights.
        """
        return fisher_matrix(self._jac, W, P, z, winv)

    def _solve(self, Y: np.ndarray, winv: np.ndarray, P: np.ndarray, W0: np.ndarray,
               z: np.ndarray, W: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray,
                                                                     float, int]:
        """One IPOPT solve from ``z`` and the states ``W`` (default ``W0``, the start's).

        Returns the scaled parameters, the states (8, N), chi2 and the iterations.
        """
        n, p = Y.shape[1], len(self.variables)
        W = W0 if W is None else W
        lbx = np.full((7, n), -np.inf)
        lbx[4:6] = 0.0  # cables only pull
        sB = self.sensors.lB0.sd
        nlp = self._nlp(n)
        sol = nlp(x0=np.concatenate([z, W[:7].ravel(order="F"), (W[7] - W0[7]) / sB]),
                  p=np.concatenate([Y.ravel(order="F"), P.ravel(order="F"),
                                    winv.ravel(order="F"), W0[7], [sB]]),
                  lbx=np.concatenate([self.lower, lbx.ravel(order="F"),
                                      np.full(n, -np.inf)]),
                  lbg=0.0, ubg=0.0)
        stats = nlp.stats()
        if not stats["success"]:
            raise ConvergenceError(f"identification: IPOPT stopped with "
                                   f"{stats['return_status']}", float(np.max(np.abs(sol["g"]))))
        x = np.asarray(sol["x"]).ravel()
        W = np.vstack([x[p:p + 7 * n].reshape(7, n, order="F"), W0[7] + sB * x[p + 7 * n:]])
        return x[:p], W, float(sol["f"]), int(stats["iter_count"])

    def fit(self, experiments: Experiment | Sequence[Experiment], *, noise: str = "declared"
            ) -> IdentificationResult:
        """Fit the parameters to one or several experiments.

        Parameters
        ----------
        experiments
            One or more :class:`~cdpr.sensors.data.Experiment`.
        noise
            ``"declared"``: the readings' sd are the sensors'. ``"estimate"``: the lA and lE
            readings' sd are estimated from the residuals and the intervals follow
            (:mod:`cdpr.identify.noise`).

        Returns
        -------
        IdentificationResult
            Estimates with standard errors and 95 % intervals, correlations, residuals and the
            identifiability diagnosis. If the data cannot separate some parameters (at the
            start or at the optimum), those are named and no estimate is returned. A chi2/dof
            far from 1 is a :class:`~cdpr.identify.noise.FitWarning` and is in ``warnings``.

        Raises
        ------
        DataFileError
            Data that cannot determine the parameters (:mod:`cdpr.identify.data_checks`).
        UnreachableError
            If the starting model has no taut equilibrium at some sample.
        ConvergenceError
            If IPOPT fails.
        """
        if noise not in ("declared", "estimate"):
            raise InvalidInputError("noise", noise, "'declared' or 'estimate'")
        exps = [experiments] if isinstance(experiments, Experiment) else list(experiments)
        if not exps or not all(isinstance(e, Experiment) for e in exps):
            raise InvalidInputError("experiments", experiments, "one or more Experiment")
        check_ranges(exps, self.sensors, self.model.actuator, self.names)
        Y, winv, P = stack(exps, self.sensors, self.robot.pose)
        if SPRING_CURVE in self.names and not isinstance(self.knots, np.ndarray):
            enc = self.sensors.lA
            self._build(knots_from_readings((Y[1] - enc.offset) / enc.gain,
                                            self.model.actuator.lA0, self.knots))
        p = len(self.variables)
        check_samples(exps, Y, winv, P, p, self.sensors)
        W0 = self._initial_states(Y, P)
        z0 = np.zeros(p)
        check_start(exps, Y, self._predict(W0, z0), winv, self.model.actuator, self.names)
        diag0 = fisher_diagnosis(self.variables, self.fisher(W0, P, z0, winv))
        if not diag0.identifiable:
            return IdentificationResult.unidentifiable(self.variables, diag0, "start")
        z, W, chi2, iterations = self._solve(Y, winv, P, W0, z0)
        sd = None
        if noise == "estimate":  # re-weight each channel until its chi2 is its dof
            for _ in range(30):
                factors = noise_factors(Y, self._predict(W, z), winv, p)
                winv = winv / factors[:, None]
                z, W, chi2, it = self._solve(Y, winv, P, W0, z0)  # from the start: robust
                iterations += it
                if np.all(np.abs(factors - 1) < NOISE_RTOL):
                    break
            sd = {ch: float(1 / winv[i][winv[i] > 0][0]) for i, ch in enumerate(CHANNELS)
                  if i > 0 and np.any(winv[i] > 0)}
        F = self.fisher(W, P, z, winv)
        diag = fisher_diagnosis(self.variables, F)
        if not diag.identifiable:
            return IdentificationResult.unidentifiable(self.variables, diag, "optimum")
        cov = np.linalg.inv(F) * np.outer(self.scale, self.scale)
        theta = self.start + self.scale * z
        se = np.sqrt(np.diag(cov))
        est = tuple(ParameterEstimate(nm, FITTABLE[nm].unit if nm in FITTABLE else "N",
                                      float(self.start[i]), float(theta[i]), float(se[i]))
                    for i, nm in enumerate(self.variables))
        curve = None
        if self.curve is not None:
            idx = [self.variables.index(nm) for nm in self.curve.names]
            T = self.curve.transform
            curve = SpringCurveEstimate(self.curve.knots, T @ theta[idx],
                                        T @ cov[np.ix_(idx, idx)] @ T.T, T @ self.curve.start)
        start = (self.robot, self.model.actuator.name, self.sensors)
        H = self._predict(W, z)
        return IdentificationResult.fitted(start, exps, est, cov, diag, W, H, Y, winv, chi2,
                                           iterations, curve, noise_sd=sd,
                                           held=check_held(
                                               (self._jac, self._jac_held), W, P, z, winv,
                                               Y - H, (self.variables, self.scale, se),
                                               (self.held, self._held_start),
                                               chi2 / max(np.count_nonzero(winv[1:]) - p, 1)))

    def _predict(self, W: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Readings (3, N) [m] the model predicts at states ``W`` and scaled parameters ``z``."""
        n = W.shape[1]
        return np.asarray(self._h.map(n)(W, np.tile(np.asarray(z)[:, None], (1, n))))

def identify(robot: Robot, experiments: Experiment | Sequence[Experiment],
             fit: str | Sequence[str], sensors: Sensors | None = None,
             actuator: str | int | None = None, knots: int | Sequence[float] = 5, *,
             noise: str = "declared") -> IdentificationResult:
    """One-call identification: ``Identifier(robot, fit, sensors, actuator, knots).fit(...)``."""
    return Identifier(robot, fit, sensors, actuator, knots).fit(experiments, noise=noise)
