"""Solvers on the compliant actuator's symbolic model: prediction, estimation, inverse.

:class:`ActuatorSolver` wraps one :class:`~cdpr.actuator.model.ActuatorModel` and offers

- :meth:`~ActuatorSolver.predict`: from the winch's unstretched length lB0 alone;
- :meth:`~ActuatorSolver.estimate`: from lB0 and the sensor's lA, as the paper does (square
  Newton system with the rod balance as a check, IPOPT least squares fusing every equation, or the
  paper's own scheme, :mod:`cdpr.paper.scheme`);
- :meth:`~ActuatorSolver.inverse`: from a desired lE, the lB0 that gives it (path planning);
- trajectories, batches and sensitivities in :mod:`cdpr.actuator.batch` (also methods here).

Every result is re-checked after the solve (residual of every equation, finite values, the
physical validity checks of :data:`cdpr.actuator.results.VALIDITY_FLAGS`). With ``strict=True`` (default for
single solves) a failed check raises a typed error; with ``strict=False`` the flagged result is
returned.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import casadi as ca
import numpy as np

from cdpr.actuator.model import MODES, ROOTFINDERS, STATE, ActuatorModel
from cdpr.actuator.results import EquilibriumResult, validity_flags
from cdpr.errors import (
    ConvergenceError,
    InvalidInputError,
    SlackCableError,
    UnknownMethodError,
    UnreachableError,
)
from cdpr.robot import Pose, Robot

__all__ = ["FORCE_TOL", "ActuatorSolver"]

#: Largest accepted residual of the solved equations [N for forces, m for lengths].
FORCE_TOL = 1e-9

_METHODS = {
    "predict": (*ROOTFINDERS, "ipopt"),
    "estimate": (*ROOTFINDERS, "ipopt", "paper", "fixed-point"),
    "inverse": (*ROOTFINDERS, "ipopt"),
}

#: Default standard deviations of the equations in the IPOPT least-squares estimation: forces
#: 1e-3 N, elastic lengths 1e-5 m (the winch encoder's 9.7 um count), the sensor's lA 0.4 mm
#: (one count), the rod balance 1e-3 N.
DEFAULT_SIGMA = (1e-3, 1e-3, 1e-3, 1e-5, 1e-5, 4e-4, 1e-3)


#: IPOPT statuses accepted for the least-squares estimation: at a nonzero misfit the objective's
#: gradient, not the equations, vanishes, and IPOPT may stop on a tiny step.
_IPOPT_LSQ_OK = ("Solve_Succeeded", "Solved_To_Acceptable_Level",
                 "Search_Direction_Becomes_Too_Small")


def _mapped(f: ca.Function, n: int) -> ca.Function:
    """``f`` itself for one sample (building a map costs more than the call), else ``f.map(n)``."""
    return f if n == 1 else f.map(n)


def _finite_scalar(name: str, value: Any, unit: str, low: float = 0.0) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InvalidInputError(name, value, f"a finite number > {low:g} [{unit}]") from None
    if np.ndim(value) != 0 or not np.isfinite(v) or v <= low:
        raise InvalidInputError(name, value, f"a finite number > {low:g} [{unit}]")
    return v


class ActuatorSolver:
    """Equilibrium solvers for one compliant actuator of a robot.

    Parameters
    ----------
    robot
        The robot (or a model file path / example name, see :func:`cdpr.load_model`).
    actuator
        Name or index of the compliant actuator (default: the only one).
    tol
        Largest accepted residual of the solved equations [N, m].

    Examples
    --------
    >>> from cdpr import load_example
    >>> solver = ActuatorSolver(load_example("sensors2018"))
    >>> res = solver.predict(0.65)            # winch length lB0 [m]
    >>> round(float(res.lE), 4)               # EE2 along the rod [m]
    0.2153
    """

    def __init__(self, robot: Robot | str, actuator: str | int | None = None, *,
                 tol: float = FORCE_TOL) -> None:
        from cdpr.io.examples import load_model

        self.robot = load_model(robot)
        self.model = ActuatorModel(self.robot, actuator)
        self.actuator = self.model.actuator
        self.tol = tol

    # -- inputs ----------------------------------------------------------------------------------

    def _pose(self, pose: Pose | None) -> Pose:
        if pose is None:
            return self.robot.pose
        if not isinstance(pose, Pose):
            raise InvalidInputError("pose", pose, "a cdpr.Pose (or None for the model's pose)")
        V = pose.rotation @ self.actuator.rod_axis
        if float(V @ self.robot.gravity) <= 0.0:
            raise InvalidInputError(
                "pose", pose.euler.tolist(),
                "a pose where the rod points downwards (rod axis . gravity > 0; eqs. 6, 29)",
            )
        return pose

    def _method(self, mode: str, method: str) -> str:
        if method not in _METHODS[mode]:
            raise UnknownMethodError("method", method, f"one of {list(_METHODS[mode])} for {mode}")
        if method in ROOTFINDERS and not ca.has_rootfinder(method):
            raise UnknownMethodError("method", method, "a rootfinder plugin of this CasADi build")
        return method

    # -- cold starts -----------------------------------------------------------------------------

    def cold_guess(self, lB0: float, pose: Pose | None = None) -> np.ndarray:
        """Physical-branch guess of the prediction unknowns ``[C, lE, tB, tD, lA]`` for ``lB0``.

        Minimises the total potential energy with one-sided cables (IPOPT,
        :attr:`ActuatorModel.energy_solver`): a stable equilibrium is a local minimum, so this
        lands on the physical branch where a force balance that lets cables push has false roots.
        """
        a, pose = self.actuator, self._pose(pose)
        A = pose.to_frame(a.A)
        down = self.robot.gravity / max(np.linalg.norm(self.robot.gravity), 1e-12)
        c0 = 0.5 * (a.B + A) + 0.1 * np.linalg.norm(a.B - A) * down
        y0 = np.r_[c0, 0.5 * a.rod_length, 0.0, 0.0]
        inf = np.inf
        sol = self.model.energy_solver(
            x0=y0, p=np.r_[pose.as_vector(), lB0],
            lbx=[-inf, -inf, -inf, 0.0, 0.0, 0.0], ubx=[inf, inf, inf, a.rod_length, inf, inf],
            lbg=0.0, ubg=inf,
        )
        y = np.asarray(sol["x"]).ravel()
        C, lE, sB, sD = y[0:3], y[3], y[4], y[5]
        return np.r_[C, lE, a.EA_B * sB / lB0, a.EA_D * sD / a.lD0, np.linalg.norm(C - A)]

    def _guess(self, mode: str, given: np.ndarray, pose: Pose) -> np.ndarray:
        """Cold guess of a mode's unknowns from the energy minimum (inverse: from a scan)."""
        if mode == "predict":
            return self.cold_guess(float(given[0]), pose)
        if mode == "estimate":
            x = self.cold_guess(float(given[1]), pose)
            return x[:6]
        from cdpr.actuator.batch import characteristic

        curve = characteristic(self, pose)
        return curve.inverse_guess(float(given[0]))

    # -- one solve -------------------------------------------------------------------------------

    def _solve_square(self, mode: str, method: str, x0: np.ndarray, p: np.ndarray
                      ) -> tuple[np.ndarray, bool, int]:
        if method == "ipopt":
            lo, hi = self.model.tension_bounds(mode)
            solver = self.model.square_ipopt[mode]
            sol = solver(x0=x0, p=p, lbx=lo, ubx=hi, lbg=0.0, ubg=0.0)
            st = solver.stats()
            return np.asarray(sol["x"]).ravel(), bool(st["success"]), int(st.get("iter_count", -1))
        rf = self.model.rootfinder(mode, method)
        x = np.asarray(rf(x0, p)).ravel()
        st = rf.stats()
        return x, bool(st.get("success", False)), int(st.get("iter_count", -1))

    def solve(self, mode: str, given: Sequence[float], *, pose: Pose | None = None,
              method: str = "newton", guess: Any = None, strict: bool = True) -> EquilibriumResult:
        """Solve one mode's square system (the generic entry behind predict/estimate/inverse).

        Parameters
        ----------
        mode
            ``"predict"``, ``"estimate"`` or ``"inverse"`` (:data:`cdpr.actuator.model.MODES`).
        given
            The mode's inputs: ``[lB0]``, ``[lA, lB0]`` or ``[lE]`` [m].
        pose
            EE1's pose (default: the model's).
        method
            A rootfinder plugin (``"newton"``, ``"fast_newton"``, ``"kinsol"``) or ``"ipopt"``.
        guess
            Initial guess of the mode's unknowns (see :data:`MODES`); default: a cold start on the
            physical branch.
        strict
            Raise on a failed validity check instead of returning the flagged result.
        """
        m = self.model.mode(mode)
        method = self._method(mode, method)
        pose = self._pose(pose)
        given = np.asarray(given, dtype=float)
        p = np.r_[pose.as_vector(), given]
        t0 = time.perf_counter()
        x0 = self._guess(mode, given, pose) if guess is None else self._check_guess(m, guess)
        if guess is None and mode != "inverse" and (
            np.linalg.norm(x0[:3] - self.actuator.B) <= given[-1]
        ):
            # the one-sided energy minimum has B-C slack: no equilibrium with the winch pulling
            if strict:
                raise SlackCableError(
                    f"the winch cable B-C is slack at lB0 = {given[-1]} m: at the minimum of the"
                    " potential energy (one-sided cables) it carries no tension; lB0 is too long",
                    limit="slack_B", value=float(given[-1]))
            x0[4] = 0.0  # the winch cable carries nothing: flag it slack, not taut
            x, success, iters = x0, False, 0
        else:
            x, success, iters = self._solve_square(mode, method, x0, p)
        elapsed = time.perf_counter() - t0
        res = self.assemble(mode, x[None, :], p[None, :], np.array([success]),
                            np.array([iters]), method=method, time_s=elapsed, single=True)
        if strict:
            self.raise_if_invalid(res)
        return res

    def _check_guess(self, m: Any, guess: Any) -> np.ndarray:
        g = np.asarray(guess, dtype=float).ravel()
        if g.shape != (len(m.unknowns),) or not np.all(np.isfinite(g)):
            names = [STATE[i] for i in m.unknowns]
            raise InvalidInputError("guess", guess, f"{len(names)} finite values {names}")
        return g

    def predict(self, lB0: float, *, pose: Pose | None = None, method: str = "newton",
                guess: Any = None, strict: bool = True) -> EquilibriumResult:
        """Equilibrium from the winch's unstretched length alone (no sensor).

        Parameters
        ----------
        lB0
            Unstretched length of the winch cable B-C [m].
        pose
            EE1's pose (default: the model's nominal pose).
        method
            ``"newton"`` (default), ``"fast_newton"``, ``"kinsol"`` or ``"ipopt"``.
        guess
            Initial ``[C(3), lE, tB, tD, lA]`` [m, N]; default: cold start on the physical branch.
        strict
            Raise instead of returning a flagged result.

        Returns
        -------
        EquilibriumResult
            One sample (0-d fields).

        Raises
        ------
        InvalidInputError
            For NaN, non-positive or non-scalar ``lB0``, or a bad pose or guess.
        UnknownMethodError
            For an unknown ``method``.
        SlackCableError
            If B-C (lB0 too long) or C-D would have to push (``strict``).
        UnreachableError
            If EE2 would leave the rod or the spring its linear range (``strict``).
        ConvergenceError
            If the solver does not reach the residual tolerance (``strict``).
        """
        lB0 = _finite_scalar("lB0", lB0, "m")
        return self.solve("predict", [lB0], pose=pose, method=method, guess=guess, strict=strict)

    def inverse(self, lE: float, *, pose: Pose | None = None, method: str = "newton",
                guess: Any = None, strict: bool = True) -> EquilibriumResult:
        """The winch length lB0 that puts EE2 at ``lE`` along the rod (for path planning).

        Where lE(lB0) folds (near the slack end, C passing close to A) two lB0 give the same lE;
        the cold start takes the smaller lB0 (the taut branch reached first as the winch pays out).
        Pass ``guess`` to select the other. :func:`cdpr.actuator.batch.characteristic` shows the fold.

        Parameters
        ----------
        lE
            Desired position of EE2 along the rod, ``|E D|`` [m].

        Raises
        ------
        InvalidInputError, UnknownMethodError, SlackCableError, UnreachableError, ConvergenceError
            As :meth:`predict`; ``UnreachableError`` also when no lB0 gives ``lE``.
        """
        lE = _finite_scalar("lE", lE, "m", low=-np.inf)
        if not 0.0 <= lE <= self.actuator.rod_length:
            raise UnreachableError(
                f"lE = {lE!r} m is off the rod: expected 0 <= lE <= rod_length ="
                f" {self.actuator.rod_length} m", limit="rod_end", value=lE)
        return self.solve("inverse", [lE], pose=pose, method=method, guess=guess, strict=strict)

    def estimate(self, lB0: float, lA: float, *, pose: Pose | None = None,
                 method: str = "newton", sigma: Sequence[float] = DEFAULT_SIGMA,
                 guess: Any = None, strict: bool = True, **paper_options: Any
                 ) -> EquilibriumResult:
        """Equilibrium from the winch length and the sensor's reading, as the paper does.

        Parameters
        ----------
        lB0
            Unstretched winch cable length [m].
        lA
            Sensor reading: length of the spring branch ``|C A|`` [m], inside the spring's range.
        method
            Rootfinder (square system: force balance, elastic B-C and C-D, ``|CA| = lA``; the rod
            balance is returned as ``rod_residual``), ``"ipopt"`` (least squares over all seven
            equations weighted by ``1 / sigma``; the misfit is reported), or the paper's scheme
            ``"paper"`` (one iteration) / ``"fixed-point"`` (:mod:`cdpr.paper.scheme`).
        sigma
            Standard deviations of the 7 equations for ``"ipopt"`` [N, N, N, m, m, m, N].

        Raises
        ------
        InvalidInputError
            For a bad ``lB0``, or (``strict``) an ``lA`` outside the spring's linear range.
        UnknownMethodError, SlackCableError, UnreachableError, ConvergenceError
            As :meth:`predict`.
        """
        lB0 = _finite_scalar("lB0", lB0, "m")
        lA = _finite_scalar("lA", lA, "m", low=-np.inf)
        lo, hi = self.actuator.lA_range
        if strict and not lo <= lA <= hi:
            raise InvalidInputError("lA", lA, f"a sensor reading in the spring's linear range"
                                    f" [{lo:g}, {hi:g}] m (or strict=False for a flagged result)")
        method = self._method("estimate", method)
        if method in ("paper", "fixed-point"):
            from cdpr.paper.scheme import paper_scheme

            res = paper_scheme(self.robot, lB0, lA, pose=self._pose(pose),
                               actuator=self.actuator.name, method=method, **paper_options)
            if strict:
                self.raise_if_invalid(res)
            return res
        if method != "ipopt":
            return self.solve("estimate", [lA, lB0], pose=pose, method=method, guess=guess,
                              strict=strict)
        return self._estimate_lsq(lB0, lA, self._pose(pose), sigma, guess, strict)

    def _estimate_lsq(self, lB0: float, lA: float, pose: Pose, sigma: Sequence[float],
                      guess: Any, strict: bool) -> EquilibriumResult:
        sig = np.asarray(sigma, dtype=float)
        if sig.shape != (7,) or not np.all(np.isfinite(sig)) or np.any(sig <= 0):
            raise InvalidInputError("sigma", sigma, "7 finite standard deviations > 0")
        p = np.r_[pose.as_vector(), lA, lB0]
        t0 = time.perf_counter()
        x0 = (self._guess("estimate", p[12:], pose) if guess is None
              else self._check_guess(MODES["estimate"], guess))
        lo, hi = self.model.tension_bounds("estimate")
        solver = self.model.lsq_solver
        sol = solver(x0=x0, p=np.r_[p, sig], lbx=lo, ubx=hi)
        st = solver.stats()
        x = np.asarray(sol["x"]).ravel()
        misfit = float(np.sqrt(float(sol["f"])))
        ok = st["return_status"] in _IPOPT_LSQ_OK
        res = self.assemble("estimate", x[None, :], p[None, :], np.array([ok]),
                            np.array([st.get("iter_count", -1)]), method="ipopt",
                            time_s=time.perf_counter() - t0, single=True, lsq=True, misfit=misfit)
        if strict:
            self.raise_if_invalid(res)
        return res

    # -- results ---------------------------------------------------------------------------------

    def assemble(self, mode: str, X: np.ndarray, P: np.ndarray, success: np.ndarray,
                 iterations: np.ndarray, *, method: str, time_s: float, single: bool = False,
                 lsq: bool = False, misfit: float = float("nan"),
                 W: np.ndarray | None = None, R_all: np.ndarray | None = None
                 ) -> EquilibriumResult:
        """Build an :class:`EquilibriumResult` from N solutions ``X`` (N, nx) and params ``P``.

        Recomputes every equation's residual, the derived points and the validity flags (the
        full states ``W`` (N, 8) and residuals ``R_all`` (N, 7) may be passed when a batch
        already evaluated them in the same compiled call).
        """
        m = self.model.mode(mode)
        a = self.actuator
        n = X.shape[0]
        if W is None:
            W = np.asarray(_mapped(self.model.mode_state(mode), n)(X.T, P.T)).T.reshape(n, len(STATE))
        if R_all is None:
            R_all = np.asarray(_mapped(self.model.all_residuals(mode), n)(X.T, P.T)).T.reshape(n, 7)
        O = P[:, 0:3]
        Rm = P[:, 3:12].reshape(n, 3, 3).transpose(0, 2, 1)  # column-major -> R[i]
        A = O + Rm @ a.A
        E = O + Rm @ a.E
        V = Rm @ a.rod_axis
        C, lE, tB, tD, lA = W[:, 0:3], W[:, 3], W[:, 4], W[:, 5], W[:, 6]
        D = E + lE[:, None] * V
        solved = R_all[:, list(m.equations)]
        finite = np.all(np.isfinite(W), axis=1) & np.all(np.isfinite(R_all), axis=1)
        residual = np.where(finite, np.max(np.abs(solved), axis=1, initial=0.0), np.inf)
        converged = np.asarray(success, bool) & finite
        if not lsq:
            converged &= residual <= self.tol
        flags = validity_flags(a, lE=lE, lA=lA, tension_B=tB, tension_D=tD, C=C, D=D, E=E,
                               converged=converged)
        fields = dict(
            lB0=W[:, 7], lE=lE, lA=lA, lB=np.linalg.norm(C - a.B, axis=1),
            lD=np.linalg.norm(D - C, axis=1), C=C, D=D, A=A, tension_A=a.tension_A(lA),
            tension_B=tB, tension_D=tD, residual=residual, rod_residual=R_all[:, 6],
            iterations=np.asarray(iterations), misfit=np.full(n, misfit), **flags,
        )
        if single:
            fields = {k: v[0] for k, v in fields.items()}
        return EquilibriumResult(**fields, method=method, mode=mode, time_s=time_s)

    def raise_if_invalid(self, res: EquilibriumResult) -> None:
        """Raise the typed error of the first failed validity check of a single-sample result.

        Raises
        ------
        ConvergenceError, SlackCableError, UnreachableError
            Naming the check, the values involved and the limit.
        """
        a = self.actuator
        if not np.all(res.converged):
            raise ConvergenceError(
                f"{res.method} did not converge in mode {res.mode!r} (lB0 = {res.lB0}, residual"
                f" {np.max(res.residual):.3g} > tol {self.tol:g}); try another method or a guess",
                residual=float(np.max(res.residual)))
        if not np.all(res.taut_B):
            raise SlackCableError(
                f"the winch cable B-C would push (tension_B = {res.tension_B} N): lB0 = "
                f"{res.lB0} m is too long, B-C is slack", limit="slack_B", value=res.lB0)
        if not np.all(res.taut_D):
            raise SlackCableError(
                f"the cable C-D would push (tension_D = {res.tension_D} N)", limit="slack_D",
                value=res.lB0)
        if not np.all(res.on_rod):
            raise UnreachableError(
                f"EE2 would leave the rod: lE = {res.lE} m, expected 0 <= lE <= rod_length = "
                f"{a.rod_length} m (lB0 = {res.lB0} m)", limit="rod_end", value=res.lE)
        if not np.all(res.spring_linear):
            lo, hi = a.lA_range
            raise UnreachableError(
                f"the spring would leave its linear range: lA = {res.lA} m, expected within "
                f"[{lo:g}, {hi:g}] m (lB0 = {res.lB0} m)", limit="spring_range", value=res.lA)
        for flag, text in (("hypothesis_1", "D above C (eq. 6)"), ("eq_29", "eq. 29 violated")):
            if not np.all(getattr(res, flag)):
                raise UnreachableError(f"non-physical branch: {text}", limit=flag)

    # -- many samples (see cdpr.actuator.batch) -----------------------------------------------------------

    def trajectory(self, values: Any, **kwargs: Any) -> EquilibriumResult:
        """Warm-started sequence of samples; see :func:`cdpr.actuator.batch.trajectory`."""
        from cdpr.actuator.batch import trajectory

        return trajectory(self, values, **kwargs)

    def batch(self, values: Any, **kwargs: Any) -> EquilibriumResult:
        """Independent samples via ``Function.map``; see :func:`cdpr.actuator.batch.batch`."""
        from cdpr.actuator.batch import batch

        return batch(self, values, **kwargs)

    def characteristic(self, pose: Pose | None = None, **kwargs: Any) -> Any:
        """lE(lB0) over the winch range; see :func:`cdpr.actuator.batch.characteristic`."""
        from cdpr.actuator.batch import characteristic

        return characteristic(self, pose, **kwargs)

    def sensitivity(self, lB0: float, lA: float | None = None, **kwargs: Any) -> Any:
        """AD sensitivities and lE uncertainty; see :func:`cdpr.actuator.sensitivity.sensitivity`."""
        from cdpr.actuator.sensitivity import sensitivity

        return sensitivity(self, lB0, lA, **kwargs)
