r"""The folds of lE(lB0): monotone branches of the characteristic and their turning points.

Near the slack end the compliant actuator's lE(lB0) has a local maximum and a local minimum (the
prototype: lB0 = 0.711 and 0.719 m, found by the characteristic; docs/model.md): an lE between
them is given by three winch lengths. This module cuts the characteristic
(:func:`cdpr.actuator.start.characteristic`) into monotone :class:`Branch` pieces, refines
the turning points, and gives per-branch inverse guesses for :func:`cdpr.planning.path.plan_path`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from cdpr.pose import Pose

if TYPE_CHECKING:
    from cdpr.actuator.solver import ActuatorSolver

__all__ = ["Branch", "FoldStructure", "fold_structure"]


@dataclass(frozen=True)
class Branch:
    """One monotone piece of the characteristic lE(lB0), sorted by lB0.

    Attributes
    ----------
    index
        0 for the piece with the smallest lB0.
    lB0, lE
        Samples [m]; the ends are the exact turning points where the piece meets a fold.
    guesses
        Inverse-mode unknowns ``[C(3), tB, tD, lA, lB0]`` at the samples, (n, 7).
    increasing
        Whether lE grows with lB0 on this piece.
    """

    index: int
    lB0: np.ndarray
    lE: np.ndarray
    guesses: np.ndarray
    increasing: bool

    def covers(self, lE: float) -> bool:
        """``min(lE) <= lE <= max(lE)`` on this piece."""
        return bool(self.lE.min() <= lE <= self.lE.max())

    def guess(self, lE: float) -> np.ndarray:
        """Inverse unknowns interpolated at ``lE`` (clamped to the piece's ends)."""
        order = np.argsort(self.lE)
        xs = self.lE[order]
        return np.array([np.interp(lE, xs, self.guesses[order, i]) for i in range(7)])


@dataclass(frozen=True)
class FoldStructure:
    """The monotone branches of lE(lB0) at one pose and the turning points between them.

    Attributes
    ----------
    branches
        :class:`Branch` pieces, by increasing lB0.
    folds
        ``(lB0, lE, kind)`` of each turning point [m, m, "max" | "min"].
    lE_band
        ``(low, high)`` [m]: the lE range with more than one winch length (NaN without folds).
    """

    branches: tuple[Branch, ...]
    folds: tuple[tuple[float, float, str], ...]

    @property
    def lE_band(self) -> tuple[float, float]:
        """Range of lE [m] where several branches overlap (NaN, NaN without folds)."""
        if not self.folds:
            return (float("nan"), float("nan"))
        v = [f[1] for f in self.folds]
        return (float(min(v)), float(max(v)))

    def candidates(self, lE: float) -> list[tuple[int, np.ndarray]]:
        """``(branch index, inverse guess)`` of every branch covering ``lE``."""
        return [(b.index, b.guess(lE)) for b in self.branches if b.covers(lE)]


def fold_structure(solver: ActuatorSolver, pose: Pose | None = None) -> FoldStructure:
    """Split lE(lB0) at one pose into monotone branches, turning points refined to 1e-12 m.

    The characteristic (:func:`cdpr.actuator.start.characteristic`, cached on the solver) is cut where lE
    changes direction, among samples with both cables taut (spring range not required: a spring
    out of range is reported as ``"spring_range"`` by the solve itself). Each turning point is
    refined by a bounded scalar search on the prediction lE(lB0) (Newton warm starts).
    Cached on the solver per pose.
    """
    pose = solver.check_pose(pose)
    return solver.cached(("fold_structure", pose.as_vector().tobytes()),
                         lambda: _fold_structure(solver, pose))


def _fold_structure(solver: ActuatorSolver, pose: Pose) -> FoldStructure:
    r = solver.characteristic(pose).result
    ok = np.asarray(r.converged & r.taut_B & r.taut_D & r.hypothesis_1 & r.eq_29)
    idx = np.flatnonzero(ok)
    lB0 = np.asarray(r.lB0)[idx]
    keep = np.r_[True, np.diff(lB0) > 1e-9]  # the refined grid repeats some values
    idx = idx[keep]
    lB0, lE = np.asarray(r.lB0)[idx], np.asarray(r.lE)[idx]
    G = np.column_stack([np.asarray(r.C)[idx], np.asarray(r.tension_B)[idx],
                         np.asarray(r.tension_D)[idx], np.asarray(r.lA)[idx], lB0])
    X = np.column_stack([np.asarray(r.C)[idx], lE, np.asarray(r.tension_B)[idx],
                         np.asarray(r.tension_D)[idx], np.asarray(r.lA)[idx]])
    branches: list[Branch] = []
    folds: list[tuple[float, float, str]] = []
    if idx.size >= 2:
        s = np.sign(np.diff(lE))
        cuts = [k for k in range(1, len(s)) if s[k] != 0 and s[k - 1] != 0 and s[k] != s[k - 1]]
        starts = [0, *cuts]
        ends = [*cuts, idx.size - 1]
        refined = [_refine_fold(solver, pose, lB0, X, k, s[k - 1] > 0) for k in cuts]
        for b, (i0, i1) in enumerate(zip(starts, ends, strict=True)):
            sl = slice(i0, i1 + 1)
            bl, be, bg = lB0[sl].copy(), lE[sl].copy(), G[sl].copy()
            if b > 0:  # starts at a refined fold
                bl[0], be[0], bg[0] = refined[b - 1]
            if b < len(cuts):
                bl[-1], be[-1], bg[-1] = refined[b]
            branches.append(Branch(b, bl, be, bg, bool(be[-1] > be[0])))
        folds = [(float(f[0]), float(f[1]), "max" if s[k - 1] > 0 else "min")
                 for f, k in zip(refined, cuts, strict=True)]
    return FoldStructure(tuple(branches), tuple(folds))


def _refine_fold(solver: ActuatorSolver, pose: Pose, lB0: np.ndarray, X: np.ndarray, k: int,
                 is_max: bool) -> tuple[float, float, np.ndarray]:
    """Turning point between grid samples k-1 and k+1: ``(lB0, lE, inverse guess)``."""
    from scipy.optimize import minimize_scalar

    call = solver.call("predict", "newton")
    pv = pose.as_vector()
    sign = -1.0 if is_max else 1.0
    state = {"x": X[k]}

    def solve(b: float) -> np.ndarray:
        x = call(state["x"][None, :], np.r_[pv, b][None, :])[0][0]
        if np.all(np.isfinite(x)):
            state["x"] = x
        return x

    def f(b: float) -> float:
        return sign * float(solve(b)[3])

    opt = minimize_scalar(f, bounds=(lB0[k - 1], lB0[k + 1]), method="bounded",
                          options={"xatol": 1e-12})
    b = float(opt.x)
    x = solve(b)
    return b, float(x[3]), np.r_[x[0:3], x[4], x[5], x[6], b]


def is_jump(fs: FoldStructure, b_from: int, lE_prev: float, lE_now: float) -> bool:
    """Whether the path went past the turning point of branch ``b_from`` (lB0 discontinuous)."""
    if b_from >= len(fs.branches):
        return True
    return not fs.branches[b_from].covers(float(lE_now))


def end_guess(fs: FoldStructure, lE: float) -> tuple[np.ndarray, int]:
    if not fs.branches:
        return np.full(7, np.nan), -1
    ends = [(abs(b.lE[i] - lE), b.index, b.guesses[i]) for b in fs.branches for i in (0, -1)]
    _, b, g = min(ends, key=lambda e: e[0])
    return g.copy(), int(b)


def bracketed_guess(solver: ActuatorSolver, branch: Branch, pose_row: np.ndarray,
                     lE: float) -> np.ndarray:
    """Inverse unknowns at ``lE`` on one branch: bracketed root of the prediction lE(lB0).

    Within a branch lE(lB0) is monotone, so Brent's method on the bracketing grid interval gives
    the branch's own winch length even next to a turning point (where interpolation in lE, and
    Newton in the inverse mode, are ill-conditioned).
    """
    from scipy.optimize import brentq

    call = solver.call("predict", "newton")
    d = branch.lE - lE
    hit = np.flatnonzero(d[:-1] * d[1:] <= 0)
    if hit.size == 0:
        return branch.guess(lE)
    i = int(hit[0])
    g = branch.guesses[i]
    state = {"x": np.r_[g[0:3], branch.lE[i], g[3], g[4], g[5]]}

    def f(b: float) -> float:
        x = call(state["x"][None, :], np.r_[pose_row, b][None, :])[0][0]
        if np.all(np.isfinite(x)):
            state["x"] = x
        return float(x[3]) - lE

    lo, hi = float(branch.lB0[i]), float(branch.lB0[i + 1])
    if f(lo) * f(hi) > 0:
        return branch.guess(lE)
    b = brentq(f, lo, hi, xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200)
    x = call(state["x"][None, :], np.r_[pose_row, b][None, :])[0][0]
    return np.r_[x[0:3], x[4], x[5], x[6], b]


def on_branch(fs: FoldStructure, b: int, lB0: float, tol: float = 1e-7) -> bool:
    """``lB0`` lies on branch ``b`` (between its turning points; open at the curve's ends)."""
    if b < 0 or b >= len(fs.branches):
        return True
    br = fs.branches[b]
    low_ok = b == 0 or lB0 >= br.lB0[0] - tol
    high_ok = b == len(fs.branches) - 1 or lB0 <= br.lB0[-1] + tol
    return bool(low_ok and high_ok)


def fold_structures(solver: ActuatorSolver, P: np.ndarray) -> list[FoldStructure]:
    """Fold structure per sample, computed once per distinct pose."""
    out: list[FoldStructure] = []
    last_key, last = b"", None
    for row in P:
        key = row.tobytes()
        if key != last_key or last is None:
            last = fold_structure(solver, Pose.from_vector(row))
            last_key = key
        out.append(last)
    return out
