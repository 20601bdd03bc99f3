"""Inserting the held brick on the other: the intended stacked pose X_bar_1^0, the carry above the
lower brick, the guarded descent (it stops at first contact force), the press and the final lift.

Poses are 4x4 world-frame (W) matrices unless named otherwise (X_EO: the brick in the tool frame E),
metres; the belief X_EO is the planned grasp (H, S) or the in-hand estimate (HI, SI).
"""

from __future__ import annotations

import time

import numpy as np

from ..geometry import invert, se3
from ..params import ASSEMBLY, BRICK, GRASP, AssemblyParams
from ..sim.robot_world import observer


def stacked_pose(X_W0: np.ndarray, X_WO_now: np.ndarray, model) -> np.ndarray:
    """X_W1 = X_W0 @ X_bar_1^0: the upper brick directly on top of the lower one (studs in the
    cavity), of the model's symmetric variants the one nearest the brick's current orientation."""
    top = se3(None, (0.0, 0.0, BRICK.height))
    candidates = [X_W0 @ top @ S for S in model.symmetries]
    return min(candidates, key=lambda X: np.linalg.norm(X[:3, :3] - X_WO_now[:3, :3]))


def insertion_pose(world, X_EO: np.ndarray, X_W0: np.ndarray) -> np.ndarray:
    """X_WE that seats the held brick (believed in-hand pose X_EO) on the lower brick believed at X_W0."""
    X_WO_now = world.arm.end_effector_pose() @ X_EO
    return stacked_pose(X_W0, X_WO_now, world.model) @ invert(X_EO)


#: Where in-hand localization may look (``AssemblyParams.inspect_at``).
INSPECT_AT = ("sensor", "above")


def inspection_pose(world, X_EO: np.ndarray, X_W0: np.ndarray, p: AssemblyParams = ASSEMBLY):
    """Where the hand is held for in-hand localization (``p.inspect_at``): None for "sensor" (the
    present pose before the sensor, ``trial.inhand.present_pose``), or for "above" the insertion
    posture raised by the carry clearance plus ``p.inspect_height``, so that only a straight
    descent follows the measurement."""
    if p.inspect_at not in INSPECT_AT:
        raise ValueError(
            f"AssemblyParams.inspect_at must be one of {', '.join(INSPECT_AT)}, got {p.inspect_at!r}"
        )
    if p.inspect_at == "sensor":
        return None
    raise_by = se3(None, (0.0, 0.0, p.insert_clearance + p.inspect_height))
    return raise_by @ insertion_pose(world, X_EO, X_W0)


def insert(
    world,
    X_EO: np.ndarray,
    X_W0: np.ndarray,
    p: AssemblyParams = ASSEMBLY,
    on_stage=None,
    on_check=None,
) -> tuple[bool, dict]:
    """Carry the grasped brick (believed in-hand pose X_EO) above the lower brick's believed pose
    X_W0, insert it, press, lift and hold. Returns (reachable, stage timings in ms).
    ``on_stage(stage, world)``, if given, is called after "carry", where the guarded descent
    stops ("contact": the wrist force rose by the guard force, before the press), after "insert"
    and "lift" (untimed). ``on_check()``, if given, observes the descent from above the brick:
    it is called at every check of the guard (every few physics steps)."""
    X_WE = insertion_pose(world, X_EO, X_W0)
    reachable, timings = press(world, X_WE, p, on_stage, on_check)
    if not reachable:
        return False, timings
    clock = time.perf_counter()
    reachable = lift_clear(world, X_WE)
    timings["lift"] = round((time.perf_counter() - clock) * 1e3, 1)
    if reachable and on_stage is not None:
        on_stage("lift", world)
    return reachable, timings


def press(
    world,
    X_WE: np.ndarray,
    p: AssemblyParams = ASSEMBLY,
    on_stage=None,
    on_check=None,
) -> tuple[bool, dict]:
    """Carry the held brick to ``p.insert_clearance`` above the hand pose X_WE that seats it (as the
    robot believes: FK of its encoders), descend guarded, press ``p.press_depth`` past it and hold
    the press for ``p.press_time``. Returns (reachable, stage timings in ms: "carry", "insert");
    ``on_stage`` and ``on_check`` as for ``insert``."""
    arm, timings = world.arm, {}
    clock = time.perf_counter()

    def lap(stage):
        nonlocal clock
        timings[stage] = round((time.perf_counter() - clock) * 1e3, 1)
        if on_stage is not None:
            on_stage(stage, world)
        clock = time.perf_counter()

    above = se3(None, (0.0, 0.0, p.insert_clearance)) @ X_WE
    carry = arm.plan_line(above, arm.measured_q(), step=0.03)
    if carry is None:
        lap("carry")
        return False, timings
    world.follow(carry, arm.path_times(carry, p.carry_speed))
    lap("carry")
    # Down at the hand's near-block speed to ``GraspParams.guard_start`` above the seat (more than
    # the arm's millimetre-level error), then the guarded descent.
    near = arm.plan_line(se3(None, (0.0, 0.0, GRASP.guard_start)) @ X_WE, carry[-1], step=0.01)
    if near is None:
        return False, timings
    world.follow(near, arm.path_times(near, GRASP.move_speed), stop=observer(on_check))
    pressed_to = se3(None, (0.0, 0.0, -p.press_depth)) @ X_WE
    if world.guarded_line(pressed_to, p.insert_speed, on_check=on_check) is None:
        return False, timings
    if on_stage is not None:
        on_stage("contact", world)  # the descent stopped: first contact (or the end of the line)
    world.wait(p.press_time)
    lap("insert")
    return True, timings


def lift_clear(world, X_WE: np.ndarray, p: AssemblyParams = ASSEMBLY) -> bool:
    """Lift the hand ``GraspParams.lift_height`` above the seat pose X_WE and hold until the bricks
    rest (at most ``p.hold_time``): the pull that tells a clutched pair from a loose one. False if
    the lift is out of reach."""
    arm = world.arm
    lift = arm.plan_line(
        se3(None, (0.0, 0.0, GRASP.lift_height)) @ X_WE, arm.measured_q(), step=0.02
    )
    if lift is None:
        return False
    world.follow(lift, arm.path_times(lift, GRASP.move_speed))
    # The last thing a trial simulates: once both bricks rest, their heights are final.
    world.wait_until_still(p.hold_time, bodies=[b.body for b in world.blocks])
    return True
