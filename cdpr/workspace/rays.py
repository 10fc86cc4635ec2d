"""Ray bisection from a centre: the one search behind the 3-D hulls and the planar polygons.

Each ray ``c + s d`` (``0 <= s <= length``) is bisected on ``s`` until its bracket is narrower than
``tol``; a ray whose far end still passes every criterion is *clipped* (the set reaches at least the
search length). All live rays are bisected together, so the membership test is called once per
halving with every ray's midpoint.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from cdpr.errors import InvalidInputError

#: Where a ray's vertex is placed in its final bracket (:func:`bisect_rays`).
VERTICES = ("inside", "midpoint")


def positive_length(name: str, value: Any) -> float:
    """``value`` as a finite length > 0 [m], or an :class:`InvalidInputError` naming ``name``."""
    if isinstance(value, bool) or not (isinstance(value, (int, float, np.floating))
                                       and np.isfinite(value) and value > 0):
        raise InvalidInputError(name, value, "a finite length > 0 [m]")
    return float(value)


def bisect_rays(inside: Callable[[np.ndarray], Any], centre: np.ndarray, directions: np.ndarray,
                *, tol: float, length: float,
                decide: Callable[[np.ndarray], Any] | None = None, vertex: str = "inside"
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Radius of a star-shaped set along each ray from ``centre``.

    Parameters
    ----------
    inside
        Vectorised membership test: points (n, d) [m] -> (n,) bool.
    centre
        The rays' origin (d,) [m]; it must pass ``inside``.
    directions
        Unit directions (n_rays, d).
    tol
        Bracket width [m] at which a ray's bisection stops (> 0).
    length
        Search length [m] along each ray (> 0).
    decide
        Optional points (n, d) -> (n,) int: the criterion rejecting each point, evaluated at the
        first point outside each unclipped ray.
    vertex
        Where the radius is taken in each unclipped ray's final bracket ``[lo, hi]``:
        ``"inside"`` (``lo``, a point that passed) or ``"midpoint"`` (``(lo + hi) / 2``, WireX's
        line search).

    Returns
    -------
    radius, clipped, decided
        (n_rays,) distance [m] (the last inside one, or the bracket's midpoint), (n_rays,)
        bool (the far end is inside: radius = length), (n_rays,) int16 index of the rejecting
        criterion (-1 when clipped or without ``decide``).

    Raises
    ------
    InvalidInputError
        ``tol`` or ``length`` not a finite length > 0, a centre outside the set, or an unknown ``vertex``.
    """
    tol, length = positive_length("tol", tol), positive_length("length", length)
    if vertex not in VERTICES:
        raise InvalidInputError("vertex", vertex, f"one of {list(VERTICES)}")
    if not bool(np.asarray(inside(centre[None]))[0]):
        raise InvalidInputError("centre", centre.tolist(), "a point inside the workspace (the rays'"
                                " origin must pass every criterion)")
    n = len(directions)
    lo, hi = np.zeros(n), np.full(n, length)
    clipped = np.asarray(inside(centre + length * directions), bool)
    lo[clipped] = length
    live = ~clipped
    while np.any(live & (hi - lo > tol)):
        idx = np.flatnonzero(live & (hi - lo > tol))
        mid = 0.5 * (lo[idx] + hi[idx])
        ok = np.asarray(inside(centre + mid[:, None] * directions[idx]), bool)
        lo[idx[ok]] = mid[ok]
        hi[idx[~ok]] = mid[~ok]
    decided = np.full(n, -1, np.int16)
    if decide is not None and np.any(~clipped):
        out = np.flatnonzero(~clipped)
        decided[out] = np.asarray(decide(centre + hi[out, None] * directions[out]))
    radius = lo if vertex == "inside" else np.where(clipped, lo, 0.5 * (lo + hi))
    return radius, clipped, decided
