"""Dual-arm assembly in the air: the torso's two arms, the end grasps and the seat they plan, and the
staged outcomes of a trial (physics decides them)."""

from dataclasses import replace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from softgrasp.calibration import load_calibration
from softgrasp.experiments.inair_results import inair_table
from softgrasp.experiments.repeatability import mean_poses
from softgrasp.geometry import invert, rot_z, se3
from softgrasp.params import BRICK
from softgrasp.params.inair import IN_AIR, TORSO
from softgrasp.sim.dual_arm import flange_xyz, side_arms
from softgrasp.sim.robot_world import ArmCollision
from softgrasp.trial.inair import (
    OFFSET_KEYS,
    OUTCOMES,
    STAGES,
    end_grasps,
    free_end,
    hold_pose,
    pose_offset,
    run_inair_trial,
    seat_pose,
    stacked_offset,
)
from softgrasp.trial.world import AssemblyWorld, process_model


def test_the_torso_mounts_are_mirror_images_and_the_postures_reach_their_targets():
    (xl, yl, zl), yaw_l = TORSO.s0_pose("left")
    (xr, yr, zr), yaw_r = TORSO.s0_pose("right")
    assert (xl, zl) == pytest.approx((xr, zr)) and yl == pytest.approx(-yr)
    assert yaw_l == pytest.approx(-yaw_r) == pytest.approx(0.7854)
    assert yl - yr == pytest.approx(0.518, abs=1e-3)  # baxter_description's S0 axes
    arms = side_arms()
    np.testing.assert_allclose(
        flange_xyz(arms["left"].ready, arms["left"]), (0.72, 0.10, 1.00), atol=2e-4
    )
    np.testing.assert_allclose(
        flange_xyz(arms["right"].ready, arms["right"]), (0.72, -0.10, 1.00), atol=2e-4
    )
    # Each arm its own fixed error and per-move stream.
    assert arms["left"].joint_offset_seed != arms["right"].joint_offset_seed
    assert arms["left"].move_error_stream != arms["right"].move_error_stream
    with pytest.raises(ValueError, match="side"):
        TORSO.s0_pose("middle")


def test_arms_that_touch_stop_the_robot():
    with AssemblyWorld("hard", seed=0, n_blocks=2, arms=side_arms()) as world:
        world.wait(0.1)  # at home, apart: no collision
        target = se3(np.diag([1.0, -1.0, -1.0]), (0.60, 0.0, 1.0))
        with world.using("left") as left:
            q = left.ik(target)
            world.follow([left.measured_q(), q], [0.0, 1.0])
        with world.using("right") as right, pytest.raises(ArmCollision, match="left and right"):
            q = right.ik(target)
            world.follow([right.measured_q(), q], [0.0, 1.0])
    with pytest.raises(ValueError, match="no arm 'middle'"):
        with AssemblyWorld("hard", seed=0, n_blocks=2, arms=side_arms()) as world:
            with world.using("middle"):
                pass


@pytest.mark.parametrize("hand", ["soft", "hard"])
def test_end_grasps_leave_the_far_half_free_and_lean_outwards(hand):
    model = process_model()
    for X_EO in end_grasps(model, hand):
        X_OE = invert(X_EO)
        s = free_end(X_EO)
        slide = IN_AIR.end_grasp_soft if hand == "soft" else IN_AIR.end_grasp_hard
        # The hand's axis meets the brick's centre line at the held end, not at the free one.
        along = X_OE[:3, 2]  # E's z in O: down through the brick
        t = -X_OE[2, 3] / along[2]
        hit = X_OE[:3, 3] + t * along
        assert hit[0] == pytest.approx(-s * slide, abs=1e-9)
        # The hand's top (its flange side, -z of E) leans away from the free end.
        assert -along[0] * s < 0 and np.degrees(np.arccos(-along[2])) > 1.0


def test_the_seat_puts_the_upper_brick_two_pitches_along_on_top_whichever_symmetric_frame():
    model = process_model()
    grasps = end_grasps(model, "soft")
    X_EO_low, X_EO_up = grasps[0], grasps[1]
    X_WC = load_calibration()
    X_WE_hold = hold_pose(X_EO_low, X_WC, towards=np.array([0.0, -1.0, 0.0]))
    X_W_low = X_WE_hold @ X_EO_low
    # The free end points at the press arm (-y), the brick upright.
    free_W = X_W_low[:3, :3] @ [free_end(X_EO_low), 0.0, 0.0]
    np.testing.assert_allclose(free_W, [0.0, -1.0, 0.0], atol=1e-9)
    # Turned towards the sensor (at smaller x than the hold point), its end face in view.
    X_turned = hold_pose(X_EO_low, X_WC, np.array([0.0, -1.0, 0.0]), turn_deg=45.0) @ X_EO_low
    free_turned = X_turned[:3, :3] @ [free_end(X_EO_low), 0.0, 0.0]
    np.testing.assert_allclose(free_turned, [-np.sqrt(0.5), -np.sqrt(0.5), 0.0], atol=1e-9)
    X_WE_seat = seat_pose(X_W_low, X_EO_low, X_EO_up)
    X_W_up = X_WE_seat @ X_EO_up
    X_01 = invert(X_W_low) @ X_W_up
    assert X_01[2, 3] == pytest.approx(BRICK.height)
    assert X_01[0, 3] * free_end(X_EO_low) == pytest.approx(IN_AIR.stack_pitches * BRICK.pitch)
    # The upper hand sits beyond the stack, away from the lower hand (-y in W).
    assert X_WE_seat[1, 3] < X_W_up[1, 3] < X_W_low[1, 3] < X_WE_hold[1, 3]
    # A belief in the other symmetric frame of either brick plans the same hand pose.
    S = se3(rot_z(np.pi))
    for W_low, low, up in ((X_W_low @ S, X_EO_low @ S, X_EO_up), (X_W_low, X_EO_low, X_EO_up @ S)):
        np.testing.assert_allclose(seat_pose(W_low, low, up), X_WE_seat, atol=1e-12)
    np.testing.assert_allclose(stacked_offset(X_EO_low, X_EO_up), X_01, atol=1e-12)


def test_pose_offset_is_blind_to_the_bricks_half_turn():
    model = process_model()
    X = se3(rot_z(0.3), (0.5, 0.1, 0.9))
    Y = X @ se3(rot_z(np.pi + np.radians(2.0)), (0.001, -0.002, 0.0))
    e = pose_offset(X, Y, model.symmetries)
    assert abs(e["yaw_deg"]) == pytest.approx(2.0, abs=1e-6)
    assert abs(e["x_mm"]) == pytest.approx(1.0, abs=1e-6) and abs(e["y_mm"]) == pytest.approx(
        2.0, abs=1e-6
    )
    tilted = Y @ se3(Rotation.from_euler("x", 1.5, degrees=True).as_matrix())
    assert pose_offset(X, tilted, model.symmetries)["tilt_deg"] == pytest.approx(1.5, abs=1e-3)


@pytest.mark.slow
def test_a_brick_out_of_reach_is_an_unreachable_trial_not_a_crash():
    X_left, X_right = mean_poses()
    far = X_left.copy()
    far[:3, 3] = (1.60, 0.30, X_left[2, 3])  # beyond the arm's 1.04 m reach
    r = run_inair_trial("H", 0, "noise", noise=[(0, 0, 0), (0, 0, 0)], X_bar=[far, X_right])
    assert r.outcome == "unreachable" and "reach" in r.reason
    assert r.stages == [] and r.outcome in OUTCOMES


@pytest.mark.slow
def test_an_in_air_trial_reaches_its_stages_in_order_and_is_deterministic():
    a = run_inair_trial("S", 1, "complete")
    b = run_inair_trial("S", 1, "complete")
    assert a.stages == [s for s in STAGES if s in a.stages]  # a prefix of the stages, in order
    assert a.stages[:2] == ["grasped", "lifted"]  # both soft end grasps hold the brick in the air
    assert a.outcome == b.outcome and a.outcome in OUTCOMES or a.outcome.startswith("off_by_")
    np.testing.assert_array_equal(a.final_X_WO, b.final_X_WO)
    assert a.relative_error is not None  # the press arm reached the seat's approach


def test_bad_input_is_named():
    with pytest.raises(Exception, match="one noise draw per brick"):
        run_inair_trial("S", 0, "noise", noise=[(1, 2, 3)], X_bar=mean_poses())
    with pytest.raises(Exception, match="hold_arm"):
        run_inair_trial("S", 0, "complete", p=replace(IN_AIR, hold_arm="middle"))


def test_the_study_draws_two_noises_per_trial_and_tables_every_stage(tmp_path):
    from softgrasp.experiments import inair

    specs = inair.inair_specs(3, ["S", "SI"])
    assert len(specs) == 2 * 2 * 3
    noise = [s for s in specs if s.experiment == "inair_noise"]
    assert all(s.noise is not None and len(s.extra) == 3 for s in noise)
    assert noise[0].noise != tuple(v for _, v in noise[0].extra)  # one draw per brick
    assert inair.noise_pairs(3) == inair.noise_pairs(3)  # seeded
    results = inair.results_file(tmp_path / "inair.csv")
    assert set(inair.MEASURED) <= set(results.columns)

    def row(scenario, config, outcome, stages):
        return {
            "experiment": scenario,
            "config": config,
            "outcome": outcome,
            "grasped": int("grasped" in stages),
            **{f"reached_{s}": int(s in stages) for s in STAGES[1:]},
            **{f"{kind}_{k}": 1.0 for kind in ("relative", "belief") for k in OFFSET_KEYS},
        }

    rows = [
        row("inair_complete", "SI", "held", list(STAGES)),
        row("inair_complete", "SI", "jam", ["grasped", "lifted", "in_contact"]),
    ]
    text = inair_table(rows)
    line = next(ln for ln in text.splitlines() if "| SI |" in ln)
    cells = [c.strip() for c in line.split("|")[1:-1]]
    assert cells[2] == "2" and cells[3].startswith("100%") and cells[7].startswith("50%")
    assert "jam 1" in line and "1.0 / 1.0 mm, 1.0 / 1.0 deg (2)" in line


def test_the_capture_region_is_the_tabletop_maps_grid_for_both_hands():
    from softgrasp.experiments import inair
    from softgrasp.experiments.capture_map import CAPTURE_MAP

    specs = inair.capture_specs()
    assert [s.noise for s in specs if s.config == "S"] == CAPTURE_MAP.offsets()
    assert {s.config for s in specs} == set(CAPTURE_MAP.configs)
    assert {s.experiment for s in specs} == {inair.CAPTURE} and {s.seed for s in specs} == {0}
    with pytest.raises(Exception, match="seat_offset"):
        run_inair_trial("S", 0, "noise", [(0, 0, 0)] * 2, mean_poses(), seat_offset=(1.0, 2.0))


@pytest.mark.slow
def test_arms_that_touch_during_a_trial_end_it_as_an_arm_collision():
    def push(stage, world):
        # After the hold arm has brought its brick before the sensor, drive the press arm's hand
        # into the hold hand's place.
        if stage == "inhand_hold":
            held = world.arms["left"].end_effector_pose()
            with world.using("right") as right:
                target = se3(np.diag([1.0, -1.0, -1.0]), held[:3, 3])
                q = right.ik(target)
                assert q is not None
                world.follow([right.measured_q(), q], [0.0, 1.0])

    r = run_inair_trial("H", 21, "complete", on_stage=push)
    assert r.outcome == "arm_collision" and "left and right" in r.reason
    assert r.stages == ["grasped", "lifted"] and r.relative_error is None


def test_the_doubling_compares_medians_and_rms_against_the_tabletop_touch():
    from softgrasp.experiments.inair_results import doubling, doubling_table

    def row(x_mm, y_mm):
        offsets = {"x_mm": x_mm, "y_mm": y_mm, "yaw_deg": 0.0, "tilt_deg": 0.0}
        return {
            "experiment": "inair_complete",
            "config": "SI",
            **{f"{kind}_{k}": v for kind in ("relative", "belief") for k, v in offsets.items()},
        }

    rows = [row(3.0, 4.0), row(0.6, 0.8), row(0.0, 1.0)]  # |(x, y)| 5, 1, 1 mm
    budget = {
        "summary": {"SI": {"truth_rms_mm": 2.0}},
        "rows": [
            {"config": "SI", "variant": "all", "truth": [0.0, 0.5, 0.1]},
            {"config": "SI", "variant": "all", "truth": [0.0, 2.0, 0.1]},
            {"config": "SI", "variant": "-sensor", "truth": [9.0, 9.0, 0.0]},  # not every source on
        ],
    }
    s = doubling(rows, budget)["SI"]
    assert s["n"] == 3 and s["inair_median_mm"] == pytest.approx(1.0)
    assert s["inair_rms_mm"] == pytest.approx(np.sqrt(9.0))
    assert s["tabletop_n"] == 2 and s["tabletop_median_mm"] == pytest.approx(1.25)
    assert s["ratio"] == pytest.approx(1.5) and s["median_ratio"] == pytest.approx(0.8)
    assert "| SI | 3 | 3.00 | 1.00 |" in doubling_table({"SI": s})
