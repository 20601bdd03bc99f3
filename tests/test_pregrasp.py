"""Algorithm 1: accuracy on rendered noisy frames, the likelihood's behaviour, refine(), real clouds."""

from pathlib import Path

import numpy as np
import pytest

from softgrasp.geometry import invert, pose_error, rot_z, se3, transform_points
from softgrasp.io import Frame
from softgrasp.models import BRICK, load_model
from softgrasp.perception.icp import (
    DepthView,
    _sampled_area,
    camera_visible,
    likelihood,
    outer_surface,
    prepare,
    refine,
    surface_from_points,
)
from softgrasp.perception.planeseg import PerceptionError
from softgrasp.perception.pregrasp import localize
from softgrasp.sim.scene import TabletopScene


@pytest.fixture(scope="module")
def brick():
    return load_model("duplo_2x4")


@pytest.fixture(scope="module")
def small_brick():
    return load_model("duplo_2x2")


def _render(seed, n=2, model="duplo_2x4"):
    with TabletopScene(seed=seed, n_blocks=n, model=model) as scene:
        frame = scene.render(noise="kinect", rng=np.random.default_rng(seed))
        return frame, [scene.X_WO(b) for b in scene.blocks]


@pytest.fixture(scope="module")
def two_blocks():
    return _render(21)


def _match(dets, truth, model):
    return [
        min((pose_error(d.X, X, model.symmetries) for d in dets), key=lambda e: e.translation)
        for X in truth
    ]


def test_finds_every_block_accurately(brick, two_blocks):
    frame, truth = two_blocks
    dets = localize(frame, [brick], step_deg=10)
    assert len(dets) == 2 and dets.reason is None
    for d in dets:
        assert d.frame == "world" and d.model == "duplo_2x4" and d.model_index == 0
        assert 0.5 < d.likelihood <= 1
        assert np.allclose(d.X[:3, :3].T @ d.X[:3, :3], np.eye(3), atol=1e-9)
    for e in _match(dets, truth, brick):
        assert e.mm < 2.0 and e.deg < 1.5
    assert set(dets.timings_ms) >= {"planeseg", "icp", "total"}


def test_camera_frame_poses_without_extrinsics(brick, two_blocks):
    frame, truth = two_blocks
    dets = localize(Frame(frame.rgb, frame.depth, frame.K, None), [brick])
    assert len(dets) == 2 and all(d.frame == "camera" for d in dets)
    truth_C = [invert(frame.X_WC) @ X for X in truth]
    for e in _match(dets, truth_C, brick):
        assert e.mm < 2.0 and e.deg < 1.5


def test_symmetric_half_turn_is_searched_once(brick, two_blocks):
    frame, _ = two_blocks
    dets = localize(frame, [brick], step_deg=10, keep_hypotheses=True)
    h = dets.hypotheses[0]
    assert len(h.theta0) == 18 and np.degrees(h.theta0.max()) == pytest.approx(170)
    assert h.X.shape == (18, 4, 4) and h.likelihood.shape == (18,)
    # Starts near the true angle converge to the detection; the winner's likelihood is the best.
    det = [d for d in dets if d.segment_index == h.segment_index][0]
    assert det.likelihood >= h.likelihood.max() - 0.02
    assert (h.likelihood > 0.5).sum() >= 3


def test_picks_the_right_model(brick, small_brick):
    """Blocks of the small model: the big model is rejected or loses on likelihood, and vice versa."""
    frame, truth = _render(5, 2, "duplo_2x2")
    dets = localize(frame, [brick, small_brick])
    assert len(dets) == 2 and {d.model_index for d in dets} == {1}
    only_big = localize(frame, [brick], min_likelihood=0.0)
    assert all(
        d.likelihood < 0.5 for d in only_big
    )  # a small segment explained, the model not covered
    assert all(d.coverage < 0.6 and d.fit > 0.8 for d in only_big)


def test_segment_larger_than_the_model_scores_low(brick, small_brick, two_blocks):
    frame, truth = two_blocks
    ps = localize(frame, [brick]).planeseg
    seg = ps.segments[0]
    view = DepthView(frame.depth, frame.K, frame.X_WC)
    X_true = min(truth, key=lambda X: np.linalg.norm(X[:2, 3] - seg.centroid[:2]))
    l_big, fit_big, cov_big = likelihood(seg.points, prepare(brick), X_true, view)
    l_small, fit_small, cov_small = likelihood(seg.points, prepare(small_brick), X_true, view)
    assert l_big > 0.6 and l_small < 0.5 and fit_small < 0.7 * fit_big
    # The size check rejects it before ICP.
    dets = localize(frame, [small_brick])
    assert len(dets) == 0 and len(dets.skipped) == 2 and "across" in dets.skipped[0][1]
    # A pose 3 cm off explains little.
    assert likelihood(seg.points, prepare(brick), X_true @ se3(None, (0.03, 0, 0)), view)[0] < 0.3


def test_repeatability_study(brick):
    from softgrasp.experiments.repeatability import localize_repeatedly
    from softgrasp.geometry import repeatability

    poses = [se3(rot_z(0.3), (0.70, 0.08, 0.7597)), se3(rot_z(-0.5), (0.74, -0.07, 0.7597))]
    truth, est = localize_repeatedly(poses, [brick], n=3, seed=5)
    assert len(truth) == 2 and all(len(e) == 3 and all(x is not None for x in e) for e in est)
    for X_true, Xs in zip(truth, est):
        rep = repeatability(Xs)
        assert np.all(rep.translation_std < 0.002) and np.degrees(rep.angle_std) < 1.5
        assert pose_error(rep.mean, X_true, brick.symmetries).mm < 2.0


def test_empty_scene_returns_a_reason(brick):
    frame, _ = _render(3, 0)
    dets = localize(frame, [brick])
    assert dets == [] and "table" in dets.reason


def test_bad_arguments(brick, two_blocks):
    frame, _ = two_blocks
    with pytest.raises(ValueError, match="positive"):
        localize(frame, [brick], step_deg=0)
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        localize(frame, [brick], min_likelihood=1.5)
    with pytest.raises(ValueError, match="at least one model"):
        localize(frame, [])
    with pytest.raises(PerceptionError, match="no valid reading"):
        localize(Frame(None, np.full_like(frame.depth, np.nan), frame.K, frame.X_WC), [brick])


def test_refine_converges_from_a_perturbed_pose(brick, two_blocks):
    frame, truth = two_blocks
    ps = localize(frame, [brick]).planeseg
    view = DepthView(frame.depth, frame.K, frame.X_WC)
    for seg in ps.segments:
        X_true = min(truth, key=lambda X: np.linalg.norm(X[:2, 3] - seg.centroid[:2]))
        X0 = X_true @ se3(rot_z(np.radians(8)), (0.008, -0.006, 0.003))
        X, l = refine(seg.points, brick, X0, view)
        e = pose_error(X, X_true, brick.symmetries)
        assert e.mm < 2.0 and e.deg < 2.0 and l > 0.5
        assert l > likelihood(seg.points, prepare(brick), X0, view)[0]


def test_outer_surface_leaves_out_the_cavity(brick):
    s = prepare(brick)
    assert s.z_order == 2
    assert np.all(s.normals[:, 2] > -0.1)  # nothing that faces the table
    inner_x = BRICK.length / 2 - BRICK.wall_thickness_x - 5e-4
    inner_y = BRICK.width / 2 - BRICK.wall_thickness_y - 5e-4
    cavity = (
        (np.abs(s.points[:, 0]) < inner_x)
        & (np.abs(s.points[:, 1]) < inner_y)
        & (s.points[:, 2] < BRICK.height / 2 - BRICK.top_thickness - 5e-4)
    )
    assert not cavity.any()
    pts, _ = outer_surface(brick.vertices, brick.triangles, 2000)
    assert 0.3 < len(pts) / 2000 < 0.9


def test_camera_visible_faces_the_camera(brick):
    s = prepare(brick)
    X_CO = se3(None, (0, 0, 0.8)) @ se3(np.diag([1.0, -1.0, -1.0]))  # top face towards the camera
    vis = camera_visible(s, X_CO)
    n_C = s.normals @ X_CO[:3, :3].T
    p_C = transform_points(X_CO, s.points)
    assert vis.any() and np.all((n_C[vis] * -p_C[vis]).sum(axis=1) > 0)
    top = s.points[:, 2] > BRICK.height / 2 - 1e-4
    assert vis[top].mean() > 0.5 and not vis[s.normals[:, 2] < -0.5].any()


def test_point_model_surface_validation():
    with pytest.raises(ValueError, match="at least 10 points"):
        surface_from_points("x", np.zeros((3, 3)), np.ones((3, 3)))


PCL_TABLETOP = Path(__file__).parent / "data" / "pcl_tabletop"


def test_real_milk_carton():
    from softgrasp.perception.organized import milk_carton_case, surface_from_cloud

    frame, milk_O, X_CO = milk_carton_case(PCL_TABLETOP, yaw=0.9, shift_xy=(0.01, -0.02))
    model = surface_from_cloud("milk", milk_O, viewpoint=invert(X_CO)[:3, 3])
    dets = localize(frame, [model])
    assert len(dets.planeseg.segments) > 10
    assert len(dets) >= 1
    best = max(dets, key=lambda d: d.likelihood)
    e = pose_error(best.X, X_CO)
    assert best.frame == "camera" and e.mm < 3.0 and e.deg < 1.0


@pytest.fixture(scope="module")
def real_carton():
    """The real cluttered frame, the carton's true pose, and its millimetre mesh as a user's model."""
    from softgrasp.models import Model
    from softgrasp.perception.organized import milk_carton_case, milk_carton_mesh

    frame, milk_O, X_CO = milk_carton_case(PCL_TABLETOP, yaw=0.9, shift_xy=(0.01, -0.02))
    v, tri = milk_carton_mesh(PCL_TABLETOP, X_CO)
    return frame, milk_O, X_CO, Model("milk_mesh", v / 1000.0, tri)


def _carton_rank(dets, X_CO):
    ranked = sorted(dets, key=lambda d: -d.likelihood)
    for i, d in enumerate(ranked):
        e = pose_error(d.X, X_CO)
        if e.mm < 10:
            return i + 1, e, d
    return None, None, None


def test_real_mesh_model_first_on_default_settings(real_carton):
    frame, _, X_CO, mesh = real_carton
    dets = localize(frame, [mesh])
    rank, e, d = _carton_rank(dets, X_CO)
    assert rank == 1 and e.mm < 3.0 and e.deg < 1.0 and d.likelihood > 0.7
    assert all(x is d for x in dets)  # nothing else in the clutter passes as the carton


def test_real_carton_half_hidden_behind_a_nearer_object(real_carton):
    """A box standing in front of the carton hides about half of it: the hidden surface is unknown,
    not missing, so the carton still comes first with default settings."""
    frame, milk_O, X_CO, mesh = real_carton
    from softgrasp.perception.organized import box_in_front

    fr, hidden = box_in_front(frame, X_CO, milk_O, -0.04, (0.05, 0.08, 0.30))
    assert 0.4 < hidden < 0.6
    dets = localize(fr, [mesh])
    rank, e, d = _carton_rank(dets, X_CO)
    assert rank == 1 and e.mm < 3.0 and e.deg < 1.0 and d.likelihood > 0.7
    # The occluder costs the correct pose almost nothing.
    view = DepthView(frame.depth, frame.K, np.eye(4))
    seg = dets.planeseg.segments[d.segment_index].points
    _, _, cov_hidden = likelihood(seg, prepare(mesh), X_CO, DepthView(fr.depth, fr.K, np.eye(4)))
    _, _, cov_clear = likelihood(seg, prepare(mesh), X_CO, view)
    assert cov_hidden > cov_clear - 0.05


def test_real_carton_with_a_band_of_depth_missing(real_carton):
    frame, milk_O, X_CO, mesh = real_carton
    m_C = transform_points(X_CO, milk_O)
    v = np.rint(frame.K[1, 1] * m_C[:, 1] / m_C[:, 2] + frame.K[1, 2]).astype(int)
    depth = frame.depth.copy()
    lo, hi = np.percentile(v, [30, 60]).astype(int)
    depth[lo:hi] = np.nan  # a band across the whole image, through the carton's middle
    dets = localize(Frame(frame.rgb, depth, frame.K, None), [mesh])
    rank, e, _ = _carton_rank(dets, X_CO)
    assert rank == 1 and e.mm < 3.0 and e.deg < 1.0
    # The band splits the carton into two segments; both find it, and it is reported once.
    assert len(dets) == 1 and any("the same milk_mesh" in why for _, why in dets.skipped)


def test_real_frame_with_many_segments(real_carton):
    """Smaller clusters kept (20 points, not 40) split the clutter into 60-150 segments; the carton
    still comes first and alone."""
    from softgrasp.perception.planeseg import PlaneSegParams
    from softgrasp.perception.pregrasp import LocalizeParams

    frame, _, X_CO, mesh = real_carton
    params = LocalizeParams(planeseg=PlaneSegParams(min_segment_points=20), min_points=20)
    dets = localize(frame, [mesh], params=params)
    assert 60 <= len(dets.planeseg.segments) <= 150
    rank, e, _ = _carton_rank(dets, X_CO)
    assert rank == 1 and len(dets) == 1 and e.mm < 3.0


def test_likelihood_kernels_widen_with_depth():
    from softgrasp.perception.icp import LikelihoodParams

    p = LikelihoodParams()
    assert p.axial_sigma(0.4) == pytest.approx(0.0012)
    assert p.axial_sigma(1.5) == pytest.approx(0.0012 + 0.0019 * 1.21)
    # At the simulated scenes' distance the kernels are the fixed 3 mm and 4 mm.
    assert np.hypot(p.sigma, p.axial_sigma(0.73)) == pytest.approx(0.003, abs=2e-5)
    assert np.hypot(p.sigma_depth, p.axial_sigma(0.73)) == pytest.approx(0.004, abs=2e-5)


def test_missing_organized_cloud_is_named(tmp_path):
    from softgrasp.perception.organized import read_organized_pcd

    with pytest.raises(FileNotFoundError, match="does not exist"):
        read_organized_pcd(tmp_path / "scene.pcd")


def test_resting_pose_views_share_one_grid_looked_up_through_the_rotation():
    """A further resting pose is the all-round surface turned by its rotation: the grid's nearest
    sample of a point near the turned surface is within a grid cell of the exact nearest sample,
    its tangent plane is that sample's, and the pose's area leaves out the face it rests on."""
    from scipy.spatial import cKDTree

    from softgrasp.models import Model

    v = np.array([[x, y, z] for x in (0, 0.12) for y in (0, 0.06) for z in (0, 0.03)], float)
    tri = np.array(  # a closed 12 x 6 x 3 cm box, outward faces
        [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
         [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]]
    )  # fmt: skip
    surf = prepare(Model("box", v - v.mean(axis=0), tri))
    assert len(surf.rest_rotations) == 6  # every face (no symmetry given)
    for k in range(1, 6):
        R, view = surf.rest_rotations[k], surf.rested(k)
        assert view is surf.rested(k)  # built once
        assert np.allclose(view.points, surf.all_round.points @ R.T)
        q = view.points[::7] + np.random.default_rng(k).normal(0, 0.001, (len(view.points[::7]), 3))
        exact = cKDTree(view.points).query(q)[0]
        grid = np.linalg.norm(q - view.points[view.lookup(q)], axis=1)
        assert np.all(grid <= exact + np.sqrt(3) * view.grid_res)
        pl = view.tangent_planes(q)
        j = view.lookup(q)
        assert np.allclose(pl[:, :3], view.normals[j], atol=1e-5)
        assert np.allclose(pl[:, 3], (view.normals[j] * view.points[j]).sum(1), atol=1e-6)
        # the pose's height is the box's extent along the direction R turns up
        assert view.height == pytest.approx(np.ptp(surf.mesh[0] @ R[2]), abs=0.003)
        assert view.area < _sampled_area(view.points)  # the face on the table is not counted


def test_planar_icp_of_several_resting_poses_in_one_batch_equals_one_run_each():
    """table_icp over the views of one grid at once (each state through its view's rotation,
    pruned among its view's states) converges to the states of one run per view."""
    from softgrasp.models import Model
    from softgrasp.perception.icp import IcpParams, in_plane_starts, table_icp

    v = np.array([[x, y, z] for x in (0, 0.12) for y in (0, 0.06) for z in (0, 0.03)], float)
    tri = np.array(
        [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
         [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]]
    )  # fmt: skip
    surf = prepare(Model("box", v - v.mean(axis=0), tri))
    views = [surf.rested(k) for k in (0, 1, 2)]
    rng = np.random.default_rng(2)
    pts = views[1].points[views[1].points[:, 2] > views[1].z_min + 0.002][::9]
    pts = pts + rng.normal(0, 0.0008, pts.shape) + [0.006, -0.004, -views[1].z_min]
    p = IcpParams()
    kw = dict(cauchy=p.cauchy, prune_after=p.prune_after, keep=p.keep, coarse_stride=2)
    starts = [in_plane_starts(np.array([0.0, 0.0, -w.z_min]), 10.0, w.z_order) for w in views]
    group = np.concatenate([np.full(len(st), g) for g, st in enumerate(starts)])
    s, score, g = table_icp(
        pts, surf, np.concatenate(starts), p.planar_schedule, views=views, group=group, **kw
    )
    for k, w in enumerate(views):
        s1, score1 = table_icp(pts, w, starts[k], p.planar_schedule, **kw)
        assert np.allclose(s[g == k], s1, atol=1e-9) and np.allclose(score[g == k], score1)
    assert len(np.unique(g)) == 3 and len(s) == 3 * p.keep  # pruned view by view
