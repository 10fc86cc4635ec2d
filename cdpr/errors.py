"""One exception tree for cdpr.

Every error raised on purpose by cdpr derives from :class:`CdprError`, so a caller can catch the
package's failures in one clause. Errors caused by the caller's input also derive from
:class:`ValueError`, and carry the offending argument name and value as attributes.
"""

from __future__ import annotations

from typing import Any


class CdprError(Exception):
    """Base class of every error raised on purpose by cdpr."""


class InvalidInputError(CdprError, ValueError):
    """An argument has a wrong value, shape or type.

    Parameters
    ----------
    name
        Name of the offending argument or model field (dotted path for model files).
    value
        The value received.
    expected
        What was expected, in words ("a finite float > 0 [kg]").
    """

    def __init__(self, name: str, value: Any, expected: str) -> None:
        self.name = name
        self.value = value
        self.expected = expected
        super().__init__(f"{name} = {_short(value)}: expected {expected}")


class ModelFileError(InvalidInputError):
    """A robot description (TOML file or dict) is malformed.

    ``name`` is the dotted path of the field, e.g. ``cables[2].tension_min``.
    """


class DataFileError(InvalidInputError):
    """A measurement file (an experiment's CSV or NPZ) is malformed.

    ``name`` says where: the file, and the column and row when one applies.

    Attributes
    ----------
    path
        The file, or ``"<data>"`` for arrays given directly.
    column
        The offending column's header (e.g. ``"lA [m]"``), or None.
    row
        The offending sample's index (0-based, data rows only), or None.
    line
        Its line in a CSV file (1-based), or None.
    """

    def __init__(self, path: str, value: Any, expected: str, *, column: str | None = None,
                 row: int | None = None, line: int | None = None) -> None:
        self.path = path
        self.column = column
        self.row = row
        self.line = line
        where = path
        if line is not None:
            where += f":{line}"
        if row is not None:
            where += f" row {row}"
        if column is not None:
            where += f" column {column!r}"
        super().__init__(where, value, expected)


class UnknownMethodError(InvalidInputError):
    """A ``method=`` or ``solver=`` name is not known or its backend is not installed."""


class PhysicsError(CdprError):
    """The requested state does not exist physically (slack cable, out of range...)."""


class UnreachableError(PhysicsError, ValueError):
    """The compliant actuator cannot reach the requested state.

    Attributes
    ----------
    limit
        Name of the limit hit: ``"slack_B"``, ``"slack_D"``, ``"spring_range"``, ``"rod_end"``,
        ``"winch_tension"``, ``"geometry"``...
    value
        The offending input or state value, when one applies.
    index, time
        Sample index and its time [s] along a path, when the error comes from one.
    """

    def __init__(self, message: str, limit: str, value: Any = None, *,
                 index: int | None = None, time: float | None = None) -> None:
        self.limit = limit
        self.value = value
        self.index = index
        self.time = time
        super().__init__(message)


class SlackCableError(UnreachableError):
    """A cable would have to push (tension <= 0) to hold the requested state."""


class SingularGeometryError(PhysicsError):
    """The geometry is degenerate (coincident points, rank-deficient wrench matrix...)."""


class ConvergenceError(CdprError):
    """A numerical solver did not converge to the requested tolerance.

    Attributes
    ----------
    residual
        Infinity norm of the equation residual at the last iterate, in the equations' units.
    """

    def __init__(self, message: str, residual: float = float("nan")) -> None:
        self.residual = residual
        super().__init__(message)


class InfeasibleTensionError(PhysicsError):
    """No tension distribution satisfies the bounds and the wrench equilibrium."""

    def __init__(self, message: str, reason: str = "") -> None:
        self.reason = reason
        super().__init__(message)


def _short(value: Any, limit: int = 80) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."
