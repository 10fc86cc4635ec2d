r"""Path planning of EE2's position lE along the rod: the inverse of the compliant actuator.

A desired EE2 motion lE(t) is turned into a winch command lB0(t) with the *inverse* mode of the one
symbolic model (:mod:`cdpr.actuator.model`, ``ActuatorSolver.trajectory(values, mode="inverse")``),
sample after sample with continuation. Every sample carries the full equilibrium (node C, lA and the
three tensions), re-checked by the solver.

Folds
-----
Near the slack end the relation lE(lB0) is not monotone (C passes close to A; docs/model.md): it
has a local maximum and a local minimum, so an lE between them is given
by three winch lengths. :func:`fold_structure` splits the characteristic curve
(:func:`cdpr.actuator.start.characteristic`) into monotone *branches* (0 = the smallest lB0) with the exact
turning points, and :func:`plan_path` picks one branch per sample consistently (``branch=``):

- ``"stay"``: keep the current branch while it covers lE; when the path goes past the branch's
  turning point, the winch must *jump* to another branch (lB0 discontinuous: a fold crossing);
- ``"continue"``: the candidate closest to the linear extrapolation of the last two winch lengths,
  so a winch ramp through the fold (the paper's sweep) is followed through its turning points.

Every branch change is reported as a :class:`FoldCrossing`.

Limits
------
A target that cannot be reached raises :class:`cdpr.errors.UnreachableError` naming the limit:
``"rod_end"`` (``0 <= lE <= rod_length``), ``"slack_B"`` (B-C would push), ``"slack_D"``,
``"spring_range"`` (spring elongation outside its linear range), ``"winch_tension"`` (tB above the
actuator's ``tension_max``), with the sample index, time and value in the message. The optimal
planner is in :mod:`cdpr.planning.optimal`.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from cdpr.actuator.batch import pose_rows
from cdpr.actuator.model import MODES
from cdpr.actuator.results import EquilibriumResult
from cdpr.actuator.start import solve_one
from cdpr.errors import ConvergenceError, InvalidInputError, UnreachableError
from cdpr.planning.folds import (
    FoldStructure,
    bracketed_guess,
    end_guess,
    fold_structures,
    is_jump,
    on_branch,
)
from cdpr.planning.profiles import (
    LEProfile,
    as_profile,
)
from cdpr.pose import Pose

if TYPE_CHECKING:
    from cdpr.actuator.solver import ActuatorSolver

__all__ = ["BRANCH_POLICIES", "FoldCrossing", "PathPlan", "plan_path"]

#: Branch selection policies of :func:`plan_path`.
BRANCH_POLICIES = ("stay", "continue")

#: Column of lB0 among the inverse mode's unknowns [C(3), tB, tD, lA, lB0].
LB0 = MODES["inverse"].x("lB0")


# ----------------------------------------------------------------------------------------------
# Inverse along a path


@dataclass(frozen=True)
class FoldCrossing:
    """A change of branch of lE(lB0) between samples ``index - 1`` and ``index``.

    Attributes
    ----------
    index
        Sample where the new branch starts.
    t
        Its time [s].
    lE
        Its target [m].
    from_branch, to_branch
        Branch indices (see :class:`FoldStructure`).
    lB0_before, lB0_after
        Winch lengths at the two samples [m].
    jump
        True when the path went past the branch's turning point, so lB0 jumps (the winch cannot
        follow lE continuously there); False for a passage through a turning point.
    """

    index: int
    t: float
    lE: float
    from_branch: int
    to_branch: int
    lB0_before: float
    lB0_after: float
    jump: bool

    def describe(self) -> str:
        """One line in words."""
        kind = "jumps" if self.jump else "turns through the fold"
        return (f"sample {self.index} (t = {self.t:.4g} s, lE = {self.lE:.6g} m): branch "
                f"{self.from_branch} -> {self.to_branch}, lB0 {kind} {self.lB0_before:.6g} -> "
                f"{self.lB0_after:.6g} m")


@dataclass(frozen=True)
class PathPlan:
    """Winch command and equilibria along a desired lE(t) (result of :func:`plan_path`).

    Attributes
    ----------
    t
        Time stamps [s], (N,).
    lE_target
        Desired EE2 position [m].
    result
        The inverse equilibrium at every sample (:class:`~cdpr.actuator.results.EquilibriumResult`):
        ``result.lB0`` is the winch command [m], with lA, C and every tension.
    branch
        Branch of lE(lB0) used per sample (int, (N,)).
    n_candidates
        Number of winch lengths that give the sample's lE (3 inside the fold band).
    crossings
        Branch changes along the path.
    folds
        Turning points ``(lB0, lE, kind)`` at the first sample's pose.
    branch_policy
        ``"stay"`` or ``"continue"``.
    time_s
        Wall-clock time of the plan [s].
    """

    t: np.ndarray
    lE_target: np.ndarray
    result: EquilibriumResult
    branch: np.ndarray
    n_candidates: np.ndarray
    crossings: tuple[FoldCrossing, ...] = ()
    folds: tuple[tuple[float, float, str], ...] = ()
    branch_policy: str = "stay"
    time_s: float = 0.0
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def lB0(self) -> np.ndarray:
        """Winch command: unstretched winch cable length [m]."""
        return np.asarray(self.result.lB0)

    @property
    def lE(self) -> np.ndarray:
        """EE2's position at the solved equilibria [m]."""
        return np.asarray(self.result.lE)

    @property
    def winch_speed(self) -> np.ndarray:
        """Forward differences ``(lB0[k+1] - lB0[k]) / dt`` [m/s], (N-1,)."""
        return np.diff(self.lB0) / np.diff(self.t)

    @property
    def in_fold_band(self) -> np.ndarray:
        """Samples whose lE is given by more than one winch length."""
        return self.n_candidates > 1

    @property
    def crosses_fold(self) -> bool:
        """Whether the winch must jump between branches somewhere on the path."""
        return any(c.jump for c in self.crossings)

    @property
    def valid(self) -> np.ndarray:
        """Every validity check of the equilibrium and ``tension_B <= tension_max``."""
        return np.asarray(self.result.valid) & self.extra.get("winch_ok", True)


def plan_path(solver: ActuatorSolver, lE_profile: LEProfile | Sequence[float] | np.ndarray |
              Callable[[np.ndarray], np.ndarray], t: Sequence[float] | np.ndarray | None = None,
              *, pose: Pose | None = None, poses: Any = None, branch: str = "stay",
              start_branch: int = 0, strict: bool = True) -> PathPlan:
    """Winch command lB0(t) (and lA, C, tensions) for a desired EE2 motion lE(t).

    Inverse mode of the one model (``solver.trajectory(values, mode="inverse")``) with
    continuation along runs of samples on one branch of lE(lB0); every sample re-checked.

    Parameters
    ----------
    solver
        The actuator's solver.
    lE_profile
        An :class:`LEProfile` (:func:`ramp`, :func:`from_waypoints`, :func:`paper_sweep`), an
        array of lE [m] (then ``t``, default one sample every :data:`DT`), or a callable
        ``lE(t)`` [m] evaluated at ``t``.
    t
        Time stamps [s] for an array or callable profile.
    pose, poses
        EE1's pose (one), or one per sample (Pose objects or an (N, 12) array): EE1 moving.
    branch
        Branch policy at folds, one of :data:`BRANCH_POLICIES` (see the module docstring).
    start_branch
        Branch of the first sample among those covering it (0 = smallest lB0).
    strict
        Raise on the first sample that cannot be reached; otherwise flag it
        (``plan.valid``) and go on.

    Returns
    -------
    PathPlan

    Raises
    ------
    InvalidInputError
        Bad profile, times, poses or policy.
    UnreachableError
        A target off the rod (``"rod_end"``), or an equilibrium with B-C slack (``"slack_B"``),
        C-D slack (``"slack_D"``), the spring beyond its linear range (``"spring_range"``), the
        winch tension above ``actuator.tension_max`` (``"winch_tension"``) or no equilibrium
        (``"geometry"``); the message names the sample, its time and the value (``strict``).
    ConvergenceError
        A reachable target where the solver does not converge (``strict``).
    """
    t0 = time.perf_counter()
    prof = as_profile(lE_profile, t)
    if branch not in BRANCH_POLICIES:
        raise InvalidInputError("branch", branch, f"one of {BRANCH_POLICIES}")
    if pose is not None and poses is not None:
        raise InvalidInputError("pose", pose, "None when poses (one per sample) is given")
    n, a = prof.t.size, solver.actuator
    P = pose_rows(solver, poses if poses is not None else pose, n)
    off = np.flatnonzero((prof.lE < 0.0) | (prof.lE > a.rod_length))
    if off.size and strict:
        k = int(off[0])
        raise _error(f"lE = {prof.lE[k]:.6g} m is off the rod (0 <= lE <= rod_length ="
                     f" {a.rod_length:g} m)", "rod_end", prof, k)
    structures = fold_structures(solver, P)
    chosen_b = np.full(n, -1)
    ncand = np.zeros(n, int)
    guesses = np.zeros((n, 7))
    crossings: list[FoldCrossing] = []
    for k in range(n):
        fs = structures[k]
        cands = fs.candidates(float(prof.lE[k]))
        ncand[k] = len(cands)
        if len(cands) > 1:  # the choice needs exact winch lengths: interpolation near a fold is not
            cands = [(b, bracketed_guess(solver, fs.branches[b], P[k], float(prof.lE[k])))
                     for b, _ in cands]
        if not cands:  # beyond the taut curve: extrapolate from its nearest end
            guesses[k], chosen_b[k] = end_guess(fs, float(prof.lE[k]))
            continue
        if k == 0 or chosen_b[k - 1] < 0:
            j = min(max(start_branch, 0), len(cands) - 1)
        elif branch == "stay":
            same = [i for i, (b, _) in enumerate(cands) if b == chosen_b[k - 1]]
            j = same[0] if same else int(np.argmin([abs(g[LB0] - guesses[k - 1, LB0])
                                                    for _, g in cands]))
        else:
            prev = (guesses[k - 1, LB0] if k < 2 else
                    2 * guesses[k - 1, LB0] - guesses[k - 2, LB0])
            j = int(np.argmin([abs(g[LB0] - prev) for _, g in cands]))
        chosen_b[k], guesses[k] = cands[j]
    res = _solve_runs(solver, prof.lE, P, chosen_b, guesses, structures)
    lB0 = np.asarray(res.lB0)
    for k in range(1, n):
        if chosen_b[k] != chosen_b[k - 1] and chosen_b[k] >= 0 and chosen_b[k - 1] >= 0:
            crossings.append(FoldCrossing(
                k, float(prof.t[k]), float(prof.lE[k]), int(chosen_b[k - 1]), int(chosen_b[k]),
                float(lB0[k - 1]), float(lB0[k]),
                jump=is_jump(structures[k], int(chosen_b[k - 1]), prof.lE[k - 1], prof.lE[k]),
            ))
    winch_ok = np.asarray(res.tension_B) <= a.tension_max
    if strict:
        _raise_first(res, winch_ok, prof, structures, solver, P)
    fs0 = structures[0]
    return PathPlan(prof.t, prof.lE, res, chosen_b, ncand, tuple(crossings), fs0.folds, branch,
                    time.perf_counter() - t0, {"winch_ok": winch_ok, "label": prof.label})


def _solve_runs(solver: ActuatorSolver, lE: np.ndarray, P: np.ndarray, b: np.ndarray,
                guesses: np.ndarray, structures: list[FoldStructure]) -> EquilibriumResult:
    """Continuation (``trajectory(mode="inverse")``) on each run of one branch, then a check."""
    n = lE.size
    X = np.zeros((n, 7))
    ok = np.zeros(n, bool)
    starts = [0, *[k for k in range(1, n) if b[k] != b[k - 1]], n]
    for s, e in itertools.pairwise(starts):
        g = guesses[s]
        if not np.all(np.isfinite(g)):
            continue
        r = solver.trajectory(lE[s:e], mode="inverse", poses=P[s:e], guess=g)
        X[s:e] = np.column_stack([r.C, r.tension_B, r.tension_D, r.lA, r.lB0])
        ok[s:e] = np.asarray(r.converged)
    # a sample that left its branch (Newton hopped over a fold) or failed: alone from its guess
    call = solver.call("inverse", "newton")
    for k in range(n):
        fs_ok = ok[k] and on_branch(structures[k], int(b[k]), float(X[k, LB0]))
        if not fs_ok and np.all(np.isfinite(guesses[k])):
            X[k], _, _, ok[k] = solve_one(call, solver.tol, guesses[k], np.r_[P[k], lE[k]])
    Pg = np.column_stack([P, lE])
    return solver.assemble("inverse", np.nan_to_num(X), Pg, ok, np.full(n, -1), method="newton",
                           time_s=0.0)


def _raise_first(res: EquilibriumResult, winch_ok: np.ndarray, prof: LEProfile,
                 structures: list[FoldStructure], solver: ActuatorSolver, P: np.ndarray) -> None:
    a = solver.actuator
    checks = (
        ("converged", None), ("taut_B", "slack_B"), ("taut_D", "slack_D"),
        ("spring_linear", "spring_range"), ("winch", "winch_tension"), ("on_rod", "rod_end"),
        ("hypothesis_1", "hypothesis_1"), ("eq_29", "eq_29"),
    )
    masks = {name: (winch_ok if name == "winch" else np.asarray(getattr(res, name)))
             for name, _ in checks}
    bad = np.zeros(prof.t.size, bool)
    for m in masks.values():
        bad |= ~m
    if not bad.any():
        return
    k = int(np.flatnonzero(bad)[0])
    for name, limit in checks:
        if masks[name][k]:
            continue
        if limit is None:  # no equilibrium: the curve's end says which limit
            fs = structures[k]
            if any(b.covers(float(prof.lE[k])) for b in fs.branches):
                raise ConvergenceError(
                    f"sample {k} (t = {prof.t[k]:.6g} s): the inverse solve did not converge at"
                    f" lE = {prof.lE[k]:.6g} m (residual {float(res.residual[k]):.3g})",
                    residual=float(res.residual[k]))
            limit = _curve_limit(solver, float(prof.lE[k]), P[k])
            raise _error(f"no equilibrium with taut cables gives lE = {prof.lE[k]:.6g} m",
                         limit, prof, k)
        lo, hi = a.lA_range
        detail = {
            "slack_B": f"the winch cable B-C would push (tension_B = {res.tension_B[k]:.4g} N)",
            "slack_D": f"the cable C-D would push (tension_D = {res.tension_D[k]:.4g} N)",
            "spring_range": f"the spring leaves its linear range (lA = {res.lA[k]:.6g} m, "
                            f"expected [{lo:g}, {hi:g}] m)",
            "winch_tension": f"the winch tension {res.tension_B[k]:.4g} N exceeds tension_max ="
                             f" {a.tension_max:g} N",
            "rod_end": f"EE2 leaves the rod (lE = {res.lE[k]:.6g} m)",
        }.get(limit, f"non-physical branch ({limit})")
        raise _error(f"{detail} at lE = {prof.lE[k]:.6g} m (lB0 = {res.lB0[k]:.6g} m)", limit,
                     prof, k)


def _curve_limit(solver: ActuatorSolver, lE: float, pose_row: np.ndarray) -> str:
    """Name the limit beyond the end of the characteristic that ``lE`` lies past."""
    pose = Pose.from_vector(pose_row)
    try:
        solver.characteristic(pose).inverse_guess(lE)
    except UnreachableError as err:
        return err.limit
    return "geometry"


def _error(text: str, limit: str, prof: LEProfile, k: int) -> UnreachableError:
    return UnreachableError(f"sample {k} (t = {prof.t[k]:.6g} s): {text}; limit {limit!r}",
                            limit=limit, value=float(prof.lE[k]), index=k, time=float(prof.t[k]))


# ----------------------------------------------------------------------------------------------
# Inputs


