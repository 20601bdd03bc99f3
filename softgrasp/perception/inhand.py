"""Algorithm 2: post-grasp (in-hand) object localization.

Detect the hand region in the RGB image, dilate it, erase it from the depth image, take the
initial object pose from forward kinematics and the planned grasp (X_WO = X_WE @ X_EO),
and refine it with the pre-grasp ICP on the remaining depth near the object. Poses are in
the world frame W (the camera's pose X_WC comes from the estimated calibration), metres.

Beyond the paper, the refinement can weigh the planned grasp as a prior (``GraspPrior``): the hand
that holds the object constrains its pose, the view of a held object (mostly hidden by the hand)
constrains some directions poorly, and a maximum a posteriori ICP lets each source settle what it
knows best.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from functools import lru_cache

import cv2
import numpy as np
from scipy.spatial.transform import Rotation

from ..camera import deproject
from ..geometry import invert, rot_z, se3, transform_points
from ..io import Frame
from .hand_classifier import HandClassifier
from .icp import (
    FIXED_KERNELS,
    DepthView,
    IcpParams,
    LikelihoodParams,
    likelihood,
    prepare,
    subsample,
)


@dataclass(frozen=True)
class GraspPrior:
    """How far the held object's true pose may be from the planned grasp: scales per axis of the
    planned object frame O, translation in mm along (x, y, z) and rotation in degrees about (x, y, z).
    A hand's values are the RMS offsets measured on the robot at its in-hand frame (``params``:
    ``grasp_spread_*``; ``experiments.inhand_prior.in_hand_spread``).

    The prior is a Cauchy (Lorentzian) density per axis, not a Gaussian: a grasp leaves the object
    near the plan in most draws but far off in a few (a brick turned 10 deg in the jaws by a corner
    grasp), so the prior pulls hard near the plan and lets clear evidence in the view win far
    from it."""

    sigma_t_mm: tuple[float, float, float]
    sigma_r_deg: tuple[float, float, float]

    def __post_init__(self):
        for name in ("sigma_t_mm", "sigma_r_deg"):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape != (3,) or not np.all(np.isfinite(v)) or np.any(v <= 0):
                raise ValueError(f"GraspPrior.{name} must be three positive numbers, got {v}")

    def scales(self, R_WO: np.ndarray, extra_covariance: np.ndarray | None = None) -> np.ndarray:
        """(6,) scales [rotation (rad) about, translation (m) along O's x, y, z] for a plan of
        orientation R_WO. ``extra_covariance`` (6, 6, world frame, [rotation, translation]) is an
        independent error of the plan, the forward kinematics' (``sim.arm.fk_covariance``): its
        variance along each of O's axes adds to the square of that axis's scale."""
        s2 = np.r_[np.radians(self.sigma_r_deg), np.asarray(self.sigma_t_mm, dtype=float) * 1e-3]
        s2 = s2**2
        if extra_covariance is not None:
            G = _blocks(R_WO)
            s2 = s2 + np.diag(G.T @ np.asarray(extra_covariance, dtype=float) @ G)
        return np.sqrt(s2)


def _blocks(R: np.ndarray) -> np.ndarray:
    """(6, 6) block diagonal of R twice: maps [rotation, translation] from a frame to the world."""
    G = np.zeros((6, 6))
    G[:3, :3] = G[3:, 3:] = R
    return G


def prior_information(e_W: np.ndarray, X0: np.ndarray, scales: np.ndarray, residual_scale: float):
    """(K, 6, 6) world-frame information of the Cauchy prior at deviations e_W (K, 6) [rotation
    vector, translation] from the plan X0, per-axis ``scales`` in X0's frame (``GraspPrior.scales``):
    the iteratively reweighted least squares weight 1 / (1 + (e / s)^2) / s^2 per axis, times
    residual_scale^2 (m^2), the spread an ICP cost of squared point residuals in metres assumes."""
    G = _blocks(X0[:3, :3])
    e_O = e_W @ G  # the deviations along X0's axes
    w = residual_scale**2 / (scales**2 * (1.0 + (e_O / scales) ** 2))
    return np.einsum("ij,kj,lj->kil", G, w, G)


@dataclass(frozen=True)
class InHandParams:
    """Settings of Algorithm 2."""

    dilate_px: int = 3  # grow the hand mask by this many pixels (its boundary pixels mix colours)
    roi_margin: float = (
        0.035  # m: keep depth within the object's bounding sphere plus this, at the initial pose
    )
    min_points: int = 40  # fewer readings than this left near the object: no estimate
    min_likelihood: float = (
        0.5  # a refined pose below this likelihood is a failure (Algorithm 1's tau_l)
    )
    # ICP starts: slid along the object's x, tilted (about its x or y, degrees), turned about its z.
    # The slides reach two stud pitches either way: under the paper's noise a soft grasp leaves
    # the brick 20 mm (RMS) along its length from the plan, up to 40 mm.
    start_slides_mm: tuple[float, ...] = (-32.0, -16.0, 0.0, 16.0, 32.0)
    start_tilts_deg: tuple[tuple[str, float], ...] = (
        ("x", 0.0),
        ("x", -30.0),
        ("x", 30.0),
        ("y", -30.0),
        ("y", 30.0),
    )
    start_yaws_deg: tuple[float, ...] = (-20.0, 0.0, 20.0)
    polish_top: int = 1  # best hypotheses polished on ``max_points`` points
    max_points: int = 2000  # points of the polish and of the final likelihood
    rank_points: int = 600  # points of the likelihood that ranks the hypotheses before the polish
    icp: IcpParams = IcpParams(prune_after=3)
    # The fixed kernels it was tuned with: the hand's close, mostly occluded view of the object is
    # a different regime from the table's. The hand hides most of the held object, so the coverage
    # divides by no less than 5 % of the camera-facing samples, not the table's 25 %. Measured on
    # held-out frames of the soft hand in front of the sensor (``bench_inhand_prior.py --trials
    # 50``, complete / noise scenario, 0.10.0), the true pose then scores at least 0.5 in 100 / 97 %
    # of the frames (at 25 %: 100 / 86 %), while a pose slid 5 mm along the brick still fails in
    # 100 / 96 %. (In the insertion posture, ``AssemblyParams.inspect_at = "above"``, up to 0.9.0:
    # 94 / 85 % at 5 %, 61 / 61 % at 25 %.)
    likelihood: LikelihoodParams = replace(FIXED_KERNELS, min_known=0.05)
    # The planned grasp as a prior of the refinement (maximum a posteriori ICP), None: the data alone,
    # as the paper's Algorithm 2. Its weight is in units of the ICP's Cauchy scale squared, the
    # residual spread the data term assumes.
    prior: GraspPrior | None = None


@dataclass
class InHandResult:
    """The refined pose X_WO (None when the localization failed), its likelihood (0 on failure),
    the reason of a failure, the erasing mask used (dilated; computed in the object's image window
    only, False elsewhere), the number of depth readings used, the stage timings in ms, the ICP's
    pose even when its likelihood was too low (``candidate``, for ablations; None if ICP never ran)
    and the readings themselves, world frame (``points_W``; None if ICP never ran)."""

    X_WO: np.ndarray | None
    likelihood: float
    reason: str | None = None
    hand_mask: np.ndarray | None = None
    n_points: int = 0
    timings_ms: dict = field(default_factory=dict)
    candidate: np.ndarray | None = None
    points_W: np.ndarray | None = None

    @property
    def ok(self) -> bool:
        return self.X_WO is not None


def hand_region(
    rgb: np.ndarray, hand: HandClassifier | np.ndarray | None, dilate_px: int
) -> np.ndarray:
    """DetectHandRegion on an image (or a window of it): the classifier's mask (or a given boolean
    mask, or none), dilated by ``dilate_px``."""
    if hand is None:
        mask = np.zeros(rgb.shape[:2], dtype=bool)
    elif isinstance(hand, np.ndarray):
        if hand.shape != rgb.shape[:2]:
            raise ValueError(
                f"hand mask of shape {hand.shape} does not match the image {rgb.shape[:2]}"
            )
        mask = hand.astype(bool)
    else:
        mask = hand.predict(rgb)
    if dilate_px > 0 and mask.any():
        k = np.ones((2 * dilate_px + 1,) * 2, np.uint8)
        mask = cv2.dilate(mask.astype(np.uint8), k).astype(bool)
    return mask


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b over the last axis (numpy's cross is slow on small batches)."""
    ax, ay, az = a[..., 0], a[..., 1], a[..., 2]
    bx, by, bz = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx], -1)


def batched_icp(
    points_R: np.ndarray,
    surface,
    X_RO: np.ndarray,
    schedule: tuple[float, ...],
    cauchy: float = 0.003,
    prune_after: int | None = None,
    keep: int = 3,
    prior: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """6-DoF point-to-plane ICP of K poses X_RO (K, 4, 4) at once on points (N, 3) in R, through the
    surface grid's tangent planes (as ``icp.table_icp``, without the table): (K', 4, 4) converged poses
    and their inlier scores (sum of the ICP weights of the last iteration). After ``prune_after``
    iterations only the ``keep`` best-scoring poses go on (K' <= keep).

    ``prior`` (X_RO0, per-axis scales (6,) in X_RO0's frame, as ``GraspPrior.scales``) adds the
    Cauchy prior's cost of the pose's deviation from X_RO0 (``prior_information``, in the units of
    ``cauchy``): the maximum a posteriori pose."""
    X = np.array(X_RO, dtype=float, copy=True)
    P = np.asarray(points_R, dtype=float)[None]  # (1, N, 3)
    planes = surface.planes
    score = np.zeros(len(X))
    for it, d_max in enumerate(schedule):
        if prune_after is not None and it == prune_after and len(X) > keep:
            top = np.argsort(-score)[:keep]
            X, score = X[top], score[top]
        R, t = X[:, :3, :3], X[:, :3, 3]
        a = P - t[:, None]  # (K, N, 3) lever arms about O's origin, in R
        q = a @ R  # the points in O
        pl = planes[surface.cell(q)]
        n = pl[..., :3]
        r = (q * n).sum(-1) - pl[..., 3]
        w = (pl[..., 4] < d_max) / (1.0 + (r / cauchy) ** 2)
        n_R = n @ R.transpose(0, 2, 1)
        J = np.concatenate([_cross(a, n_R), n_R], -1)  # (K, N, 6): rotation, translation
        Jw = J * w[..., None]
        A = Jw.transpose(0, 2, 1) @ J + (1e-9 * (w.sum(1) + 1))[:, None, None] * np.eye(6)
        b = (Jw.transpose(0, 2, 1) @ r[..., None])[..., 0]
        if prior is not None:
            X0, scales = prior
            e = np.concatenate(
                [Rotation.from_matrix(R @ X0[:3, :3].T).as_rotvec(), t - X0[:3, 3]], -1
            )
            info = prior_information(e, X0, scales, cauchy)
            A = A + info
            b = b - (info @ e[..., None])[..., 0]
        delta = np.linalg.solve(A, b[..., None])[..., 0]
        dR = Rotation.from_rotvec(delta[:, :3]).as_matrix()
        X[:, :3, :3] = dR @ R
        X[:, :3, 3] = t + delta[:, 3:]
        score = w.sum(1)
    return X, score


def in_hand_starts(X_WO_init: np.ndarray, params: InHandParams) -> np.ndarray:
    """(K, 4, 4) starts X_WO around the initial pose: slid along the object's x, tilted about its x or
    y and turned about its z by the given steps. The fingers close on the block's long sides, so a
    grasp slides it along its length, rolls it (about x) between the curling fingers, pivots it
    (about y) on the pinch between the two finger pairs, and turns it a little about the hand's axis."""
    return X_WO_init @ _start_offsets(
        params.start_slides_mm, params.start_tilts_deg, params.start_yaws_deg
    )


@lru_cache(maxsize=8)
def _start_offsets(slides_mm, tilts_deg, yaws_deg) -> np.ndarray:
    """(K, 4, 4) object-frame offsets of the starts: slide along x, then tilt, then turn about z."""

    out = []
    for slide in slides_mm:
        for axis, angle in tilts_deg:
            for yaw in yaws_deg:
                R = (
                    rot_z(np.radians(yaw))
                    @ Rotation.from_euler(axis, angle, degrees=True).as_matrix()
                )
                out.append(se3(R, (slide * 1e-3, 0.0, 0.0)))
    offsets = np.stack(out)
    offsets.setflags(write=False)
    return offsets


def refine_in_hand(
    points_W: np.ndarray,
    surface,
    X_WO_init: np.ndarray,
    view: DepthView,
    params: InHandParams = InHandParams(),
    prior_covariance: np.ndarray | None = None,
) -> tuple[np.ndarray, float]:
    """ICP of the held object on world points (N, 3) from the initial pose X_WO_init: (X_WO, likelihood).

    Starts around the initial pose (``in_hand_starts``) are refined at once in 6-DoF on a subsample
    (``icp.max_points``; the ``icp.keep`` best by ICP score go on after ``icp.prune_after`` iterations),
    ranked by likelihood on ``rank_points`` points, the ``polish_top`` best polished on ``max_points``
    points with the narrow schedule, and the pose of highest likelihood wins. With ``params.prior``
    every ICP is pulled toward X_WO_init by it (``batched_icp``'s prior), its covariance widened by
    ``prior_covariance`` (see ``GraspPrior.scales``).
    """
    return refine_in_hand_views(
        [points_W], [np.eye(4)], surface, X_WO_init, [view], params, prior_covariance
    )


def refine_in_hand_views(
    points_W: list[np.ndarray],
    motions: list[np.ndarray],
    surface,
    X_WO_init: np.ndarray,
    views: list[DepthView],
    params: InHandParams = InHandParams(),
    prior_covariance: np.ndarray | None = None,
) -> tuple[np.ndarray, float]:
    """``refine_in_hand`` on the readings of several views of the held object at once: (X_WO in
    view 0's world frame, likelihood). ``points_W[k]`` (N_k, 3) are view k's world points,
    ``motions[k]`` the motion T_k that takes the held object's pose as of view 0 to its pose as of
    view k (X_WO_k = T_k @ X_WO_0; the identity for view 0; from the arm's measured joints:
    FK(q_k) @ inv(FK(q_0))). Every view's points are moved into view 0's frame and one ICP fits
    them all; a pose's likelihood is the mean of the views' likelihoods, each on its own depth
    image, weighted by the views' numbers of readings."""
    p = params
    if not (len(points_W) == len(motions) == len(views)) or not points_W:
        raise ValueError(
            f"one motion and one depth view per view of points, got {len(points_W)} point sets, "
            f"{len(motions)} motions and {len(views)} views"
        )
    sets = [np.asarray(P, dtype=float) for P in points_W]
    motions = [np.asarray(T, dtype=float) for T in motions]
    pts = np.concatenate([transform_points(invert(T), P) for T, P in zip(motions, sets)])
    total = sum(len(P) for P in sets)

    def like(X: np.ndarray, n: int) -> np.ndarray:
        """Likelihood of poses X (K, 4, 4) as of view 0 on about n readings of all views."""
        out = 0.0
        for T, P, v in zip(motions, sets, views):
            if len(P) == 0:
                continue
            k = max(1, int(round(n * len(P) / total)))
            l, _, _ = likelihood(subsample(P, k), surface, T @ X, v, p.likelihood)
            out = out + l * (len(P) / total)
        return np.asarray(out)

    starts = in_hand_starts(X_WO_init, p)
    prior = (
        None
        if p.prior is None
        else (X_WO_init, p.prior.scales(X_WO_init[:3, :3], prior_covariance))
    )
    X, _ = batched_icp(
        subsample(pts, p.icp.max_points),
        surface,
        starts,
        p.icp.planar_schedule,
        p.icp.cauchy,
        p.icp.prune_after,
        p.icp.keep,
        prior,
    )
    top = np.argsort(-like(X, p.rank_points))[: p.polish_top]
    pts_full = subsample(pts, p.max_points)
    X2, _ = batched_icp(pts_full, surface, X[top], p.icp.full_schedule, p.icp.cauchy, prior=prior)
    l2 = like(X2, p.max_points)
    k = int(np.argmax(l2))
    return X2[k], float(l2[k])


@dataclass
class HandView:
    """One frame of the held object: the RGB-D frame, the end effector's pose X_WE from forward
    kinematics of the joints measured at it, and the camera pose X_WC (None: the frame's)."""

    frame: Frame
    X_WE: np.ndarray
    X_WC: np.ndarray | None = None


@dataclass
class _Readings:
    """What one view leaves near the object after erasing the hand: world points (None when the
    view failed, with ``reason``), the erasing mask, the depth view for the likelihood, timings."""

    points_W: np.ndarray | None
    mask: np.ndarray
    reason: str | None
    view: DepthView | None
    timings: dict


def _view_readings(
    hv: HandView, X_WO_init: np.ndarray, radius: float, hand, params: InHandParams
) -> _Readings:
    """DetectHandRegion, erase it, keep the depth within ``radius`` of the object's initial pose
    X_WO_init (world frame of this view), as world points."""
    t0 = time.perf_counter()
    frame = hv.frame
    X_WC = frame.X_WC if hv.X_WC is None else hv.X_WC
    if X_WC is None:
        raise ValueError("in-hand localization needs the camera pose X_WC (a calibration)")
    if isinstance(hand, HandClassifier):
        frame.require_rgb("in-hand localization (the finger colour classifier)")
    if isinstance(hand, np.ndarray) and hand.shape != frame.shape:
        raise ValueError(f"hand mask of shape {hand.shape} does not match the image {frame.shape}")
    H, W = frame.shape
    mask = np.zeros((H, W), dtype=bool)
    timings: dict[str, float] = {}

    def failed(reason: str) -> _Readings:
        return _Readings(None, mask, reason, None, timings)

    centre_C = transform_points(invert(X_WC), X_WO_init[:3, 3][None])[0]
    K = np.asarray(frame.K, dtype=float)
    if centre_C[2] <= radius:
        return failed(
            f"the initial object pose is behind or at the camera (z = {centre_C[2]:.3f} m)"
        )
    u = K[0, 0] * centre_C[0] / centre_C[2] + K[0, 2]
    v = K[1, 1] * centre_C[1] / centre_C[2] + K[1, 2]
    r_px = K[0, 0] * radius / (centre_C[2] - radius)
    u0, u1 = int(max(0, np.floor(u - r_px))), int(min(W, np.ceil(u + r_px) + 1))
    v0, v1 = int(max(0, np.floor(v - r_px))), int(min(H, np.ceil(v + r_px) + 1))
    if u0 >= u1 or v0 >= v1:
        return failed(
            f"the initial object pose projects outside the image (pixel {u:.0f}, {v:.0f})"
        )

    # DetectHandRegion, in the object's window only (the rest of the image is never used).
    window = (slice(v0, v1), slice(u0, u1))
    hand_w = hand[window] if isinstance(hand, np.ndarray) else hand
    image = (
        frame.rgb if frame.rgb is not None else frame.depth
    )  # colour is read only by a classifier
    mask[window] = hand_region(image[window], hand_w, params.dilate_px)
    t1 = time.perf_counter()
    timings["mask"] = (t1 - t0) * 1e3

    erased = frame.depth.astype(np.float32, copy=True)
    erased[window][mask[window]] = np.nan
    K_crop = K.copy()
    K_crop[0, 2] -= u0
    K_crop[1, 2] -= v0
    pts_C = deproject(erased[window], K_crop)
    near = np.linalg.norm(pts_C - centre_C, axis=1) < radius
    pts_C = pts_C[near]
    timings["erase"] = (time.perf_counter() - t1) * 1e3
    if len(pts_C) < params.min_points:
        seen = np.isfinite(frame.depth[window]).sum()
        what = (
            "the hand mask erased every depth reading near the object"
            if seen and len(pts_C) == 0
            else f"only {len(pts_C)} depth readings near the object after erasing the hand "
            f"(at least {params.min_points} needed)"
        )
        return _Readings(
            transform_points(X_WC, pts_C), mask, what, DepthView(erased, K, X_WC), timings
        )
    return _Readings(transform_points(X_WC, pts_C), mask, None, DepthView(erased, K, X_WC), timings)


def localize_in_hand(
    frame: Frame,
    model,
    X_WE: np.ndarray,
    X_EO: np.ndarray,
    hand: HandClassifier | np.ndarray | None,
    X_WC: np.ndarray | None = None,
    params: InHandParams = InHandParams(),
    fk_covariance: np.ndarray | None = None,
) -> InHandResult:
    """Algorithm 2 on one RGB-D frame.

    ``X_WE`` is the end effector's pose from forward kinematics, ``X_EO`` the planned grasp
    (object in the end effector), ``hand`` a trained classifier, a boolean mask (an oracle or an
    ablation) or None (no masking). ``X_WC`` overrides the frame's camera pose. ``fk_covariance``
    (6, 6; ``sim.arm.fk_covariance`` at the object) widens ``params.prior`` by the kinematics' error.
    """
    return localize_in_hand_views(
        [HandView(frame, X_WE, X_WC)], model, X_EO, [hand], params, fk_covariance
    )


def localize_in_hand_views(
    views: list[HandView],
    model,
    X_EO: np.ndarray,
    hands: list,
    params: InHandParams = InHandParams(),
    fk_covariance: np.ndarray | None = None,
) -> InHandResult:
    """Algorithm 2 on one or more frames of the held object (the fusion of views): every view's
    hand is erased with its own ``hands[k]`` (classifier, mask or None), the readings near the
    object of all views are put in view 0's frame through the arm's measured motion between them
    (FK(q_0) @ inv(FK(q_k)): the object is rigid in the hand), and one ICP fits them all
    (``refine_in_hand_views``). The result's pose X_WO is as of view 0, its ``hand_mask`` and
    ``points_W`` view 0's (all views' points, in view 0's frame); its timings are summed over the
    views (``views``: how many). ``fk_covariance`` is view 0's."""
    if not views or len(hands) != len(views):
        raise ValueError(f"one hand per view, got {len(views)} views and {len(hands)} hands")
    for v, h in zip(views, hands):
        if isinstance(h, HandClassifier):
            v.frame.require_rgb("in-hand localization (the finger colour classifier)")
    t0 = time.perf_counter()
    X_WE0 = np.asarray(views[0].X_WE, dtype=float)
    X_WO_init = X_WE0 @ X_EO
    surface = prepare(model)
    radius = float(np.linalg.norm(model.extent) / 2) + params.roi_margin
    motions = [np.asarray(v.X_WE, dtype=float) @ invert(X_WE0) for v in views]
    readings = [
        _view_readings(v, T @ X_WO_init, radius, h, params)
        for v, T, h in zip(views, motions, hands)
    ]
    timings = {k: sum(r.timings.get(k, 0.0) for r in readings) for k in ("mask", "erase")}
    timings["views"] = len(views)
    mask = readings[0].mask
    t2 = time.perf_counter()

    def failed(reason: str, candidate: np.ndarray | None = None, points_W=None) -> InHandResult:
        timings["total"] = (time.perf_counter() - t0) * 1e3
        n = 0 if points_W is None else len(points_W)
        return InHandResult(None, 0.0, reason, mask, n, timings, candidate, points_W)

    usable = [
        (r, T) for r, T in zip(readings, motions) if r.view is not None and r.points_W is not None
    ]
    n_points = sum(len(r.points_W) for r, _ in usable)
    if n_points < params.min_points or (len(views) == 1 and readings[0].reason is not None):
        if len(views) == 1:
            return failed(readings[0].reason)
        return failed(
            "; ".join(f"view {k + 1}: {r.reason or 'usable'}" for k, r in enumerate(readings))
            + f" ({n_points} readings in all, at least {params.min_points} needed)"
        )
    pts_views = [r.points_W for r, _ in usable]
    pts_W = np.concatenate([transform_points(invert(T), r.points_W) for r, T in usable])
    X_WO, like = refine_in_hand_views(
        pts_views,
        [T for _, T in usable],
        surface,
        X_WO_init,
        [r.view for r, _ in usable],
        params,
        fk_covariance,
    )
    timings["icp"] = (time.perf_counter() - t2) * 1e3
    moved = float(np.linalg.norm(X_WO[:3, 3] - X_WO_init[:3, 3]))
    if not np.isfinite(X_WO).all() or moved > radius:
        return failed(
            f"ICP left the object's neighbourhood ({moved * 1e3:.0f} mm from the initial pose, "
            f"the readings used lie within {radius * 1e3:.0f} mm)",
            None,
            pts_W,
        )
    if like < params.min_likelihood:
        return failed(
            f"the refined pose explains the depth poorly (likelihood {like:.2f} < "
            f"{params.min_likelihood})",
            X_WO,
            pts_W,
        )
    timings["total"] = (time.perf_counter() - t0) * 1e3
    return InHandResult(X_WO, like, None, mask, len(pts_W), timings, X_WO, pts_W)
