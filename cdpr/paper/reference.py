"""The paper's own resolution scheme for the compliant actuator, kept as a baseline (Sections 4-6).

Per sample the paper does a *geometric resolution* (Section 5, eqs. 9-29: node C on the circle
where the spheres (B, lB) and (A, lA) meet, EE2's point D where the rod crosses the plane of the
three forces, the angle theta fixed by ``|CD| = lD``) and a *wrench resolution* (Section 6,
eqs. 30-39: tA from the sensor, tB and tD from the force triangle at the massless node C). The
tensions give the cable elongations (eqs. 4, 32) used for the next sample (``method="paper"``)
or, here, also iterated to a fixed point per sample (``method="fixed-point"``).

This module is the *reference* implementation: every sample finds every root of eq. 28 (a
1440-point scan, ``brentq``, ``minimize_scalar`` near tangents) and solves the force triangle by
``lstsq`` on every root. It gives the paper's diagnostics (:func:`paper_scheme_report`) and is
the test oracle of the fast path (:mod:`cdpr.paper.fast`) that
:func:`cdpr.paper.scheme.paper_scheme` runs. The geometry is :mod:`cdpr.paper.geometry` (with
the conventions and readings of the paper it concerns: the rod's direction, eq. 23, the frame
{C}), the force triangle and EE2's wrench :mod:`cdpr.paper.wrench`.

Conventions and readings of the paper (each also noted at its equation below)
-----------------------------------------------------------------------------
- Node C is massless (Hypothesis 2). An actuator with ``mass_C > 0`` is solved as if massless and
  a :class:`UserWarning` says so: this is the paper's model, not the toolkit's.
"""

from __future__ import annotations

import logging
import time
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from cdpr import cache
from cdpr.actuator.core import ActuatorCore
from cdpr.actuator.results import EquilibriumResult
from cdpr.errors import InvalidInputError, UnknownMethodError, UnreachableError
from cdpr.paper.geometry import (
    geometric_resolution,
)
from cdpr.paper.wrench import WrenchSolution, unit, wrench_resolution
from cdpr.pose import Pose
from cdpr.robot import Robot

__all__ = ["METHODS", "PaperSchemeReport", "paper_scheme_report", "reference_paper_scheme"]

logger = logging.getLogger(__name__)

#: Scheme names accepted by ``method=``.
METHODS = ("paper", "fixed-point")
FORCE_TOL = 1e-8  # [N] largest force-balance residual at C counted as converged


# --------------------------------------------------------------------------------------------
# The scheme (Section 4, last paragraphs; Figure 5)
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class PaperSchemeReport:
    """A run of the paper's scheme: the typed result plus the paper's own diagnostics.

    Besides ``result``, every field has one entry per sample (NaN / -1 where flagged).
    ``elastic_residual`` is ``max(|lB - lB0 (1 + tB/EA_B)|, |lD - lD0 (1 + tD/EA_D)|)`` [m], the
    distance of the returned lengths from the elastic laws (eqs. 4, 32) with the returned
    tensions: the lag of the one-iteration scheme, below ``tol`` for a converged fixed point.
    """

    result: EquilibriumResult  #: the typed result (mode "estimate")
    reasons: tuple[str, ...]  #: why each sample is flagged ("" for a good one)
    theta: np.ndarray  #: selected angle of C on its circle (eqs. 16-17) [rad]
    n_roots: np.ndarray  #: roots of eq. 28 at the last iteration (-1: no geometry)
    tension_C_rod: np.ndarray  #: tC = G_L / cos(CD, ED) (eqs. 35-39) [N]
    rod_check: np.ndarray  #: tC - tD: rod balance (eq. 39) against the triangle (eq. 30) [N]
    triangle_residual: np.ndarray  #: out-of-plane residual of the triangle (eq. 30) [N]
    elastic_residual: np.ndarray  #: lag from the elastic laws [m], see above
    wrench_EE2: np.ndarray  #: EE2 on EE1 (eq. 36): force [N], moment about O' [N m], (N, 6)


@dataclass(frozen=True)
class Setup:
    act: Any
    B: np.ndarray
    A: np.ndarray
    E: np.ndarray
    V: np.ndarray
    origin: np.ndarray
    G: np.ndarray
    pose: np.ndarray  #: EE1's pose as the model's 12-vector (Pose.as_vector)


@dataclass(frozen=True)
class State:
    l_B: float
    l_D: float
    theta: float
    n_roots: int
    C: np.ndarray
    D: np.ndarray
    lE: float
    wrench: WrenchSolution


def iterate(s: Setup, lB0: float, lA: float, tA: float, t: tuple[float, float]) -> State:
    """One geometric + one wrench iteration (Figure 5) from the tension estimate ``t``."""
    l_B = lB0 * (1.0 + t[0] / s.act.EA_B)  # eqs. 4, 32: cable as a linear spring, k = EA / L
    l_D = s.act.lD0 * (1.0 + t[1] / s.act.EA_D)
    geo = geometric_resolution(s.B, s.A, s.E, s.V, l_B, lA, l_D, tension_A=tA, weight_EE2=s.G)
    if geo.selected < 0:
        raise UnreachableError(geo.reason, limit="geometry")
    k = geo.selected
    w = wrench_resolution(s.B, s.A, geo.C[k], geo.D[k], s.V, tA, s.G, s.origin)
    return State(l_B, l_D, float(geo.roots[k]), len(geo.roots), geo.C[k], geo.D[k],
                  float(geo.lE[k]), w)


def solve_sample(
    s: Setup, lB0: float, lA: float, t0: tuple[float, float], method: str, tol: float,
    max_iter: int,
) -> tuple[State | None, str, int]:
    tA = float(s.act.tension_A(lA))  # eq. 4 + the encoder's constant pull
    if not tA > 0.0:
        return None, f"sensor tension tA = {tA:.4g} N <= 0 (lA = {lA:.6g} m)", 0
    t, change = t0, np.inf
    for it in range(1, (1 if method == "paper" else max_iter) + 1):
        try:
            st = iterate(s, lB0, lA, tA, t)
        except UnreachableError as err:
            return None, f"iteration {it}: {err}", it
        new = (st.wrench.tension_B, st.wrench.tension_D)
        change = max(abs(lB0 * (new[0] - t[0]) / s.act.EA_B),
                     abs(s.act.lD0 * (new[1] - t[1]) / s.act.EA_D))
        t = new
        if method == "paper" or change < tol:
            return st, "", it
        if not np.isfinite(change):
            break
    return None, f"no fixed point after {it} iterations (last length change {change:.3g} m)", it


def check_inputs(
    robot: Any, lB0: Any, lA: Any, pose: Any, method: Any, pretension: Any, tol: Any,
    max_iter: Any,
) -> tuple[np.ndarray, np.ndarray, bool]:
    if not isinstance(robot, Robot):
        raise InvalidInputError("robot", robot, "a cdpr.Robot")
    if not isinstance(method, str) or method not in METHODS:
        raise UnknownMethodError("method", method, f"one of {list(METHODS)}")
    if pose is not None and not isinstance(pose, Pose):
        raise InvalidInputError("pose", pose, "a cdpr.Pose or None (the robot's nominal pose)")
    arrays = []
    for name, value, low in (("lB0", lB0, "> 0"), ("lA", lA, ">= 0")):
        expected = f"a finite number or 1-d array of finite numbers {low} [m]"
        try:
            a = np.array(value, dtype=float)
        except (TypeError, ValueError):
            raise InvalidInputError(name, value, expected) from None
        if a.ndim > 1 or a.size == 0 or not np.all(np.isfinite(a)):
            raise InvalidInputError(name, value, expected)
        if np.any(a <= 0.0) if name == "lB0" else np.any(a < 0.0):
            raise InvalidInputError(name, value, expected)
        arrays.append(a)
    a_B, a_A = arrays
    if a_B.shape != a_A.shape:
        raise InvalidInputError("lA", lA, f"the same shape as lB0, {a_B.shape}")
    if pretension is not None:
        try:
            p = np.array(pretension, dtype=float)
        except (TypeError, ValueError):
            p = np.array([np.nan])
        if p.shape != (2,) or not np.all(np.isfinite(p) & (p >= 0.0)):
            raise InvalidInputError("pretension", pretension, "None or (tB, tD) >= 0 [N]")
    if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not 0.0 < tol < np.inf:
        raise InvalidInputError("tol", tol, "a finite number > 0 [m]")
    if isinstance(max_iter, bool) or not isinstance(max_iter, (int, np.integer)) or max_iter < 1:
        raise InvalidInputError("max_iter", max_iter, "an integer >= 1")
    return np.atleast_1d(a_B), np.atleast_1d(a_A), a_B.ndim == 0


def make_setup(robot: Robot, pose: Pose | None, actuator: str | int | None) -> Setup:
    """The scheme's constant data at one pose; warns when the actuator's node has a mass."""
    act = robot.actuator(actuator)
    pose = robot.pose if pose is None else pose
    if act.mass_C > 0.0:
        warnings.warn(
            f"actuator {act.name!r} has mass_C = {act.mass_C:g} kg: the paper's scheme neglects"
            " it (Hypothesis 2)", UserWarning, stacklevel=4,
        )
    return Setup(act, act.B, pose.to_frame(act.A), pose.to_frame(act.E),
                 pose.rotation @ act.rod_axis, pose.position, act.mass_EE2 * robot.gravity,
                 pose.as_vector())


def judge_of(robot: Robot, actuator: str | int | None, judge: ActuatorCore | None
             ) -> ActuatorCore:
    """The core whose judge checks the scheme's answers: ``judge``, else the default tolerances'.

    The default (:class:`~cdpr.actuator.core.ActuatorCore` with its default ``tol``,
    ``sensor_sigma``, ``n_sigma``) is built once per robot content and actuator
    (:mod:`cdpr.cache`).
    """
    if judge is not None:
        return judge
    name = robot.actuator(actuator).name
    return cache.cached(("paper.judge", robot.fingerprint, name),
                        lambda: ActuatorCore(robot, name))


def judged(core: ActuatorCore, s: Setup, l_B0: np.ndarray, l_A: np.ndarray, X: np.ndarray,
           done: np.ndarray, iters: np.ndarray, method: str, elapsed: float
           ) -> EquilibriumResult:
    """The scheme's answers judged as every estimate is (:func:`cdpr.actuator.judge.judge_function`).

    ``X`` (N, 6) holds ``[C, lE, tB, tD]`` per sample (NaN where the scheme gave none) and
    ``done`` whether it gave one. The judge reports the lag of the one-iteration scheme as the
    residual of the estimation's equations (``converged`` needs it within the core's ``tol``,
    as for Newton) and the reading's distance to the nearest consistent one (``rod_balance``).
    """
    P = np.column_stack([np.tile(s.pose, (len(l_B0), 1)), l_A, l_B0])
    return core.assemble("estimate", X, P, done, iters, method=method, time_s=elapsed)


def restart_tensions(s: Setup, lA: float, pretension: tuple[float, float] | None
                     ) -> tuple[float, float]:
    """Tension estimate (tB, tD) [N] for the first sample and for a sample after a flagged one."""
    if pretension is not None:
        return (float(pretension[0]), float(pretension[1]))
    # Default estimate: tD = m2 |g| (C-D along the rod), tB = tA + tD (the largest tB the
    # force triangle allows, all branches aligned): overestimates lB, so the spheres meet.
    tD0 = float(np.linalg.norm(s.G))
    return (float(s.act.tension_A(lA)) + tD0, tD0)


def paper_scheme_report(
    robot: Robot, lB0: Any, lA: Any, *, pose: Pose | None = None,
    actuator: str | int | None = None, method: str = "paper",
    pretension: tuple[float, float] | None = None, tol: float = 1e-12, max_iter: int = 200,
    judge: ActuatorCore | None = None,
) -> PaperSchemeReport:
    """Run the paper's scheme (reference implementation) with the paper's diagnostics.

    Same parameters as :func:`cdpr.paper.scheme.paper_scheme`. Every sample finds *every* root
    of eq. 28 (:func:`~cdpr.paper.geometry.candidate_roots`) and applies the selection rules;
    this is the test oracle of the fast path (:mod:`cdpr.paper.fast`), which returns the same
    ``report.result``.

    Returns
    -------
    PaperSchemeReport

    """
    l_B0, l_A, scalar = check_inputs(robot, lB0, lA, pose, method, pretension, tol, max_iter)
    s = make_setup(robot, pose, actuator)
    start = time.perf_counter()
    rows: list[tuple[State | None, str, int]] = []
    t: tuple[float, float] | None = None
    for lB0_k, lA_k in zip(l_B0, l_A, strict=True):
        t0 = restart_tensions(s, float(lA_k), pretension) if t is None else t
        st, why, it = solve_sample(s, float(lB0_k), float(lA_k), t0, method, tol, max_iter)
        rows.append((st, why, it))
        # Section 4: the tensions of sample k feed sample k + 1; after a flagged sample the
        # next one starts again from the pre-tension (the failed estimate is not carried on).
        t = None if st is None else (st.wrench.tension_B, st.wrench.tension_D)
    report = assemble(s, l_B0, l_A, rows, method, time.perf_counter() - start,
                      judge_of(robot, actuator, judge))
    bad = [i for i, r in enumerate(report.reasons) if r]
    if bad:
        logger.warning("paper scheme: %d of %d samples flagged, first %d: %s",
                       len(bad), len(rows), bad[0], report.reasons[bad[0]])
    return squeeze(report) if scalar else report


def reference_paper_scheme(
    robot: Robot, lB0: Any, lA: Any, *, pose: Pose | None = None,
    actuator: str | int | None = None, method: str = "paper",
    pretension: tuple[float, float] | None = None, tol: float = 1e-12, max_iter: int = 200,
    judge: ActuatorCore | None = None,
) -> EquilibriumResult:
    """The paper's scheme by the reference implementation (every root of eq. 28 per sample).

    Parameters, result and errors as :func:`cdpr.paper.scheme.paper_scheme`; returns
    ``paper_scheme_report(...).result``. Kept as the oracle of :mod:`cdpr.paper.fast`.

    Returns
    -------
    EquilibriumResult

    """
    return paper_scheme_report(
        robot, lB0, lA, pose=pose, actuator=actuator, method=method, pretension=pretension,
        tol=tol, max_iter=max_iter, judge=judge,
    ).result


def assemble(
    s: Setup, l_B0: np.ndarray, l_A: np.ndarray, rows: list, method: str, elapsed: float,
    core: ActuatorCore,
) -> PaperSchemeReport:
    n, nan3 = len(rows), np.full(3, np.nan)
    col = {k: np.full(n, np.nan) for k in ("lE", "lB", "lD", "tB", "tD", "theta", "tC", "check",
                                           "tri", "rod", "res", "elastic")}
    C, D, W = np.full((n, 3), np.nan), np.full((n, 3), np.nan), np.full((n, 6), np.nan)
    n_roots, iters = np.full(n, -1), np.zeros(n, dtype=int)
    reasons = []
    tA = np.asarray(s.act.tension_A(l_A), dtype=float)
    for i, (st, why, it) in enumerate(rows):
        iters[i] = it
        if st is not None:
            w = st.wrench
            u = [unit(p - st.C) for p in (s.B, st.D, s.A)]
            force = w.tension_B * u[0] + w.tension_D * u[1] + tA[i] * u[2]  # eq. 30
            elastic = max(abs(st.l_B - l_B0[i] * (1 + w.tension_B / s.act.EA_B)),
                          abs(st.l_D - s.act.lD0 * (1 + w.tension_D / s.act.EA_D)))
            vals = (st.lE, st.l_B, st.l_D, w.tension_B, w.tension_D, st.theta, w.tension_C_rod,
                    w.rod_check, w.triangle_residual, w.rod_residual,
                    float(np.abs(force).max()), elastic)
            for k, v in zip(col, vals, strict=True):
                col[k][i] = v
            C[i], D[i], W[i], n_roots[i] = st.C, st.D, w.wrench_EE2, st.n_roots
            if not col["res"][i] <= FORCE_TOL:
                why = f"force residual at C {col['res'][i]:.3g} N > {FORCE_TOL:g} N"
        if why:
            for k in col:
                col[k][i] = np.nan
            C[i], D[i], W[i] = nan3, nan3, np.full(6, np.nan)
        reasons.append(why)
    conv = np.array([not r for r in reasons])
    X = np.column_stack([C, col["lE"], col["tB"], col["tD"]])
    result = judged(core, s, l_B0, l_A, X, conv, iters, method, elapsed)
    return PaperSchemeReport(result, tuple(reasons), col["theta"], n_roots, col["tC"],
                             col["check"], col["tri"], col["elastic"], W)


def squeeze_result(r: EquilibriumResult) -> EquilibriumResult:
    """One sample: scalars as 0-d arrays, points as (3,) (the results convention)."""
    kw = {}
    for name in r.__dataclass_fields__:
        v = getattr(r, name)
        kw[name] = v[0] if isinstance(v, np.ndarray) and v.ndim >= 1 and len(v) == 1 else v
    return EquilibriumResult(**kw)


def squeeze(report: PaperSchemeReport) -> PaperSchemeReport:
    """One sample: scalars as 0-d arrays, points as (3,) (the results convention)."""
    sq = squeeze_result(report.result)
    return PaperSchemeReport(sq, report.reasons, *(x[0] for x in (
        report.theta, report.n_roots, report.tension_C_rod, report.rod_check,
        report.triangle_residual, report.elastic_residual, report.wrench_EE2)))
