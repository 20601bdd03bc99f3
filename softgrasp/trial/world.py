"""The world of one assembly trial: the robot, the two bricks and the stud clutch between them.

``AssemblyWorld`` is a ``sim.robot_world.RobotWorld`` whose bricks clutch when seated (contact
alone engages it; nothing tells the clutch which brick goes on top). The noise scenario's fixed
placements live here too. Poses are 4x4 world-frame (W) matrices, metres.
"""

from __future__ import annotations

import functools

import numpy as np

from ..geometry import rot_z, se3
from ..models import load_model
from ..params import ASSEMBLY, BRICK, TABLE, AssemblyParams
from ..sim.clutch import Clutch
from ..sim.robot_world import RobotWorld


def noise_scene_poses(p: AssemblyParams = ASSEMBLY) -> list[np.ndarray]:
    """Placement poses X_WO of the noise scenario's two blocks (picked one first: larger y)."""
    z = TABLE.top_height + BRICK.height / 2
    poses = [se3(rot_z(np.radians(yaw)), (x, y, z)) for x, y, yaw in p.noise_scene]
    return sorted(poses, key=lambda X: -X[1, 3])


class AssemblyWorld(RobotWorld):
    """``RobotWorld`` whose bricks carry the stud clutch: one ``Clutch`` for every ordered pair of
    bricks, updated every ``clutch_every`` physics steps (no clutch is told which brick goes on top)."""

    def reset(self, poses) -> None:
        super().reset(poses)
        self._steps = 0
        self._base_pose = self.client.getBasePositionAndOrientation  # bound once: every 4 steps
        self.clutches = [
            Clutch(self.client, a.body, b.body)
            for a in self.blocks
            for b in self.blocks
            if a is not b
        ]

    def step(self, n: int = 1) -> None:
        every = ASSEMBLY.clutch_every
        while n > 0:
            k = min(n, every - self._steps % every)  # steps up to the next clutch update
            super().step(k)
            self._steps += k
            n -= k
            if self._steps % every == 0:
                self._update_clutches()

    def _update_clutches(self) -> None:
        """Update the clutches of bricks stacked near each other (a cheap test of their centres
        first: the clutch's own seating test is exact but costs a pose conversion per brick)."""
        base_pose = self._base_pose
        pos = {b.body: base_pose(b.body)[0] for b in self.blocks}
        for clutch in self.clutches:
            (ux, uy, uz), (lx, ly, lz) = pos[clutch.upper], pos[clutch.lower]
            dz = uz - lz  # plain floats: the same differences as on arrays, at a tenth the cost
            near = np.hypot(ux - lx, uy - ly) < BRICK.length and 0.0 < dz < 2 * BRICK.height
            if clutch.engaged or near:
                clutch.update()


@functools.cache
def process_model(name: str = "duplo_2x4"):
    """This process's one ``Model`` of a built-in name (perception caches its preparation per object)."""
    return load_model(name)


def share_model(world) -> None:
    """Give the world's bricks this process's one model object, so that perception's per-model cache
    (the outer-surface samples and lookup grid, about a second to build) serves every trial."""
    world.model = process_model(world.model.name)
    for b in world.blocks:
        b.model = world.model


def nearest_block(world, X_WO: np.ndarray):
    """The simulated brick nearest a believed pose (to score the trial, never to act)."""
    return min(world.blocks, key=lambda b: np.linalg.norm(world.X_WO(b)[:2, 3] - X_WO[:2, 3]))
