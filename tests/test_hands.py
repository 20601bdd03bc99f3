import colorsys
from dataclasses import replace

import numpy as np
import pytest

from softgrasp.experiments import hand_validation as hv
from softgrasp.params import BLOCK_COLOURS, HARD_GRIPPER, SOFT_HAND, TABLE
from softgrasp.sim.arm import Arm
from softgrasp.sim.hands import (
    HandParameterError,
    configure_physics,
    free_fingertip,
    hand_class,
    settle_check,
    slot_for,
)
from softgrasp.sim.scene import connect


def _world(p):
    c = connect()
    c.setGravity(0, 0, -9.81)
    configure_physics(c, p)  # the step, iterations and solver the hand is validated at
    return c


@pytest.fixture()
def world():
    c = _world(SOFT_HAND)
    yield c
    c.disconnect()


@pytest.fixture()
def hard_world():
    c = _world(HARD_GRIPPER)
    yield c
    c.disconnect()


def run(c, arm, seconds):
    dt = float(c.getPhysicsEngineParameters()["fixedTimeStep"])
    for _ in range(int(round(seconds / dt))):
        arm.hand.before_step(dt)
        c.stepSimulation()


def test_every_finger_segment_is_its_own_link_on_a_bending_and_an_off_axis_joint(world):
    arm = Arm(world, "soft")
    segs = arm.hand.segment_links()
    assert (
        segs.shape == (SOFT_HAND.n_fingers, SOFT_HAND.n_segments)
        and len(set(segs.ravel())) == segs.size
    )
    assert len(arm.hand.bend_joints) == len(arm.hand.lateral_joints) == segs.size
    assert set(segs.ravel()) <= set(arm.hand.finger_links)  # the in-hand mask covers every segment
    assert 2 <= SOFT_HAND.lateral_ratio <= 5  # SoMo: off-axis 2-5x stiffer


def test_finger_colour_is_distinct_from_blocks_and_table():
    hue = lambda rgba: colorsys.rgb_to_hsv(*rgba[:3])
    h, s, _ = hue(SOFT_HAND.rgba)
    assert s > 0.4  # saturated, unlike the grey table
    assert hue(TABLE.rgba)[1] < 0.15
    for rgba in BLOCK_COLOURS.values():
        d = abs(h - hue(rgba)[0])
        assert min(d, 1 - d) > 0.1  # more than 36 degrees of hue from every block colour


def test_soft_hand_is_open_at_the_stated_span_and_bends_freely_to_tau_over_k(world):
    world.setGravity(0, 0, 0)  # free bending: tau / k on every joint, no load
    arm = Arm(world, "soft")
    run(world, arm, 0.3)
    tips = fingertip_positions(world, arm)
    span = np.linalg.norm(tips[0] - tips[2]) - SOFT_HAND.finger_thickness
    assert span == pytest.approx(SOFT_HAND.open_span, abs=0.004)
    arm.hand.preshape(SOFT_HAND.max_pressure_kpa / 2)
    run(world, arm, 0.2)
    arm.hand.close()
    run(world, arm, 2.0)  # the chain's slowest mode rings (zeta_1 about 0.2, params.damping_ratio)
    q = arm.hand.joint_angles()
    theta = SOFT_HAND.torque_per_kpa * SOFT_HAND.max_pressure_kpa / SOFT_HAND.stiffness
    assert np.abs(q - theta).max() < 0.01  # stable, at the spring's equilibrium
    inwards, upwards = free_fingertip(SOFT_HAND.max_pressure_kpa)
    bent = fingertip_positions(world, arm)
    X_WE = arm.true_tool_pose()
    across = lambda t: (t[0] - t[2]) @ X_WE[:3, 0]  # signed, along the closing direction
    assert across(bent) == pytest.approx(across(tips) - 2 * inwards, abs=0.004)
    rise = (bent[0] - tips[0]) @ -X_WE[:3, 2]
    assert rise == pytest.approx(upwards, abs=0.002)


def test_splayed_finger_seats_vertically_on_the_brick_face_lower_than_it_started():
    # At a curl of twice the splay the free tip points straight down, one half-thickness outside
    # the brick's face, and has gone down (not up) from the open pose.
    p = SOFT_HAND
    kpa = 2 * p.mount_splay * p.stiffness / (p.n_segments * p.torque_per_kpa)
    inwards, upwards = free_fingertip(kpa)
    reach = p.open_span / 2 + p.finger_thickness / 2 - p.root_radius
    # n discrete joints, not an arc: the chain's segments point theta / 2 = beta / n further inwards
    # on average than the arc's (a joint at each segment's root), so its tip lands up to
    # L sin(beta / n) further in (10 mm for 5 segments), never short of the arc's.
    excess = inwards - reach
    assert 0.0 < excess < p.finger_length * np.sin(p.mount_splay / p.n_segments) + 0.001
    assert upwards == pytest.approx(-SOFT_HAND.seat_drop, abs=0.003) and upwards < 0
    assert kpa < 0.6 * SOFT_HAND.max_pressure_kpa  # the rest of the curl squeezes


def test_soft_grasp_closes_on_the_side_faces_with_the_post_on_the_studs():
    from softgrasp.geometry import invert
    from softgrasp.params import BRICK
    from softgrasp.sim.hand_rig import Rig, grasp

    rig = Rig("soft")
    try:
        assert grasp(rig, lift=0.06)
        assert rig.X_WO()[2, 3] - TABLE.top_height > 0.05
        fingers = set(int(v) for v in rig.hand.segment_links().ravel())
        pts = [pt for pt in rig.client.getContactPoints(rig.body, rig.brick_id) if pt[3] in fingers]
        local = np.array([(invert(rig.X_WO()) @ np.r_[pt[6], 1.0])[:3] for pt in pts])
        assert len(pts) >= 4
        assert np.allclose(np.abs(local[:, 1]), BRICK.width / 2, atol=0.0015)  # on the side faces
        assert np.all(np.abs(local[:, 2]) < BRICK.height / 2 - 0.001)  # below the top edge
        assert rig.penetration() < 0.001
        # The finger joints carry no limits (each would add solver rows every step): a hand closed
        # on the brick stays far inside the range a limit would guard.
        for j in rig.hand.joints:
            lower, upper = rig.client.getJointInfo(rig.body, j)[8:10]
            assert lower > upper  # Bullet's "no limit"
        assert np.abs(rig.hand.joint_angles()).max() < 0.5
        assert np.abs(rig.hand.lateral_angles()).max() < 0.05
        # The post's flat pad meets the stud tops, in up to four contact points per stud.
        post = [
            pt for pt in rig.client.getContactPoints(rig.body, rig.brick_id, rig.hand.post_link)
        ]
        on_brick = [(invert(rig.X_WO()) @ np.r_[pt[6], 1.0])[:2] for pt in post]
        studs = {tuple(np.floor(xy / BRICK.pitch)) for xy in on_brick}  # one cell per stud
        assert len(studs) >= 1 and len(post) <= 4 * len(studs)
        assert sum(pt[9] for pt in post) > 0.05  # N: the post presses on the studs
    finally:
        rig.close()


def test_held_brick_does_not_creep_in_the_hand_at_the_hands_solver_settings():
    # Bullet restarts multibody contact rows from zero every step: under-converged static friction
    # lets a held brick creep (PGS at 1/480 s, 50 iterations: 0.9 mm in the first second).
    from softgrasp.geometry import invert, se3
    from softgrasp.sim.hand_rig import Rig, grasp, held

    rig = Rig("soft")
    try:
        assert grasp(rig, lift=0.0)
        rig.move(rig.X_WE @ se3(None, (0, 0, -0.10)), 0.05, accel=0.5)
        rig.wait(0.2)
        assert held(rig)
        X0 = rig.X_EO()
        rig.wait(1.0)
        assert np.linalg.norm((invert(X0) @ rig.X_EO())[:3, 3]) < 5e-5
    finally:
        rig.close()


@pytest.mark.slow
def test_reading_the_hand_rigs_true_tool_pose_between_steps_leaves_the_carry_as_it_is():
    """The rig refreshes the hand's link frames after every step, as the robot's world does: a
    carry read after every step ends bit for bit where it ends unread (``bodies.link_pose``)."""
    from softgrasp.sim.hand_rig import Rig, carry, grasp

    def carried(watched: bool) -> np.ndarray:
        rig = Rig("soft", brick_xy_yaw=(0.012, -0.003, np.radians(8.0)))  # off the hand's axis
        try:
            assert grasp(rig, lift=0.03)
            if watched:
                step = rig.step

                def step_and_read(n: int = 1, each=None) -> None:
                    for _ in range(n):
                        step(1, each)
                        rig.true_tool_pose()

                rig.step = step_and_read
            carry(rig, distance=0.1, speed=0.3, accel=1.5, descend=0.01)
            return rig.X_EO()
        finally:
            rig.close()

    assert np.array_equal(carried(False), carried(True))


def test_hard_gripper_fingers_close_together_at_their_speed_until_they_meet(hard_world):
    world = hard_world
    assert (HARD_GRIPPER.closed_gap, HARD_GRIPPER.open_span) == pytest.approx(
        (0.016, 0.05767), abs=1e-4
    )
    arm = Arm(world, "hard")
    run(world, arm, 0.2)
    assert arm.hand.opening() == pytest.approx(HARD_GRIPPER.open_span, abs=1e-3)
    arm.hand.close()
    run(world, arm, 0.2)
    closed = HARD_GRIPPER.open_span - arm.hand.opening()
    assert closed == pytest.approx(2 * HARD_GRIPPER.close_speed * 0.2, rel=0.15)
    q = [s[0] for s in world.getJointStates(arm.body, arm.hand.joints)]
    assert q[0] == pytest.approx(q[1], abs=5e-4)  # coupled like the real gripper's linkage
    run(world, arm, 1.0)
    assert arm.hand.opening() == pytest.approx(
        HARD_GRIPPER.closed_gap, abs=1e-3
    )  # end of the stroke


def fingertip_positions(c, arm):
    """World positions of the distal segments' tips (their frame + segment length along z)."""
    seg = SOFT_HAND.finger_length / SOFT_HAND.n_segments
    out = []
    for f in range(SOFT_HAND.n_fingers):
        link = int(arm.hand.segment_links()[f, -1])
        s = c.getLinkState(arm.body, link, computeForwardKinematics=True)
        R = np.array(c.getMatrixFromQuaternion(s[5])).reshape(3, 3)
        out.append(np.array(s[4]) + R[:, 2] * seg)
    return np.array(out)


def test_unknown_hand_is_a_clear_error():
    with pytest.raises(ValueError, match="unknown hand 'claw'"):
        hand_class("claw")


# --- component measurements on a floating hand (benchmarks/bench_hands.py prints them all) ---


def test_finger_tip_stiffness_is_somos_calibration_within_a_factor_of_1_5():
    assert 6.1 / 1.5 < hv.tip_stiffness(0) < 6.1 * 1.5
    assert 29.0 / 1.5 < hv.tip_stiffness(1) < 29.0 * 1.5


def test_blocked_tip_force_at_100_kpa_is_somos_within_a_factor_of_1_5():
    assert 0.75 / 1.5 < hv.blocked_force(100.0) < 0.75 * 1.5


def test_slot_two_is_the_one_that_fits_the_brick():
    assert slot_for(0.0317) == 2
    assert slot_for(0.050) == 3
    with pytest.raises(ValueError, match="no finger slot"):
        slot_for(-0.010)


def test_jaws_hold_the_brick_without_creep_under_a_5_n_press_10_mm_off_centre():
    rig = hv.hard_grasp_rig()
    try:
        assert rig.hand.opening() == pytest.approx(0.0317, abs=5e-4)
        assert hv.press_tilt(rig) < 0.1  # degrees
        # The torque that turns it is at least the contact-patch model's 2 mu N r_mean.
        patch = (
            2
            * HARD_GRIPPER.lateral_friction
            * HARD_GRIPPER.max_force
            * hv.rect_mean_radius(0.016, 0.0112)
        )
        assert hv.onset(rig, "torque", 0, rate=0.2, limit=1.0) > patch
    finally:
        rig.close()


def test_a_finger_that_cannot_be_stable_is_caught_when_the_hand_loads_and_names_the_parameter():
    with pytest.raises(HandParameterError, match="armature"):
        settle_check(replace(SOFT_HAND, armature=1e-9), 1.0 / 480.0)
    with pytest.raises(HandParameterError, match="tip_stiffness_lateral"):
        settle_check(replace(SOFT_HAND, tip_stiffness_lateral=2000.0), 1.0 / 2000.0)
    # The chain's fastest mode, not one joint's: 10 segments on the old 1.2e-5 armature shake at
    # 1/480 s though sqrt(k / I) dt is only 0.64.
    with pytest.raises(HandParameterError, match="armature"):
        settle_check(replace(SOFT_HAND, n_segments=10, armature=1.2e-5), 1.0 / 480.0)
    settle_check(SOFT_HAND, SOFT_HAND.time_step)  # the hand as validated passes
