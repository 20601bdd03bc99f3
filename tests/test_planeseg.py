"""PlaneSeg: the table plane, the foreground clusters, and its refusals."""

import numpy as np
import pytest

from softgrasp.camera import RgbdCamera, look_at
from softgrasp.geometry import invert, transform_points
from softgrasp.params import TABLE
from softgrasp.perception.planeseg import PerceptionError, cluster_organized, plane_seg, table_frame
from softgrasp.sim.scene import TabletopScene


@pytest.fixture(scope="module")
def scene_frame():
    with TabletopScene(seed=11, n_blocks=3) as scene:
        frame = scene.render(noise="kinect", rng=np.random.default_rng(0))
        truth = [scene.X_WO(b) for b in scene.blocks]
    return frame, truth


def test_table_plane_and_one_segment_per_block(scene_frame):
    frame, truth = scene_frame
    ps = plane_seg(frame.depth, frame.K, frame.X_WC)
    n, d = ps.plane[:3], ps.plane[3]
    assert np.degrees(np.arccos(n[2])) < 0.1  # level table
    assert abs(-d - TABLE.top_height) < 0.0015  # at 75 cm
    assert ps.frame == "world" and ps.reason is None
    assert len(ps.segments) == len(truth)
    for (
        X
    ) in truth:  # every block has one segment whose centroid is within the block's half-diagonal
        dist = [np.linalg.norm(s.centroid[:2] - X[:2, 3]) for s in ps.segments]
        assert min(dist) < 0.035
    for s in ps.segments:  # segment points stand on the table, below the brick's stud tops
        h = s.points @ n + d
        assert h.min() > 0.004 and np.percentile(h, 90) < 0.0255 and h.max() < 0.04
        assert np.allclose(s.points.mean(axis=0), s.centroid)


def test_camera_frame_without_extrinsics(scene_frame):
    frame, _ = scene_frame
    ps_w = plane_seg(frame.depth, frame.K, frame.X_WC)
    ps_c = plane_seg(frame.depth, frame.K, None)
    assert ps_c.frame == "camera" and np.allclose(ps_c.X_RC, np.eye(4))
    up_C = invert(frame.X_WC)[:3, :3] @ np.array([0, 0, 1.0])
    assert np.degrees(np.arccos(ps_c.plane[:3] @ up_C)) < 0.1
    assert len(ps_c.segments) == len(ps_w.segments)
    cw = sorted(tuple(np.round(s.centroid, 4)) for s in ps_w.segments)
    cc = sorted(
        tuple(np.round(transform_points(frame.X_WC, s.centroid[None])[0], 4)) for s in ps_c.segments
    )
    assert np.allclose(cw, cc, atol=1e-4)
    # The table frame: z is the plane normal, its origin lies on the plane.
    X = ps_c.X_RT
    assert (
        np.allclose(X[:3, 2], ps_c.plane[:3])
        and abs(ps_c.plane[:3] @ X[:3, 3] + ps_c.plane[3]) < 1e-9
    )


def test_empty_table_gives_a_reason():
    with TabletopScene(seed=2, n_blocks=0) as scene:
        frame = scene.render(noise="kinect")
    ps = plane_seg(frame.depth, frame.K, frame.X_WC)
    assert ps.segments == [] and "table" in ps.reason


def test_no_depth_is_an_error(scene_frame):
    frame, _ = scene_frame
    with pytest.raises(PerceptionError, match="no valid reading"):
        plane_seg(np.full_like(frame.depth, np.nan), frame.K, frame.X_WC)
    with pytest.raises(PerceptionError, match="no valid reading"):
        plane_seg(np.zeros_like(frame.depth), frame.K, frame.X_WC)


def test_a_wall_is_not_a_table():
    """A camera looking horizontally at a wall, 1 m away: the only plane is vertical."""
    cam = RgbdCamera.mounted()
    X_WC = look_at((0, 0, 1.0), (1, 0, 1.0))
    depth = np.full((cam.intrinsics.height, cam.intrinsics.width), 1.0, dtype=np.float32)
    with pytest.raises(PerceptionError, match="no table plane"):
        plane_seg(depth, cam.K, X_WC)


def test_organized_clustering_splits_by_depth_and_bridges_holes():
    H, W = 40, 60
    depth = np.full((H, W), np.nan)
    depth[10:30, 10:25] = 1.0  # one patch ...
    depth[10:30, 25:40] = 1.1  # ... touching another 10 cm behind it in the image
    depth[:, 17] = np.nan  # a missing column through the first patch
    K = np.array([[500.0, 0, W / 2], [0, 500.0, H / 2], [0, 0, 1]])
    pix = np.flatnonzero(np.isfinite(depth.ravel()))
    from softgrasp.camera import deproject

    pts = deproject(depth, K, organized=True).reshape(-1, 3)[pix]
    labels = cluster_organized(pix, pts, (H, W), eps=0.006, radius_px=2)
    u = pix % W
    assert len(set(labels[u < 25])) == 1 and len(set(labels[u >= 25])) == 1
    assert labels[u < 25][0] != labels[u >= 25][0]


def test_table_frame_is_rigid():
    plane = np.array([0.0, 0.0, 1.0, -0.75])
    X = table_frame(plane, look_at((0.3, 0, 1.35), (0.72, 0, 0.75)))
    assert np.allclose(X[:3, :3].T @ X[:3, :3], np.eye(3)) and np.isclose(
        np.linalg.det(X[:3, :3]), 1
    )
    assert np.isclose(X[2, 3], 0.75) and np.allclose(X[:2, 3], [0.3, 0.0])


def test_a_larger_wall_behind_the_table_is_not_taken_for_it():
    """Depth of a table top (z = 0.75, x < 1.0) and a wall (x = 1.0) filling more of the image than
    the table: the table is found, with and without the camera pose."""
    cam = RgbdCamera.mounted()
    X_WC = look_at((0.3, 0.0, 1.2), (1.0, 0.0, 1.0))  # looking mostly at the wall
    H, W = cam.intrinsics.height, cam.intrinsics.width
    u, v = np.meshgrid(np.arange(W), np.arange(H))
    K = cam.K
    rays_C = np.stack([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], np.ones((H, W))], -1)
    rays_W = rays_C @ X_WC[:3, :3].T
    o = X_WC[:3, 3]
    with np.errstate(divide="ignore", invalid="ignore"):
        s_table = (0.75 - o[2]) / rays_W[..., 2]
        s_wall = (1.0 - o[0]) / rays_W[..., 0]
    hit_table = (s_table > 0) & (o[0] + s_table * rays_W[..., 0] < 1.0)
    s = np.where(
        hit_table, s_table, np.where(s_wall > 0, s_wall, np.nan)
    )  # s is the depth (z_C = 1)
    depth = s.astype(np.float32)
    assert (~hit_table).sum() > 1.5 * hit_table.sum()  # the wall is the larger plane
    ps = plane_seg(depth, K, X_WC)
    assert np.degrees(np.arccos(ps.plane[2])) < 0.5 and abs(ps.plane[3] + 0.75) < 1e-3
    ps_c = plane_seg(depth, K, None)
    up_C = X_WC[:3, :3].T @ np.array([0, 0, 1.0])
    assert np.degrees(np.arccos(ps_c.plane[:3] @ up_C)) < 0.5


def test_inside_hull_matches_the_hull_equations():
    """The raster-and-edges hull test keeps exactly the points every hull edge (grown by the
    margin) has inside, as the full (points x edges) test does, also past the hull's box where a
    grown sharp corner reaches."""
    from scipy.spatial import ConvexHull

    from softgrasp.perception.planeseg import _inside_hull

    rng = np.random.default_rng(3)
    sharp = np.array([[0.0, 0.0], [0.6, 0.05], [0.0, 0.1]])  # a sliver: its grown tip sticks out
    for hull_xy in (rng.normal(0, 0.2, (400, 2)), sharp):
        xy = rng.uniform(-0.8, 0.8, (20000, 2))
        eq = ConvexHull(hull_xy).equations
        for margin in (0.0, 0.02):
            want = np.all(xy @ eq[:, :2].T + eq[:, 2] <= margin, axis=1)
            got = _inside_hull(xy, hull_xy, margin)
            assert 100 < want.sum() < 19000 and np.array_equal(got, want)
    beyond = np.array([[0.6 + 0.1, 0.05]])  # past the box grown by 2 cm, inside the grown tip
    assert _inside_hull(beyond, sharp, 0.02)[0] and not _inside_hull(beyond, sharp, 0.0)[0]


def test_organized_clustering_matches_one_graph_of_every_window_pair():
    """The two-round components are those of the graph of every pair of points within the pixel
    window and eps, built directly (KD-tree on (pixel, depth) and one connected_components)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    rng = np.random.default_rng(5)
    H, W = 30, 40
    v, u = np.divmod(np.arange(H * W), W)
    pix = np.flatnonzero(rng.random(H * W) < 0.45)  # sparse: many joins only bridge a gap
    pts = np.column_stack([u, v, rng.integers(0, 3, H * W) * 0.004]).astype(np.float32)[pix]
    pts[:, :2] *= 0.0028  # 2.8 mm a pixel, depth in steps of 4 mm: no pair at eps exactly
    pairs = cKDTree(np.column_stack([u[pix], v[pix]])).query_pairs(
        2.0 * np.sqrt(2) + 1e-9, output_type="ndarray"
    )
    du, dv = (
        np.abs(u[pix][pairs[:, 0]] - u[pix][pairs[:, 1]]),
        np.abs(v[pix][pairs[:, 0]] - v[pix][pairs[:, 1]]),
    )
    d2 = ((pts[pairs[:, 0]] - pts[pairs[:, 1]]) ** 2).sum(1)
    keep = (du <= 2) & (dv <= 2) & (d2 < np.float32(0.006**2))
    e = pairs[keep]
    n = len(pix)
    want = connected_components(
        coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n)), directed=False
    )[1]
    got = cluster_organized(pix, pts, (H, W), eps=0.006, radius_px=2)
    assert 5 < want.max() < n / 3
    assert np.array_equal(got, want)
