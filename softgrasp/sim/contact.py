"""Contact coefficients that mean what they say: per-body values for Bullet's combination rules.

Bullet stores friction per body (link) and combines the two bodies' values when it makes a
contact (``btManifoldResult``):

- lateral (Coulomb) friction:  mu = mu_a * mu_b                       (calculateCombinedFriction)
- spinning and rolling:        s  = s_a * mu_b + s_b * mu_a, at most 10 (calculateCombinedSpinningFriction,
                                                                        calculateCombinedRollingFriction)

A model states what a *pair* of surfaces does (a finger on ABS: mu = 1.2, a torsional patch of
(2/3) mu a metres). ``body_coefficients`` turns the pair values into the values to give one body
so that, against a partner of known per-body values, Bullet combines them into the pair's values.

Spinning friction s (metres) is the torque about the contact normal per newton of normal force
that the contact resists before it twists; rolling friction likewise about a tangent axis.
Pitfall (pybullet 3.2): a ``changeDynamics`` call that passes ``collisionMargin`` together with
``spinningFriction`` drops the spinning friction while ``getDynamicsInfo`` still reports it, so
``apply`` sets the coefficients in a call of their own.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

#: Bullet clamps combined spinning and rolling friction at this value.
BULLET_TORSION_CLAMP = 10.0


@dataclass(frozen=True)
class Surface:
    """One body's own coefficients as Bullet stores them (dimensionless mu, metres for the others)."""

    lateral: float
    spinning: float = 0.0
    rolling: float = 0.0


@dataclass(frozen=True)
class PairFriction:
    """What a pair of surfaces does in contact: Coulomb mu, and the torsional and rolling
    resistance per newton of normal force (m)."""

    lateral: float
    spinning: float = 0.0
    rolling: float = 0.0


def combined(a: Surface, b: Surface) -> PairFriction:
    """The pair coefficients Bullet gives two bodies in contact."""

    def torsion(sa, sb):
        return min(sa * b.lateral + sb * a.lateral, BULLET_TORSION_CLAMP)

    return PairFriction(
        a.lateral * b.lateral, torsion(a.spinning, b.spinning), torsion(a.rolling, b.rolling)
    )


def body_coefficients(pair: PairFriction, partner: Surface) -> Surface:
    """The coefficients to give a body so that against ``partner`` Bullet combines them into ``pair``.

    Raises ValueError when no per-body value can do it (the partner's own torsional value alone
    already exceeds the pair's)."""
    if partner.lateral <= 0:
        raise ValueError("the partner's lateral friction must be positive")
    mu = pair.lateral / partner.lateral
    out = []
    for name, want, theirs in (
        ("spinning", pair.spinning, partner.spinning),
        ("rolling", pair.rolling, partner.rolling),
    ):
        s = (want - theirs * mu) / partner.lateral
        if s < -1e-15:
            raise ValueError(
                f"pair {name} friction {want} m is below what the partner alone gives "
                f"({theirs * mu} m): lower the partner's {name} coefficient"
            )
        out.append(max(s, 0.0))
    return Surface(mu, out[0], out[1])


def self_pair_coefficients(pair: PairFriction) -> Surface:
    """The per-body values that give ``pair`` when a body touches another of the same kind
    (brick on brick): mu = sqrt(pair mu), s = pair s / (2 mu)."""
    mu = pair.lateral**0.5
    return Surface(mu, pair.spinning / (2 * mu), pair.rolling / (2 * mu))


def apply(client, body: int, link: int, surface: Surface, **dynamics) -> None:
    """Set a link's friction coefficients; other ``changeDynamics`` arguments (``collisionMargin``,
    contact stiffness, friction anchor) go in separate calls, see the module's note."""
    client.changeDynamics(
        body,
        link,
        lateralFriction=surface.lateral,
        spinningFriction=surface.spinning,
        rollingFriction=surface.rolling,
    )
    if dynamics:
        client.changeDynamics(body, link, **dynamics)


class PatchTorsion:
    """The twist resistance of pads' contact patches, which Bullet's pivoting solver leaves out.

    Bullet's multibody MLCP (pybullet's Dantzig solver, the soft hand's) solves each contact's
    normal and two lateral friction rows, not its torsional row: spinning friction acts only in
    the steps where the solve falls back to PGS. A pad touching a face on one point then resists
    no twist at all, and a brick pinched on one point per side turns freely about the pinch
    (``hand_validation.wrist_turn``). This restores the row as PGS would solve it: every pad link
    touching a movable body resists twisting about the contact normal up to ``spinning`` (m) times
    its normal force, as an elastic-plastic (bristle) torque: ``stiffness`` (N m/rad) on the pair's
    accumulated relative twist, damped at ``damping_ratio`` against the body's inertia about the
    normal, capped at the patch's slip torque. The spring and damper are integrated backward
    (Euler, against that inertia shared among the body's pads), with the body's other loads taken
    from its spin's change over the last step, so that the torque is exact at rest under steady
    loads. Normal forces are the last step's; equal and opposite torques (world frame, N m) go to
    the pad's link. The pads' spins come from the body's cached link states, current only where
    the caller refreshes them after each step (``RobotWorld.step`` and ``hand_rig.Rig.step`` do;
    ``bodies.link_pose``).
    """

    def __init__(
        self,
        client,
        body: int,
        links,
        spinning: float,
        stiffness: float,
        damping_ratio: float,
    ):
        if spinning < 0 or stiffness <= 0 or damping_ratio < 0:
            raise ValueError(
                f"PatchTorsion needs spinning >= 0 m, stiffness > 0 N m/rad and damping_ratio >= 0, "
                f"got {spinning}, {stiffness}, {damping_ratio}"
            )
        self.client, self.body = client, body
        self.links = frozenset(int(j) for j in links)
        self.spinning, self.stiffness, self.damping_ratio = spinning, stiffness, damping_ratio
        #: (pad link, body) -> (accumulated relative twist about the normal rad, relative spin
        #: rad/s, torque applied on the body N m) at the last step
        self.state: dict[tuple[int, int], tuple[float, float, float]] = {}
        self._inertia: dict[int, tuple | None] = {}  # body -> principal moments, or None
        self._world = client.WORLD_FRAME
        # pybullet's functions bound once (``before_step`` runs every physics step, and a client
        # attribute is a new callable each time it is read).
        self._contacts = functools.partial(client.getContactPoints, bodyA=body)
        self._link_states = client.getLinkStates
        self._base_velocity = client.getBaseVelocity
        self._base_pose = client.getBasePositionAndOrientation
        self._matrix = client.getMatrixFromQuaternion
        self._torque = client.applyExternalTorque

    def _principal_inertia(self, other: int):
        """A movable body's principal moments (kg m^2) about its centre of mass; None if static."""
        if other not in self._inertia:
            info = self.client.getDynamicsInfo(other, -1)
            self._inertia[other] = tuple(map(float, info[2])) if info[0] > 0 else None
        return self._inertia[other]

    def _pads(self) -> dict:
        """(pad link, body) -> [normal force N, force-weighted normal on the body] of every pad link
        pressing on a movable body, from the last step's contact points."""
        pads: dict[tuple[int, int], list] = {}
        for pt in self._contacts():
            link, other, force = pt[3], pt[2], pt[9]
            if force > 0.0 and link in self.links and other != self.body:
                if self._principal_inertia(other) is None:
                    continue
                n = pt[7]
                acc = pads.setdefault((link, other), [0.0, 0.0, 0.0, 0.0])
                acc[0] += force
                acc[1] += force * n[0]
                acc[2] += force * n[1]
                acc[3] += force * n[2]
        return pads

    def before_step(self, dt: float) -> None:
        """Apply this step's patch torques to the pads and the bodies they press on. Plain floats
        throughout: it runs every physics step, and numpy's per-call cost on 3-vectors would
        dominate it."""
        k, zeta = self.stiffness, self.damping_ratio
        state, self.state = self.state, {}  # a pair that lost contact starts afresh
        pads = self._pads()
        if not pads:
            return
        sharing: dict[int, int] = {}
        for _, other in pads:
            sharing[other] = sharing.get(other, 0) + 1
        # The pads' own spin: links in one call (pybullet's getLinkStates takes no base, -1).
        links = sorted({link for link, _ in pads if link >= 0})
        states = self._link_states(self.body, links, computeLinkVelocity=1) if links else []
        spin_of_link = {link: s[7] for link, s in zip(links, states)}
        if any(link < 0 for link, _ in pads):
            spin_of_link[-1] = self._base_velocity(self.body)[1]
        body_state = {}
        matrix, base_pose, base_velocity = self._matrix, self._base_pose, self._base_velocity
        for other in sharing:
            R = matrix(base_pose(other)[1])
            body_state[other] = (R, base_velocity(other)[1])
        on_body = {other: [0.0, 0.0, 0.0] for other in sharing}
        apply_torque, world = self._torque, self._world
        for (link, other), (force, nx, ny, nz) in pads.items():
            norm = math.sqrt(nx * nx + ny * ny + nz * nz)
            nx, ny, nz = nx / norm, ny / norm, nz / norm
            R, w = body_state[other]
            # The normal in the body's principal frame (R's columns are its axes in the world).
            lx = R[0] * nx + R[3] * ny + R[6] * nz
            ly = R[1] * nx + R[4] * ny + R[7] * nz
            lz = R[2] * nx + R[5] * ny + R[8] * nz
            I = self._inertia[other]
            inertia_n = (I[0] * lx * lx + I[1] * ly * ly + I[2] * lz * lz) / sharing[other]
            wl = spin_of_link[link]
            spin = (w[0] - wl[0]) * nx + (w[1] - wl[1]) * ny + (w[2] - wl[2]) * nz
            damping = 2.0 * zeta * math.sqrt(k * inertia_n)
            # The twist so far: the last step's measured spin added (a new contact starts at 0);
            # the other loads on this pad's share of the body, from how its spin changed over the
            # last step under the torque applied then.
            key = (link, other)
            if key in state:
                phi, spin_before, torque_before = state[key]
                phi += spin * dt
                others = inertia_n * (spin - spin_before) / dt - torque_before
            else:
                phi, others = 0.0, 0.0
            # Backward Euler against the pad's share of the inertia: the torque over the coming
            # step, given the twist and spin it leaves behind (exact at rest under steady loads).
            lag = damping + k * dt
            torque = -(k * phi + lag * (spin + others * dt / inertia_n)) / (
                1.0 + lag * dt / inertia_n
            )
            cap = self.spinning * force
            if abs(torque) > cap:  # the patch slips: Coulomb's torque, the bristle at its limit
                torque = math.copysign(cap, torque)
                phi = -torque / k
            self.state[key] = (phi, spin, torque)
            acc = on_body[other]
            acc[0] += torque * nx
            acc[1] += torque * ny
            acc[2] += torque * nz
            apply_torque(self.body, link, [-torque * nx, -torque * ny, -torque * nz], world)
        for other, tau in on_body.items():
            apply_torque(other, -1, tau, world)
