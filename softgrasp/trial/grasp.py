"""Grasping a brick from the table: known grasp poses X_EO, the grasp sequence, its outcome.

The paper assumes the stable grasps X_EO of every object known a priori; here they are
top grasps: the hand's axis (E's z) down through the brick's centre, the closing direction
(E's x) across the brick's width, the fingertips a hand-dependent clearance above the table.
The sequence approach / descend / close / lift / hold runs in the physics simulation, which
alone decides the outcome; ``GraspResult`` records it and the in-hand pose error (what the
robot believes, FK of its measured joints times the planned X_EO, against simulator truth).
Poses are 4x4, world frame W unless named otherwise, metres and radians.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..geometry import PoseError, invert, pose_error, rot_z, se3, transform_points
from ..models import Model
from ..params import GRASP, TABLE, GraspParams
from ..sim.arm import forward_kinematics
from ..sim.hands import hand_parameters

#: Outcomes of a grasp.
#: "blocked": the guarded descent stopped before the grasp pose (a rigid jaw landed on the
#: brick), so the hand never closed, as a robot would abort.
GRASP_OUTCOMES = ("grasped", "dropped", "missed", "knocked_off", "unreachable", "blocked")


def grasp_poses(
    model: Model, hand: str, p: GraspParams = GRASP, hand_params=None
) -> list[np.ndarray]:
    """Stable top grasps X_EO of ``model`` for ``hand`` ("soft" | "hard"; ``hand_params`` its
    parameters, default the hand's), the two that differ by a half turn of the hand.

    Hard: the jaws' tips ``GraspParams.tip_clearance_hard`` above the table. Soft: E at
    ``SoftHandParams.grasp_height`` above the table, where the curling fingertips seat flat on
    the brick's faces and the palm post's foot meets the stud tops."""
    params = hand_parameters(hand, hand_params)
    R = np.array(
        [[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]]
    )  # O's y along E's x, O's z up
    z_bottom = float(model.vertices[:, 2].min())
    height = params.grasp_height if hand == "soft" else p.tip_clearance_hard
    X = se3(R, (0.0, 0.0, z_bottom + height))
    return [X, se3(rot_z(np.pi)) @ X]


@dataclass
class GraspPlan:
    """Joint paths (measured-space waypoints) of the approach and the unguarded descent, the grasp
    they realize and where the lift goes (its path is planned from wherever the guarded moves end;
    ``plan_grasp`` checked it is reachable from the grasp pose)."""

    X_EO: np.ndarray
    X_WE_grasp: np.ndarray
    approach: list[np.ndarray]
    descend: list[np.ndarray]
    lift_to: np.ndarray


def plan_grasp(
    arm, X_WO: np.ndarray, candidates: list[np.ndarray], p: GraspParams = GRASP
) -> GraspPlan | None:
    """The reachable grasp among ``candidates`` (X_EO) at belief X_WO whose pre-grasp posture is
    nearest the arm's ``ready`` posture; None if none is reachable.

    Approach: a joint-space move to the pre-grasp posture (IK from ``ready``), kept if the hand
    stays above it on the way, else a straight line. Descend (to ``guard_start`` above the grasp
    pose, where the guarded part begins) and lift: straight lines."""
    q0 = arm.measured_q()
    ready = np.array(arm.params.ready)
    up = se3(None, (0.0, 0.0, p.approach_height))
    lift = se3(None, (0.0, 0.0, p.lift_height))
    guard = se3(None, (0.0, 0.0, p.guard_start))
    best = None
    for X_EO in candidates:
        X_WE = X_WO @ invert(X_EO)
        X_pre = up @ X_WE
        q_pre = arm.ik(X_pre, ready)
        if q_pre is None:
            continue
        approach = [q0 + s * (q_pre - q0) for s in np.linspace(0.0, 1.0, 21)]
        lowest = min(forward_kinematics(q, arm.tool_length, arm.params)[2, 3] for q in approach)
        if lowest < X_pre[2, 3] - 1e-3:
            approach = arm.plan_line(X_pre, q0, step=0.03)
            if approach is None:
                continue
        descend = arm.plan_line(guard @ X_WE, approach[-1], step=0.01)
        if descend is None:
            continue
        lifting = arm.plan_line(lift @ X_WE, descend[-1], step=0.02)
        if lifting is None:
            continue
        cost = float(np.abs(q_pre - ready).sum())
        if best is None or cost < best[0]:
            best = (cost, GraspPlan(X_EO, X_WE, approach, descend, lift @ X_WE))
    return None if best is None else best[1]


@dataclass
class GraspResult:
    """What one grasp did. Errors are None when the arm never grasped (``unreachable``)."""

    outcome: str
    X_EO_planned: np.ndarray | None = None
    X_EO_true: np.ndarray | None = None  # block in the true hand frame after the hold
    X_WE_believed: np.ndarray | None = None  # FK of the measured joints after the hold
    X_WO_true: np.ndarray | None = None
    inhand_error: PoseError | None = None  # X_WE_believed @ X_EO_planned against X_WO_true
    grasp_shift: PoseError | None = None  # X_EO_true against X_EO_planned
    lift_height: float = 0.0  # m the block's bottom ended above the table
    max_penetration: float = 0.0  # m, deepest hand-block contact seen
    timings_ms: dict = field(default_factory=dict)

    @property
    def grasped(self) -> bool:
        return self.outcome == "grasped"


def bottom_height(world, block) -> float:
    """Height of the block's lowest vertex above the table top, metres."""
    pts = transform_points(world.X_WO(block), block.model.vertices)
    return float(pts[:, 2].min() - TABLE.top_height)


def on_table(X_WO: np.ndarray, margin: float = 0.0) -> bool:
    """True when the brick's origin is over the table top and not below it."""
    (cx, cy), (sx, sy) = TABLE.centre_xy, TABLE.size_xy
    x, y, z = X_WO[:3, 3]
    return (
        abs(x - cx) <= sx / 2 + margin
        and abs(y - cy) <= sy / 2 + margin
        and z > TABLE.top_height - 0.01
    )


def _penetration(world, block) -> float:
    """Deepest penetration (m, positive) between the hand's links and the block right now."""
    arm = world.arm
    fingers = set(arm.hand.finger_links)
    depth = 0.0
    # One query for the pair, not one per finger link: the same points, and the deepest of them
    # does not depend on their order.
    for pt in world.client.getContactPoints(bodyA=arm.body, bodyB=block.body):
        if pt[3] in fingers:
            depth = max(depth, -pt[8])
    return depth


def _wait_watching(world, block, seconds: float, every: int = 8) -> float:
    """Step ``seconds`` with the present commands; the deepest hand-block penetration seen (m)."""
    depth = 0.0
    for k in range(int(round(seconds / world.dt))):
        world.step()
        if k % every == 0:
            depth = max(depth, _penetration(world, block))
    return depth


def execute_grasp(
    world,
    block,
    X_WO_belief: np.ndarray,
    candidates: list[np.ndarray] | None = None,
    p: GraspParams = GRASP,
    on_stage=None,
) -> GraspResult:
    """Plan and run approach, descend, close, lift and hold on ``block``, aiming at X_WO_belief.

    ``on_stage(stage, world)``, if given, is called after each stage (e.g. to render a picture);
    its time is not counted in the stage timings."""
    timings: dict[str, float] = {}
    clock = time.perf_counter()

    def lap(stage: str) -> None:
        nonlocal clock
        now = time.perf_counter()
        timings[stage] = round((now - clock) * 1e3, 1)
        if on_stage is not None:
            on_stage(stage, world)
        clock = time.perf_counter()

    arm = world.arm
    if candidates is None:
        candidates = grasp_poses(block.model, arm.hand_kind, p, arm.hand.params)
    plan = plan_grasp(arm, X_WO_belief, candidates, p)
    lap("plan")
    if plan is None:
        return GraspResult("unreachable", timings_ms=timings)
    world.follow(plan.approach, arm.path_times(plan.approach, None, free_space=True))
    lap("approach")
    depth = 0.0
    world.follow(plan.descend, arm.path_times(plan.descend, p.move_speed))
    # The last ``guard_start`` is a guarded move: it stops where the wrist feels the hand press.
    # Soft: aim ``post_overshoot`` below the grasp pose, so that the post's foot meets the studs.
    soft = arm.hand_kind == "soft"
    X_seat = plan.X_WE_grasp @ se3(None, (0.0, 0.0, p.post_overshoot if soft else 0.0))
    reached = world.guarded_line(X_seat, p.guard_speed)
    depth = max(depth, _penetration(world, block))
    lap("descend")
    if reached is None:
        return GraspResult("unreachable", plan.X_EO, timings_ms=timings, max_penetration=depth)
    if not reached and not soft:
        # A jaw landed on the brick: a robot's guarded move aborts the grasp there.
        return GraspResult("blocked", plan.X_EO, timings_ms=timings, max_penetration=depth)
    if soft:
        # Off the studs while the fingers close, so that they can slide an off-centre brick to the
        # hand's axis; then the post is seated on the studs again, guarded: the third contact.
        X_stop = arm.end_effector_pose()
        world.guarded_line(se3(None, (0.0, 0.0, p.post_retract)) @ X_stop, p.guard_speed, None)
    arm.hand.close()
    depth = max(depth, _wait_watching(world, block, p.close_time))
    if soft:
        world.guarded_line(X_seat, p.reseat_speed)
    lap("close")
    # The guarded moves ended where contact stopped them: the lift starts from there.
    lift = arm.plan_line(plan.lift_to, arm.measured_q(), step=0.02)
    if lift is None:
        return GraspResult("unreachable", plan.X_EO, timings_ms=timings, max_penetration=depth)
    world.follow(lift, arm.path_times(lift, p.move_speed))
    depth = max(depth, _penetration(world, block))
    lap("lift")
    lifted = bottom_height(world, block) > 0.01
    X_EO_start = invert(arm.true_tool_pose()) @ world.X_WO(block)
    # The hold ends once the block rests in the still hand (a slipping one keeps moving and is held
    # to the end), at most ``hold_time``.
    deepest = [depth]
    world.wait_until_still(
        p.hold_time,
        bodies=[block.body],
        every=8,
        watch=lambda: deepest.append(_penetration(world, block)),
    )
    depth = max(deepest)
    lap("hold")

    X_WO = world.X_WO(block)
    X_WE_true = arm.true_tool_pose()
    X_EO_true = invert(X_WE_true) @ X_WO
    X_WE_believed = arm.end_effector_pose()
    height = bottom_height(world, block)
    follows = np.linalg.norm(X_EO_true[:3, 3] - X_EO_start[:3, 3]) < p.follow_tolerance
    if height >= p.success_height and follows:
        outcome = "grasped"
    elif not on_table(X_WO):
        outcome = "knocked_off"
    else:
        outcome = "dropped" if lifted else "missed"
    sym = block.model.symmetries
    return GraspResult(
        outcome,
        plan.X_EO,
        X_EO_true,
        X_WE_believed,
        X_WO,
        inhand_error=pose_error(X_WE_believed @ plan.X_EO, X_WO, sym),
        grasp_shift=pose_error(plan.X_EO, X_EO_true, sym),
        lift_height=height,
        max_penetration=depth,
        timings_ms=timings,
    )
