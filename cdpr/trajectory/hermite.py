r"""Hermite polynomial pieces: the one representation of every trajectory in cdpr.

A piece on ``[t_i, t_{i+1}]`` (duration ``h``) is, in each coordinate, the polynomial of local
time ``tau = t - t_i`` fixed by its end states, as CASPR's ``Spline.CubicInterpolation`` and
``Spline.QuinticInterpolation`` build it:

- degree 3 (cubic): position and velocity at both ends,
  :math:`c = [p_0,\ v_0,\ (3\Delta - (2 v_0 + v_1) h)/h^2,\ (-2\Delta + (v_0 + v_1) h)/h^3]`;
- degree 5 (quintic): position, velocity and acceleration at both ends (the classical quintic
  Hermite coefficients);
- degree 2 (a constant-acceleration piece of a trapezoidal profile): position, velocity and
  acceleration at the start (the end state is its consequence).

A spline whose knots carry one state (continuous velocity, and acceleration for a quintic)
is a sequence of such pieces; a trapezoidal profile has its acceleration jump at the knots, so
every piece keeps its own start and end state. The extremes of velocity and acceleration are
exact: the real roots of the next derivative inside each piece, and the pieces' ends.
"""

from __future__ import annotations

from itertools import pairwise

import numpy as np

__all__ = ["DEGREES", "coefficients", "derivatives", "evaluate", "extremes"]

#: The piece degrees: 2 (constant acceleration), 3 (cubic), 5 (quintic).
DEGREES = (2, 3, 5)


def coefficients(degree: int, h: np.ndarray, start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """Ascending power coefficients in ``tau`` of each piece, (k, degree + 1, d).

    Parameters
    ----------
    degree
        2, 3 or 5 (:data:`DEGREES`).
    h
        Durations (k,) [s], > 0.
    start, end
        States (k, 3, d) at the pieces' ends: position, velocity, acceleration (units of the
        coordinate, per s, per s^2). A cubic ignores the accelerations, a degree-2 piece the end.
    """
    h = np.asarray(h, dtype=float)[:, None]
    p0, v0, a0 = start[:, 0], start[:, 1], start[:, 2]
    p1, v1, a1 = end[:, 0], end[:, 1], end[:, 2]
    D = p1 - p0
    if degree == 2:
        return np.stack([p0, v0, a0 / 2.0], axis=1)
    if degree == 3:
        return np.stack([p0, v0, (3.0 * D - (2.0 * v0 + v1) * h) / h**2,
                         (-2.0 * D + (v0 + v1) * h) / h**3], axis=1)
    if degree == 5:
        c3 = (20.0 * D - (8.0 * v1 + 12.0 * v0) * h - (3.0 * a0 - a1) * h**2) / (2.0 * h**3)
        c4 = (-30.0 * D + (14.0 * v1 + 16.0 * v0) * h + (3.0 * a0 - 2.0 * a1) * h**2) / (
            2.0 * h**4)
        c5 = (12.0 * D - 6.0 * (v1 + v0) * h + (a1 - a0) * h**2) / (2.0 * h**5)
        return np.stack([p0, v0, a0 / 2.0, c3, c4, c5], axis=1)
    raise ValueError(f"degree {degree} not in {DEGREES}")  # internal: callers check


def _derivative(c: np.ndarray) -> np.ndarray:
    """Coefficients (k, n - 1, d) of the derivative of ascending coefficients (k, n, d)."""
    n = c.shape[1]
    if n == 1:
        return np.zeros_like(c)
    return c[:, 1:] * np.arange(1, n)[None, :, None]


def derivatives(c: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The coefficients of the pieces, of their first and of their second derivative."""
    d1 = _derivative(c)
    return c, d1, _derivative(d1)


#: Samples per run of one piece from which a run is evaluated as one contraction with the
#: piece's coefficients (three calls per run, each worth about 20 gathered samples); below it
#: every sample gathers its piece's coefficients. The two sum in the same order: the same bits.
_GROUPED = 64


def evaluate(cs: tuple[np.ndarray, ...], piece: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """Value, first and second derivative (3, n, d) of pieces ``piece`` (n,) at local ``tau`` (n,).

    ``cs`` is :func:`derivatives` of the pieces' coefficients. Each sample is its row of powers
    ``[1, tau, tau^2, ...]`` times its piece's coefficients: per run of samples on one piece
    (the samples sorted by piece when they are not) when the runs are long, else with each
    sample's coefficients gathered.
    """
    k, m, d = cs[0].shape
    n = len(tau)
    powers = tau[:, None] ** np.arange(m)[None, :]
    order = None
    if n > 1 and np.any(piece[1:] < piece[:-1]):
        if n < _GROUPED * k:  # even sorted (at most k runs) too short to group
            return _gathered(cs, piece, powers)
        order = np.argsort(piece, kind="stable")
        piece, powers = piece[order], powers[order]
    starts = np.flatnonzero(piece[1:] != piece[:-1]) + 1
    if n < _GROUPED * (starts.size + 1):  # (never once sorted: then n >= _GROUPED k)
        return _gathered(cs, piece, powers)
    out = np.empty((3, n, d))
    for a, b in pairwise([0, *starts.tolist(), n]):
        for j, c in enumerate(cs):
            np.einsum("nm,md->nd", powers[a:b, :c.shape[1]], c[piece[a]], out=out[j, a:b])
    if order is not None:
        out[:, order] = out.copy()
    return out


def _gathered(cs: tuple[np.ndarray, ...], piece: np.ndarray, powers: np.ndarray) -> np.ndarray:
    """:func:`evaluate` with each sample's coefficients gathered (samples in any order)."""
    return np.stack([np.einsum("nm,nmd->nd", powers[:, :c.shape[1]], c[piece]) for c in cs])


def extremes(c: np.ndarray, h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exact largest |velocity| and |acceleration| (d,) over the pieces (k, m, d) of durations h.

    On each piece and coordinate the extremes of a derivative are at the piece's ends or at a
    real root of the next derivative inside it.
    """
    dc = _derivative(c)
    result = []
    for f in (dc, _derivative(dc)):
        g = _derivative(f)
        k, _, d = f.shape
        best = np.zeros(d)
        for i in range(k):
            for j in range(d):
                cand = [0.0, float(h[i])]
                gj = np.trim_zeros(g[i, :, j], "b")
                if gj.size > 1:
                    r = np.polynomial.polynomial.polyroots(gj)
                    r = r.real[(np.abs(r.imag) <= 1e-12 * max(1.0, float(h[i])))
                               & (r.real > 0.0) & (r.real < h[i])]
                    cand.extend(r.tolist())
                vals = np.polynomial.polynomial.polyval(np.array(cand), f[i, :, j])
                best[j] = max(best[j], float(np.max(np.abs(vals))))
        result.append(best)
    return result[0], result[1]
