"""Figures of the paper's simulated experiment, drawn as the paper draws Figs. 12-15.

The paper plots, over the sample number, the simulated value against the method's (Fig. 12: LD,
EE2's position on the rod; Fig. 13: the inputs, (a) lA, the sensor, (b) lB, the winch; Fig. 14:
tau_B; Fig. 15: tau_D). :func:`plot_experiment` draws the same panels for one reference and each
method, plus the lE error (eq. 40, Table 4's quantity), because on the paper's scales the methods
lie within a line width of the reference.

Conventions: one colour per method in every panel (:data:`METHOD_COLORS`, the reference black);
a method that coincides with another to within :data:`COINCIDE_MM` is drawn with open markers
and its legend entry says which one it hides under; samples where the reference has a slack
cable or EE2 off the rod are not drawn; the samples with the spring beyond its linear range are
shaded grey and labelled so (the tables call the samples a method gave no answer for
"without an answer", a different thing); one legend below the panels, over no data.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from cdpr.figures import plt, save_figure

__all__ = ["COINCIDE_MM", "METHOD_COLORS", "SPRING_NOTE", "plot_experiment"]

#: Colour of each method, the same in every panel and figure.
METHOD_COLORS = {"paper": "tab:blue", "fixed-point": "tab:orange", "newton": "tab:green",
                 "newton-predict": "tab:red"}
#: Two methods whose lE differ by less than this [mm] everywhere are drawn as coinciding.
COINCIDE_MM = 1e-3
#: Label of the shaded samples.
SPRING_NOTE = "grey band: spring beyond its linear range (reference)"


def _spans(ax: Any, x: np.ndarray, flag: np.ndarray) -> None:
    """Shade the runs of samples where ``flag`` holds."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], flag.astype(int), [0]])))
    for a, b in zip(edges[::2], edges[1::2], strict=True):
        ax.axvspan(x[a] - 0.5, x[b - 1] + 0.5, color="0.85", lw=0, zorder=0)


def _coincides(comp: Any, name: str, drawn: list[str]) -> str | None:
    """The earlier-drawn method whose lE this one's lies within :data:`COINCIDE_MM` of."""
    ok = comp.reference.compared & comp.estimates[name]["valid"]
    for other in drawn:
        both = ok & comp.estimates[other]["valid"]
        d = (comp.estimates[name]["lE"] - comp.estimates[other]["lE"])[both] * 1e3
        if d.size and np.max(np.abs(d)) < COINCIDE_MM:
            return other
    return None


def plot_experiment(comp: Any, path: str | Path | None = None, *, title: str = "") -> Any:
    """Figs. 12-15 analogues of one reference: theory and simulation over the sample number.

    Parameters
    ----------
    comp
        The methods against one reference (:class:`cdpr.paper.experiment.Comparison`).
    path
        File to save to (optional; PNG/PDF by suffix).
    title
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
        Panels (a) Fig. 12, lE [mm]; (b) Fig. 13(a), the input lA [mm]; (c) Fig. 13(b), the
        input lB0 [mm]; (d) Fig. 14, tB [N]; (e) Fig. 15, tD [N] by eq. 39 (solid) and eq. 30
        (dotted, the force triangle); (f) the lE error (eq. 40) [mm].
    """
    ref = comp.reference
    x = np.arange(len(ref.lB0))
    shown = np.where(ref.compared, 1.0, np.nan)
    fig, axes = plt.subplots(3, 2, figsize=(11, 10), sharex=True)
    ax = dict(zip("abcdef", axes.ravel(), strict=True))
    for a in ax.values():
        _spans(a, x, ref.compared & ~ref.spring_linear)
        a.grid(alpha=0.3)
    sim = f"reference ({ref.name})"
    ax["a"].plot(x, ref.lE * 1e3 * shown, color="k", lw=3, alpha=0.35, label=sim)
    ax["b"].plot(x, ref.lA * 1e3, color="k", lw=1.5)
    ax["c"].plot(x, ref.lB0 * 1e3, color="k", lw=1.5)
    ax["d"].plot(x, ref.tension_B * shown, color="k", lw=3, alpha=0.35)
    ax["e"].plot(x, ref.tension_D * shown, color="k", lw=3, alpha=0.35)
    ax["f"].axhline(0.0, color="k", lw=0.8)
    drawn: list[str] = []
    for name, est in comp.estimates.items():
        color = METHOD_COLORS.get(name, None)
        ok = np.where(ref.compared & est["valid"], 1.0, np.nan)
        under = _coincides(comp, name, drawn)
        style: dict[str, Any] = {"color": color, "lw": 1.1, "gid": name}
        label = name
        if under is not None:
            style.update(ls="none", marker="o", mfc="none", markevery=max(len(x) // 25, 1), ms=5)
            label = f"{name} (= {under} within {COINCIDE_MM:g} mm)"
        ax["a"].plot(x, est["lE"] * 1e3 * ok, label=label, **style)
        ax["d"].plot(x, est["tension_B"] * ok, **style)
        ax["e"].plot(x, est["tension_D"] * ok, **style)
        ax["f"].plot(x, (est["lE"] - ref.lE) * 1e3 * ok, **style)
        if name == "paper":
            ax["e"].plot(x, est["tension_D_triangle"] * ok, color=color, ls=":", lw=1.1,
                         label="paper, tD of the force triangle (eq. 30)")
        drawn.append(name)
    names = {"a": ("(a) Fig. 12: EE2's position lE (the paper's LD)", "lE [mm]"),
             "b": ("(b) Fig. 13(a): input lA, the sensor (reference's)", "lA [mm]"),
             "c": ("(c) Fig. 13(b): input lB0, the winch", "lB0 [mm]"),
             "d": ("(d) Fig. 14: tension tB", "tB [N]"),
             "e": ("(e) Fig. 15: tension tD (eq. 39 solid, eq. 30 dotted)", "tD [N]"),
             "f": ("(f) lE error, calculated - reference (eq. 40, Table 4)", "lE error [mm]")}
    for k, (t, y) in names.items():
        ax[k].set_title(t, fontsize=9)
        ax[k].set_ylabel(y)
    for a in axes[-1]:
        a.set_xlabel("sample")
    handles, labels = [], []
    for a in (ax["a"], ax["e"]):
        h, lab = a.get_legend_handles_labels()
        handles += h
        labels += lab
    from matplotlib.patches import Patch

    handles.append(Patch(color="0.85"))
    labels.append(SPRING_NOTE)
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=8, frameon=False)
    note = ("methods in colour, the reference thick grey; (f) and summary.md's tables give the"
            " differences, small on the scales of (a), (d) and (e)")
    fig.suptitle((title or f"Figs. 12-15 analogues against the {ref.name} reference")
                 + "\n" + note, fontsize=10)
    fig.tight_layout(rect=(0, 0.07, 1, 0.97))
    return save_figure(fig, path)
