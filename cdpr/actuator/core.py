"""What every solve of one compliant actuator shares: inputs, cold starts, calls, results, checks.

:class:`ActuatorCore` holds the robot, the actuator's symbolic model, the tolerances, one lock and
the cache of :class:`~cdpr.actuator.call.SolveCall` objects. The modules above it (cold starts and
continuation, single solves, batches, sensitivities) take a core; the public
:class:`~cdpr.actuator.solver.ActuatorSolver` is one.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable, Hashable
from typing import Any

import casadi as ca
import numpy as np

from cdpr.actuator.call import SolveCall, chunk_sizes
from cdpr.actuator.judge import judge_function
from cdpr.actuator.model import MODES, STATE, ActuatorModel, Mode
from cdpr.actuator.registry import lookup
from cdpr.actuator.results import ROW_SIZE, VALIDITY_FLAGS, EquilibriumResult
from cdpr.checks import scalar
from cdpr.errors import (
    ConvergenceError,
    InvalidInputError,
    SingularGeometryError,
    SlackCableError,
    UnreachableError,
)
from cdpr.io.examples import load_model
from cdpr.pose import Pose
from cdpr.robot import Robot

__all__ = ["FORCE_TOL", "SENSOR_SIGMA", "ActuatorCore"]

#: Largest accepted residual of the solved equations [N for forces, m for lengths].
FORCE_TOL = 1e-9

#: Default standard deviation of the spring-branch sensor reading lA [m]: one count of the
#: prototype's linear encoder (0.4 mm, paper Section 8), the sigma IPOPT's least-squares estimation
#: also uses. Quantisation alone is 0.4 mm / sqrt(12); one count also covers the encoder's noise
#: and a part of a count of offset. Pass the sensor's own (``cdpr.sensors``) for a real setup.
SENSOR_SIGMA = 4e-4

_F64 = np.dtype(np.float64)  # native float64 (dtype objects of the builtin types are shared)


class ActuatorCore:
    """One compliant actuator of a robot, ready to solve.

    Parameters
    ----------
    robot
        The robot, a model file path or a built-in example name.
    actuator
        Name or index of the compliant actuator (default: the only one).
    tol
        Largest accepted residual of the solved equations [N, m].
    sensor_sigma
        Standard deviation of the spring-branch sensor reading lA [m] (estimation's consistency
        check, see :data:`~cdpr.actuator.results.VALIDITY_FLAGS` ``rod_balance``).
    n_sigma
        An estimate is flagged when its sensor reading lies beyond this many ``sensor_sigma``
        from the nearest consistent reading (:mod:`cdpr.actuator.judge`).

    Notes
    -----
    Thread-safe: every public entry point of the solver holds :attr:`lock` (re-entrant), so one
    solver may be shared by threads; calls are serialised (CasADi holds the GIL anyway), so use
    processes for parallel speed.
    """

    def __init__(self, robot: Robot | str, actuator: str | int | None = None, *,
                 tol: float = FORCE_TOL, sensor_sigma: float = SENSOR_SIGMA,
                 n_sigma: float = 3.0) -> None:
        self.robot = load_model(robot)
        self.model = ActuatorModel(self.robot, actuator)
        self.actuator = self.model.actuator
        self.tol = scalar("tol", tol, "N or m", low=0.0, strict=True)
        self.sensor_sigma = scalar("sensor_sigma", sensor_sigma, "m", low=0.0, strict=True)
        self.n_sigma = scalar("n_sigma", n_sigma, "standard deviations", low=0.0, strict=True)
        if float(np.linalg.norm(self.robot.gravity)) == 0.0:
            raise InvalidInputError("robot.gravity", self.robot.gravity.tolist(),
                                    "a nonzero gravity vector [m/s^2]: EE2 hangs on its rod by it")
        self.lock = threading.RLock()
        self._calls: dict[tuple[Any, ...], Any] = {}  # SolveCalls and judges
        self._cache: dict[Hashable, Any] = {}
        self._pose_memo: tuple[Pose, np.ndarray] | None = None
        self._found: dict[tuple[str, str], Any] = {}  # (method, its warm path) by (name, mode)

    # -- inputs ----------------------------------------------------------------------------------

    def check_pose(self, pose: Pose | None) -> Pose:
        """EE1's pose (the model's for None), checked: rod downwards, B apart from A.

        Raises
        ------
        InvalidInputError
            If ``pose`` is not a Pose or the rod does not point downwards (eqs. 6, 29).
        SingularGeometryError
            If the winch exit B coincides with the spring's attachment A at this pose.
        """
        if pose is None:
            pose = self.robot.pose
        memo = self._pose_memo
        if memo is not None and pose is memo[0]:  # poses are immutable: checked once
            return pose
        if not isinstance(pose, Pose):
            raise InvalidInputError("pose", pose, "a cdpr.Pose (or None for the model's pose)")
        a = self.actuator
        if float(pose.rotation @ a.rod_axis @ self.robot.gravity) <= 0.0:
            raise InvalidInputError(
                "pose", pose.euler.tolist(),
                "a pose where the rod points downwards (rod axis . gravity > 0; eqs. 6, 29)")
        if float(np.linalg.norm(a.B - pose.to_frame(a.A))) < 1e-9:
            raise SingularGeometryError(
                f"the winch exit B = {a.B.tolist()} m coincides with the spring attachment A at this"
                " pose: the branch directions at node C are undefined")
        self._pose_memo = (pose, pose.as_vector())
        return pose

    def pose_vector(self, pose: Pose) -> np.ndarray:
        """``pose.as_vector()`` [m, -], reused for the last pose :meth:`check_pose` accepted."""
        memo = self._pose_memo
        return memo[1] if memo is not None and pose is memo[0] else pose.as_vector()

    def check_mode(self, mode: Any) -> Mode:
        """The :class:`~cdpr.actuator.model.Mode` called ``mode`` (UnknownMethodError otherwise)."""
        return MODES[self.model.mode(mode).name]

    def check_guess(self, mode: str, guess: Any) -> np.ndarray:
        """A guess of a mode's unknowns as a finite float vector.

        Raises
        ------
        InvalidInputError
            Wrong length, not numbers, or NaN.
        """
        m = MODES[mode]
        if type(guess) is np.ndarray and guess.dtype is _F64 and guess.shape == (
                len(m.unknowns),) and math.isfinite(sum(guess.tolist())):  # the common case
            return guess
        try:
            g = np.asarray(guess, dtype=float).ravel()
        except (TypeError, ValueError):
            g = np.array([np.nan])
        if g.shape != (len(m.unknowns),) or not math.isfinite(g @ g):  # one reduction
            if g.shape != (len(m.unknowns),) or not np.all(np.isfinite(g)):  # (g @ g overflows)
                names = [STATE[i] for i in m.unknowns]
                raise InvalidInputError("guess", guess, f"{len(names)} finite values {names}")
        return g

    def call(self, mode: str, method: str, size: int = 1, compiled: bool = False) -> SolveCall:
        """The cached :class:`~cdpr.actuator.call.SolveCall` of a mode, method and size."""
        key = (mode, method, size, compiled)
        with self.lock:
            if key not in self._calls:
                lookup(method, mode, rootfinder_only=True)
                self._calls[key] = SolveCall(self.model, mode, method, size=size, compiled=compiled)
            return self._calls[key]

    def judged_call(self, mode: str, method: str, compiled: bool = False, size: int = 1
                    ) -> SolveCall:
        """The cached judged :class:`~cdpr.actuator.call.SolveCall` of a mode, method and size.

        The result rows and verdicts are evaluated in the call, with this solver's tolerances.
        """
        judge = (self.tol, self.sensor_sigma, self.n_sigma)
        key = ("judged", mode, method, compiled, judge, size)
        call = self._calls.get(key)  # built once (under the lock below), then only read
        if call is not None:
            return call
        with self.lock:
            if key not in self._calls:
                lookup(method, mode, rootfinder_only=True)
                self._calls[key] = SolveCall(self.model, mode, method, size=size,
                                             compiled=compiled, judge=judge)
            return self._calls[key]

    def cached_call(self, key: tuple[Any, ...], value: Any = None) -> Any:
        """The call-like object stored under ``key`` (None if none); stores ``value`` if given.

        For the solve paths' own callables (judges, warm solves), next to the solve calls.
        """
        if value is not None:
            with self.lock:
                return self._calls.setdefault(key, value)
        return self._calls.get(key)

    def cached(self, key: Hashable, build: Callable[[], Any]) -> Any:
        """``build()`` once per ``key`` for this solver (characteristics, planners, Jacobians...).

        The value lives as long as the solver; thread-safe (built under :attr:`lock`).
        """
        with self.lock:
            if key not in self._cache:
                self._cache[key] = build()
            return self._cache[key]

    def cache_size(self) -> int:
        """Number of values :meth:`cached` holds (to tell whether a call built a new one)."""
        with self.lock:
            return len(self._cache)

    # -- cold starts -----------------------------------------------------------------------------

    def cold_guess(self, lB0: float, pose: Pose | None = None) -> np.ndarray:
        """Physical-branch guess of the prediction unknowns ``[C, lE, tB, tD, lA]`` for ``lB0``.

        Minimises the total potential energy with one-sided cables (IPOPT,
        :attr:`ActuatorModel.energy_solver`): a stable equilibrium is a local minimum, so this
        lands on the physical branch where a force balance that lets cables push has false roots.
        """
        a, pose = self.actuator, self.check_pose(pose)
        A = pose.to_frame(a.A)
        down = self.robot.gravity / np.linalg.norm(self.robot.gravity)
        c0 = 0.5 * (a.B + A) + 0.1 * np.linalg.norm(a.B - A) * down
        y0 = np.r_[c0, 0.5 * a.rod_length, 0.0, 0.0]
        inf = np.inf
        with self.lock:
            sol = self.model.energy_solver(
                x0=y0, p=np.r_[pose.as_vector(), lB0],
                lbx=[-inf, -inf, -inf, 0.0, 0.0, 0.0], ubx=[inf, inf, inf, a.rod_length, inf, inf],
                lbg=0.0, ubg=inf,
            )
        y = np.asarray(sol["x"]).ravel()
        C, lE, sB, sD = y[0:3], y[3], y[4], y[5]
        return np.r_[C, lE, a.EA_B * sB / lB0, a.EA_D * sD / a.lD0, np.linalg.norm(C - A)]

    # -- results ---------------------------------------------------------------------------------

    def judge(self, mode: str, lsq: bool = False) -> ca.Function:
        """The cached judge of a mode with this solver's tolerances (:mod:`cdpr.actuator.judge`).

        ``lsq`` judges IPOPT's least-squares estimation (its misfit, not a residual).
        """
        key = ("judge", mode, lsq, 0)
        f = self._calls.get(key)
        if f is None:
            with self.lock:
                if key not in self._calls:
                    self._calls[key] = judge_function(self.model, mode, self.tol,
                                                      self.sensor_sigma, self.n_sigma, lsq=lsq)
                f = self._calls[key]
        return f

    def assemble(self, mode: str, X: np.ndarray, P: np.ndarray, success: Any,
                 iterations: Any, *, method: str, time_s: float, single: bool = False,
                 lsq: bool = False, misfit: Any = float("nan")) -> EquilibriumResult:
        """Judge N solutions ``X`` (N, nx) at parameters ``P`` (N, np) into an EquilibriumResult.

        Evaluates the one judge (:meth:`judge`, mapped over the N samples): every equation's
        residual, the derived points and the validity flags. ``success`` (N,) is the solver's
        own verdict (a rootfinder's residual is judged besides); ``lsq`` judges IPOPT's
        least-squares estimation by its weighted ``misfit`` (N,) instead of the estimation's
        consistency (see :data:`~cdpr.actuator.results.VALIDITY_FLAGS` ``rod_balance``).
        ``single`` returns one sample (0-d fields).
        """
        X, P = np.atleast_2d(np.asarray(X, float)), np.atleast_2d(np.asarray(P, float))
        n = X.shape[0]
        ok = np.broadcast_to(np.asarray(success, dtype=float), (n,))
        mis = np.broadcast_to(np.asarray(misfit, dtype=float), (n,))
        rows = np.empty((n, ROW_SIZE))
        start = 0
        with self.lock:
            for size in chunk_sizes(n):  # maps of a few sizes, each built once
                key = ("judge", mode, lsq, size)
                g = self._calls.get(key)
                if g is None:
                    f = self.judge(mode, lsq)
                    g = self._calls[key] = f if size == 1 else f.map(size)
                stop = start + size
                rows[start:stop] = np.asarray(g(X[start:stop].T, P[start:stop].T,
                                                ok[None, start:stop], mis[None, start:stop])[2]).T
                start = stop
        iters = np.broadcast_to(np.asarray(iterations), (n,))
        if single:
            row = rows[0].copy()
            row.setflags(write=False)
            return EquilibriumResult.from_row(row, method=method, mode=mode, time_s=time_s,
                                              iterations=int(iters[0]))
        return EquilibriumResult.from_rows(rows, iterations=iters.copy(), method=method,
                                           mode=mode, time_s=time_s)

    def raise_if_invalid(self, res: EquilibriumResult) -> None:
        """Raise the typed error of the first failed validity check of a single-sample result.

        Raises
        ------
        ConvergenceError, SlackCableError, UnreachableError
            Naming the check, the values involved and the limit.
        """
        if all(getattr(res, name) for name in VALIDITY_FLAGS):  # the common case, quickly
            return
        a = self.actuator
        if not np.all(res.converged):
            finite = bool(np.all(np.isfinite(res.residual)))
            why = (f"residual {float(np.max(res.residual)):.3g} > tol {self.tol:g}"
                   if finite and float(np.max(res.residual)) > self.tol else
                   "the solver reported failure" if finite else "non-finite values")
            raise ConvergenceError(
                f"{res.method} did not converge in mode {res.mode!r} (lB0 = {res.lB0} m: {why});"
                " try another method or a guess", residual=float(np.max(res.residual)))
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
        if not np.all(res.rod_balance):
            weight = a.mass_EE2 * float(np.linalg.norm(self.robot.gravity))
            rel = float(np.max(np.abs(res.rod_residual))) / weight
            incons = float(np.max(res.lA_inconsistency))
            explain = (f"the nearest consistent reading, lA = {float(res.lA_consistent):.6g} m, "
                       f"is {incons:.3g} sigma away (sigma = {self.sensor_sigma:.3g} m)"
                       if np.isfinite(incons) else
                       "no consistent reading was found from this state"
                       if np.isinf(incons) else
                       f"weighted misfit {float(np.max(res.misfit)):.3g}")
            raise UnreachableError(
                f"inconsistent sensor reading: EE2 is not in equilibrium on its rod (rod residual "
                f"{float(np.max(np.abs(res.rod_residual))):.3g} N = {rel:.3g} x EE2's weight; "
                f"{explain}, more than n_sigma = {self.n_sigma:g}); lA = {res.lA} m does not "
                f"match lB0 = {res.lB0} m", limit="rod_balance", value=res.lA)
