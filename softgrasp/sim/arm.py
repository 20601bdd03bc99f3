"""A Baxter-like 7-DoF arm with either hand at its wrist: URDF, kinematics, joint position control.

The URDF is written by the project from Baxter's published Denavit-Hartenberg table
(``params.ArmParams``): link i's frame is DH frame i-1 turned by joint i, so the simulated
chain and ``forward_kinematics`` agree by construction (a test checks it against pybullet).
Poses are world-frame 4x4 matrices, metres; joint angles radians.

Error model (docs/arm-error.md), a part fixed for one robot and a part that changes by move:

- fixed (``FixedError``): every encoder reads the true angle plus a constant offset delta, and the
  simulated links differ from the published lengths the robot's model (``forward_kinematics``)
  uses. The servo drives the *measured* angle to the command, so the true joint settles at
  command - delta, and ``end_effector_pose()`` is off from the true hand pose by what delta and
  the lengths do at the hand;
- changing (``MoveError``): every move ends off its command by a fresh joint error (settling,
  backlash by the direction of approach, elastic sag under the uncompensated gravity torque). The
  output encoders read it, so the robot's belief of where its hand is stays right, but it does not
  go back to correct it: the hand ends where it was not sent.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
import warnings
from dataclasses import dataclass, replace
from functools import lru_cache
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from ..geometry import se3
from ..native import quiet_native_output
from ..params import ARM, ArmParams
from .bodies import ROBOT_GROUP, exclude_self_pairs, link_pose, pose_to_pybullet
from .hands import hand_class, urdf_frame_link, urdf_joint

ARM_JOINTS = ("s0", "s1", "e0", "e1", "w0", "w1", "w2")


def _rz(t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def _static(p: ArmParams, i: int) -> np.ndarray:
    """The constant part Tz(d_i) Tx(a_i) Rx(alpha_i) of DH link i (0-based)."""
    c, s = np.cos(p.alpha[i]), np.sin(p.alpha[i])
    return np.array([[1, 0, 0, p.a[i]], [0, c, -s, 0], [0, s, c, p.d[i]], [0, 0, 0, 1.0]])


def mount_pose(p: ArmParams = ARM) -> np.ndarray:
    """X_W0: the arm's DH frame 0 in the world."""
    return _mount_pose(p).copy()


@lru_cache(maxsize=8)
def _mount_pose(p: ArmParams) -> np.ndarray:
    X = se3(Rotation.from_euler("z", p.mount_yaw), p.mount_xyz)
    X.setflags(write=False)  # shared by every call
    return X


@lru_cache(maxsize=8)
def _chain(p: ArmParams) -> tuple[tuple[float, ...], tuple[np.ndarray, ...]]:
    """The joint offsets theta_offset and the links' constant parts ``_static``, built once per
    parameter set (forward kinematics runs in every IK iteration)."""
    statics = tuple(_static(p, i) for i in range(7))
    for S in statics:
        S.setflags(write=False)
    return tuple(p.theta_offset), statics


def forward_kinematics(q, tool_length: float = 0.0, p: ArmParams = ARM, all_frames: bool = False):
    """X_WE of joint angles q (7,), E = the flange moved ``tool_length`` along its z.

    With ``all_frames`` also returns the 8 frames X_W0 ... X_W7 (joint i turns about z of frame i-1).
    """
    X = _mount_pose(p)
    frames = [X]
    offsets, statics = _chain(p)
    for i in range(7):
        X = X @ _rz(q[i] + offsets[i]) @ statics[i]
        frames.append(X)
    X_WE = X @ se3(None, (0, 0, tool_length))
    return (X_WE, frames) if all_frames else X_WE


def _pose_residual(X: np.ndarray, X_target: np.ndarray) -> np.ndarray:
    """6-vector (position error m, rotation vector rad) taking X to X_target, world frame."""
    dp = X_target[:3, 3] - X[:3, 3]
    dr = Rotation.from_matrix(X_target[:3, :3] @ X[:3, :3].T).as_rotvec()
    return np.concatenate([dp, dr])


def jacobian(q, tool_length: float = 0.0, p: ArmParams = ARM) -> tuple[np.ndarray, np.ndarray]:
    """Geometric Jacobian (6, 7) of E (linear rows first) in the world frame, and X_WE."""
    X_WE, frames = forward_kinematics(q, tool_length, p, all_frames=True)
    F = np.stack(frames[:7])  # (7, 4, 4): joint i turns about z of frame i
    z = F[:, :3, 2]
    r = X_WE[:3, 3] - F[:, :3, 3]
    J = np.empty((6, 7))
    J[0] = z[:, 1] * r[:, 2] - z[:, 2] * r[:, 1]
    J[1] = z[:, 2] * r[:, 0] - z[:, 0] * r[:, 2]
    J[2] = z[:, 0] * r[:, 1] - z[:, 1] * r[:, 0]
    J[3:] = z.T
    return J, X_WE


def fk_covariance(q, point_W, tool_length: float = 0.0, p: ArmParams = ARM) -> np.ndarray:
    """(6, 6) covariance of the forward kinematics' error at joint angles q for a body E carries,
    at ``point_W`` (m): world frame, [rotation (rad), translation (m) of that point], from encoder
    offsets N(0, ``p.joint_offset_sigma_deg``^2) on every joint (J Sigma_q J^T)."""
    J, X_WE = jacobian(q, tool_length, p)
    lever = np.asarray(point_W, dtype=float) - X_WE[:3, 3]
    J_point = J[:3] - np.cross(lever, J[3:].T).T  # v_point = v_E + w x lever
    A = np.vstack([J[3:], J_point])
    return np.radians(p.joint_offset_sigma_deg) ** 2 * A @ A.T


def inverse_kinematics(
    X_WE: np.ndarray,
    q_seed,
    tool_length: float = 0.0,
    p: ArmParams = ARM,
    rest=None,
    max_iter: int = 200,
    tol_m: float = 1e-4,
    tol_rad: float = 1e-3,
    damping: float = 0.02,
    rest_gain: float = 0.1,
) -> np.ndarray | None:
    """Joint angles reaching X_WE within the limits, or None.

    Damped least squares from ``q_seed``, joints clipped to their limits every step, the
    redundancy pulled towards ``rest`` (default: the seed) in the Jacobian's null space.
    """
    lo, hi = np.array(p.lower), np.array(p.upper)
    q = np.clip(np.asarray(q_seed, dtype=float), lo, hi)
    rest = q.copy() if rest is None else np.asarray(rest, dtype=float)
    for _ in range(max_iter):
        J, X = jacobian(q, tool_length, p)
        e = _pose_residual(X, X_WE)
        if np.linalg.norm(e[:3]) < tol_m and np.linalg.norm(e[3:]) < tol_rad:
            return q
        J_dls = J.T @ np.linalg.solve(J @ J.T + damping**2 * np.eye(6), np.eye(6))
        null = np.eye(7) - np.linalg.pinv(J) @ J
        dq = J_dls @ e + rest_gain * null @ (rest - q)
        step = np.linalg.norm(dq)
        if step > 0.3:
            dq *= 0.3 / step
        q = np.clip(q + dq, lo, hi)
    return None


def interpolate_poses(
    X0: np.ndarray, X1: np.ndarray, step: float = 0.01, step_rad: float = 0.05
) -> list[np.ndarray]:
    """Poses from X0 (excluded) to X1 (included) along a straight line and a slerp, at most
    ``step`` metres and ``step_rad`` radians apart."""
    angle = float(Rotation.from_matrix(X0[:3, :3].T @ X1[:3, :3]).magnitude())
    n = max(1, int(np.ceil(max(np.linalg.norm(X1[:3, 3] - X0[:3, 3]) / step, angle / step_rad))))
    slerp = Slerp([0.0, 1.0], Rotation.from_matrix([X0[:3, :3], X1[:3, :3]]))
    out = []
    for s in np.linspace(0.0, 1.0, n + 1)[1:]:
        out.append(se3(slerp([s])[0], (1 - s) * X0[:3, 3] + s * X1[:3, 3]))
    return out


def _floats(v) -> list[float]:
    """A vector's entries as Python floats, exactly."""
    return v.tolist() if isinstance(v, np.ndarray) else [float(x) for x in v]


@dataclass(frozen=True)
class FixedError:
    """The fixed part of one robot's error: encoder offsets (7,) rad and the errors (7,) m of the
    DH lengths d and a of its real links against the published ones."""

    joint_offsets: tuple[float, ...]
    dd: tuple[float, ...] = (0.0,) * 7
    da: tuple[float, ...] = (0.0,) * 7

    @classmethod
    def zero(cls) -> FixedError:
        """A perfectly calibrated arm."""
        return cls((0.0,) * 7)

    def true_params(self, p: ArmParams = ARM) -> ArmParams:
        """The real arm's parameters: ``p`` with its link lengths off by ``dd``, ``da``."""
        if not any(self.dd) and not any(self.da):
            return p
        return replace(
            p,
            d=tuple(float(x + e) for x, e in zip(p.d, self.dd)),
            a=tuple(float(x + e) for x, e in zip(p.a, self.da)),
        )


def robot_error(p: ArmParams = ARM, seed: int | None = None) -> FixedError:
    """One robot's fixed error, drawn from ``seed`` (default ``p.joint_offset_seed``, the fixed
    robot): encoder offsets N(0, ``joint_offset_sigma_deg``^2) first, then N(0,
    ``link_length_sigma_mm``^2) on every non-zero d_i and a_i."""
    rng = np.random.default_rng(p.joint_offset_seed if seed is None else seed)
    offsets = rng.normal(0.0, np.radians(p.joint_offset_sigma_deg), size=7)
    sigma = p.link_length_sigma_mm * 1e-3
    dd = rng.normal(0.0, sigma, size=7) * (np.abs(p.d) > 1e-9)
    da = rng.normal(0.0, sigma, size=7) * (np.abs(p.a) > 1e-9)
    return FixedError(tuple(offsets.tolist()), tuple(dd.tolist()), tuple(da.tolist()))


def default_joint_offsets(p: ArmParams = ARM) -> np.ndarray:
    """The fixed robot's encoder offsets (7,), radians: N(0, sigma^2) from ``joint_offset_seed``."""
    return np.array(robot_error(p).joint_offsets)


def gravity_torque(q, tool_length: float, load_kg: float, p: ArmParams = ARM) -> np.ndarray:
    """(7,) N m: the torque gravity exerts on each joint at joint angles q by the robot's model
    (``p.masses`` at their links' centres, ``load_kg`` at the tool's middle), world z up."""
    X_WE, frames = forward_kinematics(q, tool_length, p, all_frames=True)
    offsets, _ = _chain(p)
    F = np.stack(frames[:7])
    axes, origins = F[:, :3, 2], F[:, :3, 3]
    g = np.array([0.0, 0.0, -9.81])
    tau = np.zeros(7)
    points = [
        (frames[i] @ _rz(q[i] + offsets[i]) @ np.array([p.a[i] / 2, 0.0, p.d[i] / 2, 1.0]))[:3]
        for i in range(7)
    ]
    masses = list(p.masses)
    points.append((X_WE @ np.array([0.0, 0.0, -tool_length / 2, 1.0]))[:3])
    masses.append(load_kg)
    for k, (point, m) in enumerate(zip(points, masses)):
        n = min(k + 1, 7)  # link k moves with joints 0..k; the load with all
        tau[:n] += np.einsum(
            "ij,ij->i", np.cross(axes[:n], point - origins[:n]), np.tile(m * g, (n, 1))
        )
    return tau


class MoveError:
    """The changing part of the arm's error: at the end of every move each joint stops off its
    command by a fresh error (rad, true = measured space): the servo's settling, uniform in +/-
    ``p.settle_deg``; backlash, half of ``p.backlash_deg`` against the direction it came from (a
    joint that does not move keeps its side); the elastic sag, ``p.gravity_model_error`` of the
    gravity torque (``gravity_torque``) over ``p.joint_stiffness``. Seeded: ``seed`` (a trial's)
    with the stream ``p.move_error_stream``."""

    def __init__(self, seed: int, p: ArmParams = ARM):
        self.rng = np.random.default_rng([p.move_error_stream, int(seed)])
        self.p = p
        self.side = np.zeros(7)  # the side each joint's play was last taken up on (+1, -1, 0)

    def draw(self, q_from, q_to, tool_length: float, load_kg: float) -> np.ndarray:
        """The joint error (7,) rad a move from q_from to q_to (measured) ends with."""
        p = self.p
        settle = self.rng.uniform(-1.0, 1.0, size=7) * np.radians(p.settle_deg)
        step = np.asarray(q_to, dtype=float) - np.asarray(q_from, dtype=float)
        moved = np.abs(step) > 1e-6
        self.side = np.where(moved, np.sign(step), self.side)
        backlash = -0.5 * np.radians(p.backlash_deg) * self.side
        tau = gravity_torque(q_to, tool_length, load_kg, p)
        sag = p.gravity_model_error * tau / np.asarray(p.joint_stiffness)
        return settle + backlash + sag


def _link_urdf(name: str, d: float, a: float, radius: float, mass: float, rgba) -> str:
    """A link of the arm: a cylinder along its z for the DH offset d, one along x for a."""
    col = " ".join(f"{v:.3f}" for v in rgba)
    shapes = []
    if d > 1e-9:
        shapes.append(
            (f'<origin xyz="0 0 {d / 2:.6f}"/>', f'<cylinder radius="{radius}" length="{d:.6f}"/>')
        )
    if a > 1e-9:
        shapes.append(
            (
                f'<origin xyz="{a / 2:.6f} 0 {d:.6f}" rpy="0 1.5707963268 0"/>',
                f'<cylinder radius="{radius}" length="{a:.6f}"/>',
            )
        )
    if not shapes:
        shapes.append(('<origin xyz="0 0 0"/>', f'<sphere radius="{radius}"/>'))
    geom = "".join(
        f'<visual>{o}<geometry>{g}</geometry><material name="{name}_m"><color rgba="{col}"/>'
        f"</material></visual><collision>{o}<geometry>{g}</geometry></collision>"
        for o, g in shapes
    )
    i = mass * radius**2
    return (
        f'<link name="{name}"><inertial><origin xyz="{a / 2:.6f} 0 {d / 2:.6f}"/><mass value="{mass}"/>'
        f'<inertia ixx="{i:.4e}" ixy="0" ixz="0" iyy="{i:.4e}" iyz="0" izz="{i:.4e}"/></inertial>'
        f"{geom}</link>"
    )


def _rpy(X: np.ndarray) -> np.ndarray:
    """URDF roll-pitch-yaw (fixed axes x, y, z) of a pose; DH frames turn by right angles,
    where scipy warns of gimbal lock but still returns a valid triple."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return Rotation.from_matrix(X[:3, :3]).as_euler("xyz")


def arm_urdf(hand: str, p: ArmParams = ARM, hand_params=None) -> str:
    """The URDF text of the arm with hand ``hand`` ("soft" | "hard") at its flange
    (``hand_params``: the hand's parameters, default its module's)."""
    red, grey = (0.65, 0.10, 0.10, 1.0), (0.25, 0.25, 0.27, 1.0)
    parts = ['<?xml version="1.0"?>', '<robot name="baxter_like_arm">', urdf_frame_link("mount")]
    parent = "mount"
    for i, name in enumerate(ARM_JOINTS):
        link = f"link_{name}"
        parts.append(
            _link_urdf(
                link, p.d[i], p.a[i], p.link_radius, p.masses[i], red if i % 2 == 0 else grey
            )
        )
        S = (np.eye(4) if i == 0 else _static(p, i - 1)) @ _rz(p.theta_offset[i])
        rpy = _rpy(S)
        parts.append(
            urdf_joint(
                name,
                "revolute",
                parent,
                link,
                S[:3, 3],
                rpy,
                (0, 0, 1),
                (p.lower[i], p.upper[i]),
                effort=p.max_torque[i],
                velocity=p.joint_speed_limits[i],
            )
        )
        parent = link
    S = _static(p, 6)
    parts.append(urdf_frame_link("flange"))
    parts.append(urdf_joint("flange_frame", "fixed", parent, "flange", S[:3, 3], _rpy(S)))
    cls = hand_class(hand)
    parts.append(cls.urdf("flange") if hand_params is None else cls.urdf("flange", hand_params))
    parts.append("</robot>")
    return "\n".join(parts)


@lru_cache(maxsize=16)
def _arm_urdf(hand: str, p: ArmParams, hand_params) -> str:
    """``arm_urdf``, built once per process and parameter set (every world loads the arm)."""
    return arm_urdf(hand, p, hand_params)


def write_urdf(hand: str, p: ArmParams = ARM, hand_params=None) -> Path:
    """The arm's URDF written once into a cache folder (named by its content's hash)."""
    text = _arm_urdf(hand, p, hand_params)
    folder = Path(tempfile.gettempdir()) / "softgrasp_urdf"
    folder.mkdir(exist_ok=True)
    path = folder / f"arm_{hand}_{hashlib.sha1(text.encode()).hexdigest()[:12]}.urdf"
    if not path.exists():
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(text)
        os.replace(tmp, path)
    return path


class Arm:
    """The arm with its hand, loaded into a pybullet client at its mount, joints at ``q0`` (home).

    ``fixed`` is the robot's fixed error (``FixedError``; default the fixed robot's,
    ``robot_error()``; ``FixedError.zero()`` for a perfectly calibrated arm); ``joint_offsets``
    (7,) radians, if given, replaces its encoder offsets. ``moves`` (a ``MoveError``, or None for
    none) adds the changing part to every move (``begin_move``). ``hand_params`` replaces the
    hand's default parameters (``SoftHandParams`` or ``HardGripperParams``). ``collision_group``:
    the broadphase bit of its moving links (``bodies.exclude_self_pairs``; two arms of one robot
    have two, so that they collide with each other).
    """

    def __init__(
        self,
        client,
        hand: str = "soft",
        p: ArmParams = ARM,
        joint_offsets=None,
        q0=None,
        hand_params=None,
        fixed: FixedError | None = None,
        moves: MoveError | None = None,
        collision_group: int = ROBOT_GROUP,
    ):
        self.client, self.params = client, p
        self.hand_kind = hand
        fixed = robot_error(p) if fixed is None else fixed
        if joint_offsets is not None:
            offsets = np.asarray(joint_offsets, dtype=float).reshape(7)
            fixed = replace(fixed, joint_offsets=tuple(offsets.tolist()))
        self.fixed = fixed
        self.joint_offsets = np.array(fixed.joint_offsets, dtype=float)
        self.moves = moves
        self._error = [0.0] * 7  # the changing part now: true target = command - offset + error
        self._error_from = self._error_to = self._error
        pos, quat = pose_to_pybullet(mount_pose(p))
        with quiet_native_output():  # the URDF importer prints warnings from C
            self.body = client.loadURDF(
                str(write_urdf(hand, fixed.true_params(p), hand_params)),
                pos,
                quat,
                useFixedBase=True,
                flags=client.URDF_USE_INERTIA_FROM_FILE,
            )
        exclude_self_pairs(client, self.body, collision_group)
        names = {
            client.getJointInfo(self.body, j)[1].decode(): j
            for j in range(client.getNumJoints(self.body))
        }
        links = {
            client.getJointInfo(self.body, j)[12].decode(): j
            for j in range(client.getNumJoints(self.body))
        }
        self.joints = [names[n] for n in ARM_JOINTS]
        self.tool_link = links["tool"]
        self.flange_link = links["flange"]
        # The wrist's force sensing (Baxter estimates its endpoint wrench from the joints' series
        # elastic torques): the reaction of the fixed joint that carries the hand.
        client.enableJointForceTorqueSensor(self.body, self.flange_link, True)
        cls = hand_class(hand)
        self.hand = (
            cls(client, self.body) if hand_params is None else cls(client, self.body, hand_params)
        )
        self.tool_length = self.hand.length
        # The servo's fixed arguments, built once (``command`` runs every physics step).
        self._servo = (list(p.max_torque), [p.position_gain] * 7, [p.velocity_gain] * 7)
        self._set_motors = client.setJointMotorControlArray
        self._position_control = client.POSITION_CONTROL
        self._offsets = self.joint_offsets.tolist()
        q0 = np.array(p.home if q0 is None else q0, dtype=float)
        for j, qj in zip(self.joints, q0 - self.joint_offsets):
            client.resetJointState(self.body, j, float(qj))
        self.command(q0)

    @property
    def home(self) -> np.ndarray:
        return np.array(self.params.home)

    def command(self, q, dq=None, blend: float = 1.0) -> None:
        """Servo the measured joint angles to q (7,), with feed-forward joint speeds dq, off by the
        move's changing error (``begin_move``) ``blend`` (0 at the move's start .. 1 at its end) of
        the way from the last move's. Plain floats (it runs every physics step of a move)."""
        if self.moves is None:
            target = [qj - off for qj, off in zip(_floats(q), self._offsets)]
        else:
            e0, e1 = self._error_from, self._error_to
            target = [
                qj - off + a + blend * (b - a)
                for qj, off, a, b in zip(_floats(q), self._offsets, e0, e1)
            ]
            self._error = [a + blend * (b - a) for a, b in zip(e0, e1)]
        forces, kp, kv = self._servo
        self._set_motors(
            self.body,
            self.joints,
            self._position_control,
            targetPositions=target,
            targetVelocities=[0.0] * 7 if dq is None else _floats(dq),
            forces=forces,
            positionGains=kp,
            velocityGains=kv,
        )

    def begin_move(self, q_to) -> None:
        """A move to q_to (measured) starts: draw the error it ends with (``MoveError``), the load
        on the wrist read now; nothing without ``moves``."""
        if self.moves is None:
            return
        load = float(np.linalg.norm(self.wrist_force())) / 9.81
        e = self.moves.draw(self.measured_q(), q_to, self.tool_length, load)
        self._error_from, self._error_to = list(self._error), e.tolist()

    def hold(self) -> None:
        """Hold the joints where they are now (a guarded move stopped): no move error."""
        self._error = self._error_from = self._error_to = [0.0] * 7
        self.command(self.measured_q())

    def move_error(self) -> np.ndarray:
        """The changing error (7,) rad the servo's target carries now."""
        return np.array(self._error)

    def measured_q(self) -> np.ndarray:
        """Encoder readings: true joint angles plus the offsets, radians."""
        q = np.array([s[0] for s in self.client.getJointStates(self.body, self.joints)])
        return q + self.joint_offsets

    def wrist_force(self) -> np.ndarray:
        """Force (3,) N the hand and what it holds exert on the wrist, in the flange frame."""
        return np.array(self.client.getJointState(self.body, self.flange_link)[2][:3])

    def end_effector_pose(self) -> np.ndarray:
        """X_WE the robot believes: forward kinematics of the measured joint angles."""
        return forward_kinematics(self.measured_q(), self.tool_length, self.params)

    def fk_covariance(self, point_W) -> np.ndarray:
        """``fk_covariance`` at the measured joints for a held body at ``point_W``."""
        return fk_covariance(self.measured_q(), point_W, self.tool_length, self.params)

    def true_tool_pose(self) -> np.ndarray:
        """X_WE in the simulator (ground truth, for scoring only)."""
        return link_pose(self.client, self.body, self.tool_link)

    def ik(self, X_WE: np.ndarray, q_seed=None) -> np.ndarray | None:
        """Measured-space joint angles that put E at X_WE by the robot's model, or None (unreachable)."""
        seeds = [
            self.measured_q() if q_seed is None else np.asarray(q_seed, dtype=float),
            self.home,
        ]
        for seed in seeds:
            q = inverse_kinematics(X_WE, seed, self.tool_length, self.params)
            if q is not None:
                return q
        return None

    def plan_line(self, X_to: np.ndarray, q_start, step: float = 0.01) -> list[np.ndarray] | None:
        """Joint waypoints (q_start first) moving E on a straight line from FK(q_start) to X_to,
        each solved by IK from the previous one; None if any point is unreachable."""
        q = np.asarray(q_start, dtype=float)
        X_from = forward_kinematics(q, self.tool_length, self.params)
        path = [q]
        for X in interpolate_poses(X_from, X_to, step):
            q = inverse_kinematics(X, q, self.tool_length, self.params)
            if q is None:
                return None
            path.append(q)
        return path

    def path_times(
        self, path: list[np.ndarray], speed: float | None, free_space: bool = False
    ) -> np.ndarray:
        """Arrival times (s) of the waypoints: E at most ``speed`` m/s (None: uncapped) and every
        joint at most ``ArmParams.max_joint_speed``, or, for a ``free_space`` move, at its own limit
        (``ArmParams.joint_speed_limits``, Baxter's)."""
        qs = np.asarray(path)
        limits = np.asarray(
            self.params.joint_speed_limits if free_space else self.params.max_joint_speed
        )
        dt = (np.abs(np.diff(qs, axis=0)) / limits).max(axis=1)
        if speed is not None:
            ps = np.array([forward_kinematics(q, self.tool_length, self.params)[:3, 3] for q in qs])
            dt = np.maximum(dt, np.linalg.norm(np.diff(ps, axis=0), axis=1) / speed)
        return np.concatenate([[0.0], np.cumsum(np.maximum(dt, 1e-3))])
