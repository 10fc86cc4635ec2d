"""Newton on a mode's square system: rootfinders, closed-form unknowns and unrolled steps.

:mod:`cdpr.actuator.model` builds every Function from its one residual; this module holds the
generic parts it applies to a mode's residual ``r(x, p)``:

- :func:`rootfinder`: a ``casadi.rootfinder`` with cdpr's tolerances;
- :func:`eliminate`: unknowns that enter one equation affinely are solved from it in closed form,
  so Newton runs on the others (the same roots, a smaller and cheaper system);
- :func:`unrolled_steps`: plain Newton steps as one SX expression (symbolic QR, C-compiled with
  the call), the same iterates as the rootfinder's without its sparse QR per step.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import casadi as ca

__all__ = ["NEWTON_STEPS", "eliminate", "reduced_rootfinder", "rootfinder", "unrolled_steps"]

#: Plain Newton steps unrolled before a reduced system's ``newton``/``fast_newton`` rootfinder,
#: which then only checks convergence (one evaluation) or goes on. Four steps bring the inverse
#: batch from the characteristic's guesses within 1e-12 on the eight_cable workspace grid.
NEWTON_STEPS = 4


def rootfinder(name: str, method: str, residual: ca.Function) -> ca.Function:
    """``casadi.rootfinder`` ``<name>_<method>`` on ``residual(x, p)`` with cdpr's tolerances.

    ``method`` is a plugin name the caller has checked (``casadi.has_rootfinder``).
    """
    # error_on_fail: a failed solve is an answer the judge flags; show_eval_warnings: CasADi's own
    # "NaN detected" prints (a Newton step through a non-physical state) never reach a user: a
    # non-finite answer is flagged by the judge and named by the typed error
    opts: dict[str, Any] = {"error_on_fail": False, "show_eval_warnings": False}
    if method in ("newton", "fast_newton"):
        opts.update({"abstol": 1e-12, "abstolStep": 1e-14, "max_iter": 60})
    if method == "newton":
        opts["print_iteration"] = False
    if method == "kinsol":
        opts.update({"abstol": 1e-12, "print_level": 0})
    return ca.rootfinder(f"{name}_{method}", method, residual, opts)


def eliminate(name: str, residual: ca.Function, pairs: Sequence[tuple[int, int]]
              ) -> tuple[list[int], ca.Function, ca.Function]:
    """Solve unknowns in closed form from equations affine in them, in order.

    Parameters
    ----------
    name
        Suffix of the Functions' names.
    residual
        ``r(x, p)``: a square system (SX Function).
    pairs
        ``(k, j)``: unknown ``x[k]`` is solved from equation ``r[j]``, which must be affine in it
        once the earlier pairs are substituted: ``x_k = -r_j(x_k = 0) / (dr_j / dx_k)``.

    Returns
    -------
    keep, reduced, unknowns
        The indices of the unknowns left, ``reduced(y, p) -> r`` (the other equations in the
        unknowns left ``y = x[keep]``) and ``unknowns(y, p) -> x`` (every unknown).

    Raises
    ------
    ValueError
        If an equation is not affine in its unknown (a wrong pair in the model's table).
    """
    x, p = ca.SX.sym("x", residual.size1_in(0)), ca.SX.sym("p", residual.size1_in(1))
    r, xf = residual(x, p), x
    rows = list(range(r.numel()))
    for k, j in pairs:
        slope = ca.jacobian(r[j], x[k])
        if ca.depends_on(slope, x[k]):
            raise ValueError(f"equation {j} is not affine in unknown {k} ({name})")
        value = ca.substitute(-r[j] / slope, x[k], ca.SX(0))
        r, xf = ca.substitute(r, x[k], value), ca.substitute(xf, x[k], value)
        rows.remove(j)
    keep = [k for k in range(x.numel()) if k not in {k for k, _ in pairs}]
    y = ca.SX.sym("y", len(keep))
    opts = {"cse": True}
    reduced = ca.Function(f"reduced_{name}", [y, p], [ca.substitute(r[rows], x[keep], y)],
                          ["y", "p"], ["r"], opts)
    unknowns = ca.Function(f"unknowns_{name}", [y, p], [ca.substitute(xf, x[keep], y)],
                           ["y", "p"], ["x"], opts)
    return keep, reduced, unknowns


def unrolled_steps(residual: ca.Function, steps: int = NEWTON_STEPS) -> ca.Function:
    """``steps_<name>(y0, p) -> y``: ``steps`` plain Newton steps on ``residual(y, p)`` (SX).

    Each step is ``y - J(y)^-1 r(y)`` with the Jacobian's symbolic QR solve: no line search, no
    test, as a rootfinder's iterations; a singular Jacobian gives non-finite values, which the
    rootfinder that follows returns and the caller's checks flag.
    """
    y, p = ca.SX.sym("y", residual.size1_in(0)), ca.SX.sym("p", residual.size1_in(1))
    r = residual(y, p)
    step = y - ca.solve(ca.jacobian(r, y), r)
    z = y
    for _ in range(steps):
        z = ca.substitute(step, y, z)
    return ca.Function(f"steps_{residual.name()}", [y, p], [z], ["y0", "p"], ["y"],
                       {"cse": True})


def reduced_rootfinder(name: str, residual: ca.Function, pairs: Sequence[tuple[int, int]],
                       method: str, plugin: Callable[[str, str, ca.Function], ca.Function],
                       positive: Sequence[int] = (), tol: float = 1e-9) -> ca.Function:
    """``rf_closed_<name>(x0, p) -> x``: a rootfinder of ``residual`` through its closed forms.

    The unknowns of ``pairs`` are eliminated (:func:`eliminate`); ``newton`` and
    ``fast_newton`` first take :data:`NEWTON_STEPS` unrolled steps (:func:`unrolled_steps`) on
    the unknowns left, then ``plugin(name, method, reduced)`` (a rootfinder) finishes; every
    unknown follows from its root (the guesses ``x0`` of the eliminated unknowns are unused).
    The full system's rootfinder then starts from that root, where it holds (every residual of
    the full system within ``tol`` and the unknowns of ``positive`` > 0: no slack cable), and
    otherwise from ``x0``: a converged sample costs it one evaluation, a failed one gets the
    full system's own answer, so no sample is worse off than without the closed forms.
    """
    keep, reduced, unknowns = eliminate(name, residual, pairs)
    x0 = ca.MX.sym("x0", residual.size1_in(0))
    p = ca.MX.sym("p", residual.size1_in(1))
    y = x0[keep]
    if method in ("newton", "fast_newton"):
        y = unrolled_steps(reduced)(y, p)
    x = unknowns(plugin(f"rf_reduced_{name}", method, reduced)(y, p), p)
    ok = ca.mmax(ca.fabs(residual(x, p))) <= tol  # NaN <= tol is false
    for k in positive:
        ok = ca.logic_and(ok, x[k] > 0)
    x = plugin(f"rf_full_{name}", method, residual)(ca.if_else(ok, x, x0), p)
    return ca.Function(f"rf_closed_{name}_{method}", [x0, p], [x], ["x0", "p"], ["x"])
