"""The stud clutch on two physical bricks, the upper one carried by a force-limited holder."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from softgrasp.geometry import rot_z, rotation_angle, se3
from softgrasp.params import BRICK, TABLE, ClutchParams
from softgrasp.sim.bodies import X_link_com, create_brick, get_base_pose, pose_to_pybullet
from softgrasp.sim.clutch import Clutch, _turned_more_than, seating
from softgrasp.sim.scene import TabletopScene

Z_TABLE = TABLE.top_height + BRICK.height / 2


class Holder:
    """A fixed joint from the world to a brick, moved along a path, its force capped (a compliant hand)."""

    def __init__(self, client, body, X_WB, max_force):
        self.c, self.body, self.max_force = client, body, max_force
        self.X_com = X_link_com(client, body)
        pos, quat = pose_to_pybullet(X_WB @ self.X_com)
        self.cid = client.createConstraint(
            body,
            -1,
            -1,
            -1,
            client.JOINT_FIXED,
            [0, 0, 0],
            [0, 0, 0],
            pos,
            childFrameOrientation=quat,
        )

    def move(self, X_WB):
        pos, quat = pose_to_pybullet(X_WB @ self.X_com)
        self.c.changeConstraint(self.cid, pos, quat, maxForce=self.max_force)


def insert_and_lift(offset_xy=(0.0, 0.0), yaw_deg=0.0, params=ClutchParams(), hold_force=5.0):
    """Lower a brick onto another (1 cm/s, pressing 2 mm past seated), then lift it 5 cm.
    Returns (seating after insertion, engaged, lift of the lower brick in metres)."""
    with TabletopScene(seed=0, poses=[se3(None, (0.7, 0.0, Z_TABLE))]) as scene:
        c = scene.client
        lower = scene.blocks[0].body
        X_goal = se3(
            rot_z(np.radians(yaw_deg)), (0.7 + offset_xy[0], offset_xy[1], Z_TABLE + BRICK.height)
        )
        upper = create_brick(
            c, scene.model, X_goal @ se3(None, (0, 0, 0.006)), (0.8, 0.1, 0.1, 1.0)
        )
        holder = Holder(c, upper, X_goal @ se3(None, (0, 0, 0.006)), hold_force)
        clutch = Clutch(c, lower, upper, p=params)
        for i in range(480):
            holder.move(X_goal @ se3(None, (0, 0, max(-0.002, 0.006 - 0.010 * i / 240))))
            c.stepSimulation()
            if i % 4 == 0:
                clutch.update()
        seat = clutch.seating()
        engaged = clutch.engaged
        z0 = get_base_pose(c, lower)[2, 3]
        for i in range(360):
            holder.move(X_goal @ se3(None, (0, 0, min(0.05, 0.05 * i / 240))))
            c.stepSimulation()
            if i % 4 == 0:
                clutch.update()
        return seat, engaged, get_base_pose(c, lower)[2, 3] - z0


def test_aligned_brick_seats_engages_and_lifts_the_other():
    seat, engaged, lift = insert_and_lift()
    assert abs(seat.height) < 5e-4 and seat.seated()
    assert engaged
    assert lift > 0.045


@pytest.mark.parametrize("offset", [(0.001, 0.0), (0.0, 0.001)])
def test_a_compliant_holder_lets_a_slightly_misaligned_brick_slide_in(offset):
    """1 mm off along either axis still seats (the studs' capture reaches 1.2-1.5 mm with the
    bricks' rigid ABS torsion, ``BRICK.spinning_factor``; 2 mm rests on the studs)."""
    seat, engaged, lift = insert_and_lift(offset)
    assert engaged and lift > 0.045


def test_a_misaligned_brick_rests_on_the_studs_and_lifts_alone():
    seat, engaged, lift = insert_and_lift((0.004, 0.0))
    # 4 mm along x puts the upper brick's tubes on the studs: it rests on them, their recess below
    # the walls' edge lower than the stud tops.
    assert seat.height == pytest.approx(BRICK.stud_height - BRICK.tube_recess, abs=1e-3)
    assert not engaged
    assert abs(lift) < 1e-3


@pytest.mark.parametrize("force", [1.0, 50.0])
def test_outcome_does_not_hinge_on_the_holding_force_estimate(force):
    _, engaged, lift = insert_and_lift(params=ClutchParams(holding_force=force))
    assert engaged and lift > 0.045


def test_too_weak_a_clutch_lets_go():
    _, engaged, lift = insert_and_lift(params=ClutchParams(holding_force=0.02))
    assert engaged and lift < 0.01  # seated, but 0.02 N cannot hold a 0.16 N brick


def test_seating_geometry():
    X0 = se3(rot_z(0.3), (0.7, 0.0, Z_TABLE))
    on_top = X0 @ se3(rot_z(np.pi), (BRICK.pitch, 0.0, BRICK.height))
    s = seating(X0, on_top)
    assert s.seated() and s.lattice_offset < 1e-9 and s.yaw_offset < 1e-9
    assert not seating(X0, X0 @ se3(None, (0.008, 0.0, BRICK.height))).seated()  # half a pitch off
    assert not seating(X0, X0 @ se3(rot_z(np.pi / 2), (0, 0, BRICK.height))).seated()
    assert not seating(X0, X0 @ se3(None, (0, 0, BRICK.height + BRICK.stud_height))).seated()


def test_the_release_test_of_the_turn_gives_scipys_answer():
    rng = np.random.default_rng(3)
    for k in range(3000):
        R1 = Rotation.from_quat(rng.normal(size=4)).as_matrix()
        # turns about a random axis spread around the 0.05 rad limit, some within 1e-7 of it
        angle = 0.05 + (rng.normal(0, 0.02) if k % 3 else rng.normal(0, 1e-7))
        R2 = (
            R1
            @ Rotation.from_rotvec(
                angle * Rotation.random(random_state=k).apply([1, 0, 0])
            ).as_matrix()
        )
        assert _turned_more_than(R1, R2, 0.05) == (rotation_angle(R1, R2) > 0.05)
