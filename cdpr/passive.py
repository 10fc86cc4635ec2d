r"""A passive linear spring between the frame and EE1: no winch, its force set by the geometry.

CASPR's ``cable_passive_linear_spring`` (``CableModelPassiveLinearSpring``): a straight element
from a frame anchor ``a`` in {F} to an attachment ``b`` on EE1 (in {M}), of stiffness ``K``
[N/m] and rest length ``l0`` [m]. Its force along the element is

.. math:: f = K\,(l - l_0), \qquad l = |a - O' - R\,b|

for every length, as CASPR's ``update``: ``f > 0`` pulls EE1 towards the anchor, ``f < 0``
(``l < l0``) pushes it away (the spring is not one-sided). It is a known, pose-dependent force,
not a decision variable: it enters EE1's external wrench (:mod:`cdpr.passive_wrench`, the one
CasADi expression) wherever EE1's weight does. Its potential is ``K (l - l0)^2 / 2`` [J].
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from cdpr.checks import fields_equal, scalar, text, vector
from cdpr.errors import InvalidInputError

__all__ = ["PassiveSpring", "check_springs"]


@dataclass(frozen=True)
class PassiveSpring:
    """A passive linear spring from a frame anchor to EE1 (CASPR's passive spring element).

    Parameters
    ----------
    name
        Unique name (across the robot's cables, actuators and springs).
    anchor
        Fixed end in {F} [m].
    attachment
        End on EE1, in {M} [m].
    stiffness
        Spring rate K [N/m], > 0.
    rest_length
        Rest (free) length l0 [m], >= 0: the force is ``stiffness * (l - rest_length)`` [N],
        negative (a push) below it.
    """

    name: str
    anchor: np.ndarray
    attachment: np.ndarray
    stiffness: float
    rest_length: float

    def __post_init__(self) -> None:
        p = f"spring {self.name!r}"
        text("spring.name", self.name)
        object.__setattr__(self, "anchor", vector(f"{p}.anchor", self.anchor))
        object.__setattr__(self, "attachment", vector(f"{p}.attachment", self.attachment))
        object.__setattr__(self, "stiffness",
                           scalar(f"{p}.stiffness", self.stiffness, "N/m", low=0.0, strict=True))
        object.__setattr__(self, "rest_length",
                           scalar(f"{p}.rest_length", self.rest_length, "m", low=0.0))

    def force(self, length: Any) -> Any:
        """Force along the spring [N] at a length [m] (numpy or CasADi): ``K (l - l0)``."""
        return self.stiffness * (length - self.rest_length)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, PassiveSpring) and fields_equal(self, other)

    __hash__ = None  # type: ignore[assignment]


def check_springs(springs: Any) -> tuple[PassiveSpring, ...]:
    """``springs`` as a tuple of :class:`PassiveSpring` (InvalidInputError naming the bad entry)."""
    if isinstance(springs, (str, bytes)) or not hasattr(springs, "__iter__"):
        raise InvalidInputError("springs", springs, "a sequence of cdpr.passive.PassiveSpring")
    out = tuple(springs)
    for i, s in enumerate(out):
        if not isinstance(s, PassiveSpring):
            raise InvalidInputError(f"springs[{i}]", s, "a cdpr.passive.PassiveSpring")
    return out
