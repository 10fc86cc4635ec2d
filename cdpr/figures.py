"""Matplotlib set-up shared by every figure of cdpr: a headless backend and :func:`save_figure`.

Figures use the Agg backend when no display is available, so they work in CI and over SSH.
Matplotlib is imported on the first use of :data:`plt` (a proxy of ``matplotlib.pyplot``), not
when cdpr is imported: ``import cdpr`` stays fast for users who draw nothing.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

__all__ = ["plt", "pyplot", "save_figure"]


def pyplot() -> Any:
    """``matplotlib.pyplot``, imported on first use with a headless backend when there is no display."""
    import matplotlib

    if matplotlib.get_backend().lower() not in (
        "agg", "module://matplotlib_inline.backend_inline"
    ) and not os.environ.get("DISPLAY"):  # pragma: no cover - depends on the environment
        matplotlib.use("Agg")
    import matplotlib.pyplot

    return matplotlib.pyplot


class _Pyplot:
    """Stands for ``matplotlib.pyplot``: every attribute is read from it, imported on first use."""

    def __getattr__(self, name: str) -> Any:
        return getattr(pyplot(), name)

    def __repr__(self) -> str:
        return "<matplotlib.pyplot, imported on first use>"


#: ``matplotlib.pyplot`` (``plt.subplots(...)``), imported when first used.
plt = _Pyplot()


def save_figure(fig: Any, path: str | Path | None) -> Any:
    """Save ``fig`` to ``path`` (PNG/PDF by suffix; folders created) if given, and return it."""
    if path is not None:
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(p, dpi=130, bbox_inches="tight")
    return fig
