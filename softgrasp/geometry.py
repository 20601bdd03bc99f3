"""Rigid-body geometry on SE(3) and SO(3), built on scipy's ``Rotation``.

Poses are 4x4 homogeneous matrices named by monogram: ``X_AB`` is frame B expressed
in frame A, so ``X_AC = X_AB @ X_BC``. Translations are metres, angles radians unless
a name says ``_deg``.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation


def se3(R: np.ndarray | Rotation | None = None, t: Sequence[float] | None = None) -> np.ndarray:
    """4x4 pose from a rotation (3x3 matrix or ``Rotation``) and a translation (metres)."""
    X = np.eye(4)
    if R is not None:
        X[:3, :3] = R.as_matrix() if isinstance(R, Rotation) else np.asarray(R, dtype=float)
    if t is not None:
        X[:3, 3] = np.asarray(t, dtype=float)
    return X


def invert(X: np.ndarray) -> np.ndarray:
    """Inverse of a rigid transform (uses R^T, not a general matrix inverse)."""
    R, t = X[:3, :3], X[:3, 3]
    Xi = np.eye(4)
    Xi[:3, :3] = R.T
    Xi[:3, 3] = -R.T @ t
    return Xi


def compose(*Xs: np.ndarray) -> np.ndarray:
    """Product X_1 @ X_2 @ ... of poses."""
    out = np.eye(4)
    for X in Xs:
        out = out @ X
    return out


def transform_points(X: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Apply pose X to (N, 3) points."""
    points = np.asarray(points, dtype=float)
    return points @ X[:3, :3].T + X[:3, 3]


def rot_z(theta: float) -> np.ndarray:
    """3x3 rotation by theta (radians) about z."""
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rectangle_gap(
    centre_a: Sequence[float],
    yaw_a: float,
    half_a: Sequence[float],
    centre_b: Sequence[float],
    yaw_b: float,
    half_b: Sequence[float],
) -> float:
    """Gap between two rectangles in a plane (centres (x, y), yaws rad, half extents along their own
    x and y; metres): the widest gap along any of their four edge normals (separating axes), negative
    the least overlap when they intersect. Apart, it is at most their true distance (equal unless
    the closest points are two corners)."""
    ca, cb = np.asarray(centre_a, float), np.asarray(centre_b, float)
    axes_a = rot_z(yaw_a)[:2, :2].T  # rows: a's x and y axes
    axes_b = rot_z(yaw_b)[:2, :2].T
    gap = -np.inf
    for n in (*axes_a, *axes_b):
        reach_a = np.abs(axes_a @ n) @ np.asarray(half_a, float)
        reach_b = np.abs(axes_b @ n) @ np.asarray(half_b, float)
        gap = max(gap, abs((cb - ca) @ n) - reach_a - reach_b)
    return float(gap)


def is_rigid(X: np.ndarray, tol: float = 1e-6) -> bool:
    """True when X is a 4x4 proper rigid transform."""
    X = np.asarray(X, dtype=float)
    if X.shape != (4, 4) or not np.all(np.isfinite(X)):
        return False
    R = X[:3, :3]
    return (
        np.allclose(R.T @ R, np.eye(3), atol=tol)
        and abs(np.linalg.det(R) - 1) < tol
        and np.allclose(X[3], [0, 0, 0, 1], atol=tol)
    )


# --- The paper's planar pose noise, Eq. (1)-(2) ------------------------------------------


@dataclass(frozen=True)
class PlanarNoise:
    """One draw of Eq. (2): translation (tx, ty) in metres and rotation theta in radians,
    all in the object's frame."""

    tx: float
    ty: float
    theta: float

    @property
    def X(self) -> np.ndarray:
        """The noise transform X_tilde = [[Rz(theta), (tx, ty, 0)], [0, 1]]."""
        return se3(rot_z(self.theta), (self.tx, self.ty, 0.0))

    def apply(self, X_bar: np.ndarray) -> np.ndarray:
        """Eq. (1): the perturbed pose X_bar @ X_tilde."""
        return X_bar @ self.X


def sample_planar_noise(
    rng: np.random.Generator, n: int, sigma_t: float, sigma_r: float
) -> list[PlanarNoise]:
    """n draws of Eq. (2): tx, ty ~ N(0, sigma_t^2) metres, theta ~ N(0, sigma_r^2) radians."""
    if sigma_t < 0 or sigma_r < 0:
        raise ValueError(
            f"noise sigmas must be non-negative, got sigma_t={sigma_t}, sigma_r={sigma_r}"
        )
    t = rng.normal(0.0, sigma_t, size=(n, 2))
    theta = rng.normal(0.0, sigma_r, size=n)
    return [PlanarNoise(float(a), float(b), float(c)) for (a, b), c in zip(t, theta)]


# --- Rotation distance and means ---------------------------------------------------------


def rotation_angle(R1: np.ndarray, R2: np.ndarray) -> float:
    """Geodesic distance on SO(3): the angle of R1^T R2, radians in [0, pi]."""
    return float(Rotation.from_matrix(np.asarray(R1).T @ np.asarray(R2)).magnitude())


def chordal_mean(Rs: Iterable[np.ndarray]) -> np.ndarray:
    """Chordal L2 mean (scipy's ``Rotation.mean``): minimizes the sum of squared Frobenius distances."""
    return Rotation.from_matrix(np.asarray(list(Rs))).mean().as_matrix()


def karcher_mean(Rs: Iterable[np.ndarray], tol: float = 1e-12, max_iter: int = 100) -> np.ndarray:
    """Geodesic (Karcher) mean on SO(3): minimizes the sum of squared rotation angles.

    Gradient descent in the tangent space, started at the chordal mean (Moakher 2002,
    "Means and averaging in the group of rotations"; the paper's ref. [20]).
    """
    rots = Rotation.from_matrix(np.asarray(list(Rs)))
    mean = rots.mean()
    for _ in range(max_iter):
        step = (mean.inv() * rots).as_rotvec().mean(axis=0)
        mean = mean * Rotation.from_rotvec(step)
        if np.linalg.norm(step) < tol:
            break
    return mean.as_matrix()


def mean_pose(Xs: Sequence[np.ndarray]) -> np.ndarray:
    """Mean pose: arithmetic mean of translations, Karcher mean of rotations (paper, footnote 1)."""
    Xs = np.asarray(Xs)
    return se3(karcher_mean(Xs[:, :3, :3]), Xs[:, :3, 3].mean(axis=0))


@dataclass(frozen=True)
class Repeatability:
    """Spread of repeated pose estimates, as in the paper's footnotes 1-2."""

    mean: np.ndarray  # 4x4 mean pose
    translation_std: np.ndarray  # (3,) per-axis std about the arithmetic mean, metres
    angle_std: float  # std of the angle to the geodesic mean, radians

    def __str__(self) -> str:
        sx, sy, sz = self.translation_std * 1e3
        return f"std t = ({sx:.2f}, {sy:.2f}, {sz:.2f}) mm, std angle = {np.degrees(self.angle_std):.2f} deg"


def repeatability(Xs: Sequence[np.ndarray]) -> Repeatability:
    """Footnotes 1-2: per-axis translation std and the std of each rotation's angle to the Karcher mean.

    The angle std is the root mean square of the angles, since their mean point is the mean rotation.
    """
    Xs = np.asarray(Xs)
    if len(Xs) < 2:
        raise ValueError(f"repeatability needs at least 2 pose estimates, got {len(Xs)}")
    X_mean = mean_pose(Xs)
    angles = np.array([rotation_angle(X_mean[:3, :3], X[:3, :3]) for X in Xs])
    return Repeatability(X_mean, Xs[:, :3, 3].std(axis=0), float(np.sqrt(np.mean(angles**2))))


# --- Pose error with symmetries ----------------------------------------------------------


@dataclass(frozen=True)
class PoseError:
    """Translation error (metres) and rotation error (radians) of an estimate."""

    translation: float
    rotation: float

    @property
    def mm(self) -> float:
        return self.translation * 1e3

    @property
    def deg(self) -> float:
        return float(np.degrees(self.rotation))


def pose_error(
    X_est: np.ndarray, X_true: np.ndarray, symmetries: Sequence[np.ndarray] = (np.eye(4),)
) -> PoseError:
    """Smallest error of X_est against X_true over the object's symmetries.

    ``symmetries`` are object-frame transforms S with X_true @ S looking the same as X_true
    (the identity included). The rotation error is the geodesic angle; the translation error is
    between origins, which symmetries about an axis through the origin leave unchanged.
    """
    best = None
    for S in symmetries:
        X_alt = X_true @ S
        err = PoseError(
            float(np.linalg.norm(X_est[:3, 3] - X_alt[:3, 3])),
            rotation_angle(X_est[:3, :3], X_alt[:3, :3]),
        )
        if best is None or (err.rotation, err.translation) < (best.rotation, best.translation):
            best = err
    return best
