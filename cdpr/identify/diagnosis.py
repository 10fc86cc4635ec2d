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

import numpy as np

__all__ = ["MEMBER_TOL", "RANK_TOL", "Diagnosis", "fisher_diagnosis"]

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
