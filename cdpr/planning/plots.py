"""Figure of a winch plan: command, speed, EE2's lE and the branch tensions against time."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from cdpr.figures import plt, save_figure
from cdpr.planning.results import WinchPlan

__all__ = ["plot_plan"]


def plot_plan(plan: WinchPlan, path: str | Path | None = None, *, title: str = "") -> Any:
    """Plot a plan: lB0(t), winch speed with its limit, lE(t) with the rod ends, tensions.

    Parameters
    ----------
    plan
        The :class:`~cdpr.planning.results.WinchPlan`.
    path
        File to save to (PNG/PDF by suffix), optional.
    title
        Figure title (default: the objective and IPOPT's status).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    lim = plan.limits
    ax[0, 0].plot(plan.t, plan.lB0 * 1e3, label="lB0 (winch command)")
    ax[0, 0].set_ylabel("lB0 [mm]")
    ax[0, 1].plot(plan.t, plan.winch_speed * 1e3, label="dlB0/dt")
    for s in (-1, 1):
        ax[0, 1].axhline(s * lim.v_max * 1e3, color="r", ls="--", lw=1,
                         label="speed limit v_max" if s > 0 else None)
    ax[0, 1].set_ylabel("winch speed [mm/s]")
    ax[1, 0].plot(plan.t, plan.lE * 1e3, label="lE (predicted)")
    if np.any(np.isfinite(plan.lE_ref)):
        ax[1, 0].plot(plan.t, plan.lE_ref * 1e3, "k:", label="lE reference")
    for v, label in ((0.0, "rod top E (lE = 0)"),
                     (plan.rod_length, f"rod end (lE = {plan.rod_length * 1e3:g} mm)")):
        ax[1, 0].axhline(v * 1e3, color="r", ls="--", lw=1, label=label)
    ax[1, 0].set_ylabel("lE [mm]")
    for name, label in (("tension_A", "tA"), ("tension_B", "tB"), ("tension_D", "tD")):
        ax[1, 1].plot(plan.t, getattr(plan, name), label=label)
    ax[1, 1].axhline(lim.tension_min, color="r", ls="--", lw=1, label="tension_min")
    ax[1, 1].axhline(plan.tension_B_max, color="m", ls="--", lw=1, label="winch tension_max")
    ax[1, 1].set_ylabel("tension [N]")
    for a in ax.flat:
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    for a in ax[1]:
        a.set_xlabel("t [s]")
    fig.suptitle(title or f"{plan.objective} plan: {plan.status}")
    return save_figure(fig, path)
