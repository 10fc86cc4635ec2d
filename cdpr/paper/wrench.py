r"""The paper's wrench resolution of the compliant actuator (Section 6, eqs. 30-39).

At one state (points B, A, C, D and the rod direction V in {F}), the force triangle at the massless
node C (Hypothesis 2, eq. 30) gives the tensions tB and tD from the sensor's tA, EE2's balance
along the rod gives the paper's check tC (eqs. 35-39), and EE2 pushes on EE1 through the
frictionless rod with the wrench of eq. 36. Used by the root selection of
:mod:`cdpr.paper.geometry` and by the scheme of :mod:`cdpr.paper.scheme` (which re-exports it).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["WrenchSolution", "wrench_resolution"]


def unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


@dataclass(frozen=True)
class WrenchSolution:
    """Wrench resolution at one state (Section 6); SI units."""

    tension_B: float  #: tension of B-C from the force triangle at C (eq. 30) [N]
    tension_D: float  #: tension of C-D from the force triangle at C (eq. 30) [N]
    triangle_residual: float  #: force balance at C left by the least squares (out of Pi) [N]
    tension_C_rod: float  #: tC = G_L / cos(CD, ED), EE2's balance along the rod (eq. 39) [N]
    rod_check: float  #: tension_C_rod - tension_D: the paper's rod-balance misfit [N]
    rod_residual: float  #: (tD u_DC + m2 g) . V: EE2's balance along the rod with tD [N]
    wrench_EE2: np.ndarray  #: EE2 on EE1 (eq. 36): force [N], moment about O' [N m], (6,)


def wrench_resolution(
    B: Any, A: Any, C: Any, D: Any, V: Any, tension_A: float, weight_EE2: Any, origin: Any
) -> WrenchSolution:
    r"""Tensions from the force triangle at C and EE2's wrench on EE1 (eqs. 30-39).

    .. math:: t_B \hat{u}_{CB} + t_D \hat{u}_{CD} + t_A \hat{u}_{CA} = 0 \quad (eq.\ 30)

    solved for ``tB, tD`` by least squares on its three components (the three forces are coplanar
    for a massless C, Hypothesis 2, so the residual is the out-of-plane part).

    Parameters
    ----------
    B, A, C, D, V
        Points in {F} [m]; unit rod direction V in {F} (E towards D).
    tension_A, weight_EE2
        Sensor branch tension tA [N] (eq. 4 + encoder pull); EE2's weight ``m2 g`` in {F} [N].
    origin
        O' in {F} [m], the point the moment of eq. 36 is taken about.

    Returns
    -------
    WrenchSolution

    """
    B, A, C, D, V, G, O_ = (np.asarray(x, dtype=float) for x in (B, A, C, D, V, weight_EE2, origin))
    u_CB, u_CD, u_CA = unit(B - C), unit(D - C), unit(A - C)
    M = np.column_stack([u_CB, u_CD])
    t, *_ = np.linalg.lstsq(M, -tension_A * u_CA, rcond=None)  # eq. 30
    tB, tD = float(t[0]), float(t[1])
    tri = float(np.linalg.norm(M @ t + tension_A * u_CA))
    G_L = float(G @ V)  # eq. 37: weight along the rod (E towards D)
    cos_CD_ED = float(u_CD @ V)  # eq. 39: cos(CD, ED), ED along V
    tC = G_L / cos_CD_ED if cos_CD_ED != 0.0 else np.inf  # eqs. 35, 39
    F = G + tD * (-u_CD)  # weight + cable pull on EE2
    F_T = F - (F @ V) * V  # eqs. 36-38: the frictionless rod only takes the perpendicular part
    wrench = np.concatenate([F_T, np.cross(D - O_, F_T)])  # eq. 36, moment about O'
    return WrenchSolution(tB, tD, tri, float(tC), float(tC - tD), float(F @ V), wrench)
