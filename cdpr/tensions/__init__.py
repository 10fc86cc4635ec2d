r"""Tension distribution of a redundant CDPR with imposed (compliant actuator) tensions (eqs. 2-5).

Sign convention of :mod:`cdpr.kinematics`: the wrench matrix ``W`` (6 x m) has columns
``[u_i; p_i x u_i]`` with ``u_i`` from EE1 towards the frame and moments about O', and the static
equilibrium of EE1 under tensions ``t`` [N] and an external wrench ``w`` [N, N m] is

.. math:: W t + w = 0, \qquad t_{min} \le t \le t_{max}, \qquad t_K = \tau^*_K \quad (eqs. 2, 4, 5)

where ``K`` are the *fixed* tensions: the compliant actuator's spring tension ``tau* = k (l - l0)``
(eq. 4) is imposed as an equality, so that of the ``r = m - 6`` redundancies ``r - k`` remain free
(eq. 5). The fixed tensions are eliminated before solving: with ``F`` the free cables,

.. math:: W_F t_F = b, \qquad b = -(w + W_K t_K).

The tools, one convention:

- :func:`~cdpr.tensions.closed_form.closed_form` (in its module, not on this face): the
  particular + null-space solution ``t_F = -W_F^+ b' + N \lambda`` of eqs. 2/5
  (or the projection of a reference tension onto the solution set, Pott's *improved closed form*).
- :func:`distribute`: a QP through :mod:`qpsolvers` (minimum 2-norm, closest to a reference
  tension, or weighted 2-norm), every answer re-checked here (wrench residual, bounds); with one
  free redundancy the same answer from the exact segment, without a solver.
- :func:`capacity_margin`: feasibility and capacity margin for any number of free redundancies,
  vectorised over poses (exact by the dual's vertices with two free redundancies,
  :func:`~cdpr.tensions.margin.margin_two`; a batched active-set LP with an optimality
  certificate beyond; scipy's LP as the fallback).
- :func:`wrench_feasible` (a convex set of extra wrenches, exact over its vertices) and
  :func:`wrench_closure` (positive spanning), vectorised over poses
  (:mod:`~cdpr.tensions.wrench_set`).
- :func:`distribute_batch`: distribute's exact answer for many poses at once when one
  redundancy remains (built on :func:`feasible_segment`).
- :func:`feasible_segment`: when one redundancy remains (``m - 6 - k == 1``, the paper's 8-cable
  robot with the spring tension fixed) the exact feasible interval of ``lambda``, vectorised over
  many poses.

Feasibility is decided everywhere by the same criterion: a tension vector is *admissible* when
every bound violation is at most ``tol`` (default :data:`DEFAULT_TOL`) times the problem's tension
scale and ``|W t + w|_inf`` at most ``tol`` times its wrench scale
(:mod:`cdpr.tensions.problem`); the capacity margin (docs/model.md) is the same number in every
path. Infeasibility is an answer (``feasible=False`` with a reason), not an exception, unless
the caller asks for one (``strict=True`` / :meth:`TensionResult.require`).

The package: the tension problem of one pose written once as CasADi expressions in
:mod:`~cdpr.tensions.formulas` (the elimination of the fixed tensions, the force scale, the
residual and violation), evaluated over N poses in :mod:`~cdpr.tensions.problem` (with the free
solutions, the span test, admissibility, relative tolerances) and composed with the segment of one
free redundancy into the whole answer of a pose in :mod:`~cdpr.tensions.line`, on which
:mod:`~cdpr.tensions.segment`, :mod:`~cdpr.tensions.margin`, :mod:`~cdpr.tensions.batch` and
:mod:`~cdpr.tensions.qp` build (the QP built and solved in :mod:`~cdpr.tensions.qpcall`, its
answer's polished candidates and their admissibility one Function in
:mod:`~cdpr.tensions.qpcheck`);
:mod:`~cdpr.tensions.closed_form`, :mod:`~cdpr.tensions.nullspace` and the shared input checks in
:mod:`~cdpr.tensions.inputs`.
"""

from cdpr.tensions.batch import TensionBatch, distribute_batch
from cdpr.tensions.inputs import DEFAULT_TOL, OBJECTIVES
from cdpr.tensions.margin import capacity_margin
from cdpr.tensions.qp import distribute
from cdpr.tensions.qpcall import SOLVER_OPTIONS
from cdpr.tensions.result import TensionResult
from cdpr.tensions.segment import TensionSegment, feasible_segment
from cdpr.tensions.wrench_set import box_wrench_set, polytope_wrench_set, wrench_closure, wrench_feasible

__all__ = [
    "DEFAULT_TOL",
    "OBJECTIVES",
    "SOLVER_OPTIONS",
    "TensionBatch",
    "TensionResult",
    "TensionSegment",
    "box_wrench_set",
    "capacity_margin",
    "distribute",
    "distribute_batch",
    "feasible_segment",
    "polytope_wrench_set",
    "wrench_closure",
    "wrench_feasible",
]
