"""Pictures of the experiments' results: the paper's Fig. 5, in-hand errors before and after
in-hand localization, success against the noise level (sweep), and the Delta study.

Rows are results-CSV rows (``experiments.runner.COLUMNS``); noise is (x mm, y mm, theta deg) in
the picked block's frame; rates carry 95% Wilson intervals.
"""

from __future__ import annotations

from collections import Counter

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Patch, Rectangle
from matplotlib.ticker import FuncFormatter, LogLocator
from matplotlib.transforms import Affine2D

from ..params import ASSEMBLY
from ..results import paper_numbers
from ..results.outcomes import by_config, outcome_class, rates

#: Fig. 5 colours: failure, grasp only, assembly.
OUTCOME_COLOURS = {"failure": "white", "grasp_only": "#a6c8ea", "assembly": "#1f4e99"}


def fig5(
    rows,
    title: str = "Grasping and assembly against pose noise (cf. paper Fig. 5)",
    square_mm: float = 4.0,
):
    """Four panels H, HI, S, SI: a square per noise trial at its (x, y) noise in mm, turned by
    its theta; white = failure, light blue = grasp only, dark blue = assembly; + at the origin."""
    groups = by_config(rows, "noise")
    fig, axes = plt.subplots(2, 2, figsize=(9, 9), sharex=True, sharey=True)
    lim = (
        max(
            [abs(r[k]) for rs in groups.values() for r in rs for k in ("noise_x_mm", "noise_y_mm")]
            + [40.0]
        )
        + 5
    )
    for ax, config in zip(axes.ravel(), paper_numbers.CONFIGS):
        for r in groups.get(config, []):
            x, y, t = r["noise_x_mm"], r["noise_y_mm"], r["noise_theta_deg"]
            sq = Rectangle(
                (x - square_mm / 2, y - square_mm / 2),
                square_mm,
                square_mm,
                facecolor=OUTCOME_COLOURS[outcome_class(r)],
                edgecolor="black",
                linewidth=0.6,
            )
            sq.set_transform(Affine2D().rotate_deg_around(x, y, t) + ax.transData)
            ax.add_patch(sq)
        ax.plot(0, 0, "k+", markersize=12, markeredgewidth=1.5)
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_aspect("equal")
        ax.set_title(f"{config} ({len(groups.get(config, []))} trials)")
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("x noise [mm]")
    for ax in axes[:, 0]:
        ax.set_ylabel("y noise [mm]")
    fig.legend(
        [Patch(facecolor=c, edgecolor="black") for c in OUTCOME_COLOURS.values()],
        ["grasp failed", "grasped, assembly failed", "grasped and assembled"],
        loc="lower center",
        ncol=3,
    )
    fig.suptitle(title)
    fig.tight_layout(rect=(0, 0.05, 1, 0.97))
    return fig


#: Line style of each configuration in rate plots: colour by hand, solid with in-hand localization.
CONFIG_STYLES = {
    "H": ("tab:red", "--", "o"),
    "HI": ("tab:red", "-", "s"),
    "S": ("tab:blue", "--", "o"),
    "SI": ("tab:blue", "-", "s"),
}


def sweep_figure(
    rows,
    title: str = "Success against pose noise (noise scenario, beyond the paper)",
    dodge_mm: float = 0.4,
):
    """Grasp and assembly success (%) of the ``sweep`` rows against the noise level sigma_t (mm),
    a line per configuration with its 95% Wilson band shaded; the paper's level (sigma_t 20 mm,
    sigma_r 20 deg) marked. sigma_r scales with sigma_t at the paper's ratio. The markers of the
    configurations stand ``dodge_mm`` apart about their level, so equal rates stay visible."""
    groups = {c: rs for c, rs in by_config(rows, "sweep").items() if rs}
    if not groups:
        raise ValueError(
            "sweep_figure needs rows of the 'sweep' experiment (with sigma_t_mm), got none"
        )
    ratio = ASSEMBLY.noise_sigma_r_deg / ASSEMBLY.noise_sigma_t_mm
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    for ax, (key, label) in zip(
        axes, (("grasp", "grasp success"), ("assembly", "assembly success"))
    ):
        for i, (config, rs) in enumerate(groups.items()):
            colour, line, marker = CONFIG_STYLES.get(config, ("black", "-", "o"))
            levels = sorted({r["sigma_t_mm"] for r in rs})
            rate = [rates([r for r in rs if r["sigma_t_mm"] == t])[key] for t in levels]
            x = np.array(levels) + dodge_mm * (i - (len(groups) - 1) / 2)
            ax.plot(
                x, [100 * r.value for r in rate], line, marker=marker, color=colour, label=config
            )
            ax.fill_between(
                x,
                [100 * r.low for r in rate],
                [100 * r.high for r in rate],
                color=colour,
                alpha=0.12,
                linewidth=0,
            )
        ax.axvline(
            ASSEMBLY.noise_sigma_t_mm,
            color="grey",
            linestyle=":",
            label=f"paper's level ({ASSEMBLY.noise_sigma_t_mm:g} mm, {ASSEMBLY.noise_sigma_r_deg:g} deg)",
        )
        ax.set_xlabel(rf"$\sigma_t$ [mm]  ($\sigma_r$ = {ratio:g} deg/mm $\times\ \sigma_t$)")
        ax.set_xticks(
            sorted(
                {r["sigma_t_mm"] for rs in groups.values() for r in rs}
                | {ASSEMBLY.noise_sigma_t_mm}
            )
        )
        ax.set_title(f"{label} (95% Wilson bands)")
        ax.set_ylim(-3, 103)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("trials [%]")
    counts = Counter((r["config"], r["sigma_t_mm"]) for rs in groups.values() for r in rs).values()
    n = (
        f"{max(counts)} draw{'s' if max(counts) > 1 else ''}"
        if min(counts) == max(counts)
        else f"{min(counts)}-{max(counts)} draws"
    )
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=9)
    fig.suptitle(f"{title}: {n} per level")
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    return fig


def delta_figure(
    study: dict, title: str = "Algorithm 1: the rotation step Delta against accuracy and time"
):
    """The Delta study (``experiments.delta_study.delta_study``) against Delta (deg, log scale; the number of ICP
    starts under each tick): translation (mm) and rotation (deg) error, median and 95th percentile, with
    the success thresholds; success rate with its 95% Wilson band; median time per localization (CPU
    and wall clock of the whole localization, wall clock of its ICP stage). Algorithm 1's default Delta
    is marked."""
    rows, s = study["rows"], study["settings"]
    if not rows:
        raise ValueError("delta_figure needs a study with at least one Delta row, got none")
    d = np.array([r["delta_deg"] for r in rows])

    def series(key, q):
        return np.array([np.nan if r[key][q] is None else r[key][q] for r in rows], dtype=float)

    fig, axes = plt.subplots(1, 4, figsize=(17, 4.2))
    for ax, key, unit, limit in (
        (axes[0], "translation_mm", "mm", s["success_mm"]),
        (axes[1], "rotation_deg", "deg", s["success_deg"]),
    ):
        ax.plot(d, series(key, "median"), "o-", color="tab:blue", label="median")
        ax.plot(d, series(key, "p95"), "s--", color="tab:blue", alpha=0.7, label="95th percentile")
        ax.axhline(
            limit,
            color="tab:green",
            linestyle="-.",
            linewidth=1,
            label=f"success limit {limit:g} {unit}",
        )
        ax.set_yscale("log")
        ax.yaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
        ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        ax.set_ylabel(f"{key.split('_')[0]} error [{unit}]")
    rate = np.array([[r["success"][k] for k in ("rate", "low", "high")] for r in rows]) * 100
    axes[2].plot(d, rate[:, 0], "o-", color="tab:purple")
    axes[2].fill_between(d, rate[:, 1], rate[:, 2], color="tab:purple", alpha=0.15, linewidth=0)
    axes[2].set_ylim(-3, 103)
    axes[2].set_ylabel(f"blocks within {s['success_mm']:g} mm and {s['success_deg']:g} deg [%]")
    for kind, style, label in (
        ("cpu", "o-", "CPU, whole localization"),
        ("wall", "s--", "wall clock, whole"),
        ("icp_wall", "^:", "wall clock, ICP stage"),
    ):
        axes[3].plot(
            d,
            [r["time_ms"][f"{kind}_median"] for r in rows],
            style,
            color="tab:orange",
            label=label,
        )
    axes[3].set_ylim(bottom=0)
    axes[3].set_ylabel("median time per localization [ms]")
    for ax, name in zip(
        axes, ("translation error", "rotation error", "success (95% Wilson band)", "time")
    ):
        ax.axvline(
            s["default_step_deg"],
            color="grey",
            linestyle=":",
            label=f"default Delta {s['default_step_deg']:g} deg",
        )
        ax.set_xscale("log")
        ax.set_xticks(d)
        ax.set_xticklabels([f"{v:g}\n{r['starts']}" for v, r in zip(d, rows)], fontsize=8)
        ax.minorticks_off()
        ax.set_xlabel("Delta [deg]  (ICP starts)")
        ax.set_title(name)
        ax.grid(alpha=0.3, which="both")
    for ax in (axes[0], axes[1], axes[3]):
        ax.legend(fontsize=8, loc="best")
    fig.suptitle(
        f"{title}: {s['scenes']} seeded {s['n_blocks']}-block scenes ({rows[0]['blocks']} blocks), "
        f"{s['noise']} sensor noise, exact camera pose"
    )
    fig.tight_layout()
    return fig


def _error_boxes(rows: list[dict], experiment: str, series, ylabel: str, title: str):
    """Box plots (5-95 % whiskers, log scale) per configuration of the grasped rows' columns
    ``series`` ((label, column prefix) pairs, each with ``_mm`` and ``_deg`` columns)."""
    groups = by_config(rows, experiment)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for ax, unit in zip(axes, ("mm", "deg")):
        data, labels = [], []
        for c, rs in groups.items():
            for label, prefix in series:
                col = f"{prefix}_{unit}"
                v = [r[col] for r in rs if r["grasped"] and np.isfinite(r.get(col, np.nan))]
                if v:
                    data.append(np.maximum(v, 1e-2))
                    labels.append(f"{c}\n{label}" if label else c)
        if data:
            ax.boxplot(data, tick_labels=labels, whis=(5, 95))
        ax.set_yscale("log")
        ax.set_ylabel(f"{ylabel} [{unit}]")
        ax.grid(alpha=0.3, which="both")
    fig.suptitle(f"{title} ({experiment})")
    fig.tight_layout()
    return fig


def plot_inhand_errors(rows: list[dict], experiment: str = "noise"):
    """In-hand pose error of the grasped block before (FK x planned grasp) and after in-hand
    localization, per configuration: translation (mm) and rotation (deg), log scale."""
    return _error_boxes(
        rows,
        experiment,
        (("before", "inhand_before"), ("after", "inhand_after")),
        "in-hand error",
        "In-hand pose error of the grasped block, before and after in-hand localization",
    )


def plot_carry_drift(rows: list[dict], experiment: str = "noise"):
    """How far the brick's true pose in the hand moved, per configuration (mm and deg, log scale):
    between the in-hand frame (HI, SI) or the grasp's end (H, S) and the insertion's first contact
    ("carry"), and from there to where the guarded descent stopped ("yield")."""
    return _error_boxes(
        rows,
        experiment,
        (("carry", "carry_drift"), ("yield", "contact_yield")),
        "in-hand motion",
        "The held brick's motion in the hand: last look to first contact, then to the guard's stop",
    )


def plot_carry_drift_against_draw(
    rows: list[dict], experiment: str = "noise", target_deg: float = 2.0
):
    """Each grasped trial's carry drift (deg, log scale) against its noise draw, one panel per
    configuration: the draw's offset along the brick |x| (mm, the block frame of Eq. 1) on the
    horizontal axis, its yaw |theta| (deg) as the colour, a dotted line at ``target_deg`` (deg).
    Where the drift's tail comes from."""
    groups = by_config(rows, experiment)
    fig, axes = plt.subplots(
        1,
        len(groups),
        figsize=(3.3 * len(groups), 3.6),
        sharey=True,
        squeeze=False,
        layout="constrained",
    )
    dots = None
    for ax, (config, rs) in zip(axes[0], groups.items()):
        held = [r for r in rs if r["grasped"] and np.isfinite(r.get("carry_drift_deg", np.nan))]
        dots = ax.scatter(
            [abs(r["noise_x_mm"]) for r in held],
            np.maximum([r["carry_drift_deg"] for r in held], 1e-2),
            c=[abs(r["noise_theta_deg"]) for r in held],
            cmap="viridis",
            vmin=0.0,
            vmax=50.0,
            s=24,
            edgecolors="k",
            linewidths=0.3,
        )
        ax.axhline(target_deg, color="grey", ls=":", lw=1)
        ax.set_yscale("log")
        ax.set_title(f"{config} ({len(held)} carried)")
        ax.set_xlabel("|offset along the brick| [mm]")
        ax.grid(alpha=0.3, which="both")
    axes[0, 0].set_ylabel("carry drift [deg]")
    if dots is not None:
        fig.colorbar(dots, ax=axes[0].tolist(), label="|yaw of the draw| [deg]")
    fig.suptitle(f"Carry drift against the pose noise of the draw ({experiment})")
    return fig


def capture_map_figure(rows, title: str = "Insertion capture map: in-hand pose known exactly"):
    """Per hand (configuration H: hard, S: soft) the capture map's rows: a square per (dx, dy)
    offset of the target from the lower brick (mm, its frame; dark = both bricks lifted together),
    and beside it the outcome against the yaw offset (deg) at zero translation."""
    configs = sorted({r["config"] for r in rows})
    if not configs:
        raise ValueError("capture_map_figure needs rows of the 'capture' experiment, got none")
    hands = {"H": "hard gripper", "S": "soft hand"}
    fig, axes = plt.subplots(
        2,
        len(configs),
        figsize=(4.6 * len(configs), 7.2),
        squeeze=False,
        gridspec_kw={"height_ratios": (3, 1)},
    )
    for k, config in enumerate(configs):
        rs = [r for r in rows if r["config"] == config]
        grid = [r for r in rs if r["noise_theta_deg"] == 0.0]
        ax = axes[0, k]
        step = min(
            (
                abs(a["noise_x_mm"] - b["noise_x_mm"])
                for a in grid
                for b in grid
                if a["noise_x_mm"] != b["noise_x_mm"]
            ),
            default=1.0,
        )
        for r in grid:
            colour = OUTCOME_COLOURS["assembly" if r["assembled"] else outcome_class(r)]
            ax.add_patch(
                Rectangle(
                    (r["noise_x_mm"] - step / 2, r["noise_y_mm"] - step / 2),
                    step,
                    step,
                    facecolor=colour,
                    edgecolor="black",
                    linewidth=0.5,
                )
            )
        lim = max([abs(r[c]) for r in grid for c in ("noise_x_mm", "noise_y_mm")] + [1.0]) + step
        ax.set(
            xlim=(-lim, lim),
            ylim=(-lim, lim),
            aspect="equal",
            xlabel="dx [mm] (along the brick)",
            ylabel="dy [mm]",
            title=f"{config}: {hands.get(config, config)}, "
            f"{sum(r['assembled'] for r in grid)}/{len(grid)} inserted",
        )
        yaw = sorted(
            (r["noise_theta_deg"], r["assembled"])
            for r in rs
            if r["noise_x_mm"] == 0.0 and r["noise_y_mm"] == 0.0
        )
        ax = axes[1, k]
        ax.scatter(
            [t for t, _ in yaw],
            [1 if a else 0 for _, a in yaw],
            c=[OUTCOME_COLOURS["assembly" if a else "grasp_only"] for _, a in yaw],
            edgecolors="black",
            s=60,
        )
        ax.set(
            yticks=(0, 1),
            yticklabels=("not inserted", "inserted"),
            ylim=(-0.5, 1.5),
            xlabel="dyaw [deg] (dx = dy = 0)",
        )
        ax.grid(alpha=0.3)
    fig.legend(
        [
            Patch(facecolor=OUTCOME_COLOURS[c], edgecolor="black")
            for c in ("grasp_only", "assembly")
        ],
        ["not inserted", "inserted (lifted together)"],
        loc="lower center",
        ncol=2,
    )
    fig.suptitle(title)
    fig.tight_layout(rect=(0, 0.05, 1, 0.96))
    return fig


def sensitivity_figure(
    runs: dict, trials: int, title: str = "Soft hand: sensitivity to its least-known parameters"
):
    """Assembly success (%, 95% Wilson bars) of each configuration in each scenario (one panel
    each) for every run of the soft hand's sensitivity study, the default hand first. ``runs``: by
    scenario, a list of (parameter or None for the default hand, factor, rows by configuration),
    as ``experiments.sensitivity.sensitivity_runs`` gives them; ``trials`` per point."""
    fig, axes = plt.subplots(1, len(runs), figsize=(11, 4.2), sharey=True)
    for ax, (scenario, points) in zip(np.atleast_1d(axes), runs.items()):
        # One word per line: the parameters' names are wider than their columns.
        labels = [
            "default" if p is None else f"{p.replace('_', chr(10))}\nx{f:g}" for p, f, _ in points
        ]
        groups = [g for _, _, g in points]
        for i, config in enumerate(groups[0]):
            colour, _, marker = CONFIG_STYLES.get(config, ("black", "-", "o"))
            x = np.arange(len(groups)) + 0.15 * (2 * i - 1)
            rate = [rates(g.get(config, []))["assembly"] for g in groups]
            y = np.array([100 * r.value for r in rate])
            err = np.array([[100 * (r.value - r.low), 100 * (r.high - r.value)] for r in rate]).T
            ax.errorbar(x, y, yerr=err, fmt=marker, color=colour, capsize=3, label=config)
            ax.axhline(y[0], color=colour, linestyle=":", linewidth=0.8)
        ax.set_xticks(np.arange(len(groups)), labels, fontsize=7)
        ax.set_title(f"{scenario} scenario ({trials} trials per point)")
        ax.set_ylim(-5, 105)
        ax.grid(axis="y", alpha=0.3)
    np.atleast_1d(axes)[0].set_ylabel("assembly success [%]")
    np.atleast_1d(axes)[0].legend(loc="best")
    fig.suptitle(title)
    fig.tight_layout()
    return fig
