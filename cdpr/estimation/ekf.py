"""Extended Kalman filter over time on the quasi-static actuator model (issue 14, part 2).

State ``x = [lB0, e, b]`` [m]: the winch's true unstretched length, the departure ``e`` of EE2
from the static model, ``lE = lE_static(lB0) + e``, and a constant offset ``b`` of the lA reading
(prior sd ``lA_bias_sd``; 0, the default, keeps ``b = 0`` exactly: the two-state filter).
Process: a random walk on lB0 and e, standard deviations ``q_lB0`` and ``q_e`` [m] per sample; b
constant. Measurements ``z = [lB0_enc, lA_enc]``: the motor encoder reads lB0, the spring-branch
encoder reads ``lA(lB0, lE) + b``. A constant offset and a constant departure give the same
reading at one pose; they separate only as d lA / d lE changes along the motion, so with a
declared ``lA_bias_sd`` the reported sigma of lE includes what the readings cannot tell apart.

Both functions come from the one model, :class:`cdpr.actuator.model.ActuatorModel`:
``lE_static`` from the ``predict`` rootfinder, ``lA(lB0, lE)`` from a rootfinder on the same
residual with lE and lB0 given (equations r0-r5: force balance, elastic B-C and C-D, ``|CA| =
lA``; unknowns C, tB, tD, lA). The measurement Jacobian is CasADi's AD through both rootfinders
(the implicit function theorem). Where d lE / d lA is large (lB0 ~ 0.55-0.60 m) the sensor
carries little information on ``e``: its variance grows by the random walk and the reported sigma
of lE grows, while the encoder keeps the estimate bounded.

The outputs (lE, C, tA, tB, tD) and their standard deviations are linearised about the predicted
state: ``y(x+) ~ y(x-) + J (x+ - x-)``, ``sigma = sqrt(diag(J P+ J^T))``.
One update is one CasADi Function call (:attr:`QuasiStaticEKF.step`) through preallocated buffers
(:class:`FilterStepper`, two slots used in turn so that no state is copied between updates).
The readings' models are :class:`cdpr.sensors.encoder.Encoder` objects (the prototype's winch
encoder and LX-EP-40 by default); a filter uses their standard deviation :attr:`Encoder.sd`.

Each reading passes an innovation gate first (:mod:`cdpr.estimation.gating`): a reading whose
normalised innovation squared is beyond the 1-dof chi-square quantile of ``gate`` is rejected
(default), de-weighted (``outliers="inflate"``) or used anyway (``"off"``), and flagged per
sample in :class:`FilterResult` (``gated``, ``d``, :meth:`FilterResult.reasons`).

Built objects (the fixed-lE rootfinder, the linearisation, the step Function and its compiled
library) are kept by :func:`cdpr.cache.cached`, keyed by the robot's content
(:attr:`~cdpr.robot.Robot.fingerprint`), the actuator and the filter's settings: a second filter
on an equal robot builds nothing.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import casadi as ca
import numpy as np

from cdpr.actuator.model import EQ, MODES, ActuatorModel, S
from cdpr.actuator.newton import rootfinder
from cdpr.actuator.solver import ActuatorSolver
from cdpr.cache import cached
from cdpr.codegen import compile_function
from cdpr.errors import ConvergenceError, InvalidInputError
from cdpr.estimation.gating import check_outliers, gate, gate_threshold, used_innovation
from cdpr.estimation.stepper import FilterStepper
from cdpr.pose import Pose
from cdpr.robot import Robot
from cdpr.sensors.encoder import Encoder, lx_ep_40, winch_encoder

__all__ = ["OUTPUTS", "FilterResult", "QuasiStaticEKF"]

#: The filter's outputs per sample, in the order of ``FilterResult.y`` columns.
OUTPUTS = ("lE", "C_x", "C_y", "C_z", "tension_A", "tension_B", "tension_D")
_FIXED_UNKNOWNS = (S["C_x"], S["C_y"], S["C_z"], S["tB"], S["tD"], S["lA"])


@dataclass(frozen=True)
class FilterResult:
    """Per-sample estimates of a filter run (SI units, one row per sample).

    Attributes
    ----------
    y, sigma
        Estimates and standard deviations of :data:`OUTPUTS` [m, N], shape (n, 7).
    x, P
        Filter state ``[lB0, e, b]`` [m] (n, 3) and covariance [m^2] (n, 3, 3).
    nis
        Normalised innovation squared per sample (2 degrees of freedom, before gating).
    d
        Per sample and reading ``[lB0, lA]``: its normalised innovation squared (1 dof), (n, 2).
    gated
        Per sample and reading: beyond the gate ``gamma`` (rejected, or de-weighted with
        ``outliers="inflate"``), (n, 2) bool.
    gamma
        The gate (1-dof chi-square quantile).
    outliers
        What the filter did with a gated reading (:data:`cdpr.estimation.gating.OUTLIERS`).
    """

    y: np.ndarray
    sigma: np.ndarray
    x: np.ndarray
    P: np.ndarray
    nis: np.ndarray
    d: np.ndarray
    gated: np.ndarray
    gamma: float
    outliers: str

    def reasons(self) -> list[str]:
        """Per sample: ``""``, or why a reading was gated.

        E.g. ``"lA rejected: d = 1.2e+06 > gamma = 15.1"``.
        """
        verb = {"reject": "rejected", "inflate": "de-weighted", "off": "beyond the gate (used)"}
        return ["; ".join(f"{name} {verb[self.outliers]}: d = {d:.3g} > gamma = {self.gamma:.3g}"
                          for name, d, g in zip(("lB0", "lA"), dk, gk, strict=True) if g)
                for dk, gk in zip(self.d, self.gated, strict=True)]

    def inconsistent(self, window: int = 20, probability: float = 0.999) -> np.ndarray:
        """Samples in a window of readings the filter's model does not explain (a bias, a drift).

        The sum of the joint NIS over the ``window`` samples ending at each sample is chi-square
        with ``2 window`` degrees of freedom for a consistent filter (Bar-Shalom's NIS test); a
        sample is flagged when that sum is above its ``probability`` quantile. Samples before the
        first full window are not flagged. Gated samples are left out of the sums (their NIS is
        already flagged in :attr:`gated`).
        """
        if not (isinstance(window, int) and window >= 1):
            raise InvalidInputError("window", window, "an integer >= 1 (samples)")
        nis = np.where(self.gated.any(axis=1), 0.0, self.nis)
        n = np.convolve(np.ones(window), ~self.gated.any(axis=1), "full")[: nis.size]
        total = np.convolve(np.ones(window), nis, "full")[: nis.size]
        gate_threshold(probability)  # a probability in (0, 1), or a typed error
        from scipy.stats import chi2  # imported here: scipy.stats costs ~0.3 s at import cdpr

        limit = chi2.ppf(probability, 2 * np.maximum(n, 1))
        out = total > limit
        out[: window - 1] = False
        return out

    def __getattr__(self, name: str) -> np.ndarray:
        if name.startswith("sigma_") and name[6:] in OUTPUTS:
            return self.sigma[:, OUTPUTS.index(name[6:])]
        if name in OUTPUTS:
            return self.y[:, OUTPUTS.index(name)]
        raise AttributeError(name)


class QuasiStaticEKF:
    """EKF on the quasi-static model, fusing the motor encoder's lB0 and the sensor's lA.

    Parameters
    ----------
    robot
        The robot; EE1 held at ``pose`` (default ``robot.pose``).
    actuator
        Name or index of the compliant actuator.
    lB0_sensor, lA_sensor
        The readings' models (:class:`cdpr.sensors.encoder.Encoder`: resolution and noise);
        default the prototype's winch encoder (:func:`~cdpr.sensors.encoder.winch_encoder`,
        9.996e-6 m/count, no noise) and LX-EP-40 (:func:`~cdpr.sensors.encoder.lx_ep_40`,
        0.408 mm/count) with 0.4 mm of noise.
    q_lB0, q_e
        Random-walk standard deviations per sample of lB0 and of EE2's departure ``e`` from the
        static model [m].
    sigma_e0
        Initial standard deviation of ``e`` [m].
    lA_bias_sd
        Standard deviation of an unknown constant offset of the lA reading [m] (e.g. the
        sensor's zero calibration; default 0: the reading is unbiased).
    pose
        EE1's pose.
    gate
        Probability with which a consistent reading passes its innovation gate (default
        0.9999: ``gamma = 15.1``, 3.89 sd; :func:`cdpr.estimation.gating.gate_threshold`).
    outliers
        A reading beyond the gate is ``"reject"``-ed (default), ``"inflate"``-d (its variance
        raised to put it on the gate) or used (``"off"``); :mod:`cdpr.estimation.gating`.
    """

    #: Which filter builds :attr:`step` (a key of the built objects in :mod:`cdpr.cache`).
    kind = "ekf"

    def __init__(self, robot: Robot, actuator: str | int | None = None, *,
                 lB0_sensor: Encoder | None = None, lA_sensor: Encoder | None = None,
                 q_lB0: float = 1e-3, q_e: float = 2e-5, sigma_e0: float = 1e-3,
                 lA_bias_sd: float = 0.0, pose: Pose | None = None, gate: float = 0.9999,
                 outliers: str = "reject") -> None:
        for name, v in (("q_lB0", q_lB0), ("q_e", q_e), ("sigma_e0", sigma_e0)):
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
                raise InvalidInputError(name, v, "a finite number > 0 [m]")
        if not (isinstance(lA_bias_sd, (int, float)) and np.isfinite(lA_bias_sd)
                and lA_bias_sd >= 0):
            raise InvalidInputError("lA_bias_sd", lA_bias_sd, "a finite number >= 0 [m]")
        self.robot = robot
        self.solver = ActuatorSolver(robot, actuator)
        self.model: ActuatorModel = self.solver.model
        self.pose = pose if pose is not None else robot.pose
        for name, v in (("lB0_sensor", lB0_sensor), ("lA_sensor", lA_sensor)):
            if v is not None and not isinstance(v, Encoder):
                raise InvalidInputError(name, v, "a cdpr.sensors.Encoder or None")
        self.lB0_sensor = lB0_sensor if lB0_sensor is not None else winch_encoder()
        self.lA_sensor = lA_sensor if lA_sensor is not None else lx_ep_40("lA", noise_sd=4e-4)
        self.Q = np.array([q_lB0**2, q_e**2, 0.0])
        self.R = np.array([self.lB0_sensor.sd**2, self.lA_sensor.sd**2])
        self.sigma_e0 = float(sigma_e0)
        self.lA_bias_sd = float(lA_bias_sd)
        self.gamma = gate_threshold(gate)
        self.gate = float(gate)
        self.outliers = check_outliers(outliers)

    def _key(self, purpose: str, *settings: Any) -> tuple[Any, ...]:
        """Key of a built object in :mod:`cdpr.cache`: purpose, robot content, actuator, settings."""
        return (f"estimation.{purpose}", self.robot.fingerprint, self.model.actuator.name,
                *settings)

    def _step_key(self, purpose: str) -> tuple[Any, ...]:
        return self._key(purpose, self.kind, tuple(self.Q), tuple(self.R), self.gamma,
                         self.outliers)

    @cached_property
    def fixed_residual(self) -> ca.Function:
        """r0-r5 with lE and lB0 given: ``f([C, tB, tD, lA], [pose, lE, lB0]) -> r[6]``."""
        return cached(self._key("fixed_residual"), self._fixed_residual)

    def _fixed_residual(self) -> ca.Function:
        y = ca.SX.sym("y", len(_FIXED_UNKNOWNS))
        p = ca.SX.sym("p", 14)
        parts = [None] * len(S)
        for k, i in enumerate(_FIXED_UNKNOWNS):
            parts[i] = y[k]
        parts[S["lE"]], parts[S["lB0"]] = p[12], p[13]
        r = self.model.residual(ca.vertcat(*parts), p[0:12])[: EQ["length_A"] + 1]
        return ca.Function("residual_fixed_lE", [y, p], [r])

    @cached_property
    def fixed_rootfinder(self) -> ca.Function:
        """Rootfinder of :attr:`fixed_residual`: ``rf([C, tB, tD, lA], [pose, lE, lB0])``.

        The model's rootfinder (:func:`cdpr.actuator.newton.rootfinder`, fast_newton, cdpr's
        tolerances) on the model's residual with lE and lB0 given.
        """
        return cached(self._key("fixed_rootfinder"),
                      lambda: rootfinder("rf_fixed_lE", "fast_newton", self.fixed_residual))

    @cached_property
    def linearisation(self) -> ca.Function:
        """``lin(ys, yf, lE, lB0, pose) -> (y, H, J)`` at converged solutions (SX).

        The implicit function theorem on the two square systems gives ``g = d lE_static / d lB0``
        (predict mode) and ``d yf / d (lE, lB0)`` (fixed lE); with ``d (lE, lB0) / d x =
        [[g, 1], [1, 0]]`` they give the measurement Jacobian ``H = d [lB0, lA] / d x`` and the
        outputs' ``J = d y / d x``, without differentiating through the rootfinders.
        """
        return cached(self._key("linearisation"), self._linearisation)

    def _linearisation(self) -> ca.Function:
        ys, yf = ca.SX.sym("ys", 7), ca.SX.sym("yf", len(_FIXED_UNKNOWNS))
        lE, lB0, pose = ca.SX.sym("lE"), ca.SX.sym("lB0"), ca.SX.sym("pose", 12)
        rp = self.model.mode_residual("predict")(ys, ca.vertcat(pose, lB0))
        g = -ca.solve(ca.jacobian(rp, ys), ca.jacobian(rp, lB0))[MODES["predict"].x("lE")]
        q = ca.vertcat(lE, lB0)
        rf = self.fixed_residual(yf, ca.vertcat(pose, q))
        dyf_dq = -ca.solve(ca.jacobian(rf, yf), ca.jacobian(rf, q))
        dq_dx = ca.vertcat(ca.horzcat(g, 1), ca.horzcat(1, 0))
        dyf_dx = ca.mtimes(dyf_dq, dq_dx)
        w = ca.vertcat(yf[0:3], lE, yf[3], yf[4], yf[5], lB0)
        tA = self.model.points(w, pose)[4]
        y = ca.vertcat(lE, yf[0:3], tA, yf[3], yf[4])
        v = ca.vertcat(lE, yf, lB0)
        dv_dx = ca.vertcat(dq_dx[0, :], dyf_dx, dq_dx[1, :])
        J = ca.mtimes(ca.jacobian(y, v), dv_dx)
        H = ca.vertcat(dq_dx[1, :], dyf_dx[5, :])
        return ca.Function("ekflinearisation", [ys, yf, lE, lB0, pose], [y, H, J])

    @cached_property
    def step(self) -> ca.Function:
        """One update: ``(x, P, z, guess, pose) -> (x+, P+, y, sigma, guess+, nis, d, gated)``.

        ``guess`` is the predict-mode unknowns ``[C, lE, tB, tD, lA]`` of the last sample (the
        rootfinders' warm start); Q, R and the gate are the filter's. ``nis`` is the joint
        normalised innovation squared before gating, ``d`` and ``gated`` per reading
        (:func:`cdpr.estimation.gating.gate`).
        """
        return cached(self._step_key("step"), self._step)

    def _step(self) -> ca.Function:
        rf_p = self.model.rootfinder("predict", "fast_newton")
        rf_f = self.fixed_rootfinder
        x, z = ca.MX.sym("x", 3), ca.MX.sym("z", 2)
        P = ca.MX.sym("P", 3, 3)
        guess, pose = ca.MX.sym("guess", 7), ca.MX.sym("pose", 12)
        Pm = P + ca.diag(ca.DM(self.Q))
        ys = rf_p(guess, ca.vertcat(pose, x[0]))
        lE = ys[3] + x[1]
        yf = rf_f(ca.vertcat(ys[0:3], ys[4:7]), ca.vertcat(pose, lE, x[0]))
        y, H2, J2 = self.linearisation(ys, yf, lE, x[0], pose)
        H = ca.horzcat(H2, ca.DM([0.0, 1.0]))  # the offset adds to the lA reading
        J = ca.horzcat(J2, ca.DM.zeros(7, 1))  # and to no output
        h = ca.vertcat(x[0], yf[5] + x[2])
        R = ca.diag(ca.DM(self.R))
        Sm = ca.mtimes([H, Pm, H.T]) + R
        nu = z - h
        use, S_used, extra, d, gated = gate(nu, Sm, self.gamma, self.outliers)
        M = ca.diag(use)
        Hm, Rm = ca.mtimes(M, H), ca.mtimes([M, R + ca.diag(extra), M])
        K = ca.mtimes([Pm, Hm.T, ca.inv(S_used)])  # zero columns for the rejected readings
        xn = x + ca.mtimes(K, used_innovation(nu, use))
        IKH = ca.DM.eye(3) - ca.mtimes(K, Hm)
        Pn = ca.mtimes([IKH, Pm, IKH.T]) + ca.mtimes([K, Rm, K.T])  # Joseph
        yn = y + ca.mtimes(J, xn - x)
        sig = ca.sqrt(ca.diag(ca.mtimes([J, Pn, J.T])))
        nis = ca.mtimes([nu.T, ca.inv(Sm), nu])
        return step_function("ekf_step", [x, P, z, guess, pose], [xn, Pn, yn, sig, ys, nis, d,
                                                                   gated])

    def initial(self, lB0: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """State, covariance and rootfinder guess at a first reading ``lB0`` [m]."""
        res = self.solver.predict(lB0, pose=self.pose, strict=False)
        if not bool(res.converged):
            raise ConvergenceError(f"no static equilibrium at lB0 = {lB0} m to start the filter")
        guess = np.r_[np.asarray(res.C).ravel(), res.lE, res.tension_B, res.tension_D, res.lA]
        x = np.array([lB0, 0.0, 0.0])
        P = np.diag([self.R[0], self.sigma_e0**2, self.lA_bias_sd**2])
        return x, P, guess

    @cached_property
    def compiled_step(self) -> ca.Function:
        """The step compiled to C, or :attr:`step` itself without a compiler or cache.

        Compiled by :func:`cdpr.codegen.compile_function` (cached on disk), the loaded
        library kept by :mod:`cdpr.cache`.
        """
        return cached(self._step_key("compiled_step"),
                      lambda: compile_function(self.step) or self.step)

    def run(self, lB0_readings: np.ndarray, lA_readings: np.ndarray, *,
            compiled: bool = True) -> FilterResult:
        """Filter a sequence of readings (lB0 [m], lA [m]), one update per sample.

        Each update is one call of :attr:`step` (compiled by default) through preallocated
        numpy buffers that CasADi reads and writes in place.

        Readings beyond the gate are handled as the filter's ``outliers`` says and flagged in
        the result (``gated``, :meth:`FilterResult.reasons`).

        Raises
        ------
        InvalidInputError
            If the readings are not two finite sequences of the same length.
        ConvergenceError
            If a rootfinder fails (non-finite update), naming the sample.
        """
        zB = np.asarray(lB0_readings, dtype=float).ravel()
        zA = np.asarray(lA_readings, dtype=float).ravel()
        if zB.shape != zA.shape or zB.size == 0 or not np.all(np.isfinite(np.r_[zB, zA])):
            raise InvalidInputError("lA_readings", lA_readings,
                                    "finite readings, as many as lB0_readings")
        n = zB.size
        Y, Sg, X = np.zeros((n, 7)), np.zeros((n, 7)), np.zeros((n, 3))
        PP, nis, d, gated = np.zeros((n, 3, 3)), np.zeros(n), np.zeros((n, 2)), np.zeros((n, 2))
        st = self.stepper(float(zB[0]), compiled=compiled)
        z = st.z
        for k in range(n):
            z[0] = zB[k]
            z[1] = zA[k]
            try:
                st.update()
            except ConvergenceError as exc:
                raise ConvergenceError(f"the {self.kind.upper()} update failed at sample {k}: "
                                       f"{exc}") from exc
            X[k], PP[k], Y[k], Sg[k], d[k], gated[k] = st.x, st.P, st.y, st.sigma, st.d, st.gated
            nis[k] = st.nis[0]
        return FilterResult(y=Y, sigma=Sg, x=X, P=PP, nis=nis, d=d, gated=gated > 0.5,
                            gamma=self.gamma, outliers=self.outliers)

    def stepper(self, lB0: float, *, compiled: bool = True, pose: Pose | None = None
                ) -> FilterStepper:
        """A :class:`FilterStepper` started at a first winch reading ``lB0`` [m].

        Parameters
        ----------
        lB0
            First reading of the winch encoder [m] (the filter's initial state, :meth:`initial`).
        compiled
            Use :attr:`compiled_step` (default) or the interpreted :attr:`step`.
        pose
            EE1's pose (default the filter's); change ``stepper.pose`` in place when EE1 moves.
        """
        x0, P0, guess0 = self.initial(float(lB0))
        st = FilterStepper(self.compiled_step if compiled else self.step)
        st.reset(x0, P0, guess0, (pose if pose is not None else self.pose).as_vector())
        return st


def step_function(name: str, inputs: list[ca.MX], outputs: list[ca.MX]) -> ca.Function:
    """The filters' step Function with its argument and result names (:class:`FilterStepper`)."""
    return ca.Function(name, inputs, outputs, ["x", "P", "z", "guess", "pose"],
                       ["x_next", "P_next", "y", "sigma", "guess_next", "nis", "d", "gated"])
