"""Pictures of one in-air trial (notebook 09): the sensor's frames where each brick is localized in
its hand, and close-ups of the two hands before the press and of the pair after the pull.
Pictures only: drawn from the simulator's truth, never seen by the robot."""

from __future__ import annotations

import numpy as np

from ..camera import project
from ..configs import check_config, check_seed
from ..trial.inair import InAirRecord, run_inair_trial
from .strips import window_at

#: The stages pictured, in trial order, with their labels: the sensor's frame at the two in-hand
#: stages, a close-up elsewhere.
SHOTS = {
    "scene": "the scene: two bricks on the table",
    "inhand_hold": "sensor: the lower brick, held still",
    "inhand_press": "sensor: the upper brick at its approach",
    "carry": "close-up: 30 mm above the seat",
    "pull": "close-up: after the pull test",
}
#: The sensor-noise stream of the pictures' frames (apart from the trial's own streams).
PICTURE_STREAM = 91
#: Height (px) of the sensor frames' crop about the two bricks (4:3).
CROP_PX = 240


def walkthrough(config: str, seed: int) -> tuple[InAirRecord, list]:
    """One in-air trial of ``config`` and ``seed`` (complete scenario) and its pictures: (record, [(label, RGB uint8)])
    for the stages of ``SHOTS`` the trial reached."""
    check_config(config)
    seed = check_seed(seed)
    rng = np.random.default_rng([seed, PICTURE_STREAM])
    shots = {}

    def on_stage(stage: str, world) -> None:
        if stage not in SHOTS:
            return
        centres = [world.X_WO(b)[:3, 3] for b in world.blocks]
        centre = np.mean(centres, axis=0)
        if stage in ("scene", "inhand_hold", "inhand_press"):
            frame = world.render(noise="kinect", rng=rng)
            uv = project(centre, frame.X_WC, frame.K)[0]
            if stage == "inhand_hold":  # the brick held before the sensor, nearest the image centre
                uvs = project(np.asarray(centres), frame.X_WC, frame.K)
                middle = np.array(frame.shape[::-1]) / 2
                uv = uvs[np.argmin(np.linalg.norm(uvs - middle, axis=1))]
            rows, cols = window_at(uv, frame.shape, (CROP_PX, CROP_PX * 4 // 3))
            shots[stage] = frame.rgb[rows, cols].copy()
            return
        shots[stage] = world.closeup(centre, azimuth_deg=0.0, elevation_deg=20.0, distance=0.25).rgb

    record = run_inair_trial(config, seed, "complete", on_stage=on_stage)
    return record, [(SHOTS[k], shots[k]) for k in SHOTS if k in shots]
