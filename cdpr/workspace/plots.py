"""Figures of workspace maps: feasible region and margin on a slice, feasible lE range.

Axes in metres, the frame's anchors (and winch exits B) projected on the slice plane, EE1's
outline (its cable attachments) drawn at the model's pose. Uses :func:`cdpr.figures.save_figure`
(Agg without a display).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from cdpr.figures import plt, save_figure

if TYPE_CHECKING:
    from cdpr.workspace.result import WorkspaceMap

__all__ = ["plot_map"]


def _slice_axes(wmap: WorkspaceMap) -> tuple[str, str, tuple[int, int]]:
    g = wmap.grid
    free = [(name, d) for d, name in enumerate("xyz") if getattr(g, name).size > 1]
    if len(free) != 2 or g.shape[0] != 1:
        raise ValueError("plot_map draws 2-D slices at one orientation: "
                         f"grid shape {g.shape} (n_rot, nx, ny, nz)")
    return free[0][0], free[1][0], (free[0][1], free[1][1])


def plot_map(wmap: WorkspaceMap, path: str | Path | None = None, *, title: str = "") -> Any:
    """Slice figure: margin [N] as colour on the feasible region, and (K > 1) the feasible lE range.

    Parameters
    ----------
    wmap
        A map over a 2-D slice (one orientation, one fixed coordinate).
    path
        File to save to (PNG/PDF by suffix).
    title
        Figure title (default: model, slice and lE).

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ValueError
        If the map is not a 2-D slice at one orientation.
    """
    from cdpr.io.model_file import loads

    ha, va, (dh, dv) = _slice_axes(wmap)
    fixed = next(n for n in "xyz" if n not in (ha, va))
    g = wmap.grid
    h, v = getattr(g, ha), getattr(g, va)
    robot = loads(wmap.model_text)
    K = wmap.settings.K
    ncols = 2 if K > 1 else 1
    fig, axes = plt.subplots(1, ncols, figsize=(6.2 * ncols, 5.2), squeeze=False)
    feas = wmap.feasible.reshape(h.size, v.size)
    margin = np.where(feas, wmap.margin.reshape(h.size, v.size), np.nan)
    ext = [h[0] - (h[1] - h[0]) / 2, h[-1] + (h[1] - h[0]) / 2,
           v[0] - (v[1] - v[0]) / 2, v[-1] + (v[1] - v[0]) / 2]
    panels = [(axes[0, 0], margin, "capacity margin [N]", "viridis")]
    if K > 1:
        span = (wmap.lE_max - wmap.lE_min).reshape(h.size, v.size) * 1e3
        panels.append((axes[0, 1], span, "feasible lE range [mm]", "magma"))
    pts = np.array([c.anchor for c in robot.cables])
    Bs = np.array([a.B for a in robot.actuators]).reshape(-1, 3)
    pose = robot.pose
    ee = np.array([pose.to_frame(c.attachment) for c in robot.cables])
    for ax, data, label, cmap in panels:
        ax.imshow(feas.T, origin="lower", extent=ext, cmap="Greys", vmin=-1, vmax=3,
                  aspect="equal", interpolation="nearest")
        im = ax.imshow(data.T, origin="lower", extent=ext, cmap=cmap, aspect="equal",
                       interpolation="nearest")
        fig.colorbar(im, ax=ax, shrink=0.85, label=label)
        ax.scatter(pts[:, dh], pts[:, dv], marker="s", c="k", s=25, label="frame anchors")
        if Bs.size:
            ax.scatter(Bs[:, dh], Bs[:, dv], marker="^", c="tab:red", s=35, label="winch exit B")
        hull = ee[:, [dh, dv]]
        centre = hull.mean(axis=0)
        order = np.argsort(np.arctan2(hull[:, 1] - centre[1], hull[:, 0] - centre[0]))
        loop = np.vstack([hull[order], hull[order][:1]])
        ax.plot(loop[:, 0], loop[:, 1], "-", c="tab:orange", lw=1.5, label="EE1 (model pose)")
        ax.set_xlabel(f"{ha} [m]")
        ax.set_ylabel(f"{va} [m]")
        ax.legend(fontsize=7, loc="upper right")
    lE = wmap.settings.lE
    lE_text = "" if not lE else (f", lE = {lE[0] * 1e3:.0f} mm" if len(lE) == 1 else
                                 f", lE in [{lE[0] * 1e3:.0f}, {lE[-1] * 1e3:.0f}] mm x {len(lE)}")
    fixed_v = float(getattr(g, fixed)[0])
    fig.suptitle(title or f"{wmap.model_name}: tension-feasible poses at {fixed} = {fixed_v:g} m"
                 f"{lE_text} ({100 * wmap.fraction:.1f} % of the slice; grey: infeasible)")
    fig.tight_layout()
    return save_figure(fig, path)
