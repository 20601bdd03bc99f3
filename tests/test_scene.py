import numpy as np
import pytest

from softgrasp.cli import VERBS, main
from softgrasp.geometry import invert, rectangle_gap, transform_points
from softgrasp.io import load_frame, load_truth
from softgrasp.models import load_model
from softgrasp.params import BRICK, TABLE
from softgrasp.sim.scene import (
    PLACEMENT_MARGIN,
    TabletopScene,
    grasp_keep_clear,
    random_block_poses,
)


def test_random_poses_are_upright_separate_and_inside_the_workspace():
    model = load_model("duplo_2x4")
    poses = random_block_poses(np.random.default_rng(0), 6, model)
    x0, x1, y0, y1 = TABLE.workspace
    centres = np.array([X[:2, 3] for X in poses])
    assert (
        (centres[:, 0] > x0) & (centres[:, 0] < x1) & (centres[:, 1] > y0) & (centres[:, 1] < y1)
    ).all()
    gaps = [np.linalg.norm(a - b) for i, a in enumerate(centres) for b in centres[i + 1 :]]
    assert min(gaps) >= np.hypot(*model.extent[:2])
    assert all(np.allclose(X[:3, 2], (0, 0, 1)) for X in poses)


def _yaw(X):
    return float(np.arctan2(X[1, 0], X[0, 0]))


def test_bricks_drawn_for_the_robot_keep_clear_of_the_open_hand_at_each_other():
    model = load_model("duplo_2x4")
    keep, half = grasp_keep_clear(), model.extent[:2] / 2
    gaps, redrawn = [], 0
    for seed in range(40):
        free = random_block_poses(np.random.default_rng(seed), 2, model)
        poses = random_block_poses(np.random.default_rng(seed), 2, model, keep_clear=keep)
        a, b = ((X[:2, 3], _yaw(X)) for X in poses)
        gaps += [rectangle_gap(*a, keep, *b, half), rectangle_gap(*b, keep, *a, half)]
        redrawn += not np.array_equal(np.array(free), np.array(poses))
    assert min(gaps) >= PLACEMENT_MARGIN
    assert 0 < redrawn < 40  # close pairs are redrawn; the rest are the scenes drawn without it


def test_the_keep_clear_rectangle_holds_both_open_hands_seen_from_above():
    from softgrasp.sim.hand_rig import Rig

    def footprint(kind):
        """Half extents along E's x, y of the fingers' parts below the brick's top (the soft palm's
        post, the only other such part, stands on the studs inside the brick's outline)."""
        rig = Rig(kind, brick=False, gravity=False)
        try:
            rig.wait(0.3)
            c, E = rig.client, rig.true_tool_pose()[:3, 3]
            fingers = [
                j
                for j in range(c.getNumJoints(rig.body))
                if c.getJointInfo(rig.body, j)[12].decode().startswith("finger")
            ]
            boxes = [np.array(c.getAABB(rig.body, j)) - E for j in fingers]
            low = [box for box in boxes if box[0, 2] < BRICK.height]
            return np.max([np.abs(box[:, :2]) for box in low], axis=(0, 1))
        finally:
            rig.close()

    keep_O = np.array(grasp_keep_clear())
    keep_E = keep_O[::-1]  # E's x along O's y at the top grasp
    soft, hard = footprint("soft"), footprint("hard")
    assert soft == pytest.approx(keep_E, abs=0.5e-3)  # the soft hand is the rule (AABB: exact here)
    assert np.all(hard < keep_E)


def test_too_many_blocks_is_a_clear_error():
    with pytest.raises(ValueError, match="40 blocks cannot fit"):
        random_block_poses(np.random.default_rng(0), 40, load_model("duplo_2x4"))


def test_settled_blocks_rest_on_the_table_where_they_were_put():
    with TabletopScene(seed=3, n_blocks=3) as scene:
        for block in scene.blocks:
            X = scene.X_WO(block)
            assert X[2, 3] == pytest.approx(TABLE.top_height + BRICK.height / 2, abs=5e-4)
            assert X[2, 2] > np.cos(np.radians(0.5))
        truth = scene.truth()
    assert truth["seed"] == 3 and len(truth["objects"]) == 3


def test_a_brick_on_the_table_stands_on_its_walls_not_its_recessed_tubes():
    with TabletopScene(seed=3, n_blocks=1) as scene:
        c, (block,) = scene.client, scene.blocks
        c.stepSimulation()  # a contact query needs one collision pass since the last reset
        points = c.getContactPoints(bodyA=block.body, bodyB=scene.table)
        assert points
        p_O = transform_points(invert(scene.X_WO(block)), np.array([cp[5] for cp in points]))
        # Every point is under a wall: within a wall's thickness of the outline, at the bottom.
        from_edge = np.minimum(
            BRICK.length / 2 - np.abs(p_O[:, 0]), BRICK.width / 2 - np.abs(p_O[:, 1])
        )
        assert from_edge.max() < max(BRICK.wall_thickness_x, BRICK.wall_thickness_y) + 1e-4
        assert p_O[:, 2] == pytest.approx(-BRICK.height / 2, abs=5e-4)


def test_settled_bricks_sleep_until_something_touches_them():
    with TabletopScene(seed=3, n_blocks=2) as scene:
        c = scene.client
        resting, struck = scene.blocks
        c.stepSimulation()  # the step that puts them to sleep still moves them (by a micrometre)
        before = [scene.X_WO(b) for b in scene.blocks]
        for _ in range(240):
            c.stepSimulation()
        # Asleep: left out of the solve, not a micrometre of contact jitter.
        assert np.array_equal(scene.X_WO(resting), before[0])
        # A steel ball dropped on the other wakes it: the contact moves it.
        top = scene.X_WO(struck)[:3, 3] + (0.012, 0.0, 0.03)
        ball = c.createMultiBody(
            0.2, c.createCollisionShape(c.GEOM_SPHERE, radius=0.01), -1, top.tolist()
        )
        for _ in range(240):
            c.stepSimulation()
        assert c.getBasePositionAndOrientation(ball)[0][2] < top[2] - 0.005  # it landed
        assert not np.array_equal(scene.X_WO(struck), before[1])


def test_same_seed_same_scene_different_seed_different_scene():
    def poses(seed):
        with TabletopScene(seed=seed, n_blocks=2) as s:
            return [s.X_WO(b) for b in s.blocks]

    assert np.array_equal(np.array(poses(11)), np.array(poses(11)))
    assert not np.allclose(np.array(poses(11)), np.array(poses(12)))


def test_scene_cli_writes_the_frame_contract_byte_identically(tmp_path, capsys):
    for name in ("a", "b"):
        assert main(["scene", "--seed", "4", "--out", str(tmp_path / name), "--blocks", "2"]) == 0
    assert (tmp_path / "a" / "depth.png").read_bytes() == (
        tmp_path / "b" / "depth.png"
    ).read_bytes()
    assert (tmp_path / "a" / "rgb.png").read_bytes() == (tmp_path / "b" / "rgb.png").read_bytes()
    frame = load_frame(tmp_path / "a")
    assert frame.depth.shape == (480, 640) and frame.rgb.shape == (480, 640, 3)
    assert frame.X_WC is not None
    assert len(load_truth(tmp_path / "a")["objects"]) == 2
    assert "wrote" in capsys.readouterr().out


def test_scene_cli_errors_name_the_problem(tmp_path, capsys):
    with pytest.raises(SystemExit) as e:
        main(["scene", "--seed", "1", "--out", str(tmp_path), "--blocks", "40"])
    assert e.value.code == 2
    assert "40 blocks cannot fit" in capsys.readouterr().err
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(SystemExit):
        main(["scene", "--seed", "1", "--out", str(blocker / "x"), "--blocks", "1"])
    assert "cannot write frame folder" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["scene", "--seed", "1", "--out", str(tmp_path), "--blocks", "-2"])
    assert "must be 1 or more" in capsys.readouterr().err


@pytest.mark.parametrize("verb", [v.__name__.rsplit(".", 1)[-1] for v in VERBS])
def test_every_verb_has_help(verb, capsys):
    with pytest.raises(SystemExit) as e:
        main([verb, "--help"])
    assert e.value.code == 0
    assert "usage: softgrasp " + verb in capsys.readouterr().out
