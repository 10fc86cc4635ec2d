"""Figures of actuator results: the paper's Figures 12-15 analogues and comparison plots.

Functions return the figure and, given ``path``, save it (PNG/PDF by suffix).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from cdpr.actuator.results import EquilibriumResult
from cdpr.figures import plt, save_figure

__all__ = ["plot_sweep"]


def plot_sweep(result: EquilibriumResult | Mapping[str, EquilibriumResult],
               path: str | Path | None = None, *, x: str = "lB0", title: str = "") -> Any:
    """Figures 12-15 analogues: lE, lA, tB and tD against the winch length lB0.

    Parameters
    ----------
    result
        One result (N samples) or ``{label: result}`` to overlay several methods.
    path
        File to save to (optional).
    x
        Field on the horizontal axis (``"lB0"`` [m] or ``"lE"`` [m]).
    title
        Figure title.

    Notes
    -----
    Invalid samples (slack cable, spring outside its linear range, off the rod...) are drawn
    faint, so the physical range stands out.
    """
    results = {"": result} if isinstance(result, EquilibriumResult) else dict(result)
    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    panels = [
        ("lE", "lE: EE2 along the rod [mm]", 1e3, "Fig. 12 analogue"),
        ("lA", "lA: spring/sensor length [mm]", 1e3, "Fig. 13a analogue"),
        ("tension_B", "tB: winch cable tension [N]", 1.0, "Fig. 14 analogue"),
        ("tension_D", "tD: cable C-D tension [N]", 1.0, "Fig. 15 analogue"),
    ]
    for ax, (field, label, scale, fig_name) in zip(axes.flat, panels, strict=True):
        for name, res in results.items():
            xs = np.asarray(getattr(res, x)) * 1e3
            ys = np.asarray(getattr(res, field)) * scale
            ok = np.asarray(res.valid)
            line, = ax.plot(xs, np.where(ok, ys, np.nan), label=name or res.method)
            ax.plot(xs, np.where(ok, np.nan, ys), color=line.get_color(), alpha=0.25, lw=1)
        ax.set_ylabel(label)
        ax.set_title(fig_name, fontsize=9)
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel(f"{x} [mm]")
    if len(results) > 1 or next(iter(results)):
        axes[0, 0].legend(fontsize=8)
    fig.suptitle(title or "Compliant actuator sweep (faint: outside the valid range)")
    fig.tight_layout()
    return save_figure(fig, path)
