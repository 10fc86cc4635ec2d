"""The parameters that identification can fit: their units, scales and where they live."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from cdpr.errors import InvalidInputError

__all__ = ["FITTABLE", "MODEL_PARAMETERS", "SENSOR_PARAMETERS", "Parameter", "check_fit"]


@dataclass(frozen=True)
class Parameter:
    """A fittable parameter.

    Attributes
    ----------
    name
        Its name in ``--fit`` and in reports.
    unit
        SI unit.
    scale
        Typical size of a change [unit]: the fit's variable is ``(value - start) / scale``.
    channel, field
        For a sensor parameter, the channel (``"lB0"``, ``"lA"``, ``"lE"``) and the encoder
        field (``"offset"`` [m] or ``"scale_error"`` [-]); None for a model parameter.
    """

    name: str
    unit: str
    scale: float
    channel: str | None = None
    field: str | None = None


_ALL = [
    Parameter("EA_B", "N", 100.0), Parameter("EA_D", "N", 100.0),
    Parameter("kA", "N/m", 10.0), Parameter("lA0", "m", 0.01), Parameter("F_enc", "N", 1.0),
    Parameter("mass_EE2", "kg", 0.1), Parameter("mass_C", "kg", 0.01),
    Parameter("lD0", "m", 0.01),
]
for _ch in ("lB0", "lA", "lE"):
    _ALL += [Parameter(f"{_ch}_offset", "m", 1e-3, _ch, "offset"),
             Parameter(f"{_ch}_scale", "-", 1e-2, _ch, "scale_error")]

#: Every fittable parameter by name.
FITTABLE = {p.name: p for p in _ALL}
#: Fields of the compliant actuator (written into the fitted model file).
MODEL_PARAMETERS = tuple(p.name for p in _ALL if p.channel is None)
#: Encoder offsets [m] and scale errors [-] of the three channels.
SENSOR_PARAMETERS = tuple(p.name for p in _ALL if p.channel is not None)


def check_fit(fit: str | Sequence[str]) -> tuple[str, ...]:
    """The names to fit, from a sequence or a comma-separated string, checked and de-duplicated.

    Besides :data:`FITTABLE`, ``"spring_curve"`` asks for the spring's force table
    (:mod:`cdpr.identify.spring_fit`).

    Raises
    ------
    InvalidInputError
        If a name is unknown, repeated, or none is given.
    """
    names = [s.strip() for s in fit.split(",")] if isinstance(fit, str) else list(fit)
    if not names or any(not isinstance(n, str) or not n for n in names):
        raise InvalidInputError("fit", fit, f"one or more names among {sorted(FITTABLE)}")
    for n in names:
        if n not in FITTABLE and n != "spring_curve":
            raise InvalidInputError("fit", n, f"a name among {sorted(FITTABLE)} or spring_curve")
    if len(set(names)) != len(names):
        raise InvalidInputError("fit", fit, "each name once")
    return tuple(names)
