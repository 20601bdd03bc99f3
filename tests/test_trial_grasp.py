from dataclasses import replace

import numpy as np
import pytest

from softgrasp.experiments.grasp_tolerance import grasp_with_noise
from softgrasp.geometry import PlanarNoise, invert, rot_z, se3
from softgrasp.models import load_model
from softgrasp.params import BRICK, GRASP, SOFT_HAND, TABLE
from softgrasp.trial.grasp import grasp_poses, on_table

NO_NOISE = PlanarNoise(0.0, 0.0, 0.0)


@pytest.fixture(scope="module")
def clean():
    """One noise-free trial per hand on the same seeded scene."""
    return {cfg: grasp_with_noise(cfg, 3, NO_NOISE) for cfg in ("H", "S")}


@pytest.mark.parametrize("cfg", ["H", "S"])
@pytest.mark.slow
def test_noise_free_grasp_lifts_the_block_with_the_hand(clean, cfg):
    result, truth = clean[cfg]
    assert result.outcome == "grasped"
    assert result.lift_height >= GRASP.success_height
    # The block went up with the hand: its final height is about the lift above the table.
    z = truth["objects"][0]["X_WO"][2][3]
    assert z - (TABLE.top_height + BRICK.height / 2) > 0.8 * GRASP.lift_height
    assert result.grasp_shift.mm < 15 and result.grasp_shift.deg < 10


@pytest.mark.parametrize("cfg", ["H", "S"])
def test_no_finger_passes_through_the_block(clean, cfg):
    result, _ = clean[cfg]
    assert result.max_penetration < 0.002  # m: contacts, not interpenetration


def test_inhand_error_is_what_fk_and_the_planned_grasp_get_wrong(clean):
    result, _ = clean["S"]
    X_believed = result.X_WE_believed @ result.X_EO_planned
    assert np.linalg.norm(X_believed[:3, 3] - result.X_WO_true[:3, 3]) * 1e3 == pytest.approx(
        result.inhand_error.mm, abs=1e-6
    )
    assert result.inhand_error.mm > 0.1  # never exactly the plan: the grasp moved the block


def test_soft_hand_catches_an_off_centre_block_and_holds_it_off_plan():
    result, _ = grasp_with_noise("S", 3, PlanarNoise(0.012, 0.010, np.radians(10)))
    assert result.outcome == "grasped"
    assert result.grasp_shift.mm > 5  # the fingers pulled it towards the hand's centre


def test_a_jaw_landing_on_the_brick_stops_the_descent_and_the_grasp():
    """Aimed 24 mm across the brick's width, one of the 57.7 mm jaws' tips comes down on its top:
    the guarded descent stops there and the hand never closes, as on the robot."""
    result, truth = grasp_with_noise("H", 3, PlanarNoise(0.0, 0.024, 0.0))
    assert result.outcome == "blocked" and not result.grasped
    X_WO = np.asarray(truth["objects"][0]["X_WO"])
    assert on_table(X_WO) and X_WO[2, 3] < TABLE.top_height + BRICK.height  # never lifted
    assert result.max_penetration < 0.002


@pytest.mark.slow
def test_same_seed_and_noise_give_the_same_outcome_and_final_poses():
    noise = PlanarNoise(0.008, -0.005, np.radians(7))
    (a, ta), (b, tb) = grasp_with_noise("S", 5, noise), grasp_with_noise("S", 5, noise)
    assert a.outcome == b.outcome
    assert np.array_equal(a.X_WO_true, b.X_WO_true) and np.array_equal(a.X_EO_true, b.X_EO_true)
    assert ta["objects"] == tb["objects"]


def test_out_of_reach_block_is_an_outcome_not_a_crash():
    far = se3(rot_z(0.3), (1.15, 0.55, TABLE.top_height + BRICK.height / 2))
    result, _ = grasp_with_noise("H", 0, NO_NOISE, n_blocks=1, poses=[far])
    assert result.outcome == "unreachable"
    assert result.inhand_error is None and not result.grasped


def test_grasp_poses_put_the_jaws_above_the_table_and_the_soft_post_on_the_studs():
    model = load_model("duplo_2x4")
    X_WO = se3(rot_z(0.4), (0.7, 0.0, TABLE.top_height + BRICK.height / 2))
    for X_EO in grasp_poses(model, "hard"):
        X_WE = X_WO @ invert(X_EO)
        assert X_WE[2, 3] - TABLE.top_height == pytest.approx(GRASP.tip_clearance_hard, abs=1e-9)
        assert X_WE[:3, 2] @ [0, 0, 1] == pytest.approx(-1.0)  # pointing down
        # Closing direction across the brick's width.
        assert abs(X_WE[:3, 0] @ X_WO[:3, 1]) == pytest.approx(1.0)
    X_WE = X_WO @ invert(grasp_poses(model, "soft")[0])
    assert X_WE[2, 3] - TABLE.top_height == pytest.approx(SOFT_HAND.grasp_height, abs=1e-9)
    # The palm post's foot (post_bottom_above_E up from E, against E's z) is on the stud tops.
    foot = X_WE[2, 3] + SOFT_HAND.post_bottom_above_E
    top = TABLE.top_height + BRICK.height + BRICK.stud_height
    assert foot == pytest.approx(top + SOFT_HAND.post_gap, abs=1e-9)
    # A variant hand's own grasp height is used when its parameters are given.
    low = replace(SOFT_HAND, tip_clearance=0.001)
    X_low = X_WO @ invert(grasp_poses(model, "soft", hand_params=low)[0])
    assert X_WE[2, 3] - X_low[2, 3] == pytest.approx(SOFT_HAND.tip_clearance - 0.001, abs=1e-9)


def test_on_table():
    assert on_table(se3(None, (0.8, 0.0, TABLE.top_height + 0.01)))
    assert not on_table(se3(None, (0.8, 0.0, 0.02)))  # on the floor
    assert not on_table(se3(None, (1.5, 0.0, TABLE.top_height + 0.01)))


def test_unknown_config_is_a_clear_error():
    with pytest.raises(ValueError, match="unknown config 'X'"):
        grasp_with_noise("X", 0)


def test_present_pose_is_reachable_and_holds_the_block_on_the_optical_axis():
    from softgrasp.camera import RgbdCamera
    from softgrasp.params import ARM
    from softgrasp.sim.arm import inverse_kinematics
    from softgrasp.trial.inhand import present_pose

    X_WC = RgbdCamera.mounted().X_WC
    from softgrasp.params import HARD_GRIPPER, SOFT_HAND

    for hand, tool in (("soft", SOFT_HAND.length), ("hard", HARD_GRIPPER.length)):
        X_EO = grasp_poses(load_model("duplo_2x4"), hand)[0]
        X_WE = present_pose(X_EO, X_WC)
        p_C = (invert(X_WC) @ X_WE @ X_EO)[:3, 3]
        assert p_C[:2] == pytest.approx([0.0, 0.0], abs=1e-9) and p_C[2] == pytest.approx(
            ARM.present_distance
        )
        assert any(
            inverse_kinematics(X_WE @ se3(rot_z(a)), ARM.ready, tool) is not None
            for a in (0, np.pi)
        )


def test_every_grasp_outcome_has_a_colour_in_the_outcome_plots():
    from softgrasp.trial.grasp import GRASP_OUTCOMES
    from softgrasp.viz.grasp import OUTCOME_COLOURS

    assert set(OUTCOME_COLOURS) == set(GRASP_OUTCOMES)


@pytest.mark.slow
def test_reading_the_true_tool_pose_between_steps_leaves_the_grasp_as_it_is():
    """Scoring and probes read the true tool pose (Bullet's forward kinematics) between steps: a
    soft grasp read at the end of every stage ends bit for bit where it ends without the reads."""
    noise = PlanarNoise(0.008, -0.003, np.radians(6.0))  # a grasp off the brick's centre

    def read(stage, world):
        world.arm.true_tool_pose()

    plain, _ = grasp_with_noise("S", 3, noise)
    watched, _ = grasp_with_noise("S", 3, noise, on_stage=read)
    assert plain.outcome == "grasped"
    assert np.array_equal(plain.X_EO_true, watched.X_EO_true)
