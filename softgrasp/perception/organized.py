"""Real sensor data as the localizer's input: organized point clouds to frames, point-cloud models.

An organized cloud is an (H, W, 3) camera-frame array (metres, NaN = no reading), as PCL and
ROS write them; its z channel is a depth image and its intrinsics follow from fitting
(u, v) against (x / z, y / z).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import open3d as o3d

from ..errors import InputError
from ..geometry import invert, rot_z, se3, transform_points
from ..io import Frame
from .icp import ModelSurface, surface_from_points
from .planeseg import plane_seg

POINT_CLOUD_SUFFIXES = {".pcd", ".xyz", ".xyzn", ".pts"}


def fit_intrinsics(points: np.ndarray) -> np.ndarray:
    """3x3 K of an organized (H, W, 3) camera-frame cloud, by least squares u = fx x/z + cx,
    v = fy y/z + cy over its valid points."""
    H, W, _ = points.shape
    z = points[..., 2]
    ok = np.isfinite(points).all(axis=-1) & (z > 0)
    if ok.sum() < 10:
        raise InputError(f"organized cloud has {int(ok.sum())} valid points: cannot fit intrinsics")
    v, u = np.nonzero(ok)
    a, b = points[ok, 0] / z[ok], points[ok, 1] / z[ok]
    fx, cx = np.linalg.lstsq(np.column_stack([a, np.ones_like(a)]), u, rcond=None)[0]
    fy, cy = np.linalg.lstsq(np.column_stack([b, np.ones_like(b)]), v, rcond=None)[0]
    return np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])


def read_organized_pcd(path: str | Path) -> tuple[np.ndarray, np.ndarray | None]:
    """(H, W, 3) points and (H, W, 3) uint8 colours (or None) of an organized PCD file."""
    path = Path(path)
    if not path.is_file():  # Open3D would return an empty cloud
        raise FileNotFoundError(f"point cloud {path} does not exist")
    pcd = o3d.t.io.read_point_cloud(str(path))
    pts = pcd.point.positions.numpy().astype(np.float64)
    header = path.read_bytes()[:2048].decode("ascii", "replace").splitlines()
    dims = {
        line.split()[0]: int(line.split()[1])
        for line in header
        if line.split() and line.split()[0] in ("WIDTH", "HEIGHT")
    }
    W, H = dims.get("WIDTH", 0), dims.get("HEIGHT", 1)
    if H <= 1 or W * H != len(pts):
        raise InputError(
            f"{path} is not an organized cloud (WIDTH {W}, HEIGHT {H}, {len(pts)} points)"
        )
    rgb = None
    if "colors" in pcd.point:
        rgb = pcd.point.colors.numpy().reshape(H, W, 3).astype(np.uint8)
    return pts.reshape(H, W, 3), rgb


def frame_from_organized(points: np.ndarray, rgb: np.ndarray | None = None) -> Frame:
    """A ``Frame`` (no X_WC) from an organized camera-frame cloud: depth = z, K fitted."""
    K = fit_intrinsics(points)
    depth = points[..., 2].astype(np.float32)
    depth[~(np.isfinite(points).all(axis=-1) & (depth > 0))] = np.nan
    return Frame(rgb=rgb, depth=depth, K=K, X_WC=None)


def surface_from_cloud(
    name: str, points: np.ndarray, viewpoint=None, radius: float = 0.01
) -> ModelSurface:
    """A ``ModelSurface`` from a scan (N, 3), normals estimated (Open3D) and turned towards
    ``viewpoint`` (the scanner, in the points' frame), or away from the points' centroid when None."""
    points = np.asarray(points, dtype=float)
    pts = points[np.isfinite(points).all(axis=1)]
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
    pcd.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=radius, max_nn=30))
    normals = np.asarray(pcd.normals)
    if viewpoint is not None:
        flip = ((np.asarray(viewpoint, dtype=float) - pts) * normals).sum(axis=1) < 0
    else:
        flip = ((pts - pts.mean(axis=0)) * normals).sum(axis=1) < 0
    normals = np.where(flip[:, None], -normals, normals)
    return surface_from_points(name, pts, normals)


def load_cloud_model(
    path: str | Path, scale: float = 1.0, X_OS: np.ndarray | None = None, viewpoint=None
) -> ModelSurface:
    """A point-cloud model file (PCD, XYZ) as a ``ModelSurface``: points scaled by ``scale``, moved by
    ``X_OS`` (scan frame S to object frame O, default identity); normals face ``viewpoint`` (in S),
    or point away from the centroid when None."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"model file {path} does not exist")
    pts = np.asarray(o3d.io.read_point_cloud(str(path)).points, dtype=float) * scale
    if len(pts) < 10:
        raise InputError(
            f"model file {path} holds {len(pts)} points (not a point cloud, or unreadable)"
        )
    surf = surface_from_cloud(
        path.stem, pts, None if viewpoint is None else np.asarray(viewpoint) * scale
    )
    if X_OS is None:
        return surf
    R, t = X_OS[:3, :3], X_OS[:3, 3]
    return surface_from_points(surf.name, surf.points @ R.T + t, surf.normals @ R.T)


def milk_carton_case(folder: str | Path, yaw: float = 0.7, shift_xy=(0.0, 0.0)):
    """PCL's milk-carton test as (frame, model points in O, X_CO truth): the cut-out carton ``milk.pcd``
    (true pose in the scene: identity) expressed in an object frame O whose z is the scene's table
    normal, origin on the table below the carton shifted by ``shift_xy`` (m) and turned by ``yaw``
    (rad); localizing it in the scene must return X_CO = the inverse of that move."""

    folder = Path(folder)
    pts, rgb = read_organized_pcd(folder / "milk_cartoon_all_small_clorox.pcd")
    frame = frame_from_organized(pts, rgb)
    X_CT = plane_seg(frame.depth, frame.K, None).X_RT
    milk_C = np.asarray(o3d.io.read_point_cloud(str(folder / "milk.pcd")).points, dtype=float)
    c = transform_points(invert(X_CT), milk_C)[:, :2].mean(axis=0) + np.asarray(shift_xy)
    X_CO = X_CT @ se3(rot_z(yaw), (c[0], c[1], 0.0))
    return frame, transform_points(invert(X_CO), milk_C), X_CO


def milk_carton_mesh(folder: str | Path, X_CO: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The carton's mesh ``milk_mesh_mm.ply`` (millimetres, in the scene's camera frame like
    ``milk.pcd``) as (vertices in O in millimetres, triangles) for the object frame of
    ``milk_carton_case``: a model file in millimetres, as users bring them. The reconstruction bulges
    below the carton's base, which the scan never saw; that part is flattened onto the table (z = 0 in
    O), where the carton stands."""

    mesh = o3d.io.read_triangle_mesh(str(Path(folder) / "milk_mesh_mm.ply"))
    v_C = np.asarray(mesh.vertices, dtype=float) / 1000.0
    v_O = transform_points(invert(X_CO), v_C)
    v_O[:, 2] = np.maximum(v_O[:, 2], 0.0)
    return v_O * 1000.0, np.asarray(mesh.triangles, dtype=np.int64)


def paste_box(frame: Frame, X_CB: np.ndarray, size) -> tuple[Frame, np.ndarray]:
    """``frame`` with a box of ``size`` (m, along B's axes, centred on B's origin) at X_CB placed in
    the scene: its depth replaces the frame's wherever it is nearer (ray cast per pixel), as an
    object standing in front of another would. Returns (the new frame, mask of the pixels the box
    now covers). The box reads noise-free: a test occluder, not a sensor model."""

    box = o3d.geometry.TriangleMesh.create_box(*size)
    v = np.asarray(box.vertices) - np.asarray(size, dtype=float) / 2
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(
        o3d.core.Tensor(transform_points(X_CB, v).astype(np.float32)),
        o3d.core.Tensor(np.asarray(box.triangles).astype(np.uint32)),
    )
    H, W = frame.depth.shape
    K = frame.K
    uu, vv = np.meshgrid(np.arange(W, dtype=float), np.arange(H, dtype=float))
    dirs = np.stack([(uu - K[0, 2]) / K[0, 0], (vv - K[1, 2]) / K[1, 1], np.ones_like(uu)], -1)
    rays = np.concatenate([np.zeros_like(dirs), dirs], -1).reshape(-1, 6).astype(np.float32)
    t = scene.cast_rays(o3d.core.Tensor(rays))["t_hit"].numpy().reshape(H, W)  # z, as dirs_z = 1
    depth = np.array(frame.depth, dtype=np.float32, copy=True)
    hit = np.isfinite(t) & ~(depth <= t)  # nearer than the reading, or where there was none
    depth[hit] = t[hit]
    return Frame(frame.rgb, depth, frame.K, frame.X_WC), hit


def box_in_front(
    frame: Frame, X_CO: np.ndarray, points_O: np.ndarray, offset: float, size, distance=0.15
) -> tuple[Frame, float]:
    """``frame`` with a box of ``size`` (m; its z the height) standing on the table (O's xy plane)
    between the object (points ``points_O`` in O, at X_CO) and the camera: ``distance`` metres from
    the object towards the camera, ``offset`` metres to the side. Returns the frame and the share
    of the object's points the box now hides (``paste_box``)."""
    cam = invert(X_CO)[:3, 3]
    c = np.asarray(points_O)[:, :2].mean(axis=0)
    d = (cam[:2] - c) / np.linalg.norm(cam[:2] - c)
    xy = c + distance * d + offset * np.array([-d[1], d[0]])
    X_OB = se3(rot_z(np.arctan2(d[1], d[0])), (xy[0], xy[1], size[2] / 2))
    out, hit = paste_box(frame, X_CO @ X_OB, size)
    m_C = transform_points(X_CO, points_O)
    K = frame.K
    H, W = frame.depth.shape
    u = np.clip(np.rint(K[0, 0] * m_C[:, 0] / m_C[:, 2] + K[0, 2]).astype(int), 0, W - 1)
    v = np.clip(np.rint(K[1, 1] * m_C[:, 1] / m_C[:, 2] + K[1, 2]).astype(int), 0, H - 1)
    return out, float(hit[v, u].mean())
