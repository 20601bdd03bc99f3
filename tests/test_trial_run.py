"""The assembly trial through the real pipeline: grasp, carry, insert, lift, decided by physics."""

import numpy as np
import pytest

from softgrasp.experiments.repeatability import mean_poses
from softgrasp.geometry import se3
from softgrasp.params import BRICK
from softgrasp.trial.configs import CONFIGS, OUTCOMES, check_noise
from softgrasp.trial.insertion import stacked_pose
from softgrasp.trial.run import run_trial
from softgrasp.trial.world import noise_scene_poses


def test_aligned_insertion_assembles_and_lifts_both_blocks():
    r = run_trial("S", 0, "noise", None)
    assert r.grasped and r.assembled and r.outcome == "assembly"
    assert r.stack_offset_mm < 2.0  # seated directly on top (X_bar_1^0), not one stud over
    lower, upper = np.asarray(r.final_X_WO[1]), np.asarray(r.final_X_WO[0])
    assert lower[2, 3] > 0.75 + 0.05  # the lower brick rose with the upper one
    assert upper[2, 3] - lower[2, 3] == pytest.approx(BRICK.height, abs=1e-3)


def test_a_large_offset_without_in_hand_localization_fails_the_assembly():
    """8 mm (half a stud pitch) along the brick's length: the closing fingers re-centre the brick
    across its width, not along it, so the planned grasp is 8 mm off and the brick lands on the
    studs (15 mm would seat it one stud over, which the paper's test counts as assembled)."""
    r = run_trial("S", 0, "noise", (8.0, 0.0, 0.0))
    assert r.grasped and not r.assembled and r.outcome == "grasp_only"
    lower = np.asarray(r.final_X_WO[1])
    assert lower[2, 3] < 0.75 + 0.02  # the lower brick stayed on the table


def test_same_seed_and_noise_give_the_same_outcome_and_final_poses():
    a = run_trial("H", 4, "noise", (5.0, -4.0, 3.0))
    b = run_trial("H", 4, "noise", (5.0, -4.0, 3.0))
    assert a.outcome == b.outcome and a.outcome in OUTCOMES
    np.testing.assert_array_equal(a.final_X_WO, b.final_X_WO)


def test_noise_scenario_starts_from_the_saved_mean_poses():
    X_left, X_right = mean_poses()
    placed = noise_scene_poses()
    assert placed[0][1, 3] > placed[1][1, 3]  # the picked (left) block has the larger y
    for X_mean, X_placed in zip((X_left, X_right), placed):
        assert np.linalg.norm(X_mean[:2, 3] - X_placed[:2, 3]) < 0.002


def test_stacked_pose_is_directly_on_top_nearest_the_current_orientation():
    from softgrasp.geometry import rot_z
    from softgrasp.models import load_model

    model = load_model("duplo_2x4")
    X0 = se3(rot_z(0.3), (0.7, 0.0, 0.76))
    X1 = stacked_pose(X0, se3(rot_z(0.3 + np.pi - 0.1)), model)
    np.testing.assert_allclose(X1[:3, 3], X0[:3, 3] + [0, 0, BRICK.height], atol=1e-12)
    np.testing.assert_allclose(X1[:3, :3], rot_z(0.3 + np.pi), atol=1e-12)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(config="X", seed=0), "unknown config 'X'"),
        (dict(config="H", seed=0, scenario="table"), "unknown scenario 'table'"),
        (dict(config="H", seed=0, scenario="complete", noise=(1, 0, 0)), "adds no pose noise"),
        (dict(config="H", seed=0, noise=(1, 2)), "three finite numbers"),
        (dict(config="H", seed=0, noise=(1, "a", 2)), "three numbers"),
        (dict(config="H", seed=0, noise=(1, float("inf"), 2)), "three finite numbers"),
    ],
)
def test_bad_input_is_a_clear_error(kwargs, message):
    with pytest.raises(ValueError, match=message):
        run_trial(**kwargs)


def test_configurations_differ_only_in_hand_and_in_hand_localization():
    assert CONFIGS == {
        "H": ("hard", False),
        "HI": ("hard", True),
        "S": ("soft", False),
        "SI": ("soft", True),
    }
    assert check_noise(None) is None and check_noise([1, 2, 3]) == (1.0, 2.0, 3.0)


def test_carry_drift_is_the_true_in_hand_motion_from_the_grasp_to_first_contact():
    from softgrasp.geometry import pose_error

    seen = {}

    def watch(stage, world):
        if stage == "hold":  # the picked block is the left one (larger y) until it is carried
            seen["block"] = max(world.blocks, key=lambda b: world.X_WO(b)[1, 3])
        if stage in ("hold", "contact"):
            X_WO = world.X_WO(seen["block"])
            seen[stage] = np.linalg.inv(world.arm.true_tool_pose()) @ X_WO

    r = run_trial("H", 0, "noise", None, on_stage=watch)
    assert r.grasped and set(seen) == {"block", "hold", "contact"}
    want = pose_error(seen["contact"], seen["hold"])
    assert r.carry_drift["mm"] == pytest.approx(want.mm, abs=1e-3)
    assert r.carry_drift["mm"] < 5.0 and r.carry_drift["deg"] < 5.0  # the jaws hold the brick
    missed = run_trial("H", 0, "noise", (0.0, 120.0, 0.0))
    assert not missed.grasped and missed.carry_drift is None
