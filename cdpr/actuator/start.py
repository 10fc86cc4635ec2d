"""Starting points: cold guesses of every mode, and lE(lB0) by continuation (the characteristic).

- :func:`cold_start`: a guess of a mode's unknowns with no previous solution (prediction and
  estimation from the one-sided energy minimum, inverse from the characteristic).
- :func:`characteristic`: lE(lB0) over the whole winch range at one pose, by continuation from a
  cold start; it shows where the relation folds and seeds the inverse and batch solvers.
- :func:`continuation_step`: Newton from one solution to the next parameters, halving the step.
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass

import numpy as np

from cdpr.actuator.call import SolveCall, residual_ok
from cdpr.actuator.core import ActuatorCore
from cdpr.actuator.results import EquilibriumResult
from cdpr.errors import InvalidInputError, UnreachableError
from cdpr.pose import Pose

__all__ = ["Characteristic", "characteristic", "cold_start", "continuation_step", "solve_one"]

def cold_start(solver: ActuatorCore, mode: str, given: np.ndarray, pose: Pose) -> np.ndarray:
    """Guess of a mode's unknowns with no previous solution.

    Prediction and estimation start from the minimum of the potential energy with one-sided
    cables (:meth:`ActuatorCore.cold_guess`); the inverse from the characteristic's crossing of
    the target lE.

    Raises
    ------
    UnreachableError
        In inverse mode, when no taut equilibrium at this pose reaches ``given[0]``.
    """
    if mode == "predict":
        return solver.cold_guess(float(given[0]), pose)
    if mode == "estimate":
        return solver.cold_guess(float(given[1]), pose)[:6]
    return characteristic(solver, pose).inverse_guess(float(given[0]))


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


def _grid(solver: ActuatorCore, pose: Pose, n: int) -> np.ndarray:
    a = solver.actuator
    A, E = pose.to_frame(a.A), pose.to_frame(a.E)
    d_BA = float(np.linalg.norm(a.B - A))
    lo = max(float(np.linalg.norm(a.B - E)) - a.lD0 - 0.05 * d_BA, 0.05 * d_BA)
    hi = d_BA + max(0.05 * d_BA, a.lA_range[1] * 0.25)
    return np.linspace(lo, hi, n)


def characteristic(solver: ActuatorCore, pose: Pose | None = None, n: int = 81,
                   lB0: np.ndarray | None = None) -> Characteristic:
    """lE(lB0) by continuation: a cold start mid-range, then Newton warm starts both ways.

    Cached per robot content, tolerance and pose (for the default grid) in :mod:`cdpr.cache`.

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
    if not isinstance(n, numbers.Integral) or isinstance(n, bool) or n < 3:
        raise InvalidInputError("n", n, "an integer number of grid samples >= 3")
    pose = solver.check_pose(pose)
    if lB0 is None:
        return solver.cached(("characteristic", pose.as_vector().tobytes(), n),
                             lambda: _characteristic(solver, pose, _grid(solver, pose, n),
                                                     refine=True), judged=False)
    grid = np.asarray(lB0, dtype=float)
    if grid.ndim != 1 or grid.size < 3 or not np.all(np.isfinite(grid)) or np.any(grid <= 0) \
            or np.any(np.diff(grid) <= 0):
        raise InvalidInputError("lB0", lB0, "an ascending 1-D grid of >= 3 winch lengths > 0 [m]")
    return _characteristic(solver, pose, grid, refine=False)


def _characteristic(solver: ActuatorCore, pose: Pose, grid: np.ndarray, refine: bool
                    ) -> Characteristic:
    out = _continuation(solver, pose, grid)
    if refine:
        # resolve the slack end finely: lE(lB0) folds there within a few millimetres
        taut = out.result.taut_B
        flips = np.flatnonzero(taut[:-1] & ~taut[1:])
        if flips.size:
            k = int(flips[-1])
            fine = np.linspace(grid[max(k - 3, 0)], grid[k + 1], 61)
            grid = np.concatenate([grid[grid < fine[0]], fine, grid[grid > fine[-1]]])
            out = _continuation(solver, pose, grid)
    return out


def solve_one(call: SolveCall, tol: float, x: np.ndarray, p: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """One sample through ``call``: solution, full state, residuals and the residual check."""
    X, W, R = call(x[None, :], p[None, :])
    return X[0], W[0], R[0], bool(residual_ok(R, call.mode, tol)[0])


def continuation_step(call: SolveCall, tol: float, x: np.ndarray, p0: np.ndarray, p1: np.ndarray,
                      depth: int = 8) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """Newton from a solution ``x`` at parameters ``p0`` to ``p1``, halving the step on failure.

    Success is judged by the residual (every solved equation within ``tol``), not by the
    rootfinder's own flag. Steps are halved up to ``depth`` times (to 2^-depth). Returns the
    solution, its full state and residuals, and whether it passed.
    """
    out = solve_one(call, tol, x, p1)
    if out[3] or depth <= 0:
        return out
    pm = 0.5 * (p0 + p1)
    xm, _, _, good_m = continuation_step(call, tol, x, p0, pm, depth - 1)
    if not good_m:
        return out
    return continuation_step(call, tol, xm, pm, p1, depth - 1)


def _continuation(solver: ActuatorCore, pose: Pose, grid: np.ndarray) -> Characteristic:
    mid = len(grid) // 2
    X = np.full((len(grid), 7), np.nan)
    ok = np.zeros(len(grid), bool)
    call = solver.call("predict", "newton")
    pv = pose.as_vector()
    P = np.column_stack([np.tile(pv, (len(grid), 1)), grid])
    x_mid = solver.cold_guess(float(grid[mid]), pose)
    X[mid], _, _, ok[mid] = solve_one(call, solver.tol, x_mid, P[mid])
    for direction in (range(mid + 1, len(grid)), range(mid - 1, -1, -1)):
        x, p_prev = X[mid], P[mid]
        for k in direction:
            X[k], _, _, ok[k] = continuation_step(call, solver.tol, x, p_prev, P[k])
            if ok[k]:
                x, p_prev = X[k], P[k]
    iters = np.full(len(grid), -1)
    res = solver.assemble("predict", np.nan_to_num(X), P, ok, iters, method="newton", time_s=0.0)
    lE = np.where(res.valid, res.lE, np.nan)
    folds = [grid[k] for k in range(1, len(grid) - 1)
             if np.isfinite(lE[k - 1:k + 2]).all() and (lE[k] - lE[k - 1]) * (lE[k + 1] - lE[k]) < 0]
    return Characteristic(res, np.array(folds))
