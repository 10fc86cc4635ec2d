"""Baseline (a): the compliant actuator's equilibrium as a compiled CasADi rootfinder.

Written from docs/model.md section 2.5 (no cdpr import): the state
``x = [C(3), lE, tB, tD, lA, lB0]``, EE1's pose ``[O'(3), R(9, column-major)]`` and the seven
residuals

- r0-r2 (force balance at C): ``tB u_CB + tA u_CA + tD u_CD + m_C g = 0``, with
  ``tA = F_enc + kA (lA - lA0)`` (eq. 4 plus the encoder's pull);
- r3, r4 (elastic laws, eq. 32): ``|BC| - lB0 (1 + tB/EA_B) = 0``, ``|CD| - lD0 (1 + tD/EA_D) = 0``;
- r5 (sensor branch): ``|CA| - lA = 0``;
- r6 (EE2's balance along the frictionless rod): ``(tD u_DC + m_2 g) . V = 0``;

with ``A = O' + R A_M``, ``E = O' + R E_M``, ``V = R rod_axis``, ``D = E + lE V``. ``predict``
solves r0-r6 for ``C, lE, tB, tD, lA`` given ``lB0``; ``estimate`` solves r0-r5 for
``C, lE, tB, tD`` given ``lA`` and ``lB0`` (r6 is then a check); ``inverse`` solves r0-r6 for
``C, tB, tD, lA, lB0`` given ``lE``. The rootfinder is CasADi's ``fast_newton`` (absolute
tolerance 1e-12), generated as C and compiled by the system compiler, and called in a warm loop
(each sample from the previous solution) through preallocated buffers: the floor a competent
user reaches without cdpr.
"""

from __future__ import annotations

import time
from typing import Any

import casadi as ca
import numpy as np

from baselines.common import NQ, compile_function, param_vector, split_params

#: unknowns (indices into x) and equations (indices into r) of each mode (docs/model.md 2.5)
MODES = {
    "predict": ((0, 1, 2, 3, 4, 5, 6), (0, 1, 2, 3, 4, 5, 6)),
    "estimate": ((0, 1, 2, 3, 4, 5), (0, 1, 2, 3, 4, 5)),
    "inverse": ((0, 1, 2, 4, 5, 6, 7), (0, 1, 2, 3, 4, 5, 6)),
}


def residual(x: Any, pose: Any, q: Any) -> Any:
    """The seven residuals r0-r6 (N, N, N, m, m, m, N) at state ``x`` (8), pose (12), params ``q`` (23)."""
    p = split_params(q)
    O, R = pose[0:3], ca.reshape(pose[3:12], 3, 3)  # column-major, as the pose vector
    A, E = O + R @ p["A"], O + R @ p["E"]
    V = R @ p["rod_axis"]
    V = V / ca.norm_2(V)
    C, lE, tB, tD, lA, lB0 = x[0:3], x[3], x[4], x[5], x[6], x[7]
    D = E + lE * V
    lBC, lCA, lCD = ca.norm_2(p["B"] - C), ca.norm_2(A - C), ca.norm_2(D - C)
    tA = p["F_enc"] + p["kA"] * (lA - p["lA0"])
    force = (tB * (p["B"] - C) / lBC + tA * (A - C) / lCA + tD * (D - C) / lCD
             + p["mass_C"] * p["g"])
    rod = ca.dot(tD * (C - D) / lCD + p["mass_EE2"] * p["g"], V)
    return ca.vertcat(force, lBC - lB0 * (1 + tB / p["EA_B"]), lCD - p["lD0"] * (1 + tD / p["EA_D"]),
                      lCA - lA, rod)


def residual_function() -> ca.Function:
    """``(x (8), pose (12), q (23)) -> r (7)``."""
    x, pose, q = ca.SX.sym("x", 8), ca.SX.sym("pose", 12), ca.SX.sym("q", NQ)
    return ca.Function("baseline_residual", [x, pose, q], [residual(x, pose, q)])


def solver(mode: str, compiled: bool = True) -> ca.Function:
    """``(z0, given, pose, q) -> z``: fast_newton on the mode's square system, C-compiled."""
    unknowns, eqs = MODES[mode]
    given_idx = [i for i in range(8) if i not in unknowns]
    z, g = ca.SX.sym("z", len(unknowns)), ca.SX.sym("given", len(given_idx))
    pose, q = ca.SX.sym("pose", 12), ca.SX.sym("q", NQ)
    x = [None] * 8
    for k, i in enumerate(unknowns):
        x[i] = z[k]
    for k, i in enumerate(given_idx):
        x[i] = g[k]
    r = residual(ca.vertcat(*x), pose, q)[list(eqs)]
    par = ca.vertcat(g, pose, q)
    rf = ca.rootfinder("rf", "fast_newton", {"x": z, "p": par, "g": r},
                       {"abstol": 1e-12, "max_iter": 50, "error_on_fail": False})
    z0, gp = ca.MX.sym("z0", len(unknowns)), ca.MX.sym("given", len(given_idx))
    pp, qp = ca.MX.sym("pose", 12), ca.MX.sym("q", NQ)
    f = ca.Function(f"baseline_{mode}", [z0, gp, pp, qp], [rf(z0, ca.vertcat(gp, pp, qp))])
    return compile_function(f) if compiled else f


def crude_guess(mode: str, given: np.ndarray, pose: np.ndarray, params: dict) -> np.ndarray:
    """A first guess from geometry alone: EE2 mid-rod (or at lE), C at lD0 above D towards B."""
    O, R = pose[:3], pose[3:].reshape(3, 3, order="F")
    V = R @ params["rod_axis"]
    V = V / np.linalg.norm(V)
    lE = float(given[0]) if mode == "inverse" else 0.5 * float(params["rod_length"][0])
    D = O + R @ params["E"] + lE * V
    u = params["B"] - D
    C = D + float(params["lD0"][0]) * u / np.linalg.norm(u)
    lA = np.linalg.norm(O + R @ params["A"] - C)
    t = float(params["mass_EE2"][0]) * np.linalg.norm(params["g"])
    lB0 = np.linalg.norm(params["B"] - C)
    x = np.array([*C, lE, t, t, lA, lB0])
    return x[list(MODES[mode][0])]


def warm_ramp(params: dict, pose: np.ndarray, lB0: np.ndarray, lA: np.ndarray | None = None,
              guess: np.ndarray | None = None, compiled: bool = True) -> dict[str, Any]:
    """Solve ``predict`` (``lA`` None) or ``estimate`` along ``lB0``, each sample warm from the last.

    Parameters
    ----------
    params
        :func:`baselines.common.actuator_params` of the actuator.
    pose
        EE1's pose vector (12,).
    lB0, lA
        Winch lengths [m] (N,) and, for ``estimate``, sensor readings [m] (N,).
    guess
        Unknowns of the first sample; default :func:`crude_guess` (predict), or for estimate
        the predicted state at the first ``lB0`` (the crude guess can reach a false root with
        a pushing cable when lA is imposed).

    Returns
    -------
    dict
        ``x`` (N, 8) states ``[C, lE, tB, tD, lA, lB0]``, ``residual`` (N,) the largest solved
        residual, ``seconds`` (total wall time of the loop), ``per_sample`` [s].
    """
    mode = "predict" if lA is None else "estimate"
    f = solver(mode, compiled)
    q = param_vector(params)
    lB0 = np.asarray(lB0, float)
    G = lB0[:, None] if lA is None else np.column_stack([np.asarray(lA, float), lB0])  # x order
    n, nz = len(lB0), len(MODES[mode][0])
    if guess is None and mode == "estimate":
        guess = warm_ramp(params, pose, lB0[:1], compiled=compiled)["x"][0, :6]
    z = np.array(guess if guess is not None else crude_guess(mode, G[0], pose, params), float)
    g = np.zeros(G.shape[1])
    pose_in, q_in, out = np.array(pose, float), q.copy(), np.zeros(nz)
    buf, trigger = f.buffer()
    for k, arr in enumerate((z, g, pose_in, q_in)):
        buf.set_arg(k, memoryview(arr))
    buf.set_res(0, memoryview(out))
    Z = np.empty((n, nz))
    t0 = time.perf_counter()
    for k in range(n):
        g[:] = G[k]
        trigger()
        z[:] = out
        Z[k] = out
    seconds = time.perf_counter() - t0
    X = np.empty((n, 8))
    X[:, list(MODES[mode][0])] = Z
    X[:, [i for i in range(8) if i not in MODES[mode][0]]] = G
    res = residual_function()
    r = np.array([np.max(np.abs(np.asarray(res(x, pose, q)).ravel()[list(MODES[mode][1])]))
                  for x in X])
    return {"x": X, "residual": r, "seconds": seconds, "per_sample": seconds / n}


def warm_ramp_checked(params: dict, pose: np.ndarray, lB0: np.ndarray, lA: np.ndarray,
                      guess: np.ndarray | None = None, compiled: bool = True) -> dict[str, Any]:
    """The warm ``estimate`` loop of :func:`warm_ramp` plus, per sample, the consistent reading.

    The floor of an exact verdict on a reading (docs/model.md, estimation's rod balance): after
    each estimate, the full prediction system (r0-r6, lA free, the sample's lB0) is solved by the
    compiled ``fast_newton`` from the estimate's state with lA = the reading; its lA is the
    consistent reading, and the reading is judged by its distance to it.

    Returns
    -------
    dict
        As :func:`warm_ramp` (``x`` the estimates), plus ``lA_consistent`` (N,) [m] and
        ``consistent_residual`` (N,) the prediction system's largest residual at that root.
    """
    est, pred = solver("estimate", compiled), solver("predict", compiled)
    q = param_vector(params)
    lB0, lA = np.asarray(lB0, float), np.asarray(lA, float)
    G = np.column_stack([lA, lB0])
    n = len(lB0)
    if guess is None:
        guess = warm_ramp(params, pose, lB0[:1], compiled=compiled)["x"][0, :6]
    z, g, out = np.array(guess, float), np.zeros(2), np.zeros(6)
    y, b, yout = np.zeros(7), np.zeros(1), np.zeros(7)
    pose_in, q_in = np.array(pose, float), q.copy()
    buf_e, run_e = est.buffer()
    for k, arr in enumerate((z, g, pose_in, q_in)):
        buf_e.set_arg(k, memoryview(arr))
    buf_e.set_res(0, memoryview(out))
    buf_p, run_p = pred.buffer()
    for k, arr in enumerate((y, b, pose_in, q_in)):
        buf_p.set_arg(k, memoryview(arr))
    buf_p.set_res(0, memoryview(yout))
    Z, Y = np.empty((n, 6)), np.empty((n, 7))
    t0 = time.perf_counter()
    for k in range(n):
        g[:] = G[k]
        run_e()
        z[:] = out
        Z[k] = out
        y[:6] = out  # the prediction from the estimate's state, lA = the reading
        y[6] = g[0]
        b[0] = g[1]
        run_p()
        Y[k] = yout
    seconds = time.perf_counter() - t0
    X = np.column_stack([Z, G])
    res = residual_function()
    r = np.array([np.max(np.abs(np.asarray(res(x, pose, q)).ravel()[:6])) for x in X])
    rc = np.array([np.max(np.abs(np.asarray(res(np.r_[yk, bk], pose, q)).ravel()))
                   for yk, bk in zip(Y, lB0, strict=True)])
    return {"x": X, "residual": r, "lA_consistent": Y[:, 6], "consistent_residual": rc,
            "seconds": seconds, "per_sample": seconds / n}
