"""Pictures of grasp outcomes against pose noise: Fig. 5-style squares per noise draw, and the
outcome against one offset component at a time (the hands' tolerance windows).

Offsets are (x mm, y mm, theta deg) in the block's frame.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Patch, Rectangle
from matplotlib.transforms import Affine2D

from ..results.stats import wilson

#: Colours of the outcomes in ``plot_outcomes_vs_noise``.
OUTCOME_COLOURS = {
    "grasped": "#3b75af",
    "dropped": "#f2b134",
    "missed": "white",
    "knocked_off": "#c0392b",
    "unreachable": "#888888",
    "blocked": "#e67e22",
}


def plot_outcomes_vs_noise(
    draws_mm_deg,
    outcomes: dict[str, list[str]],
    square_mm: float = 4.0,
    title: str = "Grasp outcome against pose noise",
):
    """One panel per configuration: a square per noise draw at its (x, y) offset in mm (the block's
    frame), turned by its theta, coloured by the grasp outcome; + marks the noise-free pose."""
    draws = np.asarray(draws_mm_deg, dtype=float)
    fig, axes = plt.subplots(
        1, len(outcomes), figsize=(4.6 * len(outcomes), 5), sharex=True, sharey=True, squeeze=False
    )
    lim = max(40.0, float(np.abs(draws[:, :2]).max())) + 5
    for ax, (label, outs) in zip(axes[0], outcomes.items()):
        for (x, y, t), out in zip(draws, outs):
            sq = Rectangle(
                (x - square_mm / 2, y - square_mm / 2),
                square_mm,
                square_mm,
                facecolor=OUTCOME_COLOURS[out],
                edgecolor="black",
                linewidth=0.6,
            )
            sq.set_transform(Affine2D().rotate_deg_around(x, y, t) + ax.transData)
            ax.add_patch(sq)
        ax.plot(0, 0, "k+", markersize=12, markeredgewidth=1.5)
        ax.set(
            xlim=(-lim, lim),
            ylim=(-lim, lim),
            aspect="equal",
            xlabel="x noise [mm]",
            title=f"{label}: grasped {wilson(outs.count('grasped'), len(outs))}",
        )
        ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("y noise [mm]")
    shown = [o for o in OUTCOME_COLOURS if any(o in outs for outs in outcomes.values())]
    fig.legend(
        [Patch(facecolor=OUTCOME_COLOURS[o], edgecolor="black") for o in shown],
        shown,
        loc="lower center",
        ncol=len(shown),
    )
    fig.suptitle(title)
    fig.tight_layout(rect=(0, 0.1, 1, 0.95))
    return fig


def plot_success_vs_offset_axes(sweeps: dict[str, dict[str, list[tuple[float, str]]]]):
    """Grasp outcome against one offset component at a time: ``sweeps[config][axis]`` lists
    (offset, outcome) with axis "x" or "y" (mm, the block's frame) or "theta" (deg)."""
    axes_names = [
        ("x", "x offset [mm] (along the brick)"),
        ("y", "y offset [mm] (across the brick)"),
        ("theta", "theta offset [deg]"),
    ]
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6), sharey=True)
    for k, by_axis in enumerate(sweeps.values()):
        for ax, (name, label) in zip(axes, axes_names):
            pts = by_axis.get(name, [])
            x = [v for v, _ in pts]
            y = [k + 0.1 * (o == "grasped") - 0.05 for _, o in pts]
            ax.scatter(
                x, y, c=[OUTCOME_COLOURS[o] for _, o in pts], edgecolors="black", s=40, zorder=3
            )
            ax.set_xlabel(label)
            ax.grid(alpha=0.3)
    axes[0].set_yticks(range(len(sweeps)), list(sweeps))
    axes[0].set_ylim(-0.5, len(sweeps) - 0.5)
    shown = [
        o
        for o in OUTCOME_COLOURS
        if any(o == out for by in sweeps.values() for pts in by.values() for _, out in pts)
    ]
    fig.legend(
        [Patch(facecolor=OUTCOME_COLOURS[o], edgecolor="black") for o in shown],
        shown,
        loc="lower center",
        ncol=len(shown),
    )
    fig.suptitle("Grasp outcome against each pose-noise component alone (the others zero)")
    fig.tight_layout(rect=(0, 0.12, 1, 0.93))
    return fig
