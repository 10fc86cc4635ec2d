"""Matplotlib set-up shared by every figure of cdpr: a headless backend and :func:`save_figure`.

Figures use the Agg backend when no display is available, so they work in CI and over SSH.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import matplotlib

if matplotlib.get_backend().lower() not in ("agg", "module://matplotlib_inline.backend_inline") and (
    not os.environ.get("DISPLAY")
):  # pragma: no cover - depends on the environment
    matplotlib.use("Agg")
import matplotlib.pyplot as plt

__all__ = ["plt", "save_figure"]


def save_figure(fig: Any, path: str | Path | None) -> Any:
    """Save ``fig`` to ``path`` (PNG/PDF by suffix; folders created) if given, and return it."""
    if path is not None:
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(p, dpi=130, bbox_inches="tight")
    return fig
