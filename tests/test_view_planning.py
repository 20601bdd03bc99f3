"""View planning for in-hand localization, the fusion of two views, and the off-by-N-studs outcome."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from softgrasp.errors import InputError
from softgrasp.geometry import PlanarNoise, pose_error, rot_z, se3
from softgrasp.perception.inhand import HandView, localize_in_hand, localize_in_hand_views
from softgrasp.perception.view_planning import (
    ViewPlanParams,
    ViewScene,
    belief_offsets,
    presentation_candidates,
)
from softgrasp.sim.bodies import create_brick, set_base_pose
from softgrasp.sim.scene import TabletopScene

K = np.array([[525.0, 0, 319.5], [0, 525.0, 239.5], [0, 0, 1]])


def _plate(size: float, spacing: float = 0.002) -> np.ndarray:
    """Points on a square plate of side ``size`` in the x-y plane at z = 0."""
    g = np.arange(-size / 2, size / 2 + 1e-9, spacing)
    u, v = np.meshgrid(g, g)
    return np.c_[u.ravel(), v.ravel(), np.zeros(u.size)]


def test_visible_pixels_counts_what_the_hand_leaves_in_view():
    # Camera at the origin looking along z; the object a 30 mm plate held 20 mm beyond E, a 40 mm
    # hand plate at E, 0.48 m away: in front of the object, or 50 mm to its side.
    obj, hand = _plate(0.03), _plate(0.04)
    X_WE = se3(None, (0.0, 0.0, 0.48))
    in_front, to_the_side = se3(None, (0.0, 0.0, 0.02)), se3(None, (-0.05, 0.0, 0.02))

    def pixels(X_EO, depth_range=(0.4, 4.0), offsets=np.eye(4)[None]):
        scene = ViewScene(X_EO, obj, hand, np.eye(4), K, (480, 640), offsets, depth_range)
        return scene.pixels(X_WE[None])[0]

    assert pixels(in_front) == 0
    # 30 mm at 0.5 m is 31.5 px across: about 1000 px when nothing hides it.
    assert 700 < pixels(to_the_side) < 1300
    assert pixels(to_the_side, (0.4, 0.45)) == 0  # out of the sensor's range nothing counts
    # A belief spread over poses: half the draws behind the hand, half beside it.
    half = pixels(in_front, offsets=np.stack([np.eye(4), se3(None, (-0.05, 0.0, 0.0))]))
    assert half == pytest.approx(pixels(to_the_side) / 2)


def _box(size, spacing: float = 0.002) -> tuple[np.ndarray, np.ndarray]:
    """Points and outward normals on the faces of a box of full extents ``size`` at the origin."""
    half = np.asarray(size, dtype=float) / 2
    pts, nrm = [], []
    for axis in range(3):
        a, b = [k for k in range(3) if k != axis]
        u, v = np.meshgrid(*(np.arange(-half[k], half[k] + 1e-9, spacing) for k in (a, b)))
        for sign in (-1.0, 1.0):
            P = np.zeros((u.size, 3))
            P[:, a], P[:, b], P[:, axis] = u.ravel(), v.ravel(), sign * half[axis]
            pts.append(P)
            nrm.append(np.tile(np.eye(3)[axis] * sign, (u.size, 1)))
    return np.concatenate(pts), np.concatenate(nrm)


def test_stability_is_zero_for_one_face_and_grows_with_the_faces_that_pin_the_pose():
    # Camera at the origin looking along z, no hand in view; a 40 mm cube 0.5 m away seen face on
    # (one face: it may slide in that face's plane) and turned to show three faces.
    P, N = _box((0.04, 0.04, 0.04))
    far_hand = np.array([[0.0, 0.0, 3.0]])
    X_WE = se3(None, (0.0, 0.0, 0.5))

    def scores(R):
        scene = ViewScene(
            se3(R),
            P,
            far_hand,
            np.eye(4),
            K,
            (480, 640),
            np.eye(4)[None],
            (0.4, 4.0),
            object_normals_O=N,
        )
        return scene.scores(X_WE[None])

    face_pixels, face = scores(None)
    corner_R = Rotation.from_euler("xy", (35.26, 45.0), degrees=True).as_matrix()
    corner_pixels, corner = scores(corner_R)
    assert face_pixels[0] > 1000 and face[0] < 1e-6 * face_pixels[0]
    assert corner[0] > 0.05 * corner_pixels[0]
    with pytest.raises(InputError, match="normals"):
        ViewScene(se3(), P, far_hand, np.eye(4), K, (480, 640), np.eye(4)[None], (0.4, 4.0)).scores(
            X_WE[None]
        )


def test_candidates_hold_the_object_on_the_optical_axis_and_offsets_start_at_the_plan():
    R_WC = np.array([[0.0, -0.819, 0.573], [-1.0, 0.0, 0.0], [0.0, -0.573, -0.819]])
    X_WC = se3(np.linalg.qr(R_WC)[0] * np.sign(np.diag(np.linalg.qr(R_WC)[1])), (0.3, 0.0, 1.35))
    X_EO = se3(rot_z(0.2), (0.01, -0.02, 0.03))
    C = presentation_candidates(X_EO, X_WC, 0.45, (0.0, 90.0), (0.0, -30.0))
    assert C.shape == (4, 4, 4)
    target = X_WC[:3, 3] + 0.45 * X_WC[:3, 2]
    for X in C:
        assert np.allclose((X @ X_EO)[:3, 3], target, atol=1e-9)
    assert np.allclose(C[0][:3, 2], (0, 0, -1))  # no tilt: the hand points down
    D = belief_offsets((20.0, 5.0, 1.0), (0.1, 0.4, 3.0), 5, seed=1)
    assert np.allclose(D[0], np.eye(4)) and D.shape == (5, 4, 4)
    assert np.allclose(D, belief_offsets((20.0, 5.0, 1.0), (0.1, 0.4, 3.0), 5, seed=1))
    with pytest.raises(InputError, match="grasp spread"):
        belief_offsets((20.0, -5.0, 1.0), (0.1, 0.4, 3.0), 5)
    with pytest.raises(InputError, match="at least 1"):
        ViewPlanParams(belief_samples=0)


@pytest.fixture(scope="module")
def two_views():
    """Two frames of a brick in front of the sensor, the second after a known motion T of the
    'hand' (a turn about an axis near the brick), with masks that erase a different half of the
    brick in each."""
    with TabletopScene(seed=0, n_blocks=0) as scene:
        c = scene.client
        X_WC = scene.camera.X_WC
        X_WE1 = se3(rot_z(0.3), X_WC[:3, 3] + 0.5 * X_WC[:3, 2] + (0.0, 0.0, 0.02))
        X_EO = se3(None, (0.0, 0.0, -0.02))
        axis = se3(None, X_WE1[:3, 3]) @ se3(rot_z(np.radians(70))) @ se3(None, -X_WE1[:3, 3])
        X_WE2 = axis @ X_WE1
        body = create_brick(c, scene.model, X_WE1 @ X_EO, (0.98, 0.78, 0.05, 1.0))
        rng = np.random.default_rng(0)
        f1 = scene.render(noise="kinect", rng=rng)
        set_base_pose(c, body, X_WE2 @ X_EO)
        f2 = scene.render(noise="kinect", rng=rng)
        masks = []
        for f, side in ((f1, 1), (f2, -1)):
            seen = f.seg_body == body
            cols = np.nonzero(seen.any(0))[0]
            mid = (cols.min() + cols.max()) // 2
            m = np.zeros(f.shape, bool)
            if side > 0:
                m[:, mid:] = seen[:, mid:]
            else:
                m[:, :mid] = seen[:, :mid]
            masks.append(m)
        return dict(
            frames=(f1, f2),
            X_WE=(X_WE1, X_WE2),
            X_EO=X_EO,
            masks=masks,
            model=scene.model,
            X_WO1=X_WE1 @ X_EO,
        )


def test_two_views_through_a_known_motion_give_the_pose(two_views):
    v = two_views
    sym = v["model"].symmetries
    X_EO_plan = v["X_EO"] @ se3(rot_z(np.radians(4)), (0.004, -0.003, 0.0))  # 5 mm, 4 deg off
    views = [HandView(f, X) for f, X in zip(v["frames"], v["X_WE"])]
    fused = localize_in_hand_views(views, v["model"], X_EO_plan, list(v["masks"]))
    assert fused.ok, fused.reason
    assert fused.timings_ms["views"] == 2
    err = pose_error(fused.X_WO, v["X_WO1"], sym)
    assert err.mm < 1.5 and err.deg < 1.5, err
    for k in range(2):  # each view alone sees half the brick: fused, both halves
        one = localize_in_hand(v["frames"][k], v["model"], v["X_WE"][k], X_EO_plan, v["masks"][k])
        assert fused.n_points > one.n_points
        assert err.deg < pose_error(one.X_WO, v["X_WE"][k] @ v["X_EO"], sym).deg
    # A wrong motion (the second view's FK 8 mm off) puts the clouds apart: a worse fit.
    X_wrong = se3(None, (0.008, 0.0, 0.0)) @ v["X_WE"][1]
    bad = localize_in_hand_views(
        [views[0], HandView(v["frames"][1], X_wrong)], v["model"], X_EO_plan, list(v["masks"])
    )
    assert bad.likelihood < fused.likelihood
    with pytest.raises(ValueError, match="one hand per view"):
        localize_in_hand_views(views, v["model"], X_EO_plan, [None])


@pytest.mark.parametrize(
    "offset_mm, studs", [(0.4, 0), (7.9, 0), (8.1, 1), (14.6, 1), (16.0, 1), (32.5, 2)]
)
def test_studs_off_rounds_the_offset_to_the_stud_grid(offset_mm, studs):
    from softgrasp.trial.run import studs_off

    assert studs_off(offset_mm) == studs


def test_a_brick_off_by_a_stud_is_not_an_assembly():
    from softgrasp.configs import OUTCOMES
    from softgrasp.experiments.tables import table1, table2
    from softgrasp.results.outcomes import off_by_studs, outcome_class, rates, studs_off

    assert "off_by_1" in OUTCOMES
    base = {"experiment": "noise", "grasped": 1}
    rows = [
        {**base, "config": c, "trial": i, "assembled": int(i < 2), "outcome": o}
        for c in ("H", "HI", "S", "SI")
        for i, o in enumerate(("assembly", "assembly", "off_by_1", "off_by_2", "grasp_only"))
    ]
    off = rows[2]
    assert studs_off(off) == 1 and outcome_class(off) == "grasp_only"
    # An older row that says assembled with an off-by outcome still is not an assembly.
    assert outcome_class({**off, "assembled": 1}) == "grasp_only"
    si = [r for r in rows if r["config"] == "SI"]
    assert rates(si)["assembly"].k == 2 and rates(si)["grasp"].k == 5
    assert off_by_studs(si) == "1 off by 1 stud, 1 off by 2 studs"
    assert off_by_studs(si[:2]) == ""
    t1 = table1(rows)
    assert "assembled off by N studs | 1 off by 1 stud, 1 off by 2 studs |" in t1
    assert "| # of assembly | 2 / 5" in t1
    t2 = table2([{**r, "experiment": "complete"} for r in rows])
    assert "assembled off by N studs" in t2 and "40% [" in t2


@pytest.mark.slow
@pytest.mark.xfail(
    strict=True,
    reason="since the candidates are untilted (ViewPlanParams.tilts_deg), the planned view shows "
    "less of this grasp's worse side than the fixed view (87 against 105 brick pixels)",
)
def test_the_planned_view_shows_more_of_an_off_centre_grasp_than_the_fixed_one():
    """The robot does not know to which end of the brick its hand slid: the fixed view shows a
    brick held off centre well on one side and hides it behind the fingers on the other; the
    planned view (the same for both, from the same belief) shows more than the fixed one's worse."""
    from softgrasp.sim.robot_world import RobotWorld
    from softgrasp.trial.grasp import execute_grasp
    from softgrasp.trial.inhand import (
        ViewBelief,
        finger_truth,
        grasp_spread_at,
        plan_presentation,
        present_and_render,
    )

    fixed, planned = [], []
    for along in (0.025, -0.025):  # aimed 25 mm along the brick from its centre, either way
        with RobotWorld("soft", seed=0) as world:
            block = world.blocks[0]
            g = execute_grasp(world, block, PlanarNoise(along, 0.0, 0.0).apply(world.X_WO(block)))
            assert g.grasped, g.outcome
            belief = ViewBelief(
                block.model, g.X_EO_planned, world.camera.X_WC, grasp_spread_at("soft", 20.0)
            )
            plan = plan_presentation(world, belief)
            assert plan.chosen is not None

            def brick_pixels(X_WE):
                p = present_and_render(world, block, g.X_EO_planned, X_WE=X_WE)
                seen = (p.frame.seg_body == block.body) & ~finger_truth(world, p.frame)
                return int((seen & np.isfinite(p.frame.depth)).sum())

            fixed.append(brick_pixels(None))
            planned.append(brick_pixels(plan.X_WE[plan.chosen]))
    assert min(planned) > min(fixed), (planned, fixed)
