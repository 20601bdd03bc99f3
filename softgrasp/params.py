"""Physical parameters of the simulated world, in one place, SI units, each with its source.

Frames: the world frame W has its origin on the floor below the robot's base, z up,
x pointing from the robot towards the table. Lengths are metres, angles radians
unless a name says otherwise (``_mm``, ``_deg``).

Everything that decides a physical outcome (sizes, masses, friction, sensor noise)
lives here so that a reader can audit it and an experiment can vary it; algorithm
settings (ICP thresholds, rotation steps) live with their algorithms.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class BrickDims:
    """A Duplo-compatible 2x4 stud-and-tube brick, metres.

    Duplo is the LEGO system scaled by two in the horizontal directions (Duplo studs
    clutch LEGO bricks). LEGO system dimensions: stud pitch 8.0 mm, stud diameter
    4.8 mm, stud height 1.7 mm, brick height 9.6 mm, 2-stud width 15.8 mm, tube outer
    diameter 6.51 mm (published LEGO design drawings, e.g. "LEGO dimensions",
    brickset/bricklink references). Duplo measured: 2x4 body 63.7 x 31.7 x 19.2 mm,
    stud pitch 16 mm, stud diameter 9.6 mm, stud height about 4.5 mm, wall about
    1.6 mm thick.
    """

    pitch: float = 0.016
    n_x: int = 4
    n_y: int = 2
    length: float = 0.0637  # along x
    width: float = 0.0317  # along y
    height: float = 0.0192  # body, without studs
    stud_radius: float = 0.0048
    stud_height: float = 0.0045
    top_thickness: float = 0.0016  # the plate the studs stand on
    # The cavity below is sized by the studs it takes: a stud clears the inner wall by
    # ``wall_clearance`` and the tubes by ``tube_clearance`` (LEGO's design drawings:
    # tubes touch the four studs around them, walls leave a few tenths of a millimetre).
    wall_clearance: float = 0.0002
    tube_clearance: float = 0.00005
    tube_inner_radius: float = 0.0048
    # The tubes end this far above the walls' lower edge: Duplo's patent makes them "slightly
    # shorter than the height of the sidewalls" so that a LEGO brick's studs can couple to the
    # underside (described at brickarchive.org/2018/01/duplo), so at least a LEGO stud's 1.7 mm.
    # A brick on the table stands on its walls alone.
    tube_recess: float = 0.0017
    mass: float = 0.016  # kg, a Duplo 2x4 weighs about 15-17 g (kitchen-scale measurement)
    lateral_friction: float = 0.5  # ABS on ABS, static friction 0.4-0.5 (engineering tables)
    # Bullet multiplies the two bodies' spinning-friction coefficients (m: torque about the contact
    # normal per newton of normal force). The brick carries this factor so that a hand can set its
    # pair coefficient (``SoftHandParams.spinning_friction``); brick on brick it gives 1e-6 m, the
    # negligible patch of rigid ABS contacts (more, 1e-4 m, already keeps a brick 1.5 mm off from
    # sliding onto the studs); the table keeps Bullet's 0.
    spinning_factor: float = 1e-6

    @property
    def wall_thickness_x(self) -> float:
        """End walls (normal to x), sized so the outer studs clear them by ``wall_clearance``."""
        return self.length / 2 - (
            self.n_x * self.pitch / 2 - self.pitch / 2 + self.stud_radius + self.wall_clearance
        )

    @property
    def wall_thickness_y(self) -> float:
        """Side walls (normal to y), sized like the end walls."""
        return self.width / 2 - (
            self.n_y * self.pitch / 2 - self.pitch / 2 + self.stud_radius + self.wall_clearance
        )

    @property
    def tube_outer_radius(self) -> float:
        """A tube sits between four studs: pitch*sqrt(2)/2 - stud radius - clearance."""
        return self.pitch * np.sqrt(2) / 2 - self.stud_radius - self.tube_clearance

    @property
    def stud_centres(self) -> np.ndarray:
        """(N, 2) stud centres in the brick frame (origin at the body's centre), metres."""
        xs = (np.arange(self.n_x) - (self.n_x - 1) / 2) * self.pitch
        ys = (np.arange(self.n_y) - (self.n_y - 1) / 2) * self.pitch
        return np.array([(x, y) for x in xs for y in ys])

    @property
    def tube_centres(self) -> np.ndarray:
        """(N, 2) centres of the tubes under the brick, between groups of four studs, metres."""
        xs = (np.arange(self.n_x - 1) - (self.n_x - 2) / 2) * self.pitch
        ys = (np.arange(self.n_y - 1) - (self.n_y - 2) / 2) * self.pitch
        return np.array([(x, y) for x in xs for y in ys])


@dataclass(frozen=True)
class ClutchParams:
    """The stud clutch between two bricks (``sim.clutch``).

    Contact decides whether the studs enter the cavity: a misaligned brick rests on the studs,
    4.5 mm too high. Once a brick is seated (fully down, level), the interference fit that holds
    real bricks is modelled by a fixed joint whose force is capped at ``holding_force``.
    No published pull-off force of a Duplo 2x4 pair was found; pulling one apart by hand takes
    roughly 5-15 N (our estimate). Lifting the assembly loads the joint with the lower brick's
    weight (0.16 N) and its inertia only, so outcomes are the same for any value above about 1 N.
    """

    seat_height_tol: float = (
        0.0004  # m: at most this far above fully seated (contact holds it at 0.0)
    )
    seat_tilt_tol_deg: float = 1.5  # relative tilt of the two bricks
    lattice_tol: float = 0.0015  # m: offset from a stud-lattice position
    yaw_tol_deg: float = 5.0  # relative yaw from a multiple of 180 deg
    holding_force: float = 10.0  # N
    release_distance: float = 0.002  # m: pulled this far from the engaged pose, the clutch lets go


@dataclass(frozen=True)
class TableParams:
    """The table the blocks stand on (a standard 75 cm desk), metres."""

    top_height: float = 0.75  # z of the table surface in W; desks are 72-76 cm
    centre_xy: tuple[float, float] = (0.80, 0.0)
    size_xy: tuple[float, float] = (0.80, 1.20)
    thickness: float = 0.04
    lateral_friction: float = 0.6  # laminated wood against ABS, about 0.5-0.7
    # Region where blocks are placed: (x_min, x_max, y_min, y_max) in W.
    workspace: tuple[float, float, float, float] = (0.60, 0.85, -0.20, 0.20)
    rgba: tuple[float, float, float, float] = (0.80, 0.78, 0.74, 1.0)  # light grey laminate


@dataclass(frozen=True)
class SensorParams:
    """A Kinect v1-like structured-light RGB-D sensor.

    Intrinsics: 640x480, f about 525-580 px (Kinect v1 factory calibration; the
    widely used ROS default is fx = fy = 525, cx = 319.5, cy = 239.5).
    Axial noise sigma(z) = 1.2 mm + 1.9 mm/m^2 (z - 0.4 m)^2, plus the grazing-angle
    term 0.1 mm/sqrt(m) / sqrt(z) * theta^2 / (pi/2 - theta)^2; lateral noise
    sigma_L = 0.8 px + 0.035 px * theta / (pi/2 - theta) (Nguyen, Izadi, Lovell,
    "Modeling Kinect Sensor Noise for Improved 3D Reconstruction and Tracking", 3DIMPVT 2012).
    Disparity is quantized to 1/8 px with baseline 7.5 cm (Khoshelham, Elberink,
    "Accuracy and Resolution of Kinect Depth Data", Sensors 2012).
    """

    width: int = 640
    height: int = 480
    fx: float = 525.0
    fy: float = 525.0
    cx: float = 319.5
    cy: float = 239.5
    near: float = 0.1  # render clip planes, metres
    far: float = 4.0
    min_range: float = 0.4  # Kinect v1 reads nothing nearer than about 0.4-0.5 m
    max_range: float = 4.0
    baseline: float = 0.075  # projector-to-IR-camera distance
    disparity_step_px: float = 1.0 / 8.0
    axial_sigma_a: float = 0.0012  # m
    axial_sigma_b: float = 0.0019  # m per m^2
    axial_sigma_z0: float = 0.4  # m
    axial_angle_coeff: float = 0.0001  # m * sqrt(m)
    lateral_sigma_px: float = 0.8
    lateral_angle_coeff_px: float = 0.035
    grazing_dropout_deg: float = 78.0  # beyond this incidence the pattern is lost
    edge_jump: float = 0.02  # m: a depth step this large is a depth edge
    edge_band_px: int = 1  # half-width of the band around a depth edge that may drop out
    edge_dropout_prob: float = 0.5  # chance of losing a pixel in that band (Kinect v1 loses edges
    # to projector shadow and pattern break-up, Khoshelham 2012)
    # Mount: looking down at the table from the robot's side, like the paper's head/torso sensor.
    eye_W: tuple[float, float, float] = (0.30, 0.0, 1.35)
    target_W: tuple[float, float, float] = (0.72, 0.0, 0.75)


@dataclass(frozen=True)
class LightParams:
    """Lighting of the rendered RGB image (pybullet's TinyRenderer model)."""

    direction: tuple[float, float, float] = (0.4, -0.3, 1.0)  # towards the light, in W
    color: tuple[float, float, float] = (1.0, 1.0, 1.0)
    distance: float = 2.0
    ambient: float = 0.55
    diffuse: float = 0.45
    specular: float = 0.0  # TinyRenderer adds it as a constant per face, not as a highlight: matte
    shadow: bool = False  # TinyRenderer's shadow map streaks large planes and costs +50% time


@dataclass(frozen=True)
class PhysicsParams:
    """Simulation settings that keep stacked contacts stable (Bullet defaults tightened)."""

    gravity: float = 9.81
    time_step: float = 1.0 / 240.0  # pybullet's default step
    solver_iterations: int = 50
    settle_speed: float = 1e-3  # m/s (and rad/s): a body below this is at rest
    settle_max_steps: int = 480  # 2 s of simulated time at most


BRICK = BrickDims()
CLUTCH = ClutchParams()
TABLE = TableParams()
SENSOR = SensorParams()
LIGHT = LightParams()
PHYSICS = PhysicsParams()

#: Colours (RGBA) blocks are drawn in, by name; the paper uses yellow and other Duplo colours.
BLOCK_COLOURS: dict[str, tuple[float, float, float, float]] = {
    "yellow": (0.98, 0.78, 0.05, 1.0),
    "red": (0.80, 0.08, 0.08, 1.0),
    "blue": (0.05, 0.30, 0.75, 1.0),
    "green": (0.10, 0.55, 0.20, 1.0),
}


# --- The robot: Baxter-like arm, soft hand, hard gripper, grasping --------------------------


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
    # Kinematic error: a constant offset on every encoder, drawn per robot N(0, sigma^2). Rethink
    # quotes Baxter's precision as +/-5 mm; read as two standard deviations, 2.5 mm per axis at the
    # hand. Over 16 grasp postures spread over the workspace (hand pointing down, 5 cm above the
    # table) the forward kinematics' covariance (``sim.arm.fk_covariance``) gives 1.27 mm RMS per axis
    # at 0.1 deg per joint, so 2.5 mm needs 0.196 deg: 0.2. (0.1 until 0.6.0: half the quoted
    # error.)
    joint_offset_sigma_deg: float = 0.2
    joint_offset_seed: int = 2014  # one fixed robot: its offsets are drawn once from this seed
    # Home: hand at (0.25, 0.35, 1.05) pointing down, beside and below the sensor, out of its
    # view of the table (found by IK along a straight path from ``ready``).
    home: tuple[float, ...] = (1.1759, -1.913, 0.261, 2.3081, 0.0943, 1.1665, 1.9268)
    # Ready: hand 0.15 m above the workspace centre (0.72, 0, 0.90), pointing down, yaw 2.6 rad
    # (wrist W2 near mid-range): the IK's rest posture for grasps (elbow up).
    ready: tuple[float, ...] = (0.2771, -1.2125, -0.3597, 1.9793, 0.1677, 0.8322, 0.3666)
    # Present-to-camera: the grasped block held 0.45 m in front of the sensor, along its optical axis.
    present_distance: float = 0.45


#: Pose noise of the pre-grasp belief (sigma_t mm, with sigma_r in deg alike: the paper's ratio) at
#: which each hand's grasp spread is measured (``grasp_spread_precise_*`` and ``grasp_spread_*`` of
#: the hands): a plan as good as Algorithm 1's (1 mm and 1 deg, a round bound above its footnote-2
#: repeatability of 0.34 mm and 0.67 deg, ``data/results/noise_mean_poses.json``) and the paper's
#: noise (Sec. 3.1). ``trial.inhand.grasp_spread_at`` interpolates between them.
GRASP_SPREAD_LEVELS_MM = (1.0, 20.0)


@dataclass(frozen=True)
class SoftHandParams:
    """Four pneumatic PneuNets-style fingers below a palm, in two facing pairs, as a
    pseudo-rigid-body model (the SoMo framework's: Graule, Teeple et al., "SoMo: Fast and accurate
    simulations of continuum robots in complex environments", IROS 2021).

    Each finger is a chain of ``n_segments`` rigid box links. Every segment hangs on two passive
    revolute joints: one bending in the finger's plane (the pressure bends it) and one across it
    (off-axis, ``lateral_ratio`` times stiffer), as SoMo's finger definitions do. Springs, dampers
    and the pressure torque tau = ``torque_per_kpa`` * p act on every bending joint.

    Calibration (component facts, never the experiments' tables):
    - geometry, mass and tip stiffness: SoMo's calibrated finger (examples/.../finger_def.yaml,
      after Abondance, Teeple, Wood, "A dexterous soft robotic hand for delicate in-hand
      manipulation", RA-L 2020): 100 mm long, 10 segments of 23 x 17 x 10 mm and 2.94 g, tip
      stiffness 6.1 N/m in the bending plane and 29 N/m across it (off-axis joint 4.7x stiffer);
      here the same finger as ``n_segments`` segments of L / n (fewer links, same tip behaviour).
      The joint stiffness follows from the tip stiffness of the straight chain, exactly:
      k = K_tip * l^2 * n (n + 1) (2 n + 1) / 6 with l = L / n.
    - pressure torque: the same finger's blocked tip force, 0.75 N at 100 kPa. A chain whose tip is
      held still pushes F = 3 tau / (l (2 n + 1)), so tau/kPa = F/kPa * l (2 n + 1) / 3.
    - the full pressure is the one at which free fingertips reach the hand's axis: a closing hand
      squeezes whatever it meets with that much curl left in hand (``benchmarks/bench_hands.py``).
    The paper's hand is built from the modular fingers of Homberg et al., "Haptic identification of
    objects using a modular soft robotic gripper", IROS 2015 (its ref. [2]); the paper's Fig. 3c
    gives the opening, 130 mm between facing fingers (here between their inner faces, open).

    Contact: silicone on ABS, static friction 1.2 (silicone elastomers grip smooth plastics at 1-2),
    a pair coefficient (``sim.contact`` converts it for Bullet). The pad is compliant: no value is
    published, so its stiffness is chosen by the flat-punch estimate k = 2 E a of an elastomer skin
    (E about 0.3 MPa, Dragon Skin / Elastosil class) over a patch of radius a = 5 mm: 3e3 N/m, which
    makes contact patches of millimetres (0.2-0.3 mm deep at the grip's 0.5-1 N). Torsion of that
    patch: (2/3) mu a (uniform pressure; Ciocarlie, Lackner, Allen, "Soft finger model with adaptive
    contact geometry", World Haptics 2007) = 0.004 m.

    Enveloping geometry (a hardware design for the 2x4 brick, not fitted to any experiment):
    - Splayed mount: each finger leaves the palm tilted outwards by ``mount_splay`` (an angled
      mounting block, as modular PneuNet grippers bolt fingers to a hub at a chosen angle). A
      constant-curvature finger whose root points beta outwards has its tip pointing straight down
      again at a curl of 2 beta, directly below its root, and lower than when open (its chord grows
      from L cos beta to L sin(beta)/beta). So the roots sit one half-thickness outside the brick's
      faces (``root_radius``) and the splay follows from the paper's 130 mm open span (Fig. 3c, here
      between facing fingertips' inner faces): the distal segments then meet the brick's side faces
      flat and vertical, low on the face, instead of rising over the top edge as straight-mounted
      curling fingers do (a 100 mm finger rises 19-27 mm while its tip travels 49 mm inwards).
    - Palm post: a rigid column under the palm on the hand's axis, its foot ``post_gap`` above the
      stud tops at the grasp pose: the brick's top meets it if the brick is pushed up or tips about
      its long axis. Real counterpart: the hub the four finger mounts are screwed to, extended by a
      printed stand-off faced with a flat rubber pad of ``post_size`` (the paper's Fig. 1b shows no
      such part: an addition). Flat, because it meets the studs wherever a grasp under the paper's
      noise holds the brick: its 40 mm reach the end studs of a brick held up to 49 mm off centre
      along its length, and it bears on the studs up to 12 mm either side of the long axis. Up to
      0.11.0 the post stood on four rubber bumpers over the central studs (``post_feet``): one
      contact point per stud where the pad makes up to four, but they reach only 42 mm off centre
      and bear 8 mm either side. The pad costs 20 % more per soft trial; the carry drift's 95th
      percentile for SI under noise was 6.2-6.7 mm on the bumpers and 0.6-1.1 mm on the pad
      (README, "The post's foot").
    - Grasp height: E so that the fingertips meet the faces ``tip_clearance`` above the table.
    - Full pressure 100 kPa: the pressure at which the finger's blocked force is calibrated (SoMo),
      so no extrapolation; it curls a free finger 2.2 rad, over twice the 2 beta = 1.0 rad at which
      the tips seat on the faces, and the rest of the curl is squeeze.
    Hand frame E: on the hand's axis at the level of the open fingertips, z along the fingers
    (away from the palm), x across the two finger pairs; the flange F is ``length`` above E.
    """

    n_fingers: int = 4  # two facing pairs (fingers 0, 1 at +x of E; 2, 3 at -x)
    pair_spacing: float = 0.035  # m between the axes of the two fingers of a pair (along E's y)
    # Segments per finger. SoMo uses 10; 5 keep the tip stiffness and blocked force exact (the joint
    # stiffness and torque are re-derived from them for any n, below) and halve the hand's degrees
    # of freedom, the factor every contact row's solve scales with (bench_hands: 10 segments cost
    # 0.40 s of CPU per simulated second holding the brick, 5 cost 0.18, at the step below).
    n_segments: int = 5
    finger_length: float = 0.100  # m, SoMo's calibrated finger
    finger_width: float = 0.023  # m across the bending plane (SoMo: 0.46 / 20)
    finger_thickness: float = 0.017  # m in the bending plane (SoMo: 0.34 / 20)
    finger_mass: float = 0.0294  # kg, 10 x 2.94 g (SoMo)
    open_span: float = 0.130  # m between opposing fingertips' inner faces, open (paper Fig. 3c)
    palm_radius: float = 0.045  # m, a hub just wider than the finger roots
    palm_height: float = 0.030
    palm_mass: float = 0.30
    tip_stiffness_bend: float = 6.1  # N/m at the tip, in the bending plane (SoMo / Abondance 2020)
    tip_stiffness_lateral: float = 29.0  # N/m at the tip, across it (same source)
    blocked_force: float = 0.75  # N at the straight finger's tip at ``blocked_force_kpa``
    blocked_force_kpa: float = 100.0
    # Joint damping c = 2 zeta sqrt(k I) with I one segment's inertia about its joint plus the
    # armature: zeta of a single joint's rotor. The chain's slowest bending mode is damped less
    # (zeta_1 = c omega_1 / 2k, about 0.2 with 5 segments and the armature below: a free finger
    # rings for about a second after a pressure step).
    damping_ratio: float = 0.7
    # Rotational inertia added to every segment (kg m^2, all axes; "armature" as in MuJoCo). The
    # explicit springs are stable only while the chain's fastest mode, about 2 sqrt(k / I) (n equal
    # rotors on n springs), stays below omega dt = 1 with the damping below; at 1/480 s and the
    # 5-segment off-axis joint (0.64 N m/rad) that needs I > 1.1e-5, and 1.2e-5 measurably set a
    # 10-segment hand shaking at 1/480 s. 3e-5: 2 sqrt(k / I) dt = 0.61. A quasi-static finger: the
    # rotor slows the closing (slowest bending mode 19 rad/s, settled well inside the 0.5 s ramp)
    # and leaves statics untouched; the hand translates during carries, which armature does not resist.
    armature: float = 3e-5
    max_pressure_kpa: float = 100.0  # SoMo's calibration pressure (see the docstring)
    inflate_time: float = 0.5  # s, the pressure ramps linearly (valve and line delay)
    lateral_friction: float = 1.2  # finger against ABS (pair coefficient)
    spinning_friction: float = 0.004  # m, (2/3) mu a of the pad's patch, pair coefficient
    pad_stiffness: float = 3000.0  # N/m, contact stiffness of a finger segment's pad
    pad_damping_ratio: float = 1.0  # of the pad spring against the brick's mass
    post_size: tuple[float, float] = (
        0.024,
        0.040,
    )  # m along E's x, y; inside the stud field's 32 x 64
    # Feet of the post, rubber hemispheres of ``post_foot_radius``, as (x, y) of their centres in E,
    # m; empty (the default): the flat pad. Up to 0.11.0 the post stood on four 10 mm bumpers (e.g.
    # 3M Bumpon SJ5302, 11.1 mm dia.) over the four central studs of a centred brick (studs at
    # +/-8 mm across and +/-8, +/-24 mm along it): (+/-0.008, +/-0.008), with
    # ``post_spinning_friction`` 0.00038 m, (2/3) mu a of the Hertz patch of a quarter of a ~1 N
    # press on a rubber hemisphere (R 5 mm, E about 2 MPa: a = (3 F R / 4 E*)^(1/3) = 0.7 mm).
    post_feet: tuple[tuple[float, float], ...] = ()
    post_foot_radius: float = 0.005  # m
    post_gap: float = (
        0.0  # m between the post's foot and the stud tops at the grasp pose (touching)
    )
    tip_clearance: float = 0.003  # m: the tips seat on the faces this far above the table
    post_friction: float = 0.8  # rubber foot on ABS (pair coefficient)
    # m, (2/3) mu a of the flat pad on one stud's top (a = the stud's radius, 4.8 mm)
    post_spinning_friction: float = 0.0026
    # Simulation settings the hand is validated at (bench_hands): the robot world's 1/480 s step and
    # Bullet's MLCP solver with Dantzig's pivoting method (pybullet constraintSolverType 3). Bullet
    # never warm-starts multibody contact rows, so its default PGS, restarted from zero every step,
    # leaves the static friction that holds the brick under-converged: at 1/480 s and 50 iterations
    # the held brick creeps 0.9 mm/s with no load but gravity (none at 200 iterations, 2.7x the
    # cost: 0.52 s of CPU per simulated second); the pivoting solve of the ~15 contacts of a grasp
    # costs less than 50 PGS iterations. Bullet still runs PGS iterations beside it (its fallback
    # when a pivoting solve fails, e.g. on coincident contact points): at 50 the brick crept
    # 0.19 mm in 2 s of holding, at 200 0.003 mm, for 8 % more CPU (bench_hands, one grasp).
    # Caveat: Bullet's multibody MLCP (btMultiBodyMLCPConstraintSolver) takes the normal and the
    # two lateral friction rows of each contact but not the torsional one, so Bullet applies
    # ``spinning_friction`` and ``post_spinning_friction`` only in steps where it falls back to PGS.
    # For the finger pads ``sim.contact.PatchTorsion`` adds the row back every step (up to
    # spinning_friction times the pad's normal force, elastic below it with
    # ``pad_torsion_stiffness``): without it a brick pinched on one point per side turned freely
    # about the pinch, 3.8 deg in a 46 deg wrist turn with the brick 20 mm off-centre and yawed
    # 34 deg (0.07 deg with it, 0.09 deg under PGS; ``hand_validation.wrist_turn``; on the post's
    # bumpers of 0.11.0: on the flat pad that case turns 1.14 deg without it, 0.67 with). In the rare
    # fallback steps both act. The post keeps Bullet's alone: its pad meets each stud in up to four
    # points, whose lateral friction resists twist. On the bumpers, grasps far off the brick's centre
    # along its long axis (only one finger pair on it, |dy| > 35 mm) dropped more often than under
    # PGS; on the pad 48 of 50 noise draws hold (bench_hands --noise-only).
    # The MLCP also treats contacts as rigid: ``pad_stiffness`` and ``pad_damping_ratio`` act on the
    # normal only under PGS (a closed grasp's finger contacts penetrate 0.010 mm under the MLCP,
    # 0.111 mm under PGS at 200 iterations, for the same 1.6-1.7 N of grip), so the patch is the
    # pad-face overlap of the rigid segments, not a compliant one. Under the MLCP they still set
    # the patch's twist stiffness and damping (``pad_torsion_stiffness``, ``PatchTorsion``).
    time_step: float = 1.0 / 480.0  # s
    solver_iterations: int = 200
    constraint_solver: str = "dantzig"  # "dantzig" (MLCP) or "pgs" (Bullet's default)
    # Regularization of the pivoting solve (Bullet's global constraint force mixing, added to the
    # diagonal of every row). Without it the pivoting solve fails on the held brick's redundant
    # contacts (up to four coplanar points per pad and per stud under the post) in most steps of the carry
    # and insertion, and Bullet falls back to cold-started PGS: 2.9 ms a step against 0.7
    # (benchmarks/bench_trial.py). As a compliance it is a contact stiffness of 1 / (cfm dt) =
    # 4.8e9 N/m, three orders of magnitude stiffer than the stiffest contact in the scene (ABS on ABS
    # over a 1 mm patch, 2 E a with E = 2 GPa: 4e6 N/m), so no contact yields measurably more; 1e-8
    # already stops most fallbacks, 1e-7 is the decade above it.
    global_cfm: float = 1e-7
    # How far the brick's true pose in the hand is from the planned grasp once the fingers have
    # closed under the paper's pose noise (sigma_t 20 mm, sigma_r 20 deg): RMS per axis of the planned
    # brick frame (x along the brick), translation mm and rotation deg about x, y, z. Measured on the
    # floating-hand rig over the 48 of 50 draws it grasped and carried
    # (``experiments.hand_validation.grasp_spread``, printed by ``benchmarks/bench_hands.py``), with
    # the post's flat pad and the rig's link frames refreshed after every step, as the robot's world
    # refreshes them (0.13.0; 0.12.0 read them stale: (20.6, 4.9, 1.6) mm, (0.06, 0.33, 3.3) deg; on
    # the bumpers of 0.11.0: 43 draws, (16.7, 4.7, 2.4) mm and (3.2, 1.0, 0.15) deg). The pad keeps
    # the brick from tilting about its length; the turn about z comes from one or two draws whose
    # brick swivels by tens of degrees as the fingers close (90 % of the draws lie within 0.3 deg of
    # the plan).
    # In-hand localization takes it as its prior (``perception.inhand.GraspPrior``).
    grasp_spread_t_mm: tuple[float, float, float] = (20.7, 4.6, 1.6)
    grasp_spread_r_deg: tuple[float, float, float] = (0.04, 0.42, 3.0)
    # The same when the plan is as good as Algorithm 1's (``GRASP_SPREAD_LEVELS_MM``: 1 mm, 1 deg),
    # 30 rig draws, all grasped (``benchmarks/bench_hands.py --noise-only --grasps 30 --sigma-t 1``).
    # The brick seats on the post 1.9 mm above the plan in every draw (the z entry), and keeps the
    # plan's orientation: 0.03 deg about z, below 0.005 about x and y (here 0.01 deg, the smallest
    # scale given; on the bumpers 0.09 about y). Algorithm 2's prior when the robot's belief is that
    # precise (the complete scenario): a wide prior there let the ICP slide the brick along its
    # hidden length (4 mm off in two Table 2 trials of 0.5.0 whose plan was 1.2 mm off).
    grasp_spread_precise_t_mm: tuple[float, float, float] = (0.88, 0.07, 1.91)
    grasp_spread_precise_r_deg: tuple[float, float, float] = (0.01, 0.01, 0.03)
    rgba: tuple[float, float, float, float] = (0.62, 0.32, 0.86, 1.0)  # violet tinted silicone
    # The hub and post in the fingers' colour (printed or cast so): the colour classifier of
    # Algorithm 2 then masks the whole hand, as the paper's masks its soft hand, and a dark post on
    # the brick's top is not taken for the brick (it sits inside the in-hand window).
    palm_rgba: tuple[float, float, float, float] = rgba

    @property
    def root_radius(self) -> float:
        """m from the hand's axis to a finger root's centre line: half a thickness outside the
        brick's face, where the tip of a finger curled by 2 beta lands (see the docstring)."""
        return BRICK.width / 2 + self.finger_thickness / 2

    @property
    def mount_splay(self) -> float:
        """rad, outward tilt of a finger at its root: the open tips' inner faces ``open_span`` apart."""
        reach = self.open_span / 2 + self.finger_thickness / 2 - self.root_radius
        return float(np.arcsin(reach / self.finger_length))

    @property
    def open_footprint(self) -> tuple[float, float]:
        """m, half extents of the open fingers seen from above, about the hand's axis: (along E's
        x, across the pairs; along E's y). The outer lower corner of a splayed tip sits half a
        thickness times cos(beta) outside the tip's centre line, ``open_span`` / 2 + thickness / 2
        from the axis."""
        half_x = self.open_span / 2 + self.finger_thickness / 2 * (1 + np.cos(self.mount_splay))
        return float(half_x), self.pair_spacing / 2 + self.finger_width / 2

    @property
    def length(self) -> float:
        """Flange to E (palm plus the open fingers' height), metres."""
        return self.palm_height + self.finger_length * np.cos(self.mount_splay)

    @property
    def seat_drop(self) -> float:
        """m the tips go down from E while curling by 2 beta onto the faces."""
        b = self.mount_splay
        return self.finger_length * (np.sin(b) / b - np.cos(b))

    @property
    def grasp_height(self) -> float:
        """m of E above the table at the grasp pose."""
        return self.tip_clearance + self.seat_drop

    @property
    def post_bottom_above_E(self) -> float:
        """m from E up to the post's foot."""
        return BRICK.height + BRICK.stud_height + self.post_gap - self.grasp_height

    @property
    def segment_length(self) -> float:
        return self.finger_length / self.n_segments

    def _chain(self) -> float:
        n, l = self.n_segments, self.segment_length
        return l * l * n * (n + 1) * (2 * n + 1) / 6

    @property
    def stiffness(self) -> float:
        """Bending joint stiffness, N m/rad, from the tip stiffness of the straight finger."""
        return self.tip_stiffness_bend * self._chain()

    @property
    def lateral_stiffness(self) -> float:
        """Off-axis joint stiffness, N m/rad."""
        return self.tip_stiffness_lateral * self._chain()

    @property
    def lateral_ratio(self) -> float:
        return self.lateral_stiffness / self.stiffness

    @property
    def torque_per_kpa(self) -> float:
        """N m per kPa on every bending joint, from the blocked tip force."""
        n, l = self.n_segments, self.segment_length
        return self.blocked_force / self.blocked_force_kpa * l * (2 * n + 1) / 3

    @property
    def pad_patch_radius(self) -> float:
        """m, the pad's contact patch radius a, from its torsion (2/3) mu a (``spinning_friction``)."""
        return 1.5 * self.spinning_friction / self.lateral_friction

    @property
    def pad_torsion_stiffness(self) -> float:
        """N m/rad, the pad patch's twist stiffness before it slips: a bonded circular patch on an
        elastic layer twists as T = (16/3) G a^3 theta (Reissner and Sagoci 1944), G = E/3 for an
        incompressible elastomer, and E = pad_stiffness / (2 a) (the flat-punch estimate the pad's
        stiffness is set by): (8/9) pad_stiffness a^2, 0.067 N m/rad for a = 5 mm."""
        a = self.pad_patch_radius
        return 8.0 / 9.0 * self.pad_stiffness * a**2

    @property
    def damping(self) -> float:
        """N m s/rad per bending joint."""
        inertia = self.finger_mass * self.finger_length**2 / 3 / self.n_segments + self.armature
        return 2 * self.damping_ratio * np.sqrt(self.stiffness * inertia)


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
    # The brick's in-hand pose after closing against the planned grasp, as
    # ``SoftHandParams.grasp_spread_t_mm`` (the same rig and draws, of them the 17 the jaws grasped
    # and carried): the jaws square the brick up and centre it between them.
    grasp_spread_t_mm: tuple[float, float, float] = (13.4, 0.1, 0.37)
    grasp_spread_r_deg: tuple[float, float, float] = (0.18, 0.77, 0.35)
    # At Algorithm 1's precision (``GRASP_SPREAD_LEVELS_MM``), 30 rig draws, all grasped
    # (``bench_hands.py --noise-only --grasps 30 --sigma-t 1``): as ``SoftHandParams``'.
    grasp_spread_precise_t_mm: tuple[float, float, float] = (0.85, 0.06, 0.04)
    grasp_spread_precise_r_deg: tuple[float, float, float] = (0.25, 0.22, 0.3)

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


ARM = ArmParams()
SOFT_HAND = SoftHandParams()
HARD_GRIPPER = HardGripperParams()
GRASP = GraspParams()


# --- The assembly task and the paper's experiments -----------------------------------------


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
