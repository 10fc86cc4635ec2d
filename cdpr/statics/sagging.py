r"""The whole robot's equilibrium with sagging cables: the tension distribution over catenaries.

At one pose, each catenary cable's pull on EE1 is a one-parameter family (its direction turns
with its tension; :mod:`cdpr.statics.sag_terms`). The tension distribution is the outer problem,
one nonlinear program (IPOPT) over every catenary cable's ``(H, V, L0)`` and every straight
cable's tension ``t``:

.. math:: \min \sum_i T_{b,i}^2 \quad \text{s.t.} \quad
          w_{straight}(t) + \sum_i w_{b,i}(H_i, V_i) + w_{ext} + \sum_j w_{EE2,j} = 0, \quad
          \text{Irvine}(H_i, V_i, L_{0,i}) = 0, \quad
          t_{min,i} \le T_{a,i}, T_{b,i} \le t_{max,i}

(both ends within the bounds: the upper end carries the larger tension) and each catenary on
its taut branch, :math:`\partial T_{b,i} / \partial L_{0,i} \le 0` at fixed ends (a cable touching
nothing also hangs in equilibrium as a long loop far below both ends, whose own weight then
pulls EE1 down: that branch is excluded, as the shorter-length branch of
:func:`cdpr.catenary.unstretched_length`). The compliant
actuators' spring tensions fixed at tau* (eqs. 4-5) and every EE2's reaction in the balance,
as in :func:`cdpr.statics.equilibrium.solve_robot`, whose straight answer at the same pose
gives the actuators' states and the start. Feasibility is decided first, by the capacity margin
of the same problem (``max s`` with ``t_min + s <= T <= t_max - s`` at both ends: the margin of
docs/model.md with sagging cables); then the min-norm distribution is solved from it. Both are
local solves from the straight answer (the problem is not convex).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from cdpr import cache
from cdpr.errors import InfeasibleTensionError, InvalidInputError, SingularGeometryError
from cdpr.kinematics import unstretched_length_straight
from cdpr.pose import Pose
from cdpr.robot import Robot
from cdpr.statics.balance import loaded_balance_function
from cdpr.statics.equilibrium import solve_robot, state_vector
from cdpr.statics.results import RobotEquilibrium
from cdpr.statics.sag_terms import (
    catenary_terms,
    sag_table,
    shape_start,
    shape_steps,
    straight_robot,
)
from cdpr.tensions.inputs import DEFAULT_TOL

__all__ = ["SaggingEquilibrium", "solve_sagging"]

#: IPOPT's options for the sagging distribution (tolerances on the scaled problem: forces in
#: units of the largest tension bound, lengths in m).
#: Newton steps of each catenary's start shape (:func:`cdpr.statics.sag_terms.shape_steps`).
START_STEPS = 8
IPOPT_OPTIONS = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                 "ipopt.tol": 1e-12, "ipopt.constr_viol_tol": 1e-12, "ipopt.max_iter": 300}


@dataclass(frozen=True)
class SaggingEquilibrium:
    """The robot's equilibrium at one pose with sagging cables.

    Attributes
    ----------
    pose
        EE1's pose.
    names
        The ordinary cables' names, model order.
    sagging
        Per cable: True for a catenary cable.
    tension_anchor, tension_attachment
        Tension at each cable's anchor a and at its attachment b [N] (equal for a straight cable).
    H, V
        Horizontal tension and upward vertical tension component at b [N] (a straight cable's
        from its direction).
    unstretched
        Unstretched lengths L0 [m] (the inverse kinematics of the sagging model).
    feasible, reason
        Whether every tension is within its bounds at both ends with EE1 balanced and every
        actuator valid; else why.
    margin
        Capacity margin [N]: the largest uniform clearance of both ends of every cable to its
        bounds (negative: minus the least worst violation).
    residual
        Largest residual of EE1's balance [N, N m] and Irvine's equations [m] at the answer.
    straight
        The straight model at the same pose (:func:`solve_robot` with every cable straight):
        the actuators' states and the straight tensions to compare with.
    """

    pose: Pose
    names: tuple[str, ...]
    sagging: np.ndarray
    tension_anchor: np.ndarray
    tension_attachment: np.ndarray
    H: np.ndarray
    V: np.ndarray
    unstretched: np.ndarray
    feasible: bool
    reason: str
    margin: float
    residual: float
    straight: RobotEquilibrium

    @property
    def actuators(self) -> tuple[Any, ...]:
        """The compliant actuators' equilibria (``EquilibriumResult``, model order)."""
        return self.straight.actuators

    def require(self) -> SaggingEquilibrium:
        """Return self if feasible, else raise :class:`~cdpr.errors.InfeasibleTensionError`."""
        if not self.feasible:
            raise InfeasibleTensionError("no admissible equilibrium of the robot with sagging"
                                         f" cables: {self.reason}", reason=self.reason)
        return self


def _problem(robot: Robot) -> tuple[Any, dict[str, np.ndarray], float, ca.Function]:
    """IPOPT's solver of the sagging distribution, its bounds and the force scale (cached)."""
    def build() -> tuple[Any, dict[str, np.ndarray], float, ca.Function]:
        tab = sag_table(robot)
        nc, k, na = len(robot.cables), tab.k, len(robot.actuators)
        F = float(max(c.tension_max for c in robot.cables))  # force scale [N]
        z = ca.SX.sym("z", nc + 2 * k + 1)  # [t or H (nc), V (k), L0 (k), s], forces / F
        pose, x, alpha = ca.SX.sym("pose", 12), ca.SX.sym("x", 7 * na), ca.SX.sym("alpha")
        O, R = pose[0:3], ca.reshape(pose[3:12], 3, 3)
        sag, st = tab.sagging.tolist(), tab.straight.tolist()
        H, V, L0, s = F * z[sag] if k else ca.SX(0, 1), F * z[nc:nc + k], z[nc + k:nc + 2 * k], F * z[-1]
        t = ca.vertcat(*[F * z[i] if i in st else ca.SX(0) for i in range(nc)])
        wrench, res, Tb, Ta, _, slope = catenary_terms(robot, O, R, H, V, L0)
        balance = loaded_balance_function(robot)(x, pose, t) + wrench
        ends = ca.vertcat(t[st] if st else ca.SX(0, 1), Tb, Ta)
        lo = np.r_[[robot.cables[i].tension_min for i in st + sag + sag]] / F
        hi = np.r_[[robot.cables[i].tension_max for i in st + sag + sag]] / F
        g = ca.vertcat(res, balance / F, (ends - s) / F, (ends + s) / F, slope / F)
        f = -alpha * z[-1] + (1 - alpha) * ca.sumsqr(ca.vertcat(t[st] / F if st else ca.SX(0, 1),
                                                                 Tb / F))
        solver = ca.nlpsol("sagging", "ipopt", {"x": z, "p": ca.vertcat(pose, x, alpha),
                                                "f": f, "g": g}, IPOPT_OPTIONS)
        ne = 2 * k + 6
        bounds = {
            "lbg": np.r_[np.zeros(ne), lo, np.full(lo.size, -np.inf), np.full(k, -np.inf)],
            "ubg": np.r_[np.zeros(ne), np.full(hi.size, np.inf), hi, np.zeros(k)],
            "lbx": np.r_[[1e-9 if i in sag else -np.inf for i in range(nc)],
                         np.full(k, -np.inf), np.full(k, 1e-6), -np.inf],
            "ubx": np.full(nc + 2 * k + 1, np.inf),
        }
        gfun = ca.Function("sag_residual", [z, pose, x],
                           [ca.vertcat(res, balance)])  # [m], then [N, N m]
        return solver, bounds, F, gfun

    return cache.cached(("statics.sagging", robot.fingerprint), build)


def solve_sagging(robot: Robot | str, pose: Pose | None = None, *, lE: Any = None,
                  lB0: Any = None, tol: float = DEFAULT_TOL, strict: bool = False
                  ) -> SaggingEquilibrium:
    r"""The whole robot's equilibrium at one pose with its catenary cables sagging.

    Parameters
    ----------
    robot
        The robot, a model file path or a built-in example name; cables with ``model =
        "catenary"`` sag (``mass_per_length`` [kg/m], EA), the others are straight.
    pose
        EE1's pose (default: the model's).
    lE, lB0
        The compliant actuators' targets, as in :func:`~cdpr.statics.equilibrium.solve_robot`.
    tol
        Admissibility tolerance [N] on the margin.
    strict
        Raise instead of returning an infeasible answer.

    Returns
    -------
    SaggingEquilibrium
        Tensions at both ends, unstretched lengths, feasibility with a reason.

    Raises
    ------
    InvalidInputError
        Bad pose, targets or ``tol`` (as :func:`solve_robot`); a catenary cable with a pulley;
        a motion pattern other than 3R3T.
    SingularGeometryError
        A vertical catenary cable (no horizontal direction).
    UnreachableError, ConvergenceError, InfeasibleTensionError
        As :func:`solve_robot` with ``strict``; ``InfeasibleTensionError`` also when no sagging
        distribution is admissible.
    """
    from cdpr.io.examples import load_model

    robot = load_model(robot)
    pose = robot.pose if pose is None else pose
    if not isinstance(pose, Pose):
        raise InvalidInputError("pose", pose, "a cdpr.Pose (or None for the model's pose)")
    if not robot.cables:
        raise InvalidInputError("robot", robot.name, "a robot with ordinary cables (their"
                                " tensions are distributed; this one has none)")
    tab = sag_table(robot)
    base = solve_robot(straight_robot(robot), pose, lE=lE, lB0=lB0, tol=tol, solver="quadprog")
    reasons = [r for r in base.reason.split("; ") if r.startswith("actuator")]
    x = np.concatenate([state_vector(st) for st in base.actuators]) if base.actuators else []
    if not np.all(np.isfinite(x)):
        return _answer(robot, base, None, tab, reasons or ["no finite actuator state"], strict)
    z0 = _start(robot, pose, base, tab)
    solver, bounds, F, _ = _problem(robot)
    p = np.r_[pose.as_vector(), x]
    ans = solver(x0=z0, p=np.r_[p, 1.0], **bounds)
    margin = float(ans["x"][-1]) * F
    if margin >= -tol:
        ubx = bounds["ubx"].copy()
        lbx = bounds["lbx"].copy()
        lbx[-1] = ubx[-1] = 0.0
        z1 = np.asarray(ans["x"]).ravel()
        z1[-1] = 0.0
        dist = solver(x0=z1, p=np.r_[p, 0.0], lbx=lbx, ubx=ubx, lbg=bounds["lbg"],
                      ubg=bounds["ubg"])
        if solver.stats()["success"]:
            ans = dist
    else:
        reasons.append(f"tension distribution: no admissible sagging distribution (capacity"
                       f" margin {margin:.6g} N)")
    if not solver.stats()["success"] and margin >= -tol:
        reasons.append(f"tension distribution: IPOPT: {solver.stats()['return_status']}")
    return _answer(robot, base, (np.asarray(ans["x"]).ravel(), margin, F, p), tab, reasons,
                   strict)


def _start(robot: Robot, pose: Pose, base: RobotEquilibrium, tab: Any) -> np.ndarray:
    """The scaled start: the straight tensions, each catenary at its straight tension at b."""
    nc, k = len(robot.cables), tab.k
    t = np.asarray(base.tensions, float)[:nc]
    lo = np.array([c.tension_min for c in robot.cables])
    hi = np.array([c.tension_max for c in robot.cables])
    if not np.all(np.isfinite(t)):  # no straight distribution: a least-squares compromise
        W, w = np.asarray(base.W)[:, :nc], np.asarray(base.w) + np.asarray(base.W)[:, nc:] @ \
            np.asarray(base.tensions)[nc:]
        t = -np.linalg.lstsq(W, w, rcond=None)[0] if np.all(np.isfinite(w)) else (lo + hi) / 2
    t = np.clip(t, np.maximum(lo, 1e-3 * hi), hi)
    F = float(hi.max())
    z = np.r_[t / F, np.zeros(2 * k), 0.0]
    if k:
        b = pose.position + np.array([pose.rotation @ robot.cables[i].attachment
                                      for i in tab.sagging])
        a = np.array([robot.cables[i].anchor for i in tab.sagging])
        spans = np.linalg.norm((b - a) - ((b - a) @ tab.up)[:, None] * tab.up, axis=1)
        if np.any(spans <= 1e-9 * np.linalg.norm(b - a, axis=1)):
            j = int(np.argmin(spans))
            raise SingularGeometryError(f"cable {robot.cables[tab.sagging[j]].name!r} is vertical"
                                        " at this pose: a catenary has no horizontal direction")
        d = b - a
        rise = d @ tab.up
        T = t[tab.sagging]
        y0 = shape_start(spans, rise, T, tab.EA, tab.weight)
        y, err = shape_steps(START_STEPS).map(k)(a.T, b.T, T, tab.EA, tab.weight, tab.up, y0.T)
        y, ok = np.asarray(y).T, np.asarray(err).ravel() <= 1e-10
        y = np.where(ok[:, None], y, y0)  # unconverged: the straight cable (IPOPT takes it on)
        z[tab.sagging] = y[:, 1] / F
        z[nc:nc + k] = y[:, 2] / F
        z[nc + k:nc + 2 * k] = y[:, 0]
    return z


def _answer(robot: Robot, base: RobotEquilibrium, sol: Any, tab: Any, reasons: list[str],
            strict: bool) -> SaggingEquilibrium:
    nc, k = len(robot.cables), tab.k
    nan = np.full(nc, np.nan)
    Ta, Tb, H, V, L0 = nan.copy(), nan.copy(), nan.copy(), nan.copy(), nan.copy()
    margin, residual = float("nan"), float("nan")
    if sol is not None:
        z, margin, F, p = sol
        t = z[:nc] * F
        st, sg = tab.straight, tab.sagging
        lengths = np.array([c.length for c in base.cables[:nc]])
        u = np.asarray(base.W)[:3, :nc]  # the straight columns' unit directions (b towards a)
        Ta[st] = Tb[st] = t[st]
        H[st] = t[st] * np.linalg.norm(u[:, st] - np.outer(tab.up, tab.up @ u[:, st]), axis=0)
        V[st] = -t[st] * (tab.up @ u[:, st])
        L0[st] = unstretched_length_straight(lengths[st], t[st],
                                             np.array([robot.cables[i].EA for i in st]))
        H[sg], V[sg], L0[sg] = t[sg], z[nc:nc + k] * F, z[nc + k:nc + 2 * k]
        Tb[sg] = np.hypot(H[sg], V[sg])
        Ta[sg] = np.hypot(H[sg], V[sg] - tab.weight * L0[sg])
        residual = _residual(robot, p, z)
    out = SaggingEquilibrium(base.pose, tuple(c.name for c in robot.cables),
                             np.isin(np.arange(nc), tab.sagging), Ta, Tb, H, V, L0,
                             not reasons, "; ".join(reasons), margin, residual, base)
    for arr in (out.sagging, Ta, Tb, H, V, L0):
        arr.setflags(write=False)
    return out.require() if strict else out


def _residual(robot: Robot, p: np.ndarray, z: np.ndarray) -> float:
    """Largest residual of Irvine's equations [m] and EE1's balance [N, N m] at the answer."""
    gfun = _problem(robot)[3]
    return float(np.abs(np.asarray(gfun(z, p[:12], p[12:]))).max())
