"""The grasp: its sequence (approach, descend, close, lift, hold) and success predicate, and the
belief noise each hand's grasp spread is measured at."""

from __future__ import annotations

from dataclasses import dataclass

#: Pose noise of the pre-grasp belief (sigma_t mm, with sigma_r in deg alike: the paper's ratio) at
#: which each hand's grasp spread is measured (``grasp_spread_precise_*`` and ``grasp_spread_*`` of
#: the hands): a plan as good as Algorithm 1's (1 mm and 1 deg, a round bound above its footnote-2
#: repeatability of 0.34 mm and 0.67 deg, ``data/results/noise_mean_poses.json``) and the paper's
#: noise (Sec. 3.1). ``trial.inhand.grasp_spread_at`` interpolates between them.
GRASP_SPREAD_LEVELS_MM = (1.0, 20.0)


@dataclass(frozen=True)
class GraspParams:
    """The grasp sequence (approach, descend, close, lift, hold) and its success predicate."""

    approach_height: float = 0.10  # m above the grasp pose
    # Jaw tips above the table at the grasp pose, m. Rigid fingers must stay clear of the table
    # by more than the arm's error (Baxter: about +/-5 mm, Rethink's specification), or they crash
    # into it. (The soft hand's grasp height is its own: ``SoftHandParams.grasp_height``.)
    tip_clearance_hard: float = 0.008
    move_speed: float = 0.15  # m/s of the hand near the block (descend, lift)
    # Home to above the block is a free-space move: at Baxter's joint speed limits
    # (``ArmParams.joint_speed_limits``), the hand's speed not capped.
    # The descent's last ``guard_start`` is a guarded move at ``guard_speed`` (the insertion's
    # speed): it stops where the wrist force rises ``ArmParams.guard_force``. A rigid jaw that lands
    # on the brick stops it above the grasp pose, and the grasp is abandoned ("blocked").
    guard_start: float = 0.010  # m above the grasp pose
    guard_speed: float = 0.03  # m/s
    # Soft hand: the descent aims ``post_overshoot`` below the grasp pose, so that the palm post's
    # foot stops it on the stud tops; the hand backs off ``post_retract`` while the fingers close
    # (they slide an off-centre brick to the axis), then reseats the post at ``reseat_speed``.
    post_overshoot: float = 0.002  # m
    post_retract: float = 0.002  # m
    reseat_speed: float = 0.01  # m/s
    close_time: float = 0.7  # s allowed for closing
    lift_height: float = 0.10  # m: lift 10 cm to test the grasp
    hold_time: float = 1.0  # s at most: the hold ends once the block rests (a slipping one shows)
    success_height: float = 0.05  # m: block at least this far above the table after the hold
    follow_tolerance: float = 0.02  # m: the block moved with the hand within this distance
    # Waits that end when what they wait for is at rest (``RobotWorld.wait_until_still``): every
    # watched body below these speeds for ``rest_window`` s. 2 mm/s moves a brick 2 mm in a 1 s hold,
    # a tenth of ``follow_tolerance``: a brick slipping fast enough to fail a test never looks still.
    rest_speed: float = 0.002  # m/s
    rest_spin: float = 0.02  # rad/s
    rest_window: float = 0.1  # s


GRASP = GraspParams()
