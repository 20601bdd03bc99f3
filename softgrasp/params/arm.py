"""The Baxter-like 7-DoF arm: kinematics, limits, its kinematic error, and its named postures."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ArmParams:
    """A Baxter-like 7-DoF arm (S0 S1 E0 E1 W0 W1 W2), standard Denavit-Hartenberg, metres/radians.

    DH table of Baxter's arm from Ju, Yang, Li, "Kinematics modeling and experimental
    verification of Baxter robot", Chinese Control Conference 2014 (link lengths from
    Rethink Robotics' baxter_description URDF): d = (270.35, 0, 364.35, 0, 374.29, 0, 229.525) mm,
    a = (69, 0, 69, 0, 10, 0, 0) mm, alpha = (-90, 90, -90, 90, -90, 90, 0) deg, theta2 offset +90 deg.
    Joint limits are the ones of baxter_description (left arm), radians.
    Frame 7 is the wrist flange F, z out of the flange; either hand mounts there.

    Placement: the arm's mount (DH frame 0, z up, at the S0 axis) sits on the robot's torso
    at ``mount_xyz`` in W, the pedestal raising it to about the height Baxter's arm mounts
    have (about 1 m). One arm on the torso's centre line reaches the whole workspace
    (x 0.60-0.85, y -0.20..0.20) with the hand pointing down; Baxter's real left mount,
    0.22 m to the side, would leave the far right corner out of reach.
    """

    d: tuple[float, ...] = (0.27035, 0.0, 0.36435, 0.0, 0.37429, 0.0, 0.229525)
    a: tuple[float, ...] = (0.069, 0.0, 0.069, 0.0, 0.010, 0.0, 0.0)
    alpha: tuple[float, ...] = (
        -np.pi / 2,
        np.pi / 2,
        -np.pi / 2,
        np.pi / 2,
        -np.pi / 2,
        np.pi / 2,
        0.0,
    )
    theta_offset: tuple[float, ...] = (0.0, np.pi / 2, 0.0, 0.0, 0.0, 0.0, 0.0)
    lower: tuple[float, ...] = (-1.70168, -2.147, -3.05418, -0.05, -3.059, -1.5708, -3.059)
    upper: tuple[float, ...] = (1.70168, 1.047, 3.05418, 2.618, 3.059, 2.094, 3.059)
    # Masses of the links (kg), rounded from baxter_description's inertials.
    masses: tuple[float, ...] = (5.7, 3.2, 4.3, 2.1, 1.7, 0.7, 0.3)
    link_radius: float = 0.05  # radius of the links' cylinder collision shapes, metres
    mount_xyz: tuple[float, float, float] = (0.20, 0.0, 0.93)
    mount_yaw: float = 0.0
    # Joint position servo: torque limits (N m, about Baxter's peak torques: 50 N m for the
    # shoulder and elbow joints, 15 N m for the wrist) and the servo's gains.
    max_torque: tuple[float, ...] = (50.0, 50.0, 50.0, 50.0, 15.0, 15.0, 15.0)
    position_gain: float = 0.3
    velocity_gain: float = 1.0
    # Joint speed limits, rad/s (S0 S1 E0 E1 W0 W1 W2): Baxter's maximum joint speeds, 2.0 rad/s for
    # the shoulder and elbow joints and 4.0 rad/s for the wrist joints (Rethink Robotics, Baxter
    # "Hardware Specifications"; versions of baxter_description's URDF, RethinkRobotics/baxter_common,
    # give 2.5 and 5.0). Free-space moves, the empty hand from home to above the brick, run at them.
    joint_speed_limits: tuple[float, ...] = (2.0, 2.0, 2.0, 2.0, 4.0, 4.0, 4.0)
    # Moves near the brick or holding it: every joint at most this (rad/s), besides the hand's speed
    # of the move (``GraspParams``, ``AssemblyParams``).
    max_joint_speed: float = 1.5
    # Every move starts and ends on a trapezoidal velocity profile that reaches its cruise speed in
    # ``ramp_time`` s, as joint trajectory controllers blend waypoints: 1.5 m/s^2 at the hand at the
    # 0.3 m/s carry speed, gentle next to industrial arms' several m/s^2. A move that starts at full
    # speed jerks a loosely held brick round in the hand.
    ramp_time: float = 0.2
    # Guarded moves stop where the wrist force (``Arm.wrist_force``) has risen this much above its
    # value in free air. In the simulation a brick seats without force (the clutch is a joint,
    # ClutchParams) but slides a misaligned one over the studs only under some: 5 N, about the
    # weight of half a kilogram, and above the few newtons Baxter's joint-torque estimate of its
    # endpoint force resolves.
    guard_force: float = 5.0  # N
    # The arm's error has a part fixed for one robot and a part that changes from move to move
    # (``sim.arm.FixedError``, ``sim.arm.MoveError``; docs/arm-error.md).
    #
    # Fixed part, drawn once per robot from ``joint_offset_seed``:
    # - a constant offset on every encoder, N(0, sigma^2). Rethink quotes Baxter's precision as
    #   +/-5 mm (Baxter "Hardware Specifications", sdk.rethinkrobotics.com/wiki); read as two
    #   standard deviations, 2.5 mm per axis at the hand. Over 16 grasp postures spread over the
    #   workspace (hand pointing down, 5 cm above the table) the forward kinematics' covariance
    #   (``sim.arm.fk_covariance``) gives 1.27 mm RMS per axis at 0.1 deg per joint, so 2.5 mm needs
    #   0.196 deg: 0.2. (0.1 until 0.6.0: half the quoted error.)
    joint_offset_sigma_deg: float = 0.2
    joint_offset_seed: int = 2014  # one fixed robot: its offsets are drawn once from this seed
    # - link lengths: every non-zero DH length d_i, a_i of the real arm differs from the published
    #   one (Ju, Yang, Li 2014; baxter_description) by N(0, sigma^2), mm. No source measures it on
    #   Baxter (kinematic calibrations of Baxter identify offsets and lengths together); 0.5 mm,
    #   machined and assembled aluminium and plastic links, and 0.1-1.0 mm in the sensitivity study.
    link_length_sigma_mm: float = 0.5
    #
    # Changing part, a fresh draw at the end of every move (seeded per trial, its own stream):
    # - settling: the position servo stops within a band about its command, uniform in +/- this
    #   (deg per joint). Baxter's joints read 14-bit absolute encoders (0.022 deg a count: Rethink,
    #   "Hardware Specifications"), the floor of any settling error; Rethink's SDK counts a joint
    #   as arrived within 0.5 deg (baxter_interface ``settings.JOINT_ANGLE_TOLERANCE`` =
    #   0.008726646 rad, the threshold of ``Limb.move_to_joint_positions``), the ceiling. No source
    #   gives the spread in between: 0.05 deg (a few counts), 0.022-0.25 deg in the sensitivity study.
    settle_deg: float = 0.05
    # - backlash: a joint stops short of its command by half this band on the side it came from
    #   (deg, full width per joint). Baxter's series elastic actuators drive their springs through
    #   geared motors (Williamson, "Series elastic actuators", MIT 1995; Pratt and Williamson
    #   1995), whose play the output encoder sees only as a direction-dependent stop. No source
    #   gives Baxter's: 0.05 deg, 0-0.2 deg in the sensitivity study.
    backlash_deg: float = 0.05
    # - elastic sag: the series elastic joints, position-controlled against a gravity model, sag
    #   under the part of the gravity torque the model misses, by torque / stiffness. The torque is
    #   the arm's gravity model (its links' masses, ``masses``, and the load at the wrist: hand and
    #   held brick, from the wrist force) at the move's end; ``gravity_model_error`` is the share
    #   uncompensated and ``joint_stiffness`` (N m/rad, S0 S1 E0 E1 W0 W1 W2) the position loop's
    #   stiffness at the output. No published value fixes either: Rethink publishes no spring
    #   constant, and series elastic springs are chosen soft on purpose (Pratt and Williamson
    #   1995). Defaults: 2000 N m/rad for the shoulder and elbow joints, 500 for the wrist, 5 % of
    #   the gravity torque uncompensated; the sensitivity study takes the share over 0.02-0.2
    #   (the sag's scale, equivalently the stiffness at 2.5 x to 0.25 x).
    gravity_model_error: float = 0.05
    joint_stiffness: tuple[float, ...] = (2000.0, 2000.0, 2000.0, 2000.0, 500.0, 500.0, 500.0)
    move_error_stream: int = 30  # the per-move draws' own generator: [stream, trial seed]
    # Home: hand at (0.25, 0.35, 1.05) pointing down, beside and below the sensor, out of its
    # view of the table (found by IK along a straight path from ``ready``).
    home: tuple[float, ...] = (1.1759, -1.913, 0.261, 2.3081, 0.0943, 1.1665, 1.9268)
    # Ready: hand 0.15 m above the workspace centre (0.72, 0, 0.90), pointing down, yaw 2.6 rad
    # (wrist W2 near mid-range): the IK's rest posture for grasps (elbow up).
    ready: tuple[float, ...] = (0.2771, -1.2125, -0.3597, 1.9793, 0.1677, 0.8322, 0.3666)
    # Present-to-camera: the grasped block held 0.45 m in front of the sensor, along its optical axis.
    present_distance: float = 0.45


ARM = ArmParams()
