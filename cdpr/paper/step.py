r"""One sample step of the paper's scheme as one CasADi Function (Sections 5-6, eqs. 4-39).

The step takes the previous tension estimate (tB, tD) and a start angle theta0 and does, in one
symbolic expression (SX): the stretched lengths (eqs. 4, 32), the circle of C (eqs. 9-19), a
fixed number of Newton iterations on eq. 28 in theta from theta0 (the derivative by algorithmic
differentiation of the closed-form closure, so exact), the point C, EE2's position lE and D at the
last iterate (eqs. 21-27), the paper's selection rules (Section 5), the force triangle at C in
closed form (eq. 30 solved by its 2 x 2 normal equations, which is what least squares on its
three components does), EE2's rod balance (eqs. 35-39) and wrench (eq. 36).

Everything that describes the robot and the pose enters as the parameter vector ``p``
(:func:`step_parameters`), so the Function, and its C library, are the same for every robot and
every pose: it is built and compiled once per process (and cached on disk by
:func:`cdpr.codegen.compile_function`).

Layout of the inputs and of the output vector (:data:`OUT`) is fixed here; :mod:`cdpr.paper.fast`
drives the Function sample by sample through CasADi buffers.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from cdpr import cache
from cdpr.codegen import compile_function

__all__ = ["step_function", "step_parameters"]

#: Newton iterations on eq. 28 per call (from the previous sample's theta, 3 reach machine
#: precision on the paper's ramp; the driver calls again from the last iterate when needed).
N_NEWTON = 4

#: Index of each output in the step's result vector.
OUT: dict[str, Any] = {
    "lB": 0, "lD": 1, "tA": 2, "h2": 3, "theta": 4, "closure": 5, "step": 6, "lE": 7,
    "C": slice(8, 11), "D": slice(11, 14), "tB": 14, "tD": 15, "rules": slice(16, 21),
    "triangle": 21, "force": 22, "tC": 23, "rod_check": 24, "rod": 25, "wrench": slice(26, 32),
    "y_norm": 32, "accepted": 33, "change": 34,
}
N_OUT = 35
#: Newton is accepted when |eq. 28| <= this [m] (the reference's brentq roots: ~1e-16 m) ...
CLOSURE_TOL = 1e-12
#: ... and the last Newton step is below this [rad].
STEP_TOL = 1e-6
#: Names of the selection rules in ``OUT["rules"]`` (1.0 = holds), as in the reference.
RULES = ("below_C_star", "outer_torus", "eq_6", "eq_29", "taut")

N_PARAM = 27


def step_parameters(setup: Any) -> np.ndarray:
    """The step's parameter vector ``p`` for a scheme setup (constant over a trajectory).

    Parameters
    ----------
    setup
        A :class:`cdpr.paper.reference.Setup` (actuator, B, A, E, V, O', m2 g at one pose).

    Returns
    -------
    numpy.ndarray
        ``[B(3), A(3), E(3), V(3), G(3), O'(3), EA_B, EA_D, lD0, F_enc, kA, lA0, 0, 0, 0]``
        in SI units, (27,); V normalised as the reference does.
    """
    a = setup.act
    V = np.asarray(setup.V, dtype=float)
    return np.r_[setup.B, setup.A, setup.E, V / np.linalg.norm(V), setup.G, setup.origin,
                 a.EA_B, a.EA_D, a.lD0, a.F_enc, a.kA, a.lA0, 0.0, 0.0, 0.0].astype(float)


def _cross(a: ca.SX, b: ca.SX) -> ca.SX:
    return ca.vertcat(a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                      a[0] * b[1] - a[1] * b[0])


def _unit(v: ca.SX) -> ca.SX:
    return v / ca.norm_2(v)


def _build() -> ca.Function:
    """The symbolic step (interpreted SX Function)."""
    x = ca.SX.sym("x", 5)  # lB0, lA, tB, tD (previous estimate), theta0
    w = ca.SX.sym("w")  # 1: Newton from theta0; 0: evaluate at theta0 (a root found elsewhere)
    p = ca.SX.sym("p", N_PARAM)
    lB0, lA, tB0, tD0, theta0 = (x[i] for i in range(5))
    B, A, E, V, G, O_ = (p[3 * i:3 * i + 3] for i in range(6))
    EA_B, EA_D, lD0, F_enc, kA, lA0 = (p[18 + i] for i in range(6))
    tA = F_enc + kA * (lA - lA0)  # eq. 4 + the encoder's constant pull
    l_B = lB0 * (1.0 + tB0 / EA_B)  # eqs. 4, 32
    l_D = lD0 * (1.0 + tD0 / EA_D)
    # circle of C (eqs. 9-19)
    d_BA = ca.norm_2(A - B)
    x_C = (A - B) / d_BA
    d_BC = (d_BA**2 - lA**2 + l_B**2) / (2.0 * d_BA)  # eq. 10
    h2 = l_B**2 - d_BC**2  # eq. 14 squared
    h = ca.sqrt(ca.fmax(h2, 0.0))
    y = _cross(ca.DM([0.0, 0.0, 1.0]), x_C)
    y_norm = ca.norm_2(y)
    y_C = y / y_norm
    z_C = _cross(x_C, y_C)
    C_star = B + x_C * d_BC  # eq. 9

    th = ca.SX.sym("th")

    def geometry(t: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX, ca.SX]:
        C = C_star + h * (ca.cos(t) * y_C + ca.sin(t) * z_C)  # eqs. 15-18
        n = ca.sin(t) * y_C - ca.cos(t) * z_C  # eq. 21
        lE = ca.dot(C_star - E, n) / ca.dot(n, V)  # eq. 26, read relative to C*
        D = E + lE * V  # eq. 27
        return C, D, lE, ca.norm_2(D - C) - l_D  # eq. 28

    f_th = geometry(th)[3]
    fd_th = ca.vertcat(f_th, ca.jacobian(f_th, th))  # eq. 28 and its exact derivative
    t = theta0
    dt = ca.SX(0.0)
    for _ in range(N_NEWTON):
        f, df = ca.vertsplit(ca.substitute(fd_th, th, t))
        dt = -w * f / df
        t = t + dt
    t_mod = ca.fmod(ca.fmod(t, 2 * np.pi) + 2 * np.pi, 2 * np.pi)
    C, D, lE, f = geometry(t_mod)
    # force triangle at C (eq. 30): least squares on [u_CB u_CD] t = -tA u_CA, normal equations
    u_B, u_D, u_A = _unit(B - C), _unit(D - C), _unit(A - C)
    a11, a12, a22 = ca.dot(u_B, u_B), ca.dot(u_B, u_D), ca.dot(u_D, u_D)
    b1, b2 = -tA * ca.dot(u_B, u_A), -tA * ca.dot(u_D, u_A)
    det = a11 * a22 - a12 * a12
    tB = (a22 * b1 - a12 * b2) / det
    tD = (a11 * b2 - a12 * b1) / det
    force = tB * u_B + tD * u_D + tA * u_A
    rules = ca.vertcat(
        C[2] < C_star[2],  # C below the horizontal plane through C*
        ca.dot(D - C, C - C_star) > 0.0,  # outer face of the torus
        D[2] < C[2],  # eq. 6
        ca.dot(D - E, D - C) > 0.0,  # eq. 29
        ca.logic_and(tB > 0.0, tD > 0.0),  # taut (tension rule of the selection)
    )
    G_L = ca.dot(G, V)  # eq. 37
    cos_CD_ED = ca.dot(u_D, V)  # eq. 39
    tC = G_L / cos_CD_ED  # eqs. 35, 39
    F = G - tD * u_D
    F_T = F - ca.dot(F, V) * V  # eqs. 36-38
    wrench = ca.vertcat(F_T, _cross(D - O_, F_T))
    out = ca.vertcat(l_B, l_D, tA, h2, t_mod, f, dt, lE, C, D, tB, tD, rules,
                     ca.norm_2(force), ca.mmax(ca.fabs(force)), tC, tC - tD, ca.dot(F, V),
                     wrench, y_norm)
    finite = ca.SX(1.0)
    for i in range(out.shape[0]):
        finite = ca.logic_and(finite, ca.fabs(out[i]) < np.inf)  # False for NaN and inf
    # Newton's root is the one the reference selects when the spheres meet, {C} is defined,
    # eq. 28 holds, Newton has settled and every selection rule holds
    accepted = ca.logic_and(
        ca.logic_and(ca.logic_and(h2 > 0.0, y_norm >= 1e-12), ca.fabs(f) <= CLOSURE_TOL),
        ca.logic_and(ca.logic_and(ca.fabs(dt) <= STEP_TOL, finite),
                     ca.logic_and(ca.logic_and(rules[0], rules[1]),
                                  ca.logic_and(ca.logic_and(rules[2], rules[3]), rules[4]))))
    change = ca.fmax(ca.fabs(lB0 * (tB - tB0) / EA_B), ca.fabs(lD0 * (tD - tD0) / EA_D))
    out = ca.vertcat(out, accepted, change)
    assert out.shape[0] == N_OUT
    return ca.Function("cdpr_paper_step", [x, w, p], [out], ["x", "newton", "p"], ["out"],
                       {"cse": True})


def step_function(compiled: bool = True) -> tuple[ca.Function, bool]:
    """The step Function, C-compiled when asked and a C compiler exists.

    Parameters
    ----------
    compiled
        Try :func:`cdpr.codegen.compile_function` (returns None without a compiler).

    Returns
    -------
    function : casadi.Function
        ``out = f(x, newton, p)``: ``x = [lB0, lA, tB, tD, theta0]`` [m, m, N, N, rad],
        ``newton`` 1.0 (Newton from theta0) or 0.0 (evaluate at theta0), ``p`` from
        :func:`step_parameters`; ``out`` laid out as :data:`OUT`.
    is_compiled : bool
        Whether ``function`` is the compiled library.
    """
    fn = cache.cached(("paper.step", False), _build)  # built once (cdpr.cache)
    if not compiled:
        return fn, False
    ext = cache.cached(("paper.step", True), lambda: compile_function(fn))  # None: not retried
    return (ext, True) if ext is not None else (fn, False)
