import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from softgrasp.geometry import (
    PlanarNoise,
    chordal_mean,
    compose,
    invert,
    karcher_mean,
    mean_pose,
    pose_error,
    rectangle_gap,
    repeatability,
    rot_z,
    rotation_angle,
    sample_planar_noise,
    se3,
    transform_points,
)


def random_pose(rng):
    return se3(Rotation.random(random_state=rng.integers(1 << 31)), rng.normal(size=3))


def test_invert_and_compose_are_consistent():
    rng = np.random.default_rng(0)
    X, Y = random_pose(rng), random_pose(rng)
    assert np.allclose(invert(X) @ X, np.eye(4))
    assert np.allclose(invert(compose(X, Y)), invert(Y) @ invert(X))
    p = rng.normal(size=(5, 3))
    assert np.allclose(transform_points(invert(X), transform_points(X, p)), p)


def test_planar_noise_reproduces_requested_sigmas():
    rng = np.random.default_rng(42)
    draws = sample_planar_noise(rng, 20000, sigma_t=0.020, sigma_r=np.radians(20))
    t = np.array([[d.tx, d.ty] for d in draws])
    theta = np.array([d.theta for d in draws])
    # Standard error of a std estimate from n=20000 is sigma/sqrt(2n) = 0.5 %: allow 2 %.
    assert t.std(axis=0) == pytest.approx([0.020, 0.020], rel=0.02)
    assert theta.std() == pytest.approx(np.radians(20), rel=0.02)
    assert np.abs(t.mean(axis=0)).max() < 0.020 * 0.03
    assert np.corrcoef(t[:, 0], t[:, 1])[0, 1] == pytest.approx(0, abs=0.03)


def test_planar_noise_is_applied_in_the_object_frame():
    X_bar = se3(rot_z(np.pi / 2), (1.0, 2.0, 0.5))
    X = PlanarNoise(0.01, 0.0, 0.1).apply(X_bar)
    # A shift along the object's x is a shift along world y for an object turned by 90 degrees.
    assert np.allclose(X[:3, 3], (1.0, 2.01, 0.5))
    assert rotation_angle(X_bar[:3, :3], X[:3, :3]) == pytest.approx(0.1)
    assert X[2, 2] == pytest.approx(1.0)  # stays upright


def test_negative_sigma_is_rejected():
    with pytest.raises(ValueError, match="sigma"):
        sample_planar_noise(np.random.default_rng(0), 3, -1.0, 0.1)


def test_karcher_mean_beats_chordal_mean_on_a_skewed_set():
    R_true = Rotation.from_euler("xyz", [20, -35, 60], degrees=True)
    rng = np.random.default_rng(1)
    # Nine samples 10 deg one way, one 90 deg the other way: their tangent-space mean is zero,
    # so the geodesic mean is R_true; the chordal mean is pulled towards the cluster.
    axis = np.array([0.0, 0.0, 1.0])
    angles = np.r_[np.full(9, np.radians(10.0)), np.radians(-90.0)]
    offsets = [Rotation.from_rotvec(a * axis + rng.normal(scale=1e-4, size=3)) for a in angles]
    Rs = [(R_true * o).as_matrix() for o in offsets]
    err_karcher = np.degrees(rotation_angle(karcher_mean(Rs), R_true.as_matrix()))
    err_chordal = np.degrees(rotation_angle(chordal_mean(Rs), R_true.as_matrix()))
    assert err_karcher < 0.05
    assert err_chordal > 1.0


def test_means_agree_on_a_tight_cluster():
    rng = np.random.default_rng(2)
    R0 = Rotation.random(random_state=3)
    Rs = [
        (R0 * Rotation.from_rotvec(rng.normal(scale=0.01, size=3))).as_matrix() for _ in range(50)
    ]
    assert np.degrees(rotation_angle(karcher_mean(Rs), chordal_mean(Rs))) < 0.01
    assert np.degrees(rotation_angle(karcher_mean(Rs), R0.as_matrix())) < 0.5


def test_repeatability_statistics_match_the_generating_noise():
    rng = np.random.default_rng(3)
    X0 = se3(rot_z(0.3), (0.7, 0.1, 0.76))
    sig_t, sig_r = np.array([0.0002, 0.0005, 0.0003]), np.radians(0.3)
    Xs = [
        X0 @ se3(Rotation.from_rotvec(rng.normal(scale=sig_r, size=3)), rng.normal(scale=sig_t))
        for _ in range(4000)
    ]
    rep = repeatability(Xs)
    # Per-axis std of a translation expressed in the rotated world frame: the x/y stds mix.
    R = X0[:3, :3]
    expected = np.sqrt((R**2) @ sig_t**2)
    assert rep.translation_std == pytest.approx(expected, rel=0.05)
    # The angle of a 3D isotropic Gaussian rotation vector has RMS sigma * sqrt(3).
    assert rep.angle_std == pytest.approx(sig_r * np.sqrt(3), rel=0.05)
    assert np.allclose(rep.mean[:3, 3], X0[:3, 3], atol=2e-5)
    assert "mm" in str(rep)
    with pytest.raises(ValueError):
        repeatability(Xs[:1])


def test_mean_pose_of_identical_poses_is_that_pose():
    X = se3(rot_z(1.0), (1, 2, 3))
    assert np.allclose(mean_pose([X, X, X]), X)


def test_pose_error_respects_symmetries():
    X_true = se3(rot_z(0.4), (0.7, 0.0, 0.76))
    flipped = X_true @ se3(rot_z(np.pi))
    sym = [np.eye(4), se3(rot_z(np.pi))]
    assert pose_error(flipped, X_true).deg == pytest.approx(180.0)
    assert pose_error(flipped, X_true, sym).deg == pytest.approx(0.0, abs=1e-6)
    off = X_true @ se3(rot_z(np.radians(2)), (0.001, 0, 0))
    err = pose_error(off, X_true, sym)
    assert err.deg == pytest.approx(2.0)
    assert err.mm == pytest.approx(1.0)


def test_rectangle_gap_measures_separation_and_overlap_in_any_orientation():
    # Side by side along x: 0.10 apart centre to centre, half widths 0.02 and 0.03 -> 0.05 apart.
    assert rectangle_gap((0, 0), 0.0, (0.02, 0.01), (0.1, 0), 0.0, (0.03, 0.01)) == pytest.approx(
        0.05
    )
    # The second turned a quarter turn: its 0.01 half extent now faces the first.
    assert rectangle_gap(
        (0, 0), 0.0, (0.02, 0.01), (0.1, 0), np.pi / 2, (0.03, 0.01)
    ) == pytest.approx(0.07)
    # Overlapping by 0.01 along their own y; symmetric in its arguments.
    along_y = 0.09 * np.array([-np.sin(0.3), np.cos(0.3)])
    args = ((0, 0), 0.3, (0.02, 0.05), along_y, 0.3, (0.02, 0.05))
    assert rectangle_gap(*args) == pytest.approx(-0.01)
    assert rectangle_gap(*args) == pytest.approx(rectangle_gap(*args[3:], *args[:3]))
    # A rectangle beside a long one turned 45 deg: the true gap is found on the long one's normal.
    d = 0.05 + 0.01 + 0.1
    assert rectangle_gap(
        (0, 0), np.pi / 4, (0.1, 0.01), d * np.array([-1, 1]) / np.sqrt(2), np.pi / 4, (0.05, 0.05)
    ) == pytest.approx(d - 0.01 - 0.05)
