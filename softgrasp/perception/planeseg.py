"""PlaneSeg (paper Sec. 2.1): the table plane, the points standing on it, one cluster per object.

Works in a reference frame R: the world W when the frame has ``X_WC``, else the camera C.
The table frame T has its z axis along the plane normal (pointing to the camera's side) and
its origin on the plane below the camera's optical centre. Lengths are metres.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import ConvexHull

from ..errors import InputError
from ..geometry import invert, se3, transform_points


class PerceptionError(InputError):
    """The input cannot be perceived at all (no depth, no table plane)."""


@dataclass(frozen=True)
class PlaneSegParams:
    """Settings of PlaneSeg (metres unless named otherwise)."""

    stride: int = 6  # pixel stride of the cloud the RANSAC plane is searched in
    ransac_threshold: float = 0.006  # inlier distance of the RANSAC plane
    ransac_iterations: int = 100
    inlier_threshold: float = 0.005  # distance of the points the least-squares plane is fitted to
    max_planes: int = 4  # planes tried before giving up on finding a table
    max_tilt_deg: float = 25.0  # table normal against W's z (with X_WC) ...
    max_tilt_camera_deg: float = 70.0  # ... or against the camera's up, -y_C (without X_WC)
    min_plane_points: int = 500  # of the strided cloud
    min_height: float = 0.005  # foreground: above the plane by at least this ...
    max_height: float = 0.30  # ... and at most this
    hull_margin: float = 0.0  # foreground points must lie over the table's hull (+ margin)
    cluster_eps: float = 0.006  # neighbours closer than this are in one cluster ...
    cluster_radius_px: int = 2  # ... when at most this many pixels apart
    min_segment_points: int = 40  # smaller clusters are dropped
    seed: int = 0


@dataclass
class Segment:
    """One foreground cluster: its points in R, their flat pixel indices, and the centroid in R."""

    points: np.ndarray
    pixels: np.ndarray
    centroid: np.ndarray


@dataclass
class PlaneSegResult:
    """What PlaneSeg found: the plane ``n . p + d = 0`` in R (unit n towards the camera), the table
    frame ``X_RT``, the camera pose ``X_RC`` in R, and the segments (largest first)."""

    frame: str
    X_RC: np.ndarray
    plane: np.ndarray
    X_RT: np.ndarray
    segments: list[Segment] = field(default_factory=list)
    foreground: np.ndarray | None = None  # flat pixel indices of all foreground points
    n_valid: int = 0
    reason: str | None = None


def pixel_rays(K: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """(H*W, 3) float32 rays (x/z, y/z, 1) of every pixel in the camera frame."""
    H, W = shape
    K = np.asarray(K, dtype=float)
    rays = np.empty((H, W, 3), dtype=np.float32)  # x/z per column, y/z per row, broadcast
    rays[..., 0] = ((np.arange(W) - K[0, 2]) / K[0, 0]).astype(np.float32)[None, :]
    rays[..., 1] = ((np.arange(H) - K[1, 2]) / K[1, 1]).astype(np.float32)[:, None]
    rays[..., 2] = 1.0
    return rays.reshape(-1, 3)


_RAYS: dict = {}


def _rays(K, shape) -> np.ndarray:
    key = (tuple(np.round(np.asarray(K, dtype=float).ravel(), 6)), tuple(shape))
    if key not in _RAYS:
        _RAYS.clear()
        _RAYS[key] = pixel_rays(K, shape)
    return _RAYS[key]


def _fit_plane(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Least-squares plane (unit normal, offset) through (N, 3) points."""
    points = np.asarray(points, dtype=np.float64)
    c = points.mean(axis=0)
    q = points - c
    _, vecs = np.linalg.eigh(q.T @ q)
    n = vecs[:, 0]
    return n, -float(n @ c)


def _ransac_plane(
    points: np.ndarray, p: PlaneSegParams, seed: int
) -> tuple[np.ndarray, np.ndarray]:
    """RANSAC plane (a, b, c, d) and its inlier indices: all ``ransac_iterations`` three-point
    hypotheses scored at once on a random subset of at most 3000 points (one matrix product),
    the best one's inliers taken over all points. Seeded; about twice as fast as Open3D's
    ``segment_plane`` on the same 8500 points (1.6 against 2.9 ms), which tests every hypothesis on
    every point."""
    rng = np.random.default_rng(seed)
    n = len(points)
    tri = points[rng.integers(0, n, size=(p.ransac_iterations, 3))]
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    norm = np.linalg.norm(normal, axis=1)
    ok = norm > 1e-12
    normal = normal[ok] / norm[ok, None]
    d = -(normal * tri[ok, 0]).sum(axis=1)
    probe = points[rng.choice(n, size=min(n, 3000), replace=False)]
    votes = (np.abs(probe @ normal.T + d) < p.ransac_threshold).sum(axis=0)
    best = int(np.argmax(votes))
    inliers = np.flatnonzero(np.abs(points @ normal[best] + d[best]) < p.ransac_threshold)
    return np.append(normal[best], d[best]), inliers


def find_table(
    points_C: np.ndarray, X_RC: np.ndarray, has_world: bool, p: PlaneSegParams = PlaneSegParams()
) -> np.ndarray:
    """The table plane (n, d) in R from camera-frame points (N, 3): the largest RANSAC plane whose
    normal is near W's z (frame with X_WC) or near the camera's up direction (without)."""
    remaining = points_C
    up_R = np.array([0.0, 0.0, 1.0]) if has_world else np.array([0.0, -1.0, 0.0])
    max_tilt = p.max_tilt_deg if has_world else p.max_tilt_camera_deg
    R = X_RC[:3, :3]
    tried = []
    for k in range(p.max_planes):
        if len(remaining) < p.min_plane_points:
            break
        model, inliers = _ransac_plane(remaining, p, p.seed + k)
        if len(inliers) < p.min_plane_points:
            break
        n_C = model[:3] / np.linalg.norm(model[:3])
        if n_C @ (-remaining[inliers[0]]) < 0:  # orient towards the camera (origin of C)
            n_C = -n_C
        tilt = np.degrees(np.arccos(np.clip((R @ n_C) @ up_R, -1, 1)))
        tried.append(f"{len(inliers)} points at {tilt:.0f} deg")
        if tilt <= max_tilt:
            pts = remaining[inliers]
            n, d = _fit_plane(pts)
            if n @ n_C < 0:
                n, d = -n, -d
            # One pass of least squares on the points near the RANSAC plane, in R.
            n_R = R @ n
            d_R = d - n_R @ X_RC[:3, 3]
            return np.append(n_R, d_R)
        keep = np.ones(len(remaining), dtype=bool)
        keep[inliers] = False
        remaining = remaining[keep]
    raise PerceptionError(
        "no table plane found: no large plane facing up "
        f"(within {max_tilt:.0f} deg); planes tried: {', '.join(tried) or 'none'}"
    )


def table_frame(plane: np.ndarray, X_RC: np.ndarray) -> np.ndarray:
    """X_RT: z along the plane normal, origin at the foot of the camera centre on the plane, x along
    the camera's viewing direction projected on the plane."""
    n, d = plane[:3], plane[3]
    c = X_RC[:3, 3]
    origin = c - (n @ c + d) * n
    view = X_RC[:3, 2] - (X_RC[:3, 2] @ n) * n
    if np.linalg.norm(view) < 1e-6:  # looking straight down: use the camera's x
        view = X_RC[:3, 0] - (X_RC[:3, 0] @ n) * n
    x = view / np.linalg.norm(view)
    return se3(np.column_stack([x, np.cross(n, x), n]), origin)


def _inside_hull(xy: np.ndarray, hull_xy: np.ndarray, margin: float, cells: int = 64) -> np.ndarray:
    """Mask (N,) of the points xy (N, 2) inside the convex hull of ``hull_xy`` grown by ``margin``.

    A raster of ``cells`` x ``cells`` over the grown hull's box sorts most points at once: a cell
    whose four corners are inside holds only inside points (the hull is convex), a cell whose
    corners are all beyond one edge only outside ones; the other points (along the boundary, or
    beyond the raster) are tested edge by edge, each edge only on those no edge before has put
    outside."""
    hull = ConvexHull(hull_xy)
    eq = hull.equations  # a x + b y + c <= 0 inside
    lo = hull_xy.min(axis=0) - margin
    step = (hull_xy.max(axis=0) + margin - lo) / cells
    x, y = xy[:, 0], xy[:, 1]
    i = np.floor((x - lo[0]) / step[0])
    j = np.floor((y - lo[1]) / step[1])
    in_box = (i >= 0) & (i < cells) & (j >= 0) & (j < cells)
    # Each edge's value a x + b y + c - margin at the raster's corners: (cells + 1, cells + 1, E).
    cx = lo[0] + step[0] * np.arange(cells + 1)
    cy = lo[1] + step[1] * np.arange(cells + 1)
    val = cx[:, None, None] * eq[:, 0] + cy[None, :, None] * eq[:, 1] + (eq[:, 2] - margin)
    corners = np.stack([val[:-1, :-1], val[1:, :-1], val[:-1, 1:], val[1:, 1:]])
    tol = 1e-9  # the raster decides only with a margin over rounding
    all_in = (corners.max(axis=0) < -tol).all(axis=-1)  # (cells, cells)
    all_out = (corners.min(axis=0) > tol).any(axis=-1)
    status = np.where(all_in, 1, np.where(all_out, 0, 2)).astype(np.int8)
    cell = np.full(len(xy), 2, dtype=np.int8)  # 0 outside, 1 inside, 2 to test (also beyond
    # the raster: a grown hull's corners reach past its box)
    k = np.flatnonzero(in_box)
    cell[k] = status[i[k].astype(np.int64), j[k].astype(np.int64)]
    out = cell == 1
    todo = np.flatnonzero(cell == 2)
    for a, b, c in eq:
        todo = todo[x[todo] * a + y[todo] * b + c <= margin]
    out[todo] = True
    return out


def cluster_organized(
    pixels: np.ndarray, points: np.ndarray, shape: tuple[int, int], eps: float, radius_px: int = 2
) -> np.ndarray:
    """Euclidean clustering of an organized cloud: labels (N,) of the connected components of the
    graph joining points (N, 3) at flat pixel indices ``pixels`` that lie within ``radius_px`` pixels
    and ``eps`` metres of each other (PCL's organized connected components; the pixel window bridges
    a few missing readings)."""
    n = len(pixels)
    if n == 0:
        return np.zeros(0, dtype=np.int32)
    # Only the box of rows and columns the points occupy (the window never reaches past it).
    v, u = np.divmod(np.asarray(pixels, dtype=np.int64), shape[1])
    v0, u0 = int(v.min()), int(u.min())
    H, W = int(v.max()) + 1 - v0, int(u.max()) + 1 - u0
    pixels = (v - v0) * W + (u - u0)
    index = np.full(H * W, -1, dtype=np.int32)
    index[pixels] = np.arange(n, dtype=np.int32)
    index = index.reshape(H, W)
    # The points as three images, NaN where there is none (a distance to NaN fails the test), so
    # that each offset of the window is a shifted view rather than a gather.
    x, y, z = (np.full(H * W, np.nan, dtype=points.dtype) for _ in range(3))
    for k, img in enumerate((x, y, z)):
        img[pixels] = points[:, k]
    x, y, z = x.reshape(H, W), y.reshape(H, W), z.reshape(H, W)
    eps2 = np.asarray(eps * eps, dtype=points.dtype)

    def joined(dv, du, a_sel=None, b_sel=None):
        """(index a, index b) of the point pairs (dv, du) pixels apart within eps: all of them,
        or those of the boolean masks (over the shifted views) a_sel / b_sel."""
        a_u, b_u = slice(max(0, -du), W - max(0, du)), slice(max(0, du), W - max(0, -du))
        a_v, b_v = slice(0, H - dv), slice(dv, H)
        ia, ib = index[a_v, a_u], index[b_v, b_u]
        if a_sel is None:
            d2 = None
            for img in (x, y, z):
                d = img[a_v, a_u] - img[b_v, b_u]
                d *= d
                d2 = d if d2 is None else d2.__iadd__(d)
            near = d2 < eps2  # NaN (no point at either end) compares False
            return ia[near], ib[near]
        ia, ib = ia[a_sel], ib[a_sel]
        ok = (ia >= 0) & (ib >= 0)
        ia, ib = ia[ok], ib[ok]
        near = ((points[ia] - points[ib]) ** 2).sum(axis=1) < eps2
        return ia[near], ib[near]

    # Components in two rounds, the same partition as of the whole graph at once: first over the
    # edges to the right and down neighbours (most of the joins); then the other offsets of the
    # window join those labels, tested only where the two pixels' labels differ (few).
    offsets = _forward_offsets(radius_px)
    first = [joined(dv, du) for dv, du in offsets if dv + abs(du) == 1]
    lab = _components(
        np.concatenate([a for a, _ in first]), np.concatenate([b for _, b in first]), n
    )
    L = np.full(H * W, -1, dtype=np.int32)
    L[pixels] = lab
    L = L.reshape(H, W)
    ra, ca = [], []
    for dv, du in offsets:
        if dv + abs(du) == 1:
            continue
        a_u, b_u = slice(max(0, -du), W - max(0, du)), slice(max(0, du), W - max(0, -du))
        differ = L[0 : H - dv, a_u] != L[dv:H, b_u]
        ia, ib = joined(dv, du, differ)
        ra.append(lab[ia])
        ca.append(lab[ib])
    ra = np.concatenate(ra) if ra else np.zeros(0, dtype=lab.dtype)
    ca = np.concatenate(ca) if ca else np.zeros(0, dtype=lab.dtype)
    lab = _components(ra, ca, int(lab.max()) + 1)[lab]
    # Numbered by each component's first point, as one connected_components call numbers them.
    _, first_point = np.unique(lab, return_index=True)
    rank = np.empty(len(first_point), dtype=np.int32)
    rank[np.argsort(first_point, kind="stable")] = np.arange(len(first_point), dtype=np.int32)
    return rank[lab]


def _forward_offsets(radius_px: int) -> list[tuple[int, int]]:
    """The (dv, du) pixel offsets of the forward half of a window of ``radius_px`` pixels."""
    return [
        (dv, du)
        for dv in range(radius_px + 1)
        for du in sorted(range(-radius_px, radius_px + 1), key=abs)
        if dv > 0 or du > 0
    ]


def _components(rows: np.ndarray, cols: np.ndarray, n: int) -> np.ndarray:
    """Labels (n,) of the connected components of the undirected graph with edges rows-cols."""
    graph = csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n))
    return connected_components(graph, directed=False)[1].astype(np.int32)


def plane_seg(
    depth: np.ndarray,
    K: np.ndarray,
    X_WC: np.ndarray | None = None,
    params: PlaneSegParams = PlaneSegParams(),
) -> PlaneSegResult:
    """PlaneSeg on a depth image (metres, NaN = no reading) with intrinsics K.

    With ``X_WC`` the result is in the world frame, else in the camera frame. Raises
    ``PerceptionError`` when the depth holds no reading or no table plane is found; an empty
    table gives a result with no segments and a ``reason``.
    """
    p = params
    depth = np.asarray(depth, dtype=np.float32)
    if depth.ndim != 2:
        raise PerceptionError(f"depth must be a 2-D image, got shape {depth.shape}")
    flat = depth.ravel()
    n_valid = int(np.count_nonzero(flat > 0))  # NaN compares False
    if n_valid == 0:
        raise PerceptionError("depth image has no valid reading (all zero or NaN)")
    has_world = X_WC is not None
    X_RC = np.asarray(X_WC, dtype=float) if has_world else np.eye(4)
    rays = _rays(K, depth.shape)
    H, W = depth.shape
    grid = (np.arange(0, H, p.stride)[:, None] * W + np.arange(0, W, p.stride)[None]).ravel()
    sub_idx = grid[flat[grid] > 0]
    pts_sub = rays[sub_idx] * flat[sub_idx, None]
    plane = find_table(pts_sub, X_RC, has_world, p)
    # Refit the plane by least squares on the (strided) points near it.
    R, t = X_RC[:3, :3], X_RC[:3, 3]
    n_C = (R.T @ plane[:3]).astype(np.float32)
    d_C = np.float32(plane[:3] @ t + plane[3])
    band = p.inlier_threshold
    for _ in range(
        2
    ):  # the second pass keeps 3 robust sigmas, so a wall's foot does not tilt the fit
        r = np.abs(pts_sub @ n_C + d_C)
        near = np.flatnonzero(r < band)
        if len(near) < 3:
            break
        n_new, d_new = _fit_plane(pts_sub[near])
        if n_new @ n_C < 0:
            n_new, d_new = -n_new, -d_new
        n_C, d_C = n_new.astype(np.float32), np.float32(d_new)
        plane = np.append(R @ n_new, d_new - (R @ n_new) @ t)
        band = min(
            p.inlier_threshold,
            max(3 * 1.4826 * float(np.median(np.abs(pts_sub[near] @ n_C + d_C))), 0.001),
        )
    # Heights of every pixel above the plane, n . (z ray) + d in C, NaN where no reading.
    h = flat * (rays @ n_C) + d_C
    X_RT = table_frame(plane, X_RC)
    result = PlaneSegResult("world" if has_world else "camera", X_RC, plane, X_RT, n_valid=n_valid)
    with np.errstate(invalid="ignore"):
        fg = np.flatnonzero((h > p.min_height) & (h < p.max_height))
    if len(fg) == 0:
        result.reason = "nothing stands on the table (no point above the plane)"
        return result
    X_TC = invert(X_RT) @ X_RC
    table_pts = pts_sub[near[:: max(1, len(near) // 4000)]]
    hull_xy = transform_points(X_TC, table_pts)[:, :2]
    pts_C = rays[fg] * flat[fg, None]
    xy_T = np.column_stack([pts_C @ X_TC[k, :3] + X_TC[k, 3] for k in range(2)])  # on the table
    inside = _inside_hull(xy_T, hull_xy, p.hull_margin)
    fg, pts_C = fg[inside], pts_C[inside]
    result.foreground = fg
    if len(fg) == 0:
        result.reason = "no point above the plane lies over the table"
        return result
    pts_R = transform_points(X_RC, pts_C) if has_world else pts_C.astype(float)
    labels = cluster_organized(fg, pts_C, depth.shape, p.cluster_eps, p.cluster_radius_px)
    segments = []
    counts = np.bincount(labels)
    order = np.argsort(labels, kind="stable")
    bounds = np.concatenate([[0], np.cumsum(counts)])
    for lab in np.flatnonzero(counts >= p.min_segment_points):
        sel = order[bounds[lab] : bounds[lab + 1]]
        segments.append(Segment(pts_R[sel], fg[sel], pts_R[sel].mean(axis=0)))
    segments.sort(key=lambda s: -len(s.points))
    result.segments = segments
    if not segments:
        result.reason = (
            f"no cluster of at least {p.min_segment_points} points above the table "
            f"({len(fg)} foreground points)"
        )
    return result
