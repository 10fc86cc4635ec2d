r"""Tension-feasibility workspace maps of the whole robot, batched, chunked and distributable.

At every pose of a :class:`PoseGrid` (2-D slices, 3-D position grids, sets of orientations) and for
a target internal state of the compliant actuator (one ``lE`` or K values over a range), a pose is
*feasible* when

1. the compliant actuator has a valid equilibrium there (inverse mode, lE given, solved in batch by
   :meth:`cdpr.actuator.solver.ActuatorSolver.batch`; every check of
   :data:`cdpr.actuator.results.VALIDITY_FLAGS` holds), and
2. the ordinary cables can balance EE1 within their bounds with the spring branch's tension fixed
   at ``tau* = tension_A`` (paper eqs. 4-5):

   .. math:: W t + w_{ext} + w_{EE2} = 0, \quad t_{min} \le t \le t_{max}, \quad t_A = \tau^*

   with ``W``, ``w_ext``, ``w_EE2`` from :mod:`cdpr.statics.equilibrium`.

A robot with several compliant actuators (e.g. the ``two_actuators`` example) has one target lE
per actuator at each sample (``compute_map(lE=...)``: one value for all, a sequence in model
order or a mapping ``{name: lE}``; swept and held values mixed). Every actuator must have a
valid equilibrium, each spring column is fixed at its own ``tau*`` and every EE2's reaction joins
``w_EE2`` (:mod:`cdpr.statics.loaded`); the map records which actuator failed first
(``limit_actuator``) and :meth:`WorkspaceMap.reason_counts` names it. With one redundancy left
   (``m - 6 - k == 1``, the eight_cable example) the exact segment
   :func:`cdpr.tensions.feasible_segment` decides it for a whole chunk at once; otherwise (e.g.
   CoGiRo, r = 2 and no actuator) the largest uniform clearance to the bounds is an LP, solved
   for the whole chunk at once by :func:`cdpr.tensions.capacity_margin` (batched active set,
   each pose certified optimal, scipy HiGHS per pose where no certificate is found).

The **margin** [N] is the capacity margin of docs/model.md (the same number as
:func:`cdpr.tensions.distribute`, :func:`cdpr.statics.equilibrium.solve_robot` and ``cdpr
tensions``): the largest uniform clearance of the cables to their bounds,
:math:`\max_t \min_j \min(t_j - t_{min,j}, t_{max,j} - t_j)`, over the ordinary cables only (the
spring's own range is checked by the actuator's ``spring_linear`` flag); negative: minus the least
worst violation. Every infeasible pose gets a reason code (:data:`REASONS`) and, for a bound, the
cable (``limit_cable``), chosen by a deterministic rule (:func:`cdpr.workspace.chunks.limit_cable`):
among the cables tied for the worst violation at the margin's tensions (to a relative 1e-9),
the one whose bound weighs most in the margin LP's dual certificate (its sensitivity to that
bound), the lowest index on a tie; a symmetric robot's mirrored pose names the mirrored cable.

Layout
------
:mod:`cdpr.workspace.grid` holds the poses and settings (:class:`PoseGrid`,
:class:`WorkspaceSettings`), :mod:`cdpr.workspace.chunks` the unit of work
(:func:`evaluate_chunk`, :data:`REASONS`); this module the map and its driver
(:class:`WorkspaceMap`, :func:`compute_map`) and re-exports the others.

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
import itertools
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from cdpr import cache
from cdpr.actuator.core import FORCE_TOL
from cdpr.errors import InvalidInputError
from cdpr.io.model_file import dumps
from cdpr.robot import Robot
from cdpr.statics.loaded import per_actuator
from cdpr.tensions.inputs import DEFAULT_TOL
from cdpr.workspace.chunks import Reason, evaluate_chunk
from cdpr.workspace.criteria import check_criteria, first_failure, with_lE
from cdpr.workspace.grid import PoseGrid, WorkspaceSettings, outside_frame
from cdpr.workspace.result import WorkspaceMap

__all__ = ["CHUNK_SLACK", "chunk_bounds", "compute_map"]


# --------------------------------------------------------------------------------------------
# The map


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


def _lE_settings(robot: Robot, lE: Any, lE_range: Any, samples: int
                 ) -> tuple[tuple[float, ...], tuple[tuple[float, ...], ...]]:
    """The map's lE samples and, with several actuators, the per-actuator table (K, k)."""
    if len(robot.actuators) <= 1 or lE is None:
        values = _lE_values(lE, lE_range, samples)
        k = len(robot.actuators)
        return values, (tuple((v,) * k for v in values) if k > 1 else ())
    if lE_range is not None:
        _lE_values(lE, lE_range, samples)  # raises: one or the other
    entries = per_actuator("lE", lE, robot)
    cols = []
    for a, e in zip(robot.actuators, entries, strict=True):
        try:
            c = np.atleast_1d(np.asarray(e, dtype=float))
        except (TypeError, ValueError):
            c = np.array([np.nan])
        if c.ndim != 1 or c.size == 0 or not np.all(np.isfinite(c)):
            raise InvalidInputError(f"lE[{a.name!r}]", e, "a finite lE [m] or a 1-D array of"
                                    " them (the samples of a sweep)")
        cols.append(c)
    swept = [c for c in cols if c.size > 1]
    if any(c.shape != swept[0].shape or np.any(c != swept[0]) for c in swept):
        raise InvalidInputError("lE", {a.name: c.tolist() for a, c in zip(robot.actuators, cols,
                                strict=True)}, "the actuators that sweep share the same lE samples"
                                " (the others hold one value)")
    sample = swept[0] if swept else cols[0]
    table = tuple(tuple(float(c[i] if c.size > 1 else c[0]) for c in cols)
                  for i in range(sample.size))
    return tuple(sample.tolist()), table


def _robot_text(robot: Robot) -> str:
    """``dumps(robot)``, formed once per robot content (kept in :mod:`cdpr.cache`)."""
    return cache.cached(("workspace.model_text", robot.fingerprint), lambda: dumps(robot))


#: A map's chunks hold up to this factor times ``chunk`` poses (see :func:`chunk_bounds`).
CHUNK_SLACK = 1.25


def chunk_bounds(n: int, chunk: int) -> list[tuple[int, int]]:
    """Flat index ranges ``(start, stop)`` of a map's chunks, in order.

    The fewest equal chunks (sizes differ by at most one) of at most ``CHUNK_SLACK * chunk``
    poses. Equal chunks, not full ones and a remainder: the per-chunk fixed cost (Python calls, the
    actuator's mapped calls) is paid as few times as possible and never for a short tail, so
    ``chunk + 1`` poses are one chunk, not two (no padding cost for odd sizes).

    Parameters
    ----------
    n
        Number of poses (>= 0).
    chunk
        Target poses per chunk (> 0).
    """
    k = max(1, -(-n // int(CHUNK_SLACK * chunk))) if n else 0
    edges = np.linspace(0, n, k + 1).round().astype(int)
    return [(int(a), int(b)) for a, b in itertools.pairwise(edges)]


#: Rough single-core cost per pose and lE sample [s], used only to decide on a progress bar:
#: the batched actuator + exact segment, the batched active-set LP (r - k >= 2).
_COST_PER_POSE = {"segment": 1.5e-5, "active-set": 6e-5}


def _estimated_seconds(robot: Robot, poses: int) -> float:
    """A rough estimate [s] of a map's serial cost, from the robot's redundancy."""
    kind = "segment" if robot.m - 6 - len(robot.actuators) == 1 else "active-set"
    return poses * _COST_PER_POSE[kind]


def _progress(total: int, enabled: bool | None, seconds: float = 0.0) -> Any:
    """A tqdm bar, when asked for (True) or, with None, when the map should take over ~2 s."""
    if enabled is False or (enabled is None and seconds < 2.0):
        return None
    try:
        from tqdm import tqdm
    except ImportError:  # optional: no bar
        return None
    return tqdm(total=total, unit="pose", desc="workspace", leave=False)


def _warn_outside(robot: Robot, grid: PoseGrid) -> None:
    import warnings

    text = outside_frame(robot, grid.x, grid.y, grid.z)
    if text:
        warnings.warn(f"grid {text}", UserWarning, stacklevel=3)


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
    criteria: Any = None,
) -> WorkspaceMap:
    """Tension-feasibility map of ``robot`` over ``grid`` for one or several lE values.

    Parameters
    ----------
    robot
        The robot, a model file path or an example name.
    grid
        The poses (:class:`PoseGrid`).
    lE
        One target position of EE2 along the rod [m] (or several: the map's samples). With
        several actuators: one value for all, a sequence in model order or a mapping
        ``{actuator name: value}``; each value a scalar (held) or a 1-D array of samples (the
        actuators that sweep share the same samples), e.g. ``{"left": np.linspace(0.1, 0.2, 5),
        "right": 0.15}``.
    lE_range, samples
        ``(low, high)`` [m] sampled at ``samples`` values instead of ``lE`` (with several
        actuators: all of them at each value).
    chunk
        Poses per chunk (memory and work unit): the map is cut into the fewest equal chunks of
        at most ``CHUNK_SLACK * chunk`` poses (:func:`chunk_bounds`); results do not depend on
        it.
    executor
        None (serial, in this process) or anything with ``submit(fn, *args)`` returning futures
        with ``.result()``: ``concurrent.futures.ProcessPoolExecutor`` / ``ThreadPoolExecutor``,
        ``dask.distributed.Client``... Chunks are sent as :func:`evaluate_chunk` with the model's
        TOML text.
    max_pending
        Chunks in flight at once with an executor (bounds the memory of pending results).
    progress
        Progress bar (tqdm, if installed): None shows it when the map's estimated cost (poses x
        lE samples x a per-pose cost for the robot's redundancy) exceeds about 2 s.
    tol, actuator_tol, retry
        See :class:`WorkspaceSettings`.
    criteria
        Extra criteria (:mod:`cdpr.workspace.criteria`), checked in order on the poses the map
        finds feasible; the map records which one decided each pose (``criterion``). None: the
        map alone (the same results as without the argument). With one lE sample, criteria
        that solve the actuators (:class:`~cdpr.workspace.criteria.WrenchFeasible`) and have
        no ``lE`` of their own get the map's targets.

    Returns
    -------
    WorkspaceMap

    Raises
    ------
    InvalidInputError
        Bad lE inputs (with several actuators: a sequence of the wrong length, unknown or missing
        actuator names, sweeps with different samples), chunk, a robot without ordinary cables,
        or a robot with actuators but no lE.

    Warns
    -----
    UserWarning
        When some poses of the grid lie outside the frame's bounding box (anchors and winch
        exits): usually a grid in the wrong units or frame, and those poses are rarely feasible.
    """
    from cdpr.io.examples import load_model

    robot = load_model(robot)
    values, table = _lE_settings(robot, lE, lE_range, samples)
    settings = WorkspaceSettings(values, tol, actuator_tol, retry, table)
    if robot.actuators and not settings.lE:
        raise InvalidInputError("lE", lE, "a target lE [m] or lE_range for a robot with a"
                                " compliant actuator")
    if not (isinstance(chunk, int) and chunk > 0):
        raise InvalidInputError("chunk", chunk, "a positive integer number of poses")
    if not robot.cables:
        raise InvalidInputError("robot", robot.name, "a robot with ordinary cables (a map"
                                " distributes their tensions; this one has none)")
    crit = None if criteria is None else check_criteria(criteria)
    if crit is not None and robot.actuators and settings.K == 1:
        crit = with_lE(crit, list(settings.targets(0)))  # criteria that solve the actuators
    _warn_outside(robot, grid)
    text = _robot_text(robot)
    N, K = grid.size, settings.K
    grid.map_memory(K, len(robot.actuators))  # a typed error before a map too large is allocated
    bounds = chunk_bounds(N, chunk)
    acc = {"feasible": np.zeros((N, K), bool), "margin": np.empty((N, K)),
           "reason": np.empty((N, K), np.int8), "limit_cable": np.empty((N, K), np.int16),
           "actuator": np.empty((N, K), np.int16),
           "lB0": np.empty((N, K) if len(robot.actuators) <= 1 else (N, K, len(robot.actuators)))}
    bar = _progress(N, progress, _estimated_seconds(robot, N * K))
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
    mp = WorkspaceMap.from_samples(text, grid, settings, acc, stats, name=robot.name)
    if crit is None:
        return mp
    first = first_failure(robot, grid.poses(), crit, mp.feasible.ravel())
    code = np.where(~mp.feasible.ravel(), 0, np.where(first < 0, -1, first + 1)).astype(np.int16)
    reason = np.where(code > 0, np.int8(Reason.CRITERION), mp.reason.ravel())
    return dataclasses.replace(mp, feasible=(code < 0).reshape(grid.shape),
                               reason=reason.reshape(grid.shape).astype(np.int8),
                               criterion=code.reshape(grid.shape),
                               criteria_names=tuple(c.name for c in crit))
