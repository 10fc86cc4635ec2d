"""Draw the labelled sketch of the reconfigurable end effector: ``docs/mechanism.png``.

Run from the repository's root: ``python docs/scripts/draw_mechanism.py``. A schematic, not to
scale: EE1 held by ordinary cables, the rod fixed to EE1 from E, EE2 sliding on it at D, and the
compliant actuator: the winch cable from B to the node C, which splits into the spring + linear
sensor to A on EE1 and the plain cable C-D to EE2 (the paper's Figs. 1-3; docs/model.md).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

OUT = Path(__file__).resolve().parents[1] / "mechanism.png"


def _spring(p: np.ndarray, q: np.ndarray, turns: int = 7, width: float = 0.05) -> np.ndarray:
    """A zigzag from p to q (the spring), as an (n, 2) polyline."""
    d = q - p
    n = np.array([-d[1], d[0]]) / np.linalg.norm(d)
    s = np.linspace(0.2, 0.8, 2 * turns + 1)
    pts = [p] + [p + si * d + ((-1) ** k) * width * n for k, si in enumerate(s[1:-1])] + [q]
    return np.vstack([p, p + 0.2 * d, *pts[1:-1], p + 0.8 * d, q])


def main() -> None:
    """Write docs/mechanism.png."""
    fig, ax = plt.subplots(figsize=(7.0, 5.2))
    ax.set_aspect("equal")
    ax.axis("off")
    # EE1: a platform held by the robot's ordinary cables (drawn to two frame corners).
    ee1 = np.array([[-0.9, 0.0], [0.9, 0.0], [0.9, 0.35], [-0.9, 0.35], [-0.9, 0.0]])
    ax.fill(ee1[:, 0], ee1[:, 1], color="#d9e6f2", ec="#1f4e79", lw=1.5, zorder=2)
    ax.text(-0.8, 0.1, "EE1", fontsize=13, weight="bold", color="#1f4e79", zorder=5)
    for corner, anchor in (([-0.9, 0.35], [-2.2, 2.6]), ([0.9, 0.35], [1.2, 2.9])):
        ax.plot(*zip(corner, anchor, strict=True), color="grey", lw=1.2, zorder=1)
    ax.text(-2.15, 2.35, "ordinary cables\n(to the frame)", color="grey", fontsize=9)
    # The rod, fixed to EE1 at E, pointing down; EE2 slides on it, D is its point on the rod.
    E = np.array([0.35, 0.0])
    rod_end = np.array([0.35, -2.3])
    ax.plot(*zip(E, rod_end, strict=True), color="black", lw=4, solid_capstyle="butt", zorder=3)
    D = np.array([0.35, -1.55])
    ax.add_patch(plt.Rectangle((D[0] - 0.16, D[1] - 0.14), 0.32, 0.28, color="#c55a11", zorder=4))
    ax.text(D[0] + 0.22, D[1] - 0.33, "EE2 (slides on the rod)", color="#c55a11", fontsize=10,
            weight="bold")
    # Points of the compliant actuator.
    B = np.array([2.6, 2.5])
    C = np.array([1.6, -0.55])
    A = np.array([-0.45, 0.0])
    ax.plot(*zip(B, C, strict=True), color="#2e7d32", lw=2, zorder=3)
    ax.plot(*_spring(A, C).T, color="#6a1b9a", lw=1.6, zorder=3)
    ax.plot(*zip(C, D, strict=True), color="#2e7d32", lw=2, zorder=3)
    ax.add_patch(plt.Circle(B, 0.12, fc="white", ec="black", lw=1.5, zorder=4))
    for name, p, off in (("A", A, (-0.25, -0.28)), ("B", B, (0.18, 0.05)), ("C", C, (0.12, -0.2)),
                         ("D", D, (-0.55, -0.05)), ("E", E, (0.1, 0.08))):
        ax.plot(*p, "ko", ms=5, zorder=6)
        ax.text(p[0] + off[0], p[1] + off[1], name, fontsize=13, weight="bold", zorder=6)
    ax.text(2.45, 0.9, "winch cable B-C\n(unstretched lB0,\nwound by the winch at B)",
            color="#2e7d32", fontsize=9, rotation=0)
    ax.text(-2.1, -0.65, "spring + linear\nsensor A-C (reads lA)", color="#6a1b9a", fontsize=9)
    ax.text(1.05, -1.2, "cable C-D", color="#2e7d32", fontsize=9)
    ax.annotate("", xy=(0.08, D[1]), xytext=(0.08, E[1]),
                arrowprops={"arrowstyle": "<->", "color": "black", "lw": 1})
    ax.text(-0.2, -0.85, "lE", fontsize=11, style="italic")
    ax.text(0.45, -2.25, "rod (fixed to EE1 at E)", fontsize=9)
    ax.annotate("gravity", xy=(-1.8, -2.3), xytext=(-1.8, -1.6), ha="center", fontsize=9,
                arrowprops={"arrowstyle": "->", "lw": 1})
    ax.set_xlim(-2.4, 3.9)
    ax.set_ylim(-2.5, 3.1)
    ax.set_title("The reconfigurable end effector and its compliant actuator (schematic)",
                 fontsize=11)
    fig.tight_layout()
    fig.savefig(OUT, dpi=110, metadata={"Software": None})
    print(OUT)


if __name__ == "__main__":
    main()
