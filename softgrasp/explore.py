"""Pictures of one assembly trial stage by stage (the paper's Fig. 3b).

``stage_strip`` runs one ``task.run_trial`` and keeps, after chosen stages, the mounted sensor's
RGB frame cropped to a fixed window: the table stages share one window around both blocks (from
table height to above the lift), the in-hand frame gets a window of the same size around the
held block. The pictures draw their sensor noise from their own generator, so taking them never
changes the trial. Windows are pixel rows and columns of the sensor image; noise is
(x mm, y mm, theta deg) in the picked block's frame, as for ``run_trial``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .camera import project
from .params import GRASP, TABLE
from .task import check_config, check_noise, check_scenario, run_trial

#: Stages pictured, in trial order: (stage key, label). The key is the ``on_stage`` name, except
#: "final_lift", the "lift" after the insertion (the grasp's own "lift" comes first); "inhand" is
#: the frame Algorithm 2 ran on (HI, SI only), not a new rendering.
STAGES = (("scene", "pre-grasp"), ("close", "grasp closed"), ("hold", "lifted"),
          ("inhand", "in hand (IOL frame)"), ("carry", "above the other block"), ("insert", "inserted"),
          ("final_lift", "final lift"))
STAGE_LABELS = dict(STAGES)
#: The pose noise of the paper's Fig. 4 trial (Sec. 3.1): x mm, y mm, theta deg.
FIG4_NOISE = (-13.5, 0.6, -12.7)
#: The crop: (rows, columns) of sensor pixels, about half the 640 x 480 image across.
WINDOW_PX = (270, 360)
#: Second seed word of the pictures' generator (the first is the trial's seed): their noise is
#: repeatable yet never drawn from the trial's generators.
PICTURE_STREAM = 3
#: Height (m) above a lifted block's place that the table window frames too (the hand's palm).
ACTION_ABOVE_LIFT = 0.12


def window_at(uv, shape: tuple[int, int], size: tuple[int, int] = WINDOW_PX) -> tuple[slice, slice]:
    """Rows and columns of a ``size`` (rows, cols) window centred on pixel ``uv`` (u, v), moved
    inside an image of ``shape`` (rows, cols) rather than cut by its edges."""
    rows, cols = (min(s, n) for s, n in zip(size, shape))
    u0 = int(np.clip(round(uv[0] - cols / 2), 0, shape[1] - cols))
    v0 = int(np.clip(round(uv[1] - rows / 2), 0, shape[0] - rows))
    return slice(v0, v0 + rows), slice(u0, u0 + cols)


def table_window(block_positions_W, X_WC: np.ndarray, K: np.ndarray, shape: tuple[int, int],
                 size: tuple[int, int] = WINDOW_PX) -> tuple[slice, slice]:
    """The table stages' window: centred on the projected span of the blocks (world positions,
    metres) from the table up to the hand above a lifted block (camera at X_WC, intrinsics K)."""
    low = np.array(block_positions_W, dtype=float).reshape(-1, 3)
    low[:, 2] = TABLE.top_height
    high = low + [0.0, 0.0, GRASP.lift_height + ACTION_ABOVE_LIFT]
    uv = project(np.vstack([low, high]), X_WC, K)
    return window_at((uv.min(axis=0) + uv.max(axis=0)) / 2, shape, size)


def _picture_hook(seed: int, stages: tuple[str, ...]):
    """An ``on_stage`` hook and the dict (stage key -> cropped RGB) it fills."""
    rng = np.random.default_rng([int(seed), PICTURE_STREAM])
    shots: dict[str, np.ndarray] = {}
    state = {"window": None, "carried": False}

    def on_stage(stage: str, world) -> None:
        if stage == "scene":   # framed once, on the blocks where they lie (simulator truth: pictures only)
            cam = world.camera
            state["window"] = table_window([world.X_WO(b)[:3, 3] for b in world.blocks], cam.X_WC, cam.K,
                                           (cam.intrinsics.height, cam.intrinsics.width))
        state["carried"] |= stage == "carry"
        key = "final_lift" if stage == "lift" and state["carried"] else stage
        if key not in stages:
            return
        if key == "inhand":
            ih = world.last_inhand
            frame = ih.frame
            rows, cols = window_at(project((ih.X_WE_fk @ ih.X_EO_est)[:3, 3], frame.X_WC, frame.K)[0],
                                   frame.shape)
        else:
            frame = world.render(noise="kinect", rng=rng)
            rows, cols = state["window"]
        shots[key] = frame.rgb[rows, cols].copy()

    return on_stage, shots


def check_seed(seed) -> int:
    """A trial seed as a non-negative int, or a ValueError naming it."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    return int(seed)


def check_stages(stages) -> tuple[str, ...]:
    """Stage keys of ``STAGES`` in trial order, or a ValueError naming an unknown one."""
    if stages is None:
        return tuple(STAGE_LABELS)
    stages = (stages,) if isinstance(stages, str) else tuple(stages)
    unknown = [s for s in stages if s not in STAGE_LABELS]
    if unknown:
        raise ValueError(f"unknown stage {unknown[0]!r}: choose from {', '.join(STAGE_LABELS)}")
    return tuple(s for s in STAGE_LABELS if s in stages)


def stage_strip(config: str, seed: int, scenario: str = "noise", noise=None,
                stages=None) -> tuple[dict, list[tuple[str, np.ndarray]]]:
    """One ``run_trial`` and its pictures: the trial record and an ordered list of (stage label,
    RGB uint8 crop of ``WINDOW_PX``) for the ``stages`` keys (default all of ``STAGES``) the trial
    reached. Noise (x mm, y mm, theta deg) as for ``run_trial``; same arguments, same pictures."""
    check_config(config)
    check_scenario(scenario)
    seed = check_seed(seed)
    noise = check_noise(noise)
    stages = check_stages(stages)
    on_stage, shots = _picture_hook(seed, stages)
    record = run_trial(config, seed, scenario, noise, on_stage=on_stage)
    return record, [(STAGE_LABELS[k], shots[k]) for k in stages if k in shots]


# --- Figures -----------------------------------------------------------------------------------


def _error_text(err: dict | None) -> str:
    return "-" if err is None else f"{err['mm']:.1f} mm, {err['deg']:.1f} deg"


def _noise_text(record: dict) -> str:
    n = record["noise"]
    return "none" if n is None else f"({n['dx_mm']:+.1f} mm, {n['dy_mm']:+.1f} mm, {n['dtheta_deg']:+.1f} deg)"


def _uses_iol(record: dict) -> bool:
    return check_config(record["config"])[1]


def _after_text(record: dict) -> str:
    """The in-hand error after IOL, or "no IOL" for H and S."""
    return _error_text(record["inhand_error_after"]) if _uses_iol(record) else "no IOL"


def describe_row(record: dict) -> str:
    """A trial's strip label: configuration, noise, outcome, in-hand errors before / after IOL
    (FK x planned grasp, then Algorithm 2, against the simulator; mm and deg)."""
    return (f"{record['config']}, noise {_noise_text(record)}\n{record['outcome']} "
            f"(grasp: {record['grasp_outcome']})\n"
            f"in-hand error before {_error_text(record['inhand_error_before'])}\nafter {_after_text(record)}")


#: Width (inches) of the row labels left of a strip figure.
LABEL_IN = 2.2


def plot_stage_strip(strips, width_in: float = 2.3):
    """The strips of ``stage_strip`` (a list of (record, [(label, image)]) pairs) as one figure:
    a row per trial (labelled by ``describe_row``), a column per stage of ``STAGES`` any trial
    pictured; a stage a trial did not reach (or has no IOL for) is left blank and says so."""
    import matplotlib.pyplot as plt

    strips = list(strips)
    if not strips:
        raise ValueError("plot_stage_strip needs at least one strip")
    shown = {label for _, images in strips for label, _ in images}
    columns = [label for _, label in STAGES if label in shown]
    aspect = WINDOW_PX[0] / WINDOW_PX[1]
    fig, axes = plt.subplots(len(strips), len(columns), squeeze=False,
                             figsize=(width_in * len(columns) + LABEL_IN, (width_in * aspect + 0.3) * len(strips)))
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
                blank = "no IOL" if label == STAGE_LABELS["inhand"] and not _uses_iol(record) else "not reached"
                a.text(0.5, 0.5, blank, ha="center", va="center", color="#777777", transform=a.transAxes)
                a.set_box_aspect(aspect)
        row[0].set_ylabel(describe_row(record), rotation=0, ha="right", va="center", fontsize=8, labelpad=8)
    for a, label in zip(axes[0], columns):
        a.set_title(label, fontsize=9)
    fig.tight_layout(w_pad=0.3, h_pad=0.6)
    return fig


#: The configurations of the strips figure, one trial each (the paper's Fig. 4 rows).
STRIP_CONFIGS = ("H", "HI", "S", "SI")
STRIP_FIGURE = "fig3b_stage_strips"


def save_stage_strips(out: Path, options=None, **_) -> list[Path]:
    """One noise-scenario trial of each configuration (``options.configs``, a comma-separated
    string, else ``STRIP_CONFIGS``) at seed 0 and the paper's Fig. 4 noise, drawn by
    ``plot_stage_strip`` into ``out/fig3b_stage_strips.png`` and ``.pdf``; returns both paths.
    Fits ``cli.reproduce.EXPERIMENTS``."""
    import matplotlib.pyplot as plt

    from .plots import save_figure

    text = getattr(options, "configs", None)
    configs = STRIP_CONFIGS if text is None else [c.strip() for c in text.split(",") if c.strip()]
    for config in configs:
        check_config(config)
    fig = plot_stage_strip([stage_strip(config, 0, "noise", FIG4_NOISE) for config in configs])
    png = save_figure(fig, STRIP_FIGURE, Path(out), pdf=True)
    plt.close(fig)
    return [png, png.with_suffix(".pdf")]


# --- The notebook panel ------------------------------------------------------------------------


def describe_trial(record: dict) -> str:
    """What one trial did, in a few lines: outcome, grasp outcome, in-hand errors before / after
    IOL (mm, deg, against the simulator), the trial's time (its stages, pictures not counted)."""
    ms = record["timings_ms"]
    stages_s = sum(v for k, v in ms.items() if k != "total") / 1e3
    lines = [f"{record['config']}, seed {record['seed']}, {record['scenario']} scenario, noise {_noise_text(record)}",
             f"outcome: {record['outcome']}    grasp outcome: {record['grasp_outcome']}",
             f"in-hand error before IOL: {_error_text(record['inhand_error_before'])}    after: {_after_text(record)}",
             f"trial time: {stages_s:.1f} s (wall time with the pictures: {ms['total'] / 1e3:.1f} s)"]
    if record.get("reason"):
        lines.append(f"reason: {record['reason']}")
    return "\n".join(lines)


def run_and_describe(config: str, seed: int, noise, stages=None):
    """Run one noise-scenario trial with its stage strip: (``describe_trial`` text, strip figure).
    Noise is (x mm, y mm, theta deg) in the picked block's frame."""
    strip = stage_strip(config, seed, "noise", noise, stages)
    return describe_trial(strip[0]), plot_stage_strip([strip])


#: Slider range of the panel's noise: +/- this many mm (x, y) and degrees (theta).
PANEL_NOISE_RANGE = 40.0


def _show(out, text: str, fig=None) -> None:
    """Replace what the Output widget ``out`` shows by ``text`` and the figure (as a PNG)."""
    import base64
    import io

    outputs = [{"output_type": "stream", "name": "stdout", "text": text + "\n"}]
    if fig is not None:
        import matplotlib.pyplot as plt

        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=90, bbox_inches="tight")
        plt.close(fig)
        outputs.append({"output_type": "display_data", "metadata": {},
                        "data": {"image/png": base64.b64encode(buf.getvalue()).decode("ascii"),
                                 "text/plain": "<stage strip>"}})
    out.outputs = tuple(outputs)


def trial_panel(config: str = "SI", seed: int = 0, noise=FIG4_NOISE):
    """An ipywidgets panel (a VBox) to run one noise-scenario trial: configuration, noise offset
    sliders (x mm, y mm, theta deg in the picked block's frame), seed and a "Run trial" button;
    the Output below shows ``run_and_describe``'s text and strip figure."""
    import ipywidgets as w

    from .task import CONFIGS

    check_config(config)
    noise = check_noise(noise) or (0.0, 0.0, 0.0)
    lim = PANEL_NOISE_RANGE
    config_box = w.Dropdown(options=list(CONFIGS), value=config, description="config")
    sliders = [w.FloatSlider(value=float(np.clip(v, -lim, lim)), min=-lim, max=lim, step=0.5, description=name,
                             continuous_update=False, readout_format=".1f")
               for v, name in zip(noise, ("x [mm]", "y [mm]", "theta [deg]"))]
    seed_box = w.BoundedIntText(value=check_seed(seed), min=0, max=2**31 - 1, description="seed")
    button = w.Button(description="Run trial", button_style="primary", icon="play")
    out = w.Output()

    def on_click(_=None) -> None:
        choice = (config_box.value, int(seed_box.value), tuple(s.value for s in sliders))
        button.disabled = True
        _show(out, f"running {choice[0]}, seed {choice[1]}, noise {choice[2]} ...")
        try:
            _show(out, *run_and_describe(*choice))
        except ValueError as e:
            _show(out, f"error: {e}")
        finally:
            button.disabled = False

    button.on_click(on_click)
    return w.VBox([w.HBox([config_box, seed_box, button]), w.HBox(sliders), out])
