"""The bricks and what they stand on: the Duplo-compatible 2x4 brick, the stud clutch between
two bricks, the table, and the colours blocks are drawn in."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class BrickDims:
    """A Duplo-compatible 2x4 stud-and-tube brick, metres.

    Duplo is the LEGO system scaled by two in the horizontal directions (Duplo studs
    clutch LEGO bricks). LEGO system dimensions: stud pitch 8.0 mm, stud diameter
    4.8 mm, stud height 1.7 mm, brick height 9.6 mm, 2-stud width 15.8 mm, tube outer
    diameter 6.51 mm (published LEGO design drawings, e.g. "LEGO dimensions",
    brickset/bricklink references). Duplo measured: 2x4 body 63.7 x 31.7 x 19.2 mm,
    stud pitch 16 mm, stud diameter 9.6 mm, stud height about 4.5 mm, wall about
    1.6 mm thick.
    """

    pitch: float = 0.016
    n_x: int = 4
    n_y: int = 2
    length: float = 0.0637  # along x
    width: float = 0.0317  # along y
    height: float = 0.0192  # body, without studs
    stud_radius: float = 0.0048
    stud_height: float = 0.0045
    top_thickness: float = 0.0016  # the plate the studs stand on
    # The cavity below is sized by the studs it takes: a stud clears the inner wall by
    # ``wall_clearance`` and the tubes by ``tube_clearance`` (LEGO's design drawings:
    # tubes touch the four studs around them, walls leave a few tenths of a millimetre).
    wall_clearance: float = 0.0002
    tube_clearance: float = 0.00005
    tube_inner_radius: float = 0.0048
    # The tubes end this far above the walls' lower edge: Duplo's patent makes them "slightly
    # shorter than the height of the sidewalls" so that a LEGO brick's studs can couple to the
    # underside (described at brickarchive.org/2018/01/duplo), so at least a LEGO stud's 1.7 mm.
    # A brick on the table stands on its walls alone.
    tube_recess: float = 0.0017
    mass: float = 0.016  # kg, a Duplo 2x4 weighs about 15-17 g (kitchen-scale measurement)
    lateral_friction: float = 0.5  # ABS on ABS, static friction 0.4-0.5 (engineering tables)
    # Bullet multiplies the two bodies' spinning-friction coefficients (m: torque about the contact
    # normal per newton of normal force). The brick carries this factor so that a hand can set its
    # pair coefficient (``SoftHandParams.spinning_friction``); brick on brick it gives 1e-6 m, the
    # negligible patch of rigid ABS contacts (more, 1e-4 m, already keeps a brick 1.5 mm off from
    # sliding onto the studs); the table keeps Bullet's 0.
    spinning_factor: float = 1e-6

    @property
    def wall_thickness_x(self) -> float:
        """End walls (normal to x), sized so the outer studs clear them by ``wall_clearance``."""
        return self.length / 2 - (
            self.n_x * self.pitch / 2 - self.pitch / 2 + self.stud_radius + self.wall_clearance
        )

    @property
    def wall_thickness_y(self) -> float:
        """Side walls (normal to y), sized like the end walls."""
        return self.width / 2 - (
            self.n_y * self.pitch / 2 - self.pitch / 2 + self.stud_radius + self.wall_clearance
        )

    @property
    def tube_outer_radius(self) -> float:
        """A tube sits between four studs: pitch*sqrt(2)/2 - stud radius - clearance."""
        return self.pitch * np.sqrt(2) / 2 - self.stud_radius - self.tube_clearance

    @property
    def stud_centres(self) -> np.ndarray:
        """(N, 2) stud centres in the brick frame (origin at the body's centre), metres."""
        xs = (np.arange(self.n_x) - (self.n_x - 1) / 2) * self.pitch
        ys = (np.arange(self.n_y) - (self.n_y - 1) / 2) * self.pitch
        return np.array([(x, y) for x in xs for y in ys])

    @property
    def tube_centres(self) -> np.ndarray:
        """(N, 2) centres of the tubes under the brick, between groups of four studs, metres."""
        xs = (np.arange(self.n_x - 1) - (self.n_x - 2) / 2) * self.pitch
        ys = (np.arange(self.n_y - 1) - (self.n_y - 2) / 2) * self.pitch
        return np.array([(x, y) for x in xs for y in ys])


@dataclass(frozen=True)
class ClutchParams:
    """The stud clutch between two bricks (``sim.clutch``).

    Contact decides whether the studs enter the cavity: a misaligned brick rests on the studs,
    4.5 mm too high. Once a brick is seated (fully down, level), the interference fit that holds
    real bricks is modelled by a fixed joint whose force is capped at ``holding_force``.
    No published pull-off force of a Duplo 2x4 pair was found; pulling one apart by hand takes
    roughly 5-15 N (our estimate). Lifting the assembly loads the joint with the lower brick's
    weight (0.16 N) and its inertia only, so outcomes are the same for any value above about 1 N.
    """

    seat_height_tol: float = (
        0.0004  # m: at most this far above fully seated (contact holds it at 0.0)
    )
    seat_tilt_tol_deg: float = 1.5  # relative tilt of the two bricks
    lattice_tol: float = 0.0015  # m: offset from a stud-lattice position
    yaw_tol_deg: float = 5.0  # relative yaw from a multiple of 180 deg
    holding_force: float = 10.0  # N
    release_distance: float = 0.002  # m: pulled this far from the engaged pose, the clutch lets go


@dataclass(frozen=True)
class TableParams:
    """The table the blocks stand on (a standard 75 cm desk), metres."""

    top_height: float = 0.75  # z of the table surface in W; desks are 72-76 cm
    centre_xy: tuple[float, float] = (0.80, 0.0)
    size_xy: tuple[float, float] = (0.80, 1.20)
    thickness: float = 0.04
    lateral_friction: float = 0.6  # laminated wood against ABS, about 0.5-0.7
    # Region where blocks are placed: (x_min, x_max, y_min, y_max) in W.
    workspace: tuple[float, float, float, float] = (0.60, 0.85, -0.20, 0.20)
    rgba: tuple[float, float, float, float] = (0.80, 0.78, 0.74, 1.0)  # light grey laminate


BRICK = BrickDims()
CLUTCH = ClutchParams()
TABLE = TableParams()

#: Colours (RGBA) blocks are drawn in, by name; the paper uses yellow and other Duplo colours.
BLOCK_COLOURS: dict[str, tuple[float, float, float, float]] = {
    "yellow": (0.98, 0.78, 0.05, 1.0),
    "red": (0.80, 0.08, 0.08, 1.0),
    "blue": (0.05, 0.30, 0.75, 1.0),
    "green": (0.10, 0.55, 0.20, 1.0),
}
