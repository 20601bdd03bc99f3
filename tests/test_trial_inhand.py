"""The in-hand stage on the simulated robot: labels from depth, the trained classifiers, Algorithm 2
after a real (physics) grasp, and its failures."""

from dataclasses import replace

import numpy as np
import pytest

from softgrasp.calibration import load_calibration
from softgrasp.experiments.finger_classifier import (
    TRAIN_LIGHTS,
    train_hand_classifier,
    training_views,
)
from softgrasp.geometry import PlanarNoise, pose_error, se3
from softgrasp.perception.hand_classifier import HandClassifier, mask_scores
from softgrasp.sim.robot_world import RobotWorld
from softgrasp.trial.grasp import execute_grasp
from softgrasp.trial.inhand import (
    InHandRecord,
    classifier_path,
    load_hand_classifier,
    localize_grasped,
    present_and_render,
    score_in_hand,
)


@pytest.fixture(scope="module")
def soft_grasp():
    """A soft grasp aimed 12 mm and 10 deg off, localized in the hand with the trained classifier."""
    with RobotWorld("soft", seed=0) as world:
        block = world.blocks[0]
        g = execute_grasp(
            world, block, PlanarNoise(0.012, -0.004, np.radians(10)).apply(world.X_WO(block))
        )
        assert g.grasped, g.outcome
        record = localize_grasped(world, block, g.X_EO_planned)
        return {
            "record": record,
            "X_EO_planned": g.X_EO_planned,
            "model": block.model,
            "hand_links": list(world.arm.hand.links),
            "arm": world.arm.body,
        }


@pytest.mark.slow
def test_in_hand_localization_beats_forward_kinematics_after_a_real_grasp(soft_grasp):
    rec: InHandRecord = soft_grasp["record"]
    assert rec.ok, rec.reason
    assert rec.error_before.mm > 3 or rec.error_before.deg > 3  # the grasp moved the block
    assert rec.error_after.mm < 1.5 and rec.error_after.deg < 2.0, (
        rec.error_before,
        rec.error_after,
    )
    assert rec.error_after.mm < rec.error_before.mm / 3
    assert rec.likelihood > 0.5
    # The estimate is the refined pose expressed in the believed hand frame.
    again = pose_error(rec.X_WE_fk @ rec.X_EO_est, rec.X_WO_true, soft_grasp["model"].symmetries)
    assert again.mm == pytest.approx(rec.error_after.mm, abs=1e-9)
    assert not np.allclose(rec.X_EO_est, soft_grasp["X_EO_planned"])


def test_trained_soft_classifier_finds_the_simulated_hand(soft_grasp):
    rec = soft_grasp["record"]
    assert rec.finger_mask_iou > 0.9
    truth = (rec.frame.seg_body == soft_grasp["arm"]) & np.isin(
        rec.frame.seg_link, soft_grasp["hand_links"]
    )
    scores = mask_scores(load_hand_classifier("soft").predict(rec.frame.rgb), truth)
    assert scores.precision > 0.95 and scores.recall > 0.95, scores
    assert {"mask", "erase", "icp", "total", "present"} <= set(rec.timings_ms)


@pytest.mark.slow
def test_depth_labels_never_call_the_table_or_a_block_hand():
    views = training_views("soft", seed=3, turns=(0.3,), pressures=(30.0,), lights=TRAIN_LIGHTS[:1])
    assert len(views) == 2 and "closed on a block" in views[-1].what
    for v in views:
        assert v.positive.sum() > 100, v.what
        # Scoring only: every pixel the depth rule calls hand is a finger in the simulator's segmentation.
        assert not (v.positive & ~v.truth).any(), v.what
        assert not (v.negative & v.truth).any(), v.what


def test_training_without_positive_pixels_is_a_clear_error():
    views = training_views(
        "soft", seed=3, turns=(0.0,), pressures=(0.0,), lights=TRAIN_LIGHTS[:1], with_block=False
    )
    empty = [replace(v, positive=np.zeros_like(v.positive)) for v in views]
    with pytest.raises(ValueError, match="0 positive"):
        train_hand_classifier("soft", views=empty)
    no_background = [replace(v, negative=np.zeros_like(v.negative)) for v in views]
    with pytest.raises(ValueError, match="0 negative"):
        train_hand_classifier("soft", views=no_background)


def test_committed_classifiers_load_and_unknown_hands_are_refused(tmp_path):
    for hand in ("soft", "hard"):
        clf = load_hand_classifier(hand)
        assert clf.posterior.shape == (256, 256) and 0 < clf.prior_hand < 0.5
    with pytest.raises(ValueError, match="unknown hand 'claw'"):
        load_hand_classifier("claw")
    assert classifier_path("soft").name == "soft.npz"


def test_a_mask_that_erases_everything_fails_with_a_reason_and_keeps_the_plan():
    everything = HandClassifier(np.ones((256, 256), np.float32), 0.5, (1, 1))
    with RobotWorld("soft", seed=0) as world:
        block = world.blocks[0]
        g = execute_grasp(world, block, world.X_WO(block))
        assert g.grasped
        presented = present_and_render(world, block, g.X_EO_planned)
    rec = score_in_hand(presented, block.model, g.X_EO_planned, everything, load_calibration())
    assert not rec.ok and rec.likelihood == 0.0 and rec.error_after is None
    assert "erased every depth reading" in rec.reason
    assert np.array_equal(rec.X_EO_est, g.X_EO_planned)
    assert rec.finger_mask_iou < 0.1
    # A start far outside the view is flagged too, never a silent wrong pose.
    away = se3(None, (0.0, 3.0, 0.0)) @ g.X_EO_planned  # 3 m beside the hand
    rec = score_in_hand(presented, block.model, away, None, load_calibration())
    assert not rec.ok and rec.likelihood == 0.0 and "outside the image" in rec.reason


def test_the_grasp_prior_widens_with_the_noise_of_the_plan():
    """Algorithm 2 trusts a plan made from Algorithm 1's pose more than one made under the paper's
    noise: the hand's two measured spreads at their levels, between them in between, no narrower
    than the precise one below it, and a bad noise level is named."""
    from softgrasp.params import GRASP_SPREAD_LEVELS_MM, SOFT_HAND
    from softgrasp.trial.inhand import grasp_spread_at, in_hand_params

    lo, hi = GRASP_SPREAD_LEVELS_MM
    t, r = grasp_spread_at("soft", hi)
    assert tuple(t) == SOFT_HAND.grasp_spread_t_mm  # exactly: Table 1's trials use them
    assert tuple(r) == SOFT_HAND.grasp_spread_r_deg
    t0, r0 = grasp_spread_at("soft", 0.0)
    np.testing.assert_allclose(t0, SOFT_HAND.grasp_spread_precise_t_mm)
    np.testing.assert_allclose(r0, SOFT_HAND.grasp_spread_precise_r_deg)
    t_mid, _ = grasp_spread_at("soft", (lo + hi) / 2)
    assert np.all(t_mid > np.minimum(t0, t)) and np.all(t_mid < np.maximum(t0, t))
    assert in_hand_params("soft", 0.0).prior.sigma_t_mm == tuple(t0)
    with pytest.raises(ValueError, match="non-negative number of mm"):
        grasp_spread_at("soft", -1.0)
