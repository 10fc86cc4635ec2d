r"""Tension feasibility with sagging cables, vectorised over poses: a criterion for maps and hulls.

:class:`SagFeasible` decides, at N poses at once, whether the ordinary cables, the catenary ones
sagging (:mod:`cdpr.statics.sag_terms`), can hold EE1 (gravity, and each compliant actuator's
spring tension and EE2's reaction at its target ``lE``) with both ends of every cable within its
bounds. It is the problem of :func:`cdpr.statics.sagging.solve_sagging` (per pose, IPOPT)
solved by a fixed number of passes of a fixed point, batched:

1. the straight capacity margin and its tensions (:func:`cdpr.tensions.capacity_margin`, the
   batched active-set LP of the straight maps);
2. each catenary cable's shape for its tension at b (a few Newton steps on Irvine's equations,
   :func:`cdpr.statics.sag_terms.shape_steps`, compiled, mapped over poses x cables): its
   pull's direction at b replaces the straight column of ``W``, and the difference of its end
   tensions ``T_a - T_b`` tightens its bounds at b so that both ends stay within them;
3. the capacity margin of that linear problem again, and back to 2 (``passes`` times).

At a fixed point the tensions and the catenaries agree: the margin is then the sagging
problem's for the last shapes; ``change`` (the margin's change in the last pass [N]) measures
how far from it the answer is; a pose whose margin moves by less than
:data:`SETTLED` in a pass takes no more passes. Where the margin's optimal tensions are not unique
(a flat optimum, common with two free redundancies far inside the workspace) the passes can cycle
among optimal vertices of the LP, each with slightly different catenaries: the margin is then
known within that cycle's amplitude (below 1 N over 10^4 random CoGiRo poses with a 6 mm steel
rope, at margins near 200 N), the verdict unchanged unless the pose is that close to the
boundary. A test checks every verdict and margin against the per-pose solve
and an independent scipy solve of Irvine's equations.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from cdpr import cache
from cdpr.actuator.core import FORCE_TOL
from cdpr.errors import InvalidInputError
from cdpr.kinematics import unstretched_length_straight
from cdpr.robot import Robot
from cdpr.statics.sag_terms import sag_table, shape_start, shape_steps, straight_robot
from cdpr.tensions.inputs import DEFAULT_TOL
from cdpr.tensions.margin import capacity_margin

__all__ = ["SagFeasible", "sag_margins"]

#: Newton steps of each catenary's shape: from the straight elastic cable of its tension on the
#: first pass, from the last pass's shape scaled to the new tension on the next ones.
START_STEPS, STEPS = 3, 2
#: Cable shapes per mapped (compiled) call.
BLOCK = 2048
#: A pose whose margin moved less than this in a pass [N] is settled: no further pass (the
#: passes converge linearly, each by a factor of about 20 on CoGiRo with a steel rope).
SETTLED = 1e-3
#: Largest scaled residual of a shape accepted (Irvine's equations / chord, tension / T).
SHAPE_TOL = 1e-10


def sag_margins(robot: Robot, P: np.ndarray, *, lE: Any = None, passes: int = 4,
                actuator_tol: float = FORCE_TOL) -> dict[str, np.ndarray]:
    """The sagging capacity margin at poses ``P`` (N, 12) by ``passes`` fixed-point passes.

    Parameters
    ----------
    robot
        The robot (cables with ``model = "catenary"`` sag).
    P
        Poses (N, 12) ``[O'(3), R(9, column-major)]``, trusted.
    lE
        Robots with compliant actuators: each actuator's target lE [m] (as
        :class:`~cdpr.workspace.criteria.WrenchFeasible`).
    passes
        Largest number of fixed-point passes after the straight solve (>= 1); a pose whose
        margin moved by less than :data:`SETTLED` in a pass takes no more.
    actuator_tol
        The actuators' residual tolerance.

    Returns
    -------
    dict
        ``margin`` (N,) [N] (NaN where no answer: an actuator without equilibrium, a catenary
        without a shape), ``tension_attachment`` and ``tension_anchor`` (N, nc) [N],
        ``change`` (N,) [N] the margin's change in the pose's last pass, ``valid`` (N,)
        bool.
    """
    from cdpr.statics.loaded import actuator_states, loaded_wrenches, ordinary_system
    from cdpr.statics.wrench import external_wrench, robot_wrench_matrices

    if not (isinstance(passes, int) and passes >= 1):
        raise InvalidInputError("passes", passes, "an integer number of passes >= 1")
    tab = sag_table(robot)
    flat = straight_robot(robot)
    n, nc, k = len(P), len(robot.cables), tab.k
    valid = np.ones(n, bool)
    if robot.actuators:
        if lE is None:
            raise InvalidInputError("lE", None, "each compliant actuator's target lE [m] for a"
                                    f" sagging-feasibility criterion on {robot.name!r}")
        states = actuator_states(flat, P, lE, tol=actuator_tol)
        valid = states.valid.all(axis=0)
        W, w = ordinary_system(flat, *loaded_wrenches(flat, P, states))
        W, w = np.where(valid[:, None, None], W, 0.0), np.where(valid[:, None], w, 0.0)
    else:
        W, w = robot_wrench_matrices(flat, P, check=False), external_wrench(flat, P, check=False)
    W = np.array(W[:, :, :nc], dtype=float)
    lo = np.broadcast_to([c.tension_min for c in robot.cables], (n, nc))
    hi = np.broadcast_to([c.tension_max for c in robot.cables], (n, nc))
    out = capacity_margin(W, w, lo, hi)
    t, margin, singular = out["tensions"].copy(), out["margin"].copy(), out["singular"].copy()
    Ta, change, shaped = t.copy(), np.zeros(n), np.ones(n, bool)
    if k:
        sg = tab.sagging
        R = P[:, 3:12].reshape(n, 3, 3).transpose(0, 2, 1)
        p = np.einsum("nij,kj->nki", R, np.array([robot.cables[i].attachment for i in sg]))
        b = P[:, None, :3] + p
        a = np.broadcast_to(np.array([robot.cables[i].anchor for i in sg]), b.shape)
        d = b - a
        hor = d - (d @ tab.up)[..., None] * tab.up
        e = hor / np.linalg.norm(hor, axis=-1, keepdims=True)
        EA, wt = np.broadcast_to(tab.EA, (n, k)), np.broadcast_to(tab.weight, (n, k))
        span, rise = np.linalg.norm(hor, axis=-1), d @ tab.up
        u0 = -d / np.linalg.norm(d, axis=-1, keepdims=True)  # the straight directions
        T0, L0, H, V = (np.zeros((n, k)) for _ in range(4))
        floor = np.maximum(lo[:, sg], 1e-3 * hi[:, sg])
        act = np.arange(n)  # the poses whose margin still moves
        for j in range(passes):
            T = np.clip(t[act][:, sg], floor[act], hi[act][:, sg])  # outside the bounds fails
            if j == 0:  # the straight elastic cable, its weight shared by the ends
                y = shape_start(span, rise, T, EA, wt)
            else:  # the last shape, scaled to the new tension
                r = T / T0[act]
                y = np.stack([unstretched_length_straight(L0[act] * (1 + T0[act] / EA[act]),
                                                          T, EA[act]),
                              H[act] * r, (V[act] - wt[act] * L0[act] / 2) * r
                              + wt[act] * L0[act] / 2], axis=-1)
            ys, err = _shapes(START_STEPS if j == 0 else STEPS, a[act], b[act], T, EA[act],
                              wt[act], tab.up, y)
            T0[act], L0[act], H[act], V[act] = T, ys[..., 0], ys[..., 1], ys[..., 2]
            good = np.isfinite(err) & (err <= SHAPE_TOL) & (ys[..., 1] > 0)
            shaped[act] = good.all(axis=1)  # the last pass's shapes decide
            u = np.where(good[..., None], -(ys[..., 1:2] * e[act] + ys[..., 2:3] * tab.up)
                         / T[..., None], u0[act])
            Wa = W[act]
            Wa[:, :3, sg] = u.transpose(0, 2, 1)
            Wa[:, 3:, sg] = np.cross(p[act], u).transpose(0, 2, 1)
            W[act] = Wa
            shift = np.where(good, np.hypot(ys[..., 1], ys[..., 2] - wt[act] * ys[..., 0]) - T,
                             0.0)
            lo_s, hi_s = lo[act].copy(), hi[act].copy()
            lo_s[:, sg] += np.maximum(-shift, 0.0)
            hi_s[:, sg] -= np.maximum(shift, 0.0)
            o = capacity_margin(Wa, w[act], lo_s, hi_s)
            change[act] = np.abs(o["margin"] - margin[act])
            margin[act], singular[act], t[act] = o["margin"], o["singular"], o["tensions"]
            Ta[act] = o["tensions"]
            Ta[act[:, None], sg[None, :]] += shift
            act = act[~(change[act] <= SETTLED)]  # NaN stays active
            if act.size == 0:
                break
    valid &= shaped
    margin = np.where(valid & ~singular, margin, np.nan)
    return {"margin": margin, "tension_attachment": t, "tension_anchor": Ta, "change": change,
            "valid": valid}


def _shapes(steps: int, a: np.ndarray, b: np.ndarray, T: np.ndarray, EA: np.ndarray,
            w: np.ndarray, up: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`shape_steps` on (n, k) cables, in mapped blocks of :data:`BLOCK` (padded)."""
    n, k = T.shape
    N = n * k
    cols = [a.reshape(N, 3), b.reshape(N, 3), T.reshape(N, 1), EA.reshape(N, 1),
            w.reshape(N, 1), y.reshape(N, 3)]
    pad = -N % BLOCK
    if pad:
        cols = [np.concatenate([c, np.repeat(c[-1:], pad, axis=0)]) for c in cols]
    fn = cache.cached(("workspace.sag.block", steps), lambda: shape_steps(steps).map(BLOCK))
    ys, errs = [], []
    for s in range(0, N + pad, BLOCK):
        part = [c[s:s + BLOCK].T for c in cols]
        yb, eb = fn(*part[:5], up, part[5])
        ys.append(np.asarray(yb).T)
        errs.append(np.asarray(eb).ravel())
    return np.concatenate(ys)[:N].reshape(n, k, 3), np.concatenate(errs)[:N].reshape(n, k)


@dataclass(frozen=True)
class SagFeasible:
    """Gravity (and every actuator's wrench at ``lE``) held with the catenary cables sagging.

    A criterion of :mod:`cdpr.workspace.criteria`'s kind (``name``, ``evaluate``), for
    :func:`cdpr.workspace.hull.robot_hull` (``criteria=[SagFeasible()]``); maps of a sagging
    robot are :func:`sag_margins` on the grid's poses (``compute_map`` and the straight criteria
    refuse catenary cables: :func:`cdpr.statics.wrench.robot_wrench_matrices`).

    Attributes
    ----------
    tol
        Feasibility tolerance on the margin [N].
    passes
        Fixed-point passes (:func:`sag_margins`).
    name
        Label recorded in maps and hulls.
    lE
        Robots with compliant actuators: each actuator's target lE [m]; None: filled in by the
        map and the hull (:func:`cdpr.workspace.criteria.with_lE`).
    actuator_tol
        The actuators' residual tolerance.
    """

    tol: float = DEFAULT_TOL
    passes: int = 4
    name: str = "sag-feasible"
    lE: Any = None
    actuator_tol: float = FORCE_TOL

    def evaluate(self, robot: Robot, P: np.ndarray) -> np.ndarray:
        """(n,) bool: True where the pose is tension-feasible with the cables sagging."""
        m = sag_margins(robot, P, lE=self.lE, passes=self.passes, actuator_tol=self.actuator_tol)
        return np.isfinite(m["margin"]) & (m["margin"] >= -self.tol)
