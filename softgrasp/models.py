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
    ``rests`` are the rotations R (3x3, O to a resting frame with z up) of the poses the object may
    rest in on a table (identity first: the file's own z up); None = computed from the mesh
    (``stable_rests``) when first asked for (``resting_rotations``).
    """

    name: str
    vertices: np.ndarray
    triangles: np.ndarray
    symmetries: list[np.ndarray] = field(default_factory=lambda: [np.eye(4)])
    primitives: list[Primitive] | None = None
    rests: list[np.ndarray] | None = None

    def resting_rotations(self) -> list[np.ndarray]:
        """``rests``, computed from the convex hull when not given (see ``stable_rests``)."""
        if self.rests is None:
            from scipy.spatial import ConvexHull

            hull = ConvexHull(self.vertices)  # one hull for both
            self.rests = stable_rests(
                self.vertices, self.rest_centre(hull), self.symmetries, hull=hull
            )
        return self.rests

    def rest_centre(self, hull=None) -> np.ndarray:
        """The centre of mass the resting poses are judged by (3,), metres: the solid's when the mesh
        is closed and outward (its volume positive and at most its hull's), else that of the convex
        hull (an open scan's signed volume means nothing). ``hull``: the vertices' ``ConvexHull``,
        when already computed."""
        from scipy.spatial import ConvexHull

        tri = self.vertices[self.triangles]
        vol = np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])).sum() / 6.0
        hull = hull if hull is not None else ConvexHull(self.vertices)
        if 0.2 * hull.volume < vol <= 1.001 * hull.volume:
            return self.centre_of_mass()
        h = hull.points[hull.simplices]
        c0 = hull.points[hull.vertices].mean(axis=0)
        v = np.einsum("ij,ij->i", h[:, 0] - c0, np.cross(h[:, 1] - c0, h[:, 2] - c0)) / 6.0
        return (
            c0 + (np.abs(v)[:, None] * (h.sum(axis=1) - 3 * c0) / 4.0).sum(axis=0) / np.abs(v).sum()
        )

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


#: Resting faces kept per model (the largest first), and the smallest share of the hull's area a
#: resting face must have: a sliver face that the centre of mass barely falls inside is no pose an
#: object placed on a table keeps.
MAX_RESTS = 6
MIN_REST_AREA_SHARE = 0.03
#: Hull facets whose normals differ by less than this (rad) and whose planes lie within
#: ``FACE_OFFSET_TOL`` of the object's size of each other are one face (a scanned face is no plane).
FACE_ANGLE_TOL = np.radians(10.0)
FACE_OFFSET_TOL = 0.03


def rotation_to_z_down(n: np.ndarray) -> np.ndarray:
    """A rotation R (3x3) taking the unit vector ``n`` to -z (the face with outward normal n then
    lies on the table), by the shortest turn."""
    n = n / np.linalg.norm(n)
    target = np.array([0.0, 0.0, -1.0])
    axis = np.cross(n, target)
    s, c = np.linalg.norm(axis), float(n @ target)
    if s < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    k = axis / s
    Kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + s * Kx + (1 - c) * Kx @ Kx


def stable_rests(
    vertices: np.ndarray,
    com: np.ndarray,
    symmetries=(),
    max_rests: int = MAX_RESTS,
    min_area_share: float = MIN_REST_AREA_SHARE,
    hull=None,
) -> list[np.ndarray]:
    """Rotations R (3x3, O to a frame whose z is up) of the poses a rigid object rests in on a plane:
    the faces of its convex hull (``scipy.spatial.ConvexHull``, coplanar facets merged) whose centre
    of mass ``com`` projects inside the face, the face then down. The identity (the file's z up) comes
    first whether or not it is one of them; then the others by face area, largest first, at most
    ``max_rests`` in all, without poses that a symmetry maps onto one already kept. ``hull``: the
    vertices' ``ConvexHull``, when already computed."""
    from scipy.spatial import ConvexHull

    if hull is None:
        hull = ConvexHull(np.asarray(vertices, dtype=float))
    normals, offsets = hull.equations[:, :3], hull.equations[:, 3]
    tri = hull.points[hull.simplices]
    areas = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    size = np.ptp(hull.points, axis=0).max()
    faces: list[tuple[np.ndarray, np.ndarray]] = []
    free = np.ones(len(areas), dtype=bool)
    cos_tol = np.cos(FACE_ANGLE_TOL)
    for i in np.argsort(-areas):  # the largest free facet gathers the free ones in its plane
        if not free[i]:
            continue
        members = (
            free
            & (normals @ normals[i] > cos_tol)
            & (np.abs(offsets - offsets[i]) < FACE_OFFSET_TOL * size)
        )
        free &= ~members
        faces.append((normals[i], np.flatnonzero(members)))
    total = areas.sum()
    found = []
    for n, members in faces:
        area = areas[members].sum()
        if area < min_area_share * total:
            continue
        R = rotation_to_z_down(n)
        poly = (tri[members].reshape(-1, 3) @ R.T)[:, :2]
        c = (R @ com)[:2]
        try:
            ring = poly[ConvexHull(poly).vertices]
        except Exception:  # degenerate face
            continue
        edges = np.roll(ring, -1, axis=0) - ring
        inside = np.all(edges[:, 0] * (c[1] - ring[:, 1]) - edges[:, 1] * (c[0] - ring[:, 0]) > 0)
        if inside:
            found.append((area, R))
    out = [np.eye(3)]
    for _, R in sorted(found, key=lambda f: -f[0]):
        if len(out) >= max_rests:
            break
        if not any(_same_rest(R, Q, symmetries) for Q in out):
            out.append(R)
    return out


def _same_rest(R: np.ndarray, Q: np.ndarray, symmetries, tol: float = np.radians(15.0)) -> bool:
    """Whether the resting poses R and Q (3x3) put the same direction of O up, up to a symmetry."""
    up_R = R[2]  # the object-frame direction R turns to +z
    for S in list(symmetries) or [np.eye(4)]:
        up_Q = Q[2] @ S[:3, :3].T
        if np.arccos(np.clip(up_R @ up_Q, -1, 1)) < tol:
            return True
    return False


def brick_model(d: BrickDims = BRICK, name: str | None = None) -> Model:
    """The procedural Duplo-compatible brick, symmetric under a half turn about z."""
    vertices, triangles = _brick_mesh(d)
    return Model(
        name or f"duplo_{d.n_y}x{d.n_x}",
        vertices,
        triangles,
        symmetries=[np.eye(4), se3(rot_z(np.pi))],
        primitives=brick_primitives(d),
        rests=[np.eye(3)],  # the task puts the blocks on the table studs up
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
