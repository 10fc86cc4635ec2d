"""Plots of an identification: residuals per channel and run, the fitted spring curve."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from cdpr.errors import InvalidInputError
from cdpr.figures import plt, save_figure
from cdpr.identify.results import IdentificationResult

__all__ = ["plot_residuals", "plot_spring_curve"]


def plot_residuals(result: IdentificationResult, path: str | Path | None = None) -> Any:
    """Residuals [mm] of each channel (lA, lE) against the sample index, one line per run.

    Dashed lines mark +-2 sd of the channel's encoder (the fit's weights).
    """
    if not result.identifiable:
        raise InvalidInputError("result", result.diagnosis.message(), "a fitted result")
    chans = [c for c in ("lA", "lE") if any(c in r for r in result.residuals.values())]
    fig, axes = plt.subplots(len(chans), 1, figsize=(7, 2.6 * len(chans)), squeeze=False)
    sensors = result.sensors.channels() if result.sensors is not None else {}
    for ax, ch in zip(axes[:, 0], chans, strict=True):
        for name, res in result.residuals.items():
            if ch in res:
                ax.plot(1e3 * res[ch], ".-", ms=3, lw=0.6, label=name)
        if ch in sensors:
            sd = sensors[ch].reading_sd * 1e3
            for s in (-2 * sd, 2 * sd):
                ax.axhline(s, color="k", ls="--", lw=0.6)
        ax.axhline(0.0, color="k", lw=0.4)
        ax.set_ylabel(f"{ch} residual [mm]")
        ax.legend(fontsize=7)
    axes[-1, 0].set_xlabel("sample")
    fig.suptitle(f"fit of {', '.join(result.names)}: chi2/dof = "
                 f"{result.chi2 / max(result.dof, 1):.2f}", fontsize=9)
    fig.tight_layout()
    return save_figure(fig, path)


def plot_spring_curve(result: IdentificationResult, truth: Any = None,
                      path: str | Path | None = None) -> Any:
    """The fitted spring force [N] against the extension lA - lA0 [mm], with its 95 % band.

    Parameters
    ----------
    result
        A fit with ``spring_curve``.
    truth
        Optional callable ``F(x)`` [N] of the extension [m] to draw (e.g. the true actuator's
        ``spring_force``); the starting law is drawn dashed.
    path
        Where to save the figure (None: return it only).
    """
    c = result.spring_curve
    if not result.identifiable or c is None:
        raise InvalidInputError("result", result.names, "a fitted result with spring_curve")
    x = np.linspace(c.extensions[0], c.extensions[-1], 200)
    f, lo, hi = c.band(x)
    fig, ax = plt.subplots(figsize=(6, 3.6))
    ax.fill_between(1e3 * x, lo, hi, alpha=0.3, label="95 % band")
    ax.plot(1e3 * x, f, label="fitted")
    klo, khi = c.ci95
    ax.errorbar(1e3 * c.extensions, c.forces, yerr=[c.forces - klo, khi - c.forces], fmt="o",
                ms=3, capsize=2, label="knots")
    ax.plot(1e3 * c.extensions, c.start, "k--", lw=0.8, label="start")
    if truth is not None:
        ax.plot(1e3 * x, truth(x), "r:", label="truth")
    ax.set_xlabel("extension lA - lA0 [mm]")
    ax.set_ylabel("spring force [N]")
    ax.legend(fontsize=7)
    fig.tight_layout()
    return save_figure(fig, path)
