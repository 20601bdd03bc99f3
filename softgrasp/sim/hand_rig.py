"""A floating hand and one brick on the table: the component-level rig that measures the hands.

The hand is loaded alone (its flange a free body) and moved along scripted paths by a fixed
constraint to the world, like an arm whose wrist follows its trajectory: no arm dynamics, no
kinematic error, so what moves the brick in the hand is the hand alone. Poses are world-frame
4x4 matrices, metres; E is the hand's tool frame.

The rig steps at the hand's own simulation settings (``time_step``, ``solver_iterations``,
``constraint_solver`` of its parameters) unless told otherwise, and books the CPU time
(``time.process_time``) and simulated time of every step under the current ``phase``
("free": moving without the brick in hand; "hold": closing, holding, carrying).
"""

from __future__ import annotations

import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from ..geometry import invert, rot_z, se3
from ..models import brick_model
from ..params import BRICK, TABLE
from .bodies import (
    create_brick,
    create_table,
    link_frame_refresher,
    link_pose,
    pose_from_pybullet,
    pose_to_pybullet,
)
from .hands import configure_physics, hand_class, urdf_frame_link
from .scene import connect, quiet_native_output

#: E pointing down (E's z = -world z), E's x along world x.
R_DOWN = np.diag([1.0, -1.0, -1.0])


@dataclass
class Rig:
    """A pybullet world with the table, a brick and a floating hand of ``kind``."""

    kind: str = "soft"
    dt: float | None = None  # s; None: the hand's ``time_step``
    solver_iterations: int | None = None  # None: the hand's
    hand_params: object = None
    gravity: bool = True
    brick: bool = True
    brick_xy_yaw: tuple[float, float, float] = (
        0.0,
        0.0,
        0.0,
    )  # offset from the hand's axis, m, rad
    client: object = field(init=False)
    steps: int = field(init=False, default=0)
    cpu: float = field(init=False, default=0.0)
    phase: str = field(init=False, default="free")
    #: phase -> [CPU s, steps]
    phases: dict = field(init=False, default_factory=dict)
    _quat_cache: tuple | None = field(init=False, default=None, repr=False)

    def __post_init__(self):
        from ..params import HARD_GRIPPER, SOFT_HAND

        c = self.client = connect()
        c.setGravity(0, 0, -9.81 if self.gravity else 0.0)
        cls = hand_class(self.kind)
        hp = self.hand_params or (SOFT_HAND if self.kind == "soft" else HARD_GRIPPER)
        self.dt = hp.time_step if self.dt is None else self.dt
        if self.solver_iterations is None:
            self.solver_iterations = hp.solver_iterations
        configure_physics(c, hp)
        c.setPhysicsEngineParameter(
            fixedTimeStep=self.dt, numSolverIterations=self.solver_iterations
        )
        self.table = create_table(c, visual=True)
        text = (
            '<?xml version="1.0"?><robot name="floating_hand">'
            + urdf_frame_link("flange", 0.5, 1e-3)
            + (
                cls.urdf("flange")
                if self.hand_params is None
                else cls.urdf("flange", self.hand_params)
            )
            + "</robot>"
        )
        path = Path(tempfile.gettempdir()) / f"softgrasp_rig_{self.kind}_{abs(hash(text))}.urdf"
        path.write_text(text)
        self.length = hp.length
        self.X_WE = se3(R_DOWN, (TABLE.centre_xy[0], TABLE.centre_xy[1], TABLE.top_height + 0.25))
        pos, quat = pose_to_pybullet(self.X_WF)
        with quiet_native_output():
            self.body = c.loadURDF(str(path), pos, quat, flags=c.URDF_USE_INERTIA_FROM_FILE)
        self.hand = (
            cls(c, self.body) if self.hand_params is None else cls(c, self.body, self.hand_params)
        )
        self.tool_link = [
            j
            for j in range(c.getNumJoints(self.body))
            if c.getJointInfo(self.body, j)[12].decode() == "tool"
        ][0]
        self.cid = c.createConstraint(
            self.body,
            -1,
            -1,
            -1,
            c.JOINT_FIXED,
            [0, 0, 0],
            [0, 0, 0],
            pos,
            childFrameOrientation=quat,
        )
        c.changeConstraint(self.cid, pos, quat, maxForce=2000)
        self.brick_id = None
        if self.brick:
            x, y, yaw = self.brick_xy_yaw
            # The brick's width (its y) along E's x, the closing direction.
            X_WO = se3(
                rot_z(np.pi / 2 + yaw),
                (
                    TABLE.centre_xy[0] + x,
                    TABLE.centre_xy[1] + y,
                    TABLE.top_height + BRICK.height / 2,
                ),
            )
            self.brick_id = create_brick(c, brick_model(), X_WO, (0.98, 0.78, 0.05, 1.0))

    @property
    def X_WF(self) -> np.ndarray:
        return self.X_WE @ se3(None, (0, 0, -self.length))

    def close(self):
        self.client.disconnect()

    def set_hand(self, X_WE: np.ndarray, teleport: bool = False) -> None:
        """Move the hand's constraint to put E at ``X_WE`` (``teleport``: put the hand there now)."""
        self.X_WE = X_WE
        X_WF = self.X_WF
        # A move keeps the orientation: convert it to a quaternion once, not every step.
        R = X_WF[:3, :3]
        if self._quat_cache is not None and np.array_equal(R, self._quat_cache[0]):
            pos, quat = X_WF[:3, 3].tolist(), self._quat_cache[1]
        else:
            pos, quat = pose_to_pybullet(X_WF)
            self._quat_cache = (R.copy(), quat)
        if teleport:
            self.client.resetBasePositionAndOrientation(self.body, pos, quat)
            self.client.resetBaseVelocity(self.body, [0, 0, 0], [0, 0, 0])
        self.client.changeConstraint(self.cid, pos, quat, maxForce=2000)

    def step(self, n: int = 1, each=None) -> None:
        """Advance n physics steps: the hand's controller and ``each()`` before each, the hand's
        link frames refreshed after it, as ``RobotWorld.step`` does (``bodies.link_pose``)."""
        t = time.process_time()
        before, dt, sim = self.hand.before_step, self.dt, self.client.stepSimulation
        refresh = link_frame_refresher(self.client, self.body, self.tool_link)
        for _ in range(n):
            before(dt)
            if each is not None:
                each()
            sim()
            refresh()
        spent = time.process_time() - t
        self.cpu += spent
        self.steps += n
        booked = self.phases.setdefault(self.phase, [0.0, 0])
        booked[0] += spent
        booked[1] += n

    def cost(self, phase: str) -> tuple[float, float]:
        """(CPU s, simulated s) booked under ``phase``."""
        cpu, steps = self.phases.get(phase, (0.0, 0))
        return cpu, steps * self.dt

    def wait(self, seconds: float, each=None) -> None:
        self.step(int(round(seconds / self.dt)), each)

    def move(
        self, X_to: np.ndarray, speed: float, accel: float = 1.5, each=None, stop=None
    ) -> bool:
        """Straight line to ``X_to`` on a trapezoidal speed profile (``speed`` m/s, ``accel`` m/s^2);
        ``stop()`` returning True ends the move where the hand is (a guarded move). True if it
        was stopped."""
        p0, p1 = self.X_WE[:3, 3].copy(), X_to[:3, 3]
        d = float(np.linalg.norm(p1 - p0))
        if d < 1e-9:
            return False
        ta = min(speed / accel, np.sqrt(d / accel))
        v = accel * ta
        T = 2 * ta + max(0.0, (d - accel * ta * ta) / v)
        for k in range(1, int(np.ceil(T / self.dt)) + 1):
            t = min(k * self.dt, T)
            if t < ta:
                s = 0.5 * accel * t * t
            elif t > T - ta:
                s = d - 0.5 * accel * (T - t) ** 2
            else:
                s = 0.5 * accel * ta * ta + v * (t - ta)
            X = X_to.copy()
            X[:3, 3] = p0 + (p1 - p0) * (s / d)
            self.set_hand(X)
            self.step(1, each)
            if stop is not None and stop():
                self.set_hand(self.true_tool_pose())
                return True
        return False

    def true_tool_pose(self) -> np.ndarray:
        return link_pose(self.client, self.body, self.tool_link)

    def X_WO(self) -> np.ndarray:
        return pose_from_pybullet(*self.client.getBasePositionAndOrientation(self.brick_id))

    def X_EO(self) -> np.ndarray:
        return invert(self.true_tool_pose()) @ self.X_WO()

    def penetration(self) -> float:
        depth = 0.0
        for pt in self.client.getContactPoints(self.body, self.brick_id):
            depth = max(depth, -pt[8])
        return depth


def pose_change(X0: np.ndarray, X1: np.ndarray) -> tuple[float, float]:
    """(mm, deg) between two poses."""
    d = np.linalg.norm(X1[:3, 3] - X0[:3, 3]) * 1e3
    a = np.degrees(Rotation.from_matrix(X0[:3, :3].T @ X1[:3, :3]).magnitude())
    return float(d), float(a)


def grasp_height(kind: str, p, tip_clearance: float | None = None) -> float:
    """z of E above the table at the grasp pose: the hard tips ``tip_clearance`` above the table
    (default 8 mm); for the soft hand ``SoftHandParams.grasp_height`` (its tips seat on the brick's
    faces ``tip_clearance`` above the table, the post's foot on the stud tops)."""
    if kind == "hard":
        return 0.008 if tip_clearance is None else tip_clearance
    return p.grasp_height


def contact_force(rig: Rig) -> float:
    """N, the summed normal force between the hand and the brick."""
    return float(sum(pt[9] for pt in rig.client.getContactPoints(rig.body, rig.brick_id)))


def grasp(
    rig: Rig,
    close_time: float = 1.0,
    lift: float = 0.10,
    speed: float = 0.05,
    guard: float = 0.5,
    overshoot: float = 0.002,
    retract: float = 0.002,
) -> bool:
    """Descend from 5 cm above to the grasp pose over the hand's axis, guarded (the descent stops
    once the hand presses on the brick with ``guard`` N: a finger landing on it, or the post on
    the studs), close, lift ``lift``. False if the guard stopped the descent."""
    p = rig.hand.params
    z = TABLE.top_height + grasp_height(rig.kind, p)
    x, y = TABLE.centre_xy
    X = se3(R_DOWN, (x, y, z))
    rig.set_hand(X @ se3(None, (0, 0, -0.05)), teleport=True)
    rig.phase = "free"
    rig.wait(0.2)
    if rig.kind == "soft":
        # Guarded descent to the post: aim ``overshoot`` below the planned pose, stop when the post
        # (or a finger) presses on the brick.
        X = X @ se3(None, (0, 0, overshoot))
    stopped = rig.move(X, speed, stop=lambda: contact_force(rig) > guard)
    stopped = stopped and rig.kind == "hard"
    if rig.kind == "soft":
        # Lift off the studs so the closing fingers can slide an off-centre brick to the axis,
        # close, then seat the post on the studs again (guarded): the third contact.
        X_seat = rig.X_WE.copy()
        rig.move(X_seat @ se3(None, (0, 0, -retract)), speed)
        rig.phase = "hold"
        rig.hand.close()
        rig.wait(close_time)
        rig.move(X_seat @ se3(None, (0, 0, overshoot)), 0.01, stop=lambda: post_force(rig) > guard)
    else:
        rig.phase = "hold"
        rig.hand.close()
        rig.wait(close_time)
    rig.move(rig.X_WE @ se3(None, (0, 0, -lift)), speed, accel=0.5)
    rig.wait(0.2)
    return not stopped


def post_force(rig: Rig) -> float:
    """N, the normal force between the soft hand's post (palm link) and the brick."""
    pts = rig.client.getContactPoints(rig.body, rig.brick_id, rig.hand.post_link)
    return float(sum(pt[9] for pt in pts))


def held(rig: Rig) -> bool:
    """The brick is off the table (lifted with the hand)."""
    return bool(rig.X_WO()[2, 3] - TABLE.top_height > 0.05)


def carry(
    rig: Rig,
    distance: float = 0.3,
    speed: float = 0.3,
    accel: float = 0.5,
    descend: float = 0.05,
    descend_speed: float = 0.03,
) -> None:
    """An arm-like carry: ``distance`` along world y, then back 0.7 of it along x, then a slow
    descent (``accel`` m/s^2 on every leg)."""
    for d in ((0.0, distance, 0.0), (distance * 0.7, 0.0, 0.0), (0.0, 0.0, -descend)):
        X = rig.X_WE.copy()
        X[:3, 3] += d
        rig.move(X, speed if d[2] == 0 else descend_speed, accel)
        rig.wait(0.2)
