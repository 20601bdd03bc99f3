"""Algorithm 2 on a rendered block held between two finger-coloured pads in front of the sensor."""

import numpy as np
import pytest

from softgrasp.geometry import pose_error, rot_z, se3
from softgrasp.perception.hand_classifier import HandClassifier, mask_scores
from softgrasp.perception.inhand import localize_in_hand
from softgrasp.sim.bodies import create_brick
from softgrasp.sim.scene import TabletopScene

PAD_RGBA = (0.15, 0.75, 0.70, 1.0)  # a teal silicone colour


@pytest.fixture(scope="module")
def held():
    """Frames of the pads alone (for training) and of the pads holding a yellow brick."""
    with TabletopScene(seed=0, n_blocks=0) as scene:
        c = scene.client
        X_WC = scene.camera.X_WC
        X_WO = se3(rot_z(0.3), X_WC[:3, 3] + 0.5 * X_WC[:3, 2])
        R = X_WO[:3, :3]
        pads = []
        for side in (-1, 1):
            centre = X_WO[:3, 3] + R @ np.array([0.0, side * (0.0159 + 0.008), 0.004])
            vis = c.createVisualShape(
                c.GEOM_BOX, halfExtents=[0.012, 0.008, 0.03], rgbaColor=PAD_RGBA
            )
            from softgrasp.sim.bodies import pose_to_pybullet

            pads.append(c.createMultiBody(0, -1, vis, centre.tolist(), pose_to_pybullet(X_WO)[1]))
        rng = np.random.default_rng(0)
        train = scene.render(noise="kinect", rng=rng)
        create_brick(c, scene.model, X_WO, (0.98, 0.78, 0.05, 1.0))
        frame = scene.render(noise="kinect", rng=rng)
        return {"train": train, "frame": frame, "X_WO": X_WO, "model": scene.model, "pads": pads}


def test_classifier_masks_the_pads_and_icp_recovers_the_pose(held):
    # The pads are 0.46-0.50 m away, the nearest table pixel 0.55 m: depth alone tells them apart.
    clf = HandClassifier.fit_from_depth([held["train"]], near=(0.35, 0.53), far_from=0.57)
    frame = held["frame"]
    truth = np.isin(frame.seg_body, held["pads"])
    scores = mask_scores(clf.predict(frame.rgb), truth)
    assert scores.precision > 0.95 and scores.recall > 0.95, scores

    X_WE = np.eye(4)  # FK: the end effector ...
    X_EO = held["X_WO"] @ se3(
        rot_z(np.radians(4)), (0.004, -0.003, 0.0)
    )  # ... and a planned grasp 5 mm, 4 deg off
    before = pose_error(X_WE @ X_EO, held["X_WO"], held["model"].symmetries)
    res = localize_in_hand(frame, held["model"], X_WE, X_EO, clf)
    assert res.ok, res.reason
    after = pose_error(res.X_WO, held["X_WO"], held["model"].symmetries)
    assert after.mm < 1.5 and after.deg < 1.5, (before, after)
    assert after.mm < before.mm / 3 and after.deg < before.deg / 3
    assert res.likelihood > 0


def test_failures_are_flagged_with_a_reason(held):
    frame, model = held["frame"], held["model"]
    everything = np.ones(frame.shape, dtype=bool)
    res = localize_in_hand(frame, model, np.eye(4), held["X_WO"], everything)
    assert not res.ok and res.likelihood == 0 and "erased every depth reading" in res.reason
    far_away = se3(None, (0.0, 3.0, 0.0)) @ held["X_WO"]
    res = localize_in_hand(frame, model, np.eye(4), far_away, None)
    assert not res.ok and "outside the image" in res.reason
    behind = (
        se3(None, -1.0 * frame.X_WC[:3, 2])
        @ se3(None, frame.X_WC[:3, 3] - held["X_WO"][:3, 3])
        @ held["X_WO"]
    )
    res = localize_in_hand(frame, model, np.eye(4), behind, None)
    assert not res.ok and "behind" in res.reason
    with pytest.raises(ValueError, match="does not match the image"):
        localize_in_hand(frame, model, np.eye(4), held["X_WO"], np.zeros((3, 3), bool))


def _side_view(X_WO):
    """World points of one long side face of the brick at X_WO, away from its edges: one plane,
    which settles the offset along its normal (O's y) and the turn about z, but says nothing of
    x, z or the turn about y."""
    from softgrasp.models import brick_model
    from softgrasp.perception.icp import prepare

    surface = prepare(brick_model())
    side = surface.normals[:, 1] > 0.99
    lo, hi = surface.points[:, [0, 2]].min(0) + 0.008, surface.points[:, [0, 2]].max(0) - 0.008
    xz = surface.points[:, [0, 2]]
    pts_O = surface.points[side & np.all((xz > lo) & (xz < hi), axis=1)]
    assert len(pts_O) > 50
    return surface, pts_O @ X_WO[:3, :3].T + X_WO[:3, 3]


def test_grasp_prior_settles_what_the_view_cannot_and_the_data_the_rest():
    from scipy.spatial.transform import Rotation

    from softgrasp.perception.inhand import GraspPrior, batched_icp

    X_true = se3(rot_z(0.4), (0.6, 0.1, 0.05))
    surface, pts = _side_view(X_true)
    # Start 3 mm off along the brick, 2 mm off the face and 2 deg turned about y.
    turn_y = Rotation.from_euler("y", 2.0, degrees=True).as_matrix()
    start = X_true @ se3(turn_y, (0.003, 0.002, 0.0))
    schedule = (0.006,) * 10
    alone, _ = batched_icp(pts, surface, start[None], schedule)
    d = np.linalg.inv(X_true) @ alone[0]
    assert abs(d[0, 3] - 0.003) < 3e-4, d  # the data alone leave x where it started ...
    assert abs(d[1, 3]) < 2e-4, d  # ... and settle the face's offset
    assert pose_error(alone[0], X_true).deg > 1.5  # the turn about the face's normal stays
    # A prior centred on the truth (1 mm, 1 deg) but 2 mm off the face (its y is broad: 20 mm).
    prior_mean = X_true @ se3(None, (0.0, 0.002, 0.0))
    prior = GraspPrior((1.0, 20.0, 1.0), (1.0, 1.0, 1.0))
    scales = prior.scales(prior_mean[:3, :3])
    X, _ = batched_icp(pts, surface, start[None], schedule, prior=(prior_mean, scales))
    d = np.linalg.inv(X_true) @ X[0]
    assert np.hypot(d[0, 3], d[2, 3]) < 2e-4, d  # x, z: the prior's
    assert abs(d[1, 3]) < 2e-4, d  # the face's offset: the data's, not the prior's 2 mm
    assert pose_error(X[0], X_true).deg < 0.1


def test_grasp_prior_rejects_bad_spreads():
    from softgrasp.perception.inhand import GraspPrior

    with pytest.raises(ValueError, match="sigma_t_mm"):
        GraspPrior((1.0, 0.0, 1.0), (1.0, 1.0, 1.0))
    with pytest.raises(ValueError, match="sigma_r_deg"):
        GraspPrior((1.0, 1.0, 1.0), (1.0, 1.0))
