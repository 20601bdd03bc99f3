"""The hard hand: Baxter's electric parallel gripper."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class HardGripperParams:
    """Baxter's electric parallel gripper as described by RethinkRobotics/baxter_common
    (rethink_ee_description/urdf/electric_gripper/: rethink_electric_gripper.xacro,
    fingers/standard_narrow.xacro, fingers/basic_hard_tip.xacro).

    - Stroke: each finger slides 0-20.833 mm (41.7 mm in all), effort 20 N.
    - Base 25 mm below the wrist's hand frame (our flange F), finger slides 20 mm below it.
    - Standard narrow finger, 75 mm; a basic hard tip at its end, a 16 x 6.5 x 37 mm block (16 mm
      along the brick's long axis) whose inner face is 9.5 mm in from the finger's slide axis.
    - Finger slots 9.5 mm apart: with the finger in slot s, a tip's inner face is
      (s - 1) * 9.5 - 1.5 mm from the gripper's axis when closed, plus the 20.833 mm stroke open.
      ``slot`` is the one whose range holds the brick (``hands.slot_for``): slot 2, 16.0-57.7 mm.
    So the jaws open 57.7 mm, not the paper's "about 13 cm" (its Fig. 3c): no slot of this gripper
    opens that far while still closing on a 31.7 mm brick (at most 31.7 + 41.7 = 73.4 mm). The 13 cm
    is the soft hand's opening (``SoftHandParams.open_span``).
    Friction: hard plastic (ABS/nylon tip) on ABS, 0.35 (engineering tables: 0.3-0.4), pair value.
    Torsion: the tip presses flat on the brick's side over its 16 mm width and the 11 mm of face
    below the brick's top at the grasp height; uniform pressure over that rectangle resists twisting
    up to mu N r_mean with r_mean = 4.9 mm its mean distance from the centre: 1.7e-3 m.
    Closing speed: not published for the gripper; 0.1 m/s per finger (it closes in about 0.2 s).
    Hand frame E as for the soft hand (at the tips' lower ends); the fingers close along E's x.
    """

    stroke: float = 0.020833  # m per finger (URDF limit)
    slot_pitch: float = 0.0095  # m between finger slots
    tip_offset_closed: float = -0.0015  # m: a tip's inner face from the axis, slot 1, closed
    slot: int = 2
    base_offset: float = 0.025  # m flange to gripper base
    slide_offset: float = 0.020  # m gripper base to the finger slides
    base_size: tuple[float, float, float] = (
        0.100,
        0.058,
        0.058,
    )  # m, the base's collision cylinder's box
    finger_length: float = 0.075  # standard narrow finger
    finger_size: tuple[float, float] = (0.0135, 0.010)  # m along E's x, y (its collision box)
    finger_inset: float = 0.01725  # m from the slide axis to the finger box's centre, outwards
    tip_size: tuple[float, float, float] = (0.0065, 0.016, 0.037)  # m along E's x, y, z
    tip_inset: float = 0.0095  # m from the slide axis to the tip's inner face, outwards
    tip_bottom: float = 0.0785  # m below the slides: the tip's lower end (75 + 3.5 mm)
    finger_mass: float = 0.03  # kg, finger and tip (URDF: 0.02 + 0.01)
    body_mass: float = 0.30  # kg (URDF base)
    max_force: float = 20.0  # N per finger
    close_speed: float = 0.10  # m/s per finger
    lateral_friction: float = 0.35  # tip against ABS (pair coefficient)
    spinning_friction: float = 0.0017  # m, mu r_mean of the tip's patch (pair coefficient)
    rgba: tuple[float, float, float, float] = (0.20, 0.20, 0.22, 1.0)
    # Simulation settings its bench figures were measured at (bench_hands' floating rig): at 1/480 s
    # and at 0.5 ms (50 iterations, PGS) it gives the same figures, within 2 % (slip torque about
    # the jaws' axis 0.132 / 0.135 N m, pull-out 14.0 / 14.0 N, no tilt under the 5 N press, the same
    # 5 of 12 noise draws grasped, carry drift p95 0.013 / 0.003 mm), at a quarter of the cost.
    time_step: float = 1.0 / 480.0  # s
    solver_iterations: int = 50
    constraint_solver: str = "pgs"
    global_cfm: float = 0.0  # PGS needs no regularization (``SoftHandParams.global_cfm``)
    # The brick's in-hand pose at the in-hand frame against the planned grasp, as
    # ``SoftHandParams.grasp_spread_t_mm`` (RMS, the same command and held-out trials: here the 22
    # of 50 noise draws the jaws held, 0.16.0): the jaws square the brick up and centre it between
    # them. Up to 0.16.0, on the floating-hand rig: (13.4, 0.1, 0.37) mm, (0.18, 0.77, 0.35) deg.
    grasp_spread_t_mm: tuple[float, float, float] = (19.1, 0.94, 1.49)
    grasp_spread_r_deg: tuple[float, float, float] = (0.25, 1.79, 2.42)
    # At Algorithm 1's precision (``GRASP_SPREAD_LEVELS_MM``): the complete scenario's held-out
    # trials, the 44 of 50 the jaws held; as ``SoftHandParams``'. Up to 0.16.0, on the rig:
    # (0.85, 0.06, 0.04) mm, (0.25, 0.22, 0.3) deg.
    grasp_spread_precise_t_mm: tuple[float, float, float] = (0.68, 0.04, 0.96)
    grasp_spread_precise_r_deg: tuple[float, float, float] = (0.29, 0.42, 0.12)

    @property
    def closed_gap(self) -> float:
        """Distance between the tips' inner faces fully closed, m."""
        return 2 * ((self.slot - 1) * self.slot_pitch + self.tip_offset_closed)

    @property
    def open_span(self) -> float:
        """Distance between the tips' inner faces fully open, m."""
        return self.closed_gap + 2 * self.stroke

    @property
    def length(self) -> float:
        """Flange to E (the tips' lower ends), m."""
        return self.base_offset + self.slide_offset + self.tip_bottom


HARD_GRIPPER = HardGripperParams()
