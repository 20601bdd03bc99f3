"""Rigid bodies of the tabletop world built in a pybullet client: floor, table, bricks.

Positions are world-frame metres; orientations enter pybullet as xyzw quaternions.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from scipy.spatial.transform import Rotation

from ..camera import PlaneSurface
from ..models import Model
from ..params import BRICK, TABLE, BrickDims, TableParams

#: Colour of the floor (grey vinyl).
FLOOR_RGBA = (0.45, 0.45, 0.47, 1.0)


def pose_to_pybullet(X: np.ndarray) -> tuple[list[float], list[float]]:
    """(position, xyzw quaternion) of a 4x4 pose."""
    return X[:3, 3].tolist(), Rotation.from_matrix(X[:3, :3]).as_quat().tolist()


def pose_from_pybullet(position, quaternion) -> np.ndarray:
    """4x4 pose from pybullet's (position, xyzw quaternion). The rotation is scipy's
    ``Rotation.from_quat(quaternion).as_matrix()``, operation for operation in plain floats (the
    same bits; ``tests/test_bodies.py``) at a tenth of its cost: scoring, the clutch and the
    guards read poses between steps."""
    x, y, z, w = quaternion
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if norm == 0.0:
        raise ValueError(f"a quaternion of non-zero norm is needed, got {quaternion}")
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    x2, y2, z2, w2 = x * x, y * y, z * z, w * w
    xy, zw, xz, yw, yz, xw = x * y, z * w, x * z, y * w, y * z, x * w
    px, py, pz = position
    return np.array(
        [
            [x2 - y2 - z2 + w2, 2 * (xy - zw), 2 * (xz + yw), px],
            [2 * (xy + zw), -x2 + y2 - z2 + w2, 2 * (yz - xw), py],
            [2 * (xz - yw), 2 * (yz + xw), -x2 - y2 + z2 + w2, pz],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def link_pose(client, body: int, link: int) -> np.ndarray:
    """X_WL of ``link`` of multibody ``body`` (world frame, m): Bullet's forward kinematics of the
    body's present joint state.

    After a step Bullet's cached link frames and velocities are not what its forward kinematics
    computes from the same state (frames up to 5 mm apart in a trial's fast moves), and this query
    rewrites them. The soft hand's ``contact.PatchTorsion`` reads the pads' spin from them before
    the next step, so a query between steps changed the simulation at rounding level, enough to
    turn a marginal grasp's outcome (the jaws' worlds, without it, were unaffected). ``RobotWorld``
    and the hand rig (``hand_rig.Rig``) therefore refresh them after every step
    (``link_frame_refresher``): PatchTorsion reads current spins, and a query finds the frames
    current and changes nothing."""
    s = client.getLinkState(body, link, computeForwardKinematics=True)
    return pose_from_pybullet(s[4], s[5])


def link_frame_refresher(client, body: int, link: int = 0):
    """A call without arguments that recomputes every cached link frame of multibody ``body``
    from its joint state (see ``link_pose``; any ``link`` of the body does): pybullet's own
    function bound once, for the per-step loops (a client attribute is a new callable each time
    it is read, and a Python wrapper's frame costs as much as the query's argument parsing)."""
    return functools.partial(client.getLinkState, body, link, computeForwardKinematics=True)


def X_link_com(client, body: int) -> np.ndarray:
    """A body's centre-of-mass frame in its base link frame (pybullet reports poses of the former)."""
    info = client.getDynamicsInfo(body, -1)
    return pose_from_pybullet(info[3], info[4])


def get_base_pose(client, body: int, X_com_link: np.ndarray | None = None) -> np.ndarray:
    """World pose of a body's base link frame (pybullet reports its centre-of-mass frame).
    ``X_com_link``: the inverse of ``X_link_com``, if the caller keeps it (it never changes)."""
    X_W_com = pose_from_pybullet(*client.getBasePositionAndOrientation(body))
    if X_com_link is None:
        X_com_link = np.linalg.inv(X_link_com(client, body))
    return X_W_com @ X_com_link


#: Bullet's broadphase filter bit of a robot's moving links (bits 1-32 are Bullet's own groups).
ROBOT_GROUP = 64


def exclude_self_pairs(client, body: int, group: int = ROBOT_GROUP) -> None:
    """Keep pairs of ``body``'s own moving links out of the broadphase. pybullet loads a URDF
    without self-collision, so the narrow phase rejects such a pair every step anyway; but their
    bounding boxes overlap (a finger's segments at each joint, fingers side by side), and each
    such pair costs a cache entry and a rejection per step. The links keep colliding with
    everything else, another robot's links too if it has another ``group`` bit; the base keeps
    its own filter."""
    for link in range(client.getNumJoints(body)):
        client.setCollisionFilterGroupMask(body, link, group, -1 & ~group)


def touches_besides(client, body: int, ignore: int) -> bool:
    """Whether ``body`` has a contact point (this step's, at any distance Bullet reports: a
    touch, not yet a force) with a body other than ``ignore``."""
    return any(pt[2] != ignore for pt in client.getContactPoints(bodyA=body))


def set_base_pose(client, body: int, X_WB: np.ndarray) -> None:
    """Teleport a body so that its base link frame is at X_WB (velocities untouched), awake: a
    sleeping brick (``TabletopScene``) would otherwise hang where it was put."""
    client.resetBasePositionAndOrientation(body, *pose_to_pybullet(X_WB @ X_link_com(client, body)))
    client.changeDynamics(body, -1, activationState=client.ACTIVATION_STATE_WAKE_UP)


def _quads_visual(client, quads, rgba) -> int:
    """A visual shape of upward-facing axis-aligned rectangles (x0, x1, y0, y1, z), world frame."""
    vertices, indices = [], []
    for x0, x1, y0, y1, z in quads:
        k = len(vertices)
        vertices += [[x0, y0, z], [x1, y0, z], [x1, y1, z], [x0, y1, z]]
        indices += [k, k + 1, k + 2, k, k + 2, k + 3]
    return client.createVisualShape(
        client.GEOM_MESH,
        vertices=vertices,
        indices=indices,
        normals=[[0, 0, 1]] * len(vertices),
        rgbaColor=list(rgba),
    )


def _no_visual(client) -> int:
    """A visual shape that draws nothing (a degenerate triangle): without one, pybullet's renderer
    would draw the body's collision shape."""
    return client.createVisualShape(client.GEOM_MESH, vertices=[[0, 0, 0]] * 3, indices=[0, 1, 2])


def _table_bounds(t: TableParams) -> tuple[float, float, float, float]:
    (cx, cy), (sx, sy) = t.centre_xy, t.size_xy
    return cx - sx / 2, cx + sx / 2, cy - sy / 2, cy + sy / 2


def create_floor(
    client, t: TableParams = TABLE, visual: bool = True, half_size: float = 3.0
) -> int:
    """A static floor plane at z = 0. Its visual (``visual=False``: none, for ``floor_plane``
    tracing) leaves out the table's footprint, which the camera cannot see."""
    col = client.createCollisionShape(client.GEOM_PLANE)
    vis = _no_visual(client)
    if visual:
        x0, x1, y0, y1 = _table_bounds(t)
        r = half_size
        quads = [
            (-r, x0, -r, r, 0.0),
            (x1, r, -r, r, 0.0),
            (x0, x1, -r, y0, 0.0),
            (x0, x1, y1, r, 0.0),
        ]
        vis = _quads_visual(client, quads, FLOOR_RGBA)
    return client.createMultiBody(0, col, vis, [0, 0, 0])


def create_table(client, t: TableParams = TABLE, visual: bool = True) -> int:
    """A static table top whose upper surface is at z = ``t.top_height``. Only that face is drawn
    (``visual=False``: nothing, for ``table_plane`` tracing)."""
    half = [t.size_xy[0] / 2, t.size_xy[1] / 2, t.thickness / 2]
    col = client.createCollisionShape(client.GEOM_BOX, halfExtents=half)
    vis = (
        _quads_visual(client, [(-half[0], half[0], -half[1], half[1], half[2])], t.rgba)
        if visual
        else _no_visual(client)
    )
    body = client.createMultiBody(
        0, col, vis, [t.centre_xy[0], t.centre_xy[1], t.top_height - t.thickness / 2]
    )
    client.changeDynamics(body, -1, lateralFriction=t.lateral_friction)
    return body


def table_plane(body: int, t: TableParams = TABLE) -> PlaneSurface:
    """The table top as a traced plane (for a table made with ``visual=False``)."""
    return PlaneSurface(t.top_height, t.rgba, body, _table_bounds(t))


def floor_plane(body: int) -> PlaneSurface:
    """The floor as a traced plane (for a floor made with ``visual=False``)."""
    return PlaneSurface(0.0, FLOOR_RGBA, body)


#: Per model (by identity, with the arrays it was built from): the arguments ``create_brick``
#: passes to pybullet, as lists. Converting the mesh costs ~30 ms a brick, and a worker process
#: builds every trial's bricks from its one model (``trial.world.process_model``).
_BRICK_SHAPES: dict[int, tuple] = {}


def _brick_shapes(client, model: Model) -> tuple[dict, dict]:
    """(collision shape arguments, visual mesh arguments) of a brick of ``model``, built once."""
    key = id(model)
    entry = _BRICK_SHAPES.get(key)
    if entry is not None and entry[0] is model and entry[1] is model.vertices:
        return entry[2], entry[3]
    types, radii, halves, lengths, centres = [], [], [], [], []
    for p in model.primitives:
        types.append(client.GEOM_BOX if p.kind == "box" else client.GEOM_CYLINDER)
        halves.append([s / 2 for s in p.size])
        radii.append(p.size[0])
        lengths.append(p.size[2])
        centres.append(list(p.centre))
    collision = dict(
        shapeTypes=types,
        radii=radii,
        halfExtents=halves,
        lengths=lengths,
        collisionFramePositions=centres,
    )
    # Unshared vertices with face normals: flat shading keeps the studs' edges visible.
    tri = model.vertices[model.triangles].reshape(-1, 3)
    n = np.cross(tri[1::3] - tri[0::3], tri[2::3] - tri[0::3])
    n = np.repeat(n / np.linalg.norm(n, axis=1, keepdims=True), 3, axis=0)
    visual = dict(vertices=tri.tolist(), normals=n.tolist(), indices=list(range(len(tri))))
    if len(_BRICK_SHAPES) >= 8:
        _BRICK_SHAPES.clear()
    _BRICK_SHAPES[key] = (model, model.vertices, collision, visual)
    return collision, visual


def create_brick(client, model: Model, X_WO: np.ndarray, rgba, d: BrickDims = BRICK) -> int:
    """A dynamic brick: compound collision of its primitives (studs and tubes included, so
    stacking is decided by contact), the CSG mesh as its visual shape."""
    if model.primitives is None:
        raise ValueError(
            f"model {model.name!r} has no physics primitives (only procedural models do)"
        )
    collision, visual = _brick_shapes(client, model)
    col = client.createCollisionShapeArray(**collision)
    vis = client.createVisualShape(client.GEOM_MESH, rgbaColor=list(rgba), **visual)
    pos, quat = pose_to_pybullet(X_WO)
    body = client.createMultiBody(
        d.mass, col, vis, pos, quat, baseInertialFramePosition=model.centre_of_mass().tolist()
    )
    client.changeDynamics(
        body, -1, lateralFriction=d.lateral_friction, spinningFriction=d.spinning_factor
    )
    return body
