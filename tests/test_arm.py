import numpy as np
import pytest

from softgrasp.geometry import rot_z, rotation_angle, se3
from softgrasp.params import ARM, SOFT_HAND, TABLE
from softgrasp.sim.arm import (
    Arm,
    arm_urdf,
    default_joint_offsets,
    forward_kinematics,
    inverse_kinematics,
)
from softgrasp.sim.bodies import get_base_pose, set_base_pose
from softgrasp.sim.robot_world import RobotWorld
from softgrasp.sim.scene import connect

TOOL = SOFT_HAND.length

DOWN = np.diag([1.0, -1.0, -1.0])


@pytest.fixture(scope="module")
def client():
    c = connect()
    yield c
    c.disconnect()


@pytest.mark.parametrize("hand", ["soft", "hard"])
def test_forward_kinematics_matches_the_simulated_chain(client, hand):
    client.resetSimulation()
    # The soft hand checks its springs' stability at the client's step when it loads: use its own.
    client.setPhysicsEngineParameter(
        fixedTimeStep=SOFT_HAND.time_step if hand == "soft" else 1 / 240
    )
    arm = Arm(client, hand, joint_offsets=np.zeros(7))
    rng = np.random.default_rng(0)
    for _ in range(5):
        q = rng.uniform(ARM.lower, ARM.upper)
        for j, qj in zip(arm.joints, q):
            client.resetJointState(arm.body, j, qj)
        assert np.abs(arm.true_tool_pose() - forward_kinematics(q, arm.tool_length)).max() < 1e-6


def test_urdf_carries_the_published_joint_limits():
    text = arm_urdf("hard")
    for lo, hi in zip(ARM.lower, ARM.upper):
        assert f'lower="{lo:.6f}" upper="{hi:.6f}"' in text


def test_urdf_carries_baxters_joint_speed_limits(client):
    client.resetSimulation()
    client.setPhysicsEngineParameter(fixedTimeStep=1 / 240)
    arm = Arm(client, "hard")
    speeds = [client.getJointInfo(arm.body, j)[11] for j in arm.joints]
    assert speeds == pytest.approx(ARM.joint_speed_limits)


def test_free_space_moves_run_each_joint_at_its_limit_and_careful_moves_slower(client):
    client.resetSimulation()
    client.setPhysicsEngineParameter(fixedTimeStep=1 / 240)
    arm = Arm(client, "hard")
    q0 = np.array(ARM.ready)
    wrist, shoulder = q0.copy(), q0.copy()
    wrist[6] += 1.0  # W2 alone: 1 rad at 4 rad/s
    shoulder[0] += 1.0  # S0 alone: 1 rad at 2 rad/s
    assert arm.path_times([q0, wrist], None, free_space=True)[-1] == pytest.approx(0.25)
    assert arm.path_times([q0, shoulder], None, free_space=True)[-1] == pytest.approx(0.5)
    # Near or holding the brick: every joint at most max_joint_speed, and the hand at the speed given.
    careful = arm.path_times([q0, wrist], None)[-1]
    assert careful == pytest.approx(1.0 / ARM.max_joint_speed)
    p0 = forward_kinematics(q0, arm.tool_length)[:3, 3]
    p1 = forward_kinematics(shoulder, arm.tool_length)[:3, 3]
    slow = arm.path_times([q0, shoulder], 0.05)[-1]
    assert slow == pytest.approx(max(np.linalg.norm(p1 - p0) / 0.05, 1.0 / ARM.max_joint_speed))


def test_inverse_kinematics_reaches_the_workspace_within_limits():
    x0, x1, y0, y1 = TABLE.workspace
    rng = np.random.default_rng(1)
    for _ in range(10):
        X = se3(
            rot_z(rng.uniform(0, np.pi)) @ DOWN, (rng.uniform(x0, x1), rng.uniform(y0, y1), 0.77)
        )
        q = inverse_kinematics(X, ARM.ready, TOOL)
        if q is None:  # the half-turn grasp is the same grasp for either hand
            X = X @ se3(rot_z(np.pi))
            q = inverse_kinematics(X, ARM.ready, TOOL)
        assert q is not None
        assert np.all(q >= np.array(ARM.lower) - 1e-9) and np.all(q <= np.array(ARM.upper) + 1e-9)
        X_fk = forward_kinematics(q, TOOL)
        assert np.linalg.norm(X_fk[:3, 3] - X[:3, 3]) < 2e-4
        assert rotation_angle(X_fk[:3, :3], X[:3, :3]) < 2e-3


def test_out_of_reach_pose_is_none():
    assert inverse_kinematics(se3(DOWN, (1.6, 0.0, 0.8)), ARM.ready, TOOL) is None


def test_joint_offsets_make_fk_differ_from_truth_by_millimetres(client):
    client.resetSimulation()
    client.setGravity(0, 0, -9.81)
    for offsets, lo, hi in ((np.zeros(7), 0.0, 3e-4), (None, 5e-4, 0.01)):
        client.resetSimulation()
        client.setGravity(0, 0, -9.81)
        arm = Arm(client, "hard", joint_offsets=offsets)
        for _ in range(240):
            client.stepSimulation()
        err = np.linalg.norm(arm.end_effector_pose()[:3, 3] - arm.true_tool_pose()[:3, 3])
        assert lo <= err <= hi, err
    # The fixed robot's offsets are deterministic and of the configured size.
    d = default_joint_offsets()
    assert np.array_equal(d, default_joint_offsets())
    assert 0.02 < np.degrees(np.abs(d)).mean() < 0.3


def test_servo_holds_the_commanded_measured_angles(client):
    client.resetSimulation()
    client.setGravity(0, 0, -9.81)
    dt = SOFT_HAND.time_step  # the step the soft hand's springs are stable at
    client.setPhysicsEngineParameter(fixedTimeStep=dt)
    arm = Arm(client, "soft")
    for _ in range(int(round(2.0 / dt))):
        arm.hand.before_step(dt)
        client.stepSimulation()
    assert np.abs(arm.measured_q() - arm.home).max() < 2e-3


def test_home_pose_leaves_the_workspace_in_view():
    """Pre-grasp localization sees the table with the arm at home: no arm pixel covers the workspace."""
    from softgrasp.camera import deproject
    from softgrasp.geometry import transform_points
    from softgrasp.sim.scene import TabletopScene

    with TabletopScene(seed=0, n_blocks=0) as scene:
        bare = scene.render(noise="none", rng=np.random.default_rng(0))
    P = transform_points(bare.X_WC, deproject(bare.depth, bare.K, organized=True).reshape(-1, 3))
    x0, x1, y0, y1 = TABLE.workspace
    workspace = ((P[:, 0] > x0) & (P[:, 0] < x1) & (P[:, 1] > y0) & (P[:, 1] < y1)).reshape(
        bare.depth.shape
    )
    with RobotWorld("soft", seed=0, n_blocks=0) as world:
        frame = world.render(noise="none", rng=np.random.default_rng(0))
        arm_pixels = frame.seg_body == world.arm.body
    assert workspace.sum() > 20000
    assert not np.any(arm_pixels & workspace)


def test_wait_until_still_ends_at_rest_and_waits_for_a_moving_body():
    """A settled brick ends the wait after the rest window; a falling one holds it until it lands."""
    from softgrasp.params import GRASP

    with RobotWorld("hard", seed=0, n_blocks=1) as world:
        brick = world.blocks[0].body
        held = world.wait_until_still(1.0, bodies=[brick])
        assert held == pytest.approx(GRASP.rest_window, abs=4 * world.dt)
        X = get_base_pose(world.client, brick)
        set_base_pose(world.client, brick, se3(X[:3, :3], X[:3, 3] + (0.0, 0.0, 0.05)))
        fall = world.wait_until_still(1.0, bodies=[brick])
        assert fall > GRASP.rest_window + 0.05  # 5 cm of fall take 0.1 s, then it bounces and rests
        assert world.wait_until_still(0.05, bodies=[brick]) <= 0.05 + world.dt  # the cap holds


def test_fk_covariance_matches_sampled_encoder_offsets():
    from scipy.spatial.transform import Rotation

    from softgrasp.sim.arm import fk_covariance, forward_kinematics

    q = np.radians([10.0, -30.0, 5.0, 60.0, -10.0, 40.0, 20.0])
    X_WE = forward_kinematics(q, SOFT_HAND.length)
    point = X_WE[:3, 3] + X_WE[:3, :3] @ np.array([0.0, 0.0, 0.02])  # a held brick below E
    C = fk_covariance(q, point, SOFT_HAND.length)
    rng = np.random.default_rng(0)
    sd = np.radians(ARM.joint_offset_sigma_deg)
    errs = []
    for dq in rng.normal(0.0, sd, size=(2000, 7)):
        X = forward_kinematics(q + dq, SOFT_HAND.length)
        D = X @ np.linalg.inv(X_WE)  # the world-frame error of the carried frame
        moved = X[:3, :3] @ (X_WE[:3, :3].T @ (point - X_WE[:3, 3])) + X[:3, 3]
        errs.append(np.r_[Rotation.from_matrix(D[:3, :3]).as_rotvec(), moved - point])
    sampled = np.cov(np.array(errs).T)
    assert np.sqrt(np.diag(C)) == pytest.approx(np.sqrt(np.diag(sampled)), rel=0.08)
    assert np.sqrt(np.diag(C))[3:].max() > 5e-4  # millimetres at the brick, as the offsets give
