"""A tabletop scene with the robot: the Baxter-like arm carrying the soft hand or the hard gripper.

``TabletopScene.reset`` rebuilds the world with ``resetSimulation``, so ``RobotWorld`` reloads
the arm after every reset. Motions are joint-space paths the arm's servo follows while the
simulation steps; the hand's controller runs before every step. Poses are world frame, metres.
"""

from __future__ import annotations

import time
from bisect import bisect_left
from contextlib import contextmanager
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..camera import look_at
from ..params import ARM, GRASP, ArmParams
from .arm import Arm, MoveError
from .bodies import ROBOT_GROUP, link_frame_refresher
from .hands import configure_physics, hand_parameters
from .scene import TabletopScene, grasp_keep_clear


class ArmCollision(RuntimeError):
    """Two arms of the robot touched (``RobotWorld`` with several arms checks every few steps)."""


class RobotWorld(TabletopScene):
    """``TabletopScene`` plus an ``Arm`` (``.arm``, its hand ``.arm.hand``) at its home pose.

    ``hand`` is "soft" or "hard" (``hand_params`` replaces its default parameters);
    ``joint_offsets`` the arm's encoder error (None: the fixed robot's default), ``arm_fixed`` its
    whole fixed error (``sim.arm.FixedError``; None: the fixed robot's), ``move_seed`` seeds the
    changing part of its error (``sim.arm.MoveError``; None: none). Random bricks
    keep clear of the open hand at each other's grasps (``scene.grasp_keep_clear``: the robot may
    pick any of them). Other arguments as for ``TabletopScene``.

    ``arms`` (name -> ``ArmParams``), if given, loads several arms instead of the one of
    ``arm_params`` (the dual-arm scene: ``sim.dual_arm.side_arms``), each with its own fixed error
    (from its params' seed, or ``arm_fixed`` for all) and per-move error stream; ``.arms`` holds
    them by name, ``.arm`` is the one the motions move (the first; ``using`` switches it), and
    every physics step runs every hand's controller.
    """

    def __init__(
        self,
        hand: str = "soft",
        seed: int = 0,
        n_blocks: int = 2,
        poses=None,
        joint_offsets=None,
        arm_params: ArmParams = ARM,
        arm_fixed=None,
        move_seed: int | None = None,
        gui: bool = False,
        hand_params=None,
        arms: dict[str, ArmParams] | None = None,
        **kwargs,
    ):
        self.hand_kind = hand
        self.hand_params = hand_params
        self.joint_offsets = joint_offsets
        self.arm_fixed, self.move_seed = arm_fixed, move_seed
        self.arm_params = arm_params
        self.arm_layout = {"arm": arm_params} if arms is None else dict(arms)
        self.gui = gui
        self.sim_time = 0.0
        kwargs.setdefault("keep_clear", grasp_keep_clear())
        super().__init__(seed=seed, n_blocks=n_blocks, poses=poses, gui=gui, **kwargs)

    def reset(self, poses) -> None:
        """Rebuild table and bricks (settled), then load the arm at home, stepping as its hand is
        validated at (``time_step``, ``solver_iterations``, ``constraint_solver`` of its parameters)."""
        super().reset(poses)
        configure_physics(self.client, hand_parameters(self.hand_kind, self.hand_params))
        self.arms = {
            name: Arm(
                self.client,
                self.hand_kind,
                p,
                self.joint_offsets,
                hand_params=self.hand_params,
                fixed=self.arm_fixed,
                moves=None if self.move_seed is None else MoveError(self.move_seed, p),
                collision_group=ROBOT_GROUP << k,
            )
            for k, (name, p) in enumerate(self.arm_layout.items())
        }
        self.arm = next(iter(self.arms.values()))
        self.sim_time = 0.0
        # Looked up once: ``step`` runs every physics step (a client attribute is a new callable each
        # time it is read).
        self._step_simulation = self.client.stepSimulation
        self._controllers = [a.hand.before_step for a in self.arms.values()]
        self._refreshers = [
            link_frame_refresher(self.client, a.body, a.tool_link) for a in self.arms.values()
        ]
        for refresh in self._refreshers:
            refresh()
        bodies = [a.body for a in self.arms.values()]
        self._arm_pairs = [(a, b) for i, a in enumerate(bodies) for b in bodies[i + 1 :]]
        self._steps_since_check = 0

    def _check_arms(self, every: int = 8) -> None:
        """Every ``every`` steps: raise ``ArmCollision`` if two arms touch (a robot's collision
        detection stops it there)."""
        self._steps_since_check += 1
        if self._steps_since_check < every:
            return
        self._steps_since_check = 0
        names = {a.body: name for name, a in self.arms.items()}
        for a, b in self._arm_pairs:
            touch = self.client.getContactPoints(bodyA=a, bodyB=b)
            if touch:
                links = sorted({(pt[3], pt[4]) for pt in touch})
                raise ArmCollision(
                    f"the {names[a]} and {names[b]} arms touched (links {links}: -1 is the base, "
                    f"0-6 the arm's, higher the hand's)"
                )

    @contextmanager
    def using(self, name: str):
        """Within the block, motions move the arm ``name`` (of ``.arms``); the others hold."""
        if name not in self.arms:
            raise ValueError(f"no arm {name!r} in this world: it has {', '.join(self.arms)}")
        before, self.arm = self.arm, self.arms[name]
        try:
            yield self.arm
        finally:
            self.arm = before

    @cached_property
    def dt(self) -> float:
        """The physics step, s: the one the hand is validated at."""
        return hand_parameters(self.hand_kind, self.hand_params).time_step

    def step(self, n: int = 1) -> None:
        """Advance n physics steps, running the hand's controller before each and refreshing the
        arm's link frames after each (so that reading the true tool pose between steps, as scoring
        and probes do, leaves the simulation as it is: ``bodies.link_pose``)."""
        step, dt = self._step_simulation, self.dt
        controllers, refreshers = self._controllers, self._refreshers
        for _ in range(n):
            for control in controllers:
                control(dt)
            step()
            for refresh in refreshers:
                refresh()
            if self._arm_pairs:
                self._check_arms()
            self.sim_time += dt
            if self.gui:
                time.sleep(dt)

    def wait(self, seconds: float) -> None:
        """Hold the current commands for ``seconds`` of simulated time."""
        self.step(max(1, int(round(seconds / self.dt))))

    def wait_until_still(
        self,
        max_seconds: float,
        bodies=(),
        links=(),
        min_seconds: float = 0.0,
        every: int = 4,
        watch=None,
    ) -> float:
        """Hold the current commands until the watched bodies are at rest, at most ``max_seconds``
        of simulated time; returns the time held (s).

        At rest: every base in ``bodies`` and every link of the arm in ``links`` moving slower than
        ``GraspParams.rest_speed`` (m/s) and turning slower than ``GraspParams.rest_spin`` (rad/s)
        at every check (one per ``every`` steps) over the last ``GraspParams.rest_window`` s, and
        at least ``min_seconds`` held. ``watch()``, if given, is called at every check."""
        n_max = max(1, int(round(max_seconds / self.dt)))
        n_min = int(round(min_seconds / self.dt))
        window = max(1, int(round(GRASP.rest_window / self.dt)))
        c, body, links = self.client, self.arm.body, list(links)
        v_max, w_max = GRASP.rest_speed, GRASP.rest_spin
        still_since = 0
        for k in range(1, n_max + 1):
            self.step()
            if k % every and k < n_max:
                continue
            if watch is not None:
                watch()
            vel = [c.getBaseVelocity(b) for b in bodies]
            if links:
                vel += [(s[6], s[7]) for s in c.getLinkStates(body, links, computeLinkVelocity=1)]
            moving = any(
                v[0] ** 2 + v[1] ** 2 + v[2] ** 2 > v_max**2
                or w[0] ** 2 + w[1] ** 2 + w[2] ** 2 > w_max**2
                for v, w in vel
            )
            if moving:
                still_since = k
            elif k - still_since >= window and k >= n_min:
                return k * self.dt
        return n_max * self.dt

    def closeup(
        self,
        target,
        azimuth_deg: float = -90.0,
        elevation_deg: float = 10.0,
        distance: float = 0.30,
        rng: np.random.Generator | None = None,
    ):
        """A noise-free frame from a camera ``distance`` m from world point ``target``, at the given
        azimuth (about z, from x) and elevation, looking at it: for pictures, not for perception."""
        az, el = np.radians(azimuth_deg), np.radians(elevation_deg)
        target = np.asarray(target, dtype=float)
        eye = target + distance * np.array(
            [np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)]
        )
        camera = self.camera.with_pose(look_at(eye, target))
        return camera.render(
            self.client, noise="none", rng=rng if rng is not None else np.random.default_rng(0)
        )

    def follow(
        self, path: list[np.ndarray], times: np.ndarray, stop=None, check_every: int = 4
    ) -> bool:
        """Servo the arm along joint waypoints ``path`` at the nominal arrival ``times`` (s, increasing:
        constant cruise speed), re-timed so the move speeds up and slows down over
        ``ArmParams.ramp_time`` (``Trapezoid``); joint positions interpolated linearly, with
        feed-forward joint speeds. A guarded move: ``stop()``, asked every ``check_every`` steps,
        halts the arm where it is when it returns True. Returns whether the path ran to its end."""
        qs = np.asarray(path, dtype=float)
        tau = np.asarray(times, dtype=float)
        # Per segment i: the joint speeds (qs[i+1] - qs[i]) / (tau[i+1] - tau[i]).
        speeds = (qs[1:] - qs[:-1]) / (tau[1:] - tau[:-1])[:, None]
        arrivals, last = tau.tolist(), len(tau) - 2
        profile = Trapezoid(float(tau[-1]), self.arm.params.ramp_time)
        duration, dt, command, step = profile.duration, self.dt, self.arm.command, self.step
        n = max(1, int(np.ceil(duration / dt)))
        # Per step in plain floats: the same operations as on the arrays, without numpy's
        # per-call cost on 7-vectors.
        waypoints, speeds = qs.tolist(), speeds.tolist()
        self.arm.begin_move(qs[-1])  # the arm's changing error of this move (``sim.arm.MoveError``)
        nominal = max(float(tau[-1]), 1e-9)
        for k in range(1, n + 1):
            s, rate = profile.at(min(k * dt, duration))
            i = min(max(bisect_left(arrivals, s) - 1, 0), last)
            dq, ds = speeds[i], s - arrivals[i]
            command(
                [qj + ds * vj for qj, vj in zip(waypoints[i], dq)],
                [vj * rate for vj in dq] if k < n else None,
                min(s / nominal, 1.0),
            )
            step()
            if stop is not None and k % check_every == 0 and stop():
                self.arm.hold()
                return False
        self.arm.command(qs[-1])
        return True

    def guarded_line(
        self,
        X_to: np.ndarray,
        speed: float,
        force: float | None = ARM.guard_force,
        on_check=None,
    ) -> bool | None:
        """Move E on a straight line to ``X_to`` (as the robot believes it: FK of its encoders) at
        ``speed`` m/s, a guarded move: it stops where the wrist force has risen ``force`` N above
        its value in free air (None: never stops). ``on_check()``, if given, is called at every
        check of the force (an observer: it cannot stop the move). True if it ran to its end, False
        if it stopped, None if the line is out of reach."""
        arm = self.arm
        line = arm.plan_line(X_to, arm.measured_q(), step=0.005)
        if line is None:
            return None
        if force is None:
            return self.follow(line, arm.path_times(line, speed), stop=observer(on_check))
        free_air = arm.wrist_force()

        def pressed() -> bool:
            if on_check is not None:
                on_check()
            return bool(np.linalg.norm(arm.wrist_force() - free_air) > force)

        return self.follow(line, arm.path_times(line, speed), stop=pressed)


def observer(on_check):
    """A ``follow`` stop test that calls ``on_check()`` (if given) and never stops the move."""
    if on_check is None:
        return None

    def never() -> bool:
        on_check()
        return False

    return never


@dataclass(frozen=True)
class Trapezoid:
    """A trapezoidal-profile move of ``nominal`` s at cruise speed that ramps up and down over
    ``ramp`` s (a triangle, below cruise speed, when the move is shorter than the ramp)."""

    nominal: float
    ramp: float

    @cached_property
    def peak(self) -> float:
        """Top speed as a fraction of the cruise speed."""
        return (
            min(1.0, float(np.sqrt(self.nominal / self.ramp)))
            if self.ramp > 0 and self.nominal > 0
            else 1.0
        )

    @cached_property
    def duration(self) -> float:
        """Duration of the move, s."""
        if self.nominal <= 0.0:
            return 0.0
        return self.peak * self.ramp + self.nominal / self.peak

    def at(self, t: float) -> tuple[float, float]:
        """Progress at time t (s), in nominal seconds (0 .. ``nominal``), and its rate (nominal
        seconds per second, 1 at cruise speed)."""
        if self.ramp <= 0.0 or self.nominal <= 0.0:
            return min(t, self.nominal), 1.0
        peak, total = self.peak, self.duration
        t_acc = peak * self.ramp
        t = min(max(float(t), 0.0), total)
        if t < t_acc:
            return t * t / (2 * self.ramp), t / self.ramp
        if t <= total - t_acc:
            return peak * t_acc / 2 + peak * (t - t_acc), peak
        u = total - t
        return self.nominal - u * u / (2 * self.ramp), u / self.ramp
