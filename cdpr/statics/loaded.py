r"""EE1 loaded by every compliant actuator at once: batched states, wrenches and the cables' system.

A robot may carry several compliant actuators (``robot.actuators``). At N poses of EE1 and one
target ``lE`` per actuator, :func:`actuator_states` solves each actuator's equilibrium in batch
(inverse mode, :meth:`cdpr.actuator.solver.ActuatorSolver.batch`), and :func:`loaded_wrenches`
assembles EE1's balance with all of them (eqs. 3-5, 33-36):

.. math:: W t + w_{ext} + \sum_j w_{EE2,j} = 0, \qquad t_{A,j} = \tau^*_j

with ``W`` from :func:`cdpr.statics.wrench.robot_wrench_matrices` (one spring column per
actuator) and each ``w_EE2,j`` from :func:`cdpr.statics.wrench.actuator_wrench`.
:func:`ordinary_system` moves the fixed spring columns into the wrench: ``W_c t_c + w' = 0`` over
the ordinary cables only, ``w' = w + W_A tau*`` (exact; used by the workspace criteria).
:func:`per_actuator` reads ``lE`` / ``lB0`` given as one value for all, a sequence in model order
or a mapping ``{name: value}``. Workspace maps, criteria, hulls and the planner's feasibility
check all go through this module, so they agree with :func:`cdpr.statics.equilibrium.solve_robot`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from cdpr import cache
from cdpr.actuator.core import FORCE_TOL
from cdpr.actuator.results import ROW_FIELDS, ROW_SIZE, VALIDITY_FLAGS
from cdpr.errors import InvalidInputError
from cdpr.robot import Robot
from cdpr.statics.wrench import (
    actuator_wrench,
    ee2_wrench,
    external_wrench,
    robot_wrench_matrices,
)

__all__ = ["ActuatorStates", "actuator_solvers", "actuator_states", "loaded_wrenches",
           "ordinary_system", "per_actuator"]


def per_actuator(name: str, value: Any, robot: Robot) -> list[Any]:
    """One value (or None) per actuator of ``robot``, in model order.

    Parameters
    ----------
    name
        The argument's name, for errors (``"lE"``, ``"lB0"``).
    value
        None (None for every actuator), one value for all (a scalar), a sequence in model order
        (one entry per actuator) or a mapping ``{actuator name: value}`` naming every actuator.

    Raises
    ------
    InvalidInputError
        A sequence of the wrong length, or a mapping with unknown or missing names.
    """
    names = [a.name for a in robot.actuators]
    if value is None:
        return [None] * len(names)
    if isinstance(value, Mapping):
        unknown = sorted(set(map(str, value)) - set(names))
        if unknown or set(value) != set(names):
            what = f" (unknown actuator(s) {unknown})" if unknown else ""
            raise InvalidInputError(name, dict(value), f"one value per actuator, keys {names}{what}")
        return [value[nm] for nm in names]
    if np.ndim(value) == 0:
        return [value] * len(names)
    seq = list(value)
    if len(seq) != len(names):
        raise InvalidInputError(name, value, f"{len(names)} values, one per actuator {names}")
    return seq


def actuator_solvers(robot: Robot, tol: float = FORCE_TOL) -> tuple[Any, ...]:
    """The robot's actuator solvers (model order), built once per robot content and ``tol``.

    They live in :mod:`cdpr.cache` under ``("statics.actuator_solvers", robot.fingerprint,
    tol)``, shared by every caller (:func:`cdpr.statics.equilibrium.solve_robot`, the maps'
    :func:`actuator_states`, control and planning): each solver serialises its calls on its own
    lock, so sharing it between threads is safe, and every cached value it holds (starts,
    characteristics) depends only on the robot, so a call's answer does not depend on the calls
    before it.
    """
    from cdpr.actuator.solver import ActuatorSolver

    tol = float(tol)
    return cache.cached(("statics.actuator_solvers", robot.fingerprint, tol), lambda: tuple(
        ActuatorSolver(robot, a.name, tol=tol) for a in robot.actuators))


@dataclass(frozen=True)
class ActuatorStates:
    """Every actuator's equilibrium at N poses (inverse mode), ``k`` actuators in model order.

    Attributes
    ----------
    names
        The actuators' names (k,).
    down
        (k, N) bool: the actuator's rod points downwards at the pose (eqs. 6, 29); where it does
        not, nothing is solved (every flag False, states NaN).
    flags
        :data:`cdpr.actuator.results.VALIDITY_FLAGS` -> (k, N) bool.
    C, D
        (k, N, 3) node C and EE2's point D in {F} [m].
    tension_A, tension_B, tension_D
        (k, N) branch tensions [N].
    lB0
        (k, N) winch cable unstretched length [m].
    """

    names: tuple[str, ...]
    down: np.ndarray
    flags: dict[str, np.ndarray]
    C: np.ndarray
    D: np.ndarray
    tension_A: np.ndarray
    tension_B: np.ndarray
    tension_D: np.ndarray
    lB0: np.ndarray

    @property
    def valid(self) -> np.ndarray:
        """(k, N) bool: rod downwards and every validity check holds."""
        ok = self.down.copy()
        for f in VALIDITY_FLAGS:
            ok &= self.flags[f]
        return ok

    def state(self, j: int) -> Any:
        """Actuator ``j``'s (N,) fields ``C``, ``D``, ``tension_D``, ``tension_A``."""
        return _State(self.C[j], self.D[j], self.tension_D[j], self.tension_A[j])

    def subset(self, rows: np.ndarray) -> ActuatorStates:
        """The states at poses ``rows`` (an index or bool array over the N poses)."""
        return ActuatorStates(self.names, self.down[:, rows],
                              {f: v[:, rows] for f, v in self.flags.items()}, self.C[:, rows],
                              self.D[:, rows], self.tension_A[:, rows], self.tension_B[:, rows],
                              self.tension_D[:, rows], self.lB0[:, rows])


def actuator_states(robot: Robot, P: np.ndarray, lE: Any, *, tol: float = FORCE_TOL,
                    retry: bool = False) -> ActuatorStates:
    """Every actuator's inverse equilibrium at poses ``P`` (N, 12) for its target ``lE`` [m].

    Parameters
    ----------
    robot
        The robot.
    P
        (N, 12) poses ``[O'(3), R(9, column-major)]``, trusted.
    lE
        EE2's target position along each rod [m]: :func:`per_actuator` forms, each entry a
        scalar or an (N,) array.
    tol, retry
        The actuators' residual tolerance and batch retry (:meth:`ActuatorSolver.batch`).

    Raises
    ------
    InvalidInputError
        A robot without actuators, or bad ``lE`` (see :func:`per_actuator`).
    """
    if not robot.actuators:
        raise InvalidInputError("robot", robot.name, "a robot with compliant actuators")
    values = per_actuator("lE", lE, robot)
    for a, v in zip(robot.actuators, values, strict=True):
        if v is None or not np.all(np.isfinite(np.asarray(v, dtype=float))):
            raise InvalidInputError("lE", v, f"a finite target lE [m] for actuator {a.name!r}")
    from cdpr.actuator.batch import batch_rows, characteristic_guesses, prepare

    solvers = actuator_solvers(robot, tol)
    k, n = len(robot.actuators), len(P)
    # every actuator's judged rows (ROW_FIELDS), written in place by its batch: the states and
    # flags below are views of them, nothing is re-assembled (NaN where the rod is not down)
    R = P[:, 3:12].reshape(-1, 3, 3).transpose(0, 2, 1)
    down = np.stack([(R @ a.rod_axis) @ robot.gravity > 0.0 for a in robot.actuators])
    rows = np.empty((k, n, ROW_SIZE)) if down.all() else np.full((k, n, ROW_SIZE), np.nan)
    for j, (solver, v) in enumerate(zip(solvers, values, strict=True)):
        idx = np.flatnonzero(down[j])
        if idx.size == 0:
            continue
        every = idx.size == n
        with solver.lock:  # as ActuatorSolver.batch: its calls are serialised
            vj = np.broadcast_to(np.asarray(v, dtype=float), (n,))
            mode, G, Pj = prepare(solver, "inverse", "fast_newton", vj if every else vj[idx],
                                  None, P if every else P[idx])
            X0 = characteristic_guesses(solver, mode, G, Pj)
            if every:
                batch_rows(solver, mode, G, Pj, X0, retry=retry, out=rows[j])
            else:
                rows[j, idx] = batch_rows(solver, mode, G, Pj, X0, retry=retry)
    f0 = _AT[VALIDITY_FLAGS[0]]  # the flags close the row, in the order of VALIDITY_FLAGS
    ok = rows[:, :, f0:f0 + len(VALIDITY_FLAGS)] != 0.0
    if not down.all():
        ok &= down[:, :, None]
    return ActuatorStates(tuple(a.name for a in robot.actuators), down,
                          {f: ok[:, :, i] for i, f in enumerate(VALIDITY_FLAGS)},
                          *(rows[:, :, _AT[f]] for f in ("C", "D", "tension_A", "tension_B",
                                                         "tension_D", "lB0")))


def _columns() -> dict[str, Any]:
    """Column of each field in a result row: a slice for a point, an index for a scalar."""
    at, start = {}, 0
    for name, width in ROW_FIELDS:
        at[name] = slice(start, start + width) if width > 1 else start
        start += width
    return at


#: :data:`cdpr.actuator.results.ROW_FIELDS` -> column(s) of the field in a result row.
_AT = _columns()


@dataclass(frozen=True)
class _State:
    """The fields of one actuator's state that :func:`actuator_wrench` reads."""

    C: np.ndarray
    D: np.ndarray
    tension_D: np.ndarray
    tension_A: np.ndarray | None = None


def loaded_wrenches(robot: Robot, P: np.ndarray, states: Any
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """EE1's balance with every actuator's state: ``W`` (N, 6, m), ``w`` (N, 6), ``tA`` (N, k).

    Parameters
    ----------
    robot
        The robot.
    P
        (N, 12) trusted poses.
    states
        An :class:`ActuatorStates`, or a sequence (model order) of objects with (N,) fields
        ``C``, ``D``, ``tension_D``, ``tension_A`` (e.g. :class:`EquilibriumResult`); ignored
        (may be None) for a robot without actuators.

    Returns
    -------
    W, w, tA
        The wrench matrices (ordinary cables, then one spring column per actuator), EE1's
        weight plus every EE2's rod reaction (eq. 36), and the spring tensions tau* [N] that
        the spring columns must carry (eq. 4).
    """
    if not robot.actuators:
        return robot_wrench_matrices(robot, P, None, check=False), external_wrench(
            robot, P, check=False), np.zeros((len(P), 0))
    if isinstance(states, ActuatorStates):  # the batch's own arrays: no copies, no re-checks
        W = robot_wrench_matrices(robot, P, list(states.C), check=False)
        w = external_wrench(robot, P, check=False)
        for j, a in enumerate(robot.actuators):
            w += ee2_wrench(robot, a, P, states.C[j], states.D[j], states.tension_D[j])
        return W, w, states.tension_A.T
    else:
        parts = list(states)
        if len(parts) != len(robot.actuators):
            raise InvalidInputError("states", f"{len(parts)} states",
                                    f"{len(robot.actuators)}, one per actuator")
        tA = np.column_stack([np.broadcast_to(np.asarray(s.tension_A, float), (len(P),))
                              for s in parts])
    W = robot_wrench_matrices(robot, P, [np.asarray(s.C) for s in parts], check=False)
    w = external_wrench(robot, P, check=False)
    for a, s in zip(robot.actuators, parts, strict=True):
        w = w + actuator_wrench(robot, P, s, a, check=False)
    return W, w, np.asarray(tA, dtype=float)


def ordinary_system(robot: Robot, W: np.ndarray, w: np.ndarray, tA: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray]:
    """The ordinary cables' system: ``W_c`` (N, d, n_cables) and ``w + W_A tau*`` (N, d).

    The spring columns carry fixed tensions ``tA`` (N, k); their wrench joins the external one.
    """
    nc = len(robot.cables)
    if W.shape[-1] == nc:
        return W, w
    return W[..., :nc], w + np.einsum("nij,nj->ni", W[..., nc:], tA)
