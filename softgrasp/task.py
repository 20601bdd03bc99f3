"""The block-assembly trial of the paper's Sec. 3, stage by stage, decided by physics.

scene -> pre-grasp pose -> grasp (hard or soft hand) -> in-hand localization (HI, SI) ->
carry above the other block -> insert with X_bar_1^0 (directly on top, studs into the cavity)
-> lift. The assembly succeeds, as in the paper, when both bricks rise together: the lower brick's
height after the lift, which only the stud clutch (``sim.clutch``, engaged by contact alone) can
give it. Nothing in the test reads the intended pose; the record's ``stack_offset_mm`` says how
far from X_bar_1^0 the bricks ended (16 mm: clutched one stud over).

Scenarios: ``noise`` (Sec. 3.1: fixed poses, the left block picked at the mean of repeated
localizations perturbed by Eq. 1-2) and ``complete`` (Sec. 3.2: random poses from the seed, one
noisy frame localized with the estimated calibration, a random block picked). Every belief the
robot acts on comes from perception or the noise; simulator truth only scores the trial.
Poses are 4x4 world-frame (W) matrices, metres; noise is (x mm, y mm, theta deg) in the block's frame.
"""

from __future__ import annotations

import functools
import time
from pathlib import Path

import numpy as np

from .geometry import PlanarNoise, invert, pose_error, rot_z, se3
from .models import load_model
from .params import ASSEMBLY, BRICK, GRASP, TABLE, AssemblyParams
from .sim.robot_world import RobotWorld

#: Configurations: hand and whether in-hand object localization (IOL) runs. The hands differ only
#: in their physics; every other setting is shared.
CONFIGS = {"H": ("hard", False), "HI": ("hard", True), "S": ("soft", False), "SI": ("soft", True)}
SCENARIOS = ("noise", "complete")
#: Trial outcomes: the paper's three, plus two ways a trial can end early.
OUTCOMES = ("failure", "grasp_only", "assembly", "unreachable", "knocked_off")

MEAN_POSES_FILE = "noise_mean_poses.json"


def check_config(config: str) -> tuple[str, bool]:
    """(hand, uses IOL) of a configuration name, or a ValueError naming the choices."""
    if config not in CONFIGS:
        raise ValueError(f"unknown config {config!r}: choose one of {', '.join(CONFIGS)}")
    return CONFIGS[config]


def check_scenario(scenario: str) -> str:
    if scenario not in SCENARIOS:
        raise ValueError(f"unknown scenario {scenario!r}: choose one of {', '.join(SCENARIOS)}")
    return scenario


def check_noise(noise) -> tuple[float, float, float] | None:
    """Noise as three finite floats (x mm, y mm, theta deg), or None."""
    if noise is None:
        return None
    try:
        values = tuple(float(v) for v in noise)
    except (TypeError, ValueError):
        raise ValueError(f"noise must be three numbers (x mm, y mm, theta deg), got {noise!r}") from None
    if len(values) != 3 or not all(np.isfinite(values)):
        raise ValueError(f"noise must be three finite numbers (x mm, y mm, theta deg), got {noise!r}")
    return values


def planar_noise(noise_mm_deg) -> PlanarNoise:
    """Eq. (2) noise from (x mm, y mm, theta deg)."""
    dx, dy, dth = noise_mm_deg
    return PlanarNoise(dx * 1e-3, dy * 1e-3, float(np.radians(dth)))


# --- Scene ------------------------------------------------------------------------------------


def noise_scene_poses(p: AssemblyParams = ASSEMBLY) -> list[np.ndarray]:
    """Placement poses X_WO of the noise scenario's two blocks (picked one first: larger y)."""
    z = TABLE.top_height + BRICK.height / 2
    poses = [se3(rot_z(np.radians(yaw)), (x, y, z)) for x, y, yaw in p.noise_scene]
    return sorted(poses, key=lambda X: -X[1, 3])


class AssemblyWorld(RobotWorld):
    """``RobotWorld`` whose bricks carry the stud clutch: one ``Clutch`` for every ordered pair of
    bricks, updated every ``clutch_every`` physics steps (no clutch is told which brick goes on top)."""

    def reset(self, poses) -> None:
        from .sim.clutch import Clutch

        super().reset(poses)
        self._steps = 0
        self.clutches = [Clutch(self.client, a.body, b.body) for a in self.blocks for b in self.blocks
                         if a is not b]

    def step(self, n: int = 1) -> None:
        for _ in range(n):
            super().step(1)
            self._steps += 1
            if self._steps % ASSEMBLY.clutch_every == 0:
                self._update_clutches()

    def _update_clutches(self) -> None:
        """Update the clutches of bricks stacked near each other (a cheap test of their centres
        first: the clutch's own seating test is exact but costs a pose conversion per brick)."""
        pos = {b.body: np.array(self.client.getBasePositionAndOrientation(b.body)[0]) for b in self.blocks}
        for clutch in self.clutches:
            d = pos[clutch.upper] - pos[clutch.lower]
            if clutch.engaged or (np.hypot(d[0], d[1]) < BRICK.length and 0.0 < d[2] < 2 * BRICK.height):
                clutch.update()


# --- Pre-grasp poses --------------------------------------------------------------------------


def mean_poses_path() -> Path:
    """``noise_mean_poses.json`` in the results folder (``nb.results_dir``)."""
    from .nb import results_dir

    return results_dir() / MEAN_POSES_FILE


def compute_mean_poses(n: int | None = None, p: AssemblyParams = ASSEMBLY, X_WC=None) -> dict:
    """The noise scenario's footnote 1-2 study: ``n`` localizations of the two fixed blocks (fresh
    sensor noise each, the estimated calibration), their mean poses (Karcher mean of rotations) and
    spreads, and the error of the means against truth. JSON-ready."""
    from .calibration import load_calibration
    from .geometry import repeatability
    from .perception.pregrasp import localize_repeatedly

    n = p.repeat_localizations if n is None else int(n)
    X_WC = load_calibration() if X_WC is None else X_WC
    model = load_model("duplo_2x4")
    t0 = time.perf_counter()
    truth, estimates = localize_repeatedly(noise_scene_poses(p), [model], n, seed=p.repeat_seed, X_WC=X_WC)
    blocks = []
    for name, X_true, Xs in zip(("left", "right"), truth, estimates):
        found = [X for X in Xs if X is not None]
        if len(found) < 2:
            raise RuntimeError(f"the {name} block was localized in {len(found)} of {n} frames")
        rep = repeatability(found)
        err = pose_error(rep.mean, X_true, model.symmetries)
        blocks.append({"block": name, "found": len(found), "X_WO_mean": rep.mean.tolist(),
                       "translation_std_mm": [round(v, 4) for v in rep.translation_std * 1e3],
                       "angle_std_deg": round(float(np.degrees(rep.angle_std)), 4),
                       "mean_error_mm": round(err.mm, 3), "mean_error_deg": round(err.deg, 3)})
    return {"placement": [X.tolist() for X in noise_scene_poses(p)], "localizations": n,
            "sensor_seeds": [p.repeat_seed, p.repeat_seed + n - 1], "blocks": blocks,
            "seconds": round(time.perf_counter() - t0, 1)}


def mean_poses(path: Path | None = None, p: AssemblyParams = ASSEMBLY) -> list[np.ndarray]:
    """The mean pre-grasp poses (left, right) of the noise scenario from ``path`` (default
    ``data/results/noise_mean_poses.json``), computed and saved first if the file is missing."""
    import json

    from .io import write_json

    path = mean_poses_path() if path is None else Path(path)
    if not path.exists():
        write_json(path, compute_mean_poses(p=p))
    data = json.loads(path.read_text())
    placed = np.asarray(data.get("placement", []), dtype=float)
    if placed.shape != (2, 4, 4) or not np.allclose(placed, noise_scene_poses(p), atol=1e-9):
        raise ValueError(f"{path} was computed for other block placements than params.AssemblyParams."
                         f"noise_scene: delete it to recompute")
    return [np.asarray(b["X_WO_mean"], dtype=float) for b in data["blocks"]]


@functools.lru_cache(maxsize=None)
def _model(name: str):
    return load_model(name)


def _share_model(world) -> None:
    """Give the world's bricks this process's one model object, so that perception's per-model cache
    (the outer-surface samples and lookup grid, about a second to build) serves every trial."""
    world.model = _model(world.model.name)
    for b in world.blocks:
        b.model = world.model


def localize_table(world, rng: np.random.Generator, X_WC: np.ndarray):
    """Algorithm 1 on one noisy frame of the sensor, with the estimated camera pose X_WC."""
    from .perception.pregrasp import localize

    frame = world.render(noise="kinect", rng=rng)
    frame.X_WC = X_WC
    return localize(frame, [world.model])


def _nearest_block(world, X_WO: np.ndarray):
    """The simulated brick nearest a believed pose (to score the trial, never to act)."""
    return min(world.blocks, key=lambda b: np.linalg.norm(world.X_WO(b)[:2, 3] - X_WO[:2, 3]))


# --- Insertion --------------------------------------------------------------------------------


def stacked_pose(X_W0: np.ndarray, X_WO_now: np.ndarray, model) -> np.ndarray:
    """X_W1 = X_W0 @ X_bar_1^0: the upper brick directly on top of the lower one (studs in the
    cavity), of the model's symmetric variants the one nearest the brick's current orientation."""
    top = se3(None, (0.0, 0.0, BRICK.height))
    candidates = [X_W0 @ top @ S for S in model.symmetries]
    return min(candidates, key=lambda X: np.linalg.norm(X[:3, :3] - X_WO_now[:3, :3]))


def insertion_pose(world, X_EO: np.ndarray, X_W0: np.ndarray) -> np.ndarray:
    """X_WE that seats the held brick (believed in-hand pose X_EO) on the lower brick believed at X_W0."""
    X_WO_now = world.arm.end_effector_pose() @ X_EO
    return stacked_pose(X_W0, X_WO_now, world.model) @ invert(X_EO)


def insert(world, X_EO: np.ndarray, X_W0: np.ndarray, p: AssemblyParams = ASSEMBLY,
           on_stage=None) -> tuple[bool, dict]:
    """Carry the grasped brick (believed in-hand pose X_EO) above the lower brick's believed pose
    X_W0, insert it, press, lift and hold. Returns (reachable, stage timings in ms).
    ``on_stage(stage, world)``, if given, is called after "carry", "insert" and "lift" (untimed)."""
    arm, timings = world.arm, {}
    clock = time.perf_counter()

    def lap(stage):
        nonlocal clock
        timings[stage] = round((time.perf_counter() - clock) * 1e3, 1)
        if on_stage is not None:
            on_stage(stage, world)
        clock = time.perf_counter()

    X_WE = insertion_pose(world, X_EO, X_W0)
    above = se3(None, (0.0, 0.0, p.insert_clearance)) @ X_WE
    carry = arm.plan_line(above, arm.measured_q(), step=0.03)
    if carry is None:
        lap("carry")
        return False, timings
    world.follow(carry, arm.path_times(carry, p.carry_speed))
    lap("carry")
    down = arm.plan_line(se3(None, (0.0, 0.0, -p.press_depth)) @ X_WE, carry[-1], step=0.005)
    if down is None:
        return False, timings
    free_air = arm.wrist_force()

    def touched() -> bool:
        return bool(np.linalg.norm(arm.wrist_force() - free_air) > p.contact_force_stop)

    world.follow(down, arm.path_times(down, p.insert_speed), stop=touched)
    world.wait(p.press_time)
    lap("insert")
    lift = arm.plan_line(se3(None, (0.0, 0.0, GRASP.lift_height)) @ X_WE, arm.measured_q(), step=0.02)
    if lift is None:
        return False, timings
    world.follow(lift, arm.path_times(lift, GRASP.move_speed))
    world.wait(p.hold_time)
    lap("lift")
    return True, timings


# --- The trial --------------------------------------------------------------------------------


def _error(err) -> dict | None:
    return None if err is None else {"mm": round(err.mm, 3), "deg": round(err.deg, 3)}


def run_trial(config: str, seed: int, scenario: str = "noise", noise=None, gui: bool = False,
              X_WC: np.ndarray | None = None, mean_poses_file: Path | None = None,
              p: AssemblyParams = ASSEMBLY, on_stage=None) -> dict:
    """One assembly trial; returns the DESIGN.md trial record (errors against simulator truth).

    ``noise`` (x mm, y mm, theta deg) perturbs the picked block's pre-grasp pose (Eq. 1-2; the
    ``noise`` scenario's default is none, the ``complete`` scenario takes none). ``X_WC`` is the
    estimated camera pose (default ``data/calibration.json``). ``seed`` seeds the trial's one
    generator (sensor noise, the pick) and, in ``complete``, the block placement.
    ``on_stage(stage, world)``, if given, is called after every stage (pictures; untimed): "scene",
    the grasp's stages ("plan", "approach", "descend", "close", "lift", "hold"), "inhand" (HI, SI;
    ``world.last_inhand`` then holds the ``InHandRecord``), "carry", "insert", "lift"."""
    from .calibration import load_calibration
    from .grasping import _bottom_height, execute_grasp, on_table

    hand, iol = check_config(config)
    check_scenario(scenario)
    noise = check_noise(noise)
    if scenario == "complete" and noise is not None and any(noise):
        raise ValueError("the complete scenario adds no pose noise (paper Sec. 3.2): drop --noise")
    localize_grasped = None
    if iol:
        from .inhand_stage import localize_grasped
    X_WC = load_calibration() if X_WC is None else np.asarray(X_WC, dtype=float)
    rng = np.random.default_rng(seed)
    record = {"config": config, "seed": int(seed), "scenario": scenario,
              "noise": None if noise is None else dict(zip(("dx_mm", "dy_mm", "dtheta_deg"), noise)),
              "grasped": False, "assembled": False, "outcome": "failure", "grasp_outcome": None,
              "inhand_error_before": None, "inhand_error_after": None, "finger_mask_iou": None,
              "inhand_likelihood": None, "stack_offset_mm": None, "reason": None}
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    clock = t0

    def lap(stage, picture: str | None = None):
        nonlocal clock
        timings[stage] = round((time.perf_counter() - clock) * 1e3, 1)
        if on_stage is not None and picture is not None:
            on_stage(picture, world)
        clock = time.perf_counter()

    if scenario == "noise":
        X_bar = mean_poses(mean_poses_file, p)
        world = AssemblyWorld(hand, seed=seed, poses=noise_scene_poses(p), gui=gui)
    else:
        world = AssemblyWorld(hand, seed=seed, n_blocks=2, gui=gui)
    with world:
        _share_model(world)
        lap("reset_load", "scene")
        # Pre-grasp: the picked block's and the other block's believed poses.
        if scenario == "noise":
            X_pick, X_other = (planar_noise(noise).apply(X_bar[0]) if noise else X_bar[0]), X_bar[1]
        else:
            dets = localize_table(world, rng, X_WC)
            lap("localize")
            if len(dets) < 2:
                record["reason"] = f"pre-grasp localization found {len(dets)} of 2 blocks"
                return _finish(record, world, timings, t0)
            k = int(rng.integers(len(dets)))
            X_pick = dets[k].X
            X_other = max((d for i, d in enumerate(dets) if i != k), key=lambda d: d.likelihood).X
        block = _nearest_block(world, X_pick)
        lower = next(b for b in world.blocks if b is not block)
        # Grasp.
        grasp = execute_grasp(world, block, X_pick, on_stage=on_stage)
        timings.update({f"grasp_{stage}": ms for stage, ms in grasp.timings_ms.items()})
        clock = time.perf_counter()
        record["grasp_outcome"] = grasp.outcome
        record["inhand_error_before"] = _error(grasp.inhand_error)
        if not grasp.grasped:
            record["outcome"] = grasp.outcome if grasp.outcome in ("unreachable", "knocked_off") else "failure"
            return _finish(record, world, timings, t0)
        record["grasped"] = True
        X_EO = grasp.X_EO_planned
        # In-hand localization (Algorithm 2).
        if iol:
            X_WE_inspect = None if p.inspect_height is None else (
                se3(None, (0.0, 0.0, p.insert_clearance + p.inspect_height)) @ insertion_pose(world, X_EO, X_other))
            ih = localize_grasped(world, block, X_EO, X_WC=X_WC, X_WE=X_WE_inspect)
            world.last_inhand = ih
            lap("inhand", "inhand")
            record["inhand_error_before"] = _error(ih.error_before)
            record["inhand_error_after"] = _error(ih.error_after)
            record["finger_mask_iou"] = None if ih.finger_mask_iou is None else round(float(ih.finger_mask_iou), 4)
            record["inhand_likelihood"] = None if ih.likelihood is None else round(float(ih.likelihood), 4)
            if ih.X_EO_est is not None:
                X_EO = ih.X_EO_est
            else:
                record["reason"] = f"in-hand localization failed: {ih.reason}"
        # Insert and lift.
        reachable, t_insert = insert(world, X_EO, X_other, p, on_stage)
        timings.update(t_insert)
        clock = time.perf_counter()
        up, low = _bottom_height(world, block), _bottom_height(world, lower)
        rose = reachable and up >= GRASP.success_height and low >= GRASP.success_height
        record["assembled"] = bool(rose)
        if rose:
            # Information only (the paper's test is "lifted together"): how far the upper brick sits
            # from X_bar_1^0, 16 mm for a brick clutched one stud over.
            X_01 = invert(world.X_WO(lower)) @ world.X_WO(block)
            record["stack_offset_mm"] = round(float(np.hypot(*X_01[:2, 3])) * 1e3, 2)
            record["outcome"] = "assembly"
        elif not reachable:
            record["outcome"] = "unreachable"
            record["reason"] = "no arm motion reaches the insertion pose"
        elif not on_table(world.X_WO(lower)):
            record["outcome"] = "knocked_off"
        else:
            record["outcome"] = "grasp_only"
        return _finish(record, world, timings, t0)


def _finish(record: dict, world, timings: dict, t0: float) -> dict:
    """Add the bricks' final true poses (determinism checks) and the total time to a record."""
    record["final_X_WO"] = [np.round(world.X_WO(b), 9).tolist() for b in world.blocks]
    record["timings_ms"] = {**timings, "total": round((time.perf_counter() - t0) * 1e3, 1)}
    return record
