"""Extrinsic calibration of the RGB-D sensor from a checkerboard (OpenCV), and its file.

A printed board held by a fixture at known poses X_WB in the world (a rig whose placements are
measured, as a fixture's would be) is imaged by the camera; ``findChessboardCorners`` and
``cornerSubPix`` find its inner corners, ``calibrateCamera`` estimates the intrinsics from all views,
and ``solvePnP`` on the corners of every view together (their world positions are known) gives
X_CW, hence X_WC. Downstream code loads the estimated X_WC from ``data/calibration.json``
(``load_calibration``), never the simulator's truth. Lengths metres, angles radians, pixels px.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
from scipy.spatial.transform import Rotation

from .camera import RgbdCamera
from .errors import InputError
from .geometry import invert, is_rigid, rot_z, se3, transform_points
from .io import write_json
from .paths import data_dir
from .sim.bodies import create_floor, create_table
from .sim.scene import connect
from .sim.targets import Checkerboard, create_checkerboard

CALIBRATION_FILE = "calibration.json"


def default_path() -> Path:
    """``data/calibration.json`` of the repository."""
    return data_dir() / CALIBRATION_FILE


@dataclass
class CalibrationResult:
    """Estimated X_WC (4x4), the intrinsics K the pose was solved with, the intrinsics and distortion
    ``calibrateCamera`` found, and the RMS reprojection errors (px) of both fits."""

    X_WC: np.ndarray
    K: np.ndarray
    K_est: np.ndarray
    dist: np.ndarray
    rms_intrinsics_px: float
    rms_extrinsics_px: float
    n_views: int
    n_corners: int
    per_view_rms_px: list[float] = field(default_factory=list)

    def error_against(self, X_WC_true: np.ndarray) -> tuple[float, float]:
        """(translation error in metres, rotation error in radians) against a reference pose."""
        E = invert(X_WC_true) @ self.X_WC
        return float(np.linalg.norm(self.X_WC[:3, 3] - X_WC_true[:3, 3])), float(
            Rotation.from_matrix(E[:3, :3]).magnitude()
        )

    def to_json(self) -> dict:
        return {
            "X_WC": np.round(self.X_WC, 9).tolist(),
            "K": self.K.tolist(),
            "K_estimated": np.round(self.K_est, 4).tolist(),
            "distortion": np.round(self.dist, 6).tolist(),
            "rms_reprojection_px": {
                "intrinsics": round(self.rms_intrinsics_px, 4),
                "extrinsics": round(self.rms_extrinsics_px, 4),
            },
            "views": self.n_views,
            "corners": self.n_corners,
            "method": "checkerboard on a fixture at known poses; OpenCV findChessboardCorners, "
            "cornerSubPix, calibrateCamera, solvePnP over all views",
        }


def fixture_poses(rng: np.random.Generator, n: int, centre=(0.72, 0.0, 0.90)) -> list[np.ndarray]:
    """n board poses X_WB spread over the table's workspace, held 13-21 cm above it (clear of the
    table even when tilted), tilted 15-40 deg towards the camera (which looks along +x of W) and
    turned about their normal, so the views differ in orientation."""
    poses = []
    for i in range(n):
        yaw = rng.uniform(-0.6, 0.6) + (np.pi / 2 if i % 2 else 0.0)
        tilt = np.radians(rng.uniform(15, 40))
        side = np.radians(rng.uniform(-20, 20))
        R = Rotation.from_euler("zyx", [0.0, -tilt, side]).as_matrix() @ rot_z(yaw)
        t = np.asarray(centre) + [
            rng.uniform(-0.06, 0.08),
            rng.uniform(-0.12, 0.12),
            rng.uniform(-0.02, 0.06),
        ]
        poses.append(se3(R, t))
    return poses


def capture_views(
    board: Checkerboard, poses: list[np.ndarray], camera=None, noise: str = "kinect", seed: int = 0
) -> list[np.ndarray]:
    """RGB images (H, W, 3) of the board at each pose X_WB above the table, one fresh world each."""
    camera = camera or RgbdCamera.mounted()
    rng = np.random.default_rng(seed)
    client = connect()
    images = []
    try:
        for X_WB in poses:
            client.resetSimulation()
            create_floor(client)
            create_table(client)
            create_checkerboard(client, board, X_WB)
            images.append(camera.render(client, noise=noise, rng=rng, segmentation=False).rgb)
    finally:
        client.disconnect()
    return images


def detect_corners(rgb: np.ndarray, board: Checkerboard) -> np.ndarray | None:
    """(N, 2) sub-pixel inner corners in ``Checkerboard.corners_B`` order, or None when the board is
    not found. OpenCV may start its order at any corner of the grid: of the four orders, the one
    that keeps the board's handedness (seen from the printed side) and has the black corner square
    beside its first corner is the print's."""
    grey = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY) if rgb.ndim == 3 else rgb
    ok, corners = cv2.findChessboardCorners(
        grey, board.pattern, cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
    )
    if not ok:
        return None
    corners = cv2.cornerSubPix(
        grey,
        corners,
        (5, 5),
        (-1, -1),
        (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 50, 1e-3),
    ).reshape(-1, 2)
    nx, ny = board.pattern
    grid = corners.reshape(ny, nx, 2)
    H, W = grey.shape

    def level(c, a, b):  # grey level half a square diagonally out of a grid corner c
        u, v = np.rint(c - 0.5 * a - 0.5 * b).astype(int)
        return float(grey[v, u]) if 0 <= u < W and 0 <= v < H else 127.0

    best = None
    for g in (grid, grid[::-1, ::-1], grid[::-1, :], grid[:, ::-1]):
        a, b = g[0, 1] - g[0, 0], g[1, 0] - g[0, 0]
        if a[0] * b[1] - a[1] * b[0] <= 0:  # mirrored: B's (x, -y) must map to the image's (u, v)
            continue
        # The print's first corner square is black, the diagonally opposite one white.
        score = level(g[-1, -1], g[-1, -2] - g[-1, -1], g[-2, -1] - g[-1, -1]) - level(
            g[0, 0], a, b
        )
        if best is None or score > best[0]:
            best = (score, g)
    corners = best[1].reshape(-1, 2)
    return corners.astype(np.float64)


def calibrate(
    images: list[np.ndarray], poses: list[np.ndarray], board: Checkerboard, K: np.ndarray
) -> CalibrationResult:
    """Estimate X_WC from board images and the fixture poses X_WB. ``calibrateCamera`` estimates the
    intrinsics (reported); the pose is solved with the intrinsics ``K`` the frames carry (the ones
    downstream deprojection uses), over all views' corners at once, then refined (Levenberg-Marquardt)."""
    obj_B = board.corners_B().astype(np.float32)
    img_pts, obj_pts, world_pts, used = [], [], [], []
    for rgb, X_WB in zip(images, poses):
        c = detect_corners(rgb, board)
        if c is None:
            continue
        img_pts.append(c.astype(np.float32))
        obj_pts.append(obj_B)
        world_pts.append(transform_points(X_WB, obj_B))
        used.append(X_WB)
    if len(img_pts) < 3:
        raise ValueError(
            f"the board was found in {len(img_pts)} of {len(images)} views; at least 3 are needed"
        )
    H, W = images[0].shape[:2]
    rms_i, K_est, dist, _, _ = cv2.calibrateCamera(
        obj_pts, img_pts, (W, H), None, None, flags=cv2.CALIB_FIX_K3
    )
    P_W = np.concatenate(world_pts).astype(np.float64)
    uv = np.concatenate(img_pts).astype(np.float64)
    K = np.asarray(K, dtype=np.float64)
    zero = np.zeros(5)
    ok, rvec, tvec = cv2.solvePnP(P_W, uv, K, zero, flags=cv2.SOLVEPNP_EPNP)
    rvec, tvec = cv2.solvePnPRefineLM(P_W, uv, K, zero, rvec, tvec)
    proj, _ = cv2.projectPoints(P_W, rvec, tvec, K, zero)
    res = np.linalg.norm(proj.reshape(-1, 2) - uv, axis=1)
    X_CW = se3(cv2.Rodrigues(rvec)[0], tvec.ravel())
    n = len(obj_B)
    per_view = [float(np.sqrt(np.mean(res[i * n : (i + 1) * n] ** 2))) for i in range(len(img_pts))]
    return CalibrationResult(
        invert(X_CW),
        K,
        K_est,
        dist.ravel(),
        float(rms_i),
        float(np.sqrt(np.mean(res**2))),
        len(img_pts),
        len(uv),
        per_view,
    )


def run_calibration(
    seed: int = 0,
    n_views: int = 12,
    board: Checkerboard = Checkerboard(),
    noise: str = "kinect",
    camera=None,
) -> CalibrationResult:
    """The whole procedure in simulation: place the board at ``n_views`` fixture poses, render, calibrate."""
    camera = camera or RgbdCamera.mounted()
    poses = fixture_poses(np.random.default_rng(seed), n_views)
    images = capture_views(board, poses, camera, noise, seed)
    return calibrate(images, poses, board, camera.K)


def save_calibration(
    result: CalibrationResult, path: str | Path | None = None, extra: dict | None = None
) -> Path:
    """Write the result to ``path`` (default ``data/calibration.json``), atomically."""
    path = Path(path) if path is not None else default_path()
    write_json(path, {**result.to_json(), **(extra or {})})
    return path


def load_calibration(path: str | Path | None = None) -> np.ndarray:
    """The estimated X_WC (4x4) from a calibration file (default ``data/calibration.json``)."""
    path = Path(path) if path is not None else default_path()
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise FileNotFoundError(
            f"calibration file {path} does not exist (run notebook 01 or "
            f"softgrasp.calibration.run_calibration)"
        ) from None
    except json.JSONDecodeError as e:
        raise InputError(f"calibration file {path} is not valid JSON: {e}") from None
    if not isinstance(data, dict) or "X_WC" not in data:
        raise InputError(f"calibration file {path} has no 'X_WC' field")
    try:
        X_WC = np.asarray(data["X_WC"], dtype=float)
        rigid = is_rigid(X_WC, tol=1e-4)
    except (TypeError, ValueError):
        rigid = False
    if not rigid:
        raise InputError(
            f"calibration file {path}: X_WC must be a 4x4 rigid transform (nested list)"
        )
    return X_WC
