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
