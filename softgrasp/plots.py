"""Figures: the sensor's view of a scene, and (later) the paper's result plots.

Functions draw into matplotlib axes they are given or create, and return the figure;
``save_figure`` writes PNG (and PDF) into ``figures/``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .camera import deproject
from .geometry import transform_points
from .io import Frame


def save_figure(fig, name: str, folder: Path | None = None, pdf: bool = False) -> Path:
    """Save ``fig`` as ``folder/name.png`` (and ``.pdf``); returns the PNG path."""
    from .nb import figures_dir

    folder = Path(folder) if folder is not None else figures_dir()
    folder.mkdir(parents=True, exist_ok=True)
    png = folder / f"{name}.png"
    fig.savefig(png, dpi=120, bbox_inches="tight")
    if pdf:
        fig.savefig(folder / f"{name}.pdf", bbox_inches="tight", metadata={"CreationDate": None})  # byte-stable
    return png


def depth_image(ax, depth: np.ndarray, title: str = "depth [m]", vmin=None, vmax=None):
    """Depth in metres with missing readings in black."""
    import matplotlib.pyplot as plt

    cmap = plt.get_cmap("viridis").copy()
    cmap.set_bad("black")
    if vmin is None and np.isfinite(depth).any():
        vmin, vmax = np.nanpercentile(depth, [1, 97])
    im = ax.imshow(np.ma.masked_invalid(depth), cmap=cmap, vmin=vmin, vmax=vmax)
    ax.set_title(title)
    ax.axis("off")
    plt.colorbar(im, ax=ax, fraction=0.035, pad=0.02)
    return im


def segmentation_image(ax, seg_body: np.ndarray, title: str = "segmentation (body id)"):
    """Body ids in distinct colours, background white."""
    ids = np.unique(seg_body[seg_body >= 0])
    palette = np.array([[0.85, 0.85, 0.85], [0.35, 0.35, 0.38]] +
                       [list(c) for c in _tab_colours(max(len(ids) - 2, 1))])
    img = np.ones(seg_body.shape + (3,))
    for k, i in enumerate(ids):
        img[seg_body == i] = palette[min(k, len(palette) - 1)]
    ax.imshow(img)
    ax.set_title(title)
    ax.axis("off")


def _tab_colours(n: int):
    import matplotlib.pyplot as plt

    cmap = plt.get_cmap("tab10")
    return [cmap(i % 10)[:3] for i in range(n)]


def point_cloud(ax, frame: Frame, stride: int = 4, title: str = "point cloud (world frame)"):
    """Deprojected depth, every ``stride``-th pixel, in the world frame when X_WC is known."""
    d = frame.depth[::stride, ::stride]
    K = frame.K.copy()
    K[:2] /= stride
    K[0, 2] = frame.K[0, 2] / stride
    K[1, 2] = frame.K[1, 2] / stride
    P = deproject(d, K)
    if frame.X_WC is not None:
        P = transform_points(frame.X_WC, P)
    colours = None
    if frame.rgb is not None:
        colours = frame.rgb[::stride, ::stride][np.isfinite(d)] / 255.0
    ax.scatter(P[:, 0], P[:, 1], P[:, 2], s=0.5, c=colours, depthshade=False)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title(title)
    ax.view_init(elev=35, azim=-150)
    lo, hi = P.min(axis=0), P.max(axis=0)
    half = (hi - lo).max() / 2
    mid = (hi + lo) / 2
    for setter, m in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), mid):
        setter(m - half, m + half)


def frame_overview(frame: Frame, title: str | None = None):
    """RGB, depth, segmentation (when simulated) and the point cloud of one frame, side by side."""
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(16, 3.8))
    n = 4 if frame.seg_body is not None else 3
    ax = fig.add_subplot(1, n, 1)
    ax.imshow(frame.rgb)
    ax.set_title("RGB")
    ax.axis("off")
    depth_image(fig.add_subplot(1, n, 2), frame.depth)
    if frame.seg_body is not None:
        segmentation_image(fig.add_subplot(1, n, 3), frame.seg_body)
    point_cloud(fig.add_subplot(1, n, n, projection="3d"), frame)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


#: Fig. 5 colours: failure, grasp only, assembly.
OUTCOME_COLOURS = {"failure": "white", "grasp_only": "#a6c8ea", "assembly": "#1f4e99"}


def fig5(rows, title: str = "Grasping and assembly against pose noise (cf. paper Fig. 5)",
         square_mm: float = 4.0):
    """Four panels H, HI, S, SI: a square per noise trial at its (x, y) noise in mm, turned by
    its theta; white = failure, light blue = grasp only, dark blue = assembly; + at the origin."""
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch, Rectangle
    from matplotlib.transforms import Affine2D

    from . import paper
    from .results import by_config, outcome_class

    groups = by_config(rows, "noise")
    fig, axes = plt.subplots(2, 2, figsize=(9, 9), sharex=True, sharey=True)
    lim = max([abs(r[k]) for rs in groups.values() for r in rs for k in ("noise_x_mm", "noise_y_mm")] + [40.0]) + 5
    for ax, config in zip(axes.ravel(), paper.CONFIGS):
        for r in groups.get(config, []):
            x, y, t = r["noise_x_mm"], r["noise_y_mm"], r["noise_theta_deg"]
            sq = Rectangle((x - square_mm / 2, y - square_mm / 2), square_mm, square_mm,
                           facecolor=OUTCOME_COLOURS[outcome_class(r)], edgecolor="black", linewidth=0.6)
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
    fig.legend([Patch(facecolor=c, edgecolor="black") for c in OUTCOME_COLOURS.values()],
               ["grasp failed", "grasped, assembly failed", "grasped and assembled"], loc="lower center", ncol=3)
    fig.suptitle(title)
    fig.tight_layout(rect=(0, 0.05, 1, 0.97))
    return fig


#: Line style of each configuration in rate plots: colour by hand, solid with in-hand localization.
CONFIG_STYLES = {"H": ("tab:red", "--", "o"), "HI": ("tab:red", "-", "s"),
                 "S": ("tab:blue", "--", "o"), "SI": ("tab:blue", "-", "s")}


def sweep_figure(rows, title: str = "Success against pose noise (noise scenario, beyond the paper)",
                 dodge_mm: float = 0.4):
    """Grasp and assembly success (%) of the ``sweep`` rows against the noise level sigma_t (mm),
    a line per configuration with its 95% Wilson band shaded; the paper's level (sigma_t 20 mm,
    sigma_r 20 deg) marked. sigma_r scales with sigma_t at the paper's ratio. The markers of the
    configurations stand ``dodge_mm`` apart about their level, so equal rates stay visible."""
    from collections import Counter

    import matplotlib.pyplot as plt

    from .params import ASSEMBLY
    from .results import by_config, rates

    groups = {c: rs for c, rs in by_config(rows, "sweep").items() if rs}
    if not groups:
        raise ValueError("sweep_figure needs rows of the 'sweep' experiment (with sigma_t_mm), got none")
    ratio = ASSEMBLY.noise_sigma_r_deg / ASSEMBLY.noise_sigma_t_mm
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    for ax, (key, label) in zip(axes, (("grasp", "grasp success"), ("assembly", "assembly success"))):
        for i, (config, rs) in enumerate(groups.items()):
            colour, line, marker = CONFIG_STYLES.get(config, ("black", "-", "o"))
            levels = sorted({r["sigma_t_mm"] for r in rs})
            rate = [rates([r for r in rs if r["sigma_t_mm"] == t])[key] for t in levels]
            x = np.array(levels) + dodge_mm * (i - (len(groups) - 1) / 2)
            ax.plot(x, [100 * r.value for r in rate], line, marker=marker, color=colour, label=config)
            ax.fill_between(x, [100 * r.low for r in rate], [100 * r.high for r in rate],
                            color=colour, alpha=0.12, linewidth=0)
        ax.axvline(ASSEMBLY.noise_sigma_t_mm, color="grey", linestyle=":",
                   label=f"paper's level ({ASSEMBLY.noise_sigma_t_mm:g} mm, {ASSEMBLY.noise_sigma_r_deg:g} deg)")
        ax.set_xlabel(rf"$\sigma_t$ [mm]  ($\sigma_r$ = {ratio:g} deg/mm $\times\ \sigma_t$)")
        ax.set_xticks(sorted({r["sigma_t_mm"] for rs in groups.values() for r in rs} | {ASSEMBLY.noise_sigma_t_mm}))
        ax.set_title(f"{label} (95% Wilson bands)")
        ax.set_ylim(-3, 103)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("trials [%]")
    counts = Counter((r["config"], r["sigma_t_mm"]) for rs in groups.values() for r in rs).values()
    n = f"{max(counts)} draw{'s' if max(counts) > 1 else ''}" if min(counts) == max(counts) \
        else f"{min(counts)}-{max(counts)} draws"
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=9)
    fig.suptitle(f"{title}: {n} per level")
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    return fig


def delta_figure(study: dict, title: str = "Algorithm 1: the rotation step Delta against accuracy and time"):
    """The Delta study (``delta_study.delta_study``) against Delta (deg, log scale; the number of ICP
    starts under each tick): translation (mm) and rotation (deg) error, median and 95th percentile, with
    the success thresholds; success rate with its 95% Wilson band; median time per localization (CPU
    and wall clock of the whole localization, wall clock of its ICP stage). Algorithm 1's default Delta
    is marked."""
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FuncFormatter, LogLocator

    rows, s = study["rows"], study["settings"]
    if not rows:
        raise ValueError("delta_figure needs a study with at least one Delta row, got none")
    d = np.array([r["delta_deg"] for r in rows])

    def series(key, q):
        return np.array([np.nan if r[key][q] is None else r[key][q] for r in rows], dtype=float)

    fig, axes = plt.subplots(1, 4, figsize=(17, 4.2))
    for ax, key, unit, limit in ((axes[0], "translation_mm", "mm", s["success_mm"]),
                                 (axes[1], "rotation_deg", "deg", s["success_deg"])):
        ax.plot(d, series(key, "median"), "o-", color="tab:blue", label="median")
        ax.plot(d, series(key, "p95"), "s--", color="tab:blue", alpha=0.7, label="95th percentile")
        ax.axhline(limit, color="tab:green", linestyle="-.", linewidth=1, label=f"success limit {limit:g} {unit}")
        ax.set_yscale("log")
        ax.yaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
        ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        ax.set_ylabel(f"{key.split('_')[0]} error [{unit}]")
    rate = np.array([[r["success"][k] for k in ("rate", "low", "high")] for r in rows]) * 100
    axes[2].plot(d, rate[:, 0], "o-", color="tab:purple")
    axes[2].fill_between(d, rate[:, 1], rate[:, 2], color="tab:purple", alpha=0.15, linewidth=0)
    axes[2].set_ylim(-3, 103)
    axes[2].set_ylabel(f"blocks within {s['success_mm']:g} mm and {s['success_deg']:g} deg [%]")
    for kind, style, label in (("cpu", "o-", "CPU, whole localization"), ("wall", "s--", "wall clock, whole"),
                               ("icp_wall", "^:", "wall clock, ICP stage")):
        axes[3].plot(d, [r["time_ms"][f"{kind}_median"] for r in rows], style, color="tab:orange", label=label)
    axes[3].set_ylim(bottom=0)
    axes[3].set_ylabel("median time per localization [ms]")
    for ax, name in zip(axes, ("translation error", "rotation error", "success (95% Wilson band)", "time")):
        ax.axvline(s["default_step_deg"], color="grey", linestyle=":", label=f"default Delta {s['default_step_deg']:g} deg")
        ax.set_xscale("log")
        ax.set_xticks(d)
        ax.set_xticklabels([f"{v:g}\n{r['starts']}" for v, r in zip(d, rows)], fontsize=8)
        ax.minorticks_off()
        ax.set_xlabel("Delta [deg]  (ICP starts)")
        ax.set_title(name)
        ax.grid(alpha=0.3, which="both")
    for ax in (axes[0], axes[1], axes[3]):
        ax.legend(fontsize=8, loc="best")
    fig.suptitle(f"{title}: {s['scenes']} seeded {s['n_blocks']}-block scenes ({rows[0]['blocks']} blocks), "
                 f"{s['noise']} sensor noise, exact camera pose")
    fig.tight_layout()
    return fig
