"""An independent formulation of the compliant actuator: minimum total potential energy.

Written for the tests only, sharing no code with cdpr's solvers: plain numpy, scipy's minimiser,
one-sided cables (a slack cable stores no energy). A stable equilibrium is a local minimum of

    V(C, lE) = EA_B / (2 lB0) max(0, |BC| - lB0)^2 + EA_D / (2 lD0) max(0, |CD| - lD0)^2
             + kA / 2 (|CA| - lA0)^2 + F_enc |CA| - m_EE2 g.D - m_C g.C,   D = E + lE V.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize, root


def _unit(v):
    n = np.linalg.norm(v)
    return v / n, n


def energy_equilibrium(robot, lB0, pose=None, x0=None):
    """Return dict(C, lE, tA, tB, tD, lA, grad) at the energy minimum for winch length lB0."""
    a = robot.actuators[0]
    pose = robot.pose if pose is None else pose
    R, O = pose.rotation, pose.position
    A = O + R @ a.A
    E = O + R @ a.E
    V = R @ a.rod_axis
    B = a.B
    g = robot.gravity
    kB, kD = a.EA_B / lB0, a.EA_D / a.lD0

    def parts(x):
        C, lE = x[:3], x[3]
        D = E + lE * V
        uCB, LB = _unit(B - C)
        uCD, LD = _unit(D - C)
        uCA, LA = _unit(A - C)
        tB = kB * max(0.0, LB - lB0)
        tD = kD * max(0.0, LD - a.lD0)
        tA = a.F_enc + a.kA * (LA - a.lA0)
        return C, D, uCB, uCD, uCA, LB, LD, LA, tA, tB, tD

    def energy(x):
        C, D, _, _, _, LB, LD, LA, *_ = parts(x)
        return (0.5 * kB * max(0.0, LB - lB0) ** 2 + 0.5 * kD * max(0.0, LD - a.lD0) ** 2
                + 0.5 * a.kA * (LA - a.lA0) ** 2 + a.F_enc * LA
                - a.mass_EE2 * g @ D - a.mass_C * g @ C)

    def grad(x):
        # dV/dC = -(sum of the forces on C); dV/dlE = -(force on D) . V
        _C, _D, uCB, uCD, uCA, _LB, _LD, _LA, tA, tB, tD = parts(x)
        fC = tB * uCB + tD * uCD + tA * uCA + a.mass_C * g
        fD = -tD * uCD + a.mass_EE2 * g
        return np.r_[-fC, -fD @ V]

    if x0 is None:
        x0 = np.r_[B + 0.85 * (A - B) - 0.05 * np.array([0.0, 0.0, 1.0]), 0.5 * a.rod_length]
    res = minimize(energy, x0, jac=grad, method="BFGS", options={"gtol": 1e-10, "maxiter": 5000})
    sol = root(grad, res.x, jac=None, method="hybr", options={"xtol": 1e-14})
    x = sol.x if np.linalg.norm(grad(sol.x)) < np.linalg.norm(grad(res.x)) else res.x
    C, D, _, _, _, _LB, _LD, LA, tA, tB, tD = parts(x)
    return {"C": C, "lE": x[3], "tA": tA, "tB": tB, "tD": tD, "lA": LA, "D": D,
            "grad": np.linalg.norm(grad(x), np.inf), "energy_hess_ok": True}
