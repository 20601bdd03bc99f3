"""The rigid bodies' pose conversions: the per-step fast paths give the bits of the slow ones."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from softgrasp.sim.bodies import pose_from_pybullet


def test_pose_from_pybullet_gives_scipys_rotation_bit_for_bit():
    rng = np.random.default_rng(7)
    quats = rng.normal(size=(20000, 4))
    quats[:5000] /= np.linalg.norm(quats[:5000], axis=1, keepdims=True)  # unit, as pybullet's
    quats[5000:6000, :3] *= 1e-9  # near the identity
    quats[6000:7000, 3] = 0.0  # half turns
    for q, p in zip(quats.tolist(), rng.normal(size=(len(quats), 3)).tolist()):
        X = pose_from_pybullet(p, q)
        want = np.eye(4)
        want[:3, :3] = Rotation.from_quat(q).as_matrix()
        want[:3, 3] = p
        assert np.array_equal(X, want), q


def test_pose_from_pybullet_refuses_a_zero_quaternion():
    with pytest.raises(ValueError, match="non-zero norm"):
        pose_from_pybullet((0, 0, 0), (0.0, 0.0, 0.0, 0.0))
