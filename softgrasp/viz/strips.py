"""The Fig. 3b-like stage strip of a trial: a row per trial, a column per pictured stage, and the
text labels that describe a trial's record.

Images are RGB crops of ``WINDOW_PX`` sensor pixels; errors are against simulator truth (mm, deg);
noise is (x mm, y mm, theta deg) in the picked block's frame. A record is a trial's
``trial.record.TrialRecord``, read by its fields only (viz draws what the trial layer hands it).
"""

from __future__ import annotations

import matplotlib.pyplot as plt

from ..configs import check_config

#: Stages pictured, in trial order: (stage key, label). The key is the ``on_stage`` name, except
#: "final_lift", the "lift" after the insertion (the grasp's own "lift" comes first); "inhand" is
#: the frame Algorithm 2 ran on (HI, SI only), not a new rendering.
STAGES = (
    ("scene", "pre-grasp"),
    ("close", "grasp closed"),
    ("hold", "lifted"),
    ("inhand", "in hand (IOL frame)"),
    ("carry", "above the other block"),
    ("insert", "inserted"),
    ("final_lift", "final lift"),
)
STAGE_LABELS = dict(STAGES)
#: The crop: (rows, columns) of sensor pixels, about half the 640 x 480 image across.
WINDOW_PX = (270, 360)


def error_text(err: dict | None) -> str:
    return "-" if err is None else f"{err['mm']:.1f} mm, {err['deg']:.1f} deg"


def noise_text(record) -> str:
    n = record.noise
    return (
        "none"
        if n is None
        else f"({n['dx_mm']:+.1f} mm, {n['dy_mm']:+.1f} mm, {n['dtheta_deg']:+.1f} deg)"
    )


def uses_iol(record) -> bool:
    return check_config(record.config)[1]


def after_text(record) -> str:
    """The in-hand error after IOL, "IOL failed" when Algorithm 2 gave up (the robot went on with
    the planned grasp), "no IOL" for H and S, "-" when the trial ended before it."""
    if not uses_iol(record):
        return "no IOL"
    if record.inhand_error_after is None and record.reason and "in-hand" in record.reason:
        return "IOL failed"
    return error_text(record.inhand_error_after)


def describe_row(record) -> str:
    """A trial's strip label: configuration, noise, outcome, in-hand errors before / after IOL
    (FK x planned grasp, then Algorithm 2, against the simulator; mm and deg)."""
    return (
        f"{record.config}, noise {noise_text(record)}\n{record.outcome} "
        f"(grasp: {record.grasp_outcome})\n"
        f"in-hand error before {error_text(record.inhand_error_before)}\nafter {after_text(record)}"
    )


#: Width (inches) of the row labels left of a strip figure.
LABEL_IN = 2.2


def plot_stage_strip(strips, width_in: float = 2.3):
    """The strips of ``stage_strip`` (a list of (record, [(label, image)]) pairs) as one figure:
    a row per trial (labelled by ``describe_row``), a column per stage of ``STAGES`` any trial
    pictured; a stage a trial did not reach (or has no IOL for) is left blank and says so."""
    strips = list(strips)
    if not strips:
        raise ValueError("plot_stage_strip needs at least one strip")
    shown = {label for _, images in strips for label, _ in images}
    columns = [label for _, label in STAGES if label in shown]
    aspect = WINDOW_PX[0] / WINDOW_PX[1]
    fig, axes = plt.subplots(
        len(strips),
        len(columns),
        squeeze=False,
        figsize=(width_in * len(columns) + LABEL_IN, (width_in * aspect + 0.3) * len(strips)),
    )
    for row, (record, images) in zip(axes, strips):
        by_label = dict(images)
        for a, label in zip(row, columns):
            a.set_xticks([])
            a.set_yticks([])
            for spine in a.spines.values():
                spine.set_visible(False)
            if label in by_label:
                a.imshow(by_label[label])
            else:
                a.set_facecolor("#f2f2f2")
                blank = (
                    "no IOL"
                    if label == STAGE_LABELS["inhand"] and not uses_iol(record)
                    else "not reached"
                )
                a.text(
                    0.5,
                    0.5,
                    blank,
                    ha="center",
                    va="center",
                    color="#777777",
                    transform=a.transAxes,
                )
                a.set_box_aspect(aspect)
        row[0].set_ylabel(
            describe_row(record), rotation=0, ha="right", va="center", fontsize=8, labelpad=8
        )
    for a, label in zip(axes[0], columns):
        a.set_title(label, fontsize=9)
    fig.tight_layout(w_pad=0.3, h_pad=0.6)
    return fig
