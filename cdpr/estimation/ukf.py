"""Unscented Kalman filter on the same quasi-static model and readings as the EKF.

Same state ``x = [lB0, e, b]``, random walk, readings and outputs as
:class:`cdpr.estimation.ekf.QuasiStaticEKF` (see there); only the update differs. The seven
sigma points ``x``, ``x +- sqrt(n + kappa) L_i`` (``P- = L L^T``, n = 3, Julier's ``kappa = 3 - n
= 0``; weights ``kappa / (n + kappa)`` and ``1 / (2 (n + kappa))``; without an offset the two
points along b coincide with ``x``, and the five others are the two-state filter's with
``kappa = 1``) are each solved exactly on the model
(the predict rootfinder for ``lE_static(lB0)``, the fixed-lE rootfinder for ``lA``, C and the
tensions), with no Jacobian. The outputs are conditioned on the innovation jointly with the state:
``y+ = y_mean + P_yz S^-1 nu``, ``P_yy+ = P_yy - P_yz S^-1 P_yz^T``. The readings pass the same
innovation gate (:mod:`cdpr.estimation.gating`): with the mask ``M`` of the readings used and
``S_used = M S' M + I - M``, ``K = P_xz M S_used^-1``, so a rejected reading moves nothing.
"""

from __future__ import annotations

import casadi as ca

from cdpr.estimation.ekf import QuasiStaticEKF, step_function
from cdpr.estimation.gating import gate, used_innovation

__all__ = ["QuasiStaticUKF"]

#: State dimension ``[lB0, e, b]`` and Julier's scaling for a Gaussian: n + kappa = 3.
_N, _KAPPA = 3, 0.0


class QuasiStaticUKF(QuasiStaticEKF):
    """UKF on the quasi-static model, fusing the motor encoder's lB0 and the sensor's lA.

    Parameters are those of :class:`~cdpr.estimation.ekf.QuasiStaticEKF`; :meth:`run` is
    inherited (one compiled step Function per update), and so is :attr:`step`, built here by the
    unscented update.
    """

    kind = "ukf"

    def _step(self) -> ca.Function:
        rf_p = self.model.rootfinder("predict", "fast_newton")
        rf_f = self.fixed_rootfinder
        lin = self.linearisation
        x, z = ca.MX.sym("x", 3), ca.MX.sym("z", 2)
        P = ca.MX.sym("P", 3, 3)
        guess, pose = ca.MX.sym("guess", 7), ca.MX.sym("pose", 12)
        Pm = P + ca.diag(ca.DM(self.Q))
        l11 = ca.sqrt(Pm[0, 0])  # Cholesky factor of the 3 x 3 prior
        l21, l31 = Pm[1, 0] / l11, Pm[2, 0] / l11
        l22 = ca.sqrt(Pm[1, 1] - l21**2)
        l32 = (Pm[2, 1] - l31 * l21) / l22
        l33 = ca.sqrt(ca.fmax(0, Pm[2, 2] - l31**2 - l32**2))  # 0 without an offset
        c = ca.sqrt(_N + _KAPPA)
        cols = [ca.vertcat(l11, l21, l31), ca.vertcat(0, l22, l32), ca.vertcat(0, 0, l33)]
        points = [x] + [x + c * v for v in cols] + [x - c * v for v in cols]
        weights = [_KAPPA / (_N + _KAPPA)] + [1 / (2 * (_N + _KAPPA))] * (2 * _N)
        hs, ys, ys_centre = [], [], None
        for chi in points:
            yp = rf_p(guess, ca.vertcat(pose, chi[0]))
            ys_centre = yp if ys_centre is None else ys_centre
            lE = yp[3] + chi[1]
            yf = rf_f(ca.vertcat(yp[0:3], yp[4:7]), ca.vertcat(pose, lE, chi[0]))
            hs.append(ca.vertcat(chi[0], yf[5] + chi[2]))
            ys.append(lin(yp, yf, lE, chi[0], pose)[0])
        zm = sum(w * h for w, h in zip(weights, hs, strict=True))
        ym = sum(w * y for w, y in zip(weights, ys, strict=True))
        dz = [h - zm for h in hs]
        dx = [chi - x for chi in points]
        dy = [y - ym for y in ys]
        R = ca.diag(ca.DM(self.R))
        Sm = sum(w * ca.mtimes(d, d.T) for w, d in zip(weights, dz, strict=True)) + R
        Pxz = sum(w * ca.mtimes(a, b.T) for w, a, b in zip(weights, dx, dz, strict=True))
        Pyz = sum(w * ca.mtimes(a, b.T) for w, a, b in zip(weights, dy, dz, strict=True))
        Pyy = sum(w * ca.mtimes(a, a.T) for w, a in zip(weights, dy, strict=True))
        nu = z - zm
        use, S_used, _, d, gated = gate(nu, Sm, self.gamma, self.outliers)
        M = ca.diag(use)
        Si = ca.mtimes([M, ca.inv(S_used), M])  # zero rows and columns for rejected readings
        nu_used = used_innovation(nu, use)
        K = ca.mtimes(Pxz, Si)
        xn = x + ca.mtimes(K, nu_used)
        Pn = Pm - ca.mtimes([Pxz, Si, Pxz.T])
        Pn = 0.5 * (Pn + Pn.T)
        yn = ym + ca.mtimes([Pyz, Si, nu_used])
        sig = ca.sqrt(ca.fmax(0, ca.diag(Pyy - ca.mtimes([Pyz, Si, Pyz.T]))))
        nis = ca.mtimes([nu.T, ca.inv(Sm), nu])
        return step_function("ukf_step", [x, P, z, guess, pose],
                             [xn, Pn, yn, sig, ys_centre, nis, d, gated])
