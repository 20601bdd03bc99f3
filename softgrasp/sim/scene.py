"""The simulated tabletop: a pybullet world with a table, toy bricks and the RGB-D sensor.

Every scene is built from scratch (``resetSimulation`` and reload) so that the same seed
gives the same world bit for bit. Poses are world-frame 4x4 matrices, metres.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from ..camera import RgbdCamera
from ..errors import InputError
from ..geometry import rectangle_gap, rot_z, se3
from ..io import Frame
from ..models import Model, load_model
from ..native import quiet_native_output
from ..params import (
    BLOCK_COLOURS,
    BRICK,
    LIGHT,
    PHYSICS,
    SOFT_HAND,
    TABLE,
    LightParams,
    TableParams,
)
from .bodies import (
    X_link_com,
    create_brick,
    create_floor,
    create_table,
    floor_plane,
    get_base_pose,
    table_plane,
)

#: Smallest gap between two placed bricks' bounding circles, and between a brick and the open hand
#: at another brick's grasp pose (``keep_clear``), metres.
PLACEMENT_MARGIN = 0.01


def grasp_keep_clear() -> tuple[float, float]:
    """m, half extents in a brick's frame O (along its x, along its y) of the open soft hand at the
    brick's top grasp (E's x along O's y; ``trial.grasp.grasp_poses``): the fingers reach 81 mm
    from the hand's axis across the brick. The jaws' footprint lies inside it
    (``tests/test_scene.py``), so one rule serves both hands and all four configurations share
    their scenes."""
    along_x_E, along_y_E = SOFT_HAND.open_footprint
    return along_y_E, along_x_E


def connect(gui: bool = False):
    """A new pybullet client (DIRECT, or a GUI window)."""
    with quiet_native_output():  # imported here: pybullet prints its build banner on first import
        import pybullet as pb
        from pybullet_utils.bullet_client import BulletClient

        return BulletClient(connection_mode=pb.GUI if gui else pb.DIRECT)


#: This process's shared DIRECT client, by process id (a forked child makes its own).
_PROCESS_CLIENT: dict[int, object] = {}


def process_client():
    """This process's one DIRECT pybullet client, connected on first use. Worlds built on it reset
    it (``resetSimulation``) and leave it connected when closed, so a process that runs many
    trials connects once."""
    pid = os.getpid()
    client = _PROCESS_CLIENT.get(pid)
    if client is None or not client.isConnected():
        client = connect()
        _PROCESS_CLIENT.clear()
        _PROCESS_CLIENT[pid] = client
    return client


def random_block_poses(
    rng: np.random.Generator,
    n: int,
    model: Model,
    table: TableParams = TABLE,
    max_tries: int = 2000,
    keep_clear: tuple[float, float] | None = None,
) -> list[np.ndarray]:
    """n upright, non-overlapping brick poses X_WO uniformly in the table's workspace.

    Bounding circles stay ``PLACEMENT_MARGIN`` apart. ``keep_clear`` (half extents along O's x
    and y, m; e.g. ``grasp_keep_clear()``) is a rectangle about every brick that no other brick
    may come within ``PLACEMENT_MARGIN`` of: the open hand grasping any one brick does not land on
    another. A draw that breaks it is redrawn (a scene none of whose draws breaks it is the same
    with the rule or without)."""
    x0, x1, y0, y1 = table.workspace
    radius = float(np.hypot(*model.extent[:2]) / 2)
    min_dist = 2 * radius + PLACEMENT_MARGIN
    half = model.extent[:2] / 2
    z = table.top_height + BRICK.height / 2
    centres: list[np.ndarray] = []
    yaws: list[float] = []
    for _ in range(max_tries):
        if len(centres) == n:
            break
        c = np.array([rng.uniform(x0 + radius, x1 - radius), rng.uniform(y0 + radius, y1 - radius)])
        if not all(np.linalg.norm(c - o) >= min_dist for o in centres):
            continue
        yaw = rng.uniform(0, 2 * np.pi)
        if keep_clear is None or all(
            min(
                rectangle_gap(c, yaw, keep_clear, o, o_yaw, half),
                rectangle_gap(o, o_yaw, keep_clear, c, yaw, half),
            )
            >= PLACEMENT_MARGIN
            for o, o_yaw in zip(centres, yaws)
        ):
            centres.append(c)
            yaws.append(yaw)
    if len(centres) < n:
        area = (x1 - x0) * (y1 - y0)
        rule = "" if keep_clear is None else ", each clear of the open hand at the others"
        raise InputError(
            f"{n} blocks cannot fit on the table's {x1 - x0:.2f} x {y1 - y0:.2f} m workspace{rule} "
            f"({area / (np.pi * (min_dist / 2) ** 2):.0f} at most in theory by their bounding "
            f"circles; only {len(centres)} were placed in {max_tries} draws)"
        )
    return [se3(rot_z(yaw), (c[0], c[1], z)) for c, yaw in zip(centres, yaws)]


@dataclass
class Block:
    """A brick in the scene: its model, pybullet body id and colour name."""

    model: Model
    body: int
    colour: str


#: pybullet's constraint solvers by name: CONSTRAINT_SOLVER_LCP_SI (Bullet's default, projected
#: Gauss-Seidel) and CONSTRAINT_SOLVER_LCP_DANTZIG (MLCP, Dantzig's pivoting method).
SOLVER_TYPES = {"pgs": 1, "dantzig": 3}


def set_physics(
    client, time_step: float, solver_iterations: int, solver: str = "pgs", global_cfm: float = 0.0
) -> None:
    """Set ``client``'s step (s), solver iterations, constraint solver (a ``SOLVER_TYPES`` name) and
    the solver's regularization ``global_cfm`` (Bullet's constraint force mixing, added to every
    row), with deterministic pair ordering. Every world sets them all, so a client reused across
    worlds never keeps another world's solver."""
    if solver not in SOLVER_TYPES:
        raise ValueError(
            f"constraint solver must be one of {', '.join(SOLVER_TYPES)}, got {solver!r}"
        )
    with quiet_native_output():  # a solver switch prints a banner
        client.setPhysicsEngineParameter(
            fixedTimeStep=time_step,
            numSolverIterations=solver_iterations,
            constraintSolverType=SOLVER_TYPES[solver],
            globalCFM=global_cfm,
            deterministicOverlappingPairs=1,
        )


class TabletopScene:
    """Table, bricks and the mounted sensor in a fresh pybullet world.

    ``poses`` (a list of X_WO) places bricks where given; otherwise ``n_blocks`` random
    poses are drawn from ``seed`` (``keep_clear``: see ``random_block_poses``). The world is
    settled before it is returned. ``model`` is a model name (see ``models.load_model``) or a
    ``Model``. A ``client`` passed in (e.g. ``process_client()``) is reset, and left connected by
    ``close``.
    """

    def __init__(
        self,
        seed: int = 0,
        n_blocks: int = 2,
        poses: list[np.ndarray] | None = None,
        model: str | Model = "duplo_2x4",
        gui: bool = False,
        camera: RgbdCamera | None = None,
        client=None,
        keep_clear: tuple[float, float] | None = None,
    ):
        if n_blocks < 0:
            raise InputError(f"the number of blocks must be non-negative, got {n_blocks}")
        self.seed = int(seed)
        self.gui = bool(gui)
        self.rng = np.random.default_rng(self.seed)
        self._owns_client = client is None
        self.client = connect(gui) if client is None else client
        self.camera = camera if camera is not None else RgbdCamera.mounted()
        self.model = model if isinstance(model, Model) else load_model(model)
        if poses is None:
            poses = random_block_poses(self.rng, n_blocks, self.model, keep_clear=keep_clear)
        self.reset(poses)

    def reset(self, poses: list[np.ndarray]) -> None:
        """Rebuild the world from nothing and place bricks at ``poses``."""
        c = self.client
        c.resetSimulation()
        self._X_com_link: dict[int, np.ndarray] = {}  # body -> its base frame in its COM frame
        c.setGravity(0, 0, -PHYSICS.gravity)
        set_physics(c, PHYSICS.time_step, PHYSICS.solver_iterations)
        # Floor and table are traced, not rasterized, except for the eyes of a GUI window.
        self.floor = create_floor(c, visual=self.gui)
        self.table = create_table(c, visual=self.gui)
        self.planes = [] if self.gui else [table_plane(self.table), floor_plane(self.floor)]
        colours = list(BLOCK_COLOURS)
        self.blocks = [
            Block(
                self.model,
                create_brick(c, self.model, X, BLOCK_COLOURS[colours[i % len(colours)]]),
                colours[i % len(colours)],
            )
            for i, X in enumerate(poses)
        ]
        self.settle()
        # A brick at rest sleeps: Bullet leaves it out of the solve (its ~25 contacts with the table
        # cost the soft hand's solver 0.2 ms a step) until a moving body touches a brick on the table
        # (that wakes every brick on it), and it falls asleep again after resting for 2 s.
        for b in self.blocks:
            c.changeDynamics(b.body, -1, activationState=c.ACTIVATION_STATE_ENABLE_SLEEPING)
            if self._speed(b.body) < PHYSICS.settle_speed:
                c.changeDynamics(b.body, -1, activationState=c.ACTIVATION_STATE_SLEEP)

    def settle(self) -> int:
        """Step until every brick is at rest (or the time limit); returns the steps taken."""
        for step in range(1, PHYSICS.settle_max_steps + 1):
            self.client.stepSimulation()
            if step >= 10 and all(self._speed(b.body) < PHYSICS.settle_speed for b in self.blocks):
                return step
        return PHYSICS.settle_max_steps

    def _speed(self, body: int) -> float:
        lin, ang = self.client.getBaseVelocity(body)
        return max(np.linalg.norm(lin), np.linalg.norm(ang))

    def X_WO(self, block: Block) -> np.ndarray:
        """The brick's true pose in the world."""
        X_com_link = self._X_com_link.get(block.body)
        if X_com_link is None:  # read once per world: it never changes (``get_base_pose``)
            X_com_link = np.linalg.inv(X_link_com(self.client, block.body))
            self._X_com_link[block.body] = X_com_link
        return get_base_pose(self.client, block.body, X_com_link)

    def truth(self) -> dict:
        """Ground truth in the ``truth.json`` layout."""
        return {
            "seed": self.seed,
            "objects": [
                {
                    "model": b.model.name,
                    "X_WO": self.X_WO(b).tolist(),
                    "colour": b.colour,
                    "body": b.body,
                }
                for b in self.blocks
            ],
        }

    def render(
        self,
        noise: str = "kinect",
        rng: np.random.Generator | None = None,
        light: LightParams = LIGHT,
        segmentation: bool = True,
    ) -> Frame:
        """An RGB-D frame from the mounted sensor; noise drawn from ``rng`` (the scene's by default).
        ``segmentation=False`` leaves the renderer's truth out (``seg_body``, ``seg_link`` None):
        the same colour and depth, for a frame only perception reads."""
        return self.camera.render(
            self.client,
            noise=noise,
            rng=rng if rng is not None else self.rng,
            light=light,
            segmentation=segmentation,
            planes=self.planes,
        )

    def close(self) -> None:
        """Disconnect the client this world connected (a client passed in stays connected)."""
        if self._owns_client:
            self.client.disconnect()

    def __enter__(self) -> TabletopScene:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def render_seeded_frames(
    seeds, n_blocks: int = 2, noise: str = "kinect", model: str = "duplo_2x4"
) -> list[tuple[Frame, list[np.ndarray]]]:
    """One frame per seed: the seeded scene of ``n_blocks`` random bricks rendered once by the mounted
    sensor (noise from a generator seeded like the scene), and the bricks' true poses X_WO (world, metres).
    The frames' segmentation is dropped (perception never reads it); ``X_WC`` is the simulator's."""
    out = []
    for seed in seeds:
        with TabletopScene(seed=int(seed), n_blocks=n_blocks, model=model) as scene:
            frame = scene.render(
                noise=noise, rng=np.random.default_rng(int(seed)), segmentation=False
            )
            out.append((frame, [scene.X_WO(b) for b in scene.blocks]))
    return out
