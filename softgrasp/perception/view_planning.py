"""View planning for in-hand localization: how to present a held object to the sensor so that the
hand hides as little of it as possible.

Before the in-hand frame is taken, the robot knows where it believes the object is in the hand
(the planned grasp X_EO, and how far a grasp strays from its plan) and where its own hand is (the
hand's collision shapes in the tool frame E). For each candidate presentation X_WE it splats
sampled surface points of the believed object and of the hand into a coarse z-buffer of the
camera's image (``ViewPlanParams.downscale``) and counts the object's pixels that are in front of
the hand, outside the hand's dilated mask and within the sensor's range: the object's surface
Algorithm 2 could use. The count is averaged over a few poses drawn from the grasp's spread, so a
view that only works when the grasp went as planned scores less. Poses are world-frame 4x4
matrices, metres; pixel counts are in full-resolution pixels.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy.spatial.transform import Rotation

from ..errors import InputError
from ..geometry import invert, rot_z, se3


@dataclass(frozen=True)
class ViewPlanParams:
    """Settings of the view planner (candidates, z-buffer, belief samples)."""

    downscale: int = 4  # the z-buffer is the image at 1 / downscale resolution (quarter: 160 x 120)
    # Hand mask growth in z-buffer pixels: Algorithm 2's 3 px dilation at full resolution, plus a
    # pixel that closes the gaps between the hand's splatted surface samples.
    dilate_px: int = 1
    object_points: int = 1500  # surface samples of the object
    belief_samples: int = 6  # poses of the object in the hand drawn from the grasp's spread
    belief_seed: int = 0  # their generator's seed (the plan is deterministic)
    # First view: turns of the hand about its axis (E's z) times tilts of the hand about the
    # image's horizontal axis through the object (negative: the fingers turn toward the sensor and
    # the object's bottom with them), the object at ``ArmParams.present_distance`` on the optical
    # axis. (Tilts of -90 deg and beyond would show the bottom whole, but the arm does not reach
    # them there.)
    # Only the untilted presentation by default: a tilt turns gravity against the grasp, and a
    # soft grasp yields to it (complete scenario, SI, tilts 0/-30/-60 deg: the brick moved a median
    # 2.5 mm in the hand between the look and the insertion, and the error after Algorithm 2 was
    # 3.1 mm, since the grasp prior holds the planned pose; untilted, 0.2-0.5 mm and 0.2-0.7 mm on
    # the same seeds). Turns about the hand's axis keep the load on the fingers as it was.
    turns_deg: tuple[float, ...] = (0.0, 45.0, 90.0, 135.0, 180.0, 225.0, 270.0, 315.0)
    tilts_deg: tuple[float, ...] = (0.0,)
    # Second view (when the first is not enough): the first view turned by the last wrist joint
    # only, by one of these angles, so that the arm's kinematic error upstream of that joint is
    # common to both views and cancels in their relative motion.
    second_turns_deg: tuple[float, ...] = (-135.0, -90.0, -45.0, 45.0, 90.0, 135.0, 180.0)
    # Reach is checked (IK) on at most this many of the best candidates, best first; when none is
    # reached, the hand goes to the paper's fixed present pose.
    reach_checks: int = 6
    # What ranks the candidates: "stability" (how well the usable surface pins the pose,
    # ``ViewScene.scores``; ties by pixels) or "pixels" (the usable pixels alone, as up to 0.16.0:
    # a view of one end face scores high on pixels and leaves the brick free to slide across it).
    score: str = "stability"

    def __post_init__(self):
        if self.downscale < 1 or self.object_points < 1 or self.belief_samples < 1:
            raise InputError(
                "ViewPlanParams: downscale, object_points and belief_samples must be at least 1"
            )
        if self.score not in ("stability", "pixels"):
            raise InputError(
                f"ViewPlanParams.score must be stability or pixels, got {self.score!r}"
            )
        if not self.turns_deg or not self.tilts_deg or not self.second_turns_deg:
            raise InputError("ViewPlanParams: every candidate list needs at least one angle")


def presentation_candidates(
    X_EO: np.ndarray,
    X_WC: np.ndarray,
    distance: float,
    turns_deg,
    tilts_deg,
) -> np.ndarray:
    """(C, 4, 4) hand poses X_WE that put the object's origin (held at X_EO) ``distance`` m in
    front of the camera X_WC on its optical axis: the hand pointing down, its closing direction
    across the view (``trial.inhand.present_pose`` at no turn), tilted about the image's horizontal
    axis through the object by each tilt, then turned about its own axis by each turn (degrees)."""
    optical = X_WC[:3, 2]
    p_WO = X_WC[:3, 3] + distance * optical
    x = np.cross(optical, [0.0, 0.0, 1.0])
    norm = np.linalg.norm(x)
    if norm < 1e-9:
        raise InputError("the camera looks straight down: no horizontal axis to present along")
    x /= norm
    z = np.array([0.0, 0.0, -1.0])
    R_base = np.column_stack([x, np.cross(z, x), z])
    out = []
    for tilt in tilts_deg:
        R_tilt = Rotation.from_rotvec(np.radians(tilt) * x).as_matrix()
        for turn in turns_deg:
            R_WE = R_tilt @ R_base @ rot_z(np.radians(turn))[:3, :3]
            out.append(se3(R_WE, p_WO - R_WE @ X_EO[:3, 3]))
    return np.stack(out)


def belief_offsets(sigma_t_mm, sigma_r_deg, n: int, seed: int = 0) -> np.ndarray:
    """(n, 4, 4) object-frame offsets D (the object at X_EO @ D): the plan itself first, then n - 1
    draws of a Gaussian with per-axis deviations ``sigma_t_mm`` (x, y, z of O) and ``sigma_r_deg``
    (rotation vector components), from a generator seeded ``seed``."""
    st = np.asarray(sigma_t_mm, dtype=float) * 1e-3
    sr = np.radians(np.asarray(sigma_r_deg, dtype=float))
    if st.shape != (3,) or sr.shape != (3,) or np.any(st < 0) or np.any(sr < 0):
        raise InputError(
            f"the grasp spread must be three non-negative mm and three deg, got {st}, {sr}"
        )
    rng = np.random.default_rng(seed)
    out = [np.eye(4)]
    for _ in range(n - 1):
        out.append(se3(Rotation.from_rotvec(rng.normal(0.0, sr)), rng.normal(0.0, st)))
    return np.stack(out)


def _zbuffer(points_C: np.ndarray, K: np.ndarray, shape: tuple[int, int]):
    """Nearest depth (m) per pixel of camera-frame points (N, 3) in an image of ``shape`` with
    intrinsics K (+inf where no point falls), and the index of that nearest point (-1: none)."""
    h, w = shape
    z = points_C[:, 2]
    front = np.flatnonzero(z > 1e-6)
    p, z = points_C[front], z[front]
    u = np.floor(K[0, 0] * p[:, 0] / z + K[0, 2]).astype(np.int64)
    v = np.floor(K[1, 1] * p[:, 1] / z + K[1, 2]).astype(np.int64)
    inside = (u >= 0) & (u < w) & (v >= 0) & (v < h)
    idx, z, which = v[inside] * w + u[inside], z[inside], front[inside]
    far_first = np.argsort(-z, kind="stable")
    buf = np.full(h * w, np.inf)
    nearest = np.full(h * w, -1, dtype=np.int64)
    # Of the points on a pixel, the last written (the nearest) stays.
    buf[idx[far_first]] = z[far_first]
    nearest[idx[far_first]] = which[far_first]
    return buf.reshape(h, w), nearest.reshape(h, w)


def _coarse_camera(K: np.ndarray, image_shape: tuple[int, int], s: int):
    """Intrinsics and shape of the image at 1 / s resolution (pixel centres kept in place)."""
    h, w = -(-image_shape[0] // s), -(-image_shape[1] // s)
    Ks = np.array(K, dtype=float)
    Ks[:2] /= s
    Ks[2] = (0.0, 0.0, 1.0)
    Ks[0, 2], Ks[1, 2] = (K[0, 2] + 0.5) / s - 0.5, (K[1, 2] + 0.5) / s - 0.5
    return Ks, (h, w)


@dataclass(frozen=True)
class ViewScene:
    """What the planner knows of a presentation besides the hand pose: the planned grasp X_EO,
    surface samples of the object (N, 3) in O and of the hand (M, 3) in E, the camera (pose X_WC,
    intrinsics K, image shape (rows, columns)), the belief's offsets D (S, 4, 4; the object at
    X_EO @ D), the sensor's depth range (m) and the samples' outward normals (N, 3) in O (needed
    by ``stability`` only)."""

    X_EO: np.ndarray
    object_points_O: np.ndarray
    hand_points_E: np.ndarray
    X_WC: np.ndarray
    K: np.ndarray
    image_shape: tuple[int, int]
    offsets: np.ndarray
    depth_range: tuple[float, float]
    params: ViewPlanParams = ViewPlanParams()
    object_normals_O: np.ndarray | None = None

    def _views(self, X_WE: np.ndarray):
        """Per belief offset D at hand pose X_WE: the coarse images' usable object pixels, the
        hand's pixels in front of the object (booleans (h, w)), the index of the object sample
        seen on each pixel (-1: none) and the object's pose in the camera frame X_CO."""
        Ks, shape = _coarse_camera(self.K, self.image_shape, self.params.downscale)
        kernel = np.ones((2 * self.params.dilate_px + 1,) * 2, np.uint8)
        near, far = self.depth_range
        X_CE = invert(self.X_WC) @ np.asarray(X_WE, dtype=float)
        hand, _ = _zbuffer(self.hand_points_E @ X_CE[:3, :3].T + X_CE[:3, 3], Ks, shape)
        for D in self.offsets:
            X_CO = X_CE @ self.X_EO @ D
            obj, sample = _zbuffer(self.object_points_O @ X_CO[:3, :3].T + X_CO[:3, 3], Ks, shape)
            hand_front = np.isfinite(hand) & (hand <= obj)
            hidden = cv2.dilate(hand_front.astype(np.uint8), kernel).astype(bool)
            seen = np.isfinite(obj) & ~hidden & (obj >= near) & (obj <= far)
            yield seen, hand_front, sample, X_CO

    def masks(self, X_WE: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per belief offset, the coarse images (1 / ``params.downscale`` resolution) at hand pose
        X_WE: the object's usable pixels (in front of the hand, outside its dilated mask, within
        the depth range) and the hand's pixels in front of the object, booleans (S, h, w) each."""
        views = [(seen, front) for seen, front, _, _ in self._views(X_WE)]
        return np.stack([v[0] for v in views]), np.stack([v[1] for v in views])

    def pixels(self, X_WE: np.ndarray) -> np.ndarray:
        """(C,) expected number of (full-resolution) pixels of the object Algorithm 2 could use at
        each hand pose X_WE (C, 4, 4): the usable pixels of ``masks``, averaged over the belief."""
        return self.scores(X_WE, stability=False)[0]

    def scores(self, X_WE: np.ndarray, stability: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """(C,) usable pixels (``pixels``) and (C,) stability at each hand pose X_WE (C, 4, 4),
        averaged over the belief. The stability is how well the usable surface pins the object's
        pose: the smallest eigenvalue of the point-to-plane ICP's information sum_i a_i a_i^T,
        a_i = [(p_i x n_i) / r, n_i], over the usable pixels' samples that face the sensor (points
        p_i and normals n_i in O, r the object's radius; Gelfand et al., "Geometrically stable
        sampling for the ICP algorithm", 3DIM 2003), in full-resolution pixels: one face seen
        whole scores 0, since the object may slide in its plane. ``stability`` False: zeros."""
        X_WE = np.asarray(X_WE, dtype=float).reshape(-1, 4, 4)
        if stability and self.object_normals_O is None:
            raise InputError("the view's stability needs the object's normals (object_normals_O)")
        P, N = self.object_points_O, self.object_normals_O
        A = None if not stability else np.c_[np.cross(P, N) / np.linalg.norm(P, axis=1).max(), N]
        s2, S = self.params.downscale**2, len(self.offsets)
        pixels, stable = np.zeros(len(X_WE)), np.zeros(len(X_WE))
        for c, X in enumerate(X_WE):
            for seen, _, sample, X_CO in self._views(X):
                pixels[c] += seen.sum() * s2 / S
                if A is None:
                    continue
                i = sample[seen]
                p_C, n_C = P[i] @ X_CO[:3, :3].T + X_CO[:3, 3], N[i] @ X_CO[:3, :3].T
                a = A[i[np.einsum("ij,ij->i", p_C, n_C) < 0.0]]
                if len(a):
                    stable[c] += np.linalg.eigvalsh(a.T @ a)[0] * s2 / S
        return pixels, stable


@dataclass
class ViewPlan:
    """The scored candidates of a presentation: hand poses X_WE (C, 4, 4), their expected usable
    object pixels and stability (``ViewScene.scores``; None: not scored), whether the arm reaches
    each (None: not checked) and the index of the chosen one (None: none reachable)."""

    X_WE: np.ndarray
    pixels: np.ndarray
    stability: np.ndarray | None = None
    reachable: list | None = None
    chosen: int | None = None
    time_ms: float = 0.0

    @property
    def order(self) -> np.ndarray:
        """Candidate indices, best first: the most stable (when scored), then the most usable
        pixels (ties: the earlier candidate)."""
        if self.stability is None:
            return np.argsort(-self.pixels, kind="stable")
        return np.lexsort((-self.pixels, -self.stability))
