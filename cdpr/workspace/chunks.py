r"""One chunk of a workspace map: the picklable unit of work sent to executors.

:func:`evaluate_chunk` decides, for a flat range of poses of a
:class:`~cdpr.workspace.grid.PoseGrid`, the two conditions of :mod:`cdpr.workspace.map`: every
compliant actuator's equilibrium (in batch, inverse mode,
:func:`cdpr.statics.loaded.actuator_states`) and the ordinary cables' tension feasibility with
each spring branch fixed at its ``tau* = tension_A``, by the capacity margin of
:func:`cdpr.tensions.margin.capacity_margin` (the exact line margin for one redundancy, exact from
the dual's vertices for two, the batched active-set LP beyond; the LP where rank deficient). It is a
module-level function of plain arguments (the model as TOML text), so ``ProcessPoolExecutor``
and ``dask`` pickle it by reference; each process builds the model once (:func:`_context`) and
the actuators' solvers once (:func:`cdpr.statics.loaded.actuator_solvers`).
The reason codes it writes are :data:`REASONS` (re-exported by :mod:`cdpr.workspace.map`).
"""

from __future__ import annotations

from enum import IntEnum
from typing import Any

import numpy as np

from cdpr import cache
from cdpr.actuator.results import VALIDITY_FLAGS
from cdpr.errors import InvalidInputError
from cdpr.io.model_file import dumps, loads, robot_from_dict
from cdpr.robot import Robot
from cdpr.tensions.segment import SEGMENT_REASONS
from cdpr.workspace.grid import PoseGrid, WorkspaceSettings

__all__ = ["REASONS", "TIE_RTOL", "Reason", "evaluate_chunk", "limit_cable", "tension_bounds"]


class Reason(IntEnum):
    """Reason codes of a workspace map (``reason`` arrays); 0 is feasible, text in :data:`REASONS`."""

    FEASIBLE = 0
    ROD_UPWARDS = 1
    ACTUATOR_NOT_CONVERGED = 2
    WINCH_SLACK = 3
    PLAIN_SLACK = 4
    SPRING_RANGE = 5
    EE2_OFF_ROD = 6
    D_NOT_BELOW_C = 7
    EQ_29 = 8
    LOWER_BOUND = 9
    UPPER_BOUND = 10
    SINGULAR = 11
    LP_FAILED = 12
    ZERO_LENGTH = 13
    ROD_BALANCE = 14
    CRITERION = 15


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
    "tensions: a cable's lower bound cannot be met",
    "tensions: a cable's upper bound cannot be met",
    f"tensions: {SEGMENT_REASONS[3]}",
    "tensions: LP solver failed",
    "geometry: a cable has zero length (EE1's attachment on its anchor)",
    "actuator: EE2 not in equilibrium on its rod",
    "criterion: an extra criterion of compute_map(criteria=...) failed (see the map's criterion)",
)
"""Meaning of the reason codes of :class:`~cdpr.workspace.map.WorkspaceMap`, indexed by
:class:`Reason` (the bound reasons name their cable in :meth:`WorkspaceMap.reason_counts`)."""

#: actuator validity flag -> the reason code of its failure, in the order of VALIDITY_FLAGS
_ACTUATOR_CODE = dict(zip(VALIDITY_FLAGS, (
    Reason.ACTUATOR_NOT_CONVERGED, Reason.WINCH_SLACK, Reason.PLAIN_SLACK, Reason.SPRING_RANGE,
    Reason.EE2_OFF_ROD, Reason.D_NOT_BELOW_C, Reason.EQ_29, Reason.ROD_BALANCE), strict=True))

#: the reason codes of :data:`_ACTUATOR_CODE` as an array, indexed by the check's position
_CHECK_CODES = np.array([_ACTUATOR_CODE[f] for f in VALIDITY_FLAGS], np.int8)


def _context(model_text: str) -> Robot:
    """The robot of a model text, built once per process (kept in :mod:`cdpr.cache`)."""
    return cache.cached(("workspace.model_robot", model_text), lambda: loads(model_text))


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
        The robot as model-file TOML text (:func:`cdpr.io.model_file.dumps`) or dict.
    grid, settings
        The map's grid and settings (``settings.targets(k)``: every actuator's lE at sample k).
    start, stop
        Flat pose indices (C order over ``grid.shape``).

    Returns
    -------
    dict
        Arrays of shape (n, K): ``feasible`` (bool), ``margin`` [N], ``reason`` (int8, see
        :data:`REASONS`), ``limit_cable`` (int16, -1 when none), ``actuator`` (int16: the
        actuator, in model order, whose check failed first; -1 when none), ``lB0`` [m] (winch
        length of the actuator's equilibrium; NaN without actuator; (n, K, k) with k > 1
        actuators).
    """
    from cdpr.statics.loaded import actuator_states

    text = _model_text(model)
    robot = _context(text)
    P = grid.poses(start, stop)
    n, K, na = len(P), settings.K, len(robot.actuators)
    out = {"feasible": np.zeros((n, K), bool), "margin": np.full((n, K), np.nan),
           "reason": np.zeros((n, K), np.int8), "limit_cable": np.full((n, K), -1, np.int16),
           "actuator": np.full((n, K), -1, np.int16),
           "lB0": np.full((n, K) if na <= 1 else (n, K, na), np.nan)}
    if not na:
        _tensions(robot, P, None, settings, out, 0, np.arange(n))
        return out
    if not settings.lE:
        raise InvalidInputError("lE", settings.lE, "at least one target lE [m] for a robot with a"
                                " compliant actuator")
    if len(settings.targets(0)) != na:
        raise InvalidInputError("settings.lE_table", settings.lE_table,
                                f"one target lE per actuator ({na}) at every sample")
    for k in range(K):
        st = actuator_states(robot, P, list(settings.targets(k)), tol=settings.actuator_tol,
                             retry=settings.retry)
        code = np.zeros((na, n), np.int8)  # (na, n): the first failed check wins (0 if none)
        for f, c in zip(VALIDITY_FLAGS[::-1], _CHECK_CODES[::-1], strict=True):
            code[~st.flags[f]] = c
        code[~st.down] = Reason.ROD_UPWARDS
        if na == 1:
            bad = code[0] != 0
            out["reason"][:, k] = code[0]
            out["actuator"][:, k] = np.where(bad, 0, -1)
        else:
            failed = code != 0
            first = np.argmax(failed, axis=0)  # the first actuator (model order) that failed
            bad = failed.any(axis=0)
            out["reason"][:, k] = np.where(bad, code[first, np.arange(n)], 0)
            out["actuator"][:, k] = np.where(bad, first, -1)
        out["lB0"][:, k] = st.lB0[0] if na == 1 else st.lB0.T
        ok = np.flatnonzero(~bad)
        if ok.size == n:  # every actuator valid at every pose: no copies
            _tensions(robot, P, st, settings, out, k, ok)
        elif ok.size:
            _tensions(robot, P[ok], st.subset(ok), settings, out, k, ok)
    return out


def _tensions(robot: Robot, P: np.ndarray, states: Any, settings: WorkspaceSettings,
              out: dict[str, np.ndarray], k: int, rows: np.ndarray) -> None:
    """Tension feasibility of poses ``P`` (rows ``rows`` of the chunk) into ``out[rows, k]``.

    ``states`` are every actuator's equilibria at the poses ``P``
    (:class:`cdpr.statics.loaded.ActuatorStates`), or None for a robot without actuators.
    """
    from cdpr.statics.loaded import loaded_wrenches
    from cdpr.statics.wrench import reduce_to_pattern
    from cdpr.tensions.margin import capacity_margin

    try:
        W, w, tA = loaded_wrenches(robot, P, states)
        bad = None
    except InvalidInputError:  # a cable of zero length (rare): no wrench matrix there
        bad = _degenerate(robot, P, None if states is None else states.C)
        if not bad.any():
            raise
    if bad is not None:
        out["reason"][rows[bad], k] = Reason.ZERO_LENGTH
        keep = np.flatnonzero(~bad)
        if keep.size:
            _tensions(robot, P[keep], None if states is None else states.subset(keep), settings,
                      out, k, rows[keep])
        return
    n, nc, m = len(P), len(robot.cables), robot.m
    fixed_idx = np.arange(nc, m)
    lo2, hi2 = tension_bounds(robot, n, tA if states is not None else None)
    W, w = reduce_to_pattern(robot, P, W, w)  # the motion pattern's n rows (3R3T: all six)
    # the one capacity margin of cdpr.tensions (the segment's line margin with one free
    # redundancy, margin_two with two, the active set beyond; the LP where rank deficient)
    cap = capacity_margin(W, w, lo2, hi2, fixed_idx, tA if states is not None else None,
                          tol=settings.tol)
    margin, t, singular, failed = cap["margin"], cap["tensions"], cap["singular"], cap["failed"]
    feas = ~singular & ~failed & (margin >= -settings.tol * cap["scale"])
    basis = cap["basis"][:, :nc]  # the free cables are the ordinary ones, first
    code = np.zeros(n, np.int8)
    limit = np.full(n, -1, np.int16)
    bound = np.flatnonzero(~(feas | singular | failed))  # infeasible by a bound
    if bound.size:
        # the cables' bounds are the same at every pose (tension_bounds): one row, broadcast
        j, upper = limit_cable(t[bound, :nc], lo2[0, :nc], hi2[0, :nc], basis[bound])
        code[bound] = np.where(upper, Reason.UPPER_BOUND, Reason.LOWER_BOUND)
        limit[bound] = j
    code[failed & ~singular] = Reason.LP_FAILED
    code[singular] = Reason.SINGULAR
    out["feasible"][rows, k] = feas
    out["margin"][rows, k] = np.where(singular, np.nan, margin)
    out["reason"][rows, k] = code
    out["limit_cable"][rows, k] = limit


def tension_bounds(robot: Robot, n: int, tA: np.ndarray | None
                   ) -> tuple[np.ndarray, np.ndarray]:
    """The map's tension bounds (n, m) [N] at n poses: the cables', then the spring columns'.

    ``tA`` (n, k) are the spring tensions tau* the spring columns carry (None without
    actuators). The spring's range is checked by the actuator (``spring_linear``): its column's
    bounds are ``tau*`` plus or minus more than any cable's range, so the capacity margin is the
    free (ordinary) cables'.
    """
    nc, m = len(robot.cables), robot.m
    lo = np.array([c.tension_min for c in robot.cables] + [0.0] * (m - nc))
    hi = np.array([c.tension_max for c in robot.cables] + [0.0] * (m - nc))
    if tA is None:
        return np.broadcast_to(lo, (n, m)), np.broadcast_to(hi, (n, m))
    span = float(np.max(hi[:nc] - lo[:nc])) + 1.0
    lo = np.broadcast_to(lo, (n, m)).copy()
    hi = np.broadcast_to(hi, (n, m)).copy()
    lo[:, nc:], hi[:, nc:] = tA - span, tA + span
    return lo, hi


#: Relative tolerance of :func:`limit_cable`'s ties (violations, then dual weights).
TIE_RTOL = 1e-9


def limit_cable(t: np.ndarray, lo: np.ndarray, hi: np.ndarray, basis: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
    r"""The cable that limits an infeasible pose, and whether its upper bound is the one.

    At the margin's tensions ``t`` the worst clearance ``c = min_j min(t_j - t_{min,j},
    t_{max,j} - t_j)`` (< 0) is usually reached by several cables at once: at the optimum of
    the margin LP with r free redundancies, r + 1 bounds are active. The rule:

    1. the *tied* cables: clearance within ``TIE_RTOL * max(|c|, max_j (t_{max,j} -
       t_{min,j}))`` of the worst;
    2. when there are exactly r + 1 of them (the generic vertex), each one's weight in the dual
       certificate, the margin's sensitivity to that cable's bound: ``y_j`` proportional to
       ``|det|`` of the null-space rows of the other r tied cables (r = 1: the other's
       ``|n|``; r = 2: the cross product of the other two rows); otherwise equal weights;
    3. the lowest index among the tied cables whose weight is the largest to ``TIE_RTOL``.

    The weights do not depend on the basis chosen, so the rule is deterministic and commutes
    with a symmetry of the robot: the mirrored pose of a symmetric robot names the mirrored
    cable (unless the pose is its own mirror image).

    Parameters
    ----------
    t, lo, hi
        (n, c) tensions at the margin and bounds of the ordinary cables [N] (the bounds may be
        one (c,) row for every pose).
    basis
        (n, c, r) null-space rows of those cables (zero rows for fixed ones).

    Returns
    -------
    cable : numpy.ndarray
        (n,) int16, the limiting cable.
    upper : numpy.ndarray
        (n,) bool, True when its upper bound is the violated one.
    """
    n = t.shape[0]
    r = basis.shape[2]
    low, high = t - lo, hi - t
    clear = np.minimum(low, high)
    clear[~np.isfinite(clear)] = np.inf
    worst = _across(np.minimum, clear)
    span = _across(np.maximum, np.atleast_2d(hi - lo))  # (n,), or (1,) for one row of bounds
    tied = clear <= (worst + TIE_RTOL * np.maximum(np.abs(worst), span))[:, None]
    weight = tied.astype(float)
    vertex = np.flatnonzero(_across(np.add, tied.astype(np.int16)) == r + 1)
    if vertex.size and r in (1, 2):
        idx = np.nonzero(tied[vertex])[1].reshape(-1, r + 1)  # the r + 1 tied, ascending
        R = basis[vertex[:, None], idx]  # (v, r + 1, r)
        if r == 1:
            y = np.abs(R[:, ::-1, 0])
        else:
            def cross(a: int, b: int) -> np.ndarray:
                return R[:, a, 0] * R[:, b, 1] - R[:, a, 1] * R[:, b, 0]
            y = np.abs(np.stack([cross(1, 2), cross(0, 2), cross(0, 1)], axis=1))
        weight[vertex[:, None], idx] = y
    best = weight >= (_across(np.maximum, weight) * (1.0 - TIE_RTOL))[:, None]
    j = np.argmax(tied & best, axis=1)
    ar = np.arange(n)
    return j.astype(np.int16), low[ar, j] > high[ar, j]


def _across(op: np.ufunc, a: np.ndarray) -> np.ndarray:
    """``op`` reduced across the columns of ``a`` (n, c), one column at a time: (n,).

    The same values as ``op.reduce(a, axis=1)`` for ``minimum``, ``maximum`` (NaN propagates)
    and the sum of small integers, several times faster for a few columns (numpy's reductions
    along a short contiguous axis are slow).
    """
    out = a[:, 0].copy()
    for c in range(1, a.shape[1]):
        op(out, a[:, c], out=out)
    return out


def _degenerate(robot: Robot, P: np.ndarray, C: np.ndarray | None) -> np.ndarray:
    """Poses where a cable, a passive spring (or a spring branch A-C) has zero length, (n,) bool.

    ``C`` is (k, n, 3), every actuator's node, or None.
    """
    Rt = P[:, 3:12].reshape(-1, 3, 3)  # R^T per pose (R is stored column-major)
    fixed = list(robot.cables) + list(robot.springs)  # frame anchor to EE1 attachment
    att = np.array([c.attachment for c in fixed] + (
        [a.A for a in robot.actuators] if C is not None else [])).reshape(-1, 3)
    ends = np.array([c.anchor for c in fixed]).reshape(-1, 3)
    v = np.matmul(att, Rt)  # (n, k, 3): R a_k
    v += P[:, None, :3]
    v[:, :len(ends)] -= ends
    if C is not None:
        v[:, len(ends):] -= np.transpose(C, (1, 0, 2))
    return ((v * v).sum(axis=2) < 1e-24).any(axis=1)
