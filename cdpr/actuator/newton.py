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

__all__ = ["ABSTOL", "NEWTON_STEPS", "eliminate", "reduced_rootfinder", "rootfinder",
           "unrolled_steps"]

#: Plain Newton steps unrolled before a reduced system's ``newton``/``fast_newton`` rootfinder,
#: which goes on from where they stop. They do not converge by themselves: on the eight_cable
#: workspace grid (86400 poses, inverse mode, lE = 0.2 m, from the characteristic's guesses) the
#: reduced residual after four steps has a median of 2.4e-7 N and is above 1e-12 N on 78518
#: poses (six steps: 11213); the rootfinder then takes one to three more iterations on most
#: poses, up to its limit (60) on about 170. Four is kept because any other count changes the
#: iterates, hence the validity flags of a few poses on the edge of convergence (0, 2, 3, 5 or 6
#: steps: 13 to 16 of the grid's first 81920 poses), for about 5 % of the judged call's time at
#: most (5 steps).
NEWTON_STEPS = 4

#: Residual tolerance [N, m] of the ``newton`` / ``fast_newton`` rootfinders (``abstol``): a
#: rootfinder started at a point whose every residual is within it returns that point unchanged.
ABSTOL = 1e-12


def rootfinder(name: str, method: str, residual: ca.Function) -> ca.Function:
    """``casadi.rootfinder`` ``<name>_<method>`` on ``residual(x, p)`` with cdpr's tolerances.

    ``method`` is a plugin name the caller has checked (``casadi.has_rootfinder``).
    """
    # error_on_fail: a failed solve is an answer the judge flags; show_eval_warnings: CasADi's own
    # "NaN detected" prints (a Newton step through a non-physical state) never reach a user: a
    # non-finite answer is flagged by the judge and named by the typed error
    opts: dict[str, Any] = {"error_on_fail": False, "show_eval_warnings": False}
    if method in ("newton", "fast_newton"):
        opts.update({"abstol": ABSTOL, "abstolStep": 1e-14, "max_iter": 60})
    if method == "newton":
        opts["print_iteration"] = False
    if method == "kinsol":
        opts.update({"abstol": ABSTOL, "print_level": 0})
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

    ``newton`` and ``fast_newton`` return their start unchanged where every residual is within
    :data:`ABSTOL` (their first test, before any step), so where the closed forms' root already
    has every residual of the full system within ``ABSTOL / 2`` (half: room for the rounding of
    the rootfinder's own evaluation of the same residual) the full system's rootfinder is not
    called (a branch of the Function, skipped in the compiled code): the same answer, bit for
    bit, without its Jacobian.
    """
    keep, reduced, unknowns = eliminate(name, residual, pairs)
    x0 = ca.MX.sym("x0", residual.size1_in(0))
    p = ca.MX.sym("p", residual.size1_in(1))
    y = x0[keep]
    newton = method in ("newton", "fast_newton")
    if newton:
        y = unrolled_steps(reduced)(y, p)
    x = unknowns(plugin(f"rf_reduced_{name}", method, reduced)(y, p), p)
    worst = ca.mmax(ca.fabs(residual(x, p)))
    ok = worst <= tol  # NaN <= tol is false
    for k in positive:
        ok = ca.logic_and(ok, x[k] > 0)
    full = plugin(f"rf_full_{name}", method, residual)
    start = ca.if_else(ok, x, x0)
    if not newton:
        return ca.Function(f"rf_closed_{name}_{method}", [x0, p], [full(start, p)], ["x0", "p"],
                           ["x"])
    # the branch Functions take the values they need as inputs (an MX if_else with short
    # circuit would rebuild each branch from x0 and p: the whole solve twice)
    xa, xb = ca.MX.sym("xa", x0.numel()), ca.MX.sym("xb", x0.numel())
    q = ca.MX.sym("q", p.numel())
    polish = ca.Function.if_else(
        f"polish_{name}_{method}", ca.Function("converged", [xa, xb, q], [xa]),
        ca.Function("full", [xa, xb, q], [full(xb, q)]))
    x = polish(ca.logic_and(ok, worst <= 0.5 * ABSTOL), x, start, p)
    return ca.Function(f"rf_closed_{name}_{method}", [x0, p], [x], ["x0", "p"], ["x"])
