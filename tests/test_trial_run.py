"""The assembly trial through the real pipeline: grasp, carry, insert, lift, decided by physics."""

import numpy as np
import pytest

from softgrasp.configs import CONFIGS, OUTCOMES, check_noise
from softgrasp.experiments.repeatability import mean_poses
from softgrasp.geometry import se3
from softgrasp.params import BRICK
from softgrasp.trial.insertion import stacked_pose
from softgrasp.trial.run import run_trial
from softgrasp.trial.world import noise_scene_poses


@pytest.mark.slow
def test_aligned_insertion_assembles_and_lifts_both_blocks():
    r = run_trial("S", 0, "noise", None, X_bar=mean_poses())
    assert r.grasped and r.assembled and r.outcome == "assembly"
    assert r.stack_offset_mm < 2.0  # seated directly on top (X_bar_1^0), not one stud over
    lower, upper = np.asarray(r.final_X_WO[1]), np.asarray(r.final_X_WO[0])
    assert lower[2, 3] > 0.75 + 0.05  # the lower brick rose with the upper one
    assert upper[2, 3] - lower[2, 3] == pytest.approx(BRICK.height, abs=1e-3)


@pytest.mark.slow
def test_a_large_offset_without_in_hand_localization_fails_the_assembly():
    """8 mm (half a stud pitch) along the brick's length: the closing fingers re-centre the brick
    across its width, not along it, so the planned grasp is 8 mm off and the brick lands on the
    studs (15 mm would seat it one stud over, which the paper's test counts as assembled)."""
    r = run_trial("S", 0, "noise", (8.0, 0.0, 0.0), X_bar=mean_poses())
    assert r.grasped and not r.assembled and r.outcome == "grasp_only"
    lower = np.asarray(r.final_X_WO[1])
    assert lower[2, 3] < 0.75 + 0.02  # the lower brick stayed on the table


@pytest.mark.slow
def test_same_seed_and_noise_give_the_same_outcome_and_final_poses():
    a = run_trial("H", 4, "noise", (5.0, -4.0, 3.0), X_bar=mean_poses())
    b = run_trial("H", 4, "noise", (5.0, -4.0, 3.0), X_bar=mean_poses())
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
        (dict(config="H", seed=0), "needs the blocks' believed poses"),
        (
            dict(config="H", seed=0, noise=(1, 0, 0), X_bar=[np.eye(4)] * 2, sigma_t_mm=-1.0),
            "non-negative number",
        ),
        (dict(config="H", seed=0, scenario="complete", sigma_t_mm=5.0), "adds no pose noise"),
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


def test_carry_drift_ends_in_free_air_before_the_first_touch_and_the_yield_at_the_guard_stop(
    monkeypatch,
):
    """The drift ends at the guard's last check that found the lower brick untouched (a hard touch
    turns a softly held brick by degrees within the checks' few milliseconds); the yield runs from
    there to where the guarded descent stopped."""
    import softgrasp.trial.run as trial_run
    from softgrasp.geometry import pose_error

    seen, order, checks = {}, [], []  # checks: (touching, X_EO) at every guard check

    def X_EO(world):
        return np.linalg.inv(world.arm.true_tool_pose()) @ world.X_WO(seen["block"])

    def watch(stage, world):
        if stage == "hold":  # the picked block is the left one (larger y) until it is carried
            seen["block"] = max(world.blocks, key=lambda b: world.X_WO(b)[1, 3])
            seen["lower"] = next(b for b in world.blocks if b is not seen["block"])
            seen["world"] = world
        if stage in ("hold", "touch", "contact"):
            order.append(stage)
            seen[stage] = X_EO(world)
        if stage == "touch":  # the lower brick touches something besides the table
            others = {pt[2] for pt in world.client.getContactPoints(bodyA=seen["lower"].body)}
            seen["touched"] = others - {world.table}
            seen["robot"] = world.arm.body

    touches = trial_run.touches_besides

    def touches_watched(client, body, ignore):
        touching = touches(client, body, ignore)
        checks.append((touching, X_EO(seen["world"])))
        return touching

    monkeypatch.setattr(trial_run, "touches_besides", touches_watched)
    r = run_trial("H", 0, "noise", None, X_bar=mean_poses(), on_stage=watch)
    assert r.grasped and order == ["hold", "touch", "contact"]
    assert seen["touched"] and seen["touched"] <= {seen["block"].body, seen["robot"]}
    touched = [t for t, _ in checks]
    assert len(checks) > 10 and touched[-1] and not any(touched[:-1])  # checked until the touch
    in_free_air = checks[-2][1]
    drift = pose_error(in_free_air, seen["hold"])
    assert r.carry_drift["mm"] == pytest.approx(drift.mm, abs=1e-3)
    assert r.carry_drift["deg"] == pytest.approx(drift.deg, abs=1e-3)
    yielded = pose_error(seen["contact"], in_free_air)
    assert r.contact_yield["mm"] == pytest.approx(yielded.mm, abs=1e-3)
    assert r.contact_yield["deg"] == pytest.approx(yielded.deg, abs=1e-3)
    assert r.carry_drift["mm"] < 5.0 and r.carry_drift["deg"] < 5.0  # the jaws hold the brick
    assert r.lower_moved["mm"] < 0.05  # nothing touched the other brick
    missed = run_trial("H", 0, "noise", (0.0, 120.0, 0.0), X_bar=mean_poses())
    assert not missed.grasped and missed.carry_drift is None and missed.contact_yield is None
    assert missed.lower_moved is None


def test_lower_moved_is_how_far_the_other_brick_went_before_the_insertion():
    """The other brick shoved 20 mm along the table after the grasp (as an open hand's finger
    would knock it): the record says so, and the insertion, aimed at its stale pose, fails."""
    from softgrasp.sim.bodies import set_base_pose

    def shove(stage, world):
        if stage == "hold":
            other = min(world.blocks, key=lambda b: world.X_WO(b)[1, 3])  # the right one
            X = world.X_WO(other)
            X[0, 3] += 0.020
            set_base_pose(world.client, other.body, X)

    r = run_trial("H", 0, "noise", None, X_bar=mean_poses(), on_stage=shove)
    assert r.grasped and not r.assembled
    assert r.lower_moved["mm"] == pytest.approx(20.0, abs=0.5)


def test_belief_sigma_is_the_noise_level_the_plan_was_drawn_at():
    from softgrasp.trial.run import belief_sigma

    assert belief_sigma("complete", None) == 0.0  # Algorithm 1's own belief
    assert belief_sigma("noise", None) == 0.0  # the mean of the repeated localizations
    assert belief_sigma("noise", (3.0, 0.0, 0.0)) == 20.0  # Table 1: the paper's noise
    assert belief_sigma("noise", (0.0, 0.0, 0.0), 30.0) == 30.0  # a sweep level


@pytest.mark.slow
def test_a_branched_pair_gives_the_records_of_two_trials_run_alone():
    """H and HI share their grasp: run once and forked (trial.branch), each record is the one
    its trial gives alone, bit for bit (timings aside)."""
    from softgrasp.trial.run import run_trial_branched

    def same(a, b):
        a, b = a.to_dict(), b.to_dict()
        a.pop("timings_ms"), b.pop("timings_ms")
        return a == b

    noise = (4.0, -3.0, 5.0)
    with_iol, without = run_trial_branched("HI", "H", 2, "noise", noise, X_bar=mean_poses())
    assert with_iol.config == "HI" and without.config == "H"
    assert same(with_iol, run_trial("HI", 2, "noise", noise, X_bar=mean_poses()))
    assert same(without, run_trial("H", 2, "noise", noise, X_bar=mean_poses()))
    assert without.timings_ms["total"] > without.timings_ms["grasp_hold"]
    with pytest.raises(ValueError, match="two configurations of one hand"):
        run_trial_branched("HI", "S", 2, "noise", noise, X_bar=mean_poses())


def test_an_unknown_in_hand_posture_is_refused_by_name():
    from dataclasses import replace

    from softgrasp.params import ASSEMBLY
    from softgrasp.trial.insertion import inspection_pose

    with pytest.raises(ValueError, match="inspect_at must be one of sensor, above, got 'nowhere'"):
        inspection_pose(None, np.eye(4), np.eye(4), replace(ASSEMBLY, inspect_at="nowhere"))
    assert inspection_pose(None, np.eye(4), np.eye(4)) is None  # the default: before the sensor
