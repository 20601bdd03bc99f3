"""The dual-arm scene and the in-air assembly (the paper's future work, Sec. 4): Baxter's torso with
its two arms, and how the in-air trial grasps, holds and stacks the bricks.

Imported as ``softgrasp.params.inair``, not re-exported by ``softgrasp.params``: the tabletop
trials never read these numbers, so the fingerprint of their results
(``experiments.provenance``) leaves them out, and changing them reruns the in-air study alone.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class TorsoParams:
    """Baxter's torso with its two arms (the dual-arm scene, ``sim.dual_arm``), metres/radians.

    The mounts are baxter_description's (RethinkRobotics/baxter_common,
    ``baxter_description/urdf/baxter_base/baxter_base.xacro``): joint ``left_torso_arm_mount`` at
    (0.024645, 0.219645, 0.118588) from the torso, turned +0.7854 rad about z (``right_``: y and the
    turn mirrored), and the S0 axis (``left_s0``'s origin, where DH frame 0 sits) at (0.055695, 0,
    0.011038) in the mount's frame. The S0 axes are thus 0.518 m apart, each turned 45 deg out.

    Placement: the torso's origin at ``xyz`` in W puts both S0 axes at the single arm's height
    (``ArmParams.mount_xyz``: 0.93 m, which the table and the sensor are laid out for) and 0.20 m
    from W's origin along x, as that arm's. Each arm has its own fixed error (``joint_offset_seed``)
    and its own stream of per-move errors (``move_error_stream``): drawn independently per arm.
    """

    xyz: tuple[float, float, float] = (0.13640, 0.0, 0.80)
    yaw: float = 0.0
    mount_xyz: tuple[float, float, float] = (0.024645, 0.219645, 0.118588)  # the left mount
    mount_yaw: float = 0.7854  # the left mount's turn (the right one's is -mount_yaw)
    s0_offset: tuple[float, float, float] = (0.055695, 0.0, 0.011038)
    joint_offset_seeds: tuple[int, int] = (2014, 2015)  # (left, right) robot's fixed errors
    move_error_streams: tuple[int, int] = (30, 31)  # (left, right) per-move draws' generators

    def s0_pose(self, side: str) -> tuple[tuple[float, float, float], float]:
        """(xyz in W, yaw) of DH frame 0 (the S0 axis) of the ``side`` ("left" | "right") arm."""
        sign = _side_sign(side)
        yaw_m = self.yaw + sign * self.mount_yaw
        ct, st = np.cos(self.yaw), np.sin(self.yaw)
        mx, my, mz = self.mount_xyz[0], sign * self.mount_xyz[1], self.mount_xyz[2]
        cm, sm = np.cos(yaw_m), np.sin(yaw_m)
        ox, oy, oz = self.s0_offset
        x = self.xyz[0] + ct * mx - st * my + cm * ox - sm * oy
        y = self.xyz[1] + st * mx + ct * my + sm * ox + cm * oy
        return (float(x), float(y), float(self.xyz[2] + mz + oz)), float(yaw_m)


#: The two arms of the dual-arm scene, in the order of ``TorsoParams``' per-arm tuples.
SIDES = ("left", "right")


def _side_sign(side: str) -> int:
    if side not in SIDES:
        raise ValueError(f"an arm's side is one of {', '.join(SIDES)}, got {side!r}")
    return 1 if side == "left" else -1


TORSO = TorsoParams()


@dataclass(frozen=True)
class InAirParams:
    """Dual-arm assembly in the air (``trial.inair``): how the two bricks are grasped, held and
    stacked. The geometry that sets them (docs/inair.md):

    - A top grasp covers the studs under the hand, so the lower brick's free studs are the ones its
      hand leaves: each brick is grasped off its centre along its length, at its outer end
      (``end_grasp_soft``, ``end_grasp_hard``), and the upper brick seats ``stack_pitches`` pitches
      along the lower one (the two free halves overlap: 2 pitches = 2 x 2 studs).
    - The two hands then point the same way, their axes 2 x end grasp + stack apart: 96 mm for the
      soft hands, 80 mm for the jaws. Two of the arm's wrist links (cylinders of
      ``ArmParams.link_radius``) side by side clear each other only from about 101 mm, so each
      grasp leans its hand (``lean_soft_deg``, ``lean_hard_deg``) away from the other hand, about the brick's width axis:
      the wrists part by 2 h sin(lean) at a height h above the bricks.
    """

    hold_arm: str = "left"  # holds the lower brick still; the other arm presses the upper one
    # m off the brick's centre along its length. Soft: two pitches, the post on the end studs and
    # one finger pair on the brick, its fingers (23 mm wide, 35 mm apart) 3 mm short of where the
    # other brick begins. Hard: a jaw (16 mm wide) on the brick's last 16 mm.
    end_grasp_soft: float = 0.032
    end_grasp_hard: float = 0.024
    stack_pitches: int = 2
    # deg. The arms' closest links at the seat (``experiments.inair.wrist_clearance``: the nominal
    # hold and seat poses, the best of the grasp candidates), soft / hard hands, mm:
    # 0 deg -4 / -20 (touching), 2 deg 7 / -9, 4 deg 16 / 0, 6 deg 25 / 10, 8 deg 34 / 19.
    # Each hand's lean is the smallest even number of degrees that leaves 15 mm, three times
    # Rethink's +/-5 mm precision of a hand.
    lean_soft_deg: float = 4.0
    lean_hard_deg: float = 8.0
    # Where the lower brick is held (and localized in the hand): on the sensor's optical axis,
    # upright, its free end towards the press arm, ``hold_distance`` m from the sensor. The press
    # arm's brick is localized at its approach to the seat (``approach_out``, ``approach_rise``),
    # which the rise brings nearer the sensor by rise x cos(35 deg) (the optical axis 55 deg below
    # the horizontal). The Kinect reads nothing nearer than 0.4 m (``SensorParams.min_range``): at
    # the tabletop's 0.45 m (``ArmParams.present_distance``) and a rise of 0.08 m the press brick
    # read no depth at all; farther than 0.48 m the hold arm reached none of its hold poses on 5 of
    # 6 trials (0.52 m, seeds 20-25 of HI and SI). 0.48 m and a rise of 0.03 m put the press brick's
    # centre 0.455 m from the sensor.
    hold_distance: float = 0.48
    # deg: the lower brick's free end turned from the press arm towards the sensor where it is held
    # and localized, so that the sensor sees its free end face: the free half's studs repeat every
    # pitch, and seen side-on Algorithm 2 slid the estimate a whole pitch (SI, seeds 10-12 of the
    # complete scenario: 15.4, 15.5, 0.6 mm off at 0 deg; 0.28, 0.17, 0.32 mm at 45 deg). At 80 deg
    # the press arm no longer reaches the seat. Of the turns the first the hold arm reaches is
    # taken: with one of the two ends held, the wrist cannot turn the brick 45 deg (complete
    # scenario, seeds 2, 3, 5 of both hands), and a smaller turn still shows part of the end face.
    hold_turns_deg: tuple[float, ...] = (45.0, 30.0, 15.0, 0.0)
    # deg: a hold pose is taken only if the press arm also reaches the seat tilted this much either
    # way about the press hand's y axis. The end-held bricks turn 2-4 deg in their grips between
    # the grasp and the press (the in-air pilot, seeds 20-25, the brick's pose in the hand at its
    # frame against the planned grasp), and the seat follows the lower brick's estimate: without
    # the margin the press arm missed the seat it had been checked to reach on 2 of 6 SI trials.
    reach_margin_deg: float = 4.0
    # s at most held still, after a move, until an end-held brick stops swinging in its hand
    # (``GraspParams.rest_speed``), before its in-hand frame and before the press: cantilevered in
    # one finger pair, the soft hand's brick swung 2 deg about the pinch axis for about 1 s after the
    # tabletop's 0.3 s ``PRESENT_SETTLE`` (SI, complete scenario, seed 11).
    settle_time: float = 2.0
    # How far the hold hand rises, opened, before the pull test (m).
    withdraw_height: float = 0.08
    # The press arm comes in to the seat from ``approach_out`` m out on its own side (so that its
    # carry does not sweep past the hold arm) and ``approach_rise`` m above it: the tabletop
    # press's ``AssemblyParams.insert_clearance``, from where it descends.
    approach_out: float = 0.08
    approach_rise: float = 0.03


IN_AIR = InAirParams()
