"""The optional MuJoCo dependency: import with a clear error, its version, MJCF number formatting."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from cdpr.errors import CdprError

__all__ = ["MujocoNotInstalledError", "import_mujoco", "mjcf_number", "mjcf_vector", "mujoco_version"]


class MujocoNotInstalledError(CdprError, ImportError):
    """MuJoCo (the optional ``mujoco`` extra) is not installed."""


def import_mujoco() -> Any:
    """The ``mujoco`` module (MujocoNotInstalledError, with the install command, without it)."""
    try:
        import mujoco
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise MujocoNotInstalledError(
            'cdpr.mujoco.check needs MuJoCo: pip install "cdpr[mujoco]"'
        ) from exc
    return mujoco


def mujoco_version() -> str:
    """Version string of the installed MuJoCo.

    Raises
    ------
    MujocoNotInstalledError
        If MuJoCo is not installed.

    """
    return str(import_mujoco().__version__)


def mjcf_number(x: float) -> str:
    """A number for an MJCF attribute, written exactly (``repr`` of the float)."""
    return repr(float(x))


def mjcf_vector(v: Iterable[float]) -> str:
    """A vector for an MJCF attribute: exact numbers separated by spaces."""
    return " ".join(mjcf_number(x) for x in v)
