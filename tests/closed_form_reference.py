"""Independent numpy closed forms (Pott's and the improved one), the oracle of their tests.

Written from the definitions (numpy's pseudo-inverse; the improved one as WireX's recursion:
the largest violation fixed at its bound, the rest solved again while redundant), not from
cdpr's batched code.
"""

from __future__ import annotations

import numpy as np


def pott_closed_form(W, w, lo, hi):
    """Independent: the pseudo-inverse formula, numpy's pinv."""
    tm = (lo + hi) / 2
    return tm - np.linalg.pinv(W) @ (w + W @ tm)


def improved_closed_form(W, w, lo, hi):
    """Independent: WireX's recursion written from its definition (remove the worst cable)."""
    t = pott_closed_form(W, w, lo, hi)
    v = np.maximum(lo - t, t - hi)
    if v.max() <= 1e-9:
        return t, True
    if W.shape[1] == W.shape[0]:
        return t, False
    j = int(np.argmax(v))
    tj = lo[j] if t[j] < lo[j] else hi[j]
    keep = np.arange(W.shape[1]) != j
    tr, ok = improved_closed_form(W[:, keep], w + W[:, j] * tj, lo[keep], hi[keep])
    out = np.empty(W.shape[1])
    out[keep], out[j] = tr, tj
    return out, ok
