"""The stud clutch: two bricks that contact has seated stay together, up to a holding force.

Bullet's rigid contacts decide whether the upper brick's cavity goes over the lower brick's
studs (a misaligned brick rests on the studs). What rigid contact cannot model is the
interference fit that then holds real bricks; ``Clutch`` adds it as a fixed joint with a capped
force, created when the relative pose of the bricks shows them seated and removed when they
are pulled apart (parameters and sources in ``params.ClutchParams``). Nothing here reads what
a task intended: engagement is a function of the simulated poses alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..geometry import invert, rotation_angle
from ..params import BRICK, CLUTCH, BrickDims, ClutchParams
from .bodies import X_link_com, get_base_pose, pose_from_pybullet, pose_to_pybullet


@dataclass(frozen=True)
class Seating:
    """How the upper brick sits on the lower one: height above fully seated (m), relative tilt
    (rad), offset from the nearest stud-lattice position (m) and yaw from a half turn multiple (rad)."""

    height: float
    tilt: float
    lattice_offset: float
    yaw_offset: float

    def seated(self, p: ClutchParams = CLUTCH) -> bool:
        return (
            abs(self.height) <= p.seat_height_tol
            and self.tilt <= np.radians(p.seat_tilt_tol_deg)
            and self.lattice_offset <= p.lattice_tol
            and self.yaw_offset <= np.radians(p.yaw_tol_deg)
        )


def seating(X_W0: np.ndarray, X_W1: np.ndarray, d: BrickDims = BRICK) -> Seating:
    """Seating of brick 1 (upper) on brick 0 (lower), from their world poses (body-centre frames)."""
    X_01 = invert(X_W0) @ X_W1
    tilt = float(np.arccos(np.clip(X_01[2, 2], -1.0, 1.0)))
    yaw = float(np.arctan2(X_01[1, 0], X_01[0, 0]))
    yaw_offset = abs((yaw + np.pi / 2) % np.pi - np.pi / 2)
    xy = X_01[:2, 3]
    # Aligned bricks seat where the stud lattices coincide: offsets in whole pitches along x and y.
    lattice = np.abs((xy + d.pitch / 2) % d.pitch - d.pitch / 2)
    return Seating(float(X_01[2, 3] - d.height), tilt, float(np.linalg.norm(lattice)), yaw_offset)


def _turned_more_than(R1: np.ndarray, R2: np.ndarray, limit: float, margin: float = 1e-6) -> bool:
    """``rotation_angle(R1, R2) > limit`` for rotation matrices, the same answer at a tenth of the
    cost (an engaged clutch asks every few steps): the angle from the trace of R1^T R2 is within
    rounding (~1e-14 rad) of scipy's, so only an angle within ``margin`` of ``limit`` asks scipy."""
    c = 0.5 * (float((R1 * R2).sum()) - 1.0)  # cos(angle) = (trace(R1^T R2) - 1) / 2
    angle = math.acos(min(max(c, -1.0), 1.0))
    if abs(angle - limit) > margin:
        return angle > limit
    return rotation_angle(R1, R2) > limit


class Clutch:
    """Clutch between a lower and an upper brick body in a pybullet client; call ``update``
    after physics steps (every few steps is enough) to engage or release it."""

    def __init__(
        self, client, lower: int, upper: int, d: BrickDims = BRICK, p: ClutchParams = CLUTCH
    ):
        self.client, self.lower, self.upper, self.d, self.p = client, lower, upper, d, p
        self.constraint: int | None = None
        self._X_01_engaged: np.ndarray | None = None
        # Each brick's base frame in its centre-of-mass frame, read from the engine once (``update``
        # runs every few physics steps).
        self._X_com_link = {b: np.linalg.inv(X_link_com(client, b)) for b in (lower, upper)}

    def _pose(self, body: int) -> np.ndarray:
        return get_base_pose(self.client, body, self._X_com_link[body])

    @property
    def engaged(self) -> bool:
        return self.constraint is not None

    def seating(self) -> Seating:
        return seating(self._pose(self.lower), self._pose(self.upper), self.d)

    def update(self) -> bool:
        """Engage when seated, release when pulled apart; returns whether it is engaged."""
        c = self.client
        X_W0, X_W1 = self._pose(self.lower), self._pose(self.upper)
        if self.constraint is None:
            if seating(X_W0, X_W1, self.d).seated(self.p):
                self._engage()
        else:
            X_01 = invert(X_W0) @ X_W1
            moved = np.linalg.norm(X_01[:3, 3] - self._X_01_engaged[:3, 3])
            if moved > self.p.release_distance or _turned_more_than(
                X_01[:3, :3], self._X_01_engaged[:3, :3], 0.05
            ):
                c.removeConstraint(self.constraint)
                self.constraint = None
        return self.engaged

    def _engage(self) -> None:
        c = self.client
        # Constraint frames are relative to each body's centre-of-mass frame.
        X_Wc0 = pose_from_pybullet(*c.getBasePositionAndOrientation(self.lower))
        X_Wc1 = pose_from_pybullet(*c.getBasePositionAndOrientation(self.upper))
        pos, quat = pose_to_pybullet(invert(X_Wc0) @ X_Wc1)
        self.constraint = c.createConstraint(
            self.lower,
            -1,
            self.upper,
            -1,
            c.JOINT_FIXED,
            [0, 0, 0],
            parentFramePosition=pos,
            childFramePosition=[0, 0, 0],
            parentFrameOrientation=quat,
        )
        c.changeConstraint(self.constraint, maxForce=self.p.holding_force)
        self._X_01_engaged = invert(self._pose(self.lower)) @ self._pose(self.upper)
