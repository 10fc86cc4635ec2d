r"""Closed-form tension criteria of workspace maps and hulls (Pott's, and the improved one).

WireX's default workspace test: a pose belongs to the workspace when the closed-form tension
distribution ``t = t_m - W^+ (w + W t_m)`` (``t_m`` the mid-range tension) is inside the bounds
(:class:`ClosedFormFeasible`), or, less conservative, when the *improved* closed form (the
largest violation fixed at its bound and the closed form solved again on the remaining cables,
while a redundancy remains) ends inside them (:class:`ImprovedClosedFormFeasible`). Both are
sufficient conditions: their workspaces are subsets of the wrench-feasible one
(:class:`~cdpr.workspace.criteria.WrenchFeasible`), the closed form's a subset of the improved
one's. The tensions are :func:`cdpr.tensions.closed_batch.closed_form_tensions`'s.

Import them from this module (the :mod:`cdpr.workspace` face is full)::

    from cdpr.workspace.closed_form import ClosedFormFeasible
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from cdpr.errors import InvalidInputError
from cdpr.robot import Robot
from cdpr.tensions.inputs import DEFAULT_TOL, checked_array

__all__ = ["ClosedFormFeasible", "ImprovedClosedFormFeasible"]


def _evaluate(c: Any, robot: Robot, P: np.ndarray, improved: bool) -> tuple[np.ndarray, np.ndarray]:
    from cdpr.statics.wrench import external_wrench, reduce_to_pattern, robot_wrench_matrices
    from cdpr.tensions.closed_batch import closed_form_tensions

    if not robot.cables or robot.actuators:
        raise InvalidInputError("robot", robot.name, "a robot with ordinary cables and no"
                                f" compliant actuator for the {c.name} criterion")
    W = robot_wrench_matrices(robot, P, check=False)
    if c.wrench is None:
        w = external_wrench(robot, P, check=False)
    else:
        w = np.broadcast_to(checked_array("wrench", c.wrench, (6,), "a finite wrench (6,)"
                                          " [N, N m] on EE1"), (len(P), 6))
    W, w = reduce_to_pattern(robot, P, W, w)
    lo = np.array([cb.tension_min for cb in robot.cables])
    hi = np.array([cb.tension_max for cb in robot.cables])
    return closed_form_tensions(W, w, lo, hi, improved=improved, tol=c.tol)


@dataclass(frozen=True)
class ClosedFormFeasible:
    r"""Pott's closed-form criterion: ``t_m - W^+ (w + W t_m)`` is inside the bounds.

    Attributes
    ----------
    wrench
        External wrench (6,) [N, N m] on EE1 about O' (e.g. zeros, WireX's default; it replaces
        the weight and the passive springs' pull), or None: the robot's weight and springs' pull
        (:func:`cdpr.statics.wrench.external_wrench`).
    tol
        Relative admissibility tolerance (:func:`cdpr.tensions.problem.admissible`).
    name
        Label recorded in maps and hulls.
    """

    wrench: Any = None
    tol: float = DEFAULT_TOL
    name: str = "closed-form"
    improved: ClassVar[bool] = False

    def tensions(self, robot: Robot, P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The closed-form tensions (n, m) [N] at poses ``P`` (n, 12) and their verdict (n,)."""
        return _evaluate(self, robot, P, improved=self.improved)

    def evaluate(self, robot: Robot, P: np.ndarray) -> np.ndarray:
        """(n,) bool: True where the closed-form tensions are admissible."""
        return self.tensions(robot, P)[1]


@dataclass(frozen=True)
class ImprovedClosedFormFeasible(ClosedFormFeasible):
    r"""The improved closed form: the largest violation fixed at its bound, repeated.

    Attributes as :class:`ClosedFormFeasible`; :meth:`~ClosedFormFeasible.tensions` gives the
    improved closed form's tensions.
    """

    name: str = "improved closed-form"
    improved: ClassVar[bool] = True
