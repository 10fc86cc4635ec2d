r"""One chunk of a workspace map: the picklable unit of work sent to executors.

:func:`evaluate_chunk` decides, for a flat range of poses of a
:class:`~cdpr.workspace.grid.PoseGrid`, the two conditions of :mod:`cdpr.workspace.map`: every
compliant actuator's equilibrium (in batch, inverse mode,
:func:`cdpr.statics.loaded.actuator_states`) and the ordinary cables' tension feasibility with
each spring branch fixed at its ``tau* = tension_A`` (exact segment for one redundancy; otherwise
:func:`cdpr.tensions.margin.capacity_margin`: exact from the dual's vertices for two, the
batched active-set LP beyond). It is a
module-level function of plain arguments (the model as TOML text), so ``ProcessPoolExecutor``
and ``dask`` pickle it by reference; each process builds the model once (:func:`_context`) and
the actuators' solvers once (:func:`cdpr.statics.loaded.actuator_solvers`).
The reason codes it writes are :data:`REASONS` (re-exported by :mod:`cdpr.workspace.map`).
"""

from __future__ import annotations

import functools
from enum import IntEnum
from typing import Any

import numpy as np

from cdpr.actuator.results import VALIDITY_FLAGS
from cdpr.errors import InvalidInputError
from cdpr.io.model_file import dumps, loads, robot_from_dict
from cdpr.robot import Robot
from cdpr.workspace.grid import PoseGrid, WorkspaceSettings

__all__ = ["REASONS", "Reason", "evaluate_chunk"]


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
    "tensions: wrench outside the span of the cables (rank < 6)",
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


@functools.lru_cache(maxsize=8)
def _context(model_text: str) -> Robot:
    """The robot of a model text, built once per process."""
    return loads(model_text)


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
                             retry=settings.retry, model_text=text)
        code = np.zeros((na, n), np.int8)
        for flag in reversed(VALIDITY_FLAGS):  # the first failed check wins
            code[~st.flags[flag]] = _ACTUATOR_CODE[flag]
        code[~st.down] = Reason.ROD_UPWARDS
        failed = code != 0
        first = np.argmax(failed, axis=0)  # the first actuator (model order) that failed
        bad = failed.any(axis=0)
        out["reason"][:, k] = np.where(bad, code[first, np.arange(n)], 0)
        out["actuator"][:, k] = np.where(bad, first, -1)
        out["lB0"][:, k] = st.lB0[0] if na == 1 else st.lB0.T
        ok = np.flatnonzero(~bad)
        if ok.size:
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
    from cdpr.tensions.segment import feasible_segment

    bad = _degenerate(robot, P, None if states is None else states.C)
    if bad.any():  # a cable of zero length: no wrench matrix there
        out["reason"][rows[bad], k] = Reason.ZERO_LENGTH
        keep = np.flatnonzero(~bad)
        if keep.size:
            _tensions(robot, P[keep], None if states is None else states.subset(keep), settings,
                      out, k, rows[keep])
        return
    nc, m = len(robot.cables), robot.m
    lo = np.array([c.tension_min for c in robot.cables] + [0.0] * (m - nc))
    hi = np.array([c.tension_max for c in robot.cables] + [0.0] * (m - nc))
    fixed_idx = np.arange(nc, m)
    W, w, tA = loaded_wrenches(robot, P, states)
    if states is not None:
        # the spring's range is checked by the actuator (spring_linear): its column gets bounds
        # wider than any cable margin can be, so the margin is the ordinary cables' one, exactly
        span = float(np.max(hi[:nc] - lo[:nc])) + 1.0
        lo = np.broadcast_to(lo, (len(P), m)).copy()
        hi = np.broadcast_to(hi, (len(P), m)).copy()
        lo[:, nc:], hi[:, nc:] = tA - span, tA + span
        fixed = (fixed_idx, tA)
    else:
        fixed = None
    W, w = reduce_to_pattern(robot, P, W, w)  # the motion pattern's n rows (3R3T: all six)
    lo2, hi2 = np.broadcast_to(lo, (len(P), m)), np.broadcast_to(hi, (len(P), m))
    failed = np.zeros(len(P), bool)
    if robot.n == 6 and m - 6 - fixed_idx.size == 1:
        seg = feasible_segment(W, w, lo, hi, fixed, tol=settings.tol)
        t = seg.tensions(seg.lambda_margin)
        margin, feas = seg.margin, seg.feasible
        singular = seg.reason == 3
    else:
        cap = capacity_margin(W, w, lo2, hi2, fixed_idx, tA)
        margin, t, singular, failed = cap["margin"], cap["tensions"], cap["singular"], cap["failed"]
        feas = ~singular & ~failed & (margin >= -settings.tol)
    clear = np.minimum(t[:, :nc] - lo2[:, :nc], hi2[:, :nc] - t[:, :nc])
    j = np.argmin(np.where(np.isfinite(clear), clear, np.inf), axis=1)
    ar = np.arange(len(P))
    upper = t[ar, j] - lo2[ar, j] > hi2[ar, j] - t[ar, j]
    code = np.where(upper, Reason.UPPER_BOUND, Reason.LOWER_BOUND).astype(np.int8)
    code[feas] = Reason.FEASIBLE
    code[failed & ~singular] = Reason.LP_FAILED
    code[singular] = Reason.SINGULAR
    out["feasible"][rows, k] = feas
    out["margin"][rows, k] = np.where(singular, np.nan, margin)
    out["reason"][rows, k] = code
    out["limit_cable"][rows, k] = np.where(feas | singular | failed, -1, j)


def _degenerate(robot: Robot, P: np.ndarray, C: np.ndarray | None) -> np.ndarray:
    """Poses where a cable (or a spring branch A-C) has zero length, (n,) bool.

    ``C`` is (k, n, 3), every actuator's node, or None.
    """
    Rt = P[:, 3:12].reshape(-1, 3, 3)  # R^T per pose (R is stored column-major)
    att = np.array([c.attachment for c in robot.cables] + (
        [a.A for a in robot.actuators] if C is not None else [])).reshape(-1, 3)
    ends = np.array([c.anchor for c in robot.cables]).reshape(-1, 3)
    v = np.matmul(att, Rt)  # (n, k, 3): R a_k
    v += P[:, None, :3]
    v[:, :len(ends)] -= ends
    if C is not None:
        v[:, len(ends):] -= np.transpose(C, (1, 0, 2))
    return ((v * v).sum(axis=2) < 1e-24).any(axis=1)
