"""Training and evaluating the finger classifiers on the simulated hands (the paper's Sec. 2.2).

Training: the robot holds its hand up before the sensor, depth labels the pixels (fingers near,
background far; the held block's projection left out), and a naive Bayes classifier on hue and
saturation is fitted (``perception.hand_classifier``). The stored classifiers in
``data/classifiers/{soft,hard}.npz`` come from ``train_hand_classifier``.
Evaluation: the classifier's mask against the simulator's finger links (scoring only) on held-out
scenes, block colours, wrist turns and lights. Poses are 4x4 world-frame (W) matrices, metres.
"""

from __future__ import annotations

import cv2
import numpy as np

from ..calibration import load_calibration
from ..camera import project
from ..geometry import transform_points
from ..params import BLOCK_COLOURS, LIGHT, LightParams
from ..perception.hand_classifier import HandClassifier, MaskScores, depth_labels, mask_scores
from ..results.finger_masks import LABEL_FAR_FROM, LABEL_NEAR, MaskEvaluation, TrainingView
from ..sim.robot_world import RobotWorld
from ..trial.grasp import execute_grasp, grasp_poses
from ..trial.inhand import finger_truth, load_hand_classifier, present

#: Pixels within this many pixels (17 mm at 0.45 m: the grasp moves the block off the plan) of the
#: held block's projection at the believed pose are left out of the training labels: the block is
#: near too, but it is not the hand.
BLOCK_EXCLUDE_PX = 20


#: Training views: wrist turns about E's z (rad), finger pressures (kPa, soft hand: open,
#: pre-shaped, closed; the gripper ignores it) and lights.
TRAIN_TURNS = (-0.5, 0.0, 0.5)
TRAIN_PRESSURES = (0.0, 8.0, 30.0)
TRAIN_LIGHTS = (LIGHT, LightParams(direction=(-0.5, 0.4, 0.8), ambient=0.45, diffuse=0.55))
#: Distances (m) from the sensor the hand is held at for training. At 0.45 m the palm is nearer
#: than the sensor's minimum range (no reading, no label); at 0.50 m its corners read 0.405 m
#: and would be labelled hand (black pixels: the classifier then takes shadows for fingers).
TRAIN_DISTANCES = {
    "soft": (0.45,),
    "hard": (0.45, 0.50),
}  # the gripper's body has its fingers' colour

#: Held-out lights for the evaluation (never trained on): another direction, brighter, dimmer.
HELD_OUT_LIGHTS = {
    "side, bright": LightParams(direction=(0.2, 0.9, 0.5), ambient=0.40, diffuse=0.75),
    "front, dim": LightParams(direction=(-0.8, -0.2, 0.6), ambient=0.35, diffuse=0.35),
}
HELD_OUT_SEEDS = (101, 102, 103)


def block_exclusion(
    shape: tuple[int, int],
    K: np.ndarray,
    model,
    X_WO_belief: np.ndarray,
    X_WC: np.ndarray,
    margin_px: int = BLOCK_EXCLUDE_PX,
) -> np.ndarray:
    """Pixels (image ``shape``, intrinsics K) the held block may cover: its model's vertices
    projected at the believed pose (FK x planned grasp), their convex hull grown by ``margin_px``."""
    uv = project(transform_points(X_WO_belief, model.vertices), X_WC, K)
    mask = np.zeros(shape, np.uint8)
    cv2.fillConvexPoly(mask, cv2.convexHull(np.round(uv).astype(np.int32)), 1)
    k = np.ones((2 * margin_px + 1,) * 2, np.uint8)
    return cv2.dilate(mask, k).astype(bool)


def training_views(
    hand_kind: str,
    seed: int = 0,
    turns=TRAIN_TURNS,
    pressures=TRAIN_PRESSURES,
    lights=TRAIN_LIGHTS,
    distances=None,
    with_block: bool = True,
) -> list[TrainingView]:
    """Frames of the empty hand held before the sensor (every wrist turn x finger pressure x light)
    and, if ``with_block``, of the hand closed around a grasped block (every turn x light), labelled
    from depth (``LABEL_NEAR`` hand, beyond ``LABEL_FAR_FROM`` background; the held block's
    projection left out), at every distance of ``distances`` (default ``TRAIN_DISTANCES[hand_kind]``).
    Four blocks of the four colours lie on the table behind."""
    X_WC = load_calibration()
    distances = TRAIN_DISTANCES[hand_kind] if distances is None else distances
    rng = np.random.default_rng(seed)
    views: list[TrainingView] = []
    with RobotWorld(hand_kind, seed=seed, n_blocks=4) as world:
        X_EO = grasp_poses(world.model, hand_kind)[0]

        def shoot(what: str, X_WO_belief: np.ndarray | None = None):
            exclude = None
            if X_WO_belief is not None:
                cam = world.camera
                exclude = block_exclusion(
                    (cam.intrinsics.height, cam.intrinsics.width),
                    cam.K,
                    world.model,
                    X_WO_belief,
                    X_WC,
                )
            for light in lights:
                frame = world.render(noise="kinect", rng=rng, light=light)
                pos, neg = depth_labels(frame.depth, LABEL_NEAR, LABEL_FAR_FROM)
                if exclude is not None:
                    pos, neg = pos & ~exclude, neg & ~exclude
                views.append(TrainingView(frame, pos, neg, finger_truth(world, frame), what))

        for kpa in pressures if hand_kind == "soft" else (0.0,):
            if hand_kind == "soft":
                world.arm.hand.preshape(kpa)
            for turn in turns:
                for dist in distances:
                    present(world, X_EO, turn, dist)
                    shoot(f"empty, {kpa:g} kPa, turn {np.degrees(turn):+.0f} deg, {dist:.2f} m")
        if with_block:
            world.arm.hand.open()
            block = world.blocks[0]
            result = execute_grasp(world, block, world.X_WO(block))
            if result.grasped:
                for turn in turns:
                    for dist in distances:
                        present(world, result.X_EO_planned, turn, dist)
                        shoot(
                            f"closed on a block, turn {np.degrees(turn):+.0f} deg, {dist:.2f} m",
                            world.arm.end_effector_pose() @ result.X_EO_planned,
                        )
    return views


def train_hand_classifier(
    hand_kind: str, seed: int = 0, views: list[TrainingView] | None = None
) -> HandClassifier:
    """Rebuild the finger classifier of ``hand_kind`` from depth-labelled views (``training_views``)."""
    views = training_views(hand_kind, seed) if views is None else views
    return HandClassifier.fit(
        [v.frame.rgb for v in views],
        [v.positive for v in views],
        [v.negative for v in views],
        seed=seed,
    )


# --- Evaluation against the simulator's segmentation (scoring only) -------------------------


def recolour(world, block, colour: str) -> None:
    """Paint ``block`` in ``BLOCK_COLOURS[colour]`` (its look only: physics is unchanged)."""
    world.client.changeVisualShape(block.body, -1, rgbaColor=list(BLOCK_COLOURS[colour]))


def evaluate_masks(
    hand_kind: str,
    classifier: HandClassifier | None = None,
    seeds=HELD_OUT_SEEDS,
    turns_deg=(-20.0, 0.0, 20.0),
    colours=None,
    lights=None,
    keep_frames: bool = False,
) -> list[MaskEvaluation]:
    """The classifier's finger mask against the simulator's finger links on held-out frames: new
    scene seeds, the hand holding a grasped block painted in every colour, wrist turns, held-out
    lights (``HELD_OUT_LIGHTS`` by default). Seeds whose grasp fails are skipped."""
    classifier = load_hand_classifier(hand_kind) if classifier is None else classifier
    colours = list(BLOCK_COLOURS) if colours is None else list(colours)
    lights = HELD_OUT_LIGHTS if lights is None else lights
    out: list[MaskEvaluation] = []
    for seed in seeds:
        with RobotWorld(hand_kind, seed=seed, n_blocks=4) as world:
            block = world.blocks[0]
            result = execute_grasp(world, block, world.X_WO(block))
            if not result.grasped:
                continue
            for turn in turns_deg:
                present(world, result.X_EO_planned, np.radians(turn))
                for colour in colours:
                    recolour(world, block, colour)
                    for name, light in lights.items():
                        frame = world.render(noise="kinect", light=light)
                        scores = mask_scores(
                            classifier.predict(frame.rgb), finger_truth(world, frame)
                        )
                        out.append(
                            MaskEvaluation(
                                seed, turn, colour, name, scores, frame if keep_frames else None
                            )
                        )
    return out


def summarize_masks(evals: list[MaskEvaluation]):
    """Median precision, recall and IoU over the evaluations (a ``MaskScores``)."""
    arr = np.array([[e.scores.precision, e.scores.recall, e.scores.iou] for e in evals])
    return MaskScores(*(float(v) for v in np.median(arr, axis=0)))
