"""Force-extension laws of the spring branch C-A: the linear law and a monotone force table.

The spring's force is ``F(x)`` at the extension ``x = lA - lA0`` [m]; the branch's tension is
``tA = F_enc + F(x)`` (paper eq. 4 with the encoder's pull). The linear law is ``F = kA x``. A
*spring curve* is a table of ``n >= 2`` rows ``(x_i, F_i)`` [m, N] with strictly increasing
extensions and non-decreasing forces (a monotone spring), interpolated piecewise linearly and
continued linearly beyond its first and last rows. Written with ramps::

    F(x) = F_0 + s_0 (x - x_0) + sum_{i=1}^{n-2} (s_i - s_{i-1}) max(0, x - x_i)

with ``s_i = (F_{i+1} - F_i) / (x_{i+1} - x_i)`` the slope of segment i. The same formula serves
numpy arrays and CasADi symbols (``max`` is ``fmax``), and the forces ``F_i`` may themselves be
CasADi expressions (the identification's unknowns). Its potential ``U(x) = int_0^x F`` (with the
ramps' ``max(0, x - x_i)^2 / 2``) is C1, which the energy cold start of the actuator uses.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from cdpr.checks import real_array
from cdpr.errors import InvalidInputError

__all__ = ["check_curve", "curve_energy", "curve_force", "curve_slope"]


def check_curve(name: str, table: Any) -> np.ndarray | None:
    """``table`` as a read-only (n, 2) array of ``(extension [m], force [N])`` rows, or None.

    Raises
    ------
    InvalidInputError
        Unless ``n >= 2`` finite rows with strictly increasing extensions and non-decreasing
        forces.
    """
    if table is None:
        return None
    a = real_array(table)
    expected = ("n >= 2 rows (extension lA - lA0 [m], spring force [N]), finite, extensions"
                " strictly increasing, forces non-decreasing")
    if a is None or a.ndim != 2 or a.shape[0] < 2 or a.shape[1] != 2 or not np.all(np.isfinite(a)):
        raise InvalidInputError(name, table, expected)
    if np.any(np.diff(a[:, 0]) <= 0) or np.any(np.diff(a[:, 1]) < 0):
        raise InvalidInputError(name, table, expected)
    a.setflags(write=False)
    return a


def _symbolic(x: Any) -> bool:
    return isinstance(x, (ca.SX, ca.MX, ca.DM))


def _parts(extensions: Any, forces: Any) -> tuple[np.ndarray, list[Any], list[Any]]:
    xk = np.asarray(extensions, float)
    f = [forces[i] for i in range(xk.size)]
    s = [(f[i + 1] - f[i]) / float(xk[i + 1] - xk[i]) for i in range(xk.size - 1)]
    return xk, f, s


def _hinges(x: Any, xk: np.ndarray, s: list[Any], basis: Any) -> Any:
    """``sum_i (s_i - s_{i-1}) basis(x - x_i)`` over the inner knots: the slope changes."""
    out = 0 * x
    for i in range(1, xk.size - 1):
        out = out + (s[i] - s[i - 1]) * basis(x - xk[i])
    return out


def _ramp(sym: bool) -> Any:
    return (lambda v: ca.fmax(0, v)) if sym else (lambda v: np.maximum(0.0, v))


def curve_force(x: Any, extensions: Any, forces: Any) -> Any:
    """Spring force ``F(x)`` [N] at extensions ``x`` [m] (numpy or CasADi; see the module).

    Parameters
    ----------
    x
        Extension(s) ``lA - lA0`` [m]: a number, an array or a CasADi expression.
    extensions
        Knot extensions ``x_i`` [m], strictly increasing (numbers).
    forces
        Knot forces ``F_i`` [N]: numbers or CasADi expressions (indexable, one per knot).
    """
    xk, f, s = _parts(extensions, forces)
    ramp = _ramp(_symbolic(x) or any(_symbolic(v) for v in f))
    return f[0] + s[0] * (x - xk[0]) + _hinges(x, xk, s, ramp)


def curve_slope(x: Any, extensions: Any, forces: Any) -> Any:
    """Slope ``dF/dx`` [N/m] of the curve at ``x`` (the right-hand slope at a knot)."""
    xk, f, s = _parts(extensions, forces)
    sym = _symbolic(x) or any(_symbolic(v) for v in f)
    step = (lambda v: ca.if_else(v >= 0, 1, 0)) if sym else (lambda v: (v >= 0) * 1.0)
    return s[0] + _hinges(x, xk, s, step)


def curve_energy(x: Any, extensions: Any, forces: Any) -> Any:
    """Potential ``U(x) = int_0^x F`` [J] of the curve (numpy or CasADi), ``U(0) = 0``."""
    xk, f, s = _parts(extensions, forces)
    ramp = _ramp(_symbolic(x) or any(_symbolic(v) for v in f))

    def U(v: Any) -> Any:
        return ((f[0] - s[0] * xk[0]) * v + s[0] / 2 * v**2
                + _hinges(v, xk, s, lambda u: ramp(u) ** 2 / 2))

    return U(x) - U(0.0 * x)
