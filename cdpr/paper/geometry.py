"""The paper's geometric resolution of the compliant actuator (Section 5, eqs. 9-29).

Node C lies on the circle where the spheres (B, lB) and (A, lA) meet (:func:`circle_of_C`,
eqs. 9-19); EE2's point D is where the rod crosses the plane of the three forces, and the angle
theta of C on its circle is fixed by ``|CD| = lD`` (eq. 28, :func:`candidate_roots`).
:func:`geometric_resolution` finds every root and keeps the one the paper's selection rules
allow. Re-exported by :mod:`cdpr.paper.scheme`.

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
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from cdpr.errors import UnreachableError
from cdpr.paper.wrench import unit, wrench_resolution

__all__ = [
    "CircleOfC", "GeometricSolution", "candidate_roots", "circle_of_C", "geometric_resolution",
]

_N_SCAN = 1440  # theta samples on [0, 2 pi) to bracket the roots of eq. 28 (0.25 deg)
_Z_F = np.array([0.0, 0.0, 1.0])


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

    from scipy.optimize import brentq, minimize_scalar  # here: scipy.optimize is slow to import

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
    V = unit(np.asarray(V, dtype=float))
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
