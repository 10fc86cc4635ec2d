"""Figure of the paper's simulated experiment: the estimators' errors against the truth.

Non-physical samples (not converged, a cable pushing, EE2 off its rod) are not drawn at all:
past the slack point a tension would otherwise be drawn negative. Physical samples flagged by a
validity check (the spring beyond its linear range...) are drawn faint, and the legend says so.
Functions return the figure and, given ``path``, save it (PNG/PDF by suffix).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from cdpr.actuator.plots import draw_masked, faint_legend, physical
from cdpr.figures import plt, save_figure

if TYPE_CHECKING:
    from cdpr.actuator.results import EquilibriumResult

__all__ = ["plot_experiment"]

def plot_experiment(lB0: np.ndarray, reference: EquilibriumResult,
                    estimates: Mapping[str, dict[str, np.ndarray]], path: str | Path | None = None,
                    *, title: str = "") -> Any:
    """The simulated experiment as errors against the truth (Tables 4-6 as a picture).

    Parameters
    ----------
    lB0
        Winch ramp [m], (N,).
    reference
        The simulated truth.
    estimates
        ``{method: {"lE": (N,), "tension_B": (N,), "tension_D": (N,), "valid": (N,) bool}}``,
        optionally ``"tension_D_triangle"`` (the paper's eq. 30 value beside its eq. 39 tD).
    path
        File to save to (optional).
    title
        Figure title.

    Notes
    -----
    The estimators are fed the truth's lA, so lA is not drawn (it is the same curve for every
    method by construction). Panel (a) is the truth's lE (Fig. 12 context); (b)-(d) are each
    method's signed errors (eq. 40: calculated - simulated) of lE, tB and tD, drawn where the
    truth is physical.
    """
    x = np.asarray(lB0, float) * 1e3
    phys = physical(reference)
    valid_ref = np.asarray(reference.valid, bool).reshape(-1) & phys
    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5), sharex=True)
    draw_masked(axes[0, 0], x, np.asarray(reference.lE, float) * 1e3, valid_ref, phys & ~valid_ref,
          "simulation (truth)", color="k")
    axes[0, 0].set_ylabel("lE [mm]")
    axes[0, 0].set_title("(a) the truth's lE (Fig. 12 context)", fontsize=9)
    faint_legend(axes[0, 0])
    panels = [(axes[0, 1], "lE", 1e3, "lE error [mm]", "(b) lE error (Fig. 12 / Table 4)"),
              (axes[1, 0], "tension_B", 1.0, "tB error [N]", "(c) tB error (Fig. 14 / Table 5)"),
              (axes[1, 1], "tension_D", 1.0, "tD error [N]", "(d) tD error (Fig. 15 / Table 6)")]
    for ax, field, scale, label, name in panels:
        truth = np.asarray(getattr(reference, field), float)
        for method, est in estimates.items():
            ok = phys & np.asarray(est["valid"], bool)
            ax.plot(x, np.where(ok, (np.asarray(est[field]) - truth) * scale, np.nan), label=method)
            if field == "tension_D" and "tension_D_triangle" in est:
                ax.plot(x, np.where(ok, np.asarray(est["tension_D_triangle"]) - truth, np.nan),
                        ls=":", label=f"{method}, triangle (eq. 30)")
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_ylabel(label)
        ax.set_title(name, fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    for ax in axes[1]:
        ax.set_xlabel("lB0 [mm]")
    fig.suptitle(title or "Simulated experiment: errors against the simulation")
    fig.tight_layout()
    return save_figure(fig, path)
