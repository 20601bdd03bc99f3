"""Model surfaces, the likelihood of a pose, and point-to-plane ICP (batched over many starts).

Frames: O the object, R the reference frame the points are in (world or camera), C the camera,
T the table (z along the plane normal). Poses are 4x4, lengths metres, angles radians.

Correspondences go from the observed points to the model surface, looked up in a distance grid
precomputed once per model in O, so the cost per ICP iteration is a few vectorized array operations
for all starts at once. Only the part of the model that can be seen from outside is used (the
"outer" surface, found by ray casting): for a model with one resting pose (the blocks) from the
upper hemisphere, so the open cavity under a brick and the tubes inside it never pull the pose; for
a mesh with several, from the whole sphere, one preparation every pose is a rotated view of.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import cv2
import numpy as np
import open3d as o3d
from scipy.ndimage import distance_transform_edt
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from ..geometry import invert, rot_z, se3, transform_points
from ..models import Model


@dataclass
class ModelSurface:
    """A model prepared for localization: outer-surface samples and normals in O, plus a grid in O
    that maps every cell to the index of the nearest sample (``grid_res`` metres per cell)."""

    name: str
    points: np.ndarray
    normals: np.ndarray
    symmetries: list[np.ndarray]
    z_order: int  # number of symmetry rotations about O's z (1 = none)
    grid_lo: np.ndarray
    grid_res: float
    grid_shape: tuple[int, int, int]
    grid_idx: np.ndarray  # flat int32 nearest-sample index per cell
    mesh: tuple[np.ndarray, np.ndarray] | None = None
    rests: list[np.ndarray] | None = None  # resting rotations R (O to z-up), see Model.rests
    sphere: bool = False  # samples seen from the whole sphere (``all_round``), not only from above

    @property
    def rest_rotations(self) -> list[np.ndarray]:
        """The rotations (3x3) of the poses the object may rest in; [I] without a mesh or rests."""
        if not self.rests or self.mesh is None:
            return [np.eye(3)]
        return [np.asarray(R, dtype=float) for R in self.rests]

    def rest_size(self, k: int) -> tuple[float, float]:
        """(height, largest distance from the up axis) of the k-th resting pose, metres, from the
        mesh's vertices: a cheap bound to rule a segment out before the pose is prepared."""
        if self.mesh is None:
            return self.height, self.radius_xy
        hit = self._rest_sizes.get(k)
        if hit is None:
            v = self.mesh[0] @ self.rest_rotations[k].T
            hit = self._rest_sizes[k] = (
                float(np.ptp(v[:, 2])),
                float(np.hypot(v[:, 0], v[:, 1]).max()),
            )
        return hit

    def rested(self, k: int) -> ModelSurface:
        """This model prepared in its k-th resting pose (frame O_k = R_k O, z up), built once.
        Poses found for it are X_RO_k; the model's own pose is X_RO_k @ se3(R_k).

        Every further pose is a rotated view of one preparation shared by all of them
        (``all_round``: the surface seen from any direction, one grid in O), so a pose costs no
        ray casting and no grid of its own."""
        hit = self._rested.get(k)
        if hit is None:
            R = self.rest_rotations[k]
            if np.allclose(R, np.eye(3)):
                self._rested[k] = self
                return self
            hit = self.all_round.rotated(R)
            self._rested[k] = hit
        return hit

    @cached_property
    def all_round(self) -> ModelSurface:
        """The mesh's surface seen from any direction of the sphere (samples, normals and a grid in
        O, at most ``REST_GRID_CELLS`` cells), the common source of the further resting poses;
        this surface itself when it already is one (``sphere``)."""
        if self.sphere:
            return self
        return all_round_surface(self.name, self.mesh, self.symmetries)

    def rotated(self, R: np.ndarray) -> ModelSurface:
        """This surface turned by R (3x3, O to O' = R O) into a resting pose: samples and normals in
        O', its symmetries conjugated; the grid and its tangent planes stay this one's, looked up
        through R (``grid_R``). The samples of the face it rests on stay (no camera above the table
        faces them, and the planar search keeps the height), but leave its ``area``."""
        p, n = self.points @ R.T, self.normals @ R.T
        S4 = se3(R)
        syms = [S4 @ S @ invert(S4) for S in self.symmetries]
        out = ModelSurface(
            self.name,
            p,
            n,
            syms,
            _z_order(syms),
            self.grid_lo,
            self.grid_res,
            self.grid_shape,
            self.grid_idx,
            (self.mesh[0] @ R.T, self.mesh[1]) if self.mesh is not None else None,
            [np.eye(3)],
            sphere=self.sphere,
        )
        out._planes = self.planes  # in the grid's frame, shared
        out.grid_source = self if self.grid_R is None else self.grid_source
        # q_grid = q_O' @ grid_R: q_O = q_O' @ R, then through this surface's own grid rotation.
        out.grid_R = np.asarray(R, dtype=float) @ (
            self.grid_R if self.grid_R is not None else np.eye(3)
        )
        if not self.sphere:  # the face it rests on (facing down) is hidden by the table
            out.area = _sampled_area(p[~_resting_face(p, n)])
        return out

    @cached_property
    def tree(self):
        """scipy ``cKDTree`` of the samples (exact nearest-sample queries)."""
        return cKDTree(self.points)

    @cached_property
    def area(self) -> float:
        """Area of the sampled surface (m^2), from the 3 mm voxels the samples occupy; of a surface
        seen from the whole sphere (``sphere``), without the face it rests on (hidden by the table)."""
        if self.sphere:
            return _sampled_area(self.points[~_resting_face(self.points, self.normals)])
        return _sampled_area(self.points)

    @cached_property
    def z_min(self) -> float:
        """Lowest model point in O (the face the object stands on), metres."""
        return float(self.points[:, 2].min())

    @cached_property
    def height(self) -> float:
        return float(np.ptp(self.points[:, 2]))

    @cached_property
    def radius_xy(self) -> float:
        """Largest distance of a model point from O's z axis, metres."""
        return float(np.hypot(self.points[:, 0], self.points[:, 1]).max())

    def lookup(self, q_O: np.ndarray) -> np.ndarray:
        """Nearest-sample index (...,) for object-frame points (..., 3). Points outside the grid get
        the sample nearest to the closest border cell, which is at least ``grid margin`` away, so a
        correspondence distance test below the margin rejects them."""
        return np.take(self.grid_idx, self.cell(q_O))

    def cell(self, q_O: np.ndarray) -> np.ndarray:
        """Flat grid cell (...,) of object-frame points (..., 3), clipped to the grid."""
        if self.grid_R is not None:  # a rotated view (``rotated``): the grid is its source's
            q_O = q_O @ self.grid_R
        return self.grid_cell(q_O)

    def grid_cell(self, q_G: np.ndarray) -> np.ndarray:
        """Flat grid cell (...,) of points (..., 3) in the grid's frame (O, or for a rotated view
        its source's frame: q_G = q_O @ grid_R), clipped to the grid."""
        return self.grid_cell_axes(np.moveaxis(q_G, -1, 0))

    def grid_cell_axes(self, q3: np.ndarray) -> np.ndarray:
        """``grid_cell`` of points given coordinates first: q3 (3, ...) -> (...,). (numpy is slow
        at broadcasting over a last axis of length 3, fast over a first.)"""
        col = (3,) + (1,) * (q3.ndim - 1)
        g = q3 * (1.0 / self.grid_res)
        g += self._offset.reshape(col)
        np.maximum(g, 0.0, out=g)
        np.minimum(g, self._hi.reshape(col), out=g)
        np.floor(g, out=g)  # g >= 0 after the clip: the floor is the truncation
        g *= self._fstrides.reshape(col)
        return g.sum(axis=0).astype(np.int64)  # whole numbers: exact in float64

    def __post_init__(self):
        shape = np.asarray(self.grid_shape, dtype=np.int32)
        self._offset = 0.5 - np.asarray(self.grid_lo) / self.grid_res
        self._hi = (shape - 1).astype(float)
        self._istrides = (int(shape[1]) * int(shape[2]), int(shape[2]))
        self._fstrides = np.array([*self._istrides, 1], dtype=float)
        self._planes = None
        self._rested: dict[int, ModelSurface] = {}
        self._rest_sizes: dict[int, tuple[float, float]] = {}
        self.grid_R: np.ndarray | None = None  # set by ``rotated``: q_grid = q @ grid_R ...
        self.grid_source: ModelSurface | None = None  # ... the surface whose frame that is

    @property
    def planes(self) -> np.ndarray:
        """(cells, 5) float32 per grid cell: the nearest sample's normal n, its plane offset n . m,
        and the distance from the cell's centre to the sample (the tangent planes ICP fits to), in
        the grid's frame (a rotated view's are its source's: see ``tangent_planes``)."""
        if self._planes is None:
            nx, ny, nz = self.grid_shape
            pts = self.points.astype(np.float32)
            nrm = self.normals.astype(np.float32)
            if self.grid_R is not None:  # the samples in the grid's frame
                pts, nrm = (
                    pts @ self.grid_R.astype(np.float32),
                    nrm @ self.grid_R.astype(np.float32),
                )
            per_sample = np.column_stack([nrm, (nrm * pts).sum(axis=1)])
            planes = np.empty((self.grid_idx.size, 5), dtype=np.float32)
            planes[:, :4] = np.take(per_sample, self.grid_idx, axis=0)
            # Cell centre to nearest sample, axis by axis (broadcast, no (cells, 3) index array),
            # each coordinate of the samples gathered on its own (contiguous, not a strided view).
            lo, r = np.asarray(self.grid_lo, dtype=np.float32), np.float32(self.grid_res)
            shape, d2 = (nx, ny, nz), None
            for k in range(3):
                axis = [None, None, None]
                axis[k] = slice(None)
                c = lo[k] + r * np.arange(shape[k], dtype=np.float32)[tuple(axis)]
                e = c - np.take(np.ascontiguousarray(pts[:, k]), self.grid_idx).reshape(shape)
                e *= e
                d2 = e if d2 is None else d2.__iadd__(e)
            planes[:, 4] = np.sqrt(d2).ravel()
            self._planes = planes
        return self._planes

    def tangent_planes(self, q_O: np.ndarray) -> np.ndarray:
        """(..., 5) the tangent planes (``planes``) of the cells of object-frame points (..., 3),
        their normals in O."""
        pl = self.planes[self.cell(q_O)]
        if self.grid_R is not None:
            pl = pl.copy()
            pl[..., :3] = pl[..., :3] @ self.grid_R.T.astype(np.float32)
        return pl

    def warm(self) -> ModelSurface:
        """Build the lazily computed lookups (tangent planes, KD-tree) now, so that their cost is
        paid, and timed, in model preparation rather than inside the first ICP."""
        _ = self.planes, self.tree, self.area
        return self


def _resting_face(points: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """Mask (N,) of the samples (z up) on the face the surface rests on: within ``REST_FACE_TOL``
    of the lowest sample and facing down."""
    return (points[:, 2] < points[:, 2].min() + REST_FACE_TOL) & (normals[:, 2] < -0.9)


def _sampled_area(points: np.ndarray, v: float = 0.003) -> float:
    """Area (m^2) of a surface from the voxels (``v`` metres) its samples (N, 3) occupy."""
    ijk = np.floor(points / v).astype(np.int64)
    ijk -= ijk.min(axis=0)
    span = ijk.max(axis=0) + 1
    n = len(np.unique((ijk[:, 0] * span[1] + ijk[:, 1]) * span[2] + ijk[:, 2]))  # one key per voxel
    return float(n * v * v / 1.3)  # a plane crosses about 1.3 voxels per v^2 of area


def _z_order(symmetries) -> int:
    n = 0
    for S in symmetries:
        R = S[:3, :3]
        if np.allclose(R[:, 2], [0, 0, 1], atol=1e-6) and np.allclose(S[:3, 3], 0, atol=1e-9):
            n += 1
    return max(n, 1)


def outer_surface(
    vertices: np.ndarray,
    triangles: np.ndarray,
    n: int,
    seed: int = 0,
    n_azimuth: int = 16,
    elevations_deg=(10, 30, 50, 70, 90),
) -> tuple[np.ndarray, np.ndarray]:
    """Surface samples (M, 3) and outward normals of a mesh that are seen, unoccluded by the mesh
    itself, from at least one direction of the upper hemisphere (object frame, z up)."""

    pts, nrm = Model("tmp", vertices, triangles).sample_surface(n, seed)
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(
        o3d.core.Tensor(vertices.astype(np.float32)), o3d.core.Tensor(triangles.astype(np.uint32))
    )
    far = 1.0
    seen = np.zeros(len(pts), dtype=bool)
    # A ray from ``far`` out along a direction back to a sample sees it when it hits nothing
    # before. A sample seen once is settled, so each later ring of directions (one elevation, all
    # azimuths, cast at once) casts only for the rest: the same result as casting every pair, a
    # fraction of the rays. The rings of one direction (straight up or down) go first: they settle
    # a whole face for a ray per sample, where a ring of azimuths casts one per direction facing it.
    order = sorted(elevations_deg, key=lambda e: (abs(abs(e) - 90) > 1e-6, abs(e)))
    for el in np.radians(order):
        az = np.linspace(
            0, 2 * np.pi, n_azimuth if abs(el) < np.pi / 2 - 1e-6 else 1, endpoint=False
        )
        dirs = np.column_stack(
            [np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.full(len(az), np.sin(el))]
        )
        todo = np.flatnonzero(~seen)
        i, j = np.nonzero(nrm[todo] @ dirs.T > 0.05)
        if len(i) == 0:
            continue
        i = todo[i]
        rays = np.empty((len(i), 6), dtype=np.float32)  # written in place, no stacked copy
        d = dirs[j]
        rays[:, :3] = pts[i] + far * d
        rays[:, 3:] = -d
        t_hit = scene.cast_rays(o3d.core.Tensor(rays))["t_hit"].numpy()
        seen[i[np.abs(t_hit - far) < 2e-4]] = True
    return pts[seen], nrm[seen]


def _build_grid(points: np.ndarray, res: float, margin: float):
    """Grid (origin, shape, flat nearest-sample index per cell) over the points' box plus a margin.

    The nearest sample of every cell comes from an exact Euclidean distance transform of the cells
    that hold samples (scipy), so building it costs O(cells) rather than a KD-tree query per cell."""
    lo = points.min(axis=0) - margin
    hi = points.max(axis=0) + margin
    shape = tuple(int(np.ceil((h - l) / res)) + 1 for l, h in zip(lo, hi))
    cell = np.clip(np.rint((points - lo) / res).astype(np.int64), 0, np.array(shape) - 1)
    flat = np.ravel_multi_index(cell.T, shape)
    owner = np.full(int(np.prod(shape)), -1, dtype=np.int32)
    # Of the samples sharing a cell, keep the one nearest the cell's centre.
    centre_dist = np.linalg.norm(points - (lo + cell * res), axis=1)
    order = np.argsort(-centre_dist)
    owner[flat[order]] = order.astype(np.int32)
    empty = (owner < 0).reshape(shape)
    nearest = distance_transform_edt(empty, return_distances=False, return_indices=True)
    idx = owner[np.ravel_multi_index(tuple(nearest), shape)]
    return lo, shape, idx.astype(np.int32).ravel()


def surface_from_points(
    name: str,
    points: np.ndarray,
    normals: np.ndarray,
    symmetries: list[np.ndarray] | None = None,
    grid_res: float = 0.001,
    grid_margin: float = 0.025,
    mesh=None,
    max_cells: int | None = None,
) -> ModelSurface:
    """A ``ModelSurface`` from object-frame samples with outward normals (e.g. a partial scan);
    its grid has at most ``max_cells`` cells (default ``MAX_GRID_CELLS``)."""
    points = np.asarray(points, dtype=float)
    normals = np.asarray(normals, dtype=float)
    if (
        points.ndim != 2
        or points.shape[1] != 3
        or len(points) < 10
        or normals.shape != points.shape
    ):
        raise ValueError(
            f"model {name!r}: need at least 10 points (N, 3) with normals of the same shape, "
            f"got {points.shape} and {normals.shape}"
        )
    normals = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    symmetries = symmetries or [np.eye(4)]
    extent = float(np.ptp(points, axis=0).max())
    margin = max(grid_margin, 0.1 * extent)
    volume = float(np.prod(np.ptp(points, axis=0) + 2 * margin))
    res = max(
        grid_res, (volume / (max_cells or MAX_GRID_CELLS)) ** (1 / 3)
    )  # large models get coarser cells
    lo, shape, idx = _build_grid(points, res, margin)
    return ModelSurface(
        name, points, normals, symmetries, _z_order(symmetries), lo, res, shape, idx, mesh
    )


_CACHE: dict[int, tuple[object, ModelSurface]] = {}

#: Upper bound on the cells of a model's nearest-sample grid (memory and build time). Building the
#: grid and its tangent planes costs about 0.1 s per million cells, most of a cold preparation:
#: at 800k cells a 27 cm carton gets 2.4 mm cells (prepared in about 140 ms, not 360 ms at 2M and
#: 1.8 mm, same pose to 0.01 mm on the real frames), while the bricks (at most 716k cells at
#: 1 mm) keep their 1 mm grid.
MAX_GRID_CELLS = 800_000
#: The grid the resting poses of a mesh share (``all_round_surface``) is coarser: the polish's last
#: iterations match exact nearest samples anyway. (At 100k cells the real set's likelihoods drop by
#: 0.01-0.06 and the threshold it chooses moves from 0.53 to 0.51; at 400k they move by -0.01 to
#: +0.05, and it to 0.50.)
REST_GRID_CELLS = 200_000
#: The resting poses of a mesh share one surface seen from the whole sphere
#: (``all_round_surface``): its samples (more than ``prepare``'s 3000, as it covers the faces
#: seen from below too, drawn from twice as many candidates), the elevations (deg) and azimuths of
#: its viewing directions (30 deg apart: each costs a ray per unseen sample, and the inside of a
#: mug never settles), and how far above the lowest sample (metres) a downward sample lies on the
#: face a pose rests on.
ALL_ROUND_POINTS = 4000
ALL_ROUND_ELEVATIONS = (-90, -60, -30, 0, 30, 60, 90)
ALL_ROUND_AZIMUTHS = 12
REST_FACE_TOL = 0.001


def all_round_surface(name: str, mesh, symmetries) -> ModelSurface:
    """The surface of a mesh (vertices, triangles) seen from any direction of the sphere
    (``ALL_ROUND_*``), with a grid of at most ``REST_GRID_CELLS`` cells: one preparation that every
    resting pose of the mesh is a rotated view of (``ModelSurface.rotated``)."""
    v, tri = mesh
    pts, nrm = outer_surface(
        v, tri, 2 * ALL_ROUND_POINTS, 0, ALL_ROUND_AZIMUTHS, ALL_ROUND_ELEVATIONS
    )
    if len(pts) > ALL_ROUND_POINTS:
        keep = np.sort(np.random.default_rng(0).choice(len(pts), ALL_ROUND_POINTS, replace=False))
        pts, nrm = pts[keep], nrm[keep]
    out = surface_from_points(name, pts, nrm, symmetries, mesh=mesh, max_cells=REST_GRID_CELLS)
    out.sphere = True
    return out


def prepare(
    model, n_points: int = 3000, seed: int = 0, max_cells: int | None = None
) -> ModelSurface:
    """The ``ModelSurface`` of a ``models.Model`` (cached per model object), or the argument itself
    when it already is one. A model with one resting pose (the blocks: studs up) gets the outer
    surface seen from the upper hemisphere (``n_points`` samples, a grid of at most ``max_cells``);
    a mesh with several gets the surface seen from the whole sphere (``all_round_surface``), which
    its file's z up and every further pose share."""
    if isinstance(model, ModelSurface):
        return model.warm()
    hit = _CACHE.get(id(model))
    if hit is not None and hit[0] is model:
        return hit[1].warm()
    rests = model.resting_rotations()
    if len(rests) > 1:
        surface = all_round_surface(
            model.name, (model.vertices, model.triangles), list(model.symmetries)
        )
        surface.rests = rests
        _CACHE[id(model)] = (model, surface)
        return surface.warm()
    pts, nrm = outer_surface(model.vertices, model.triangles, 3 * n_points, seed)
    if len(pts) > n_points:
        keep = np.random.default_rng(seed).choice(len(pts), n_points, replace=False)
        pts, nrm = pts[np.sort(keep)], nrm[np.sort(keep)]
    surface = surface_from_points(
        model.name,
        pts,
        nrm,
        list(model.symmetries),
        mesh=(model.vertices, model.triangles),
        max_cells=max_cells,
    )
    surface.rests = rests
    _CACHE[id(model)] = (model, surface)
    return surface.warm()


def camera_visible(surface: ModelSurface, X_CO: np.ndarray) -> np.ndarray:
    """Mask (M,) of the surface samples a camera at the origin of C sees with the object at X_CO:
    facing the camera and not hidden by the object itself (ray cast on the mesh when there is one)."""
    p_C = transform_points(X_CO, surface.points)
    n_C = surface.normals @ X_CO[:3, :3].T
    front = np.einsum("ij,ij->i", n_C, -p_C) > 0
    if surface.mesh is None or not front.any():
        return front
    v, tri = surface.mesh
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(
        o3d.core.Tensor(transform_points(X_CO, v).astype(np.float32)),
        o3d.core.Tensor(tri.astype(np.uint32)),
    )
    target = p_C[front]
    dist = np.linalg.norm(target, axis=1)
    rays = np.hstack([np.zeros_like(target), target / dist[:, None]]).astype(np.float32)
    t_hit = scene.cast_rays(o3d.core.Tensor(rays))["t_hit"].numpy()
    out = np.zeros(len(p_C), dtype=bool)
    out[np.flatnonzero(front)] = t_hit > dist - 5e-4
    return out


# --- The observation and the likelihood -----------------------------------------------------


@dataclass(frozen=True)
class DepthView:
    """The depth image (metres, NaN = no reading), its intrinsics K, and the camera pose X_RC in R."""

    depth: np.ndarray
    K: np.ndarray
    X_RC: np.ndarray

    @cached_property
    def depth_range(self) -> tuple[np.ndarray, np.ndarray]:
        """Per pixel, the nearest and farthest reading of its 3x3 neighbourhood (+inf / -inf where
        the neighbourhood holds none): a predicted depth inside that interval is matched exactly,
        which forgives a surface one pixel beside where the sensor put it (lateral noise, depth
        edges). Computed once per frame."""
        d = np.asarray(self.depth, dtype=np.float32)
        valid = np.isfinite(d)
        kernel = np.ones((3, 3), np.uint8)
        near = cv2.erode(np.where(valid, d, np.float32(np.inf)), kernel)
        far = cv2.dilate(np.where(valid, d, np.float32(-np.inf)), kernel)
        return near, far


@dataclass(frozen=True)
class LikelihoodParams:
    """Kernel widths of the likelihood (metres) and the sensor's axial noise model.

    The kernels of both terms widen with the depth of the point: sigma_i^2 = s^2 + sigma_z(z_i)^2,
    s the model's own share (sampling, mesh error) and sigma_z(z) = a + b (z - z0)^2 the axial noise
    of a Kinect-class sensor at depth z (Nguyen, Izadi, Lovell 2012, "Modeling Kinect sensor noise
    for improved 3D reconstruction and tracking": a = 1.2 mm, b = 1.9 mm/m^2, z0 = 0.4 m, measured
    on a real Kinect v1). The model shares are set so that the kernels are 3 mm and 4 mm at 0.73 m,
    the simulated scenes' object distance, the fixed kernels the likelihood was first tuned with
    (``FIXED_KERNELS``). Another sensor: set a, b, z0 from its datasheet or a flat-wall test.
    """

    sigma: float = 0.00265  # segment point to model surface, the model's share
    tangent_tol: float = 0.002  # sample spacing forgiven along the surface
    sigma_depth: float = 0.00374  # predicted against observed depth, the model's share
    occlusion: float = 0.010  # observed nearer than predicted by this: something occludes the model
    occlusion_sigmas: float = 4.0  # ... or by this many sigma_z(z), when that is more
    min_known: float = 0.25  # coverage divides by at least this share of the camera-facing samples
    model_stride: int = 2  # every k-th surface sample enters the coverage term
    axial_a: float = 0.0012  # sigma_z(z) = axial_a + axial_b (z - axial_z0)^2 (Nguyen et al. 2012)
    axial_b: float = 0.0019
    axial_z0: float = 0.4
    neighbourhood: bool = False  # match predicted depth against the pixel's 3x3 depth interval

    def axial_sigma(self, z: np.ndarray) -> np.ndarray:
        """The sensor's axial noise (metres) at depth z (metres)."""
        return self.axial_a + self.axial_b * (z - self.axial_z0) ** 2


#: The fixed kernels the in-hand stage was tuned with (no depth dependence, centre pixel only).
FIXED_KERNELS = LikelihoodParams(
    sigma=0.003,
    sigma_depth=0.004,
    occlusion_sigmas=0.0,
    axial_a=0.0,
    axial_b=0.0,
    neighbourhood=False,
)


def _segment_distances(q_O: np.ndarray, surface: ModelSurface, tangent_tol: float) -> np.ndarray:
    """Distance (...,) of object-frame points to the model surface: the point-to-plane residual
    plus whatever tangential offset exceeds the sample spacing; inf outside the grid."""
    idx = surface.lookup(q_O)
    diff = q_O - surface.points[idx]
    r = (diff * surface.normals[idx]).sum(-1)
    tang2 = np.maximum((diff * diff).sum(-1) - r * r, 0.0)
    tang = np.maximum(np.sqrt(tang2) - tangent_tol, 0.0)
    return np.sqrt(r * r + tang * tang)


def likelihood(
    points_R: np.ndarray,
    surface: ModelSurface,
    X_RO: np.ndarray,
    view: DepthView,
    params: LikelihoodParams = LikelihoodParams(),
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Likelihood l = f_seg * f_model in [0, 1] of poses X_RO ((4, 4) or (K, 4, 4)); returns (l, f_seg, f_model).

    f_seg = mean_i exp(-d_i^2 / 2 sigma_i^2) over the segment points, d_i the distance of point i to
    the model surface: how much of the segment the model explains (low for a segment larger than
    the model). f_model = sum_j exp(-e_j^2 / 2 sigma_j^2) / max(n_known, min_known * n_front) over
    the model samples j that face the camera, e_j the observed minus the predicted depth at the
    pixel j projects to: how much of the model's visible surface the depth image confirms (low when
    a small segment is explained by a model whose other faces would have to be where the sensor
    sees the table through free space). The product is high only when both hold, and it is a
    fraction, comparable across models and scenes.

    What differs between simulated and real frames, and how the score copes with each:

    - Noise grows with depth (about 1.4 mm at 0.7 m, 3.5 mm at 1.5 m for a Kinect v1), and real
      frames carry their own error beside it. Both kernels widen with the point's depth,
      sigma_i^2 = s^2 + sigma_z(z_i)^2 (``LikelihoodParams``), so an object farther away is not
      penalized for the sensor's noise there; the model's share s covers sampling and mesh error.
    - Missing depth at edges, and silhouettes one or two pixels off (lateral noise, mixed pixels).
      A sample whose pixel has no reading is unknown: it counts neither for nor against. With
      ``neighbourhood`` set, its predicted depth is matched against the nearest and farthest
      reading of the pixel's 3x3 neighbourhood, so a surface a pixel beside where the sensor put
      it is still confirmed. That lifts the coverage of a true pose from about 0.78 to 0.99 on the
      simulated frames and from 0.83 to 0.87 on the real carton (the rest there is the mesh's own
      error: its Poisson surface reaches up to 10 px beyond the carton's silhouette), but a
      coverage that saturates ranks near-equal hypotheses less sharply: the simulated median
      error goes from 0.30 to 0.32 mm. It is off by default.
    - Occlusion by other objects. A sample behind a reading nearer than predicted by
      max(``occlusion``, ``occlusion_sigmas`` sigma_z) is hidden: by another object, or by the
      model's own nearer faces (the samples facing the camera include faces the model hides
      itself). Hidden samples are unknown, so a nearer occluder never lowers coverage; only surface
      that should be visible and where the sensor sees farther (free space) counts against.
    - A partly visible object (occluded, cut by the image border, or only part of it segmented).
      f_seg is a mean over the segment, which any part of the model explains; f_model divides by
      the known samples only, so coverage is the confirmed share of what the sensor could see,
      never less for the hidden part. ``min_known`` keeps a pose that hides nearly all of the
      model behind readings from scoring by a handful of samples.
    """
    p = params
    X = np.asarray(X_RO, dtype=float)
    single = X.ndim == 2
    X = X[None] if single else X
    Xi = np.stack([invert(x) for x in X])
    X_CR = invert(view.X_RC)
    points_R = np.asarray(points_R, dtype=float)
    q = points_R @ Xi[:, :3, :3].transpose(0, 2, 1) + Xi[:, None, :3, 3]
    d = _segment_distances(q, surface, p.tangent_tol)
    z_seg = points_R @ X_CR[2, :3] + X_CR[2, 3]  # the points' depth in C
    inv2 = 1.0 / (p.sigma**2 + p.axial_sigma(z_seg) ** 2)
    f_seg = np.exp(-0.5 * d * d * inv2).mean(axis=1)
    # Coverage of the camera-facing model surface.
    X_CO = X_CR @ X
    m = surface.points[:: p.model_stride]
    nm = surface.normals[:: p.model_stride]
    RT = X_CO[:, :3, :3].transpose(0, 2, 1)
    m_C = m @ RT + X_CO[:, None, :3, 3]
    front = ((nm @ RT) * m_C).sum(-1) < 0
    K = view.K
    H, W = view.depth.shape
    z = m_C[..., 2]
    with np.errstate(invalid="ignore", divide="ignore"):
        u = np.rint(K[0, 0] * m_C[..., 0] / z + K[0, 2]).astype(np.int64)
        v = np.rint(K[1, 1] * m_C[..., 1] / z + K[1, 2]).astype(np.int64)
    inside = front & (z > 0) & (u >= 0) & (u < W) & (v >= 0) & (v < H)
    pix = np.clip(v, 0, H - 1) * W + np.clip(u, 0, W - 1)
    obs = view.depth.ravel()[pix]
    e = obs - z
    sz = p.axial_sigma(z)
    occl = np.maximum(p.occlusion, p.occlusion_sigmas * sz)
    if p.neighbourhood:
        near, far = view.depth_range
        # Distance of the predicted depth to the neighbourhood's interval (0 inside it).
        with np.errstate(invalid="ignore"):  # no reading around: inf - inf, left unknown below
            e = np.maximum(near.ravel()[pix] - z, 0.0) + np.minimum(far.ravel()[pix] - z, 0.0)
    with np.errstate(invalid="ignore"):
        known = inside & np.isfinite(obs) & (obs - z > -occl)
    inv2 = 1.0 / (p.sigma_depth**2 + sz * sz)
    support = np.where(known, np.exp(-0.5 * np.nan_to_num(e) ** 2 * inv2), 0.0).sum(axis=1)
    denom = np.maximum(known.sum(axis=1), p.min_known * front.sum(axis=1))
    f_model = support / np.maximum(denom, 1)
    l = f_seg * f_model
    if single:
        return l[0], f_seg[0], f_model[0]
    return l, f_seg, f_model


# --- ICP ------------------------------------------------------------------------------------


@dataclass(frozen=True)
class IcpParams:
    """Point-to-plane ICP settings: the correspondence distance (metres) of each iteration, the
    Cauchy scale of the residual weights (metres), and the pruning of the batched starts."""

    planar_schedule: tuple[float, ...] = (
        0.020,
        0.016,
        0.012,
        0.010,
        0.008,
        0.007,
        0.006,
        0.005,
        0.005,
        0.004,
        0.004,
        0.004,
    )
    polish_schedule: tuple[float, ...] = (0.005, 0.004, 0.004, 0.004, 0.004, 0.004)
    polish_exact: int = 2  # last polish iterations with exact (KD-tree) correspondences
    full_schedule: tuple[float, ...] = (0.005, 0.004, 0.004, 0.003, 0.003, 0.003, 0.003, 0.003)
    cauchy: float = 0.003
    prune_after: int = 4  # planar iterations run on every start before pruning ...
    coarse_stride: int = 2  # ... on every this-th of the segment points (coarse to fine) ...
    keep: int = 3  # ... to this many distinct best starts
    max_points: int = 150  # segment points used by the batched planar stage
    max_points_full: int = 2000  # and by the polish
    max_points_rank: int = 500  # and by the likelihood that ranks the planar hypotheses


def _weights(q_O, surface, d_max, cauchy):
    idx = surface.lookup(q_O)
    m = surface.points[idx]
    n = surface.normals[idx]
    diff = q_O - m
    r = (diff * n).sum(-1)
    dist2 = (diff * diff).sum(-1)
    w = (dist2 < d_max * d_max) / (1.0 + (r / cauchy) ** 2)
    return m, n, r, w


def _distinct_states(
    s: np.ndarray,
    score: np.ndarray,
    z_order: int,
    n: int,
    tol_t: float = 0.003,
    tol_theta: float = np.radians(3),
) -> np.ndarray:
    """Indices of up to n best-scoring states (x, y, z, theta) that differ by more than the
    tolerances (theta modulo the model's symmetry about z)."""
    span = 2 * np.pi / z_order
    out: list[int] = []
    for i in np.argsort(-score):
        dup = False
        for j in out:
            dth = abs((s[i, 3] - s[j, 3] + span / 2) % span - span / 2)
            if np.hypot(s[i, 0] - s[j, 0], s[i, 1] - s[j, 1]) < tol_t and dth < tol_theta:
                dup = True
                break
        if not dup:
            out.append(int(i))
            if len(out) == n:
                break
    return np.asarray(out, dtype=np.int64)


def table_icp(
    points_T: np.ndarray,
    surface: ModelSurface,
    states: np.ndarray,
    schedule: tuple[float, ...],
    free_z: bool = False,
    cauchy: float = 0.003,
    prune_after: int | None = None,
    keep: int = 4,
    exact_last: int = 0,
    coarse_stride: int = 1,
    views: list[ModelSurface] | None = None,
    group: np.ndarray | None = None,
):
    """Batched point-to-plane ICP of an object standing on the table, on table-frame points (N, 3):
    (K, 4) states (x, y, z, theta) of X_TO = [Rz(theta), (x, y, z)] -> (K', 4) converged states and
    their inlier scores (sum of the ICP weights). z stays fixed unless ``free_z``. After
    ``prune_after`` iterations only the ``keep`` distinct best states go on (K' <= keep). The last
    ``exact_last`` iterations match exact nearest samples (KD-tree) instead of the grid's. The
    iterations before the pruning use every ``coarse_stride``-th point only (coarse to fine).

    With ``views`` (views of ``surface``'s grid, ``rotated``: e.g. a model's resting poses) and
    ``group`` (K,) the view of each state, the states of all views run at once, each matched
    through its view's rotation and pruned among its view's; then the result is (states, scores,
    group).
    """
    s = np.array(states, dtype=float, copy=True)
    fine = np.asarray(points_T, dtype=float).T.copy()  # (3, N): coordinates first, since numpy
    # is slow at broadcasting over a last axis of length 3
    coarse = prune_after is not None and coarse_stride > 1 and len(s) > keep
    P = fine[:, ::coarse_stride] if coarse else fine
    fix = np.diag([0.0, 0.0, 0.0 if free_z else 1e9, 0.0])
    damp = np.diag([1.0, 1.0, 1.0, 1e-3])
    planes, grid_R = surface.planes, surface.grid_R
    if views is not None:
        if exact_last:
            raise ValueError("table_icp: exact nearest samples need one surface, not views")
        group = np.asarray(group, dtype=np.int64)
        view_G = np.stack([np.eye(3) if v.grid_R is None else v.grid_R for v in views])
        grid_R = view_G[group]  # (K, 3, 3)
    score = np.zeros(len(s))
    for it, d_max in enumerate(schedule):
        if prune_after is not None and it == prune_after and len(s) > keep:
            if views is None:
                sel = _distinct_states(s, score, surface.z_order, keep)
            else:  # among each view's own states
                sel = np.concatenate(
                    [
                        mine[_distinct_states(s[mine], score[mine], views[g].z_order, keep)]
                        for g in range(len(views))
                        if len(mine := np.flatnonzero(group == g))
                    ]
                )
                group, grid_R = group[sel], grid_R[sel]
            s, score = s[sel], score[sel]
            P = fine
        c, sn = np.cos(s[:, 3]), np.sin(s[:, 3])
        R = np.zeros((len(s), 3, 3))
        R[:, 0, 0], R[:, 0, 1], R[:, 1, 0], R[:, 1, 1], R[:, 2, 2] = c, -sn, sn, c, 1.0
        a = P[None] - s[:, :3, None]  # (K, 3, N) lever arms in T
        exact = it >= len(schedule) - exact_last
        if not exact and grid_R is not None:
            R = R @ grid_R  # T to the grid's frame G (a rotated view's source); n . q - offset is
            # the same in any frame
        q = R.transpose(0, 2, 1) @ a  # (K, 3, N): the points in O (exact matches) or in G (grid)
        if exact:  # exact nearest samples (KD-tree)
            dist, idx = surface.tree.query(q.transpose(0, 2, 1).reshape(-1, 3))
            shape = (len(s), q.shape[2])
            n = surface.normals[idx].reshape(*shape, 3).transpose(0, 2, 1)
            r = ((q - surface.points[idx].reshape(*shape, 3).transpose(0, 2, 1)) * n).sum(1)
            near = dist.reshape(shape) < d_max
        else:
            pl = np.take(planes, surface.grid_cell_axes(np.moveaxis(q, 1, 0)), axis=0)
            n = pl[..., :3].transpose(0, 2, 1)  # (K, 3, N) normals; offsets, distances (K, N)
            r = (q * n).sum(1) - pl[..., 3]  # point-to-plane residuals
            near = pl[..., 4] < d_max
        w = near / (1.0 + (r / cauchy) ** 2)
        # The Jacobian (K, 4, N): the normal in T (n @ R^T), and the lever arm's moment about z.
        nt = R @ n
        J = np.concatenate([nt, (a[:, 0] * nt[:, 1] - a[:, 1] * nt[:, 0])[:, None]], axis=1)
        Jw = J * w[:, None, :]
        A = Jw @ J.transpose(0, 2, 1)
        b = (Jw @ r[..., None])[..., 0]
        wsum = w.sum(axis=1)
        A += (1e-6 * (wsum + 1))[:, None, None] * damp + fix
        s += np.linalg.solve(A, b[..., None])[..., 0]
        score = wsum
    return (s, score) if views is None else (s, score, group)


def _rotvec_matrix(w: np.ndarray) -> np.ndarray:
    return Rotation.from_rotvec(w).as_matrix()


def icp_6dof(
    points_R: np.ndarray,
    surface: ModelSurface,
    X_RO: np.ndarray,
    params: IcpParams = IcpParams(),
    schedule: tuple[float, ...] | None = None,
) -> np.ndarray:
    """6-DoF point-to-plane ICP of ``X_RO`` on points (N, 3) in R; the last iteration matches
    exactly (KD-tree on the samples) instead of through the grid."""
    X = np.array(X_RO, dtype=float, copy=True)
    P = np.asarray(points_R, dtype=float)
    schedule = schedule or params.full_schedule
    tree = None
    for it, d_max in enumerate(schedule):
        R, t = X[:3, :3], X[:3, 3]
        q = (P - t) @ R
        if it == len(schedule) - 1:
            tree = tree or cKDTree(surface.points)
            dist, idx = tree.query(q, distance_upper_bound=d_max)
            ok = np.isfinite(dist)
            idx = np.where(ok, idx, 0)
            m, n = surface.points[idx], surface.normals[idx]
            r = np.einsum("nk,nk->n", q - m, n)
            w = ok / (1.0 + (r / params.cauchy) ** 2)
        else:
            m, n, r, w = _weights(q, surface, d_max, params.cauchy)
        n_R = n @ R.T
        a_R = m @ R.T
        J = np.hstack([np.cross(a_R, n_R), n_R])  # (N, 6): rotation about O's origin, translation
        A = (J * w[:, None]).T @ J + 1e-9 * np.eye(6) * (w.sum() + 1)
        delta = np.linalg.solve(A, (J * w[:, None]).T @ r)
        dR = _rotvec_matrix(delta[:3])
        X[:3, :3] = dR @ R
        X[:3, 3] = t + delta[3:]
    return X


def subsample(points: np.ndarray, n_max: int) -> np.ndarray:
    """At most about ``n_max`` of the points, by a regular stride (deterministic)."""
    step = int(np.ceil(len(points) / n_max)) if len(points) > n_max else 1
    return points[::step]


def refine(
    points_R: np.ndarray,
    model,
    X_RO_init: np.ndarray,
    view: DepthView,
    params: IcpParams = IcpParams(),
    likelihood_params: LikelihoodParams = LikelihoodParams(),
) -> tuple[np.ndarray, float]:
    """ICP of a model (``Model`` or ``ModelSurface``) from an initial pose X_RO on observed points
    (N, 3) in R, then its likelihood (see ``likelihood``) against the depth image in ``view``.

    Returns (X_RO, likelihood). A wide-to-narrow correspondence schedule lets it converge from
    errors of about 1-2 cm and 10-20 degrees.
    """
    surface = prepare(model)
    pts = subsample(np.asarray(points_R, dtype=float), params.max_points_full)
    schedule = params.planar_schedule + params.full_schedule
    X = icp_6dof(pts, surface, X_RO_init, params, schedule)
    l, _, _ = likelihood(np.asarray(points_R, dtype=float), surface, X, view, likelihood_params)
    return X, float(l)


def in_plane_starts(centre_T: np.ndarray, step_deg: float, z_order: int = 1) -> np.ndarray:
    """(K, 4) starts (x, y, z, theta) at ``centre_T`` (table frame), every ``step_deg`` over 360 / z_order degrees."""
    if not step_deg > 0:
        raise ValueError(f"the in-plane rotation step must be positive, got {step_deg} deg")
    span = 2 * np.pi / z_order
    thetas = np.arange(0.0, span - 1e-9, np.radians(step_deg))
    out = np.zeros((len(thetas), 4))
    out[:, 0], out[:, 1], out[:, 2], out[:, 3] = centre_T[0], centre_T[1], centre_T[2], thetas
    return out


def planar_pose(s: np.ndarray) -> np.ndarray:
    """X_TO of the state (x, y, z, theta)."""
    return se3(rot_z(s[3]), s[:3])
