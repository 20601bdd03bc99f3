"""The assembly task and the paper's experiments: the insertion of the grasped brick on the other,
where in-hand localization looks, and the experiments' set-up (the noise scene, the footnote-1
localizations, the noise series, Table 2's trials and the noise sweep's levels), in one
dataclass, as a trial reads both."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class AssemblyParams:
    """Insertion of the grasped brick on the other one (paper Fig. 3a) and the experiments' set-up.

    The hand carries the brick above the lower brick's believed pose at X_bar_1^0 (directly on top,
    studs into the cavity), lowers it slowly and presses ``press_depth`` past the believed seated
    height (more than the arm's millimetre-level error, so that an aligned brick always reaches its
    seat; the hand's grip or compliance yields beyond it), then lifts. Success is physical: both
    bricks end at least ``GraspParams.success_height`` above the table after the hold.
    """

    insert_clearance: float = 0.03  # m above the seated pose where the descent starts
    carry_speed: float = 0.30  # m/s of the hand carrying the brick
    insert_speed: float = 0.03  # m/s while inserting (slow, as a careful arm would)
    press_depth: float = 0.004  # m past the believed seated pose
    # The descent is a guarded move, as insertions are done: it stops where the wrist force
    # (``Arm.wrist_force``) has risen ``ArmParams.guard_force`` above its value in free air.
    # Where in-hand localization takes its frame. The paper's robot re-localizes the grasped brick
    # and "then approaches to the top of the second block" (Sec. 3): the look comes before that
    # move. So by default ("sensor") the hand holds the brick in front of the sensor, at
    # ``ArmParams.present_distance`` along its optical axis, where the finger classifier's training
    # views are taken too, and then carries it to the other brick. "above" (beyond the paper): the
    # brick is held in its insertion posture, ``inspect_height`` m above where the descent starts,
    # so that only a straight descent separates measuring from inserting and the arm's
    # posture-dependent kinematic error nearly cancels (the default up to 0.9.0; its Table 2 is in
    # the README, "Where the robot looks").
    inspect_at: str = "sensor"
    inspect_height: float = 0.10
    press_time: float = 0.2  # s held at the bottom before lifting
    hold_time: float = 0.5  # s at most held after the lift (until the bricks rest)
    clutch_every: int = 4  # physics steps between clutch updates
    # Sec. 3.1: two blocks at fixed poses (x m, y m, yaw deg); the left one (larger y) is picked.
    noise_scene: tuple[tuple[float, float, float], ...] = ((0.70, 0.09, 10.0), (0.72, -0.09, -15.0))
    repeat_localizations: int = 100  # the paper's footnote 1
    repeat_seed: int = 1000  # sensor-noise seeds repeat_seed + i of those localizations
    noise_draws: int = 50  # Table 1: 50 trials per configuration
    noise_sigma_t_mm: float = 20.0  # Sec. 3.1
    noise_sigma_r_deg: float = 20.0
    noise_seed: int = 2016  # the one noise series, shared by H, HI, S, SI
    complete_trials: int = 100  # Table 2
    # Beyond the paper: success against the noise level (``softgrasp reproduce --experiment sweep``),
    # the noise scenario at every sigma_t below (mm), sigma_r scaled alike at the paper's ratio
    # (noise_sigma_r_deg / noise_sigma_t_mm: 20 deg per 20 mm). ``sweep_draws`` Eq. (2) draws per
    # level from ``sweep_seed``, the same for H, HI, S, SI; every level scales the same standard-normal
    # draws (common random numbers), so levels differ in the size of the noise, not in its luck.
    sweep_sigma_t_mm: tuple[float, ...] = (0.0, 10.0, 20.0, 30.0, 40.0)
    sweep_draws: int = 20
    sweep_seed: int = 2017

    @property
    def sweep_sigma_r_deg(self) -> tuple[float, ...]:
        """sigma_r (deg) of every sweep level: sigma_t at the paper's ratio of sigma_r to sigma_t."""
        return tuple(
            t * self.noise_sigma_r_deg / self.noise_sigma_t_mm for t in self.sweep_sigma_t_mm
        )


ASSEMBLY = AssemblyParams()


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
    # Where the lower brick is held (and localized in the hand): on the sensor's optical axis at
    # ``ArmParams.present_distance``, upright, its free end towards the press arm.
    # deg: the lower brick's free end turned from the press arm towards the sensor where it is held
    # and localized, so that the sensor sees its free end face: the free half's studs repeat every
    # pitch, and seen side-on Algorithm 2 slid the estimate a whole pitch (SI, seeds 10-12 of the
    # complete scenario: 15.4, 15.5, 0.6 mm off at 0 deg; 0.28, 0.17, 0.32 mm at 45 deg). At 80 deg
    # the press arm no longer reaches the seat.
    hold_turn_deg: float = 45.0
    # How far the hold hand rises, opened, before the pull test (m).
    withdraw_height: float = 0.08
    # The press arm comes in to the seat from this far out on its own side and above it (m), so
    # that its carry does not sweep past the hold arm.
    approach_offset: float = 0.08


IN_AIR = InAirParams()
