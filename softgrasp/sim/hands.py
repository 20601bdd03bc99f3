"""The two hands the arm carries: the soft four-finger pneumatic hand and Baxter's electric gripper.

Each hand is written as a URDF fragment hung below the arm's wrist flange F (z out of the
flange, metres) and driven, once loaded, by a controller object stepped with the simulation.
Both hands share the tool frame E: on the hand's axis at the level of the open fingertips,
z along the fingers, x along the closing direction (across the soft hand's finger pairs).

Soft hand: four fingers in two facing pairs (the paper's Fig. 3c measures one opening, across
facing fingers, as for the parallel gripper). Pseudo-rigid-body fingers (the SoMo model): rigid
box segments, each on two passive revolute joints, one bending in the finger's plane and one
across it (off-axis, stiffer). The joints' motors are switched off; every step the controller
applies tau = tau_p(p) - k q - c dq with TORQUE_CONTROL, an explicit spring-damper bent by the
pressure torque. Explicit torques (rather than POSITION_CONTROL used as a spring, whose stiffness
depends on the solver) keep the stiffness a physical, documented N m/rad and let a finger yield
where it touches. The segments' pads are compliant contacts (a patch, not a point). A rigid post
under the palm is the third contact on the brick's top.
Hard gripper: Baxter's electric gripper (baxter_description's geometry): two coupled prismatic
fingers with hard tips under POSITION_CONTROL with a 20 N force limit and a closing speed: rigid
until its force limit, then it stalls.

A soft hand's parameters are checked when it loads (``settle_check``): a finger that explodes or
passes through a brick is an error naming the parameter to change. Each hand's parameters also name
the simulation settings it is validated at (``time_step``, ``solver_iterations``,
``constraint_solver``); ``configure_physics`` applies them to a client.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..params import BRICK, HARD_GRIPPER, SOFT_HAND, HardGripperParams, SoftHandParams
from .contact import PairFriction, PatchTorsion, Surface, apply, body_coefficients

HAND_KINDS = ("soft", "hard")

#: The brick's own coefficients as Bullet stores them (``bodies.create_brick``).
BRICK_SURFACE = Surface(BRICK.lateral_friction, BRICK.spinning_factor)


def _box_inertia(mass: float, size, armature=(0.0, 0.0, 0.0)) -> str:
    x, y, z = size
    ixx, iyy, izz = (
        mass / 12 * (y * y + z * z) + armature[0],
        mass / 12 * (x * x + z * z) + armature[1],
        mass / 12 * (x * x + y * y) + armature[2],
    )
    return f'<inertia ixx="{ixx:.3e}" ixy="0" ixz="0" iyy="{iyy:.3e}" iyz="0" izz="{izz:.3e}"/>'


def _boxes_xml(name: str, boxes, rgba, spheres=()) -> str:
    col = " ".join(f"{v:.3f}" for v in rgba)
    out = ""
    shapes = [
        (f'<box size="{" ".join(f"{v:.6f}" for v in size)}"/>', centre) for size, centre in boxes
    ]
    shapes += [(f'<sphere radius="{radius:.6f}"/>', centre) for radius, centre in spheres]
    for geometry, centre in shapes:
        c = " ".join(f"{v:.6f}" for v in centre)
        out += (
            f'<visual><origin xyz="{c}"/><geometry>{geometry}</geometry>'
            f'<material name="{name}_m"><color rgba="{col}"/></material></visual>'
            f'<collision><origin xyz="{c}"/><geometry>{geometry}</geometry></collision>'
        )
    return out


def urdf_box_link(
    name: str, size, centre, mass: float, rgba, armature=(0.0, 0.0, 0.0), extra=(), spheres=()
) -> str:
    """A URDF link with one box (full extents ``size``) at ``centre`` in the link frame, and the
    ``extra`` (size, centre) boxes and (radius, centre) ``spheres`` (collision and visual, no
    mass); ``armature`` (kg m^2) is added to the box's principal inertias."""
    c = " ".join(f"{v:.6f}" for v in centre)
    return (
        f'<link name="{name}"><inertial><origin xyz="{c}"/><mass value="{mass:.6f}"/>'
        f"{_box_inertia(mass, size, armature)}</inertial>"
        f"{_boxes_xml(name, [(size, centre), *extra], rgba, spheres)}</link>"
    )


def urdf_frame_link(name: str, mass: float = 0.001, inertia: float = 1e-8) -> str:
    """A link that only marks a frame (a tiny mass keeps the URDF importer quiet)."""
    return (
        f'<link name="{name}"><inertial><mass value="{mass}"/>'
        f'<inertia ixx="{inertia}" ixy="0" ixz="0" iyy="{inertia}" iyz="0" izz="{inertia}"/></inertial></link>'
    )


def urdf_joint(
    name: str,
    kind: str,
    parent: str,
    child: str,
    xyz=(0, 0, 0),
    rpy=(0, 0, 0),
    axis=(0, 0, 1),
    limits: tuple[float, float] | None = None,
    effort: float = 100.0,
    velocity: float = 10.0,
) -> str:
    """A URDF joint; ``limits`` (lower, upper) for revolute and prismatic joints."""
    o = " ".join(f"{v:.9f}" for v in xyz), " ".join(f"{v:.9f}" for v in rpy)
    text = f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
    text += f'<origin xyz="{o[0]}" rpy="{o[1]}"/>'
    if kind != "fixed":
        text += f'<axis xyz="{" ".join(str(v) for v in axis)}"/>'
    if limits is not None:
        text += f'<limit lower="{limits[0]:.6f}" upper="{limits[1]:.6f}" effort="{effort}" velocity="{velocity}"/>'
    return text + "</joint>"


def soft_hand_urdf(parent: str, p: SoftHandParams = SOFT_HAND) -> str:
    """Palm, post and fingers below link ``parent`` (the flange F); the tool link ``tool`` is at E."""
    # The post's column ends at the feet's centres: each foot, a rubber hemisphere, reaches
    # ``post_foot_radius`` below it to the foot level (``post_bottom_above_E``). No feet: the column's
    # flat end is the foot.
    r_foot = p.post_foot_radius if p.post_feet else 0.0
    post_h = p.length - p.palm_height - p.post_bottom_above_E - r_foot
    post = ((p.post_size[0], p.post_size[1], post_h), (0, 0, p.palm_height + post_h / 2))
    # The palm's frame is the flange's, E's shifted along z: the feet's (x, y) in E are the palm's.
    feet = [(r_foot, (x, y, p.palm_height + post_h)) for x, y in p.post_feet]
    parts = [
        urdf_box_link(
            "palm",
            (2 * p.palm_radius * 0.9, 2 * p.palm_radius * 0.9, p.palm_height),
            (0, 0, p.palm_height / 2),
            p.palm_mass,
            p.palm_rgba,
            extra=[post],
            spheres=feet,
        ),
        urdf_joint("palm_mount", "fixed", parent, "palm"),
    ]
    seg = p.segment_length
    size = (p.finger_thickness, p.finger_width, seg)
    r_base = p.root_radius
    m_seg = p.finger_mass / p.n_segments
    for f in range(p.n_fingers):
        # Two pairs facing each other across E's x; the fingers of a pair side by side along y.
        side = 1.0 if f < 2 else -1.0
        y = (0.5 - f % 2) * p.pair_spacing
        prev = "palm"
        for s in range(p.n_segments):
            name, knuckle = f"finger{f}_seg{s}", f"finger{f}_knuckle{s}"
            if s == 0:
                # Splayed outwards by ``mount_splay`` (about the finger frame's y after the yaw).
                xyz = (side * r_base, y, p.palm_height)
                rpy = (0, p.mount_splay, 0.0 if side > 0 else np.pi)
            else:
                xyz, rpy = (0, 0, seg), (0, 0, 0)
            # Bending about -y of the finger's frame (x radial, outwards): a positive angle curls the
            # tip inwards. Then the off-axis joint about x, through the same point.
            parts.append(urdf_frame_link(knuckle, mass=1e-4, inertia=p.armature))
            # No joint limits: a limit costs Bullet two solver rows per joint and step (4 per
            # segment) and none is ever reached (a finger closed on the brick bends 0.2-0.4 rad per
            # joint, 0.002 rad off-axis; ``settle_check`` rejects a finger past 1.7 rad). Removing
            # them leaves every trajectory bit-identical.
            # No collision filter either: pybullet loads a URDF without self-collision, so segment
            # against segment, finger against palm and finger against finger make no contacts.
            parts.append(
                urdf_joint(f"finger{f}_bend{s}", "continuous", prev, knuckle, xyz, rpy, (0, -1, 0))
            )
            parts.append(
                urdf_box_link(name, size, (0, 0, seg / 2), m_seg, p.rgba, (p.armature,) * 3)
            )
            parts.append(
                urdf_joint(f"finger{f}_lateral{s}", "continuous", knuckle, name, axis=(1, 0, 0))
            )
            prev = name
    parts.append(urdf_frame_link("tool"))
    parts.append(urdf_joint("tool_frame", "fixed", parent, "tool", (0, 0, p.length)))
    return "\n".join(parts)


def hard_gripper_urdf(parent: str, p: HardGripperParams = HARD_GRIPPER) -> str:
    """Base and two fingers with hard tips below link ``parent`` (the flange F); the tool link
    ``tool`` is at E (the tips' lower ends). A finger's frame sits on its tip's inner face, x outwards."""
    parts = [
        urdf_box_link("gripper_body", p.base_size, (0, 0, p.base_offset), p.body_mass, p.rgba),
        urdf_joint("gripper_mount", "fixed", parent, "gripper_body"),
    ]
    fx, fy = p.finger_size
    finger_box = (
        (fx, fy, p.finger_length),
        (p.finger_inset - p.tip_inset, 0, 0.0025 + p.finger_length / 2),
    )
    tx, ty, tz = p.tip_size
    tip_box = ((tx, ty, tz), (tx / 2, 0, p.tip_bottom - tz / 2))
    z_slide = p.base_offset + p.slide_offset
    for i, yaw in enumerate((0.0, np.pi)):
        name = f"finger{i}"
        side = 1.0 if i == 0 else -1.0
        parts.append(urdf_box_link(name, *tip_box, p.finger_mass, p.rgba, extra=[finger_box]))
        # Prismatic along -x of the finger's frame: q = 0 open, q = stroke closed.
        parts.append(
            urdf_joint(
                f"finger{i}_slide",
                "prismatic",
                "gripper_body",
                name,
                (side * p.open_span / 2, 0, z_slide),
                (0, 0, yaw),
                axis=(-1, 0, 0),
                limits=(0.0, p.stroke),
                effort=p.max_force,
                velocity=p.close_speed,
            )
        )
    parts.append(urdf_frame_link("tool"))
    parts.append(urdf_joint("tool_frame", "fixed", parent, "tool", (0, 0, p.length)))
    return "\n".join(parts)


def slot_for(width: float, p: HardGripperParams = HARD_GRIPPER, margin: float = 0.003) -> int:
    """The finger slot (1-4 on Baxter's gripper) with the widest opening whose closed gap is still at
    least ``margin`` narrower than an object ``width`` wide (m)."""
    best = None
    for slot in range(1, 5):
        closed = 2 * ((slot - 1) * p.slot_pitch + p.tip_offset_closed)
        if closed <= width - margin:
            best = slot
    if best is None:
        raise ValueError(f"no finger slot closes on an object {width * 1e3:.1f} mm wide")
    return best


def free_curl(kpa: float, p: SoftHandParams = SOFT_HAND) -> np.ndarray:
    """(n_segments + 1, 2) points of an unloaded finger's centre line at pressure ``kpa``, from its
    root: (inwards, downwards) in metres in the hand (the root splayed outwards by
    ``mount_splay``); every bending joint turns by tau / k, gravity neglected."""
    theta = p.torque_per_kpa * kpa / p.stiffness
    angles = theta * np.arange(1, p.n_segments + 1) - p.mount_splay
    seg = p.segment_length
    pts = np.zeros((p.n_segments + 1, 2))
    pts[1:, 0] = np.cumsum(seg * np.sin(angles))
    pts[1:, 1] = np.cumsum(seg * np.cos(angles))
    return pts


def free_fingertip(kpa: float, p: SoftHandParams = SOFT_HAND) -> tuple[float, float]:
    """(inwards, upwards) displacement in metres of an unloaded fingertip at pressure ``kpa``."""
    tip, open_tip = free_curl(kpa, p)[-1], free_curl(0.0, p)[-1]
    return float(tip[0] - open_tip[0]), float(open_tip[1] - tip[1])


def free_bending_angle(kpa: float, p: SoftHandParams = SOFT_HAND) -> float:
    """Angle (rad) between an unloaded finger's tip and root directions at pressure ``kpa``."""
    return p.n_segments * p.torque_per_kpa * kpa / p.stiffness


def finger_friction(pair: float, brick: float = BRICK.lateral_friction) -> float:
    """The lateral friction coefficient to give a finger so that, against a brick whose own
    coefficient is ``brick``, contacts get the pair's coefficient ``pair`` (Bullet multiplies them).
    Torsional coefficients combine differently: use ``contact.body_coefficients``."""
    return pair / brick


def _joints_named(client, body: int, prefix: str) -> list[int]:
    return [
        j
        for j in range(client.getNumJoints(body))
        if client.getJointInfo(body, j)[1].decode().startswith(prefix)
        and client.getJointInfo(body, j)[2] != client.JOINT_FIXED
    ]


def _links_named(client, body: int, prefix: str) -> list[int]:
    return [
        j
        for j in range(client.getNumJoints(body))
        if client.getJointInfo(body, j)[12].decode().startswith(prefix)
    ]


class _Hand:
    """What both controllers share: the hand's finger joints and links, their friction."""

    def __init__(self, client, body: int, p, pad: dict | None = None):
        self.client, self.body, self.params = client, body, p
        self.joints = _joints_named(client, body, "finger")
        self.finger_links = _links_named(client, body, "finger")
        #: Every link of the hand a camera can see: the fingers, and the palm and post or the
        #: gripper's body (what the in-hand finger mask should cover).
        self.links = self.finger_links + [
            j
            for prefix in ("palm", "gripper")
            for j in _links_named(client, body, prefix)
            if j not in self.finger_links
        ]
        surface = body_coefficients(
            PairFriction(p.lateral_friction, p.spinning_friction), BRICK_SURFACE
        )
        for link in self.finger_links:
            apply(client, body, link, surface, frictionAnchor=1, **(pad or {}))

    @property
    def length(self) -> float:
        """Flange to E, metres."""
        return self.params.length


class SoftHand(_Hand):
    """Controller of a loaded soft hand: pressure command, spring-damper torques every step."""

    kind = "soft"
    params: SoftHandParams

    def __init__(self, client, body: int, p: SoftHandParams = SOFT_HAND, check: bool = True):
        if check:
            settle_check(p, float(client.getPhysicsEngineParameters()["fixedTimeStep"]))
        k_pad = p.pad_stiffness
        super().__init__(
            client,
            body,
            p,
            dict(
                contactStiffness=k_pad,
                contactDamping=2 * p.pad_damping_ratio * np.sqrt(k_pad * BRICK.mass),
            ),
        )
        self.bend_joints = _joints_named(client, body, "finger") and [
            j for j in self.joints if "_bend" in client.getJointInfo(body, j)[1].decode()
        ]
        self.lateral_joints = [
            j for j in self.joints if "_lateral" in client.getJointInfo(body, j)[1].decode()
        ]
        self.post_link = _links_named(client, body, "palm")[0]
        apply(
            client,
            body,
            self.post_link,
            body_coefficients(
                PairFriction(p.post_friction, p.post_spinning_friction), BRICK_SURFACE
            ),
        )
        # The pads' twist resistance, which the pivoting solver drops (``contact.PatchTorsion``).
        self.torsion = (
            PatchTorsion(
                client,
                body,
                self.finger_links,
                p.spinning_friction,
                p.pad_torsion_stiffness,
                p.pad_damping_ratio,
            )
            if p.constraint_solver == "dantzig"
            else None
        )
        self.pressure_kpa = 0.0
        self._target_kpa = 0.0
        client.setJointMotorControlArray(
            body, self.joints, client.VELOCITY_CONTROL, forces=[0.0] * len(self.joints)
        )
        n = len(self.bend_joints)
        inertia = p.finger_mass * p.segment_length**2 / 3 / p.n_segments + p.armature
        self._k = np.concatenate([np.full(n, p.stiffness), np.full(n, p.lateral_stiffness)])
        self._c = np.concatenate(
            [
                np.full(n, p.damping),
                np.full(n, 2 * p.damping_ratio * np.sqrt(p.lateral_stiffness * inertia)),
            ]
        )
        self._ordered = self.bend_joints + self.lateral_joints
        self._n_bend = n
        # The same gains as plain floats, (-k, c) per joint in ``_ordered``: ``before_step`` runs
        # every physics step, and numpy's per-call cost on 20 joints is most of its Python time.
        self._gains = list(zip((-self._k).tolist(), self._c.tolist()))
        self._rate_per_s = p.max_pressure_kpa / p.inflate_time
        self._torque_per_kpa = p.torque_per_kpa
        # Bound methods looked up once: the controller runs every step.
        self._get_states = client.getJointStates
        self._set_motors = client.setJointMotorControlArray
        self._torque_mode = client.TORQUE_CONTROL

    @staticmethod
    def urdf(parent: str, p: SoftHandParams = SOFT_HAND) -> str:
        return soft_hand_urdf(parent, p)

    def close(self) -> None:
        """Inflate to full pressure (ramped over ``inflate_time``)."""
        self._target_kpa = self.params.max_pressure_kpa

    def preshape(self, kpa: float) -> None:
        """Inflate partly, to ``kpa``, before the grasp."""
        if not 0.0 <= kpa <= self.params.max_pressure_kpa:
            raise ValueError(
                f"pressure must be within 0-{self.params.max_pressure_kpa} kPa, got {kpa}"
            )
        self._target_kpa = kpa

    def open(self) -> None:
        self._target_kpa = 0.0

    def set_pressure(self, kpa: float) -> None:
        """Command ``kpa`` (any value, for calibration benches)."""
        self._target_kpa = float(kpa)

    def before_step(self, dt: float) -> None:
        """Ramp the pressure and apply tau = torque_per_kpa * p - k q - c dq on every bending joint,
        -k q - c dq on every off-axis joint, N m. One joint-state read and one torque call for all
        joints."""
        rate = self._rate_per_s * dt
        self.pressure_kpa += min(max(self._target_kpa - self.pressure_kpa, -rate), rate)
        states = self._get_states(self.body, self._ordered)
        # Plain floats, each torque the same operations in the same order as the arrays'
        # -k q - c dq (+ the pressure's torque on a bending joint), so the same bits.
        tau = [nk * s[0] - c * s[1] for (nk, c), s in zip(self._gains, states)]
        bend, pressure = self._n_bend, self._torque_per_kpa * self.pressure_kpa
        tau[:bend] = [t + pressure for t in tau[:bend]]
        self._set_motors(self.body, self._ordered, self._torque_mode, forces=tau)
        if self.torsion is not None:
            self.torsion.before_step(dt)

    def joint_angles(self) -> np.ndarray:
        """(n_fingers, n_segments) bending joint angles, radians (positive = curled inwards)."""
        q = [s[0] for s in self.client.getJointStates(self.body, self.bend_joints)]
        return np.reshape(q, (self.params.n_fingers, self.params.n_segments))

    def lateral_angles(self) -> np.ndarray:
        """(n_fingers, n_segments) off-axis joint angles, radians."""
        q = [s[0] for s in self.client.getJointStates(self.body, self.lateral_joints)]
        return np.reshape(q, (self.params.n_fingers, self.params.n_segments))

    def segment_links(self) -> np.ndarray:
        """(n_fingers, n_segments) link indices of the finger segments (the ones with pads)."""
        names = {self.client.getJointInfo(self.body, j)[12].decode(): j for j in self.finger_links}
        p = self.params
        return np.array(
            [[names[f"finger{f}_seg{s}"] for s in range(p.n_segments)] for f in range(p.n_fingers)]
        )


class HardGripper(_Hand):
    """Controller of a loaded parallel gripper: force-limited position servo of both fingers."""

    kind = "hard"
    params: HardGripperParams

    def __init__(self, client, body: int, p: HardGripperParams = HARD_GRIPPER):
        super().__init__(client, body, p)
        # The fingers move together (one motor and a linkage in the real gripper): a gear
        # constraint keeps their slides equal, so a stalled grip cannot drift sideways.
        a, b = self.joints
        gear = client.createConstraint(
            body, a, body, b, client.JOINT_GEAR, [1, 0, 0], [0, 0, 0], [0, 0, 0]
        )
        client.changeConstraint(gear, gearRatio=-1, maxForce=10 * p.max_force, erp=0.2)
        self._target = 0.0
        self._command()

    @staticmethod
    def urdf(parent: str, p: HardGripperParams = HARD_GRIPPER) -> str:
        return hard_gripper_urdf(parent, p)

    def _command(self) -> None:
        for j in self.joints:
            self.client.setJointMotorControl2(
                self.body,
                j,
                self.client.POSITION_CONTROL,
                targetPosition=self._target,
                force=self.params.max_force,
                maxVelocity=self.params.close_speed,
            )

    def close(self) -> None:
        """Drive both fingers towards each other until they stall on the force limit."""
        self._target = self.params.stroke
        self._command()

    def open(self) -> None:
        self._target = 0.0
        self._command()

    def preshape(self, kpa: float) -> None:
        """A rigid gripper has no pre-grasp shape: it stays open."""

    def before_step(self, dt: float) -> None:
        """Nothing to do: the position servo runs inside the physics engine."""

    def opening(self) -> float:
        """Distance between the tips' inner faces, metres."""
        q = [s[0] for s in self.client.getJointStates(self.body, self.joints)]
        return self.params.open_span - float(sum(q))


def configure_physics(client, p) -> None:
    """Set ``client``'s step, iterations, constraint solver and its regularization to those hand
    ``p`` is validated at (``time_step``, ``solver_iterations``, ``constraint_solver``,
    ``global_cfm``)."""
    from .scene import set_physics

    set_physics(client, p.time_step, p.solver_iterations, p.constraint_solver, p.global_cfm)


def hand_parameters(kind: str, p=None):
    """The parameters of hand ``kind`` ("soft" | "hard"): ``p``, or the hand's defaults."""
    hand_class(kind)
    if p is not None:
        return p
    return SOFT_HAND if kind == "soft" else HARD_GRIPPER


def hand_class(kind: str):
    """The controller class of hand ``kind`` ("soft" or "hard")."""
    if kind not in HAND_KINDS:
        raise ValueError(f"unknown hand {kind!r}: choose one of {', '.join(HAND_KINDS)}")
    return SoftHand if kind == "soft" else HardGripper


class HandParameterError(ValueError):
    """A hand parameter set that makes the simulation unstable; the message names the parameter."""


@lru_cache(maxsize=16)
def settle_check(p: SoftHandParams, dt: float, seconds: float = 0.3) -> None:
    """Load the hand alone (its own pybullet client), close it at full pressure on a fixed brick-sized
    box and step ``seconds``: raise HandParameterError if a finger explodes (non-finite or runaway
    joint speed, angles past their limits) or passes through the box (penetration over 2 mm).
    Cached per parameter set and time step."""
    from .scene import connect, quiet_native_output

    # A-priori stability of the explicit springs: the chain's fastest mode, about 2 sqrt(k / I) for
    # n equal rotors on n springs, times dt below 1 on the stiffest joint (symplectic Euler with
    # damping ratio 0.7 diverges near 1.0; 1.27 was measured to set a hand shaking).
    inertia = p.finger_mass / p.n_segments * p.segment_length**2 / 3 + p.armature
    omega_dt = 2 * np.sqrt(p.lateral_stiffness / inertia) * dt
    if omega_dt >= 1.0:
        raise HandParameterError(
            f"armature={p.armature} kg m^2 is too small for the off-axis stiffness "
            f"{p.lateral_stiffness:.3g} N m/rad (tip_stiffness_lateral={p.tip_stiffness_lateral} N/m) "
            f"at dt={dt:.2e} s (2 sqrt(k/I) dt = {omega_dt:.2f} >= 1)"
        )
    import tempfile
    from pathlib import Path

    c = connect()
    try:
        c.setGravity(0, 0, -9.81)
        configure_physics(c, p)
        c.setPhysicsEngineParameter(fixedTimeStep=dt)
        text = (
            '<?xml version="1.0"?><robot name="hand">'
            + urdf_frame_link("flange", 0.5, 1e-3)
            + soft_hand_urdf("flange", p)
            + "</robot>"
        )
        path = Path(tempfile.gettempdir()) / f"softgrasp_settle_{abs(hash(p))}.urdf"
        path.write_text(text)
        with quiet_native_output():
            body = c.loadURDF(
                str(path),
                [0, 0, 0.5],
                [1, 0, 0, 0],
                useFixedBase=True,
                flags=c.URDF_USE_INERTIA_FROM_FILE,
            )
        # A brick-sized block where the brick is at the grasp pose: the closing fingers seat on its faces.
        half = [BRICK.width / 2, BRICK.length / 2, BRICK.height / 2]
        box = c.createMultiBody(
            0,
            c.createCollisionShape(c.GEOM_BOX, halfExtents=half),
            -1,
            [0, 0, 0.5 - p.length - p.grasp_height + BRICK.height / 2],
        )
        hand = SoftHand(c, body, p, check=False)
        hand.close()
        depth, steps = 0.0, int(seconds / dt)
        for i in range(steps):
            hand.before_step(dt)
            c.stepSimulation()
            if i % 10 == 0 or i == steps - 1:
                for pt in c.getContactPoints(body, box):
                    depth = max(depth, -pt[8])
        states = c.getJointStates(body, hand.joints)
        q = np.array([s[0] for s in states])
        dq = np.array([s[1] for s in states])
        if not (np.all(np.isfinite(q)) and np.abs(dq).max() < 50.0 and np.abs(q).max() < 1.7):
            raise HandParameterError(
                f"the fingers do not settle (max |dq| {np.nanmax(np.abs(dq)):.3g} rad/s): lower stiffness "
                f"(tip_stiffness_bend={p.tip_stiffness_bend}, tip_stiffness_lateral={p.tip_stiffness_lateral}) "
                f"or raise armature={p.armature}"
            )
        if depth > 0.002:
            raise HandParameterError(
                f"a finger passes {depth * 1e3:.1f} mm into the brick: raise "
                f"pad_stiffness={p.pad_stiffness} N/m or lower max_pressure_kpa"
            )
    finally:
        c.disconnect()
