"""Baxter's two arms on one torso: each arm's parameters, from the torso's published mounts.

The single-arm scene's ``ArmParams`` (``params.ARM``) sits on the robot's centre line. The dual-arm
scene puts two of the same arms where Baxter's torso carries them (``params.inair.TorsoParams``), each
with its own fixed error and per-move error stream, and with a home and ready posture of its own,
found by inverse kinematics for the same task-space postures as the single arm's mirrored to its
side. Poses are world-frame (W) 4x4 matrices, metres; joint angles radians.
"""

from __future__ import annotations

from dataclasses import replace
from functools import lru_cache

import numpy as np

from ..geometry import se3
from ..params import ARM, ArmParams
from ..params.inair import SIDES, TORSO, TorsoParams
from .arm import forward_kinematics, inverse_kinematics

#: Task-space postures of the flange (tool length 0) of the left arm; the right arm's mirror them
#: in y. Home: beside and below the sensor, out of its view of the table, the flange pointing
#: down. Ready: above the middle of the arm's half of the workspace, pointing down, the IK's rest
#: posture for grasps.
HOME_FLANGE_XYZ = (0.35, 0.60, 1.05)
HOME_FLANGE_YAW = 0.785  # rad about W's z (the right arm's: minus)
READY_FLANGE_XYZ = (0.72, 0.10, 1.00)


def _down(xyz, yaw: float) -> np.ndarray:
    """X_WF of a flange at ``xyz`` pointing down (z along -z of W), turned ``yaw`` about W's z."""
    c, s = np.cos(yaw), np.sin(yaw)
    R = np.array([[c, s, 0.0], [s, -c, 0.0], [0.0, 0.0, -1.0]])
    return se3(R, xyz)


#: Joints whose sign a mirror image of a posture across the arm's vertical plane flips (the
#: twisting joints S0, E0, W0, W2; the bending joints keep theirs).
_MIRRORED = np.array([-1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0])


def _solve(X_WF: np.ndarray, seeds, p: ArmParams) -> np.ndarray:
    for seed in seeds:
        q = inverse_kinematics(X_WF, seed, 0.0, p, max_iter=500)
        if q is not None:
            return q
    raise ValueError(f"no posture of the arm at {np.round(p.mount_xyz, 3)} reaches {X_WF[:3, 3]}")


@lru_cache(maxsize=8)
def side_arm(side: str, torso: TorsoParams = TORSO, base: ArmParams = ARM) -> ArmParams:
    """The ``side`` ("left" | "right") arm of the torso: ``base``'s kinematics and error model at
    that arm's mount, with its own error seeds and its own home and ready postures."""
    k = SIDES.index(side) if side in SIDES else None
    if k is None:
        raise ValueError(f"an arm's side is one of {', '.join(SIDES)}, got {side!r}")
    xyz, yaw = torso.s0_pose(side)
    p = replace(
        base,
        mount_xyz=xyz,
        mount_yaw=yaw,
        joint_offset_seed=torso.joint_offset_seeds[k],
        move_error_stream=torso.move_error_streams[k],
    )
    sign = 1.0 if side == "left" else -1.0
    # Seeds: the single arm's ready posture turned at S0 to face this arm's side of the table, as
    # it is and mirrored (the right arm's mirror image of the left's).
    seed = np.array(base.ready, dtype=float)
    seed[0] -= yaw - base.mount_yaw
    seeds = [seed, _MIRRORED * np.array(base.ready) - np.r_[yaw - base.mount_yaw, np.zeros(6)]]
    hx, hy, hz = HOME_FLANGE_XYZ
    rx, ry, rz = READY_FLANGE_XYZ
    ready = _solve(_down((rx, sign * ry, rz), 0.0), seeds, p)
    home = _solve(_down((hx, sign * hy, hz), sign * HOME_FLANGE_YAW), [ready], p)
    return replace(p, home=tuple(float(v) for v in home), ready=tuple(float(v) for v in ready))


def side_arms(torso: TorsoParams = TORSO, base: ArmParams = ARM) -> dict[str, ArmParams]:
    """Both arms of the torso, left first."""
    return {side: side_arm(side, torso, base) for side in SIDES}


def flange_xyz(q, p: ArmParams) -> np.ndarray:
    """(3,) m: where the flange of arm ``p`` is at joint angles q (its model's forward kinematics)."""
    return forward_kinematics(q, 0.0, p)[:3, 3]
