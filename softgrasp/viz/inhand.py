"""Pictures of the in-hand stage: the paper's Fig. 2, the finger classifier's training views and
posterior, held-out masks, and the mask ablation's errors (notebooks 03 and 04).

Images are sensor images (rows, columns); poses are 4x4 world-frame (W) matrices, metres. An
in-hand record is the trial's ``trial.inhand.InHandRecord``, read by its fields only.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ..camera import deproject, project
from ..io import Frame
from ..perception.hand_classifier import HandClassifier, hue_saturation
from ..results.finger_masks import LABEL_FAR_FROM, LABEL_NEAR, MASKS, MaskEvaluation, TrainingView
from .frames import depth_image
from .perception import draw_wireframe


def surface_normals(depth: np.ndarray, K: np.ndarray) -> np.ndarray:
    """(H, W, 3) unit surface normals (camera frame, towards the camera) from an organized depth
    image by central differences; NaN where a neighbour has no reading."""
    P = deproject(depth, K, organized=True).astype(np.float64)
    du = np.full_like(P, np.nan)
    dv = np.full_like(P, np.nan)
    du[:, 1:-1] = P[:, 2:] - P[:, :-2]
    dv[1:-1] = P[2:] - P[:-2]
    n = np.cross(dv, du)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    return n


def window(
    frame: Frame, X_WO: np.ndarray, X_WC: np.ndarray, half_px: int = 90
) -> tuple[slice, slice]:
    """Image rows and columns within ``half_px`` of where the object's origin projects."""
    u, v = project(X_WO[:3, 3], X_WC, frame.K)[0]
    H, W = frame.shape
    u0, v0 = int(np.clip(u - half_px, 0, W - 1)), int(np.clip(v - half_px, 0, H - 1))
    return slice(v0, min(H, v0 + 2 * half_px)), slice(u0, min(W, u0 + 2 * half_px))


def plot_fig2(record, model, X_WC: np.ndarray, classifier: HandClassifier, title: str = ""):
    """The paper's Fig. 2 for one in-hand localization: (a) RGB, (b) the finger mask (white),
    (c) depth without the hand and (d) surface normals, with the refined pose as a red wireframe
    (and FK x planned grasp in yellow), zoomed on the held block."""
    f = record.frame
    mask = classifier.predict(f.rgb)
    erased = np.where(record.result.hand_mask, np.nan, f.depth)
    rows, cols = window(f, record.X_WO_true, X_WC)
    fig, ax = plt.subplots(1, 4, figsize=(15, 4))
    normals = surface_normals(erased, f.K)
    shown = [f.rgb, mask, erased, np.nan_to_num((1 - normals) / 2, nan=0.0)]
    names = [
        "(a) RGB",
        "(b) finger mask (naive Bayes on H, S)",
        "(c) depth without the hand",
        "(d) surface normals",
    ]
    cmap = plt.get_cmap("viridis").copy()
    cmap.set_bad("black")
    for k, (a, img, name) in enumerate(zip(ax, shown, names)):
        if k == 1:
            a.imshow(img, cmap="gray")
        elif k == 2:
            a.imshow(np.ma.masked_invalid(img), cmap=cmap)
        else:
            a.imshow(img)
        if k >= 2 and record.ok:
            draw_wireframe(
                a, model, record.X_WE_fk @ record.X_EO_est, X_WC, f.K, color="red", lw=0.9
            )
        a.set_xlim(cols.start, cols.stop - 1)
        a.set_ylim(rows.stop - 1, rows.start)
        a.set_title(name, fontsize=9)
        a.axis("off")
    err = (
        f"after {record.error_after.mm:.2f} mm, {record.error_after.deg:.2f} deg"
        if record.ok
        else f"failed: {record.reason}"
    )
    fig.suptitle(
        f"{title}: in-hand error before (FK x planned grasp) {record.error_before.mm:.1f} mm, "
        f"{record.error_before.deg:.1f} deg; {err}; finger mask IoU {record.finger_mask_iou:.3f}",
        fontsize=10,
    )
    fig.tight_layout()
    return fig


def plot_training_views(views: list[TrainingView], n: int = 3):
    """Rows of (RGB, depth, labels from depth: hand white, background grey, unlabelled black)."""
    pick = [views[int(i)] for i in np.linspace(0, len(views) - 1, min(n, len(views)))]
    fig, ax = plt.subplots(len(pick), 3, figsize=(13, 3.4 * len(pick)), squeeze=False)
    for row, v in zip(ax, pick):
        row[0].imshow(v.frame.rgb)
        row[0].set_title(v.what, fontsize=9)
        row[0].axis("off")
        depth_image(row[1], v.frame.depth, "depth [m] (black: no reading, < 0.4 m)", 0.4, 1.2)
        lab = np.zeros(v.frame.shape)
        lab[v.negative] = 0.45
        lab[v.positive] = 1.0
        row[2].imshow(lab, cmap="gray", vmin=0, vmax=1)
        row[2].set_title(
            f"labels: hand {LABEL_NEAR[0]:.2f}-{LABEL_NEAR[1]:.2f} m (white), "
            f"background > {LABEL_FAR_FROM:.2f} m (grey)",
            fontsize=9,
        )
        row[2].axis("off")
    fig.tight_layout()
    return fig


def plot_posterior(classifiers: dict, views_by_hand: dict | None = None):
    """P(hand | H, S) of each classifier over the (hue, saturation) grid, with the hue of the
    training's hand pixels marked (if views are given)."""
    fig, ax = plt.subplots(
        1, len(classifiers), figsize=(5.2 * len(classifiers), 4.2), squeeze=False
    )
    for a, (name, clf) in zip(ax[0], classifiers.items()):
        im = a.imshow(
            clf.posterior.T,
            origin="lower",
            extent=(0, 360, 0, 1),
            aspect="auto",
            cmap="magma",
            vmin=0,
            vmax=1,
        )
        if views_by_hand and name in views_by_hand:
            hs = [hue_saturation(v.frame.rgb) for v in views_by_hand[name]]
            h = np.concatenate([h[v.positive] for (h, _), v in zip(hs, views_by_hand[name])])
            s = np.concatenate([s[v.positive] for (_, s), v in zip(hs, views_by_hand[name])])
            keep = np.random.default_rng(0).choice(len(h), min(len(h), 1500), replace=False)
            a.scatter(
                h[keep].astype(float) * 360 / 256,
                s[keep].astype(float) / 255,
                s=2,
                c="cyan",
                alpha=0.4,
                label="hand pixels (depth labels)",
            )
            a.legend(loc="upper right", fontsize=8)
        a.set(
            xlabel="hue [deg]",
            ylabel="saturation",
            title=f"{name}: P(hand | H, S), mixtures {clf.components}",
        )
        fig.colorbar(im, ax=a, fraction=0.04)
    fig.tight_layout()
    return fig


def plot_mask_grid(
    evals: list[MaskEvaluation],
    classifier: HandClassifier,
    X_WC: np.ndarray | None = None,
    cols: int = 4,
):
    """Held-out frames with the classifier's mask overlaid (white), their scores in the titles."""
    rows = int(np.ceil(len(evals) / cols))
    fig, ax = plt.subplots(rows, cols, figsize=(3.6 * cols, 3.0 * rows), squeeze=False)
    for a in ax.ravel():
        a.axis("off")
    for a, e in zip(ax.ravel(), evals):
        img = e.frame.rgb.copy()
        img[classifier.predict(img)] = 255
        a.imshow(img[150:400, 170:470])
        a.set_title(
            f"{e.colour}, {e.light}\nP {e.scores.precision:.3f} R {e.scores.recall:.3f} "
            f"IoU {e.scores.iou:.3f}",
            fontsize=8,
        )
    fig.tight_layout()
    return fig


def plot_ablation(trials_by_hand: dict):
    """In-hand error before against after Algorithm 2, per hand and mask (log axes, mm and deg)."""
    fig, ax = plt.subplots(
        1, 2 * len(trials_by_hand), figsize=(5 * 2 * len(trials_by_hand), 4.2), squeeze=False
    )
    colours = {"none": "#999999", "classifier": "#3b75af", "oracle": "#e07b39"}
    for h, (hand, trials) in enumerate(trials_by_hand.items()):
        held = [t for t in trials if t.records]
        for k, unit in enumerate(("mm", "deg")):
            a = ax[0, 2 * h + k]
            for name in MASKS:
                pts = [
                    (
                        getattr(t.records[name].error_before, unit),
                        getattr(t.records[name].error_after, unit),
                    )
                    for t in held
                    if t.records[name].ok
                ]
                if pts:
                    b, aft = np.array(pts).T
                    a.scatter(
                        b,
                        aft,
                        s=18,
                        c=colours[name],
                        label=f"{name} ({len(pts)}/{len(held)} accepted)",
                        alpha=0.8,
                        edgecolors="black",
                        linewidths=0.3,
                    )
            lim = (0.05, 200)
            a.plot(lim, lim, "k--", lw=0.7)
            a.plot(lim, (lim[0] / 5, lim[1] / 5), "k:", lw=0.7, label="5x smaller")
            a.set(
                xscale="log",
                yscale="log",
                xlim=lim,
                ylim=(0.02, 200),
                xlabel=f"error before [{unit}]",
                ylabel=f"error after [{unit}]",
                title=f"{hand} hand, {unit}",
            )
            a.legend(fontsize=7)
            a.grid(alpha=0.3, which="both")
    fig.suptitle(
        "In-hand pose error before (FK x planned grasp) and after Algorithm 2, by erasing mask"
    )
    fig.tight_layout()
    return fig


def plot_prior_variants(stored: dict):
    """Algorithm 2's variants on held-out in-hand frames (``benchmarks/bench_inhand_prior.py``'s
    stored figures): per configuration and scenario, the share of frames whose inserted-with pose
    lies within the clutch's capture (left), and the median error of that pose (right)."""
    rows = stored["results"]
    groups = list(dict.fromkeys((r["config"], r["scenario"]) for r in rows))
    names = list(dict.fromkeys(r["variant"] for r in rows))
    fig, (ax_c, ax_e) = plt.subplots(1, 2, figsize=(12, 4))
    width = 0.8 / len(names)
    x = np.arange(len(groups))
    for k, name in enumerate(names):
        got = {(r["config"], r["scenario"]): r for r in rows if r["variant"] == name}
        share = [100 * got[g]["captured"] / got[g]["frames"] for g in groups]
        deg = [got[g]["median_deg"] for g in groups]
        ax_c.bar(x + (k - (len(names) - 1) / 2) * width, share, width, label=name)
        ax_e.bar(x + (k - (len(names) - 1) / 2) * width, deg, width, label=name)
    for ax in (ax_c, ax_e):
        ax.set_xticks(x, [f"{c}, {s}" for c, s in groups])
    ax_c.set_ylabel("within capture (1.2 mm, 3 deg), %")
    ax_e.set_ylabel("median rotation error, deg")
    handles, labels = ax_c.get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(names), fontsize=9)
    fig.suptitle(
        f"Algorithm 2 with and without the grasp prior, {stored['trials']} held-out trials each"
    )
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    return fig


def plot_view_candidates(
    images: list,
    pixels,
    chosen: int | None,
    reachable,
    labels: list[str],
    cols: int = 8,
    stability=None,
):
    """The view planner's candidate presentations as it pictures them (coarse images: the believed
    block's usable pixels yellow, the hand in front of it purple), each titled with its label,
    expected usable pixels and, when given, stability (``ViewScene.scores``, what ranks them); the
    chosen one framed green, those the arm does not reach framed grey."""
    rows = -(-len(images) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(1.6 * cols, 1.5 * rows), squeeze=False)
    for ax in axes.ravel():
        ax.axis("off")
    for i, (seen, hand) in enumerate(images):
        ax = axes.ravel()[i]
        img = np.full(seen.shape + (3,), 0.93)
        img[hand] = (0.45, 0.25, 0.65)
        img[seen] = (0.95, 0.75, 0.1)
        ys, xs = np.nonzero(seen | hand)
        if len(ys):
            m = 3
            img = img[
                max(ys.min() - m, 0) : ys.max() + m + 1, max(xs.min() - m, 0) : xs.max() + m + 1
            ]
        ax.imshow(img, interpolation="nearest")
        score = "" if stability is None else f", stability {stability[i]:.0f}"
        ax.set_title(f"{labels[i]}\n{pixels[i]:.0f} px{score}", fontsize=7)
        ax.axis("on")
        ax.set_xticks([])
        ax.set_yticks([])
        colour = (
            "green"
            if i == chosen
            else ("0.6" if reachable is not None and reachable[i] is False else None)
        )
        for spine in ax.spines.values():
            spine.set_visible(colour is not None)
            if colour is not None:
                spine.set_edgecolor(colour)
                spine.set_linewidth(3)
    fig.tight_layout()
    return fig


def plot_view_modes(stored: dict):
    """Bars per configuration of how often Algorithm 2 gave up and of the 95th-percentile error of
    the pose the robot goes on with, per view mode stored (one fixed view, the planned views, planned
    + fused views; ``benchmarks/bench_inhand_views.py``'s stored figures)."""
    rows = stored["results"]
    configs = list(dict.fromkeys(r["config"] for r in rows))
    modes = list(dict.fromkeys(r["mode"] for r in rows))
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.2))
    width = 0.8 / len(modes)
    for j, mode in enumerate(modes):
        got = {r["config"]: r for r in rows if r["mode"] == mode}
        x = np.arange(len(configs)) + (j - (len(modes) - 1) / 2) * width
        values = [
            [100 * got[c]["gave_up"] / got[c]["held"] for c in configs],
            [got[c]["mm_p95"] for c in configs],
            [got[c]["deg_p95"] for c in configs],
        ]
        for ax, v in zip(axes, values):
            ax.bar(x, v, width, label=mode)
    for ax, title, target in zip(
        axes,
        ("gave up [% of held grasps]", "error p95 [mm]", "error p95 [deg]"),
        (5.0, 1.5, 1.0),
    ):
        ax.set_xticks(np.arange(len(configs)), configs)
        ax.set_title(title, fontsize=9)
        ax.axhline(target, color="k", lw=0.8, ls="--")
    axes[0].legend(fontsize=8)
    fig.suptitle(
        f"{stored['trials']} trials per configuration under Table 1's noise (dashed: the targets)",
        fontsize=9,
    )
    fig.tight_layout()
    return fig
