r"""Baseline (d): the tension QP as one raw ``qpsolvers.solve_qp`` call per pose (no cdpr import).

Written from docs/model.md section 2.3: eliminate the fixed tensions (``W_F t_F = b``,
``b = -(w + W_K tau*)``), then

.. math:: \min_{t_F} \tfrac12 \lVert t_F - t_{ref}\rVert^2 \quad\text{s.t.}\quad W_F t_F = b,\
          t_{min} \le t_F \le t_{max}

(``t_ref = 0``: minimum norm), sent as it stands to the backend (``P = I``, ``q = -t_ref``, no
scaling, the backend's own options unless given). The answer is the backend's, unchecked: the
floor of the QP path.
"""

from __future__ import annotations

import time
import warnings
from typing import Any

import numpy as np
import qpsolvers


def qp_raw(W: np.ndarray, w: np.ndarray, tmin: np.ndarray, tmax: np.ndarray, fixed: Any = (),
           tau: np.ndarray | None = None, *, solver: str = "daqp", reference: Any = None,
           **options: Any) -> dict[str, Any]:
    """The QP of N poses, one ``solve_qp`` call each.

    Parameters
    ----------
    W, w
        Wrench matrices (N, 6, m) and external wrenches (N, 6) [N, N m].
    tmin, tmax
        Bounds of the free cables (f,) or (N, f) [N].
    fixed, tau
        Indices of the fixed tensions and their values (N, k) [N] (none by default).
    solver, options
        The qpsolvers backend and its options.
    reference
        ``t_ref`` of the free cables (f,) [N]; None: minimum norm.

    Returns
    -------
    dict
        ``t`` (N, f) the backend's tensions (NaN where it returned none), ``seconds`` (the loop,
        elimination included), ``per_pose``.
    """
    N, _, m = W.shape
    fixed = [int(j) for j in np.atleast_1d(fixed)] if np.size(fixed) else []
    free = [j for j in range(m) if j not in fixed]
    f = len(free)
    tau = np.zeros((N, 0)) if tau is None else np.asarray(tau, float).reshape(N, -1)
    lo, hi = np.broadcast_to(tmin, (N, f)), np.broadcast_to(tmax, (N, f))
    P = np.eye(f)
    q = np.zeros(f) if reference is None else -np.asarray(reference, float)
    T = np.full((N, f), np.nan)
    t0 = time.perf_counter()
    with warnings.catch_warnings():  # sparse backends warn that they convert the dense arrays
        warnings.simplefilter("ignore")
        for i in range(N):
            b = -(w[i] + W[i][:, fixed] @ tau[i])
            x = qpsolvers.solve_qp(P, q, A=W[i][:, free], b=b, lb=lo[i], ub=hi[i], solver=solver,
                                   **options)
            if x is not None:
                T[i] = x
    seconds = time.perf_counter() - t0
    return {"t": T, "seconds": seconds, "per_pose": seconds / N}
