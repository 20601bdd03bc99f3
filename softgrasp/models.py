"""Object models: the procedural stud-and-tube brick and user meshes.

A model lives in its own frame O, metres. The brick's origin is the centre of its body
(studs excluded), z up through the studs, x along its length; its symmetry is the
half turn about z. One description of the brick, a list of primitives, feeds both the
watertight render/ICP mesh (CSG with manifold3d) and the physics collision shapes.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from pathlib import Path

import manifold3d as m3
import numpy as np
import open3d as o3d

from .errors import InputError
from .geometry import rot_z, se3
from .params import BRICK, BrickDims


@dataclass(frozen=True)
class Primitive:
    """A box (``size`` = full extents) or a z-aligned cylinder (``size`` = (radius, radius, length)),
    centred at ``centre`` in the object frame, metres."""

    kind: str
    size: tuple[float, float, float]
    centre: tuple[float, float, float]


def brick_primitives(d: BrickDims = BRICK) -> list[Primitive]:
    """Solid parts of the brick: top plate, four walls, studs, and (solid) tubes, the tubes
    ``tube_recess`` shorter than the walls at their lower end."""
    h, L, W, t = d.height, d.length, d.width, d.top_thickness
    wall_h = h - t
    wall_z = -t / 2
    wx, wy = d.wall_thickness_x, d.wall_thickness_y
    parts = [
        Primitive("box", (L, W, t), (0.0, 0.0, h / 2 - t / 2)),
        Primitive("box", (wx, W, wall_h), (L / 2 - wx / 2, 0.0, wall_z)),
        Primitive("box", (wx, W, wall_h), (-L / 2 + wx / 2, 0.0, wall_z)),
        Primitive("box", (L - 2 * wx, wy, wall_h), (0.0, W / 2 - wy / 2, wall_z)),
        Primitive("box", (L - 2 * wx, wy, wall_h), (0.0, -W / 2 + wy / 2, wall_z)),
    ]
    for x, y in d.stud_centres:
        parts.append(
            Primitive(
                "cylinder",
                (d.stud_radius, d.stud_radius, d.stud_height),
                (x, y, h / 2 + d.stud_height / 2),
            )
        )
    for x, y in d.tube_centres:
        parts.append(
            Primitive(
                "cylinder",
                (d.tube_outer_radius, d.tube_outer_radius, wall_h - d.tube_recess),
                (x, y, wall_z + d.tube_recess / 2),
            )
        )
    return parts


def _brick_mesh(d: BrickDims, segments: int = 32) -> tuple[np.ndarray, np.ndarray]:
    """Watertight triangle mesh of the brick (hollow tubes, open cavity below), by CSG."""

    def solid(p: Primitive) -> m3.Manifold:
        if p.kind == "box":
            return m3.Manifold.cube(list(p.size), center=True).translate(list(p.centre))
        r, _, length = p.size
        return m3.Manifold.cylinder(
            length, r, r, circular_segments=segments, center=True
        ).translate(list(p.centre))

    body = m3.Manifold.batch_boolean([solid(p) for p in brick_primitives(d)], m3.OpType.Add)
    bores = [
        solid(
            Primitive(
                "cylinder",
                (d.tube_inner_radius, d.tube_inner_radius, d.height),
                (x, y, -d.top_thickness - 1e-4),
            )
        )
        for x, y in d.tube_centres
    ]
    if bores:
        body = body - m3.Manifold.batch_boolean(bores, m3.OpType.Add)
    mesh = body.to_mesh()
    return np.asarray(mesh.vert_properties[:, :3], dtype=float), np.asarray(
        mesh.tri_verts, dtype=np.int64
    )


@dataclass
class Model:
    """A rigid object model in its frame O (metres): a triangle mesh and its symmetries.

    ``symmetries`` are object-frame transforms S under which the shape is unchanged
    (identity first). ``primitives`` is set for procedural models that physics can use.
    """

    name: str
    vertices: np.ndarray
    triangles: np.ndarray
    symmetries: list[np.ndarray] = field(default_factory=lambda: [np.eye(4)])
    primitives: list[Primitive] | None = None

    @property
    def extent(self) -> np.ndarray:
        """Axis-aligned size (3,) in metres."""
        return self.vertices.max(axis=0) - self.vertices.min(axis=0)

    def centre_of_mass(self) -> np.ndarray:
        """Centre of mass (3,) of the solid the closed mesh bounds, uniform density, metres."""
        tri = self.vertices[self.triangles]
        vol = np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])) / 6.0
        if abs(vol.sum()) < 1e-15:
            return tri.reshape(-1, 3).mean(axis=0)
        return (vol[:, None] * tri.sum(axis=1) / 4.0).sum(axis=0) / vol.sum()

    def to_open3d(self):
        """The mesh as an ``open3d.geometry.TriangleMesh`` with vertex normals."""
        mesh = o3d.geometry.TriangleMesh(
            o3d.utility.Vector3dVector(self.vertices),
            o3d.utility.Vector3iVector(self.triangles.astype(np.int32)),
        )
        mesh.compute_vertex_normals()
        return mesh

    def sample_surface(self, n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """n points (N, 3) and outward normals (N, 3) uniformly on the surface, object frame."""
        rng = np.random.default_rng(seed)
        tri = self.vertices[self.triangles]
        cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        area = np.linalg.norm(cross, axis=1)
        idx = rng.choice(len(tri), size=n, p=area / area.sum())
        u, v = rng.random((2, n))
        flip = u + v > 1
        u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
        t = tri[idx]
        points = t[:, 0] + u[:, None] * (t[:, 1] - t[:, 0]) + v[:, None] * (t[:, 2] - t[:, 0])
        normals = cross[idx] / area[idx, None]
        return points, normals


def brick_model(d: BrickDims = BRICK, name: str | None = None) -> Model:
    """The procedural Duplo-compatible brick, symmetric under a half turn about z."""
    vertices, triangles = _brick_mesh(d)
    return Model(
        name or f"duplo_{d.n_y}x{d.n_x}",
        vertices,
        triangles,
        symmetries=[np.eye(4), se3(rot_z(np.pi))],
        primitives=brick_primitives(d),
    )


#: Procedural models by name.
BUILTIN_MODELS = {
    "duplo_2x4": lambda: brick_model(BRICK),
    "duplo_2x2": lambda: brick_model(BrickDims(n_x=2, length=0.0317), "duplo_2x2"),
}

#: Extents outside this range (metres) suggest a unit mistake (a mesh in millimetres).
PLAUSIBLE_EXTENT = (0.005, 1.0)


def load_model(name_or_path: str | Path, scale: float = 1.0) -> Model:
    """A built-in model by name (see ``BUILTIN_MODELS``) or a PLY/OBJ/STL mesh file.

    ``scale`` multiplies the vertices (0.001 for a mesh in millimetres). Warns when the
    result's extent is not a plausible tabletop object size in metres.
    """
    if not scale > 0:
        raise InputError(f"model scale must be positive, got {scale}")
    key = str(name_or_path)
    if key in BUILTIN_MODELS:
        model = BUILTIN_MODELS[key]()
    else:
        model = _load_mesh_file(Path(key))
    if scale != 1.0:
        model.vertices = model.vertices * scale
        model.symmetries = [se3(S[:3, :3], S[:3, 3] * scale) for S in model.symmetries]
        model.primitives = None
    size = float(model.extent.max())
    if not PLAUSIBLE_EXTENT[0] <= size <= PLAUSIBLE_EXTENT[1]:
        warnings.warn(
            f"model {model.name!r} is {size:.4g} m across: is it in millimetres? "
            f"pass a scale (--model-scale 0.001)",
            stacklevel=2,
        )
    return model


def _load_mesh_file(path: Path) -> Model:
    if not path.exists():
        raise FileNotFoundError(
            f"model {str(path)!r} is neither a built-in model "
            f"({', '.join(BUILTIN_MODELS)}) nor an existing mesh file"
        )
    if path.suffix.lower() not in {".ply", ".obj", ".stl", ".off", ".gltf", ".glb"}:
        raise InputError(
            f"model file {path} has unsupported extension {path.suffix!r} "
            f"(use PLY, OBJ, STL, OFF or glTF)"
        )
    mesh = o3d.io.read_triangle_mesh(str(path))
    if len(mesh.triangles) == 0:
        raise InputError(f"model file {path} holds no triangles (not a mesh, or unreadable)")
    return Model(
        path.stem,
        np.asarray(mesh.vertices, dtype=float),
        np.asarray(mesh.triangles, dtype=np.int64),
    )
