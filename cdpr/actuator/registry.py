"""Solver methods by name, the way qpsolvers dispatches ``solver=``.

A method is registered once with the modes it serves and a function that solves one sample;
:class:`~cdpr.actuator.solver.ActuatorSolver` looks methods up here and knows none of them by
name. The core registers the rootfinders (``newton``, ``fast_newton``, ``kinsol``) and ``ipopt``
(:mod:`cdpr.actuator.single`); :mod:`cdpr.paper` registers the paper's own scheme (``paper``,
``fixed-point``) for estimation when it is imported (``import cdpr`` does).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import casadi as ca

from cdpr.errors import UnknownMethodError

__all__ = ["METHODS", "Method", "available_methods", "lookup", "register"]


@dataclass(frozen=True)
class Method:
    """A named way of solving one sample of the actuator's equilibrium.

    Attributes
    ----------
    name
        What users pass as ``method=``.
    modes
        Modes it serves (``"predict"``, ``"estimate"``, ``"inverse"``).
    solve
        ``solve(core, mode, given, pose, guess, **options) -> EquilibriumResult`` for one sample:
        ``core`` the :class:`~cdpr.actuator.core.ActuatorCore`, ``given`` the mode's inputs [m]
        (``[lB0]``, ``[lA, lB0]`` or ``[lE]``), ``pose`` a checked :class:`~cdpr.robot.Pose`,
        ``guess`` None or a checked guess of the mode's unknowns.
    rootfinder
        A CasADi rootfinder plugin: batches, trajectories and buffered calls can use it.
    needs_start
        The solver passes a cold start (the physical-branch guess) when the user gives none;
        a method that finds its own start (the paper's scheme) sets False and gets None.
    description
        One line for error messages and the CLI.
    warm
        ``warm(core, mode) -> solve(given, pose, guess, strict)``: the method's lean path for a
        sample with a guess and no options (a rootfinder's judged call), or None; ``given``
        the mode's checked floats, ``pose`` and ``guess`` as the user gave them (the path checks
        them, :func:`cdpr.actuator.single.warm_solve`); bound to the calling thread.
    """

    name: str
    modes: tuple[str, ...]
    solve: Callable[..., Any]
    rootfinder: bool = False
    needs_start: bool = True
    description: str = ""
    warm: Callable[..., Any] | None = None

    def installed(self) -> bool:
        """Whether the method can run in this installation (a rootfinder plugin must exist)."""
        return not self.rootfinder or bool(ca.has_rootfinder(self.name))


#: Every registered method by name.
METHODS: dict[str, Method] = {}


def register(method: Method) -> Method:
    """Add (or replace) ``method`` in :data:`METHODS` and return it."""
    METHODS[method.name] = method
    return method


def available_methods(mode: str, *, rootfinder_only: bool = False) -> list[str]:
    """Names of the installed methods serving ``mode`` (rootfinders only, if asked)."""
    return [m.name for m in METHODS.values()
            if mode in m.modes and m.installed() and (m.rootfinder or not rootfinder_only)]


def lookup(name: Any, mode: str, *, rootfinder_only: bool = False) -> Method:
    """The method called ``name`` for ``mode``.

    Raises
    ------
    UnknownMethodError
        If no installed method of that name serves ``mode`` (the message lists those that do).
    """
    m = METHODS.get(name) if isinstance(name, str) else None
    ok = m is not None and mode in m.modes and m.installed() and (m.rootfinder or not rootfinder_only)
    if not ok:
        kind = "rootfinder " if rootfinder_only else ""
        names = available_methods(mode, rootfinder_only=rootfinder_only)
        raise UnknownMethodError("method", name, f"a {kind}method for {mode} among {names}")
    return m  # type: ignore[return-value]
