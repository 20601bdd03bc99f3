"""The physics engine's settings (time step, solver iterations, when a body is at rest)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class PhysicsParams:
    """Simulation settings that keep stacked contacts stable (Bullet defaults tightened)."""

    gravity: float = 9.81
    time_step: float = 1.0 / 240.0  # pybullet's default step
    solver_iterations: int = 50
    settle_speed: float = 1e-3  # m/s (and rad/s): a body below this is at rest
    settle_max_steps: int = 480  # 2 s of simulated time at most


PHYSICS = PhysicsParams()
