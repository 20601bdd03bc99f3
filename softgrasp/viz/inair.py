"""Pictures of the in-air study (table 3, notebook 09): every stage's rate per configuration, the
relative pose error before the press beside the tabletop's placement error, and one trial's
pictures. Rows are ``data/results/inair.csv`` rows (``experiments.inair``)."""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np

from ..configs import CONFIGS
from ..results.outcomes import by_config
from ..results.stages import reached
from ..results.stats import wilson

_TITLES = {"inair_noise": "pose noise on both grasps", "inair_complete": "complete system"}
_COLOURS = {"H": "#999999", "HI": "#333333", "S": "#a6c8ea", "SI": "#1f4e99"}


def plot_stage_rates(rows: list[dict], stages, scenarios=tuple(_TITLES)):
    """Per scenario a panel: the share of trials (95% Wilson interval) of each configuration that
    reached each of ``stages`` (``trial.inair.STAGES``), in order (table 3 as a picture)."""
    fig, axes = plt.subplots(1, len(scenarios), figsize=(5.2 * len(scenarios), 3.8), sharey=True)
    x = np.arange(len(stages))
    for ax, scenario in zip(np.atleast_1d(axes), scenarios):
        for k, config in enumerate(CONFIGS):
            rs = by_config(rows, scenario).get(config, [])
            if not rs:
                continue
            ws = [wilson(sum(reached(r, s) for r in rs), len(rs)) for s in stages]
            v = np.array([100 * w.value for w in ws])
            err = np.array(
                [[100 * (w.value - w.low) for w in ws], [100 * (w.high - w.value) for w in ws]]
            )
            ax.errorbar(
                x + (k - 1.5) * 0.06,
                v,
                yerr=err,
                marker="o",
                capsize=2,
                label=f"{config} (n={len(rs)})",
                color=_COLOURS[config],
            )
        ax.set_xticks(x, [s.replace("_", " ") for s in stages])
        ax.set_title(f"in the air: {_TITLES[scenario]}")
        ax.set_ylim(-3, 103)
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
    np.atleast_1d(axes)[0].set_ylabel("trials that reached the stage, %")
    fig.tight_layout()
    return fig


def plot_relative_errors(rows: list[dict], doubling: dict, scenario: str = "inair_complete"):
    """Left: per configuration the in-air relative error before the press (|(x, y)| mm of the upper
    brick's truth against its intended place, one dot per trial) beside the tabletop's placement
    error at the first touch (error budget, median) and twice it (the paper's "doubles"); bars are
    medians, which a few far-off presses do not decide. Right: the
    relative tilt (deg) against the clutch's tolerance."""
    from ..params import CLUTCH

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10.5, 4.0))
    for k, config in enumerate(CONFIGS):
        rs = [
            r
            for r in by_config(rows, scenario).get(config, [])
            if not math.isnan(r["relative_x_mm"])
        ]
        d = np.hypot([r["relative_x_mm"] for r in rs], [r["relative_y_mm"] for r in rs])
        tilt = np.array([r["relative_tilt_deg"] for r in rs])
        jitter = np.linspace(-0.15, 0.15, max(len(d), 1))[: len(d)]
        held = np.array([r["outcome"] == "held" for r in rs], dtype=bool)
        for axis, vals in ((ax, d), (bx, tilt)):
            axis.scatter(
                k + jitter[~held], vals[~held], s=10, color=_COLOURS[config], alpha=0.5, marker="x"
            )
            axis.scatter(k + jitter[held], vals[held], s=14, color=_COLOURS[config], marker="o")
        s = doubling.get(config, {})
        t = s.get("tabletop_median_mm", math.nan)
        ax.plot([k - 0.3, k + 0.3], [t, t], color="black", lw=2)
        ax.plot([k - 0.3, k + 0.3], [2 * t, 2 * t], color="black", lw=1, ls="--")
        if s.get("n"):
            ax.plot([k - 0.3, k + 0.3], [s["inair_median_mm"]] * 2, color=_COLOURS[config], lw=2)
    ax.set_yscale("symlog", linthresh=1.0)
    ax.set_xticks(range(len(CONFIGS)), CONFIGS)
    ax.set_ylabel("relative error before the press, |(x, y)| mm")
    ax.set_title(
        "in air (dots; o held, x not; bar median) vs tabletop median (black; dashed 2x)", fontsize=9
    )
    bx.axhline(CLUTCH.seat_tilt_tol_deg, color="black", ls="--", lw=1)
    bx.set_xticks(range(len(CONFIGS)), CONFIGS)
    bx.set_ylabel("relative tilt before the press, deg")
    bx.set_title(f"dashed: the clutch's tilt tolerance, {CLUTCH.seat_tilt_tol_deg} deg", fontsize=9)
    for axis in (ax, bx):
        axis.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def plot_walkthrough(shots: list, record) -> plt.Figure:
    """One in-air trial's pictures (``experiments.inair_pictures.walkthrough``) in a row, its
    outcome in the title."""
    fig, axes = plt.subplots(1, len(shots), figsize=(3.6 * len(shots), 3.2), squeeze=False)
    for ax, (label, rgb) in zip(axes[0], shots):
        ax.imshow(rgb)
        ax.set_title(label, fontsize=9)
        ax.axis("off")
    fig.suptitle(f"{record.config}-{record.config}, seed {record.seed}: {record.outcome}")
    fig.tight_layout()
    return fig
