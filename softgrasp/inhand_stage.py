"""The in-hand localization stage on the simulated robot: present the grasped block to the sensor,
render one noisy frame, run Algorithm 2, score it against the simulator (scoring only).

Also the training of the finger classifiers from the real hands (paper Sec. 2.2): the robot
holds its hand up before the sensor, depth labels the pixels (fingers near, background far),
and a naive Bayes classifier on hue and saturation is fitted; ``data/classifiers/{soft,hard}.npz``
hold the trained ones (trials load them, nothing retrains at run time).
Poses are 4x4 in the world frame W unless named otherwise, metres and radians.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .camera import project
from .geometry import PoseError, invert, pose_error, rot_z, se3, transform_points
from .io import Frame
from .params import LIGHT, SENSOR, LightParams
from .perception.hand_classifier import HandClassifier, depth_labels, mask_scores
from .perception.inhand import InHandParams, InHandResult, localize_in_hand

#: Hand speed (m/s) of the move from the lift to the present pose, and the time (s) held still
#: there before the frame is taken (the fingers and the block come to rest).
PRESENT_SPEED = 0.30
PRESENT_SETTLE = 0.3

#: Depth labels (metres along the optical axis) of the training views: with the hand held
#: ``ARM.present_distance`` (0.45 m) in front of the sensor, fingers read 0.40-0.50 m (the
#: palm and wrist are nearer than the sensor's 0.4 m minimum range: no reading), while the
#: nearest table pixel anywhere in the image is 0.555 m away (the bottom image row's ray).
LABEL_NEAR = (SENSOR.min_range, 0.52)
LABEL_FAR_FROM = 0.56
#: Pixels within this many pixels (17 mm at 0.45 m: the grasp moves the block off the plan) of the
#: held block's projection at the believed pose are left out of the training labels: the block is
#: near too, but it is not the hand.
BLOCK_EXCLUDE_PX = 20


def classifier_path(hand_kind: str) -> Path:
    """``data/classifiers/{hand_kind}.npz`` of the checkout."""
    from .nb import repo_root
    from .sim.hands import hand_class

    hand_class(hand_kind)
    return repo_root() / "data" / "classifiers" / f"{hand_kind}.npz"


def load_hand_classifier(hand_kind: str) -> HandClassifier:
    """The trained finger classifier of hand ``hand_kind`` ("soft" | "hard")."""
    return HandClassifier.load(classifier_path(hand_kind))


# --- Presenting the held block to the sensor ------------------------------------------------


def present(world, X_EO: np.ndarray, wrist_turn: float = 0.0, distance: float | None = None,
            X_WE: np.ndarray | None = None) -> np.ndarray | None:
    """Move the hand (holding whatever it holds) to the present pose for in-hand pose X_EO, turned
    by ``wrist_turn`` rad about E's z, or to ``X_WE`` when given, with the physics running; returns
    the commanded X_WE, or None (and the arm stays) when no IK solution reaches it. Of the two
    present poses that differ by a half turn of the hand, the one nearest the arm's joints is used."""
    from .grasping import present_pose

    arm = world.arm
    turns = (0.0, np.pi) if X_WE is None else (0.0,)
    if X_WE is None:
        X_WE = present_pose(X_EO, world.camera.X_WC, distance) @ se3(rot_z(wrist_turn))
    q0 = arm.measured_q()
    best = None
    for a in turns:
        q = arm.ik(X_WE @ se3(rot_z(a)), q0)
        if q is not None and (best is None or np.abs(q - q0).sum() < np.abs(best[1] - q0).sum()):
            best = (X_WE @ se3(rot_z(a)), q)
    if best is None:
        return None
    path = [q0 + s * (best[1] - q0) for s in np.linspace(0.0, 1.0, 21)]
    world.follow(path, arm.path_times(path, PRESENT_SPEED))
    world.wait(PRESENT_SETTLE)
    return best[0]


def finger_truth(world, frame: Frame) -> np.ndarray:
    """The simulator's finger pixels (scoring only: perception never reads the segmentation)."""
    return (frame.seg_body == world.arm.body) & np.isin(frame.seg_link, world.arm.hand.finger_links)


# --- The stage issue 6's task calls ---------------------------------------------------------


@dataclass
class InHandRecord:
    """One in-hand localization on the robot, scored against the simulator."""

    X_EO_est: np.ndarray            # refined object-in-hand estimate inv(X_WE_fk) @ X_WO_refined (planned X_EO if it failed)
    error_before: PoseError         # X_WE_fk @ X_EO_planned against the simulator's X_WO (scoring only)
    error_after: PoseError | None   # X_WE_fk @ X_EO_est against the simulator's X_WO; None if localization failed
    finger_mask_iou: float | None   # classifier mask against the simulator's finger links (scoring only)
    likelihood: float
    reason: str | None              # why localization failed, else None
    frame: Frame                    # the sensor frame at the present pose (for figure strips)
    timings_ms: dict = field(default_factory=dict)
    X_WE_fk: np.ndarray | None = None   # forward kinematics at the frame
    X_WO_true: np.ndarray | None = None  # the simulator's pose at the frame (scoring only)
    result: InHandResult | None = None
    error_refined: PoseError | None = None   # ICP's pose against truth even when its likelihood was too low

    @property
    def ok(self) -> bool:
        return self.reason is None


@dataclass
class Presented:
    """The frame taken at the present pose, what the robot believes then, and the truth."""

    frame: Frame
    X_WE_fk: np.ndarray
    X_WO_true: np.ndarray
    finger_truth: np.ndarray
    move_ms: float


def present_and_render(world, block, X_EO_planned: np.ndarray, light: LightParams = LIGHT,
                       rng: np.random.Generator | None = None, X_WE: np.ndarray | None = None) -> Presented:
    """Move the grasped ``block`` before the sensor (the physics runs: it may shift in the hand) and
    render one noisy frame (noise from ``rng``, default the world's generator). Should the present
    pose be out of reach, the frame is taken where the hand is (Algorithm 2 then reports why it fails).
    ``X_WE``: where to hold the hand for the frame (default: ``grasping.present_pose``)."""
    t0 = time.perf_counter()
    present(world, X_EO_planned, X_WE=X_WE)
    move_ms = (time.perf_counter() - t0) * 1e3
    frame = world.render(noise="kinect", rng=rng, light=light)
    return Presented(frame, world.arm.end_effector_pose(), world.X_WO(block), finger_truth(world, frame), move_ms)


def score_in_hand(presented: Presented, model, X_EO_planned: np.ndarray,
                  hand: HandClassifier | np.ndarray | None, X_WC: np.ndarray,
                  classifier_mask: np.ndarray | None = None, params: InHandParams = InHandParams()) -> InHandRecord:
    """Algorithm 2 on a presented frame with ``hand`` (classifier, boolean mask or None), scored;
    ``classifier_mask`` (the undilated full-frame classifier mask) is what the IoU scores."""
    p = presented
    sym = model.symmetries
    res = localize_in_hand(p.frame, model, p.X_WE_fk, X_EO_planned, hand, X_WC=X_WC, params=params)
    before = pose_error(p.X_WE_fk @ X_EO_planned, p.X_WO_true, sym)
    if classifier_mask is None and isinstance(hand, HandClassifier):
        classifier_mask = hand.predict(p.frame.rgb)
    iou = None if classifier_mask is None else mask_scores(classifier_mask, p.finger_truth).iou
    if res.ok:
        X_EO_est = invert(p.X_WE_fk) @ res.X_WO
        after = pose_error(p.X_WE_fk @ X_EO_est, p.X_WO_true, sym)
    else:
        X_EO_est, after = np.array(X_EO_planned, dtype=float), None
    timings = {"present": round(p.move_ms, 1), **{k: round(v, 2) for k, v in res.timings_ms.items()}}
    refined = None if res.candidate is None else pose_error(res.candidate, p.X_WO_true, sym)
    return InHandRecord(X_EO_est, before, after, iou, res.likelihood, res.reason, p.frame, timings,
                        p.X_WE_fk, p.X_WO_true, res, refined)


def localize_grasped(world, block, X_EO_planned: np.ndarray, classifier: HandClassifier | None = None,
                     X_WC: np.ndarray | None = None, X_WE: np.ndarray | None = None) -> InHandRecord:
    """Move the grasped block before the sensor, render one noisy frame, run Algorithm 2 with the
    estimated calibration (``calibration.load_calibration``) unless ``X_WC`` is given, score it.
    ``classifier`` None loads the trained one of the world's hand (``load_hand_classifier``);
    ``X_WE`` is where the hand is held for the frame (see ``present_and_render``)."""
    from .calibration import load_calibration

    classifier = load_hand_classifier(world.hand_kind) if classifier is None else classifier
    X_WC = load_calibration() if X_WC is None else np.asarray(X_WC, dtype=float)
    presented = present_and_render(world, block, X_EO_planned, X_WE=X_WE)
    return score_in_hand(presented, block.model, X_EO_planned, classifier, X_WC)


#: The masks of the ablation: none, the trained classifier, the simulator's finger links (oracle).
MASKS = ("none", "classifier", "oracle")


@dataclass
class AblationTrial:
    """One seeded grasp under pose noise and Algorithm 2 on its frame with every mask of ``MASKS``
    (``records`` by mask name; empty when the grasp failed)."""

    hand_kind: str
    noise: object               # geometry.PlanarNoise
    grasp_outcome: str
    records: dict = field(default_factory=dict)
    grasp_ms: float = 0.0
    X_EO_planned: np.ndarray | None = None
    model: object = None


def ablation_trial(hand_kind: str, noise, scene_seed: int = 0, classifier: HandClassifier | None = None,
                   X_WC: np.ndarray | None = None, variants: dict | None = None) -> AblationTrial:
    """Grasp the first block of scene ``scene_seed`` at its true pose perturbed by ``noise`` (Eq. 1-2),
    present it, and run Algorithm 2 on the one frame with no mask, the classifier and the oracle;
    ``variants`` (name -> ``InHandParams``) adds classifier-mask runs with other settings."""
    from .calibration import load_calibration
    from .grasping import execute_grasp
    from .sim.robot_world import RobotWorld

    classifier = load_hand_classifier(hand_kind) if classifier is None else classifier
    X_WC = load_calibration() if X_WC is None else X_WC
    t0 = time.perf_counter()
    with RobotWorld(hand_kind, seed=scene_seed) as world:
        block = world.blocks[0]
        g = execute_grasp(world, block, noise.apply(world.X_WO(block)))
        trial = AblationTrial(hand_kind, noise, g.outcome, grasp_ms=(time.perf_counter() - t0) * 1e3,
                              X_EO_planned=g.X_EO_planned, model=block.model)
        if not g.grasped:
            return trial
        p = present_and_render(world, block, g.X_EO_planned)
    predicted = classifier.predict(p.frame.rgb)
    hands = {"none": None, "classifier": classifier, "oracle": p.finger_truth}
    for name in MASKS:
        trial.records[name] = score_in_hand(p, block.model, g.X_EO_planned, hands[name], X_WC, predicted)
    for name, params in (variants or {}).items():
        trial.records[name] = score_in_hand(p, block.model, g.X_EO_planned, classifier, X_WC, predicted, params)
    return trial


# --- Training the finger classifiers from the real hands ------------------------------------


#: Training views: wrist turns about E's z (rad), finger pressures (kPa, soft hand: open,
#: pre-shaped, closed; the gripper ignores it) and lights.
TRAIN_TURNS = (-0.5, 0.0, 0.5)
TRAIN_PRESSURES = (0.0, 8.0, 30.0)
TRAIN_LIGHTS = (LIGHT, LightParams(direction=(-0.5, 0.4, 0.8), ambient=0.45, diffuse=0.55))
#: Distances (m) from the sensor the hand is held at for training. At 0.45 m the palm is nearer
#: than the sensor's minimum range (no reading, no label); at 0.50 m its corners read 0.405 m
#: and would be labelled hand (black pixels: the classifier then takes shadows for fingers).
TRAIN_DISTANCES = {"soft": (0.45,), "hard": (0.45, 0.50)}   # the gripper's body has its fingers' colour

#: Held-out lights for the evaluation (never trained on): another direction, brighter, dimmer.
HELD_OUT_LIGHTS = {
    "side, bright": LightParams(direction=(0.2, 0.9, 0.5), ambient=0.40, diffuse=0.75),
    "front, dim": LightParams(direction=(-0.8, -0.2, 0.6), ambient=0.35, diffuse=0.35),
}
HELD_OUT_SEEDS = (101, 102, 103)


def block_exclusion(shape: tuple[int, int], K: np.ndarray, model, X_WO_belief: np.ndarray, X_WC: np.ndarray,
                    margin_px: int = BLOCK_EXCLUDE_PX) -> np.ndarray:
    """Pixels (image ``shape``, intrinsics K) the held block may cover: its model's vertices
    projected at the believed pose (FK x planned grasp), their convex hull grown by ``margin_px``."""
    import cv2

    uv = project(transform_points(X_WO_belief, model.vertices), X_WC, K)
    mask = np.zeros(shape, np.uint8)
    cv2.fillConvexPoly(mask, cv2.convexHull(np.round(uv).astype(np.int32)), 1)
    k = np.ones((2 * margin_px + 1,) * 2, np.uint8)
    return cv2.dilate(mask, k).astype(bool)


@dataclass
class TrainingView:
    """A training frame, its depth labels, the (scoring-only) finger truth and what was shown."""

    frame: Frame
    positive: np.ndarray
    negative: np.ndarray
    truth: np.ndarray
    what: str


def training_views(hand_kind: str, seed: int = 0, turns=TRAIN_TURNS, pressures=TRAIN_PRESSURES,
                   lights=TRAIN_LIGHTS, distances=None, with_block: bool = True) -> list[TrainingView]:
    """Frames of the empty hand held before the sensor (every wrist turn x finger pressure x light)
    and, if ``with_block``, of the hand closed around a grasped block (every turn x light), labelled
    from depth (``LABEL_NEAR`` hand, beyond ``LABEL_FAR_FROM`` background; the held block's
    projection left out), at every distance of ``distances`` (default ``TRAIN_DISTANCES[hand_kind]``).
    Four blocks of the four colours lie on the table behind."""
    from .calibration import load_calibration
    from .grasping import execute_grasp, grasp_poses
    from .sim.robot_world import RobotWorld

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
                exclude = block_exclusion((cam.intrinsics.height, cam.intrinsics.width), cam.K, world.model,
                                          X_WO_belief, X_WC)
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
                        shoot(f"closed on a block, turn {np.degrees(turn):+.0f} deg, {dist:.2f} m",
                              world.arm.end_effector_pose() @ result.X_EO_planned)
    return views


def train_hand_classifier(hand_kind: str, seed: int = 0, views: list[TrainingView] | None = None) -> HandClassifier:
    """Rebuild the finger classifier of ``hand_kind`` from depth-labelled views (``training_views``)."""
    views = training_views(hand_kind, seed) if views is None else views
    return HandClassifier.fit([v.frame.rgb for v in views], [v.positive for v in views],
                              [v.negative for v in views], seed=seed)


# --- Evaluation against the simulator's segmentation (scoring only) -------------------------


@dataclass
class MaskEvaluation:
    """Scores of the finger mask on one held-out frame, and what the frame showed."""

    seed: int
    turn_deg: float
    colour: str
    light: str
    scores: object            # hand_classifier.MaskScores
    frame: Frame | None = None


def recolour(world, block, colour: str) -> None:
    """Paint ``block`` in ``BLOCK_COLOURS[colour]`` (its look only: physics is unchanged)."""
    from .params import BLOCK_COLOURS

    world.client.changeVisualShape(block.body, -1, rgbaColor=list(BLOCK_COLOURS[colour]))


def evaluate_masks(hand_kind: str, classifier: HandClassifier | None = None, seeds=HELD_OUT_SEEDS,
                   turns_deg=(-20.0, 0.0, 20.0), colours=None, lights=None,
                   keep_frames: bool = False) -> list[MaskEvaluation]:
    """The classifier's finger mask against the simulator's finger links on held-out frames: new
    scene seeds, the hand holding a grasped block painted in every colour, wrist turns, held-out
    lights (``HELD_OUT_LIGHTS`` by default). Seeds whose grasp fails are skipped."""
    from .grasping import execute_grasp
    from .params import BLOCK_COLOURS
    from .sim.robot_world import RobotWorld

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
                        scores = mask_scores(classifier.predict(frame.rgb), finger_truth(world, frame))
                        out.append(MaskEvaluation(seed, turn, colour, name, scores, frame if keep_frames else None))
    return out


def summarize_masks(evals: list[MaskEvaluation]):
    """Median precision, recall and IoU over the evaluations (a ``MaskScores``)."""
    from .perception.hand_classifier import MaskScores

    arr = np.array([[e.scores.precision, e.scores.recall, e.scores.iou] for e in evals])
    return MaskScores(*(float(v) for v in np.median(arr, axis=0)))


# --- Pictures for notebooks 03 and 04 -------------------------------------------------------


def surface_normals(depth: np.ndarray, K: np.ndarray) -> np.ndarray:
    """(H, W, 3) unit surface normals (camera frame, towards the camera) from an organized depth
    image by central differences; NaN where a neighbour has no reading."""
    from .camera import deproject

    P = deproject(depth, K, organized=True).astype(np.float64)
    du = np.full_like(P, np.nan)
    dv = np.full_like(P, np.nan)
    du[:, 1:-1] = P[:, 2:] - P[:, :-2]
    dv[1:-1] = P[2:] - P[:-2]
    n = np.cross(dv, du)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    return n


def window(frame: Frame, X_WO: np.ndarray, X_WC: np.ndarray, half_px: int = 90) -> tuple[slice, slice]:
    """Image rows and columns within ``half_px`` of where the object's origin projects."""
    u, v = project(X_WO[:3, 3], X_WC, frame.K)[0]
    H, W = frame.shape
    u0, v0 = int(np.clip(u - half_px, 0, W - 1)), int(np.clip(v - half_px, 0, H - 1))
    return slice(v0, min(H, v0 + 2 * half_px)), slice(u0, min(W, u0 + 2 * half_px))


def plot_fig2(record: InHandRecord, model, X_WC: np.ndarray, classifier: HandClassifier, title: str = ""):
    """The paper's Fig. 2 for one in-hand localization: (a) RGB, (b) the finger mask (white),
    (c) depth without the hand and (d) surface normals, with the refined pose as a red wireframe
    (and FK x planned grasp in yellow), zoomed on the held block."""
    import matplotlib.pyplot as plt

    from .perception.figures import draw_wireframe

    f = record.frame
    mask = classifier.predict(f.rgb)
    erased = np.where(record.result.hand_mask, np.nan, f.depth)
    rows, cols = window(f, record.X_WO_true, X_WC)
    fig, ax = plt.subplots(1, 4, figsize=(15, 4))
    normals = surface_normals(erased, f.K)
    shown = [f.rgb, mask, erased, np.nan_to_num((1 - normals) / 2, nan=0.0)]
    names = ["(a) RGB", "(b) finger mask (naive Bayes on H, S)", "(c) depth without the hand",
             "(d) surface normals"]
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
            draw_wireframe(a, model, record.X_WE_fk @ record.X_EO_est, X_WC, f.K, color="red", lw=0.9)
        a.set_xlim(cols.start, cols.stop - 1)
        a.set_ylim(rows.stop - 1, rows.start)
        a.set_title(name, fontsize=9)
        a.axis("off")
    err = (f"after {record.error_after.mm:.2f} mm, {record.error_after.deg:.2f} deg" if record.ok
           else f"failed: {record.reason}")
    fig.suptitle(f"{title}: in-hand error before (FK x planned grasp) {record.error_before.mm:.1f} mm, "
                 f"{record.error_before.deg:.1f} deg; {err}; finger mask IoU {record.finger_mask_iou:.3f}",
                 fontsize=10)
    fig.tight_layout()
    return fig


def plot_training_views(views: list[TrainingView], n: int = 3):
    """Rows of (RGB, depth, labels from depth: hand white, background grey, unlabelled black)."""
    import matplotlib.pyplot as plt

    from .plots import depth_image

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
        row[2].set_title(f"labels: hand {LABEL_NEAR[0]:.2f}-{LABEL_NEAR[1]:.2f} m (white), "
                         f"background > {LABEL_FAR_FROM:.2f} m (grey)", fontsize=9)
        row[2].axis("off")
    fig.tight_layout()
    return fig


def plot_posterior(classifiers: dict, views_by_hand: dict | None = None):
    """P(hand | H, S) of each classifier over the (hue, saturation) grid, with the hue of the
    training's hand pixels marked (if views are given)."""
    import matplotlib.pyplot as plt

    from .perception.hand_classifier import hue_saturation

    fig, ax = plt.subplots(1, len(classifiers), figsize=(5.2 * len(classifiers), 4.2), squeeze=False)
    for a, (name, clf) in zip(ax[0], classifiers.items()):
        im = a.imshow(clf.posterior.T, origin="lower", extent=(0, 360, 0, 1), aspect="auto", cmap="magma",
                      vmin=0, vmax=1)
        if views_by_hand and name in views_by_hand:
            hs = [hue_saturation(v.frame.rgb) for v in views_by_hand[name]]
            h = np.concatenate([h[v.positive] for (h, _), v in zip(hs, views_by_hand[name])])
            s = np.concatenate([s[v.positive] for (_, s), v in zip(hs, views_by_hand[name])])
            keep = np.random.default_rng(0).choice(len(h), min(len(h), 1500), replace=False)
            a.scatter(h[keep].astype(float) * 360 / 256, s[keep].astype(float) / 255, s=2, c="cyan", alpha=0.4, label="hand pixels (depth labels)")
            a.legend(loc="upper right", fontsize=8)
        a.set(xlabel="hue [deg]", ylabel="saturation", title=f"{name}: P(hand | H, S), mixtures {clf.components}")
        fig.colorbar(im, ax=a, fraction=0.04)
    fig.tight_layout()
    return fig


def plot_mask_grid(evals: list[MaskEvaluation], classifier: HandClassifier, X_WC: np.ndarray | None = None,
                   cols: int = 4):
    """Held-out frames with the classifier's mask overlaid (white), their scores in the titles."""
    import matplotlib.pyplot as plt

    rows = int(np.ceil(len(evals) / cols))
    fig, ax = plt.subplots(rows, cols, figsize=(3.6 * cols, 3.0 * rows), squeeze=False)
    for a in ax.ravel():
        a.axis("off")
    for a, e in zip(ax.ravel(), evals):
        img = e.frame.rgb.copy()
        img[classifier.predict(img)] = 255
        a.imshow(img[150:400, 170:470])
        a.set_title(f"{e.colour}, {e.light}\nP {e.scores.precision:.3f} R {e.scores.recall:.3f} "
                    f"IoU {e.scores.iou:.3f}", fontsize=8)
    fig.tight_layout()
    return fig


def plot_ablation(trials_by_hand: dict):
    """In-hand error before against after Algorithm 2, per hand and mask (log axes, mm and deg)."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 2 * len(trials_by_hand), figsize=(5 * 2 * len(trials_by_hand), 4.2), squeeze=False)
    colours = {"none": "#999999", "classifier": "#3b75af", "oracle": "#e07b39"}
    for h, (hand, trials) in enumerate(trials_by_hand.items()):
        held = [t for t in trials if t.records]
        for k, unit in enumerate(("mm", "deg")):
            a = ax[0, 2 * h + k]
            for name in MASKS:
                pts = [(getattr(t.records[name].error_before, unit), getattr(t.records[name].error_after, unit))
                       for t in held if t.records[name].ok]
                if pts:
                    b, aft = np.array(pts).T
                    a.scatter(b, aft, s=18, c=colours[name], label=f"{name} ({len(pts)}/{len(held)} accepted)",
                              alpha=0.8, edgecolors="black", linewidths=0.3)
            lim = (0.05, 200)
            a.plot(lim, lim, "k--", lw=0.7)
            a.plot(lim, (lim[0] / 5, lim[1] / 5), "k:", lw=0.7, label="5x smaller")
            a.set(xscale="log", yscale="log", xlim=lim, ylim=(0.02, 200), xlabel=f"error before [{unit}]",
                  ylabel=f"error after [{unit}]", title=f"{hand} hand, {unit}")
            a.legend(fontsize=7)
            a.grid(alpha=0.3, which="both")
    fig.suptitle("In-hand pose error before (FK x planned grasp) and after Algorithm 2, by erasing mask")
    fig.tight_layout()
    return fig
