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

__all__ = ["MEMBER_TOL", "RANK_TOL", "Diagnosis", "fisher_diagnosis", "fisher_matrix"]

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


def fisher_matrix(jac: Any, W: np.ndarray, P: np.ndarray, z: np.ndarray, winv: np.ndarray
                  ) -> np.ndarray:
    """Fisher matrix (p, p) of the fitted variables ``z`` with states and lB0 eliminated.

    Each sample's state is eliminated through the implicit function theorem
    (``dw/dz = -(dr/dw)^-1 dr/dz`` from ``r = 0``, lB0 as a further column) and its lB0 as a
    nuisance (a Schur complement of the whitened readings' Jacobian).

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
    p, n = len(z), W.shape[1]
    out = jac.map(n)(W, P, np.tile(np.asarray(z)[:, None], (1, n)))
    Jrw, Jrz, Jhw, Jhz = (np.asarray(o) for o in out)
    Jrw = Jrw.reshape(7, n, 8).transpose(1, 0, 2)
    Jrz = Jrz.reshape(7, n, p).transpose(1, 0, 2)
    Jhw = Jhw.reshape(3, n, 8).transpose(1, 0, 2)
    Jhz = Jhz.reshape(3, n, p).transpose(1, 0, 2)
    dx = -np.linalg.solve(Jrw[:, :, :7], np.concatenate([Jrz, Jrw[:, :, 7:]], axis=2))
    dh = Jhw[:, :, :7] @ dx  # (N, 3, p + 1): readings per parameter and per lB0
    A = (dh[:, :, :p] + Jhz) * winv.T[:, :, None]
    b = (dh[:, :, p] + Jhw[:, :, 7]) * winv.T
    F = np.einsum("kci,kcj->ij", A, A)
    bb = np.einsum("kc,kc->k", b, b)
    Ab = np.einsum("kci,kc->ki", A, b)
    on = bb > 0
    F -= np.einsum("ki,kj->ij", Ab[on] / bb[on, None], Ab[on])
    return 0.5 * (F + F.T)
