"""The in-hand localization stage on the simulated robot: choose how to present the grasped block
(``perception.view_planning``: the view that shows most of the believed block past the hand),
present it to the sensor, render one noisy frame, run Algorithm 2; when that view is not enough,
turn the last wrist joint to a second planned view and fuse both frames in one ICP. Every estimate
is scored against the simulator (scoring only).

The finger classifiers it uses are trained offline (``experiments.finger_classifier``) and stored
in ``data/classifiers/{soft,hard}.npz``; trials load them, nothing retrains at run time.
Poses are 4x4 in the world frame W unless named otherwise, metres and radians.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..calibration import load_calibration
from ..geometry import PoseError, invert, pose_error, rot_z, se3
from ..io import Frame
from ..params import ARM, ASSEMBLY, GRASP_SPREAD_LEVELS_MM, LIGHT, SENSOR, LightParams
from ..paths import repo_root
from ..perception.hand_classifier import HandClassifier, mask_scores
from ..perception.inhand import (
    GraspPrior,
    HandView,
    InHandParams,
    InHandResult,
    localize_in_hand_views,
)
from ..perception.view_planning import (
    ViewPlan,
    ViewPlanParams,
    ViewScene,
    belief_offsets,
    presentation_candidates,
)
from ..sim.arm import forward_kinematics
from ..sim.bodies import pose_from_pybullet
from ..sim.hands import hand_class, hand_parameters

#: Hand speed (m/s) of the move from the lift to the present pose, and the time (s) held still
#: there before the frame is taken (the fingers and the block come to rest).
PRESENT_SPEED = 0.30
PRESENT_SETTLE = 0.3


def classifier_path(hand_kind: str) -> Path:
    """``data/classifiers/{hand_kind}.npz`` of the checkout."""
    hand_class(hand_kind)
    return repo_root() / "data" / "classifiers" / f"{hand_kind}.npz"


#: Classifiers loaded in this process, by (file, modification time, size): a retrained file reloads.
_CLASSIFIERS: dict[tuple, HandClassifier] = {}


def load_hand_classifier(hand_kind: str) -> HandClassifier:
    """The trained finger classifier of hand ``hand_kind`` ("soft" | "hard"), loaded once per
    process and file version (the same object each time: do not change its ``threshold``)."""
    path = classifier_path(hand_kind)
    if not path.exists():
        return HandClassifier.load(path)  # raises the named error
    stat = path.stat()
    key = (str(path), stat.st_mtime_ns, stat.st_size)
    if key not in _CLASSIFIERS:
        _CLASSIFIERS[key] = HandClassifier.load(path)
    return _CLASSIFIERS[key]


def grasp_spread_at(hand_kind: str, belief_sigma_t_mm: float) -> tuple[np.ndarray, np.ndarray]:
    """RMS per axis of the planned brick frame of how far a grasp by hand ``hand_kind`` leaves the
    brick from the plan (translation mm, rotation deg), when the robot's belief of the brick's pose
    has pose noise ``belief_sigma_t_mm`` (sigma_r in deg alike). Linear in the noise through the
    hand's two measured spreads (``params.GRASP_SPREAD_LEVELS_MM``) and beyond them, never below
    the smaller of the two."""
    if not np.isfinite(belief_sigma_t_mm) or belief_sigma_t_mm < 0:
        raise ValueError(
            f"the belief's pose noise must be a non-negative number of mm, got {belief_sigma_t_mm}"
        )
    h = hand_parameters(hand_kind)
    lo, hi = GRASP_SPREAD_LEVELS_MM
    sigma = float(belief_sigma_t_mm)

    def at(precise, paper):
        a, b = np.asarray(precise, dtype=float), np.asarray(paper, dtype=float)
        if sigma <= lo:
            return a
        # At and beyond the paper's level, from b itself: that level gives its measured values exactly.
        if sigma >= hi:
            return np.maximum(b + (sigma - hi) / (hi - lo) * (b - a), np.minimum(a, b))
        return a + (sigma - lo) / (hi - lo) * (b - a)

    return (
        at(h.grasp_spread_precise_t_mm, h.grasp_spread_t_mm),
        at(h.grasp_spread_precise_r_deg, h.grasp_spread_r_deg),
    )


def in_hand_params(
    hand_kind: str, belief_sigma_t_mm: float = ASSEMBLY.noise_sigma_t_mm
) -> InHandParams:
    """Algorithm 2's settings on hand ``hand_kind``: the planned grasp is its prior, as far as the
    hand's measured grasp spread (of its default parameters: what the robot knows of its hand) at
    the pose noise of the robot's pre-grasp belief trusts it (``grasp_spread_at``; default the
    paper's noise, 20 mm)."""
    t, r = grasp_spread_at(hand_kind, belief_sigma_t_mm)
    return InHandParams(prior=GraspPrior(tuple(t), tuple(r)))


# --- Presenting the held block to the sensor ------------------------------------------------


def present_pose(X_EO: np.ndarray, X_WC: np.ndarray, distance: float | None = None) -> np.ndarray:
    """X_WE holding a grasped block (in-hand pose X_EO) ``distance`` m in front of the camera X_WC,
    on its optical axis: the hand points down, its closing direction (E's x) across the view, so
    the finger pairs flank the block left and right in the image (in-hand localization, Alg. 2)."""
    distance = ARM.present_distance if distance is None else distance
    optical = X_WC[:3, 2]
    p_WO = X_WC[:3, 3] + distance * optical
    x = np.cross(optical, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    z = np.array([0.0, 0.0, -1.0])
    R_WE = np.column_stack([x, np.cross(z, x), z])
    X_WE = se3(R_WE)
    X_WE[:3, 3] = p_WO - R_WE @ X_EO[:3, 3]
    return X_WE


def present(
    world,
    X_EO: np.ndarray,
    wrist_turn: float = 0.0,
    distance: float | None = None,
    X_WE: np.ndarray | None = None,
    q: np.ndarray | None = None,
) -> np.ndarray | None:
    """Move the hand (holding whatever it holds) to the present pose for in-hand pose X_EO, turned
    by ``wrist_turn`` rad about E's z, or to ``X_WE`` when given, or to the measured joint angles
    ``q`` when given (no IK), with the physics running; returns the commanded X_WE (by the robot's
    kinematics), or None (and the arm stays) when no IK solution reaches it. Of the two present
    poses that differ by a half turn of the hand, the one nearest the arm's joints is used."""
    arm = world.arm
    q0 = arm.measured_q()
    if q is not None:
        q = np.asarray(q, dtype=float)
        best = (forward_kinematics(q, arm.tool_length, arm.params), q)
    else:
        turns = (0.0, np.pi) if X_WE is None else (0.0,)
        if X_WE is None:
            X_WE = present_pose(X_EO, world.camera.X_WC, distance) @ se3(rot_z(wrist_turn))
        best = None
        for a in turns:
            qa = arm.ik(X_WE @ se3(rot_z(a)), q0)
            if qa is not None and (
                best is None or np.abs(qa - q0).sum() < np.abs(best[1] - q0).sum()
            ):
                best = (X_WE @ se3(rot_z(a)), qa)
    if best is None:
        return None
    path = [q0 + s * (best[1] - q0) for s in np.linspace(0.0, 1.0, 21)]
    world.follow(path, arm.path_times(path, PRESENT_SPEED))
    world.wait(PRESENT_SETTLE)
    return best[0]


# --- Planning the view ---------------------------------------------------------------------

#: pybullet's geometry types of collision shapes (``getCollisionShapeData``).
_SPHERE, _BOX, _CYLINDER, _CAPSULE = 2, 3, 4, 7
#: Spacing (m) of the hand's surface samples: finer than a z-buffer pixel at the present distance
#: (0.45 m / 131 px per rad: 3.4 mm at quarter resolution).
HAND_SAMPLE_SPACING = 0.003
#: The hand's samples reach this far (m) back from E along its axis: the wrist's link beyond it
#: is farther from the held block than the block's size, and rarely between it and the sensor.
HAND_SAMPLE_REACH = 0.20


def _grid(lo: float, hi: float, spacing: float) -> np.ndarray:
    n = max(2, int(np.ceil((hi - lo) / spacing)) + 1)
    return np.linspace(lo, hi, n)


def _box_surface(size, spacing: float) -> np.ndarray:
    """Points (N, 3) on the faces of a box of full extents ``size`` centred at the origin."""
    half = np.asarray(size, dtype=float) / 2
    out = []
    for axis in range(3):
        a, b = [k for k in range(3) if k != axis]
        u, v = np.meshgrid(_grid(-half[a], half[a], spacing), _grid(-half[b], half[b], spacing))
        for sign in (-1.0, 1.0):
            P = np.zeros((u.size, 3))
            P[:, a], P[:, b], P[:, axis] = u.ravel(), v.ravel(), sign * half[axis]
            out.append(P)
    return np.concatenate(out)


def _round_surface(length: float, radius: float, spacing: float, caps: str) -> np.ndarray:
    """Points on a cylinder (``caps`` "flat") or capsule ("round") along z, centred at the origin."""
    n_around = max(8, int(np.ceil(2 * np.pi * radius / spacing)))
    phi = np.linspace(0.0, 2 * np.pi, n_around, endpoint=False)
    z = _grid(-length / 2, length / 2, spacing) if length > 0 else np.zeros(1)
    P, Z = np.meshgrid(phi, z)
    side = np.c_[radius * np.cos(P.ravel()), radius * np.sin(P.ravel()), Z.ravel()]
    if caps == "round":
        theta = _grid(0.0, np.pi / 2, spacing / max(radius, 1e-6))
        T, P = np.meshgrid(theta, phi)
        cap = np.c_[
            radius * np.sin(T.ravel()) * np.cos(P.ravel()),
            radius * np.sin(T.ravel()) * np.sin(P.ravel()),
            radius * np.cos(T.ravel()),
        ]
        ends = [cap + [0, 0, length / 2], cap * [1, 1, -1] - [0, 0, length / 2]]
    else:
        r = _grid(0.0, radius, spacing)
        R, P = np.meshgrid(r, phi)
        disc = np.c_[R.ravel() * np.cos(P.ravel()), R.ravel() * np.sin(P.ravel()), np.zeros(R.size)]
        ends = [disc + [0, 0, length / 2], disc - [0, 0, length / 2]]
    return np.concatenate([side, *ends])


def _shape_points(geometry: int, dims, spacing: float) -> np.ndarray | None:
    """Surface points of one collision shape in its own frame, or None for a type left out."""
    if geometry == _BOX:
        return _box_surface(dims, spacing)
    if geometry == _SPHERE:
        return _round_surface(0.0, dims[0], spacing, "round")
    if geometry in (_CYLINDER, _CAPSULE):
        return _round_surface(
            dims[0], dims[1], spacing, "round" if geometry == _CAPSULE else "flat"
        )
    return None


def hand_points_E(
    world,
    spacing: float = HAND_SAMPLE_SPACING,
    wrist_links: int = 2,
    reach: float = HAND_SAMPLE_REACH,
) -> np.ndarray:
    """(M, 3) points on the collision shapes of the hand (fingers, palm and post or the gripper's
    body) and of the arm's last ``wrist_links`` links, in the tool frame E, as the hand is shaped
    now (the robot's model of its own hand, closed on what it holds; the held object is not in it),
    ``spacing`` m apart, within ``reach`` m of E along its axis."""
    arm, c = world.arm, world.client
    links = list(arm.hand.links) + [arm.flange_link] + list(arm.joints[-wrist_links:])
    X_EW = invert(arm.true_tool_pose())
    out = []
    for link in links:
        state = c.getLinkState(arm.body, link, computeForwardKinematics=True)
        X_WL = pose_from_pybullet(state[0], state[1])  # the link's inertial frame
        for shape in c.getCollisionShapeData(arm.body, link):
            P = _shape_points(shape[2], shape[3], spacing)
            if P is None:
                continue
            X_ES = X_EW @ X_WL @ pose_from_pybullet(shape[5], shape[6])
            out.append(P @ X_ES[:3, :3].T + X_ES[:3, 3])
    P = np.concatenate(out) if out else np.zeros((0, 3))
    return P[P[:, 2] > -reach]


#: Object surface samples by model (the same object each call).
_OBJECT_POINTS: dict[int, tuple[object, tuple[np.ndarray, np.ndarray]]] = {}


def object_points(model, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(n, 3) surface samples of ``model`` in its frame (seeded) and their outward normals (n, 3),
    computed once per model."""
    key = id(model)
    if (
        key not in _OBJECT_POINTS
        or _OBJECT_POINTS[key][0] is not model
        or len(_OBJECT_POINTS[key][1][0]) != n
    ):
        _OBJECT_POINTS[key] = (model, model.sample_surface(n, seed=0))
    return _OBJECT_POINTS[key][1]


@dataclass
class ViewBelief:
    """What the robot plans a view from: the held ``model``, the planned grasp X_EO, the estimated
    camera pose X_WC and the grasp's spread ((mm, deg) per axis of O, ``grasp_spread_at``)."""

    model: object
    X_EO: np.ndarray
    X_WC: np.ndarray
    spread: tuple[np.ndarray, np.ndarray]
    params: ViewPlanParams = ViewPlanParams()

    def scene(self, world, offsets: np.ndarray | None = None) -> ViewScene:
        """The planner's scene in ``world`` (its camera, the hand as shaped now), the belief's
        offsets drawn from the spread unless ``offsets`` are given."""
        p, cam = self.params, world.camera
        if offsets is None:
            offsets = belief_offsets(*self.spread, p.belief_samples, p.belief_seed)
        points, normals = object_points(self.model, p.object_points)
        return ViewScene(
            self.X_EO,
            points,
            hand_points_E(world),
            self.X_WC,
            cam.K,
            (cam.intrinsics.height, cam.intrinsics.width),
            offsets,
            (SENSOR.min_range, SENSOR.max_range),
            p,
            normals,
        )

    def plan(self, world, candidates: np.ndarray) -> ViewPlan:
        """The candidates scored (``ViewScene.scores``; by ``params.score``), nothing chosen yet."""
        stability = self.params.score == "stability"
        pixels, stable = self.scene(world).scores(candidates, stability)
        return ViewPlan(candidates, pixels, stable if stability else None)


def candidate_images(world, belief: ViewBelief, X_WE: np.ndarray) -> list:
    """For pictures: per hand pose of ``X_WE`` (C, 4, 4), the planner's coarse images of the block
    at the planned grasp (its usable pixels, the hand's pixels in front of it; booleans)."""
    scene = belief.scene(world, np.eye(4)[None])
    return [tuple(m[0] for m in scene.masks(X)) for X in X_WE]


def plan_presentation(world, belief: ViewBelief, distance: float | None = None) -> ViewPlan:
    """The first view: every candidate presentation (``view_planning.presentation_candidates``
    before the estimated camera, the block ``distance`` m away, default
    ``ArmParams.present_distance``) scored by the usable pixels of the believed block, and the
    best the arm reaches (of the ``params.reach_checks`` best; ``chosen`` None when it reaches
    none of them)."""
    t0 = time.perf_counter()
    p = belief.params
    distance = ARM.present_distance if distance is None else distance
    candidates = presentation_candidates(
        belief.X_EO, belief.X_WC, distance, p.turns_deg, p.tilts_deg
    )
    plan = belief.plan(world, candidates)
    q0 = world.arm.measured_q()
    plan.reachable = [None] * len(candidates)
    for i in plan.order[: p.reach_checks]:
        plan.reachable[i] = world.arm.ik(candidates[i], q0) is not None
        if plan.reachable[i]:
            plan.chosen = int(i)
            break
    plan.time_ms = (time.perf_counter() - t0) * 1e3
    return plan


def plan_second_view(world, belief: ViewBelief) -> tuple[ViewPlan, np.ndarray | None]:
    """The second view: the present joints with the last wrist joint turned by each of
    ``params.second_turns_deg`` (within its limits), scored as the first view's candidates; the
    plan and the chosen measured joint angles (None when no turn is within the limits)."""
    t0 = time.perf_counter()
    arm = world.arm
    q1 = arm.measured_q()
    qs = []
    for turn in belief.params.second_turns_deg:
        q = q1.copy()
        q[-1] += np.radians(turn)
        qs.append(q)
    candidates = np.stack([forward_kinematics(q, arm.tool_length, arm.params) for q in qs])
    plan = belief.plan(world, candidates)
    lo, hi = arm.params.lower[-1], arm.params.upper[-1]
    plan.reachable = [bool(lo <= q[-1] <= hi) for q in qs]
    chosen = next((int(i) for i in plan.order if plan.reachable[i]), None)
    plan.chosen = chosen
    plan.time_ms = (time.perf_counter() - t0) * 1e3
    return plan, None if chosen is None else qs[chosen]


def finger_truth(world, frame: Frame) -> np.ndarray:
    """The simulator's pixels of the hand (fingers, palm and post or the gripper's body; scoring
    only: perception never reads the segmentation)."""
    return (frame.seg_body == world.arm.body) & np.isin(frame.seg_link, world.arm.hand.links)


# --- The stage of the trial ------------------------------------------------------------------


@dataclass
class InHandRecord:
    """One in-hand localization on the robot, scored against the simulator (the errors and
    ``X_EO_true`` are scoring only: the robot never sees them)."""

    #: Refined object-in-hand estimate inv(X_WE_fk) @ X_WO_refined (the planned X_EO if it failed).
    X_EO_est: np.ndarray
    #: X_WE_fk @ X_EO_planned against the simulator's X_WO.
    error_before: PoseError
    #: X_WE_fk @ X_EO_est against the simulator's X_WO; None if localization failed.
    error_after: PoseError | None
    #: The classifier's mask against the simulator's finger links.
    finger_mask_iou: float | None
    likelihood: float
    #: Why localization failed, else None.
    reason: str | None
    #: The sensor frame the estimate is as of (the last taken; for figure strips).
    frame: Frame
    timings_ms: dict = field(default_factory=dict)
    #: Forward kinematics of the measured joints at the frame.
    X_WE_fk: np.ndarray | None = None
    #: The simulator's pose of the block at the frame.
    X_WO_true: np.ndarray | None = None
    result: InHandResult | None = None
    #: ICP's pose against truth even when its likelihood was too low.
    error_refined: PoseError | None = None
    #: The block's true pose in the true tool frame at the frame (the start of ``carry_drift``).
    X_EO_true: np.ndarray | None = None
    #: The planned grasp Algorithm 2 started from (its prior, with ``in_hand_params``).
    X_EO_planned: np.ndarray | None = None
    #: The estimated camera pose it used.
    X_WC: np.ndarray | None = None
    #: The kinematics' error covariance its prior was widened by.
    fk_covariance: np.ndarray | None = None
    #: The first view's plan (None: the fixed present pose, or a given one) and the second's
    #: (None: no second view was taken).
    plan: ViewPlan | None = None
    second_plan: ViewPlan | None = None
    #: Every frame localized, the first one (``frame``) first.
    frames: list = field(default_factory=list)
    #: The single-view record of the first frame when a second view was fused (else None).
    first_view: InHandRecord | None = None

    @property
    def ok(self) -> bool:
        return self.reason is None

    @property
    def views(self) -> int:
        """How many frames the stage took (the estimate used the last one, or all of them)."""
        return max(1, len(self.frames))


@dataclass
class Presented:
    """The frame taken at the present pose, what the robot believes then, and the truth."""

    frame: Frame
    X_WE_fk: np.ndarray
    X_WO_true: np.ndarray
    finger_truth: np.ndarray
    move_ms: float
    X_EO_true: np.ndarray | None = None  # the block in the true tool frame (scoring only)
    hand_kind: str | None = None  # the hand holding it ("soft" | "hard")
    #: The forward kinematics' error covariance at the block (``Arm.fk_covariance``; the robot's).
    fk_covariance: np.ndarray | None = None


def present_and_render(
    world,
    block,
    X_EO_planned: np.ndarray,
    light: LightParams = LIGHT,
    rng: np.random.Generator | None = None,
    X_WE: np.ndarray | None = None,
    q: np.ndarray | None = None,
) -> Presented:
    """Move the grasped ``block`` before the sensor (the physics runs: it may shift in the hand) and
    render one noisy frame (noise from ``rng``, default the world's generator). Should the present
    pose be out of reach, the frame is taken where the hand is (Algorithm 2 then reports why it fails).
    ``X_WE``: where to hold the hand for the frame (default: ``grasping.present_pose``); ``q``: the
    measured joint angles to hold instead (a wrist turn from the last view)."""
    t0 = time.perf_counter()
    present(world, X_EO_planned, X_WE=X_WE, q=q)
    move_ms = (time.perf_counter() - t0) * 1e3
    frame = world.render(noise="kinect", rng=rng, light=light)
    X_WO_true = world.X_WO(block)
    X_EO_true = invert(world.arm.true_tool_pose()) @ X_WO_true
    X_WE_fk = world.arm.end_effector_pose()
    return Presented(
        frame,
        X_WE_fk,
        X_WO_true,
        finger_truth(world, frame),
        move_ms,
        X_EO_true,
        world.hand_kind,
        world.arm.fk_covariance((X_WE_fk @ X_EO_planned)[:3, 3]),
    )


def score_in_hand(
    presented: Presented | list[Presented],
    model,
    X_EO_planned: np.ndarray,
    hand: HandClassifier | np.ndarray | list | None,
    X_WC: np.ndarray,
    classifier_mask: np.ndarray | None = None,
    params: InHandParams | None = None,
) -> InHandRecord:
    """Algorithm 2 on a presented frame (or on several, fused: ``perception.inhand.
    localize_in_hand_views``) with ``hand`` (classifier, boolean mask or None; a list of them, one
    per frame, for several), scored; ``classifier_mask`` (the undilated full-frame classifier mask
    of the first frame) is what the IoU scores. ``params`` None: the presenting hand's
    (``in_hand_params``; without a known hand, no prior). The error before and the IoU are the
    first frame's; the estimate, the error after and the record's ``frame``, ``X_WE_fk`` and
    ``X_WO_true`` are as of the last frame (where the robot goes on from)."""
    views = list(presented) if isinstance(presented, (list, tuple)) else [presented]
    hands = list(hand) if isinstance(hand, list) else [hand] * len(views)
    if isinstance(hand, np.ndarray) and len(views) > 1:
        raise ValueError("several frames need one hand mask each: pass a list")
    p, last = views[0], views[-1]
    if params is None:
        params = InHandParams() if p.hand_kind is None else in_hand_params(p.hand_kind)
    sym = model.symmetries
    # The last frame is the reference: the estimate is the brick's pose in the hand as of it.
    res = localize_in_hand_views(
        [HandView(v.frame, v.X_WE_fk, X_WC) for v in reversed(views)],
        model,
        X_EO_planned,
        hands[::-1],
        params,
        last.fk_covariance,
    )
    before = pose_error(p.X_WE_fk @ X_EO_planned, p.X_WO_true, sym)
    if classifier_mask is None and isinstance(hands[0], HandClassifier):
        classifier_mask = hands[0].predict(p.frame.rgb)
    iou = None if classifier_mask is None else mask_scores(classifier_mask, p.finger_truth).iou
    if res.ok:
        X_EO_est = invert(last.X_WE_fk) @ res.X_WO
        after = pose_error(last.X_WE_fk @ X_EO_est, last.X_WO_true, sym)
    else:
        X_EO_est, after = np.array(X_EO_planned, dtype=float), None
    timings = {
        "present": round(sum(v.move_ms for v in views), 1),
        **{k: round(v, 2) for k, v in res.timings_ms.items()},
    }
    refined = None if res.candidate is None else pose_error(res.candidate, last.X_WO_true, sym)
    return InHandRecord(
        X_EO_est,
        before,
        after,
        iou,
        res.likelihood,
        res.reason,
        last.frame,
        timings,
        last.X_WE_fk,
        last.X_WO_true,
        res,
        refined,
        last.X_EO_true,
        np.array(X_EO_planned, dtype=float),
        np.asarray(X_WC, dtype=float),
        last.fk_covariance,
        frames=[v.frame for v in views],
    )


#: How the in-hand stage takes its frames: the paper's one fixed presentation, the planned one, or
#: the planned one and, when it is not enough, a second view through the last wrist joint, fused.
VIEW_MODES = ("fixed", "planned", "fused")


def localize_grasped(
    world,
    block,
    X_EO_planned: np.ndarray,
    classifier: HandClassifier | None = None,
    X_WC: np.ndarray | None = None,
    X_WE: np.ndarray | None = None,
    params: InHandParams | None = None,
    views: str = "fused",
    belief_sigma_t_mm: float = ASSEMBLY.noise_sigma_t_mm,
    plan_params: ViewPlanParams = ViewPlanParams(),
) -> InHandRecord:
    """The in-hand stage: present the grasped block before the sensor, render one noisy frame, run
    Algorithm 2 with the estimated calibration (``calibration.load_calibration``) unless ``X_WC``
    is given, score it. ``views`` (``VIEW_MODES``): "fixed" holds the block at the paper's present
    pose (``present_pose``), "planned" where ``plan_presentation`` shows most of it past the hand,
    and "fused" adds, when Algorithm 2 gives up on the first frame, a second frame with the last
    wrist joint turned (``plan_second_view``) and localizes on both at once and on the second
    alone (the turn may shift the brick in the hand), keeping the accepted estimate of higher
    likelihood (``views`` of the record: 2 when both frames were fused, 1 otherwise; ``frames``
    holds every frame taken). The plan's belief is
    the planned grasp spread as the hand's grasps spread at the belief's pose noise
    ``belief_sigma_t_mm`` (``grasp_spread_at``). ``classifier`` None loads the trained one of the
    world's hand (``load_hand_classifier``); ``X_WE`` is where the hand is held for the first frame
    (no planning; see ``present_and_render``); ``params`` Algorithm 2's settings (default
    ``in_hand_params`` of the hand at ``belief_sigma_t_mm``). The record's timings add "plan"
    (both plans, ms) and "perception" (Algorithm 2 on every run, ms)."""
    if views not in VIEW_MODES:
        raise ValueError(f"views must be one of {', '.join(VIEW_MODES)}, got {views!r}")
    classifier = load_hand_classifier(world.hand_kind) if classifier is None else classifier
    X_WC = load_calibration() if X_WC is None else np.asarray(X_WC, dtype=float)
    if params is None:
        params = in_hand_params(world.hand_kind, belief_sigma_t_mm)
    belief = ViewBelief(
        block.model,
        X_EO_planned,
        X_WC,
        grasp_spread_at(world.hand_kind, belief_sigma_t_mm),
        plan_params,
    )
    plan = None
    if X_WE is None and views != "fixed":
        plan = plan_presentation(world, belief)
        X_WE = None if plan.chosen is None else plan.X_WE[plan.chosen]
    first = present_and_render(world, block, X_EO_planned, X_WE=X_WE)
    record = score_in_hand(first, block.model, X_EO_planned, classifier, X_WC, params=params)
    record.plan = plan
    plan_ms = 0.0 if plan is None else plan.time_ms
    perception = record.result.timings_ms.get("total", 0.0)
    record.timings_ms["plan"] = round(plan_ms, 2)
    record.timings_ms["perception"] = round(perception, 2)
    if not record.ok and views == "fused":
        second_plan, q = plan_second_view(world, belief)
        plan_ms += second_plan.time_ms
        if q is not None:
            # The wrist turn may have shifted the brick in the hand: the second frame alone, and
            # both fused, each as of the second frame; the accepted one of higher likelihood wins.
            second = present_and_render(world, block, X_EO_planned, q=q)
            tries = [
                score_in_hand(views, block.model, X_EO_planned, classifier, X_WC, params=params)
                for views in ([first, second], [second])
            ]
            for t in tries:
                perception += t.result.timings_ms.get("total", 0.0)
            fused = max(tries, key=lambda t: (t.ok, t.likelihood, len(t.frames)))
            fused.error_before = record.error_before
            fused.finger_mask_iou = record.finger_mask_iou
            fused.frames = [first.frame, second.frame]
            fused.plan, fused.second_plan, fused.first_view = plan, second_plan, record
            fused.timings_ms["present"] = round(second.move_ms + first.move_ms, 1)
            fused.timings_ms["plan"] = round(plan_ms, 2)
            fused.timings_ms["perception"] = round(perception, 2)
            record = fused
    return record
