"""Residual plots of an identification: measured minus fitted readings per channel and run."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from cdpr.errors import InvalidInputError
from cdpr.figures import plt, save_figure
from cdpr.identify.results import IdentificationResult

__all__ = ["plot_residuals"]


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
