r"""Baseline (c): the eight_cable workspace map, pose by pose, without cdpr.

Written from docs/model.md sections 2.2, 2.3, 2.5 and 2.7 (no cdpr import). At each pose of EE1
``[O'(3), R(9, column-major)]`` and EE2's target ``lE``:

1. inverse kinematics and wrench matrix of the ordinary cables (eq. 3):
   ``u_i = (a_i - O' - R b_i)/|.|``, column ``[u_i; (R b_i) x u_i]``;
2. the actuator's inverse equilibrium (section 2.5, mode ``inverse``): ``D = E + lE V`` is known,
   so ``tA = F_enc + kA (|CA| - lA0)`` and ``tD = EA_D (|CD|/lD0 - 1)`` are functions of C, and
   Newton runs on ``(C, tB)`` over the force balance at C (r0-r2) and EE2's rod balance (r6);
   ``lB0 = |BC| / (1 + tB/EA_B)`` follows (r3);
3. the wrench on EE1 (eqs. 33-36): its weight ``[m_1 g; (R c) x m_1 g]`` plus EE2's push at D,
   ``f = tD u_DC + m_2 g``, ``[f; (D - O') x f]``; the spring branch is a column
   ``[u_AC; (A - O') x u_AC]`` with its tension fixed at ``tA``;
4. the verdict: the actuator's checks (converged, ``tB > 0``, ``tD > 0``, ``lA - lA0`` inside
   the spring's range, ``0 <= lE <=`` rod length, D below C (eq. 6), ``(D - E).(D - C) > 0``
   (eq. 29), the rod pointing down) and the cables' feasible segment with its capacity margin
   (:mod:`baselines.tensions`).

Two versions: numpy vectorised over all poses (a batched 4 x 4 Newton with its analytic
Jacobian, from the nominal pose's solution moved with EE1), and one compiled CasADi Function per
pose (fast_newton on the same 4 x 4 system, the wrench and the segment in one C call).
"""

from __future__ import annotations

import time
from typing import Any

import casadi as ca
import numpy as np

from baselines.common import compile_function
from baselines.tensions import segment_numpy, segment_sx

NEWTON_TOL = 1e-12  # [N] force and rod balance
NEWTON_STEPS = 12  # Newton from a warm guess converges in 3-5; the rest are failures


def _rot(P: np.ndarray) -> np.ndarray:
    return P[:, 3:].reshape(-1, 3, 3).transpose(0, 2, 1)  # column-major -> R (N, 3, 3)


def cable_wrench(P: np.ndarray, cables: dict) -> np.ndarray:
    """Wrench matrices (N, 6, n) of the ordinary cables at poses P (eq. 3)."""
    O, R = P[:, :3], _rot(P)
    p = np.einsum("nij,cj->nci", R, cables["attachment"])
    v = cables["anchor"][None] - O[:, None] - p
    u = v / np.linalg.norm(v, axis=2, keepdims=True)
    return np.concatenate([u, np.cross(p, u)], axis=2).transpose(0, 2, 1)


def _central(P: np.ndarray) -> int:
    """Index of the pose whose position is nearest the mean position (the first guess's pose)."""
    return int(np.argmin(np.linalg.norm(P[:, :3] - P[:, :3].mean(axis=0), axis=1)))


def _balance(C, tB, B, A, D, V, a):
    """Residuals (N, 4) [N] and Jacobian (N, 4, 4) of the inverse system in (C, tB)."""
    I3 = np.eye(3)

    def branch(X):
        v = X - C
        L = np.linalg.norm(v, axis=1, keepdims=True)
        u = v / L
        return u, L, (I3 - u[:, :, None] * u[:, None, :]) / L[:, :, None]

    uB, _, PB = branch(B)
    uA, lA, PA = branch(A)
    uD, lD, PD = branch(D)
    tA = a["F_enc"] + a["kA"] * (lA - a["lA0"])
    tD = a["EA_D"] * (lD / a["lD0"] - 1)
    uu = lambda u: u[:, :, None] * u[:, None, :]  # noqa: E731
    F = tB[:, None] * uB + tA * uA + tD * uD + a["mass_C"] * a["g"]
    rod = np.einsum("ni,ni->n", -tD * uD + a["mass_EE2"] * a["g"], V)
    dF = (-tB[:, None, None] * PB - a["kA"] * uu(uA) - tA[:, :, None] * PA
          - a["EA_D"] / a["lD0"] * uu(uD) - tD[:, :, None] * PD)
    J = np.zeros((len(C), 4, 4))
    J[:, :3, :3], J[:, :3, 3] = dF, uB
    J[:, 3, :3] = -np.einsum("ni,nij->nj", V, -a["EA_D"] / a["lD0"] * uu(uD) - tD[:, :, None] * PD)
    return np.column_stack([F, rod]), J, dict(lA=lA[:, 0], tA=tA[:, 0], tD=tD[:, 0], uA=uA, uD=uD)


def actuator_inverse(P: np.ndarray, lE: float, a: dict, guess: tuple | None = None
                     ) -> dict[str, np.ndarray]:
    """The actuator's inverse equilibrium at N poses by a batched Newton (numpy)."""
    O, R = P[:, :3], _rot(P)
    A = O + R @ a["A"]
    E = O + R @ a["E"]
    V = R @ a["rod_axis"]
    V /= np.linalg.norm(V, axis=1, keepdims=True)
    D = E + lE * V
    B = np.broadcast_to(a["B"], A.shape)
    if guess is None:  # the nominal geometry: C at lD0 above D towards B, tB of EE2's weight
        u = B - D
        C = D + a["lD0"] * u / np.linalg.norm(u, axis=1, keepdims=True)
        tB = np.full(len(P), a["mass_EE2"] * np.linalg.norm(a["g"]))
    else:  # (C in {M} [m], tB [N]) moved with EE1
        C, tB = O + R @ guess[0], np.full(len(P), guess[1])
    C, tB = C.copy(), tB.copy()
    act = np.arange(len(P))  # rows still iterating
    for _ in range(NEWTON_STEPS):
        r, J, _ = _balance(C[act], tB[act], B[act], A[act], D[act], V[act], a)
        go = ~(np.max(np.abs(r), axis=1) <= NEWTON_TOL) & np.isfinite(r).all(axis=1)
        go[go] &= np.abs(np.linalg.det(J[go])) > 1e-300
        act, r, J = act[go], r[go], J[go]
        if not act.size:
            break
        step = np.linalg.solve(J, -r[..., None])[..., 0]
        C[act] += step[:, :3]
        tB[act] += step[:, 3]
    r, _, s = _balance(C, tB, B, A, D, V, a)
    lB0 = np.linalg.norm(B - C, axis=1) / (1 + tB / a["EA_B"])
    return dict(C=C, D=D, A=A, V=V, tB=tB, lB0=lB0, residual=np.max(np.abs(r), axis=1), **s)


def checks(st: dict, lE: float, a: dict) -> np.ndarray:
    """The actuator's verdict per pose (docs/model.md 2.5, validity checks; rod down, eq. 6)."""
    x = st["lA"] - a["lA0"]
    return ((st["residual"] <= 1e-9) & np.isfinite(st["residual"]) & (st["tB"] > 0)
            & (st["tD"] > 0) & (x >= a["spring_range"][0]) & (x <= a["spring_range"][1])
            & (0 <= lE <= a["rod_length"]) & (st["D"][:, 2] < st["C"][:, 2])
            & (np.einsum("ni,ni->n", st["D"] - st["E"], st["D"] - st["C"]) > 0)
            & (st["V"] @ a["g"] > 0))


def map_numpy(P: np.ndarray, lE: float, a: dict, cables: dict, platform: dict,
              tol: float = 1e-7) -> dict[str, Any]:
    """Verdict and margin of N poses, numpy vectorised (one call for all poses).

    Parameters
    ----------
    P
        Poses (N, 12) ``[O', R column-major]``.
    lE
        EE2's target on the rod [m].
    a, cables
        :func:`baselines.common.actuator_params` and :func:`baselines.common.cable_params`
        (scalars as plain floats or 1-element arrays).
    platform
        ``{"mass": m_1 [kg], "center_of_mass": c (3,) [m] in {M}}``.

    Returns
    -------
    dict
        ``feasible`` (N,) bool, ``margin`` (N,) [N] (NaN where the actuator fails), ``lB0`` (N,)
        [m], ``seconds``.
    """
    t0 = time.perf_counter()
    with np.errstate(invalid="ignore", divide="ignore"):  # failed poses: NaN, judged below
        out = _map_numpy(P, lE, a, cables, platform, tol)
    seconds = time.perf_counter() - t0
    return {**out, "seconds": seconds, "per_pose": seconds / len(P)}


def _map_numpy(P: np.ndarray, lE: float, a: dict, cables: dict, platform: dict,
               tol: float) -> dict[str, Any]:
    a = {k: (v if np.ndim(v) == 0 or np.size(v) > 1 else float(np.ravel(v)[0])) for k, v in a.items()}
    a["g"] = np.asarray(a["g"], float)
    O, R = P[:, :3], _rot(P)
    c = _central(P)  # the pose nearest the grid's centre from geometry, then moved with EE1
    nominal = actuator_inverse(P[c:c + 1], lE, a)
    guess = (R[c].T @ (nominal["C"][0] - O[c]), nominal["tB"][0])
    st = actuator_inverse(P, lE, a, guess)
    st["E"] = O + R @ a["E"]
    ok = checks(st, lE, a)
    Wc = cable_wrench(P, cables)
    uAC = -st["uA"]
    col = np.concatenate([uAC, np.cross(st["A"] - O, uAC)], axis=1)
    W = np.concatenate([Wc, col[:, :, None]], axis=2)
    f1 = platform["mass"] * a["g"]
    f2 = st["tD"][:, None] * -st["uD"] + a["mass_EE2"] * a["g"]
    w = np.concatenate([f1 + f2, np.cross(R @ platform["center_of_mass"], f1)
                        + np.cross(st["D"] - O, f2)], axis=1)
    seg = segment_numpy(W, w, cables["tmin"], cables["tmax"], [W.shape[2] - 1], st["tA"][:, None],
                        tol=tol)
    return {"feasible": ok & seg["feasible"], "margin": np.where(ok, seg["margin"], np.nan),
            "lB0": st["lB0"]}


def pose_function(lE: float, a: dict, cables: dict, platform: dict, compiled: bool = True
                  ) -> ca.Function:
    """``(pose (12), guess (4): C in {M} [m], tB [N]) -> (ok, margin, lB0, C_M, tB)``, one C call.

    The robot's numbers and ``lE`` are constants of the Function: IK, the actuator's inverse
    (fast_newton, 4 x 4), its checks, the wrench and the segment's verdict and margin.
    """
    a = {k: (np.asarray(v, float) if np.size(v) > 1 else float(np.ravel(v)[0])) for k, v in a.items()}
    pose, z, gM = ca.SX.sym("pose", 12), ca.SX.sym("z", 4), ca.SX.sym("guess", 4)
    O, R = pose[0:3], ca.reshape(pose[3:12], 3, 3)
    A, E = O + R @ a["A"], O + R @ a["E"]
    V = R @ a["rod_axis"]
    V = V / ca.norm_2(V)
    D = E + lE * V
    C, tB = z[0:3], z[3]
    lB, lA, lD = ca.norm_2(a["B"] - C), ca.norm_2(A - C), ca.norm_2(D - C)
    uA, uD = (A - C) / lA, (D - C) / lD
    tA = a["F_enc"] + a["kA"] * (lA - a["lA0"])
    tD = a["EA_D"] * (lD / a["lD0"] - 1)
    g = ca.DM(a["g"])
    res = ca.vertcat(tB * (a["B"] - C) / lB + tA * uA + tD * uD + a["mass_C"] * g,
                     ca.dot(-tD * uD + a["mass_EE2"] * g, V))
    rf = ca.rootfinder("rf", "fast_newton", {"x": z, "p": pose, "g": res},
                       {"abstol": NEWTON_TOL, "max_iter": NEWTON_STEPS, "error_on_fail": False})
    # the wrench and the verdict at a solved state z
    p = [R @ ca.DM(b) for b in cables["attachment"]]
    cols = []
    for anchor, pi in zip(cables["anchor"], p, strict=True):
        v = ca.DM(anchor) - O - pi
        u = v / ca.norm_2(v)
        cols.append(ca.vertcat(u, ca.cross(pi, u)))
    cols.append(ca.vertcat(-uA, ca.cross(A - O, -uA)))
    W = ca.horzcat(*cols)
    f1 = platform["mass"] * g
    f2 = -tD * uD + a["mass_EE2"] * g
    w = ca.vertcat(f1 + f2, ca.cross(R @ ca.DM(platform["center_of_mass"]), f1) + ca.cross(D - O, f2))
    _, _, _, margin = segment_sx(W, w, tA, ca.DM(cables["tmin"]), ca.DM(cables["tmax"]),
                                 [len(cables["anchor"])])
    x = lA - a["lA0"]
    ok = ca.logic_and(ca.norm_inf(res) <= 1e-9, tB > 0)
    for cond in (tD > 0, x >= a["spring_range"][0], x <= a["spring_range"][1],
                 D[2] < C[2], ca.dot(D - E, D - C) > 0, ca.dot(V, g) > 0):
        ok = ca.logic_and(ok, cond)
    ok = ca.logic_and(ok, 0 <= lE <= a["rod_length"])
    post = ca.Function("post", [z, pose], [ok, margin, lB / (1 + tB / a["EA_B"]), R.T @ (C - O)])
    # MX: guess moved with EE1, solve, judge
    pm, gm = ca.MX.sym("pose", 12), ca.MX.sym("guess", 4)
    Om, Rm = pm[0:3], ca.reshape(pm[3:12], 3, 3)
    zs = rf(ca.vertcat(Om + Rm @ gm[0:3], gm[3]), pm)
    okm, mm, lBm, CM = post(zs, pm)
    fn = ca.Function("baseline_map_pose", [pm, gm], [okm, mm, lBm, ca.vertcat(CM, zs[3])])
    del gM
    return compile_function(fn) if compiled else fn


def map_compiled(P: np.ndarray, lE: float, a: dict, cables: dict, platform: dict,
                 compiled: bool = True) -> dict[str, Any]:
    """:func:`map_numpy`'s verdict and margin from :func:`pose_function`, one call per pose.

    Each pose starts from the central pose's solution in EE1's frame (solved from the geometric
    guess of :func:`actuator_inverse`, untimed), as the numpy version. Returns ``feasible``,
    ``margin`` (NaN where the actuator fails), ``lB0``, ``seconds``, ``per_pose``.
    """
    fn = pose_function(lE, a, cables, platform, compiled)
    an = {k: (v if np.ndim(v) == 0 or np.size(v) > 1 else float(np.ravel(v)[0])) for k, v in a.items()}
    an["g"] = np.asarray(an["g"], float)
    c = _central(P)
    nominal = actuator_inverse(P[c:c + 1], lE, an)
    R0 = _rot(P[c:c + 1])[0]
    guess = np.concatenate([R0.T @ (nominal["C"][0] - P[c, :3]), nominal["tB"]])
    pose = np.zeros(12)
    outs = [np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(4)]
    buf, trigger = fn.buffer()
    buf.set_arg(0, memoryview(pose))
    buf.set_arg(1, memoryview(guess))
    for k, arr in enumerate(outs):
        buf.set_res(k, memoryview(arr))
    n = len(P)
    ok, margin, lB0 = np.empty(n, bool), np.empty(n), np.empty(n)
    t0 = time.perf_counter()
    for i in range(n):
        pose[:] = P[i]
        trigger()
        ok[i], margin[i], lB0[i] = outs[0][0], outs[1][0], outs[2][0]
    seconds = time.perf_counter() - t0
    return {"feasible": ok & (margin >= -1e-7), "margin": np.where(ok, margin, np.nan),
            "lB0": lB0, "seconds": seconds, "per_pose": seconds / n}
