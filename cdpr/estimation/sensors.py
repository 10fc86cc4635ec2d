"""The two readings the filters fuse, as a small local sensor model (until ``cdpr.sensors``).

The motor encoder reads the winch's unstretched length lB0 at 9.7e-6 m/count and the draw-wire
encoder of the spring branch reads lA at 0.4 mm/count (paper Section 8). A reading is the truth
plus optional Gaussian noise, rounded to a whole count; its standard deviation for a filter is
``sqrt(noise^2 + count^2 / 12)`` (uniform rounding error). When ``cdpr.sensors`` lands, replace
:class:`Reading` by its sensor classes: the filters only use :meth:`Reading.sigma` and
:meth:`Reading.read`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cdpr.errors import InvalidInputError

__all__ = ["LA_COUNT", "LB0_COUNT", "Reading"]

#: Resolution of the spring-branch encoder (lA) [m/count].
LA_COUNT = 4e-4
#: Resolution of the motor encoder (lB0) [m/count].
LB0_COUNT = 9.7e-6


@dataclass(frozen=True)
class Reading:
    """A quantised, optionally noisy length sensor.

    Attributes
    ----------
    count
        Resolution [m/count], > 0.
    noise
        Standard deviation of the Gaussian noise added before rounding [m], >= 0.
    """

    count: float
    noise: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.count) and self.count > 0):
            raise InvalidInputError("count", self.count, "a finite number > 0 [m/count]")
        if not (math.isfinite(self.noise) and self.noise >= 0):
            raise InvalidInputError("noise", self.noise, "a finite number >= 0 [m]")

    @property
    def sigma(self) -> float:
        """Standard deviation of a reading's error [m]: noise and rounding."""
        return math.sqrt(self.noise**2 + self.count**2 / 12.0)

    def read(self, truth: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Readings of the true lengths ``truth`` [m]: noise from ``rng``, rounded to counts."""
        t = np.asarray(truth, dtype=float)
        noisy = t + (rng.normal(0.0, self.noise, t.shape) if self.noise > 0 else 0.0)
        return np.round(noisy / self.count) * self.count
