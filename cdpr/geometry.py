"""Exact distances between segments, points, triangles and boxes, vectorised over leading axes.

Every function takes arrays ``(..., 3)`` [m] that broadcast against each other and returns the
smallest Euclidean distance [m] ``(...)``; a point is a segment with equal ends. They are the
geometry of the interference criteria (:mod:`cdpr.workspace.criteria`) and of the obstacles
(:mod:`cdpr.obstacles`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["box_edges", "segment_box_distance", "segment_distance", "segment_triangle_distance"]

_TINY = 1e-300


def segment_distance(p1: Any, q1: Any, p2: Any, q2: Any) -> np.ndarray:
    """Smallest distance [m] between segments ``p1-q1`` and ``p2-q2``, vectorised (..., 3).

    The closest points of two segments (Ericson, *Real-Time Collision Detection*, 5.1.9):
    the unconstrained line parameters clamped to [0, 1] in turn; degenerate (point) segments
    and parallel segments included.
    """
    p1, q1, p2, q2 = (np.asarray(a, dtype=float) for a in (p1, q1, p2, q2))
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a = (d1 * d1).sum(-1)
    e = (d2 * d2).sum(-1)
    f = (d2 * r).sum(-1)
    c = (d1 * r).sum(-1)
    b = (d1 * d2).sum(-1)
    tiny = 1e-300
    denom = a * e - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(denom > 1e-14 * np.maximum(a * e, tiny),
                     np.clip((b * f - c * e) / np.where(denom > 0, denom, 1.0), 0.0, 1.0), 0.0)
        s = np.where(e <= tiny, np.clip(-c / np.where(a > tiny, a, 1.0), 0.0, 1.0), s)
        s = np.where(a <= tiny, 0.0, s)
        t = np.where(e > tiny, (b * s + f) / np.where(e > tiny, e, 1.0), 0.0)
        # t outside [0, 1]: clamp it and recompute s for that end
        t_c = np.clip(t, 0.0, 1.0)
        s_new = np.where(a > tiny, np.clip((t_c * b - c) / np.where(a > tiny, a, 1.0), 0.0, 1.0),
                         0.0)
        s = np.where(t != t_c, s_new, s)
    c1 = p1 + s[..., None] * d1
    c2 = p2 + t_c[..., None] * d2
    return np.linalg.norm(c1 - c2, axis=-1)


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return (a * b).sum(-1)


def segment_triangle_distance(p: Any, q: Any, a: Any, b: Any, c: Any) -> np.ndarray:
    """Smallest distance [m] between segments ``p-q`` and triangles ``a b c``, vectorised (..., 3).

    Zero where the segment meets the triangle (Moeller-Trumbore, the segment's parameter in
    [0, 1]); otherwise the closest pair is on the triangle's edges (:func:`segment_distance`) or
    is a segment end over the triangle's interior (its distance to the plane). Triangles must not
    be degenerate (zero area).
    """
    p, q, a, b, c = (np.asarray(x, dtype=float) for x in (p, q, a, b, c))
    e1, e2, d = b - a, c - a, q - p
    n = np.cross(e1, e2)
    nn = np.linalg.norm(n, axis=-1)
    d00, d01, d11 = _dot(e1, e1), _dot(e1, e2), _dot(e2, e2)
    den = d00 * d11 - d01 * d01
    with np.errstate(divide="ignore", invalid="ignore"):
        h = np.cross(d, e2)
        det = _dot(e1, h)
        s = p - a
        ok = np.abs(det) > 1e-14 * np.linalg.norm(d, axis=-1) * nn
        f = 1.0 / np.where(ok, det, 1.0)
        u = f * _dot(s, h)
        qv = np.cross(s, e1)
        v = f * _dot(d, qv)
        t = f * _dot(e2, qv)
        hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t >= 0) & (t <= 1)
        best = np.minimum(np.minimum(segment_distance(p, q, a, b), segment_distance(p, q, b, c)),
                          segment_distance(p, q, c, a))
        for x in (p, q):  # an end over the interior: its distance to the plane
            w = x - a
            d20, d21 = _dot(w, e1), _dot(w, e2)
            bv = (d11 * d20 - d01 * d21) / den
            bw = (d00 * d21 - d01 * d20) / den
            inside = (bv >= 0) & (bw >= 0) & (bv + bw <= 1)
            best = np.where(inside, np.minimum(best, np.abs(_dot(w, n)) / nn), best)
    return np.where(hit, 0.0, best)


def box_edges(half: Any) -> np.ndarray:
    """The 12 edges (12, 2, 3) [m] of the box ``|x_i| <= half_i`` centred at the origin."""
    h = np.asarray(half, dtype=float)
    corners = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], float) * h
    pairs = [(i, j) for i in range(8) for j in range(i + 1, 8) if bin(i ^ j).count("1") == 1]
    return np.stack([corners[[i for i, _ in pairs]], corners[[j for _, j in pairs]]], axis=1)


def segment_box_distance(p: Any, q: Any, half: Any) -> np.ndarray:
    """Smallest distance [m] between segments ``p-q`` (..., 3) and the solid box ``|x_i| <= half_i``.

    The box is axis-aligned and centred at the origin (give the segments in the box's frame).
    Zero where the segment meets the box (slab test: the parameter intervals inside each pair of
    faces intersect within [0, 1]). Otherwise the squared distance of ``x(t) = p + t (q - p)``,
    ``sum_i max(|x_i| - half_i, 0)^2``, is convex and, between the parameters where a coordinate
    crosses a face's plane (at most six), a quadratic in t: its minimum on each such interval,
    clamped into it, is a candidate, and the smallest candidate's distance is the answer.
    """
    p, q = np.asarray(p, dtype=float), np.asarray(q, dtype=float)
    p, q = np.broadcast_arrays(p, q)
    h = np.asarray(half, dtype=float)
    d = q - p
    with np.errstate(divide="ignore", invalid="ignore"):
        flat = np.abs(d) <= 1e-15 * np.maximum(np.abs(p).max(-1, keepdims=True), 1.0)
        inv = 1.0 / np.where(flat, 1.0, d)
        t1, t2 = (-h - p) * inv, (h - p) * inv
        lo = np.where(flat, -np.inf, np.minimum(t1, t2)).max(-1)
        hi = np.where(flat, np.inf, np.maximum(t1, t2)).min(-1)
    inside_flat = np.all(~flat | (np.abs(p) <= h), axis=-1)
    hit = inside_flat & (np.maximum(lo, 0.0) <= np.minimum(hi, 1.0))
    # the pieces: breakpoints in [0, 1], sorted (a flat coordinate has none: 0 stands in)
    ts = np.concatenate([np.where(flat, 0.0, t1), np.where(flat, 0.0, t2),
                         np.zeros((*p.shape[:-1], 1)), np.ones((*p.shape[:-1], 1))], axis=-1)
    ts = np.sort(np.clip(ts, 0.0, 1.0), axis=-1)  # (..., 8)
    t_lo, t_hi = ts[..., :-1], ts[..., 1:]  # (..., 7)
    mid = 0.5 * (t_lo + t_hi)
    x_mid = p[..., None, :] + mid[..., None] * d[..., None, :]  # (..., 7, 3)
    side = np.where(x_mid > h, 1.0, np.where(x_mid < -h, -1.0, 0.0))  # the piece's active faces
    act = side != 0.0
    off = p[..., None, :] - side * h  # x_i - side_i h_i = off_i + t d_i on active coordinates
    dd = np.where(act, d[..., None, :] ** 2, 0.0).sum(-1)
    od = np.where(act, off * d[..., None, :], 0.0).sum(-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_star = np.where(dd > 0, -od / np.where(dd > 0, dd, 1.0), t_lo)
    t = np.clip(t_star, t_lo, t_hi)
    x = p[..., None, :] + t[..., None] * d[..., None, :]
    dist = np.linalg.norm(np.maximum(np.abs(x) - h, 0.0), axis=-1).min(-1)
    return np.where(hit, 0.0, dist)
