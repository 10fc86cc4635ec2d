"""Many equilibria at once: characteristic curves, trajectories, batches, sensitivities.

- :func:`characteristic`: lE(lB0) over the whole winch range at one pose, by continuation from a
  cold start; it shows where the relation folds and seeds the inverse and batch solvers.
- :func:`trajectory`: a sequence of samples (the paper's 400-sample ramp) with warm starts.
- :func:`batch`: independent samples through ``Function.map`` (threads), returning a per-sample
  success flag and residual instead of failing the whole batch.
- :func:`sensitivity` (:mod:`cdpr.actuator.sensitivity`, re-exported): d lE / d lB0 and d lE / d lA by AD
  through the rootfinder, and the lE uncertainty implied by the sensor's quantisation.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np

from cdpr.actuator.model import MODES
from cdpr.actuator.results import EquilibriumResult
from cdpr.errors import InvalidInputError, UnreachableError
from cdpr.robot import Pose

if TYPE_CHECKING:
    from cdpr.actuator.solver import ActuatorSolver

__all__ = ["Characteristic", "batch", "characteristic", "trajectory"]

@dataclass(frozen=True)
class Characteristic:
    """lE(lB0) at one pose, sampled by continuation of the prediction solver.

    Attributes
    ----------
    result
        The prediction at every grid value (flags say which samples are physical).
    fold_lB0
        Winch lengths [m] where lE(lB0) turns back (local extrema of lE among valid samples).
    """

    result: EquilibriumResult
    fold_lB0: np.ndarray

    @property
    def usable(self) -> np.ndarray:
        """Converged samples with both cables taut (guesses may come from these)."""
        r = self.result
        return r.converged & r.taut_B & r.taut_D

    def limits(self) -> dict[str, float]:
        """LE range [m] of the valid samples and the limit bounding it at each end."""
        r = self.result
        v = np.flatnonzero(r.valid)
        if v.size == 0:
            return {"lE_min": np.nan, "lE_max": np.nan}
        return {"lE_min": float(np.min(r.lE[v])), "lE_max": float(np.max(r.lE[v])),
                "lB0_min": float(r.lB0[v[0]]), "lB0_max": float(r.lB0[v[-1]])}

    def crossings(self, lE: float) -> list[tuple[int, float]]:
        """Grid intervals ``(k, s)`` where the usable curve passes ``lE`` at ``k + s``."""
        r, ok = self.result, self.usable
        out = []
        for k in range(len(r.lE) - 1):
            if ok[k] and ok[k + 1]:
                a, b = r.lE[k] - lE, r.lE[k + 1] - lE
                if a == 0 or a * b < 0:
                    out.append((k, float(a / (a - b)) if a != b else 0.0))
        return out

    def inverse_guess(self, lE: float, branch: int = 0) -> np.ndarray:
        """Guess of the inverse unknowns ``[C(3), tB, tD, lA, lB0]`` for a target ``lE``.

        Raises
        ------
        UnreachableError
            If no usable sample brackets ``lE``, naming the limit at that end of the curve.
        """
        hits = self.crossings(lE)
        if not hits:
            raise self._unreachable(lE)
        k, s = hits[min(branch, len(hits) - 1)]
        r = self.result
        f = {name: (1 - s) * np.asarray(getattr(r, name))[k] + s * np.asarray(getattr(r, name))[k + 1]
             for name in ("C", "tension_B", "tension_D", "lA", "lB0")}
        return np.r_[f["C"], f["tension_B"], f["tension_D"], f["lA"], f["lB0"]]

    def _unreachable(self, lE: float) -> UnreachableError:
        r, ok = self.result, self.usable
        idx = np.flatnonzero(ok)
        if idx.size == 0:
            return UnreachableError("no equilibrium with taut cables at this pose", "geometry", lE)
        lo, hi = float(np.min(r.lE[idx])), float(np.max(r.lE[idx]))
        end = idx[np.argmax(r.lE[idx])] if lE > hi else idx[np.argmin(r.lE[idx])]
        beyond = slice(end + 1, None) if lE > hi else slice(0, end)
        limit = "geometry"
        for name, flag in (("slack_B", r.taut_B), ("slack_D", r.taut_D), ("rod_end", r.on_rod)):
            if not np.all(flag[beyond]):
                limit = name
                break
        return UnreachableError(
            f"lE = {lE} m is not reachable at this pose: taut equilibria span lE in "
            f"[{lo:.6g}, {hi:.6g}] m; beyond, the limit is {limit}", limit=limit, value=lE)


def _grid(solver: ActuatorSolver, pose: Pose, n: int) -> np.ndarray:
    a = solver.actuator
    A, E = pose.to_frame(a.A), pose.to_frame(a.E)
    d_BA = float(np.linalg.norm(a.B - A))
    lo = max(float(np.linalg.norm(a.B - E)) - a.lD0 - 0.05 * d_BA, 0.05 * d_BA)
    hi = d_BA + max(0.05 * d_BA, a.lA_range[1] * 0.25)
    return np.linspace(lo, hi, n)


def characteristic(solver: ActuatorSolver, pose: Pose | None = None, n: int = 81,
                   lB0: np.ndarray | None = None) -> Characteristic:
    """lE(lB0) by continuation: a cold start mid-range, then Newton warm starts both ways.

    Cached on the solver per pose (for the default grid).

    Parameters
    ----------
    solver
        The actuator's solver.
    pose
        EE1's pose (default: the model's).
    n
        Number of grid samples of lB0 over a range covering rod top to slack.
    lB0
        Explicit grid [m] instead (ascending).
    """
    pose = solver._pose(pose)
    key = (pose.as_vector().tobytes(), n)
    cache = solver.__dict__.setdefault("_characteristics", {})
    if lB0 is None and key in cache:
        return cache[key]
    grid = _grid(solver, pose, n) if lB0 is None else np.asarray(lB0, dtype=float)
    out = _continuation(solver, pose, grid)
    if lB0 is None:
        # resolve the slack end finely: lE(lB0) folds there within a few millimetres
        taut = out.result.taut_B
        flips = np.flatnonzero(taut[:-1] & ~taut[1:])
        if flips.size:
            k = int(flips[-1])
            fine = np.linspace(grid[max(k - 3, 0)], grid[k + 1], 61)
            grid = np.concatenate([grid[grid < fine[0]], fine, grid[grid > fine[-1]]])
            out = _continuation(solver, pose, grid)
        cache[key] = out
    return out


class Stepper:
    """One warm-started solve-and-check call with reused CasADi buffers.

    Wraps :meth:`ActuatorModel.solve_and_check` (rootfinder, full state and every residual in one
    Function) so a Python loop over samples pays one buffered call per Newton solve.
    """

    def __init__(self, solver: ActuatorSolver, mode: str, method: str = "newton") -> None:
        f = solver.model.solve_and_check(mode, method)
        m = MODES[mode]
        self.tol = solver.tol
        self.equations = list(m.equations)
        self.x0 = np.zeros(len(m.unknowns))
        self.p = np.zeros(12 + len(m.given))
        self.x = np.zeros(len(m.unknowns))
        self.w = np.zeros(8)
        self.r = np.zeros(7)
        self._buf, self._eval = f.buffer()
        for i, a in enumerate((self.x0, self.p)):
            self._buf.set_arg(i, memoryview(a))
        for i, a in enumerate((self.x, self.w, self.r)):
            self._buf.set_res(i, memoryview(a))

    def __call__(self, x: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, bool]:
        """Solve from guess ``x`` at parameters ``p``; return (solution copy, residual ok)."""
        self.x0[:] = x
        self.p[:] = p
        self._eval()
        r = self.r[self.equations]
        return self.x.copy(), bool(np.all(np.isfinite(r)) and np.max(np.abs(r)) <= self.tol)


def continuation_step(step: Stepper, x: np.ndarray, p0: np.ndarray, p1: np.ndarray,
                      depth: int = 8) -> tuple[np.ndarray, bool]:
    """Newton from a solution ``x`` at parameters ``p0`` to ``p1``, halving the step on failure.

    Success is judged by the residual (every solved equation within the solver's tolerance), not
    by the rootfinder's own flag. Steps are halved up to ``depth`` times (to 2^-depth).
    """
    x1, good = step(x, p1)
    if good or depth <= 0:
        return x1, good
    pm = 0.5 * (p0 + p1)
    xm, good_m = continuation_step(step, x, p0, pm, depth - 1)
    if not good_m:
        return x1, False
    return continuation_step(step, xm, pm, p1, depth - 1)


def _continuation(solver: ActuatorSolver, pose: Pose, grid: np.ndarray) -> Characteristic:
    mid = len(grid) // 2
    X = np.full((len(grid), 7), np.nan)
    ok = np.zeros(len(grid), bool)
    step = Stepper(solver, "predict")
    pv = pose.as_vector()
    P = np.column_stack([np.tile(pv, (len(grid), 1)), grid])
    x_mid = solver.cold_guess(float(grid[mid]), pose)
    X[mid], ok[mid] = step(x_mid, P[mid])
    for direction in (range(mid + 1, len(grid)), range(mid - 1, -1, -1)):
        x, p_prev = X[mid], P[mid]
        for k in direction:
            X[k], ok[k] = continuation_step(step, x, p_prev, P[k])
            if ok[k]:
                x, p_prev = X[k], P[k]
    iters = np.full(len(grid), -1)
    res = solver.assemble("predict", np.nan_to_num(X), P, ok, iters, method="newton", time_s=0.0)
    lE = np.where(res.valid, res.lE, np.nan)
    folds = [grid[k] for k in range(1, len(grid) - 1)
             if np.isfinite(lE[k - 1:k + 2]).all() and (lE[k] - lE[k - 1]) * (lE[k + 1] - lE[k]) < 0]
    return Characteristic(res, np.array(folds))


def _given(mode: str, values: Any, lA: Any) -> np.ndarray:
    v = np.atleast_1d(np.asarray(values, dtype=float))
    if v.ndim != 1 or v.size == 0:
        raise InvalidInputError("values", values, "a non-empty 1-D array [m]")
    if not np.all(np.isfinite(v)):
        raise InvalidInputError("values", values, "finite values (no NaN) [m]")
    if mode != "estimate":
        if lA is not None:
            raise InvalidInputError("lA", lA, f"None in mode {mode!r}")
        return v[:, None]
    a = np.atleast_1d(np.asarray(lA, dtype=float))
    if a.shape != v.shape or not np.all(np.isfinite(a)):
        raise InvalidInputError("lA", lA, f"finite sensor readings of shape {v.shape} [m]")
    return np.column_stack([a, v])


def pose_rows(solver: ActuatorSolver, poses: Any, n: int) -> np.ndarray:
    """(n, 12) pose parameters from None (the model's pose), one Pose, or n poses; each checked.

    Raises
    ------
    InvalidInputError
        Wrong count or shape, NaN, or a pose whose rod does not point downwards.
    """
    if poses is None:
        return np.tile(solver.robot.pose.as_vector(), (n, 1))
    if isinstance(poses, Pose):
        return np.tile(solver._pose(poses).as_vector(), (n, 1))
    arr = poses if isinstance(poses, np.ndarray) else [solver._pose(p).as_vector() for p in poses]
    arr = np.asarray(arr, dtype=float)
    if arr.shape != (n, 12) or not np.all(np.isfinite(arr)):
        raise InvalidInputError("poses", getattr(arr, "shape", poses),
                                f"{n} poses (Pose objects or an ({n}, 12) array)")
    return arr


#: A warm start is reused only from a sample with both cables taut and EE2's rod balance within
#: this fraction of EE2's weight (the estimation system has non-physical roots whose rod misfit
#: is several newtons; a consistent sensor reading gives ~0).
WARM_START_ROD_FRACTION = 0.25


def trajectory(solver: ActuatorSolver, values: Any, *, mode: str = "predict", lA: Any = None,
               poses: Any = None, method: str = "newton", guess: Any = None) -> EquilibriumResult:
    """Solve a sequence of samples, each warm-started from the previous solution.

    Parameters
    ----------
    values
        The mode's main input per sample: lB0 [m] (predict, estimate) or lE [m] (inverse).
    mode
        ``"predict"``, ``"estimate"`` (then ``lA``: sensor readings [m]) or ``"inverse"``.
    poses
        None (the model's pose), one Pose, or one per sample.
    method
        A rootfinder plugin.
    guess
        Guess of the first sample's unknowns (default: cold start).

    Returns
    -------
    EquilibriumResult
        (N,) fields; failed samples are flagged (``converged`` False). The next sample restarts
        from the last physical solution (both cables taut, rod balance within
        :data:`WARM_START_ROD_FRACTION` of EE2's weight) or, after a failure, from a cold start.
        ``iterations`` is -1: the buffered call path does not report them.
    """
    solver._method(mode, method)
    G = _given(mode, values, lA)
    P = np.column_stack([pose_rows(solver, poses, len(G)), G])
    step = Stepper(solver, mode, method)
    t0 = time.perf_counter()
    pose0 = Pose(P[0, :3], P[0, 3:12].reshape(3, 3, order="F"))
    x = solver._guess(mode, G[0], pose0) if guess is None else np.asarray(guess, float)
    X = np.zeros((len(G), len(MODES[mode].unknowns)))
    ok = np.zeros(len(G), bool)
    iters = np.full(len(G), -1)
    p_prev = P[0]
    a = solver.actuator
    rod_limit = WARM_START_ROD_FRACTION * a.mass_EE2 * float(np.linalg.norm(solver.robot.gravity))
    for k in range(len(G)):
        X[k], ok[k] = continuation_step(step, x, p_prev, P[k])
        w = step.w
        physical = ok[k] and w[4] > 0 and w[5] > 0 and abs(step.r[6]) <= max(rod_limit, solver.tol)
        if physical:
            x, p_prev = X[k], P[k]
        elif guess is None and k + 1 < len(G):
            # a failed or non-physical root must not seed the next sample: cold-start it
            pose_k = Pose(P[k + 1, :3], P[k + 1, 3:12].reshape(3, 3, order="F"))
            try:
                x, p_prev = solver._guess(mode, G[k + 1], pose_k), P[k + 1]
            except UnreachableError:
                pass
    return solver.assemble(mode, X, P, ok, iters, method=method,
                           time_s=time.perf_counter() - t0)


def _batch_guesses(solver: ActuatorSolver, mode: str, G: np.ndarray, P: np.ndarray
                   ) -> np.ndarray:
    """Guesses from the characteristic curve at the model's pose, moved with EE1's point A."""
    curve = characteristic(solver)
    r = curve.result
    ok = curve.usable
    key = {"predict": r.lB0, "estimate": r.lB0, "inverse": r.lE}[mode][ok]
    order = np.argsort(key) if mode != "inverse" else np.arange(key.size)
    key = key[order]
    if mode == "inverse":  # first monotone branch only
        d = np.diff(key)
        stop = np.flatnonzero(d <= 0)
        cut = stop[0] + 1 if stop.size else key.size
        key, order = key[:cut], order[:cut]
    cols = {name: np.asarray(getattr(r, name))[ok][order] for name in
            ("tension_B", "tension_D", "lA", "lB0", "lE")}
    C = np.asarray(r.C)[ok][order]
    q = G[:, -1] if mode != "inverse" else G[:, 0]
    interp = {k: np.interp(q, key, v) for k, v in cols.items()}
    Ci = np.column_stack([np.interp(q, key, C[:, i]) for i in range(3)])
    a = solver.actuator
    A_nom = solver.robot.pose.to_frame(a.A)
    Rm = P[:, 3:12].reshape(-1, 3, 3).transpose(0, 2, 1)
    Ci = Ci + (P[:, 0:3] + Rm @ a.A - A_nom)
    if mode == "predict":
        return np.column_stack([Ci, interp["lE"], interp["tension_B"], interp["tension_D"],
                                interp["lA"]])
    if mode == "estimate":
        return np.column_stack([Ci, interp["lE"], interp["tension_B"], interp["tension_D"]])
    return np.column_stack([Ci, interp["tension_B"], interp["tension_D"], interp["lA"],
                            interp["lB0"]])


def batch(solver: ActuatorSolver, values: Any, *, mode: str = "predict", lA: Any = None,
          poses: Any = None, method: str = "fast_newton", guesses: Any = None, threads: int = 1,
          retry: bool = True, compiled: bool = True) -> EquilibriumResult:
    """Independent samples in one mapped rootfinder call (``Function.map``, threads).

    Parameters
    ----------
    values, mode, lA, poses, method
        As :func:`trajectory`.
    guesses
        (N, nx) initial guesses; default: interpolated from :func:`characteristic`.
    threads
        Threads of the map (``"thread"`` parallelisation; on 2 cores the serial compiled map
        measured faster, see ``benchmarks/``).
    retry
        Re-solve samples that failed from a cold start, one by one (Newton).
    compiled
        C-compile the rootfinder when a compiler is present and the plugin supports code
        generation (``fast_newton``); otherwise the interpreted Function is used.

    Returns
    -------
    EquilibriumResult
        (N,) fields with a per-sample ``converged`` flag and residual; never raises because one
        sample failed.
    """
    solver._method(mode, method)
    G = _given(mode, values, lA)
    P = np.column_stack([pose_rows(solver, poses, len(G)), G])
    t0 = time.perf_counter()
    X0 = _batch_guesses(solver, mode, G, P) if guesses is None else np.asarray(guesses, float)
    X, W, R = _run_chunks(solver, mode, method, X0, P, compiled)
    solved = R[:, list(MODES[mode].equations)]
    ok = np.all(np.isfinite(W), axis=1) & (np.max(np.abs(solved), axis=1) <= solver.tol)
    if retry and not ok.all():
        step = Stepper(solver, mode)
        for k in np.flatnonzero(~ok):
            pose = Pose(P[k, :3], P[k, 3:12].reshape(3, 3, order="F"))
            try:
                x0 = solver._guess(mode, G[k], pose)
            except UnreachableError:
                continue
            X[k], ok[k] = step(x0, P[k])
        W = R = None  # retried samples changed: assemble recomputes states and residuals
    return solver.assemble(mode, X, P, ok, np.full(len(G), -1), method=method,
                           time_s=time.perf_counter() - t0, W=W, R_all=R)


#: Samples per mapped call of a batch: large enough to amortise the call, small enough to
#: keep memory flat (a few MB per chunk).
CHUNK = 8192


def _run_chunks(solver: ActuatorSolver, mode: str, method: str, X0: np.ndarray, P: np.ndarray,
                compiled: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Solve (N, nx) guesses in chunks of :data:`CHUNK` with one mapped (compiled) call each.

    The call goes through CasADi's buffers: a C-ordered (K, n) numpy array is the column-major
    (n, K) matrix the mapped Function reads, so no conversion to ``DM`` is needed.
    """
    n = len(P)
    size = min(n, CHUNK)
    call = _buffered_map(solver, mode, method, size, compiled)
    nx = X0.shape[1]
    X, W, R = np.empty((n, nx)), np.empty((n, 8)), np.empty((n, 7))
    for start in range(0, n, size):
        stop = min(start + size, n)
        k = stop - start
        call.x0[:k], call.p[:k] = X0[start:stop], P[start:stop]
        if k < size:  # pad the last chunk with copies of its first sample
            call.x0[k:], call.p[k:] = X0[start], P[start]
        call()
        X[start:stop], W[start:stop], R[start:stop] = call.x[:k], call.w[:k], call.r[:k]
    return X, W, R


class _BufferedMap:
    """A mapped solve-and-check Function with preallocated (K, n) input/output buffers."""

    def __init__(self, f: ca.Function, size: int, nx: int, npar: int) -> None:
        self.function = f
        self.x0, self.p = np.zeros((size, nx)), np.zeros((size, npar))
        self.x, self.w, self.r = np.zeros((size, nx)), np.zeros((size, 8)), np.zeros((size, 7))
        self._buf, self._eval = f.buffer()
        for i, a in enumerate((self.x0, self.p)):
            self._buf.set_arg(i, memoryview(a))
        for i, a in enumerate((self.x, self.w, self.r)):
            self._buf.set_res(i, memoryview(a))

    def __call__(self) -> None:
        self._eval()


def _buffered_map(solver: ActuatorSolver, mode: str, method: str, size: int,
                  compiled: bool) -> _BufferedMap:
    cache = solver.__dict__.setdefault("_buffered_maps", {})
    key = (mode, method, size, compiled)
    if key not in cache:
        m = MODES[mode]
        cache[key] = _BufferedMap(_mapped(solver, mode, method, size, compiled), size,
                                  len(m.unknowns), 12 + len(m.given))
    return cache[key]


def _mapped(solver: ActuatorSolver, mode: str, method: str, n: int,
            compiled: bool) -> ca.Function:
    from cdpr.actuator.compiled import compile_function

    cache = solver.__dict__.setdefault("_maps", {})
    key = (mode, method, n, compiled)
    if key not in cache:
        f = solver.model.solve_and_check(mode, method)
        cache[key] = ((compile_function(f) if compiled else None) or f).map(n)
    return cache[key]
