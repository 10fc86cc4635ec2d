"""The paper's scheme as solver methods: ``estimate(method="paper" | "fixed-point")``.

Importing this module (``import cdpr`` or ``import cdpr.paper`` does) registers both in
:mod:`cdpr.actuator.registry`; the actuator's core knows neither by name.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from cdpr.actuator.core import ActuatorCore
from cdpr.actuator.registry import Method, register
from cdpr.actuator.results import EquilibriumResult
from cdpr.paper.scheme import paper_scheme
from cdpr.pose import Pose

__all__: list[str] = []


def _solve(core: ActuatorCore, mode: str, given: np.ndarray, pose: Pose, guess: Any, *,
           method: str, **options: Any) -> EquilibriumResult:
    """One estimation sample by the paper's scheme (``given = [lA, lB0]``; the guess is unused)."""
    return paper_scheme(core.robot, float(given[1]), float(given[0]), pose=pose,
                        actuator=core.actuator.name, method=method, judge=core, **options)


for _name, _text in (("paper", "the paper's scheme: one geometric + wrench iteration per sample"),
                     ("fixed-point", "the paper's scheme iterated to its fixed point")):
    register(Method(_name, ("estimate",),
                    lambda core, mode, given, pose, guess, _m=_name, **o: _solve(
                        core, mode, given, pose, guess, method=_m, **o),
                    needs_start=False, description=_text))
