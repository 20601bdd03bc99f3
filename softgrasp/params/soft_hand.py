"""The soft hand: four pneumatic PneuNets-style fingers below a palm, as a pseudo-rigid-body
model."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .brick import BRICK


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
    # How far the brick's true pose in the hand is from the planned grasp when the in-hand frame is
    # taken, under the paper's pose noise (sigma_t 20 mm, sigma_r 20 deg): RMS per axis of the
    # planned brick frame (x along the brick), translation mm and rotation deg about x, y, z, each
    # offset under the brick's half-turn symmetry. Measured on the robot over the 48 of 50
    # held-out trials (noise drawn from seed 77, no table's) that held the brick at their in-hand
    # frame (``experiments.inhand_prior.in_hand_spread``, printed by
    # ``benchmarks/bench_inhand_prior.py``, 0.16.0). Up to 0.16.0 it was measured on the
    # floating-hand rig after closing ((20.7, 4.6, 1.6) mm, (0.04, 0.42, 3.0) deg;
    # ``benchmarks/bench_hands.py``), which has no lift and no move to the sensor: on the robot a
    # brick held off its centre turns about its length and tilts about its width on the way there
    # (median 1.9 and 0.4 deg, a few by 10-50 deg), which the rig's 0.04 deg held out of the
    # estimate. (The median absolute offsets, a Cauchy density's own scale, (15.2, 1.2, 1.2) mm and
    # (1.9, 0.41, 0.14) deg, let more estimates of the soft hand into the clutch's capture on fresh
    # frames, 57 against 51 %, but pin the jaws' rare turned grasps: 87 against 93 %.)
    # In-hand localization takes it as its prior (``perception.inhand.GraspPrior``).
    grasp_spread_t_mm: tuple[float, float, float] = (19.3, 9.6, 4.8)
    grasp_spread_r_deg: tuple[float, float, float] = (5.7, 10.1, 6.3)
    # The same when the plan is as good as Algorithm 1's (``GRASP_SPREAD_LEVELS_MM``: 1 mm, 1 deg):
    # the complete scenario's held-out trials (scene seeds 200-249, the 49 of 50 that held the
    # brick; the same command). The rig had the brick seat on the post 1.9 mm above the plan in
    # every draw (z) and keep the plan's orientation within 0.03 deg; on the robot it is 1.8 mm in
    # z and turns 2.6 deg (RMS) about its length. Up to 0.16.0: (0.88, 0.07, 1.91) mm,
    # (0.01, 0.01, 0.03) deg (the rig).
    grasp_spread_precise_t_mm: tuple[float, float, float] = (1.54, 1.45, 1.83)
    grasp_spread_precise_r_deg: tuple[float, float, float] = (2.61, 0.39, 0.19)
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


SOFT_HAND = SoftHandParams()
