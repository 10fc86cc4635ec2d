r"""Tension-feasibility workspace maps of the whole robot, batched, chunked and distributable.

At every pose of a :class:`PoseGrid` (2-D slices, 3-D position grids, sets of orientations) and for
a target internal state of the compliant actuator (one ``lE`` or K values over a range), a pose is
*feasible* when

1. the compliant actuator has a valid equilibrium there (inverse mode, lE given, solved in batch by
   :meth:`cdpr.equilibrium.ActuatorSolver.batch`; every check of
   :data:`cdpr.results.VALIDITY_FLAGS` holds), and
2. the ordinary cables can balance EE1 within their bounds with the spring branch's tension fixed
   at ``tau* = tension_A`` (paper eqs. 4-5):

   .. math:: W t + w_{ext} + w_{EE2} = 0, \quad t_{min} \le t \le t_{max}, \quad t_A = \tau^*

   with ``W``, ``w_ext``, ``w_EE2`` from :mod:`cdpr.robot_equilibrium`. With one redundancy left
   (``m - 6 - k == 1``, the eight_cable example) the exact segment
   :func:`cdpr.tensions.feasible_segment` decides it for a whole chunk at once; otherwise (e.g.
   CoGiRo, r = 2 and no actuator) one exact LP per pose does (HiGHS: the largest uniform clearance
   to the bounds).

The **margin** [N] is the largest uniform clearance of the cables to their bounds,
:math:`\max_t \min_j \min(t_j - t_{min,j}, t_{max,j} - t_j)`, over the ordinary cables only (the
spring's own range is checked by the actuator's ``spring_linear`` flag); negative: minus the least
worst violation. Every infeasible pose gets a reason code (:data:`REASONS`) and, for a bound, the
cable (``limit_cable``).

Chunks and executors
--------------------
The map is cut into chunks of ``chunk`` poses, each evaluated by :func:`evaluate_chunk`, a
module-level function of plain, picklable arguments (the model as TOML text, the grid, the
settings, a flat index range). ``compute_map(..., executor=ex)`` sends the chunks to anything with
a ``concurrent.futures``-style ``submit`` (``ProcessPoolExecutor``, ``ThreadPoolExecutor``, a
``dask.distributed.Client``...). Each worker process builds the model once (cached per model
text and thread) and solves chunk after chunk. Results do not depend on the chunk size or the
executor: every pose is solved independently from the same guess.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .equilibrium import FORCE_TOL
from .errors import InvalidInputError
from .model_file import dumps, loads, robot_from_dict
from .results import VALIDITY_FLAGS
from .robot import Robot
from .tensions import DEFAULT_TOL

__all__ = ["REASONS", "PoseGrid", "WorkspaceMap", "WorkspaceSettings", "compute_map",
           "evaluate_chunk"]

REASONS = (
    "feasible",
    "rod points upwards at this orientation (eqs. 6, 29 need it downwards)",
    "actuator: no equilibrium found (solver did not converge)",
    "actuator: winch cable B-C slack",
    "actuator: cable C-D slack",
    "actuator: spring outside its linear range",
    "actuator: EE2 off the rod",
    "actuator: D not below C (eq. 6)",
    "actuator: eq. 29 violated",
    "tensions: lower bound of limit_cable cannot be met",
    "tensions: upper bound of limit_cable cannot be met",
    "tensions: wrench outside the span of the cables (rank < 6)",
    "tensions: LP solver failed",
    "geometry: a cable has zero length (EE1's attachment on its anchor)",
)
"""Meaning of the reason codes of :class:`WorkspaceMap` (0 = feasible)."""

_ACTUATOR_CODE = {flag: 2 + i for i, flag in enumerate(VALIDITY_FLAGS)}  # converged -> 2 ...


# --------------------------------------------------------------------------------------------
# Grid and settings


def _axis(name: str, value: Any) -> np.ndarray:
    a = np.atleast_1d(np.asarray(value, dtype=float))
    if a.ndim != 1 or a.size == 0 or not np.all(np.isfinite(a)):
        raise InvalidInputError(name, value, "a non-empty 1-D array of finite coordinates [m]")
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class PoseGrid:
    """A product grid of EE1 poses: orientations x positions ``x x y x z``.

    Poses are numbered in C order over :attr:`shape` ``(n_rot, nx, ny, nz)``.

    Attributes
    ----------
    x, y, z
        Coordinates of O' in {F} [m] (one value for a fixed axis).
    rotations
        Rotation matrices of {M} in {F}, (n_rot, 3, 3).
    """

    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    rotations: np.ndarray

    def __post_init__(self) -> None:
        for name in ("x", "y", "z"):
            object.__setattr__(self, name, _axis(name, getattr(self, name)))
        R = np.asarray(self.rotations, dtype=float)
        R = R[None] if R.shape == (3, 3) else R
        if R.ndim != 3 or R.shape[1:] != (3, 3) or not np.all(np.isfinite(R)):
            raise InvalidInputError("rotations", getattr(R, "shape", R), "(n, 3, 3) rotations")
        err = np.abs(R.transpose(0, 2, 1) @ R - np.eye(3)).max(axis=(1, 2))
        if np.any(err > 1e-9) or np.any(np.linalg.det(R) < 0):
            raise InvalidInputError("rotations", R.tolist(), "proper rotation matrices")
        R = R.copy()
        R.setflags(write=False)
        object.__setattr__(self, "rotations", R)

    @classmethod
    def slice(cls, robot: Robot, axis: str, value: float, step: float, rotation: Any = None,
              margin: float = 0.0, bounds: Any = None) -> PoseGrid:
        """A plane of positions at ``axis = value`` [m] over the frame's bounding box.

        The two other coordinates run over the box of every anchor and winch exit (or
        ``bounds``), shrunk by ``margin`` [m], at the centres of cells of size ``step`` centred
        in the box (so no pose sits on an anchor and a symmetric box gives a symmetric grid).
        The orientation is ``rotation`` (default: the model's).

        Parameters
        ----------
        robot
            The robot (its anchors give the box, its pose the default orientation).
        axis, value
            The fixed coordinate (``"x"``, ``"y"`` or ``"z"``) and its value [m].
        step
            Grid step [m].
        rotation
            3 x 3 rotation of {M} in {F}.
        margin
            Inset of the box on every side [m].
        bounds
            ``((x_lo, x_hi), (y_lo, y_hi), (z_lo, z_hi))`` [m] instead of the frame's box.

        Raises
        ------
        InvalidInputError
            Unknown axis, non-positive step, a box emptied by ``margin``.
        """
        if axis not in ("x", "y", "z"):
            raise InvalidInputError("axis", axis, "one of 'x', 'y', 'z'")
        axes = _box_axes(robot, step, margin, bounds, skip=axis)
        axes[axis] = np.array([float(value)])
        R = robot.pose.rotation if rotation is None else rotation
        return cls(axes["x"], axes["y"], axes["z"], R)

    @classmethod
    def box(cls, robot: Robot, step: float, rotation: Any = None, margin: float = 0.0,
            bounds: Any = None) -> PoseGrid:
        """A 3-D grid of positions over the frame's bounding box or ``bounds`` (see :meth:`slice`).

        Raises
        ------
        InvalidInputError
            Non-positive step, or an empty box (e.g. a suspended robot's anchors all at one
            height: give ``bounds``).
        """
        axes = _box_axes(robot, step, margin, bounds)
        R = robot.pose.rotation if rotation is None else rotation
        return cls(axes["x"], axes["y"], axes["z"], R)

    @property
    def shape(self) -> tuple[int, int, int, int]:
        """``(n_rot, nx, ny, nz)``."""
        return (len(self.rotations), self.x.size, self.y.size, self.z.size)

    @property
    def size(self) -> int:
        """Number of poses."""
        return int(np.prod(self.shape))

    def poses(self, start: int = 0, stop: int | None = None) -> np.ndarray:
        """Poses ``start..stop`` as an (n, 12) array ``[O'(3), R(9, column-major)]``."""
        stop = self.size if stop is None else stop
        r, i, j, k = np.unravel_index(np.arange(start, stop), self.shape)
        P = np.empty((stop - start, 12))
        P[:, 0], P[:, 1], P[:, 2] = self.x[i], self.y[j], self.z[k]
        P[:, 3:] = self.rotations.transpose(0, 2, 1).reshape(-1, 9)[r]  # column-major R
        return P

    def as_dict(self) -> dict[str, list]:
        """Plain lists (JSON)."""
        return {k: getattr(self, k).tolist() for k in ("x", "y", "z", "rotations")}


def _box_axes(robot: Robot, step: float, margin: float, bounds: Any = None,
              skip: str = "") -> dict[str, np.ndarray]:
    if not (isinstance(step, (int, float)) and np.isfinite(step) and step > 0):
        raise InvalidInputError("step", step, "a finite grid step > 0 [m]")
    if bounds is None:
        pts = np.array([c.anchor for c in robot.cables] + [a.B for a in robot.actuators])
        box = np.stack([pts.min(axis=0), pts.max(axis=0)], axis=1)
    else:
        box = np.asarray(bounds, dtype=float)
        if box.shape != (3, 2) or not np.all(np.isfinite(box)):
            raise InvalidInputError("bounds", bounds, "((x_lo, x_hi), (y_lo, y_hi), (z_lo, z_hi))"
                                    " [m]")
    out = {}
    for d, name in enumerate("xyz"):
        if name == skip:
            continue
        lo, hi = box[d, 0] + margin, box[d, 1] - margin
        n = int(np.floor((hi - lo) / step + 1e-9))
        if n < 1:
            raise InvalidInputError("step", step, f"a step below the box's {name} extent"
                                    f" {hi - lo:g} m")
        out[name] = lo + 0.5 * (hi - lo - n * step) + step * (np.arange(n) + 0.5)  # centred
    return out


@dataclass(frozen=True)
class WorkspaceSettings:
    """Everything that decides a map besides the model and the grid (recorded with it).

    Attributes
    ----------
    lE
        Target positions of EE2 along the rod [m], ascending (empty without actuators).
    tol
        Tension feasibility tolerance on the margin [N].
    actuator_tol
        Residual tolerance of the actuator's equilibrium [N, m].
    retry
        Re-solve non-converged actuator samples one by one from a cold start (exact but slow
        where lE is unreachable).
    """

    lE: tuple[float, ...] = ()
    tol: float = DEFAULT_TOL
    actuator_tol: float = FORCE_TOL
    retry: bool = False

    def __post_init__(self) -> None:
        lE = tuple(sorted({float(v) for v in self.lE}))
        if not all(np.isfinite(lE)):
            raise InvalidInputError("lE", self.lE, "finite positions along the rod [m]")
        object.__setattr__(self, "lE", lE)
        for name in ("tol", "actuator_tol"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
                raise InvalidInputError(name, v, "a finite tolerance > 0")

    @property
    def K(self) -> int:
        """Number of internal states per pose (1 without actuators)."""
        return max(len(self.lE), 1)


# --------------------------------------------------------------------------------------------
# One chunk (module level and picklable: runs in any process)


@functools.lru_cache(maxsize=8)
def _context(model_text: str, thread: int, actuator_tol: float) -> tuple[Robot, Any]:
    """Robot and actuator solver for a model text, built once per process and thread."""
    del thread  # part of the cache key only: CasADi buffers are not shared between threads
    robot = loads(model_text)
    solver = None
    if robot.actuators:
        from .equilibrium import ActuatorSolver

        solver = ActuatorSolver(robot, tol=actuator_tol)
    return robot, solver


def _model_text(model: str | dict | Robot) -> str:
    if isinstance(model, Robot):
        return dumps(model)
    if isinstance(model, dict):
        return dumps(robot_from_dict(model))
    if isinstance(model, str):
        return model
    raise InvalidInputError("model", type(model).__name__, "TOML text, a model dict or a Robot")


def evaluate_chunk(model: str | dict, grid: PoseGrid, settings: WorkspaceSettings,
                   start: int, stop: int) -> dict[str, np.ndarray]:
    """Evaluate poses ``start..stop`` of ``grid``: the unit of work sent to executors.

    Parameters
    ----------
    model
        The robot as model-file TOML text (:func:`cdpr.model_file.dumps`) or dict.
    grid, settings
        The map's grid and settings.
    start, stop
        Flat pose indices (C order over ``grid.shape``).

    Returns
    -------
    dict
        Arrays of shape (n, K): ``feasible`` (bool), ``margin`` [N], ``reason`` (int8, see
        :data:`REASONS`), ``limit_cable`` (int16, -1 when none), ``lB0`` [m] (winch length of the
        actuator's equilibrium; NaN without actuator).
    """
    text = _model_text(model)
    robot, solver = _context(text, threading.get_ident(), float(settings.actuator_tol))
    if len(robot.actuators) > 1:
        raise InvalidInputError("model", robot.name, "a robot with at most one compliant actuator")
    P = grid.poses(start, stop)
    n, K = len(P), settings.K
    out = {"feasible": np.zeros((n, K), bool), "margin": np.full((n, K), np.nan),
           "reason": np.zeros((n, K), np.int8), "limit_cable": np.full((n, K), -1, np.int16),
           "lB0": np.full((n, K), np.nan)}
    if solver is None:
        _tensions(robot, P, None, None, settings, out, 0, np.arange(n))
        return out
    if not settings.lE:
        raise InvalidInputError("lE", settings.lE, "at least one target lE [m] for a robot with a"
                                " compliant actuator")
    a = solver.actuator
    V = P[:, 3:12].reshape(-1, 3, 3).transpose(0, 2, 1) @ a.rod_axis
    down = V @ robot.gravity > 0.0
    out["reason"][~down] = 1
    idx = np.flatnonzero(down)
    for k, lE in enumerate(settings.lE):
        if idx.size == 0:
            break
        res = solver.batch(np.full(idx.size, lE), mode="inverse", poses=P[idx],
                           retry=settings.retry)
        code = np.zeros(idx.size, np.int8)
        for flag in reversed(VALIDITY_FLAGS):  # the first failed check wins
            code[~np.asarray(getattr(res, flag))] = _ACTUATOR_CODE[flag]
        out["reason"][idx, k] = code
        out["lB0"][idx, k] = res.lB0
        ok = code == 0
        if ok.any():
            _tensions(robot, P[idx[ok]], res, ok, settings, out, k, idx[ok])
    return out


def _tensions(robot: Robot, P: np.ndarray, res: Any, sel: np.ndarray | None,
              settings: WorkspaceSettings, out: dict[str, np.ndarray], k: int,
              rows: np.ndarray) -> None:
    """Tension feasibility of poses ``P`` (rows ``rows`` of the chunk) into ``out[rows, k]``.

    ``res`` is the actuator's batch result (samples ``sel`` of it are the poses ``P``), or None
    for a robot without actuators.
    """
    from .robot_equilibrium import actuator_wrench, external_wrench, robot_wrench_matrices
    from .tensions import feasible_segment

    bad = _degenerate(robot, P, None if res is None else np.asarray(res.C)[sel])
    if bad.any():  # a cable of zero length: no wrench matrix there
        out["reason"][rows[bad], k] = 13
        keep = ~bad
        if keep.any():
            sub = None if sel is None else np.flatnonzero(sel)[keep]
            _tensions(robot, P[keep], res, sub, settings, out, k, rows[keep])
        return
    nc, m = len(robot.cables), robot.m
    lo = np.array([c.tension_min for c in robot.cables] + [0.0] * (m - nc))
    hi = np.array([c.tension_max for c in robot.cables] + [0.0] * (m - nc))
    w = external_wrench(robot, P)
    fixed_idx = np.arange(nc, m)
    if res is not None:
        C = np.asarray(res.C)[sel]
        state = _Subset(C=C, D=np.asarray(res.D)[sel], tension_D=np.asarray(res.tension_D)[sel])
        W = robot_wrench_matrices(robot, P, C)
        w = w + actuator_wrench(robot, P, state)
        tA = np.asarray(res.tension_A)[sel][:, None]
        # the spring's range is checked by the actuator (spring_linear): its column gets bounds
        # wider than any cable margin can be, so the margin is the ordinary cables' one, exactly
        span = float(np.max(hi[:nc] - lo[:nc])) + 1.0
        lo = np.broadcast_to(lo, (len(P), m)).copy()
        hi = np.broadcast_to(hi, (len(P), m)).copy()
        lo[:, nc:], hi[:, nc:] = tA - span, tA + span
        fixed = (fixed_idx, tA)
    else:
        W = robot_wrench_matrices(robot, P, None)
        fixed, tA = None, np.zeros((len(P), 0))
    lo2, hi2 = np.broadcast_to(lo, (len(P), m)), np.broadcast_to(hi, (len(P), m))
    if m - 6 - fixed_idx.size == 1:
        seg = feasible_segment(W, w, lo, hi, fixed, tol=settings.tol)
        t = seg.tensions(seg.lambda_margin)
        margin, feas = seg.margin, seg.feasible
        singular = seg.reason == 3
    else:
        margin, t, singular, failed = _lp_margins(W, w, lo2, hi2, fixed_idx, tA)
        feas = ~singular & ~failed & (margin >= -settings.tol)
    clear = np.minimum(t[:, :nc] - lo2[:, :nc], hi2[:, :nc] - t[:, :nc])
    j = np.argmin(np.where(np.isfinite(clear), clear, np.inf), axis=1)
    ar = np.arange(len(P))
    upper = t[ar, j] - lo2[ar, j] > hi2[ar, j] - t[ar, j]
    code = np.where(upper, 10, 9).astype(np.int8)
    code = np.where(feas, np.int8(0), code)
    code = np.where(singular, np.int8(11), code)
    if m - 6 - fixed_idx.size != 1:
        code = np.where(failed & ~singular, np.int8(12), code)
    out["feasible"][rows, k] = feas
    out["margin"][rows, k] = np.where(singular, np.nan, margin)
    out["reason"][rows, k] = code
    out["limit_cable"][rows, k] = np.where(feas | singular, -1, j)


def _degenerate(robot: Robot, P: np.ndarray, C: np.ndarray | None) -> np.ndarray:
    """Poses where a cable (or the spring branch A-C) has zero length, (n,) bool."""
    R = P[:, 3:12].reshape(-1, 3, 3).transpose(0, 2, 1)
    bad = np.zeros(len(P), bool)
    for c in robot.cables:
        bad |= np.linalg.norm(c.anchor - P[:, :3] - R @ c.attachment, axis=1) < 1e-12
    if C is not None:
        bad |= np.linalg.norm(C - P[:, :3] - R @ robot.actuators[0].A, axis=1) < 1e-12
    return bad


@dataclass(frozen=True)
class _Subset:
    """The fields of an actuator state that :func:`actuator_wrench` reads."""

    C: np.ndarray
    D: np.ndarray
    tension_D: np.ndarray


def _lp_margins(W: np.ndarray, w: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                fixed_idx: np.ndarray, tK: np.ndarray) -> tuple[np.ndarray, ...]:
    """Largest uniform clearance per pose by an LP (HiGHS): ``max s`` s.t. ``lo + s <= t <= hi - s``.

    Returns margins [N], tensions (n, m) at the optimum [N], and singular / failed flags.
    """
    from scipy.optimize import linprog

    n, _, m = W.shape
    free = np.setdiff1d(np.arange(m), fixed_idx)
    nf = free.size
    c = np.zeros(nf + 1)
    c[-1] = -1.0
    eye = np.eye(nf)
    A_ub = np.block([[-eye, np.ones((nf, 1))], [eye, np.ones((nf, 1))]])
    margin, t = np.full(n, np.nan), np.full((n, m), np.nan)
    singular, failed = np.zeros(n, bool), np.zeros(n, bool)
    for i in range(n):
        b = -(w[i] + W[i][:, fixed_idx] @ tK[i])
        res = linprog(c, A_ub=A_ub, b_ub=np.concatenate([-lo[i, free], hi[i, free]]),
                      A_eq=np.hstack([W[i][:, free], np.zeros((6, 1))]), b_eq=b,
                      bounds=[(None, None)] * (nf + 1), method="highs")
        if res.status == 0:
            margin[i] = res.x[-1]
            t[i, free], t[i, fixed_idx] = res.x[:nf], tK[i]
        elif res.status == 2:  # the equalities alone have no solution
            singular[i] = True
        else:
            failed[i] = True
    return margin, t, singular, failed


# --------------------------------------------------------------------------------------------
# The map


@dataclass(frozen=True)
class WorkspaceMap:
    """A tension-feasibility map: per pose (``grid.shape``) and per internal state (``+ (K,)``).

    Attributes
    ----------
    model_name
        The robot's name.
    model_text
        The robot as model-file TOML text (reload with :func:`cdpr.model_file.loads`).
    grid
        The poses.
    settings
        The internal states and tolerances.
    feasible
        The robot can hold the pose for at least one of the lE values (bool, ``grid.shape``).
    margin
        Best cable margin over the lE values [N] (NaN where no equilibrium or singular).
    reason
        Reason code (:data:`REASONS`), 0 where feasible; for an infeasible pose, the reason at the
        lE value that came closest (largest margin, else the first lE).
    limit_cable
        Cable index of a bound reason (-1 otherwise), int16.
    lE_min, lE_max
        Smallest and largest feasible lE [m] among the samples (NaN where none).
    lE_contiguous
        The feasible lE samples form one run (no infeasible sample between them).
    feasible_k, margin_k, reason_k, limit_cable_k, lB0_k
        The same per lE sample, shape ``grid.shape + (K,)``; ``lB0_k`` is the winch length [m]
        of the actuator's equilibrium.
    stats
        Timing and run information: ``time_s``, ``poses_per_s``, ``chunk``, ``n_chunks``,
        ``executor``.
    """

    model_name: str
    model_text: str
    grid: PoseGrid
    settings: WorkspaceSettings
    feasible: np.ndarray
    margin: np.ndarray
    reason: np.ndarray
    limit_cable: np.ndarray
    lE_min: np.ndarray
    lE_max: np.ndarray
    lE_contiguous: np.ndarray
    feasible_k: np.ndarray
    margin_k: np.ndarray
    reason_k: np.ndarray
    limit_cable_k: np.ndarray
    lB0_k: np.ndarray
    stats: dict[str, Any] = field(default_factory=dict)

    _ARRAYS = ("feasible", "margin", "reason", "limit_cable", "lE_min", "lE_max",
               "lE_contiguous", "feasible_k", "margin_k", "reason_k", "limit_cable_k", "lB0_k")

    @classmethod
    def from_samples(cls, robot_text: str, grid: PoseGrid, settings: WorkspaceSettings,
                     k_arrays: dict[str, np.ndarray], stats: dict[str, Any]) -> WorkspaceMap:
        """Aggregate per-sample (N, K) arrays over the lE samples into a map."""
        f, mg, rs = k_arrays["feasible"], k_arrays["margin"], k_arrays["reason"]
        lE = np.array(settings.lE) if settings.lE else np.array([np.nan])
        any_f = f.any(axis=1)
        score = np.where(np.isnan(mg), -np.inf, mg)
        best = np.argmax(score, axis=1)
        ar = np.arange(len(f))
        with np.errstate(invalid="ignore"):
            lE_min = np.where(any_f, np.min(np.where(f, lE, np.inf), axis=1), np.nan)
            lE_max = np.where(any_f, np.max(np.where(f, lE, -np.inf), axis=1), np.nan)
        first = np.argmax(f, axis=1)
        last = f.shape[1] - 1 - np.argmax(f[:, ::-1], axis=1)
        runs = f.sum(axis=1)
        contiguous = any_f & (runs == last - first + 1)
        mg_best = mg[ar, best]
        shape, K = grid.shape, f.shape[1]

        def g(a: np.ndarray) -> np.ndarray:
            return a.reshape(shape)

        def gk(a: np.ndarray) -> np.ndarray:
            return a.reshape((*shape, K))

        return cls(
            loads(robot_text).name, robot_text, grid, settings,
            g(any_f), g(mg_best), g(rs[ar, best]), g(k_arrays["limit_cable"][ar, best]),
            g(lE_min), g(lE_max), g(contiguous),
            gk(f), gk(mg), gk(rs), gk(k_arrays["limit_cable"]), gk(k_arrays["lB0"]), stats)

    @property
    def fraction(self) -> float:
        """Fraction of the grid's poses that are feasible."""
        return float(np.mean(self.feasible))

    def reason_counts(self) -> dict[str, int]:
        """Number of poses per reason (text of :data:`REASONS`), non-zero counts only."""
        codes, counts = np.unique(self.reason, return_counts=True)
        return {REASONS[int(c)]: int(n) for c, n in zip(codes, counts, strict=True)}

    def summary(self) -> dict[str, Any]:
        """Plain summary (JSON): model, grid, settings, feasible fraction, reasons, stats."""
        ok = self.feasible
        return {
            "model": self.model_name, "poses": self.grid.size, "grid_shape": self.grid.shape,
            "lE_m": list(self.settings.lE), "feasible_poses": int(ok.sum()),
            "feasible_fraction": self.fraction,
            "margin_N": {"max": float(np.nanmax(self.margin)) if ok.any() else None,
                         "median_feasible": float(np.median(self.margin[ok])) if ok.any()
                         else None},
            "reasons": self.reason_counts(),
            "stats": self.stats,
        }

    def save(self, path: str | Path) -> Path:
        """Write the map, grid, settings and the model's TOML text to an ``.npz`` archive."""
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        arrays = {k: getattr(self, k) for k in self._ARRAYS}
        np.savez_compressed(
            p, **arrays, grid_x=self.grid.x, grid_y=self.grid.y, grid_z=self.grid.z,
            grid_rotations=self.grid.rotations, model_text=np.array(self.model_text),
            settings=np.array(json.dumps(dataclasses.asdict(self.settings))),
            stats=np.array(json.dumps(self.stats, default=str)),
        )
        return p

    @classmethod
    def load(cls, path: str | Path) -> WorkspaceMap:
        """Read a map written by :meth:`save`.

        Raises
        ------
        InvalidInputError
            If the file is not a workspace map archive.
        """
        try:
            with np.load(path) as z:
                data = {k: z[k] for k in z.files}
            grid = PoseGrid(data["grid_x"], data["grid_y"], data["grid_z"],
                            data["grid_rotations"])
            s = json.loads(str(data["settings"]))
            settings = WorkspaceSettings(**{**s, "lE": tuple(s["lE"])})
            text = str(data["model_text"])
            arrays = {k: data[k] for k in cls._ARRAYS}
        except (OSError, KeyError, ValueError) as err:
            raise InvalidInputError("path", str(path), "a workspace map .npz") from err
        return cls(loads(text).name, text, grid, settings, **arrays,
                   stats=json.loads(str(data["stats"])))

    def plot(self, path: str | Path | None = None, **kwargs: Any) -> Any:
        """Slice figure; see :func:`cdpr.workspace_plot.plot_map`."""
        from .workspace_plot import plot_map

        return plot_map(self, path, **kwargs)


# --------------------------------------------------------------------------------------------
# Driver


def _lE_values(lE: Any, lE_range: Any, samples: int) -> tuple[float, ...]:
    if lE is not None and lE_range is not None:
        raise InvalidInputError("lE_range", lE_range, "None when lE is given (one or the other)")
    if lE_range is not None:
        try:
            a, b = (float(v) for v in lE_range)
        except (TypeError, ValueError):
            raise InvalidInputError("lE_range", lE_range, "two positions (low, high) [m]") from None
        if not (np.isfinite(a) and np.isfinite(b) and a <= b):
            raise InvalidInputError("lE_range", lE_range, "finite low <= high [m]")
        if not (isinstance(samples, int) and samples >= 1):
            raise InvalidInputError("samples", samples, "an integer >= 1")
        return tuple(np.linspace(a, b, samples).tolist())
    if lE is None:
        return ()
    return tuple(np.atleast_1d(np.asarray(lE, dtype=float)).tolist())


def _progress(total: int, enabled: bool | None) -> Any:
    if enabled is False or (enabled is None and total < 100_000):
        return None
    try:
        from tqdm import tqdm
    except ImportError:  # optional: no bar
        return None
    return tqdm(total=total, unit="pose", desc="workspace", leave=False)


def compute_map(
    robot: Robot | str,
    grid: PoseGrid,
    *,
    lE: float | Sequence[float] | None = None,
    lE_range: tuple[float, float] | None = None,
    samples: int = 8,
    chunk: int = 8192,
    executor: Any = None,
    max_pending: int = 8,
    progress: bool | None = None,
    tol: float = DEFAULT_TOL,
    actuator_tol: float = FORCE_TOL,
    retry: bool = False,
) -> WorkspaceMap:
    """Tension-feasibility map of ``robot`` over ``grid`` for one or several lE values.

    Parameters
    ----------
    robot
        The robot, a model file path or an example name.
    grid
        The poses (:class:`PoseGrid`).
    lE
        One target position of EE2 along the rod [m] (or several).
    lE_range, samples
        ``(low, high)`` [m] sampled at ``samples`` values instead of ``lE``.
    chunk
        Poses per chunk (memory and work unit); results do not depend on it.
    executor
        None (serial, in this process) or anything with ``submit(fn, *args)`` returning futures
        with ``.result()``: ``concurrent.futures.ProcessPoolExecutor`` / ``ThreadPoolExecutor``,
        ``dask.distributed.Client``... Chunks are sent as :func:`evaluate_chunk` with the model's
        TOML text.
    max_pending
        Chunks in flight at once with an executor (bounds the memory of pending results).
    progress
        Progress bar (tqdm, if installed): None shows it for maps of 100,000 poses or more.
    tol, actuator_tol, retry
        See :class:`WorkspaceSettings`.

    Returns
    -------
    WorkspaceMap

    Raises
    ------
    InvalidInputError
        Bad lE inputs, chunk, or a robot with actuators but no lE (or more than one actuator).
    """
    from .examples import load_model

    robot = load_model(robot)
    settings = WorkspaceSettings(_lE_values(lE, lE_range, samples), tol, actuator_tol, retry)
    if robot.actuators and not settings.lE:
        raise InvalidInputError("lE", lE, "a target lE [m] or lE_range for a robot with a"
                                " compliant actuator")
    if not (isinstance(chunk, int) and chunk > 0):
        raise InvalidInputError("chunk", chunk, "a positive integer number of poses")
    text = dumps(robot)
    N, K = grid.size, settings.K
    bounds = [(s, min(s + chunk, N)) for s in range(0, N, chunk)]
    acc = {"feasible": np.zeros((N, K), bool), "margin": np.empty((N, K)),
           "reason": np.empty((N, K), np.int8), "limit_cable": np.empty((N, K), np.int16),
           "lB0": np.empty((N, K))}
    bar = _progress(N, progress)
    t0 = time.perf_counter()

    def store(s: int, e: int, part: dict[str, np.ndarray]) -> None:
        for key, arr in part.items():
            acc[key][s:e] = arr
        if bar is not None:
            bar.update(e - s)

    try:
        if executor is None:
            for s, e in bounds:
                store(s, e, evaluate_chunk(text, grid, settings, s, e))
        else:
            pending: list[tuple[int, int, Any]] = []
            for s, e in bounds:
                pending.append((s, e, executor.submit(evaluate_chunk, text, grid, settings, s, e)))
                if len(pending) >= max_pending:
                    s0, e0, fut = pending.pop(0)
                    store(s0, e0, fut.result())
            for s0, e0, fut in pending:
                store(s0, e0, fut.result())
    finally:
        if bar is not None:
            bar.close()
    elapsed = time.perf_counter() - t0
    stats = {"time_s": elapsed, "poses_per_s": N * K / elapsed if elapsed > 0 else float("inf"),
             "chunk": chunk, "n_chunks": len(bounds),
             "executor": "serial" if executor is None else type(executor).__name__}
    return WorkspaceMap.from_samples(text, grid, settings, acc, stats)
