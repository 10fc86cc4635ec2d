"""Reference tension problems with known answers, shared by every path's tests.

In the spirit of qpsolvers' ``tests/problems.py``: each problem is small, built so that its
answer is known in closed form (written here from the equations, not from cdpr), and can be
scaled: multiplying every force (``w``, the bounds, the fixed tensions) by ``c`` multiplies the
tensions, the margin and the residuals by ``c`` and leaves the verdict unchanged.

- :func:`pairs`: ``W = [I_6, -I_6]`` (m = 12, six free redundancies): cable i and cable i + 6
  pull against each other along axis i, ``t_i - t_{i+6} = -w_i``. Capacity margin
  ``(t_max - t_min) / 2 - max_i |w_i| / 2``; minimum-norm tensions ``t_i = -w_i / 2``,
  ``t_{i+6} = w_i / 2`` (when within the bounds).
- :func:`line`: ``W = [I_6, -1]`` plus a fixed cable along axis 0 (m = 8, k = 1, one free
  redundancy): ``t_j = t_7 - b_j`` with ``b = -(w + tau e_0)``, so every free tension is
  ``t_7 + a_j`` (``a = (-b, 0)``); capacity margin ``(t_max - t_min - (max a - min a)) / 2``,
  at ``t_7 = (t_min + t_max - min a - max a) / 2``.
- :func:`outside_span`: ``line`` with the last row of ``W`` zeroed and a moment ``w_5 != 0``:
  no tension balances it (infeasible, "wrench outside the span of the cables", margin NaN).
- :func:`rank_deficient_inside`: the same zero row with ``w_5 = 0``: rank 5, the wrench in the
  span, the margin of ``line`` on the other five rows.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np


@dataclass(frozen=True)
class TensionProblem:
    """One pose's tension problem and its known answer.

    Attributes
    ----------
    W, w, tmin, tmax
        Wrench matrix (6, m), wrench (6,) [N, N m], bounds (m,) [N].
    fixed
        ``{cable: tension [N]}``.
    feasible
        The known verdict.
    margin
        The known capacity margin [N] (NaN: the wrench is outside the span).
    min_norm
        The known minimum-norm tensions (m,) [N], or None when not known in closed form.
    """

    name: str
    W: np.ndarray
    w: np.ndarray
    tmin: np.ndarray
    tmax: np.ndarray
    fixed: dict
    feasible: bool
    margin: float
    min_norm: np.ndarray | None = None

    def scaled(self, c: float) -> TensionProblem:
        """Every force times ``c``: tensions and margin scale by ``c``, the verdict is the same."""
        return replace(self, name=f"{self.name} x {c:g}", w=self.w * c, tmin=self.tmin * c,
                       tmax=self.tmax * c, fixed={j: v * c for j, v in self.fixed.items()},
                       margin=self.margin * c,
                       min_norm=None if self.min_norm is None else self.min_norm * c)

    @property
    def args(self) -> tuple:
        """``(W, w, tmin, tmax, fixed)`` for :func:`cdpr.tensions.distribute`."""
        return self.W, self.w, self.tmin, self.tmax, self.fixed


def pairs(w: np.ndarray | None = None, lo: float = 1.0, hi: float = 50.0) -> TensionProblem:
    """``W = [I_6, -I_6]``: the margin ``(hi - lo) / 2 - max |w_i| / 2``."""
    w = np.array([3.0, -2.0, 5.0, 1.0, -4.0, 0.5]) if w is None else np.asarray(w, float)
    W = np.hstack([np.eye(6), -np.eye(6)])
    margin = (hi - lo) / 2 - np.abs(w).max() / 2
    t = np.concatenate([-w / 2, w / 2])
    inside = bool(np.all(t >= lo) and np.all(t <= hi))
    return TensionProblem("pairs", W, w, np.full(12, lo), np.full(12, hi), {}, margin >= 0,
                          margin, t if inside else None)


def _line_margin(w: np.ndarray, tau: float, lo: float, hi: float, rows: int = 6) -> float:
    e0 = np.zeros(6)
    e0[0] = 1.0
    b = -(w + tau * e0)[:rows]
    a = np.concatenate([-b, [0.0]])
    return (hi - lo - (a.max() - a.min())) / 2


def _line_W() -> np.ndarray:
    e0 = np.zeros((6, 1))
    e0[0] = 1.0
    return np.hstack([np.eye(6), -np.ones((6, 1)), e0])


def line(w: np.ndarray | None = None, tau: float = 20.0, lo: float = 1.0, hi: float = 50.0
         ) -> TensionProblem:
    """``W = [I_6, -1, e_0]`` with cable 7 fixed at ``tau``: one free redundancy."""
    w = np.array([-30.0, -12.0, -20.0, -15.0, -25.0, -18.0]) if w is None else np.asarray(w)
    margin = _line_margin(w, tau, lo, hi)
    return TensionProblem("line", _line_W(), w, np.full(8, lo), np.full(8, hi), {7: tau},
                          margin >= 0, margin)


def _zero_row(w5: float) -> tuple[np.ndarray, np.ndarray]:
    """``line``'s W with its moment row 5 zeroed (rank 5) and its wrench with ``w_5 = w5``."""
    p = line()
    W, w = p.W.copy(), p.w.copy()
    W[5], w[5] = 0.0, w5
    return W, w


def outside_span() -> TensionProblem:
    """``line`` with the moment row 5 of ``W`` zero and ``w_5 = 2``: outside the span."""
    W, w = _zero_row(2.0)
    return replace(line(), name="outside span", W=W, w=w, feasible=False, margin=float("nan"))


def rank_deficient_inside() -> TensionProblem:
    """``line`` with the moment row 5 of ``W`` zero and ``w_5 = 0``: rank 5, in the span."""
    W, w = _zero_row(0.0)
    margin = _line_margin(w, 20.0, 1.0, 50.0, rows=5)
    return replace(line(), name="rank 5, inside the span", W=W, w=w, feasible=margin >= 0,
                   margin=margin)


def infeasible_line() -> TensionProblem:
    """``line`` with a wrench whose components spread more than the bounds allow."""
    return line(w=np.array([-80.0, -2.0, -20.0, -15.0, -25.0, -18.0]))


#: Every reference problem (feasible and infeasible, full rank and not).
PROBLEMS = (pairs(), line(), infeasible_line(), pairs(np.array([60.0, 0, 0, 0, 0, 0])),
            outside_span(), rank_deficient_inside())
