"""Pictures of one assembly trial stage by stage (the paper's Fig. 3b).

``stage_strip`` runs one ``trial.run_trial`` and keeps, after chosen stages, the mounted sensor's
RGB frame cropped to a fixed window: the table stages share one window around both blocks (from
table height to above the lift), the in-hand frame gets a window of the same size around the
held block. The pictures draw their sensor noise from their own generator, so taking them never
changes the trial. Windows are pixel rows and columns of the sensor image; noise is
(x mm, y mm, theta deg) in the picked block's frame, as for ``run_trial``.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from ..camera import project
from ..configs import check_config, check_noise, check_scenario, check_seed
from ..params import GRASP, TABLE
from ..paths import save_figure
from ..trial.run import run_trial
from ..viz.strips import STAGE_LABELS, WINDOW_PX, plot_stage_strip
from .repeatability import scenario_beliefs

#: The pose noise of the paper's Fig. 4 trial (Sec. 3.1): x mm, y mm, theta deg.
FIG4_NOISE = (-13.5, 0.6, -12.7)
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


def table_window(
    block_positions_W,
    X_WC: np.ndarray,
    K: np.ndarray,
    shape: tuple[int, int],
    size: tuple[int, int] = WINDOW_PX,
) -> tuple[slice, slice]:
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
        if (
            stage == "scene"
        ):  # framed once, on the blocks where they lie (simulator truth: pictures only)
            cam = world.camera
            state["window"] = table_window(
                [world.X_WO(b)[:3, 3] for b in world.blocks],
                cam.X_WC,
                cam.K,
                (cam.intrinsics.height, cam.intrinsics.width),
            )
        state["carried"] |= stage == "carry"
        key = "final_lift" if stage == "lift" and state["carried"] else stage
        if key not in stages:
            return
        if key == "inhand":
            ih = world.last_inhand
            frame = ih.frame
            rows, cols = window_at(
                project((ih.X_WE_fk @ ih.X_EO_est)[:3, 3], frame.X_WC, frame.K)[0], frame.shape
            )
        else:
            frame = world.render(noise="kinect", rng=rng)
            rows, cols = state["window"]
        shots[key] = frame.rgb[rows, cols].copy()

    return on_stage, shots


def check_stages(stages) -> tuple[str, ...]:
    """Stage keys of ``STAGES`` in trial order, or a ValueError naming an unknown one."""
    if stages is None:
        return tuple(STAGE_LABELS)
    stages = (stages,) if isinstance(stages, str) else tuple(stages)
    unknown = [s for s in stages if s not in STAGE_LABELS]
    if unknown:
        raise ValueError(f"unknown stage {unknown[0]!r}: choose from {', '.join(STAGE_LABELS)}")
    return tuple(s for s in STAGE_LABELS if s in stages)


def stage_strip(
    config: str, seed: int, scenario: str = "noise", noise=None, stages=None
) -> tuple[dict, list[tuple[str, np.ndarray]]]:
    """One ``run_trial`` and its pictures: the trial record and an ordered list of (stage label,
    RGB uint8 crop of ``WINDOW_PX``) for the ``stages`` keys (default all of ``STAGES``) the trial
    reached. Noise (x mm, y mm, theta deg) as for ``run_trial``; same arguments, same pictures."""
    check_config(config)
    check_scenario(scenario)
    seed = check_seed(seed)
    noise = check_noise(noise)
    stages = check_stages(stages)
    on_stage, shots = _picture_hook(seed, stages)
    record = run_trial(
        config, seed, scenario, noise, X_bar=scenario_beliefs(scenario), on_stage=on_stage
    )
    return record, [(STAGE_LABELS[k], shots[k]) for k in stages if k in shots]


#: The configurations of the strips figure, one trial each (the paper's Fig. 4 rows).
STRIP_CONFIGS = ("H", "HI", "S", "SI")
STRIP_FIGURE = "fig3b_stage_strips"


def save_stage_strips(out: Path, options=None, **_) -> list[Path]:
    """One noise-scenario trial of each configuration (``options.configs``, a comma-separated
    string, else ``STRIP_CONFIGS``) at seed 0 and the paper's Fig. 4 noise, drawn by
    ``plot_stage_strip`` into ``out/fig3b_stage_strips.png`` and ``.pdf``; returns both paths.
    Fits ``experiments.reproduce.EXPERIMENTS``."""
    text = getattr(options, "configs", None)
    configs = STRIP_CONFIGS if text is None else [c.strip() for c in text.split(",") if c.strip()]
    for config in configs:
        check_config(config)
    fig = plot_stage_strip([stage_strip(config, 0, "noise", FIG4_NOISE) for config in configs])
    png = save_figure(fig, STRIP_FIGURE, Path(out), pdf=True)
    plt.close(fig)
    return [png, png.with_suffix(".pdf")]
