"""Many equilibria at once: trajectories (warm-started sequences) and batches (independent samples).

- :func:`trajectory`: a sequence of samples (the paper's 400-sample ramp) with warm starts and
  step-halving continuation, one buffered solve-and-check call per Newton solve.
- :func:`batch`: independent samples through mapped, C-compiled solve-and-check calls, returning
  a per-sample success flag and residual instead of failing the whole batch.

Both go through :class:`~cdpr.actuator.call.SolveCall` (the one way into the rootfinder); a
sample that lands on a non-physical root (a slack cable, or EE2 off balance on its rod beyond
:data:`WARM_START_ROD_FRACTION` of its weight) is never used as a warm start and, in a batch, is
retried from a cold start like a failed one.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from cdpr.actuator.call import CHUNK, chunk_sizes
from cdpr.actuator.core import ActuatorCore
from cdpr.actuator.model import EQ, MODES, S
from cdpr.actuator.registry import lookup
from cdpr.actuator.results import ROW_SIZE, EquilibriumResult, row_index
from cdpr.actuator.start import characteristic, cold_start, continuation_step, solve_one
from cdpr.errors import InvalidInputError, UnreachableError
from cdpr.pose import Pose

__all__ = ["CHUNK", "WARM_START_ROD_FRACTION", "batch", "batch_rows", "characteristic_guesses",
           "chunk_sizes", "cold_row", "pose_rows", "prepare", "retry_method", "seedable",
           "trajectory"]

#: A warm start is reused only from a sample with both cables taut and EE2's rod balance within
#: this fraction of EE2's weight (the estimation system has non-physical roots whose rod misfit
#: is several newtons; a consistent sensor reading gives ~0).
WARM_START_ROD_FRACTION = 0.25


def _given(mode: str, values: Any, lA: Any) -> np.ndarray:
    """The (N, n_given) inputs of a mode, checked: finite, positive lengths [m]."""
    unit = "lE [m]" if mode == "inverse" else "lB0 [m]"
    try:
        v = np.atleast_1d(np.asarray(values, dtype=float))
    except (TypeError, ValueError):
        raise InvalidInputError("values", values, f"a non-empty 1-D array of {unit}") from None
    if v.ndim != 1 or v.size == 0 or not np.all(np.isfinite(v)):
        raise InvalidInputError("values", values, f"a non-empty 1-D array of finite {unit}")
    low_ok = v >= 0 if mode == "inverse" else v > 0
    if not np.all(low_ok):
        k = int(np.flatnonzero(~low_ok)[0])
        raise InvalidInputError(f"values[{k}]", float(v[k]),
                                f"{unit} {'>= 0' if mode == 'inverse' else '> 0'}")
    if mode != "estimate":
        if lA is not None:
            raise InvalidInputError("lA", lA, f"None in mode {mode!r}")
        return v[:, None]
    try:
        a = np.atleast_1d(np.asarray(lA, dtype=float))
    except (TypeError, ValueError):
        a = np.array([np.nan])
    if a.shape != v.shape or not np.all(np.isfinite(a)):
        raise InvalidInputError("lA", lA, f"finite sensor readings of shape {v.shape} [m]")
    return np.column_stack([a, v])


def pose_rows(solver: ActuatorCore, poses: Any, n: int) -> np.ndarray:
    """(n, 12) pose parameters from None (the model's pose), one Pose, or n poses; each checked.

    Raises
    ------
    InvalidInputError
        Wrong count or shape, NaN, or a pose whose rod does not point downwards.
    """
    if poses is None:
        return np.tile(solver.robot.pose.as_vector(), (n, 1))
    if isinstance(poses, Pose):
        return np.tile(solver.check_pose(poses).as_vector(), (n, 1))
    if isinstance(poses, np.ndarray):
        arr = poses.astype(float, copy=False)
    else:
        arr = np.asarray([solver.check_pose(p).as_vector() for p in poses], dtype=float)
    if arr.shape != (n, 12) or not np.all(np.isfinite(arr)):
        raise InvalidInputError("poses", getattr(arr, "shape", poses),
                                f"{n} poses (Pose objects or an ({n}, 12) array)")
    return arr


def seedable(solver: ActuatorCore, converged: Any, tension_B: Any, tension_D: Any,
             rod_residual: Any) -> Any:
    """The warm-start rule: a solution may seed another (and needs no cold retry in a batch).

    Converged, both cables taut and EE2's rod balance within :data:`WARM_START_ROD_FRACTION` of
    its weight (or the tolerance). Scalars or (N,) arrays: converged (bool), tensions [N], rod
    residual [N]; returns a bool of the same shape.
    """
    a = solver.actuator
    limit = max(WARM_START_ROD_FRACTION * a.mass_EE2 * float(np.linalg.norm(solver.robot.gravity)),
                solver.tol)
    return (np.asarray(converged, bool) & (np.asarray(tension_B) > 0)
            & (np.asarray(tension_D) > 0) & (np.abs(rod_residual) <= limit))


_CONVERGED, _TB, _TD, _ROD = (row_index(n) for n in ("converged", "tension_B", "tension_D",
                                                       "rod_residual"))


def prepare(solver: ActuatorCore, mode: Any, method: Any, values: Any, lA: Any, poses: Any
             ) -> tuple[str, np.ndarray, np.ndarray]:
    """The checked mode name, the mode's inputs G (N, k) and parameter rows P (N, 12 + k).

    Raises
    ------
    InvalidInputError, UnknownMethodError
        A bad mode, method, input value, sensor reading or pose (:func:`pose_rows`).
    """
    mode = solver.check_mode(mode).name
    lookup(method, mode, rootfinder_only=True)
    G = _given(mode, values, lA)
    P = np.column_stack([pose_rows(solver, poses, len(G)), G])
    return mode, G, P


def trajectory(solver: ActuatorCore, values: Any, *, mode: str = "predict", lA: Any = None,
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
        (N,) fields; failed samples are flagged (``converged`` False). A warm-started sample
        that fails or lands on a non-physical root is retried once from a cold start; the next
        sample restarts from the last physical solution or, after a failure, from a cold start.
        ``iterations`` is -1: the buffered call does not report them.
    """
    mode, G, P = prepare(solver, mode, method, values, lA, poses)
    call = solver.call(mode, method)
    t0 = time.perf_counter()
    pose0 = Pose.from_vector(P[0, :12])
    x = cold_start(solver, mode, G[0], pose0) if guess is None else solver.check_guess(mode, guess)
    X = np.zeros((len(G), len(MODES[mode].unknowns)))
    W, R = np.zeros((len(G), 8)), np.zeros((len(G), 7))
    ok = np.zeros(len(G), bool)
    p_prev, cold = P[0], True
    for k in range(len(G)):
        X[k], W[k], R[k], ok[k] = continuation_step(call, solver.tol, x, p_prev, P[k])
        good = seedable(solver, ok[k], W[k, S["tB"]], W[k, S["tD"]], R[k, EQ["rod"]])
        if not good and not cold and guess is None:
            # a warm start that failed or landed on a non-physical root: retry from a cold start
            try:
                x0 = cold_start(solver, mode, G[k], Pose.from_vector(P[k, :12]))
                X[k], W[k], R[k], ok[k] = solve_one(call, solver.tol, x0, P[k])
                good = seedable(solver, ok[k], W[k, S["tB"]], W[k, S["tD"]], R[k, EQ["rod"]])
            except UnreachableError:
                pass
        if good:
            x, p_prev, cold = X[k], P[k], False
        elif guess is None and k + 1 < len(G):
            # a failed or non-physical root must not seed the next sample: cold-start it
            try:
                x = cold_start(solver, mode, G[k + 1], Pose.from_vector(P[k + 1, :12]))
                p_prev, cold = P[k + 1], True
            except UnreachableError:
                pass
    return solver.assemble(mode, X, P, ok, np.full(len(G), -1), method=method,
                           time_s=time.perf_counter() - t0)


def characteristic_guesses(solver: ActuatorCore, mode: str, G: np.ndarray, P: np.ndarray
                   ) -> np.ndarray:
    """Guesses from the characteristic curve at the model's pose, moved with EE1's point A.

    Parameters
    ----------
    solver
        The actuator's solver (its characteristic is computed once and cached).
    mode
        ``"predict"``, ``"estimate"`` or ``"inverse"``.
    G
        (N, k) the mode's inputs per sample (lB0 [m]; lA, lB0 [m]; lE [m]).
    P
        (N, 12 + k) EE1's pose rows followed by the inputs.

    Returns
    -------
    numpy.ndarray
        (N, nx) guesses of the mode's unknowns.
    """
    curve = characteristic(solver, None)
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
    if q.size > 1 and q[0] == q[-1] and np.all(q == q[0]):  # one input (a map's lE): once
        interp = {k: np.broadcast_to(np.interp(q[:1], key, v), q.shape) for k, v in cols.items()}
        Ci = np.column_stack([np.interp(q[:1], key, C[:, i]) for i in range(3)])
    else:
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


def batch(solver: ActuatorCore, values: Any, *, mode: str = "predict", lA: Any = None,
          poses: Any = None, method: str = "fast_newton", guesses: Any = None,
          retry: bool = True, compiled: bool = True) -> EquilibriumResult:
    """Independent samples in mapped solve-and-check calls (C-compiled where possible).

    Parameters
    ----------
    values, mode, lA, poses, method
        As :func:`trajectory`.
    guesses
        (N, nx) initial guesses; default: interpolated from the characteristic at the model's
        pose and moved with EE1's point A.
    retry
        Re-solve, one by one from a cold start, the samples that failed or landed on a
        non-physical root (a slack cable, EE2 off balance on the rod).
    compiled
        C-compile the mapped call when a compiler is present and the plugin supports code
        generation (``fast_newton``); otherwise the interpreted Function is used.

    Returns
    -------
    EquilibriumResult
        (N,) fields with a per-sample ``converged`` flag and residual; never raises because one
        sample failed. Calls are serial: CasADi holds the GIL, so parallel speed comes from
        processes (see :func:`cdpr.workspace.compute_map`'s executors).
    """
    mode, G, P = prepare(solver, mode, method, values, lA, poses)
    t0 = time.perf_counter()
    nx = len(MODES[mode].unknowns)
    if guesses is None:
        X0 = characteristic_guesses(solver, mode, G, P)
    else:
        try:
            X0 = np.asarray(guesses, dtype=float)
        except (TypeError, ValueError):
            X0 = np.empty(0)
        if X0.shape != (len(G), nx) or not np.all(np.isfinite(X0)):
            raise InvalidInputError("guesses", getattr(X0, "shape", guesses),
                                    f"an ({len(G)}, {nx}) array of finite guesses")
    rows = batch_rows(solver, mode, G, P, X0, method=method, retry=retry, compiled=compiled)
    return EquilibriumResult.from_rows(rows, iterations=np.full(len(G), -1), method=method,
                                       mode=mode, time_s=time.perf_counter() - t0)


def batch_rows(solver: ActuatorCore, mode: str, G: np.ndarray, P: np.ndarray, X0: np.ndarray,
               *, method: str = "fast_newton", retry: bool = True, compiled: bool = True,
               out: np.ndarray | None = None) -> np.ndarray:
    """The judged result rows of independent samples: the body of :func:`batch`, inputs trusted.

    Parameters
    ----------
    solver
        The actuator's solver (its judged calls, :meth:`ActuatorCore.judged_call`).
    mode
        A checked mode name.
    G, P
        (N, k) the mode's inputs and (N, 12 + k) the parameter rows ``[pose(12), given]``, as
        :func:`batch` prepares them.
    X0
        (N, nx) finite guesses of the mode's unknowns.
    method, retry, compiled
        As :func:`batch`.
    out
        An (N, :data:`~cdpr.actuator.results.ROW_SIZE`) float64 array the rows are written into
        (a caller's own buffer), or None for a new one.

    Returns
    -------
    numpy.ndarray
        The rows (``out`` when given) in the layout of
        :data:`~cdpr.actuator.results.ROW_FIELDS`: each chunk solved and judged in one mapped
        (compiled) call, the samples the warm-start rule rejects (:func:`seedable`) re-solved one
        by one from a cold start when ``retry``.
    """
    rows = np.empty((len(G), ROW_SIZE)) if out is None else out
    start = 0
    for size in chunk_sizes(len(G)):  # solved and judged in one (compiled) call per chunk
        stop = start + size
        call = solver.judged_call(mode, method, compiled, size)
        rows[start:stop] = call.judged_rows(X0[start:stop], P[start:stop])
        start = stop
    if not retry:
        return rows
    bad = ~seedable(solver, rows[:, _CONVERGED] != 0, rows[:, _TB], rows[:, _TD], rows[:, _ROD])
    for k in np.flatnonzero(bad):
        row = cold_row(solver, mode, method, G[k], P[k])
        if row is not None:
            rows[k] = row
    return rows


def retry_method(mode: str, method: str) -> str:
    """The rootfinder of a cold retry: ``newton`` (its line search) where installed."""
    return "newton" if lookup("newton", mode).installed() else method


def cold_row(solver: ActuatorCore, mode: str, method: str, given: np.ndarray, p: np.ndarray,
             x0: np.ndarray | None = None) -> np.ndarray | None:
    """The cold retry of a sample the warm-start rule rejects (:func:`seedable`): its judged row.

    One judged solve by :func:`retry_method` (``newton``: Newton with a line search, where
    ``fast_newton``'s plain steps may overshoot to a root with a pushing cable or EE2 off the
    rod) from the cold start ``x0`` (default: :func:`~cdpr.actuator.start.cold_start` of
    ``given`` at the pose of ``p = [pose(12), given]``). None when the inverse has no cold start
    (the target is unreachable: the caller keeps its answer).
    """
    if x0 is None:
        try:
            x0 = cold_start(solver, mode, given, Pose.from_vector(p[:12]))
        except UnreachableError:
            return None
    call = solver.judged_call(mode, retry_method(mode, method))
    return call.judged_rows(x0[None, :], p[None, :])[0]
