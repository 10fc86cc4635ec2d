"""Identifiability from the Fisher matrix: which parameters the data cannot separate.

The Fisher matrix F of the fitted (scaled) parameters is normalised to unit diagonal,
``N = D^-1/2 F D^-1/2`` with ``D = diag(F)``, which makes it independent of units and scales:
``N`` is the correlation structure of the information. Its eigenvalues lie in ``(0, p]``. An
eigenvalue ``lam`` means that the combination of parameters along its eigenvector is known
``1 / sqrt(lam)`` times worse than each parameter would be if all the others were known. Below
:data:`RANK_TOL` (a loss of a factor 10^4 in standard error, far beyond any useful estimate and
well above the rounding floor of about 1e-13 of these Jacobians) the combination is taken as not
determined by the data, and every parameter with a weight of at least :data:`MEMBER_TOL` in it
is named. A parameter with no information at all (a zero diagonal entry: it does not change any
recorded reading) is named directly.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["MEMBER_TOL", "RANK_TOL", "Diagnosis", "fisher_diagnosis", "fisher_matrix", "jacobians",
           "whitened_jacobians", "without_nuisance"]

#: Smallest eigenvalue of the unit-diagonal Fisher matrix for identifiable parameters.
RANK_TOL = 1e-8
#: Weight of a parameter in a near-null eigenvector for it to be named.
MEMBER_TOL = 0.1


@dataclass(frozen=True)
class Diagnosis:
    """Identifiability of a set of parameters.

    Attributes
    ----------
    names
        The parameters.
    identifiable
        True if every parameter is determined by the data.
    unidentifiable
        Names of the parameters the data cannot determine or separate (empty if identifiable).
    groups
        Each near-null combination: ``(eigenvalue, {name: weight})`` (weights of at least
        :data:`MEMBER_TOL` in absolute value; unit-norm eigenvector in scaled parameters).
    eigenvalues
        Eigenvalues of the unit-diagonal Fisher matrix, ascending.
    condition
        Their ratio max/min (inf when singular).
    rank
        Number of eigenvalues at least :data:`RANK_TOL` (minus parameters without information).
    """

    names: tuple[str, ...]
    identifiable: bool
    unidentifiable: tuple[str, ...]
    groups: tuple[tuple[float, dict[str, float]], ...]
    eigenvalues: tuple[float, ...]
    condition: float
    rank: int

    def message(self) -> str:
        """A sentence naming what the data cannot separate."""
        if self.identifiable:
            return f"all of {', '.join(self.names)} are identifiable (rank {self.rank})"
        parts = []
        for lam, members in self.groups:
            combo = " ".join(f"{w:+.3g} {n}" for n, w in members.items())
            parts.append(f"{', '.join(members)} (combination {combo} in scaled units, "
                         f"eigenvalue {lam:.2g})")
        return ("the data cannot separate " + "; ".join(parts) + ": fix some of them or "
                "record more channels")


def fisher_diagnosis(names: Sequence[str], F: np.ndarray) -> Diagnosis:
    """Diagnose the Fisher matrix ``F`` (p x p, symmetric) of the parameters ``names``."""
    names = tuple(names)
    F = np.asarray(F, float)
    d = np.diag(F).copy()
    dead = d <= 1e-12 * max(float(np.max(d)), 1e-300)
    groups: list[tuple[float, dict[str, float]]] = [(0.0, {names[i]: 1.0})
                                                   for i in np.flatnonzero(dead)]
    live = np.flatnonzero(~dead)
    lam = np.array([])
    if live.size:
        s = 1.0 / np.sqrt(d[live])
        N = F[np.ix_(live, live)] * np.outer(s, s)
        lam, vec = np.linalg.eigh(0.5 * (N + N.T))
        for j in np.flatnonzero(lam < RANK_TOL):
            v = vec[:, j]
            members = {names[live[i]]: float(v[i]) for i in np.flatnonzero(np.abs(v) >= MEMBER_TOL)}
            groups.append((float(lam[j]), members))
    bad: list[str] = []
    for _, members in groups:
        bad += [n for n in members if n not in bad]
    rank = int(np.sum(lam >= RANK_TOL))
    cond = float(lam[-1] / lam[0]) if lam.size and lam[0] > 0 else float("inf")
    return Diagnosis(names, not bad, tuple(n for n in names if n in bad), tuple(groups),
                     tuple(float(x) for x in lam), cond, rank)


def whitened_jacobians(Jrw: np.ndarray, Jrz: np.ndarray, Jhw: np.ndarray, Jhz: np.ndarray,
                       winv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Whitened readings' sensitivities to parameters and to each sample's lB0, states eliminated.

    Each sample's state follows the parameters through the implicit function theorem
    (``dw/dz = -(dr/dw)^-1 dr/dz`` from ``r = 0``; lB0, the state's 8th entry, as a further
    column).

    Parameters
    ----------
    Jrw, Jrz, Jhw, Jhz
        Per sample (N, 7, 8), (N, 7, q), (N, 3, 8), (N, 3, q): the residual's and the readings'
        Jacobians in the state and in q parameters.
    winv
        Weights 1/sd (3, N) of the readings (0 where not recorded).

    Returns
    -------
    A, b
        (N, 3, q) and (N, 3): whitened readings per parameter and per the sample's lB0.
    """
    q = Jrz.shape[2]
    dx = -np.linalg.solve(Jrw[:, :, :7], np.concatenate([Jrz, Jrw[:, :, 7:]], axis=2))
    dh = Jhw[:, :, :7] @ dx  # (N, 3, q + 1)
    return (dh[:, :, :q] + Jhz) * winv.T[:, :, None], (dh[:, :, q] + Jhw[:, :, 7]) * winv.T


def without_nuisance(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``A`` (N, 3, q) or (N, 3) with each sample's lB0 direction ``b`` (N, 3) projected out."""
    bb = np.einsum("kc,kc->k", b, b)
    on = bb > 0
    coef = np.zeros(A.shape[:1] + A.shape[2:])
    coef[on] = np.einsum("kc,kc...->k...", b[on], A[on]) / bb[on].reshape((-1,) + (1,) * (A.ndim - 2))
    return A - np.einsum("kc,k...->kc...", b, coef)


def jacobians(jac: Any, W: np.ndarray, P: np.ndarray, z: np.ndarray) -> list[np.ndarray]:
    """``jac`` (one sample's ``(w, pose, z) -> Jacobians``) on every sample, as (N, rows, cols)."""
    n = W.shape[1]
    out = jac.map(n)(W, P, np.tile(np.asarray(z)[:, None], (1, n)))
    out = out if isinstance(out, (list, tuple)) else [out]
    return [np.asarray(o).reshape(o.shape[0], n, -1).transpose(1, 0, 2) for o in out]


def fisher_matrix(jac: Any, W: np.ndarray, P: np.ndarray, z: np.ndarray, winv: np.ndarray
                  ) -> np.ndarray:
    """Fisher matrix (p, p) of the fitted variables ``z`` with states and lB0 eliminated.

    The whitened readings' Jacobian (:func:`whitened_jacobians`) with each sample's lB0
    projected out as a nuisance (a Schur complement, :func:`without_nuisance`).

    Parameters
    ----------
    jac
        CasADi Function ``(w, pose, z) -> (dr/dw, dr/dz, dh/dw, dh/dz)`` of one sample.
    W, P
        States (8, N) at equilibrium and poses (12, N).
    z
        Scaled parameters ``(theta - start) / scale``.
    winv
        Weights 1/sd (3, N) of the readings (0 where not recorded).
    """
    A, b = whitened_jacobians(*jacobians(jac, W, P, z), winv)
    Ap = without_nuisance(A, b)
    F = np.einsum("kci,kcj->ij", Ap, Ap)
    return 0.5 * (F + F.T)
