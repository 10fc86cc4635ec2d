"""The paper's own resolution scheme for the compliant actuator, kept as a baseline (Sections 4-6).

Per sample the paper does a *geometric resolution* (Section 5, eqs. 9-29: node C on the circle
where the spheres (B, lB) and (A, lA) meet, EE2's point D where the rod crosses the plane of the
three forces, the angle theta fixed by ``|CD| = lD``) and a *wrench resolution* (Section 6,
eqs. 30-39: tA from the sensor, tB and tD from the force triangle at the massless node C). The
tensions give the cable elongations (eqs. 4, 32) used for the next sample (``method="paper"``)
or, here, also iterated to a fixed point per sample (``method="fixed-point"``).

Conventions and readings of the paper (each also noted at its equation below)
-----------------------------------------------------------------------------
- Rod: ``D = E + lE V`` with ``V`` the unit rod direction in {F} from E towards D
  (``R @ rod_axis``). The paper's eq. 24 writes ``D = E - lE V`` with its V pointing up.
- eq. 23 ``D . n = 0`` only holds for a plane through the origin of {F}: it is read
  ``(D - C*) . n = 0`` (C* lies in the plane), so eq. 26 becomes
  ``lE = (C* - E) . n / (V . n)``.
- Frame {C} (eqs. 15-19): ``x_C = (A - B)/|A - B|``, ``y_C = z_F x x_C`` normalised (horizontal),
  ``z_C = x_C x y_C``, which has a non-negative z component: "C below the horizontal plane through
  C*" is ``sin(theta) < 0``. The paper fixes the axes only by a lost figure.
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
from scipy.optimize import brentq, minimize_scalar

from .errors import InvalidInputError, UnknownMethodError, UnreachableError
from .results import EquilibriumResult, validity_flags
from .robot import Pose, Robot

__all__ = [
    "METHODS", "CircleOfC", "GeometricSolution", "PaperSchemeReport", "WrenchSolution",
    "candidate_roots", "circle_of_C", "geometric_resolution", "paper_scheme",
    "paper_scheme_report", "wrench_resolution",
]

logger = logging.getLogger(__name__)

#: Scheme names accepted by ``method=``.
METHODS = ("paper", "fixed-point")
_FORCE_TOL = 1e-8  # [N] largest force-balance residual at C counted as converged
_N_SCAN = 1440  # theta samples on [0, 2 pi) to bracket the roots of eq. 28 (0.25 deg)
_Z_F = np.array([0.0, 0.0, 1.0])


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


@dataclass(frozen=True)
class CircleOfC:
    """The circle of C (eqs. 9-19): centre ``C_star`` [m], radius ``h`` [m], axes of {C} in {F}."""

    C_star: np.ndarray
    h: float
    x_C: np.ndarray
    y_C: np.ndarray
    z_C: np.ndarray

    def point(self, theta: Any) -> np.ndarray:
        """C(theta) in {F} [m] (eqs. 15-18), (3,) or (K, 3)."""
        th = np.asarray(theta, dtype=float)[..., None]
        return self.C_star + self.h * (np.cos(th) * self.y_C + np.sin(th) * self.z_C)

    def normal(self, theta: Any) -> np.ndarray:
        """Return the unit normal of the plane Pi(theta) through B, A, C in {F} (eqs. 21-22)."""
        th = np.asarray(theta, dtype=float)[..., None]
        return np.sin(th) * self.y_C - np.cos(th) * self.z_C  # n_C = [0, sin, -cos] (eq. 21)


def circle_of_C(B: Any, A: Any, l_B: float, l_A: float) -> CircleOfC:
    """Circle where the spheres (B, lB) and (A, lA) meet (paper eqs. 9-19).

    Parameters
    ----------
    B, A
        Winch exit B and spring attachment A in {F} [m].
    l_B, l_A
        Stretched winch cable length ``|BC|`` and sensor branch length ``|CA|`` [m].

    Returns
    -------
    CircleOfC

    Raises
    ------
    UnreachableError
        ``limit="geometry"`` if the spheres do not meet (``h^2 <= 0``, eq. 14), or if B-A is
        vertical (the horizontal axis y_C of {C} is undefined).

    """
    B, A = np.asarray(B, dtype=float), np.asarray(A, dtype=float)
    d_BA = float(np.linalg.norm(A - B))
    x_C = (A - B) / d_BA
    d_BC = (d_BA**2 - l_A**2 + l_B**2) / (2.0 * d_BA)  # eq. 10: |B C*|
    h2 = l_B**2 - d_BC**2  # eq. 14 squared: h = lB sqrt(1 - (|BC*|/lB)^2)
    if not h2 > 0.0:
        raise UnreachableError(
            f"the spheres (B, lB = {l_B:.6g} m) and (A, lA = {l_A:.6g} m) do not meet"
            f" (|BA| = {d_BA:.6g} m, h^2 = {h2:.3g} m^2, eq. 14)", limit="geometry", value=h2)
    y = np.cross(_Z_F, x_C)  # y_C: perpendicular to x_C and to z_F (Section 5)
    if np.linalg.norm(y) < 1e-12:
        raise UnreachableError("B-A is vertical: the axis y_C of {C} is undefined", "geometry")
    y_C = y / np.linalg.norm(y)
    z_C = np.cross(x_C, y_C)  # points upwards: C below C* <=> sin(theta) < 0
    return CircleOfC(B + x_C * d_BC, float(np.sqrt(h2)), x_C, y_C, z_C)  # eq. 9


def _rod_position(circle: CircleOfC, theta: Any, E: np.ndarray, V: np.ndarray) -> np.ndarray:
    n = circle.normal(theta)
    # eqs. 23-26 read relative to C* (a point of Pi): (E + lE V - C*) . n = 0
    with np.errstate(divide="ignore", invalid="ignore"):
        return ((circle.C_star - E) @ n.T) / (n @ V)


def _closure(circle: CircleOfC, theta: Any, E: np.ndarray, V: np.ndarray, l_D: float) -> Any:
    """Eq. 28 as ``|D(theta) - C(theta)| - lD`` [m]; +inf where the rod is parallel to Pi."""
    lE = _rod_position(circle, theta, E, V)
    D = E + np.asarray(lE)[..., None] * V  # eq. 27
    f = np.linalg.norm(D - circle.point(theta), axis=-1) - l_D
    return np.where(np.isfinite(f), f, np.inf)


def candidate_roots(
    circle: CircleOfC, E: Any, V: Any, l_D: float, *, n_scan: int = _N_SCAN
) -> np.ndarray:
    """All angles theta in [0, 2 pi) solving eq. 28, ``|D(theta) - C(theta)| = lD``.

    Samples eq. 28 at ``n_scan`` angles, brackets every sign change and refines it with
    :func:`scipy.optimize.brentq`; a local extremum of the samples close to zero is also searched
    for a pair of roots the sampling skipped (near-tangent rod).

    Parameters
    ----------
    circle
        The circle of C (:func:`circle_of_C`).
    E, V, l_D
        Rod top E [m] and unit rod direction V (E towards D) in {F}; length ``|CD|`` [m].
    n_scan
        Number of samples on [0, 2 pi).

    Returns
    -------
    numpy.ndarray
        Sorted roots [rad], at most four (the rod line meets the torus of D at most four times).

    """
    E, V = np.asarray(E, dtype=float), np.asarray(V, dtype=float)

    def f(t: float) -> float:
        return float(_closure(circle, t, E, V, l_D))

    th = np.linspace(0.0, 2.0 * np.pi, n_scan + 1)
    fs = _closure(circle, th, E, V, l_D)
    brackets = [(th[i], th[i + 1]) for i in np.flatnonzero(np.sign(fs[:-1]) * np.sign(fs[1:]) < 0)]
    roots = [th[i] for i in np.flatnonzero(fs[:-1] == 0.0)]
    lo, mid, hi = fs[:-2], fs[1:-1], fs[2:]
    sg = np.sign(mid)
    with np.errstate(invalid="ignore"):  # +inf samples near the poles never qualify
        near = (
            (sg * lo > 0) & (sg * hi > 0) & np.isfinite(lo + hi)
            & (sg * mid <= np.minimum(sg * lo, sg * hi))
            & (np.abs(mid) <= np.maximum(np.abs(lo - mid), np.abs(hi - mid)))
        )
    for i in np.flatnonzero(near) + 1:  # an extremum close to zero may hide two roots
        s = float(sg[i - 1])
        opt = minimize_scalar(
            lambda t, s=s: s * f(t), bounds=(th[i - 1], th[i + 1]), method="bounded",
            options={"xatol": 1e-13},
        )
        if opt.fun < 0.0:
            brackets += [(th[i - 1], opt.x), (opt.x, th[i + 1])]
        elif opt.fun == 0.0:
            roots.append(opt.x)
    for a, b in brackets:
        roots.append(brentq(f, a, b, xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200))
    return np.sort(np.mod(np.array(roots, dtype=float), 2.0 * np.pi))


@dataclass(frozen=True)
class WrenchSolution:
    """Wrench resolution at one state (Section 6); SI units."""

    tension_B: float  #: tension of B-C from the force triangle at C (eq. 30) [N]
    tension_D: float  #: tension of C-D from the force triangle at C (eq. 30) [N]
    triangle_residual: float  #: force balance at C left by the least squares (out of Pi) [N]
    tension_C_rod: float  #: tC = G_L / cos(CD, ED), EE2's balance along the rod (eq. 39) [N]
    rod_check: float  #: tension_C_rod - tension_D: the paper's rod-balance misfit [N]
    rod_residual: float  #: (tD u_DC + m2 g) . V: EE2's balance along the rod with tD [N]
    wrench_EE2: np.ndarray  #: EE2 on EE1 (eq. 36): force [N], moment about O' [N m], (6,)


def wrench_resolution(
    B: Any, A: Any, C: Any, D: Any, V: Any, tension_A: float, weight_EE2: Any, origin: Any
) -> WrenchSolution:
    r"""Tensions from the force triangle at C and EE2's wrench on EE1 (eqs. 30-39).

    .. math:: t_B \hat{u}_{CB} + t_D \hat{u}_{CD} + t_A \hat{u}_{CA} = 0 \quad (eq.\ 30)

    solved for ``tB, tD`` by least squares on its three components (the three forces are coplanar
    for a massless C, Hypothesis 2, so the residual is the out-of-plane part).

    Parameters
    ----------
    B, A, C, D, V
        Points in {F} [m]; unit rod direction V in {F} (E towards D).
    tension_A, weight_EE2
        Sensor branch tension tA [N] (eq. 4 + encoder pull); EE2's weight ``m2 g`` in {F} [N].
    origin
        O' in {F} [m], the point the moment of eq. 36 is taken about.

    Returns
    -------
    WrenchSolution

    """
    B, A, C, D, V, G, O_ = (np.asarray(x, dtype=float) for x in (B, A, C, D, V, weight_EE2, origin))
    u_CB, u_CD, u_CA = _unit(B - C), _unit(D - C), _unit(A - C)
    M = np.column_stack([u_CB, u_CD])
    t, *_ = np.linalg.lstsq(M, -tension_A * u_CA, rcond=None)  # eq. 30
    tB, tD = float(t[0]), float(t[1])
    tri = float(np.linalg.norm(M @ t + tension_A * u_CA))
    G_L = float(G @ V)  # eq. 37: weight along the rod (E towards D)
    cos_CD_ED = float(u_CD @ V)  # eq. 39: cos(CD, ED), ED along V
    tC = G_L / cos_CD_ED if cos_CD_ED != 0.0 else np.inf  # eqs. 35, 39
    F = G + tD * (-u_CD)  # weight + cable pull on EE2
    F_T = F - (F @ V) * V  # eqs. 36-38: the frictionless rod only takes the perpendicular part
    wrench = np.concatenate([F_T, np.cross(D - O_, F_T)])  # eq. 36, moment about O'
    return WrenchSolution(tB, tD, tri, float(tC), float(tC - tD), float(F @ V), wrench)


@dataclass(frozen=True)
class GeometricSolution:
    """Geometric resolution (Section 5) with the paper's root selection; per root (K <= 4)."""

    circle: CircleOfC  #: the circle of C (eqs. 9-19)
    roots: np.ndarray  #: every root theta of eq. 28 [rad], (K,)
    C: np.ndarray  #: node C per root [m], (K, 3)
    D: np.ndarray  #: EE2's point D per root [m], (K, 3)
    lE: np.ndarray  #: position of D along V from E per root [m], (K,)
    rules: dict[str, np.ndarray]  #: below_C_star, outer_torus, eq_6, eq_29 (and taut), (K,) bool
    tensions: np.ndarray  #: triangle tensions (tB, tD) [N], (K, 2), NaN without tA
    selected: int  #: index of the selected root, -1 if none passes
    reason: str  #: why no root was selected ("" when one was)


def _select(rules: dict[str, np.ndarray], rod_check: np.ndarray) -> tuple[int, str]:
    ok = np.logical_and.reduce(list(rules.values())) if rules else np.zeros(0, bool)
    if not ok.any():
        failed = {k: int((~v).sum()) for k, v in rules.items()}
        return -1, f"no root of eq. 28 passes the selection rules ({len(ok)} roots; fails {failed})"
    idx = np.flatnonzero(ok)
    # Tie-break (the paper claims uniqueness): the smallest rod-balance misfit |tC - tD| (eq. 39).
    return int(idx[np.argmin(np.abs(rod_check[idx]))]), ""


def geometric_resolution(
    B: Any, A: Any, E: Any, V: Any, l_B: float, l_A: float, l_D: float, *,
    tension_A: float | None = None, weight_EE2: Any = (0.0, 0.0, 0.0), n_scan: int = _N_SCAN,
) -> GeometricSolution:
    """Node C and EE2's position lE from the three branch lengths (paper eqs. 9-29).

    Finds every root theta of eq. 28 (:func:`candidate_roots`) and keeps the one that satisfies
    the paper's rules (Section 5, Figure 7): C below the horizontal plane through C*; D on the
    outer face of the torus, ``(D - C) . (C - C*) > 0`` (the only side where C-D can balance the
    pulls towards B and A, which both point to the axis B-A); eq. 6, D lower than C; eq. 29,
    ``(E->D) . (C->D) > 0``; and, when ``tension_A`` is given, ``tB > 0`` and ``tD > 0`` from the
    force triangle (eq. 30). Should several roots pass, the smallest ``|tC - tD|`` (eq. 39) wins.

    Parameters
    ----------
    B, A, E, V
        Winch exit, spring attachment and rod top in {F} [m]; rod direction in {F}, from E
        towards D (normalised here).
    l_B, l_A, l_D
        Branch lengths ``|BC|``, ``|CA|``, ``|CD|`` [m].
    tension_A, weight_EE2
        Sensor tension tA [N], enables the tension rule; EE2's weight ``m2 g`` [N] in {F}, used
        only by the tie-break.
    n_scan
        Angles sampled to bracket the roots.

    Returns
    -------
    GeometricSolution
        ``selected == -1`` with a ``reason`` when no root is physical.

    Raises
    ------
    UnreachableError
        If the spheres do not meet (see :func:`circle_of_C`).

    """
    B, A, E = (np.asarray(x, dtype=float) for x in (B, A, E))
    V = _unit(np.asarray(V, dtype=float))
    circle = circle_of_C(B, A, l_B, l_A)
    roots = candidate_roots(circle, E, V, l_D, n_scan=n_scan)
    C = circle.point(roots).reshape(-1, 3)
    lE = np.atleast_1d(_rod_position(circle, roots, E, V))
    D = E + lE[:, None] * V  # eq. 24 with D = E + lE V
    rules = {
        "below_C_star": C[:, 2] < circle.C_star[2],
        "outer_torus": np.einsum("ij,ij->i", D - C, C - circle.C_star) > 0.0,
        "eq_6": D[:, 2] < C[:, 2],
        "eq_29": np.einsum("ij,ij->i", D - E, D - C) > 0.0,
    }
    tensions = np.full((len(roots), 2), np.nan)
    rod_check = np.zeros(len(roots))
    if tension_A is not None:
        for k in range(len(roots)):
            w = wrench_resolution(B, A, C[k], D[k], V, tension_A, weight_EE2, E)
            tensions[k] = (w.tension_B, w.tension_D)
            rod_check[k] = w.rod_check
        rules["taut"] = (tensions[:, 0] > 0.0) & (tensions[:, 1] > 0.0)
    selected, reason = _select(rules, rod_check)
    return GeometricSolution(circle, roots, C, D, lE, rules, tensions, selected, reason)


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
class _Setup:
    act: Any
    B: np.ndarray
    A: np.ndarray
    E: np.ndarray
    V: np.ndarray
    origin: np.ndarray
    G: np.ndarray


@dataclass(frozen=True)
class _State:
    l_B: float
    l_D: float
    theta: float
    n_roots: int
    C: np.ndarray
    D: np.ndarray
    lE: float
    wrench: WrenchSolution


def _iterate(s: _Setup, lB0: float, lA: float, tA: float, t: tuple[float, float]) -> _State:
    """One geometric + one wrench iteration (Figure 5) from the tension estimate ``t``."""
    l_B = lB0 * (1.0 + t[0] / s.act.EA_B)  # eqs. 4, 32: cable as a linear spring, k = EA / L
    l_D = s.act.lD0 * (1.0 + t[1] / s.act.EA_D)
    geo = geometric_resolution(s.B, s.A, s.E, s.V, l_B, lA, l_D, tension_A=tA, weight_EE2=s.G)
    if geo.selected < 0:
        raise UnreachableError(geo.reason, limit="geometry")
    k = geo.selected
    w = wrench_resolution(s.B, s.A, geo.C[k], geo.D[k], s.V, tA, s.G, s.origin)
    return _State(l_B, l_D, float(geo.roots[k]), len(geo.roots), geo.C[k], geo.D[k],
                  float(geo.lE[k]), w)


def _solve_sample(
    s: _Setup, lB0: float, lA: float, t0: tuple[float, float], method: str, tol: float,
    max_iter: int,
) -> tuple[_State | None, str, int]:
    tA = float(s.act.tension_A(lA))  # eq. 4 + the encoder's constant pull
    if not tA > 0.0:
        return None, f"sensor tension tA = {tA:.4g} N <= 0 (lA = {lA:.6g} m)", 0
    t, change = t0, np.inf
    for it in range(1, (1 if method == "paper" else max_iter) + 1):
        try:
            st = _iterate(s, lB0, lA, tA, t)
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


def _check_inputs(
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


def paper_scheme_report(
    robot: Robot, lB0: Any, lA: Any, *, pose: Pose | None = None,
    actuator: str | int | None = None, method: str = "paper",
    pretension: tuple[float, float] | None = None, tol: float = 1e-12, max_iter: int = 200,
) -> PaperSchemeReport:
    """Run the paper's scheme and return the result with the paper's diagnostics.

    Same parameters as :func:`paper_scheme`, which returns ``report.result`` only.

    Returns
    -------
    PaperSchemeReport

    """
    l_B0, l_A, scalar = _check_inputs(robot, lB0, lA, pose, method, pretension, tol, max_iter)
    act = robot.actuator(actuator)
    pose = robot.pose if pose is None else pose
    if act.mass_C > 0.0:
        warnings.warn(
            f"actuator {act.name!r} has mass_C = {act.mass_C:g} kg: the paper's scheme neglects"
            " it (Hypothesis 2)", UserWarning, stacklevel=3,
        )
    s = _Setup(act, act.B, pose.to_frame(act.A), pose.to_frame(act.E),
               pose.rotation @ act.rod_axis, pose.position, act.mass_EE2 * robot.gravity)

    def restart(lA_k: float) -> tuple[float, float]:
        if pretension is not None:
            return (float(pretension[0]), float(pretension[1]))
        # Default estimate: tD = m2 |g| (C-D along the rod), tB = tA + tD (the largest tB the
        # force triangle allows, all branches aligned): overestimates lB, so the spheres meet.
        tD0 = float(np.linalg.norm(s.G))
        return (float(act.tension_A(lA_k)) + tD0, tD0)

    start = time.perf_counter()
    rows: list[tuple[_State | None, str, int]] = []
    t: tuple[float, float] | None = None
    for lB0_k, lA_k in zip(l_B0, l_A, strict=True):
        t0 = restart(float(lA_k)) if t is None else t
        st, why, it = _solve_sample(s, float(lB0_k), float(lA_k), t0, method, tol, max_iter)
        rows.append((st, why, it))
        # Section 4: the tensions of sample k feed sample k + 1; after a flagged sample the
        # next one starts again from the pre-tension (the failed estimate is not carried on).
        t = None if st is None else (st.wrench.tension_B, st.wrench.tension_D)
    report = _assemble(s, l_B0, l_A, rows, method, time.perf_counter() - start)
    bad = [i for i, r in enumerate(report.reasons) if r]
    if bad:
        logger.warning("paper scheme: %d of %d samples flagged, first %d: %s",
                       len(bad), len(rows), bad[0], report.reasons[bad[0]])
    return _squeeze(report) if scalar else report


def paper_scheme(
    robot: Robot, lB0: Any, lA: Any, *, pose: Pose | None = None,
    actuator: str | int | None = None, method: str = "paper",
    pretension: tuple[float, float] | None = None, tol: float = 1e-12, max_iter: int = 200,
) -> EquilibriumResult:
    r"""Estimate EE2's position from the winch and the sensor with the paper's scheme.

    For each sample k, the stretched lengths (eqs. 4, 32)

    .. math:: l_B = l_{B0} (1 + t_B / EA_B), \qquad l_D = l_{D0} (1 + t_D / EA_D)

    feed the geometric resolution (eqs. 9-29, :func:`geometric_resolution`) and the wrench
    resolution (eqs. 30-39, :func:`wrench_resolution`) gives new tensions. ``method="paper"``
    does exactly one such iteration per sample and carries the tensions to sample k + 1
    (Section 4); ``method="fixed-point"`` repeats it per sample until the lengths change by less
    than ``tol``, starting from the previous sample's tensions.

    Parameters
    ----------
    robot
        The robot (EE1 is held at ``pose``).
    lB0
        Unstretched winch cable lengths set by the winch [m], scalar or (N,).
    lA
        Sensor readings ``|CA|`` [m], same shape as ``lB0``.
    pose
        EE1's pose; the robot's nominal pose when ``None``.
    actuator
        Compliant actuator name or index (the only one when ``None``).
    method
        ``"paper"`` or ``"fixed-point"``.
    pretension
        Tension estimate (tB, tD) [N] for the first sample and for a sample after a flagged
        one. ``None``: ``tD = m2 |g|`` and ``tB = tA(lA_k) + tD`` (upper bound of the
        triangle; the unstretched lengths alone may not even let the spheres meet).
    tol
        Fixed point: largest change of lB and lD between two iterations [m].
    max_iter
        Fixed point: iterations per sample before the sample is flagged.

    Returns
    -------
    EquilibriumResult
        Mode ``"estimate"``. A sample where the spheres do not meet, no root of eq. 28 is
        physical, tA <= 0 or the fixed point is not reached has ``converged=False`` and NaN
        values (see :func:`paper_scheme_report` for the reason). For ``"paper"``,
        ``converged`` means the one iteration succeeded: its lag from the elastic laws is
        ``paper_scheme_report(...).elastic_residual``.

    Raises
    ------
    InvalidInputError
        Bad ``robot``, ``lB0``, ``lA``, ``pose``, ``actuator``, ``pretension``, ``tol`` or
        ``max_iter``.
    UnknownMethodError
        ``method`` is not one of :data:`METHODS`.

    """
    return paper_scheme_report(
        robot, lB0, lA, pose=pose, actuator=actuator, method=method, pretension=pretension,
        tol=tol, max_iter=max_iter,
    ).result


def _assemble(
    s: _Setup, l_B0: np.ndarray, l_A: np.ndarray, rows: list, method: str, elapsed: float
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
            u = [_unit(p - st.C) for p in (s.B, st.D, s.A)]
            force = w.tension_B * u[0] + w.tension_D * u[1] + tA[i] * u[2]  # eq. 30
            elastic = max(abs(st.l_B - l_B0[i] * (1 + w.tension_B / s.act.EA_B)),
                          abs(st.l_D - s.act.lD0 * (1 + w.tension_D / s.act.EA_D)))
            vals = (st.lE, st.l_B, st.l_D, w.tension_B, w.tension_D, st.theta, w.tension_C_rod,
                    w.rod_check, w.triangle_residual, w.rod_residual,
                    float(np.abs(force).max()), elastic)
            for k, v in zip(col, vals, strict=True):
                col[k][i] = v
            C[i], D[i], W[i], n_roots[i] = st.C, st.D, w.wrench_EE2, st.n_roots
            if not col["res"][i] <= _FORCE_TOL:
                why = f"force residual at C {col['res'][i]:.3g} N > {_FORCE_TOL:g} N"
        if why:
            for k in col:
                col[k][i] = np.nan
            C[i], D[i], W[i] = nan3, nan3, np.full(6, np.nan)
        reasons.append(why)
    conv = np.array([not r for r in reasons])
    flags = validity_flags(s.act, lE=col["lE"], lA=l_A, tension_B=col["tB"], tension_D=col["tD"],
                           C=C, D=D, E=np.broadcast_to(s.E, (n, 3)), converged=conv)
    result = EquilibriumResult(
        lB0=l_B0, lE=col["lE"], lA=l_A.copy(), lB=col["lB"], lD=col["lD"], C=C, D=D,
        A=np.broadcast_to(s.A, (n, 3)).copy(), tension_A=np.where(conv, tA, np.nan),
        tension_B=col["tB"], tension_D=col["tD"], residual=col["res"],
        rod_residual=col["rod"], iterations=iters, method=method, mode="estimate",
        time_s=elapsed, **flags,
    )
    return PaperSchemeReport(result, tuple(reasons), col["theta"], n_roots, col["tC"],
                             col["check"], col["tri"], col["elastic"], W)


def _squeeze(report: PaperSchemeReport) -> PaperSchemeReport:
    """One sample: scalars as 0-d arrays, points as (3,) (the results convention)."""
    r = report.result
    kw = {}
    for name in r.__dataclass_fields__:
        v = getattr(r, name)
        kw[name] = v[0] if isinstance(v, np.ndarray) and v.ndim >= 1 and len(v) == 1 else v
    sq = EquilibriumResult(**kw)
    return PaperSchemeReport(sq, report.reasons, *(x[0] for x in (
        report.theta, report.n_roots, report.tension_C_rod, report.rod_check,
        report.triangle_residual, report.elastic_residual, report.wrench_EE2)))
