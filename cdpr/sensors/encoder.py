"""Incremental encoders as measurement models: true length -> counts -> length, with their sd.

An :class:`Encoder` reads a length ``x`` [m] as an integer number of counts::

    n = round(((1 + scale_error) x + offset + e) / count),   e ~ N(0, noise_sd^2)

and converts counts back to the length that explains them,
``x_hat = (n count - offset) / (1 + scale_error)``. Without noise the error ``x_hat - x`` is at
most half a count (divided by ``1 + scale_error``); over readings spread across many counts it is
uniform, of standard deviation ``count / sqrt(12)``, independent of the white noise, so the
reading's standard deviation is ``sqrt(count^2 / 12 + noise_sd^2) / (1 + scale_error)``
(:attr:`Encoder.sd`).

The prototype's two encoders (docs/model.md, section 3.4):

- :func:`lx_ep_40`: the UniMeasure LX-EP-40 draw-wire linear encoder, 2.45 counts/mm +- 0.35 %
  (quadrature decoded), i.e. one count = 1/2.45 mm = 0.408 mm (the paper's "0.4 mm/count"), with
  a constant wire pull of 2.2 N;
- :func:`winch_encoder`: the Maxon MR type S encoder, 16 counts per motor turn, on a 275:1 gear
  and a 14 mm drum: one count = pi 0.014 m / (16 x 275) = 9.996e-6 m of cable (the paper's
  "9.7e-6 m" rounds the 0.0818 deg per count to 0.08 deg).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from cdpr.checks import scalar, text
from cdpr.errors import InvalidInputError

__all__ = [
    "LX_EP_40_COUNTS_PER_MM",
    "LX_EP_40_SCALE_TOLERANCE",
    "Encoder",
    "Sensors",
    "lx_ep_40",
    "winch_count",
    "winch_encoder",
]

#: LX-EP-40 resolution measured on the prototype [counts/mm] (paper Section 8).
LX_EP_40_COUNTS_PER_MM = 2.45
#: Relative uncertainty of that resolution, +- 0.35 % (paper Section 8).
LX_EP_40_SCALE_TOLERANCE = 0.0035


@dataclass(frozen=True)
class Encoder:
    """An incremental encoder reading a length in counts.

    Parameters
    ----------
    name
        What it reads (``"lA"``, ``"lB0"``, ``"lE"``...).
    count
        Length of one count [m], > 0 (nominal: the conversion a user applies to the counts).
    offset
        Reading at zero true length [m] (zeroing error), added before quantisation.
    scale_error
        Relative scale error [-], > -1: the encoder reads ``(1 + scale_error)`` times the length.
    noise_sd
        Standard deviation of white noise on the reading [m], >= 0, added before quantisation.
    pull
        Constant pull of the encoder's wire on what it measures [N], >= 0 (0 for a rotary
        encoder). Recorded for the model file: it acts where the wire is attached.
    """

    name: str
    count: float
    offset: float = 0.0
    scale_error: float = 0.0
    noise_sd: float = 0.0
    pull: float = 0.0

    def __post_init__(self) -> None:
        text("name", self.name)
        object.__setattr__(self, "count", scalar("count", self.count, "m", low=0.0, strict=True))
        object.__setattr__(self, "offset", scalar("offset", self.offset, "m"))
        se = scalar("scale_error", self.scale_error, "-", low=-1.0, strict=True)
        object.__setattr__(self, "scale_error", se)
        object.__setattr__(self, "noise_sd", scalar("noise_sd", self.noise_sd, "m", low=0.0))
        object.__setattr__(self, "pull", scalar("pull", self.pull, "N", low=0.0))

    @property
    def gain(self) -> float:
        """``1 + scale_error`` [-]: reading per unit of true length."""
        return 1.0 + self.scale_error

    @property
    def quantisation_sd(self) -> float:
        """Standard deviation of the quantisation error of a reading, ``count / sqrt(12)`` [m]."""
        return self.count / math.sqrt(12.0)

    @property
    def reading_sd(self) -> float:
        """Standard deviation of the reading ``n count`` about ``gain x + offset`` [m]."""
        return math.sqrt(self.quantisation_sd**2 + self.noise_sd**2)

    @property
    def sd(self) -> float:
        """Standard deviation of :meth:`length` about the true length [m]."""
        return self.reading_sd / self.gain

    def counts(self, length: Any, rng: np.random.Generator | int | None = None) -> np.ndarray:
        """Counts read at true ``length`` [m] (array), with white noise drawn from ``rng``.

        Parameters
        ----------
        length
            True lengths [m], finite.
        rng
            A numpy Generator or a seed; None draws no noise (only quantisation).

        Returns
        -------
        numpy.ndarray
            Integer counts (int64), same shape as ``length``.
        """
        x = _finite("length", length)
        reading = self.gain * x + self.offset
        if rng is not None and self.noise_sd > 0:
            gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
            reading = reading + gen.normal(0.0, self.noise_sd, reading.shape)
        return np.rint(reading / self.count).astype(np.int64)

    def reading(self, counts: Any) -> np.ndarray:
        """The nominal reading ``counts * count`` [m] (what the encoder's data sheet gives)."""
        return _finite("counts", counts) * self.count

    def length(self, counts: Any) -> np.ndarray:
        """The true length [m] that explains ``counts``: ``(n count - offset) / gain``."""
        return (self.reading(counts) - self.offset) / self.gain

    def read(self, length: Any, rng: np.random.Generator | int | None = None) -> np.ndarray:
        """Quantised, noisy reading [m] of a true ``length`` [m]: ``counts(...) * count``."""
        return self.reading(self.counts(length, rng))

    def with_errors(self, *, offset: float | None = None, scale_error: float | None = None,
                    noise_sd: float | None = None) -> Encoder:
        """A copy with other offset [m], scale error [-] or noise sd [m]."""
        return Encoder(self.name, self.count,
                       self.offset if offset is None else offset,
                       self.scale_error if scale_error is None else scale_error,
                       self.noise_sd if noise_sd is None else noise_sd, self.pull)


def _finite(name: str, value: Any) -> np.ndarray:
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError(name, value, "finite real numbers") from None
    if not np.all(np.isfinite(a)):
        raise InvalidInputError(name, value, "finite real numbers")
    return a


def winch_count(counts_per_turn: float = 16, gear_ratio: float = 275,
                drum_diameter: float = 0.014) -> float:
    """Cable length per count of a motor encoder on a geared drum [m].

    ``pi drum_diameter / (counts_per_turn gear_ratio)``; the defaults are the prototype's (paper
    Section 8: Maxon MR type S 16 CPT, 275:1, 14 mm drum), which give 9.996e-6 m.
    """
    cpt = scalar("counts_per_turn", counts_per_turn, "counts", low=0.0, strict=True)
    ratio = scalar("gear_ratio", gear_ratio, "-", low=0.0, strict=True)
    d = scalar("drum_diameter", drum_diameter, "m", low=0.0, strict=True)
    return math.pi * d / (cpt * ratio)


def lx_ep_40(name: str = "lA", *, offset: float = 0.0, scale_error: float = 0.0,
             noise_sd: float = 0.0) -> Encoder:
    """The LX-EP-40 linear encoder: 1/2.45 mm per count, 2.2 N wire pull (paper Section 8).

    ``scale_error`` models the +- 0.35 % uncertainty of the resolution
    (:data:`LX_EP_40_SCALE_TOLERANCE`); offset [m] and noise_sd [m] as in :class:`Encoder`.
    """
    return Encoder(name, 1e-3 / LX_EP_40_COUNTS_PER_MM, offset, scale_error, noise_sd, 2.2)


def winch_encoder(name: str = "lB0", *, offset: float = 0.0, scale_error: float = 0.0,
                  noise_sd: float = 0.0, counts_per_turn: float = 16, gear_ratio: float = 275,
                  drum_diameter: float = 0.014) -> Encoder:
    """The motor encoder of the winch: :func:`winch_count` m per count (paper Section 8).

    It reads the cable paid out, i.e. the unstretched length lB0: the counts are relative to the
    winch's zero, so ``offset = -gain * (lB0 at count zero)`` [m].
    """
    return Encoder(name, winch_count(counts_per_turn, gear_ratio, drum_diameter), offset,
                   scale_error, noise_sd, 0.0)


@dataclass(frozen=True)
class Sensors:
    """The sensors of one experiment: winch encoder, spring-branch encoder, optional EE2 encoder.

    The EE2 encoder reads lE, EE2's distance from E along the rod (the paper's Section 8 "lD").

    Parameters
    ----------
    lB0, lA
        Encoders reading the winch's unstretched length and the spring branch length [m].
    lE
        Encoder reading EE2's position along the rod [m], or None.
    """

    lB0: Encoder
    lA: Encoder
    lE: Encoder | None = None

    def __post_init__(self) -> None:
        for key in ("lB0", "lA", "lE"):
            v = getattr(self, key)
            if not (isinstance(v, Encoder) or (key == "lE" and v is None)):
                raise InvalidInputError(key, v, "an Encoder" + (" or None" if key == "lE" else ""))

    @classmethod
    def prototype(cls, *, lE: bool = True) -> Sensors:
        """The paper's prototype (Section 8): motor encoder, LX-EP-40 on lA and (``lE``) on EE2."""
        return cls(winch_encoder(), lx_ep_40("lA"), lx_ep_40("lE") if lE else None)

    def channels(self) -> dict[str, Encoder]:
        """The encoders by channel name (``lE`` only if present)."""
        out = {"lB0": self.lB0, "lA": self.lA}
        if self.lE is not None:
            out["lE"] = self.lE
        return out
