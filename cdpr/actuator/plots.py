"""Figures of actuator results: the paper's Figures 12-15 analogues of a sweep.

Non-physical samples (not converged, a cable pushing, EE2 off its rod) are not drawn at all:
past the slack point a tension would otherwise be drawn negative. Physical samples flagged by a
validity check (the spring beyond its linear range...) are drawn faint, and the legend says so.
Functions return the figure and, given ``path``, save it (PNG/PDF by suffix).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from cdpr.actuator.results import EquilibriumResult
from cdpr.figures import plt, save_figure

__all__ = ["FAINT_NOTE", "draw_masked", "faint_legend", "physical", "plot_sweep"]

#: Legend entry of the faint segments.
FAINT_NOTE = "faint: flagged (spring beyond its linear range...); past slack / off the rod: not drawn"


def physical(res: EquilibriumResult) -> np.ndarray:
    """Samples that exist physically: converged, both cables taut, EE2 on its rod, (N,) bool."""
    return (np.asarray(res.converged, bool) & np.asarray(res.taut_B, bool)
            & np.asarray(res.taut_D, bool) & np.asarray(res.on_rod, bool)).reshape(-1)


def draw_masked(ax: Any, xs: np.ndarray, ys: np.ndarray, ok: np.ndarray, flagged: np.ndarray,
                label: str, **style: Any) -> None:
    """Plot ``ys`` where ``ok``, faint where ``flagged``, nothing elsewhere (one colour)."""
    line, = ax.plot(xs, np.where(ok, ys, np.nan), label=label, **style)
    ax.plot(xs, np.where(flagged, ys, np.nan), color=line.get_color(), alpha=0.25, lw=1,
            ls=style.get("ls", "-"))


def faint_legend(ax: Any) -> None:
    """Add the faint-segment note (:data:`FAINT_NOTE`) to an axis' legend."""
    ax.plot([], [], color="0.5", alpha=0.25, lw=1, label=FAINT_NOTE)
    ax.legend(fontsize=7)


def plot_sweep(result: EquilibriumResult | Mapping[str, EquilibriumResult],
                     path: str | Path | None = None, *, x: str = "lB0", title: str = "") -> Any:
    """Figures 12-15 analogues of a sweep: lE, lA, tB and tD against ``x``.

    Parameters
    ----------
    result
        One result (N samples) or ``{label: result}`` to overlay several.
    path
        File to save to (optional).
    x
        Field on the horizontal axis (``"lB0"`` [m] or ``"lE"`` [m]), drawn in mm.
    title
        Figure title; the faint-segment note stays in the legend.
    """
    results = {"": result} if not isinstance(result, Mapping) else dict(result)
    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    panels = [
        ("lE", "lE: EE2 along the rod [mm]", 1e3, "Fig. 12 analogue"),
        ("lA", "lA: spring/sensor length [mm]", 1e3, "Fig. 13a analogue"),
        ("tension_B", "tB: winch cable tension [N]", 1.0, "Fig. 14 analogue"),
        ("tension_D", "tD: cable C-D tension [N]", 1.0, "Fig. 15 analogue"),
    ]
    for ax, (field, label, scale, fig_name) in zip(axes.flat, panels, strict=True):
        for name, res in results.items():
            phys = physical(res)
            valid = np.asarray(res.valid, bool).reshape(-1) & phys
            xs = np.asarray(getattr(res, x), float).reshape(-1) * 1e3
            ys = np.asarray(getattr(res, field), float).reshape(-1) * scale
            draw_masked(ax, xs, ys, valid, phys & ~valid, name or res.method)
        ax.set_ylabel(label)
        ax.set_title(fig_name, fontsize=9)
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel(f"{x} [mm]")
    faint_legend(axes[0, 0])
    fig.suptitle(title or "Compliant actuator sweep")
    fig.tight_layout()
    return save_figure(fig, path)
