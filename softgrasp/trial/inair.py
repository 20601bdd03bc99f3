"""Dual-arm assembly in the air (the paper's future work, Sec. 4), stage by stage, decided by physics.

Two arms on one torso (``sim.dual_arm``) with the same kind of hand, the one RGB-D sensor, two
bricks on the table. The trial is built from the tabletop trial's stages, each run by one arm
(``RobotWorld.using``): Algorithm 1 localizes both bricks (complete scenario) or the noise scenario
perturbs both believed poses (Eq. 1-2, a draw each); each arm grasps one brick (``execute_grasp``)
by its outer end, its hand leaning outwards (``end_grasps``), and parks at home; the hold arm
brings the lower brick before the sensor (``hold_pose``, chosen where both arms reach), waits until
it rests in the hand, localizes it there (HI-HI, SI-SI: ``localize_grasped``, Algorithm 2 with
the hand's mask) and holds still; the press arm comes to its approach beside and above the seat
planned on that estimate (``seat_pose``), and its brick is localized there, where only the short
press is left; from the two estimates it plans the seat again and presses (``insertion.press``);
the hold hand opens and withdraws; the press arm lifts (``insertion.lift_clear``): the lower brick
hanging from the clutch is the pull test, the same as the tabletop's.

Stages reached, in order (``STAGES``): grasped (both), lifted (both clear of the table), in contact
(the bricks touched during the press), clutched (at the intended studs), held (the pull test).
Outcomes (``OUTCOMES``): held, off_by_N (clutched N stud pitches from the intended place), or the
first failure: grasp_failed, unreachable, arm_collision (the arms touched: the robot stops),
dropped (a brick left its hand), jam (the press ended in contact, unclutched), missed (no contact),
released (clutched, but the pull parted the bricks).
Poses are 4x4 world-frame (W) matrices, metres; O is a brick's frame, E a hand's.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field

import numpy as np

from ..calibration import load_calibration
from ..configs import check_config, check_noise, check_scenario, planar_noise
from ..errors import InputError
from ..geometry import invert, rot_z, se3
from ..params import ASSEMBLY, BRICK
from ..params.inair import IN_AIR, SIDES, InAirParams
from ..sim.dual_arm import side_arms
from ..sim.robot_world import ArmCollision
from ..sim.scene import process_client
from .grasp import bottom_height, execute_grasp, grasp_poses
from .inhand import in_hand_params, localize_grasped
from .insertion import lift_clear, press
from .record import error_dict
from .run import belief_sigma, localize_table, studs_off
from .world import AssemblyWorld, nearest_block, noise_scene_poses, process_model, share_model

#: The stages of an in-air trial, in the order a trial reaches them.
STAGES = ("grasped", "lifted", "in_contact", "clutched", "held")
#: The components of a pose offset (``pose_offset``).
OFFSET_KEYS = ("x_mm", "y_mm", "yaw_deg", "tilt_deg")
#: Outcomes of an in-air trial ("off_by_N" for any N >= 1).
OUTCOMES = (
    "held",
    "off_by_N",
    "grasp_failed",
    "unreachable",
    "arm_collision",
    "dropped",
    "jam",
    "missed",
    "released",
    "failure",
)


def _ry(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return se3(np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]))


def end_grasps(model, hand: str, p: InAirParams = IN_AIR, hand_params=None) -> list[np.ndarray]:
    """Grasps X_EO of ``model`` by either end: the tabletop top grasps (``grasp.grasp_poses``) slid
    ``p.end_grasp_soft`` or ``p.end_grasp_hard`` along the brick's length and leaned (``p.lean_soft_deg``, ``p.lean_hard_deg``) outwards (the hand's
    top away from the brick's free end) about the width axis through the brick's centre line."""
    slide = p.end_grasp_soft if hand == "soft" else p.end_grasp_hard
    lean = np.radians(p.lean_soft_deg if hand == "soft" else p.lean_hard_deg)
    out = []
    for X_EO in grasp_poses(model, hand, hand_params=hand_params):
        X_OE = invert(X_EO)
        for s in (1.0, -1.0):  # the hand at the brick's -s end, the free end at +s
            out.append(invert(se3(None, (-s * slide, 0.0, 0.0)) @ _ry(-s * lean) @ X_OE))
    return out


def free_end(X_EO: np.ndarray) -> float:
    """+1 or -1: the end of the brick (along its x) that the hand grasping it at X_EO leaves free."""
    return 1.0 if invert(X_EO)[0, 3] < 0 else -1.0


def hold_pose(
    X_EO: np.ndarray,
    X_WC: np.ndarray,
    towards: np.ndarray,
    turn_deg: float = 0.0,
    distance: float = IN_AIR.hold_distance,
) -> np.ndarray:
    """X_WE holding the lower brick (planned grasp X_EO) upright on the sensor's optical axis,
    ``distance`` m in front of it, its free end pointing along ``towards`` (W, horizontal: at the
    press arm) turned ``turn_deg`` towards the sensor, where it is localized in the hand and then
    held still."""
    optical = X_WC[:3, 2]
    centre = X_WC[:3, 3] + distance * optical
    f = np.array([towards[0], towards[1], 0.0], dtype=float)
    f /= np.linalg.norm(f)
    to_sensor = X_WC[:3, 3] - centre
    side = np.sign(np.cross(f, to_sensor)[2]) or 1.0  # turn f about z towards the sensor
    f = rot_z(side * np.radians(turn_deg)) @ f
    x = f * free_end(X_EO)  # the brick's x axis in W
    R = np.column_stack([x, np.cross([0.0, 0.0, 1.0], x), [0.0, 0.0, 1.0]])
    return se3(R, centre) @ invert(X_EO)


def _reachable_hold_pose(world, arms: dict, X_EO: dict, X_WC, out, p: InAirParams = IN_AIR):
    """The first of the hold poses turned ``p.hold_turns_deg`` towards the sensor where the hold
    arm reaches it and the press arm reaches the seat it implies and its approach (IK, from the
    planned grasps ``X_EO``, the seat also tilted ``p.reach_margin_deg`` either way about the
    hand's y axis); ``_Stop`` when none is."""
    hold, press_arm = world.arms[arms["hold"]], world.arms[arms["press"]]
    rise = np.array([0.0, 0.0, p.approach_rise])
    for turn in p.hold_turns_deg:
        X_WE = hold_pose(X_EO["hold"], X_WC, out, turn, p.hold_distance)
        if hold.ik(X_WE) is None:
            continue
        X_seat = seat_pose(X_WE @ X_EO["hold"], X_EO["hold"], X_EO["press"], p)
        X_approach = se3(None, p.approach_out * out + rise) @ X_seat
        # With a margin: the in-hand estimates move the seat by a few degrees.
        margin = [X_seat @ _ry(np.radians(a)) for a in (-p.reach_margin_deg, p.reach_margin_deg)]
        if all(press_arm.ik(X) is not None for X in [X_seat, X_approach, *margin]):
            return X_WE
    raise _Stop("unreachable", "no hold pose lets the hold arm hold and the press arm seat")


def stacked_offset(X_EO_lower: np.ndarray, X_EO_upper: np.ndarray, p: InAirParams = IN_AIR):
    """X_01: the upper brick's intended pose in the lower one's frame: on top, ``p.stack_pitches``
    along the lower brick towards its free end, turned so that the upper hand's end lies beyond."""
    s_low, s_up = free_end(X_EO_lower), free_end(X_EO_upper)
    turn = rot_z(0.0) if -s_low * s_up > 0 else rot_z(np.pi)
    return se3(turn, (s_low * p.stack_pitches * BRICK.pitch, 0.0, BRICK.height))


def seat_pose(X_W_lower: np.ndarray, X_EO_lower, X_EO_upper, p: InAirParams = IN_AIR):
    """X_WE of the press hand that seats the upper brick (believed in-hand pose X_EO_upper) on the
    lower brick believed at X_W_lower (held with X_EO_lower)."""
    return X_W_lower @ stacked_offset(X_EO_lower, X_EO_upper, p) @ invert(X_EO_upper)


def pose_offset(X_target: np.ndarray, X: np.ndarray, symmetries=(np.eye(4),)) -> dict:
    """{"x_mm", "y_mm", "yaw_deg", "tilt_deg"} of pose X in the frame of X_target (the offset in
    its xy plane, the turn about its z, the angle between the two z axes: what the clutch's
    lattice, yaw and tilt tolerances judge), of X's symmetric variants (``Model.symmetries``) the
    one turned least from X_target."""
    best = None
    for S in symmetries:
        D = invert(X_target) @ X @ S
        yaw = float(np.degrees(np.arctan2(D[1, 0], D[0, 0])))
        if best is None or abs(yaw) < abs(best[1]):
            best = (D, yaw)
    D, yaw = best
    return {
        "x_mm": round(float(D[0, 3]) * 1e3, 3),
        "y_mm": round(float(D[1, 3]) * 1e3, 3),
        "yaw_deg": round(yaw, 3),
        "tilt_deg": round(float(np.degrees(np.arccos(np.clip(D[2, 2], -1.0, 1.0)))), 3),
    }


@dataclass
class InAirRecord:
    """What one in-air trial did: the stages it reached (``STAGES``), its outcome and, for the
    failures, why; per arm ("hold", "press") the grasp's outcome and the in-hand errors before and
    after Algorithm 2 (IOL configurations); ``relative_error``: with the press hand at rest at its approach, the
    upper brick's true pose carried by the hand's remaining planned move against the intended one
    on the lower brick's true pose (``pose_offset``, in the lower brick's frame; ``belief_error``
    the robot's belief of the relative pose against the truth); ``stack_offset_mm`` how far from the intended place a
    clutched upper brick sits; ``final_X_WO`` the bricks' true final poses; ``timings_ms`` per stage."""

    config: str
    seed: int
    scenario: str
    noise: list | None = None
    stages: list = field(default_factory=list)
    outcome: str = "failure"
    reason: str | None = None
    grasp_outcomes: dict = field(default_factory=dict)
    inhand_error_before: dict = field(default_factory=dict)
    inhand_error_after: dict = field(default_factory=dict)
    relative_error: dict | None = None
    belief_error: dict | None = None
    stack_offset_mm: float | None = None
    final_X_WO: list = field(default_factory=list)
    timings_ms: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return asdict(self)

    def csv_fields(self) -> dict:
        """The record's columns of a results row (``experiments.runner``; the in-air columns are
        ``experiments.inair.MEASURED``): grasped = both grasped,
        assembled = held; the in-hand errors are the press arm's, ``hold_*`` the hold arm's."""

        def err(role: str, when: dict, unit: str) -> float:
            e = when.get(role)
            return math.nan if e is None else float(e[unit])

        def offset(e: dict | None, key: str) -> float:
            return math.nan if e is None else float(e[key])

        reached = set(self.stages)
        return {
            "outcome": self.outcome,
            "grasped": int("grasped" in reached),
            "assembled": int(self.outcome == "held"),
            "inhand_before_mm": err("press", self.inhand_error_before, "mm"),
            "inhand_before_deg": err("press", self.inhand_error_before, "deg"),
            "inhand_after_mm": err("press", self.inhand_error_after, "mm"),
            "inhand_after_deg": err("press", self.inhand_error_after, "deg"),
            "finger_mask_iou": math.nan,
            "carry_drift_mm": math.nan,
            "carry_drift_deg": math.nan,
            "contact_yield_mm": math.nan,
            "contact_yield_deg": math.nan,
            "lower_moved_mm": math.nan,
            **{f"reached_{s}": int(s in reached) for s in STAGES[1:]},
            "hold_inhand_after_mm": err("hold", self.inhand_error_after, "mm"),
            "hold_inhand_after_deg": err("hold", self.inhand_error_after, "deg"),
            **{f"relative_{k}": offset(self.relative_error, k) for k in OFFSET_KEYS},
            **{f"belief_{k}": offset(self.belief_error, k) for k in OFFSET_KEYS},
        }


class _Stop(Exception):
    """Ends a trial at its first failure, with the outcome and why."""

    def __init__(self, outcome: str, reason: str):
        super().__init__(reason)
        self.outcome, self.reason = outcome, reason


def _check_noise_pair(scenario: str, noise) -> list | None:
    if scenario == "complete":
        if noise is not None and any(any(n) for n in noise):
            raise InputError("the complete scenario adds no pose noise (paper Sec. 3.2): drop it")
        return None
    if noise is None:
        return None
    if len(noise) != 2:
        raise InputError(f"the in-air noise scenario needs one noise draw per brick, got {noise!r}")
    return [check_noise(n) for n in noise]


def run_inair_trial(
    config: str,
    seed: int,
    scenario: str = "complete",
    noise=None,
    X_bar=None,
    X_WC: np.ndarray | None = None,
    p: InAirParams = IN_AIR,
    on_stage=None,
    gui: bool = False,
    seat_offset=None,
) -> InAirRecord:
    """One in-air trial of ``config`` (H, HI, S, SI: the same hand on both arms, with or without
    in-hand localization), seeded by ``seed`` (sensor noise; in ``complete`` also the placement).
    ``noise`` (noise scenario): two draws (x mm, y mm, theta deg), one per brick, added to the
    believed poses ``X_bar`` (the two blocks' means of repeated localizations, as the tabletop
    noise scenario's; the first is the hold arm's). ``on_stage(stage, world)`` is called after every
    stage ("scene", "grasp_hold", "grasp_press", "inhand_hold", "inhand_press", "carry",
    "contact", "insert", "release", "pull"). ``seat_offset`` (the capture region,
    ``experiments.inair``): (dx mm, dy mm, dyaw deg); an oracle then reads both bricks' true poses
    in their hands (the lower one where it is held, the upper one at the approach: a perfect
    Algorithm 2 in place of the configuration's) and the seat is moved by the offset, in the
    intended upper brick's frame (x along its length): the press's own tolerance."""
    hand, iol = check_config(config)
    if seat_offset is not None and len(seat_offset) != 3:
        raise InputError(f"seat_offset is (dx mm, dy mm, dyaw deg), got {seat_offset!r}")
    check_scenario(scenario)
    noise = _check_noise_pair(scenario, noise)
    if scenario == "noise" and X_bar is None:
        raise ValueError("the noise scenario needs the blocks' believed poses X_bar (hold, press)")
    if p.hold_arm not in SIDES:
        raise ValueError(f"InAirParams.hold_arm must be one of {', '.join(SIDES)}")
    press_arm = next(s for s in SIDES if s != p.hold_arm)
    X_WC = load_calibration() if X_WC is None else np.asarray(X_WC, dtype=float)
    rng = np.random.default_rng(seed)
    record = InAirRecord(config, int(seed), scenario, noise)
    clock = time.perf_counter()
    t0 = clock

    def lap(stage, world):
        nonlocal clock
        record.timings_ms[stage] = round((time.perf_counter() - clock) * 1e3, 1)
        if on_stage is not None:
            on_stage(stage, world)
        clock = time.perf_counter()

    kwargs = dict(
        model=process_model(),
        client=None if gui else process_client(),
        arms=side_arms(),
        move_seed=int(seed),
        gui=gui,
    )
    if scenario == "noise":
        world = AssemblyWorld(hand, seed=seed, poses=noise_scene_poses(ASSEMBLY), **kwargs)
    else:
        world = AssemblyWorld(hand, seed=seed, n_blocks=2, **kwargs)
    with world:
        share_model(world)
        lap("scene", world)
        try:
            trial = (scenario, noise, X_bar, iol, press_arm, seat_offset)
            _run(world, record, rng, X_WC, trial, p, lap)
        except _Stop as stop:
            record.outcome, record.reason = stop.outcome, stop.reason
        except ArmCollision as e:
            record.outcome, record.reason = "arm_collision", str(e)
        record.final_X_WO = [np.round(world.X_WO(b), 9).tolist() for b in world.blocks]
    record.timings_ms["total"] = round((time.perf_counter() - t0) * 1e3, 1)
    return record


def _beliefs(world, rng, X_WC, scenario, noise, X_bar, hold_arm):
    """(hold arm's, press arm's) believed brick poses: Algorithm 1's two detections, the one
    nearer the hold arm's side first, or the noise scenario's X_bar perturbed."""
    if scenario == "noise":
        return [planar_noise(n).apply(X) if n else X for X, n in zip(X_bar, noise or [None] * 2)]
    dets = localize_table(world, rng, X_WC)
    if len(dets) < 2:
        raise _Stop("failure", f"pre-grasp localization found {len(dets)} of 2 blocks")
    two = sorted(dets, key=lambda d: -d.likelihood)[:2]
    side = 1.0 if hold_arm == "left" else -1.0
    two.sort(key=lambda d: -side * d.X[1, 3])
    return [d.X for d in two]


def _run(world, record, rng, X_WC, trial, p, lap):
    scenario, noise, X_bar, iol, press_arm, seat_offset = trial
    arms = {"hold": p.hold_arm, "press": press_arm}
    beliefs = dict(
        zip(("hold", "press"), _beliefs(world, rng, X_WC, scenario, noise, X_bar, p.hold_arm))
    )
    blocks = {role: nearest_block(world, X) for role, X in beliefs.items()}
    if blocks["hold"] is blocks["press"]:
        raise _Stop("failure", "both beliefs are of one brick")
    grasps = {}
    for role in ("hold", "press"):
        with world.using(arms[role]) as arm:
            candidates = end_grasps(world.model, world.hand_kind, p, arm.hand.params)
            g = execute_grasp(world, blocks[role], beliefs[role], candidates)
            record.grasp_outcomes[role] = g.outcome
            record.inhand_error_before[role] = error_dict(g.inhand_error)
            if g.outcome == "unreachable":
                raise _Stop("unreachable", f"the {arms[role]} arm cannot reach its grasp")
            if not g.grasped:
                raise _Stop("grasp_failed", f"the {arms[role]} hand's grasp: {g.outcome}")
            grasps[role] = g
            # Out of the other arm's way (and the sensor's view) until its turn comes.
            _move_q(world, arm, arm.home)
        lap(f"grasp_{role}", world)
    record.stages.append("grasped")
    for role in ("hold", "press"):
        if world.client.getContactPoints(bodyA=blocks[role].body, bodyB=world.table):
            raise _Stop("dropped", f"the {role} brick touches the table after the lift")
    record.stages.append("lifted")
    X_EO = {role: grasps[role].X_EO_planned for role in grasps}
    towards = np.subtract(
        world.arms[press_arm].params.mount_xyz, world.arms[p.hold_arm].params.mount_xyz
    )
    out = np.r_[towards[:2] / np.linalg.norm(towards[:2]), 0.0]
    sigma = belief_sigma(scenario, noise and noise[0])
    record.inhand_error_after = {}

    def look(role: str, X_WE: np.ndarray) -> None:
        """With ``role``'s hand at rest at X_WE, wait until its end-held brick rests too and, with
        in-hand localization (Algorithm 2 with the hand's mask), localize it there; in the capture
        region an oracle reads it instead."""
        _settle(world, blocks[role], p)
        if seat_offset is not None:
            oracle(role)
            return
        if not iol:
            return
        ih = localize_grasped(
            world,
            blocks[role],
            X_EO[role],
            X_WC=X_WC,
            X_WE=X_WE,
            params=in_hand_params(world.hand_kind, sigma),
            belief_sigma_t_mm=sigma,
        )
        record.inhand_error_before[role] = error_dict(ih.error_before)
        record.inhand_error_after[role] = error_dict(ih.error_after)
        if ih.ok:
            X_EO[role] = ih.X_EO_est

    def oracle(role: str) -> None:
        """The capture region's perfect in-hand localization: ``role``'s brick's true pose in its
        hand as the robot's encoders place the hand."""
        X_WE = world.arms[arms[role]].end_effector_pose()
        X_EO[role] = invert(X_WE) @ world.X_WO(blocks[role])

    # The hold arm's brick first, where it is then held still, on the optical axis (the press arm
    # waits at home, out of the view).
    with world.using(p.hold_arm) as arm:
        X_WE_hold = _reachable_hold_pose(world, arms, X_EO, X_WC, out, p)
        _move_to(world, arm, X_WE_hold, free_space=True)
        look("hold", X_WE_hold)
    lap("inhand_hold", world)
    if bottom_height(world, blocks["hold"]) < 0.01:
        raise _Stop("dropped", "the hold brick fell out of its hand")
    # The press: the upper brick's seat from both beliefs.
    X_W_lower = world.arms[p.hold_arm].end_effector_pose() @ X_EO["hold"]
    seen = {}

    sym = world.model.symmetries
    plan = {}

    def plan_seat() -> np.ndarray:
        """X_WE of the seat from the current beliefs (and the capture region's offset)."""
        plan["X_01"] = stacked_offset(X_EO["hold"], X_EO["press"], p)
        X_WE = seat_pose(X_W_lower, X_EO["hold"], X_EO["press"], p)
        if seat_offset is None:
            return X_WE
        dx, dy, dyaw = seat_offset
        shift = se3(rot_z(np.radians(dyaw)), (dx * 1e-3, dy * 1e-3, 0.0))
        return X_W_lower @ plan["X_01"] @ shift @ invert(X_EO["press"])

    def as_believed(X_lower_true: np.ndarray) -> np.ndarray:
        """The lower brick's true pose in the symmetric variant nearest the belief's frame."""
        return min(
            (X_lower_true @ S for S in sym),
            key=lambda X: np.linalg.norm(X[:3, :3] - X_W_lower[:3, :3]),
        )

    def intended(X_lower_true: np.ndarray) -> np.ndarray:
        """Where the upper brick should be on the lower brick's true pose: the plan's offset X_01
        (in the believed lower frame) from the true pose's variant nearest the belief."""
        return as_believed(X_lower_true) @ plan["X_01"]

    def measure(X_WE_seat: np.ndarray) -> None:
        """The relative pose errors with the press hand at rest at its approach: the upper
        brick's true pose carried by the hand's remaining planned move (to X_WE_seat) against the
        intended place on the lower brick's true pose, and the robot's belief of the relative pose
        against the truth."""
        X_WE = world.arm.end_effector_pose()
        lower, upper = world.X_WO(blocks["hold"]), world.X_WO(blocks["press"])
        record.relative_error = pose_offset(intended(lower), X_WE_seat @ invert(X_WE) @ upper, sym)
        record.belief_error = pose_offset(
            invert(X_W_lower) @ X_WE @ X_EO["press"], invert(as_believed(lower)) @ upper, sym
        )

    def watch(stage, w):
        if stage in ("carry", "insert"):
            lap(stage, w)

    def on_check():
        if "touch" not in seen and _touching(world, blocks["hold"], blocks["press"]):
            seen["touch"] = True

    # Then the press arm comes to its approach to the seat planned on that estimate, and its brick
    # is localized there: only the short press separates that posture from the seat's, so the
    # arm's posture-dependent error nearly cancels between them.
    with world.using(press_arm) as arm:
        X_WE_approach = _approach(world, arm, plan_seat(), out, p)
        look("press", X_WE_approach)
        lap("inhand_press", world)
        if bottom_height(world, blocks["press"]) < 0.01:
            raise _Stop("dropped", "the press brick fell out of its hand")
        X_WE_seat = plan_seat()
        measure(X_WE_seat)
        reachable, _ = press(world, X_WE_seat, ASSEMBLY, watch, on_check)
        if not reachable:
            raise _Stop("unreachable", "the press arm cannot reach the seat")
    if "touch" in seen or _touching(world, blocks["hold"], blocks["press"]):
        record.stages.append("in_contact")
    clutched = _clutched(world, blocks["hold"], blocks["press"])
    # Release: the hold hand opens and rises clear; then the press arm lifts the pair.
    with world.using(p.hold_arm) as arm:
        arm.hand.open()
        world.wait(ASSEMBLY.press_time + 0.5)
        _move_to(world, arm, se3(None, (0.0, 0.0, p.withdraw_height)) @ arm.end_effector_pose())
    lap("release", world)
    with world.using(press_arm):
        if not lift_clear(world, X_WE_seat):
            raise _Stop("unreachable", "the press arm cannot lift the pair")
    lap("pull", world)
    lower, upper = world.X_WO(blocks["hold"]), world.X_WO(blocks["press"])
    off = invert(intended(lower)) @ upper  # from the intended place, in the upper brick's frame
    offset = float(np.hypot(*off[:2, 3])) * 1e3
    still = _clutched(world, blocks["hold"], blocks["press"])
    if not clutched and not still:
        if "in_contact" in record.stages:
            raise _Stop("jam", "the press ended in contact without the clutch engaged")
        raise _Stop("missed", "the bricks never touched")
    record.stack_offset_mm = round(offset, 2)
    studs = studs_off(offset)
    if studs:
        record.stages.append("clutched_off")
        raise _Stop(f"off_by_{studs}", f"clutched {studs} stud pitch(es) from the intended place")
    record.stages.append("clutched")
    if not still or bottom_height(world, blocks["hold"]) < 0.01:
        raise _Stop("released", "the pull parted the bricks")
    record.stages.append("held")
    record.outcome = "held"


def _approach(world, arm, X_WE_seat: np.ndarray, out: np.ndarray, p: InAirParams = IN_AIR):
    """Bring the press hand ``p.approach_out`` out from the seat X_WE_seat on the press arm's own
    side (``out``, W, horizontal) and ``p.approach_rise`` above it (else straight above, by both):
    a straight line of the hand where the arm has one, so that the elbow does not sweep past the
    hold arm, else a joint move. Returns the approach pose X_WE; ``_Stop`` when the arm reaches
    neither approach."""
    rise = np.array([0.0, 0.0, p.approach_rise])
    for offset in (p.approach_out * out + rise, rise + [0.0, 0.0, p.approach_out]):
        X_WE = se3(None, offset) @ X_WE_seat
        line = arm.plan_line(X_WE, arm.measured_q(), step=0.02)
        if line is not None:
            world.follow(line, arm.path_times(line, ASSEMBLY.carry_speed))
            return X_WE
        if arm.ik(X_WE) is not None:
            _move_to(world, arm, X_WE, free_space=True)
            return X_WE
    raise _Stop("unreachable", "the press arm reaches no approach to the seat")


def _settle(world, block, p: InAirParams = IN_AIR) -> None:
    """Hold still until the end-held ``block`` stops swinging in its hand (at most
    ``p.settle_time``): the frame, or the press, that follows sees it at rest."""
    world.wait_until_still(p.settle_time, bodies=[block.body])


def _touching(world, a, b) -> bool:
    return bool(world.client.getContactPoints(bodyA=a.body, bodyB=b.body))


def _clutched(world, lower, upper) -> bool:
    return any(c.engaged and {c.lower, c.upper} == {lower.body, upper.body} for c in world.clutches)


def _move_to(world, arm, X_WE: np.ndarray, free_space: bool = False) -> None:
    """A straight-line move of ``arm``'s hand to X_WE at the carry speed, or (``free_space``) a
    joint-space move to the posture IK finds for it; ``_Stop`` if out of reach."""
    if free_space:
        q = arm.ik(X_WE)
        if q is None:
            raise _Stop("unreachable", f"the {_name(world, arm)} arm cannot reach {X_WE[:3, 3]}")
        _move_q(world, arm, q)
        return
    line = arm.plan_line(X_WE, arm.measured_q(), step=0.02)
    if line is None:
        raise _Stop("unreachable", f"no straight path of the {_name(world, arm)} arm's hand")
    world.follow(line, arm.path_times(line, ASSEMBLY.carry_speed))


def _move_q(world, arm, q) -> None:
    """A joint-space move of ``arm`` to the measured posture q, at the carry speed."""
    q0 = arm.measured_q()
    path = [q0 + s * (np.asarray(q) - q0) for s in np.linspace(0.0, 1.0, 21)]
    world.follow(path, arm.path_times(path, ASSEMBLY.carry_speed))


def _name(world, arm) -> str:
    return next(n for n, a in world.arms.items() if a is arm)
