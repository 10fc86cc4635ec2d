r"""The sagging cables' terms of EE1's balance, symbolic (CasADi): one definition for statics, FK, maps.

An ordinary cable with ``model = "catenary"`` is an elastic catenary (Irvine) from its anchor a
to its attachment b = O' + R b_M, with the conventions of :mod:`cdpr.catenary`: in the vertical
plane through a and b, ``span`` the horizontal distance and ``rise = (b - a) . up`` (``up`` against
gravity), ``H`` > 0 the horizontal tension and ``V`` the upward vertical component of the tension
at b. The cable pulls EE1 at b with

.. math:: f_b = -H\,e - V\,up, \qquad w_b = [f_b;\ (R\,b_M) \times f_b]

(``e`` the horizontal unit vector from a to b; moments about O', as every column of
:func:`cdpr.kinematics.structure_matrix`), and (H, V, L0) satisfy Irvine's two equations
:func:`cdpr.catenary.catenary_residual` at the pose's span and rise. The tensions at the ends are
:math:`T_b = \sqrt{H^2 + V^2}` and :math:`T_a = \sqrt{H^2 + (V - w L_0)^2}` (the upper end carries
the larger one). The straight cables of the same robot keep their straight columns
(:func:`cdpr.statics.balance.loaded_balance_function`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from cdpr import cache
from cdpr.catenary.equations import catenary_residual
from cdpr.codegen import compile_function
from cdpr.errors import InvalidInputError
from cdpr.kinematics import unstretched_length_straight
from cdpr.robot import Robot

__all__ = ["SagTable", "catenary_terms", "sag_table", "shape_start", "shape_steps",
           "straight_only", "straight_robot"]


@dataclass(frozen=True)
class SagTable:
    """What the sagging terms read of a robot, built once per robot (:mod:`cdpr.cache`).

    Attributes
    ----------
    sagging
        Indices of the catenary cables, model order (k,).
    straight
        Indices of the straight cables (nc - k,).
    weight
        Weight per unit unstretched length of each catenary cable [N/m] (k,):
        ``mass_per_length * |g|``.
    EA
        Their axial stiffness [N] (k,).
    up
        Unit vector against gravity in {F} (3,).
    """

    sagging: np.ndarray
    straight: np.ndarray
    weight: np.ndarray
    EA: np.ndarray
    up: np.ndarray

    @property
    def k(self) -> int:
        """Number of catenary cables."""
        return int(self.sagging.size)


def sag_table(robot: Robot) -> SagTable:
    """The robot's catenary cables, their weights and stiffness (checked).

    Raises
    ------
    InvalidInputError
        A catenary cable with a modelled swivel pulley (a catenary from the pulley's exit is not
        modelled), a catenary robot with no gravity, or a motion pattern other than ``3R3T``.
    """
    def build() -> SagTable:
        idx = [i for i, c in enumerate(robot.cables) if c.model == "catenary"]
        g = float(np.linalg.norm(robot.gravity))
        for i in idx:
            c = robot.cables[i]
            if c.pulley is not None:
                raise InvalidInputError(f"cable {c.name!r}.pulley_axis", c.pulley_axis,
                                        "None for a catenary cable (a sagging cable leaves its"
                                        " anchor point; a swivel pulley is not modelled)")
        if idx and g == 0.0:
            raise InvalidInputError("robot.gravity", robot.gravity,
                                    "a non-zero gravity for catenary cables")
        if idx and robot.motion_pattern != "3R3T":
            raise InvalidInputError("robot.motion_pattern", robot.motion_pattern,
                                    "'3R3T' for catenary cables (the sagging statics are spatial)")
        up = -np.asarray(robot.gravity, float) / g if g > 0 else np.array([0.0, 0.0, 1.0])
        out = SagTable(
            np.array(idx, dtype=int),
            np.array([i for i in range(len(robot.cables)) if i not in idx], dtype=int),
            np.array([robot.cables[i].mass_per_length * g for i in idx], dtype=float),
            np.array([robot.cables[i].EA for i in idx], dtype=float), up)
        for x in (out.sagging, out.straight, out.weight, out.EA, out.up):
            x.setflags(write=False)
        return out

    return cache.cached(("statics.sag_table", robot.fingerprint), build)


def straight_only(robot: Robot, instead: str) -> None:
    """Refuse a robot with catenary cables, naming them and the path that takes them.

    Raises
    ------
    InvalidInputError
        ``robot`` with any ordinary cable of ``model = "catenary"``.
    """
    sagging = [c.name for c in robot.cables if c.model != "straight"]
    if sagging:
        raise InvalidInputError("robot", robot.name, f"straight cables only: cables {sagging}"
                                f" sag (model 'catenary'); use {instead}")


def straight_robot(robot: Robot) -> Robot:
    """The same robot with every cable straight (``model = "straight"``): the straight limit."""
    if all(c.model == "straight" for c in robot.cables):
        return robot
    cables = tuple(dataclasses.replace(c, model="straight") for c in robot.cables)
    return dataclasses.replace(robot, cables=cables)


def _slope(EA: float, w: float) -> ca.Function:
    """``(H, V, span, rise, L0) -> dT_b / dL0`` [N/m] at fixed ends (implicit differentiation)."""
    h, v, span, rise, L0 = (ca.SX.sym(n) for n in ("H", "V", "span", "rise", "L0"))
    r = catenary_residual(h, v, span, rise, L0, EA, w)
    hv = ca.vertcat(h, v)
    dhv = -ca.solve(ca.jacobian(r, hv), ca.jacobian(r, L0))  # d(H, V) / dL0
    return ca.Function("taut_slope", [h, v, span, rise, L0],
                       [ca.dot(hv, dhv) / ca.sqrt(h * h + v * v)])


def catenary_terms(robot: Robot, O: Any, R: Any, H: Any, V: Any, L0: Any
                   ) -> tuple[Any, Any, Any, Any, Any, Any]:
    """The catenary cables' wrench on EE1 and their equations at one pose (CasADi SX).

    Parameters
    ----------
    robot
        The robot (its catenary cables, :func:`sag_table`).
    O, R
        EE1's position O' [m] (3) and rotation (3 x 3), symbolic.
    H, V
        Each catenary cable's horizontal tension and upward vertical tension component at b
        [N] (k).
    L0
        Their unstretched lengths [m] (k).

    Returns
    -------
    wrench, residual, T_b, T_a, span, slope
        Their summed wrench on EE1 (6) [N, N m]; Irvine's equations (2 k, ``x - span`` and
        ``z - rise`` of each cable) [m]; the tensions at the attachment and at the anchor (k)
        [N]; the spans (k) [m] (a vertical cable, span 0, has no horizontal direction: callers
        check it); ``dT_b / dL0`` at fixed ends (k) [N/m], by implicit differentiation of
        Irvine's equations: negative on the taut branch (the tension falls as the winch pays
        out), positive on the slack one (a long loop hanging below, whose own weight the
        tension then carries).
    """
    tab = sag_table(robot)
    up = ca.DM(tab.up)
    wrench = ca.SX.zeros(6)
    res, Tb, Ta, spans, slopes = [], [], [], [], []
    for j, i in enumerate(tab.sagging.tolist()):
        c = robot.cables[i]
        p = ca.mtimes(R, ca.DM(c.attachment))
        d = O + p - ca.DM(c.anchor)
        rise = ca.dot(d, up)
        hor = d - rise * up
        span = ca.norm_2(hor)
        f = -H[j] * hor / span - V[j] * up
        wrench += ca.vertcat(f, ca.cross(p, f))
        r = catenary_residual(H[j], V[j], span, rise, L0[j], c.EA, tab.weight[j])
        res.append(r)
        Tb.append(ca.sqrt(H[j] ** 2 + V[j] ** 2))
        slopes.append(_slope(c.EA, float(tab.weight[j]))(H[j], V[j], span, rise, L0[j]))
        Ta.append(ca.sqrt(H[j] ** 2 + (V[j] - tab.weight[j] * L0[j]) ** 2))
        spans.append(span)
    return (wrench, ca.vertcat(*res), ca.vertcat(*Tb), ca.vertcat(*Ta), ca.vertcat(*spans),
            ca.vertcat(*slopes))


def shape_steps(steps: int) -> Any:
    """``steps`` Newton steps on one catenary's ``(L0, H, V)`` for a tension ``T`` at b, compiled.

    ``(a[3], b[3], T, EA, w, up[3], L0, H, V) -> (L0, H, V, err)``: Irvine's equations
    (:func:`cdpr.catenary.catenary_residual`, divided by the chord) and ``sqrt(H^2 + V^2) = T``
    (divided by T), from the given start; ``err`` is the scaled residual after the steps. C code
    through :func:`cdpr.codegen.compile_function` when a compiler is there (the interpreted
    Function otherwise), built once per step count.
    """
    def build() -> Any:
        a, b, up = ca.SX.sym("a", 3), ca.SX.sym("b", 3), ca.SX.sym("up", 3)
        T, EA, w, y0 = ca.SX.sym("T"), ca.SX.sym("EA"), ca.SX.sym("w"), ca.SX.sym("y", 3)
        d = b - a
        rise = ca.dot(d, up)
        span = ca.norm_2(d - rise * up)
        chord = ca.norm_2(d)
        y = ca.SX.sym("y", 3)
        r = ca.vertcat(catenary_residual(y[1], y[2], span, rise, y[0], EA, w) / chord,
                       ca.sqrt(y[1] ** 2 + y[2] ** 2) / T - 1)
        step = ca.Function("step", [y, a, b, T, EA, w, up],
                           [y - ca.solve(ca.jacobian(r, y), r), ca.norm_inf(r)])
        yk = y0
        for _ in range(steps):
            yk = step(yk, a, b, T, EA, w, up)[0]
        err = step(yk, a, b, T, EA, w, up)[1]
        fn = ca.Function(f"sag_shape_{steps}", [a, b, T, EA, w, up, y0], [yk, err],
                         ["a", "b", "T", "EA", "w", "up", "y0"], ["y", "err"])
        return compile_function(fn) or fn

    return cache.cached(("workspace.sag.shape", steps), build)


def shape_start(span: Any, rise: Any, T: Any, EA: Any, w: Any) -> np.ndarray:
    """The straight elastic cable of tension ``T`` at b, its weight shared by the ends.

    ``(..., 3)`` starts ``[L0, H, V]`` of :func:`shape_steps` (numpy, broadcast); L0 is the
    chord's :func:`~cdpr.kinematics.unstretched_length_straight` (eq. 32).
    """
    chord = np.hypot(span, rise)
    L0 = unstretched_length_straight(chord, T, EA)
    return np.stack(np.broadcast_arrays(L0, T * span / chord, T * rise / chord + w * L0 / 2),
                    axis=-1)
