"""Physical parameters of the simulated world, in one place, SI units, each with its source.

Frames: the world frame W has its origin on the floor below the robot's base, z up,
x pointing from the robot towards the table. Lengths are metres, angles radians
unless a name says otherwise (``_mm``, ``_deg``).

Everything that decides a physical outcome (sizes, masses, friction, sensor noise)
lives here so that a reader can audit it and an experiment can vary it; algorithm
settings (ICP thresholds, rotation steps) live with their algorithms.

Import every name from here (``from softgrasp.params import BRICK``); the modules hold them by
subsystem, for reading:

- ``brick``: the Duplo-compatible brick, the stud clutch, the table, the blocks' colours;
- ``sensor``: the RGB-D sensor and the light its image is rendered in;
- ``physics``: the physics engine's settings;
- ``arm``: the Baxter-like arm;
- ``soft_hand``: the soft hand;
- ``gripper``: the hard hand, Baxter's electric parallel gripper;
- ``grasp``: the grasp sequence and the belief noise the hands' grasp spreads are measured at;
- ``assembly``: the insertion and the paper's experiments' set-up;
- ``inair`` (imported from there, not from here): the dual-arm scene and the in-air assembly.
"""

from .arm import ARM, ArmParams
from .assembly import ASSEMBLY, AssemblyParams
from .brick import BLOCK_COLOURS, BRICK, CLUTCH, TABLE, BrickDims, ClutchParams, TableParams
from .grasp import GRASP, GRASP_SPREAD_LEVELS_MM, GraspParams
from .gripper import HARD_GRIPPER, HardGripperParams
from .physics import PHYSICS, PhysicsParams
from .sensor import LIGHT, SENSOR, LightParams, SensorParams
from .soft_hand import SOFT_HAND, SoftHandParams

__all__ = [
    "ARM",
    "ASSEMBLY",
    "BLOCK_COLOURS",
    "BRICK",
    "CLUTCH",
    "GRASP",
    "GRASP_SPREAD_LEVELS_MM",
    "HARD_GRIPPER",
    "LIGHT",
    "PHYSICS",
    "SENSOR",
    "SOFT_HAND",
    "TABLE",
    "ArmParams",
    "AssemblyParams",
    "BrickDims",
    "ClutchParams",
    "GraspParams",
    "HardGripperParams",
    "LightParams",
    "PhysicsParams",
    "SensorParams",
    "SoftHandParams",
    "TableParams",
]
