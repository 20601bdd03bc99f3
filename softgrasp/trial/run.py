"""The block-assembly trial of the paper's Sec. 3, stage by stage, decided by physics.

scene -> pre-grasp pose -> grasp (hard or soft hand, ``trial.grasp``) -> in-hand localization
(HI, SI; ``trial.inhand``) -> carry above the other block -> insert with X_bar_1^0 (directly on
top, studs into the cavity; ``trial.insertion``) -> lift. The assembly succeeds, as in the paper,
when both bricks rise together: the lower brick's height after the lift, which only the stud clutch
(``sim.clutch``, engaged by contact alone) can give it. Nothing in the test reads the intended
pose; the record's ``stack_offset_mm`` says how far from X_bar_1^0 the bricks ended (16 mm:
clutched one stud over).

Scenarios: ``noise`` (Sec. 3.1: fixed poses, the left block picked at the mean of repeated
localizations X_bar perturbed by Eq. 1-2) and ``complete`` (Sec. 3.2: random poses from the seed,
one noisy frame localized with the estimated calibration, a random block picked). Every belief the
robot acts on comes from perception or the noise; simulator truth only scores the trial.
Poses are 4x4 world-frame (W) matrices, metres; noise is (x mm, y mm, theta deg) in the block's frame.
"""

from __future__ import annotations

import time

import numpy as np

from ..calibration import load_calibration
from ..experiments.repeatability import mean_poses
from ..geometry import invert, pose_error
from ..params import ASSEMBLY, GRASP, AssemblyParams
from ..perception.pregrasp import localize
from ..sim.scene import process_client
from .configs import check_config, check_noise, check_scenario, planar_noise
from .grasp import bottom_height, execute_grasp, on_table
from .inhand import localize_grasped
from .insertion import insert, inspection_pose
from .record import TrialRecord, error_dict
from .world import AssemblyWorld, nearest_block, noise_scene_poses, process_model, share_model


def localize_table(world, rng: np.random.Generator, X_WC: np.ndarray):
    """Algorithm 1 on one noisy frame of the sensor, with the estimated camera pose X_WC."""
    frame = world.render(noise="kinect", rng=rng)
    frame.X_WC = X_WC
    return localize(frame, [world.model])


def _check_beliefs(scenario: str, noise, X_bar) -> list[np.ndarray] | None:
    """The noise scenario's two believed poses as arrays (default the stored mean poses), or a
    ValueError naming what is wrong."""
    if scenario == "complete":
        if noise is not None and any(noise):
            raise ValueError(
                "the complete scenario adds no pose noise (paper Sec. 3.2): drop --noise"
            )
        return None
    if X_bar is None:
        return mean_poses()
    X_bar = [np.asarray(X, dtype=float) for X in X_bar]
    if len(X_bar) != 2 or any(X.shape != (4, 4) for X in X_bar):
        raise ValueError(
            f"X_bar must be two 4x4 poses (left, right), got {len(X_bar)} of shapes "
            f"{[X.shape for X in X_bar]}"
        )
    return X_bar


def run_trial(
    config: str,
    seed: int,
    scenario: str = "noise",
    noise=None,
    gui: bool = False,
    X_WC: np.ndarray | None = None,
    X_bar=None,
    p: AssemblyParams = ASSEMBLY,
    on_stage=None,
    hand_params=None,
) -> TrialRecord:
    """One assembly trial; returns its ``TrialRecord`` (errors against simulator truth).

    ``X_bar`` (noise scenario only): the two blocks' believed poses X_WO (left = picked, right);
    default the mean of the footnote-2 localizations, ``experiments.repeatability.mean_poses()``.
    ``noise`` (x mm, y mm, theta deg) perturbs the picked block's pose (Eq. 1-2; default none; the ``complete`` scenario takes none).
    ``X_WC`` is the estimated camera pose (default ``data/calibration.json``). ``seed`` seeds the
    trial's one generator (sensor noise, the pick) and, in ``complete``, the block placement.
    ``hand_params`` replaces the hand's default parameters (``SoftHandParams`` or
    ``HardGripperParams``: a variant hand, as the sensitivity study runs).
    ``on_stage(stage, world)``, if given, is called after every stage (pictures; untimed): "scene",
    the grasp's stages ("plan", "approach", "descend", "close", "lift", "hold"), "inhand" (HI, SI;
    ``world.last_inhand`` then holds the ``InHandRecord``), "carry", "contact" (the guarded
    descent's first contact), "insert", "lift".
    The record's ``timings_ms`` holds every stage's wall time ("setup": the checks and the files
    read first) and a ``total`` from the call to the end, which covers them all."""
    t0 = time.perf_counter()  # "total" covers everything from here, checks and files included
    hand, iol = check_config(config)
    check_scenario(scenario)
    noise = check_noise(noise)
    X_bar = _check_beliefs(scenario, noise, X_bar)
    X_WC = load_calibration() if X_WC is None else np.asarray(X_WC, dtype=float)
    rng = np.random.default_rng(seed)
    record = TrialRecord(
        config,
        int(seed),
        scenario,
        None if noise is None else dict(zip(("dx_mm", "dy_mm", "dtheta_deg"), noise)),
    )
    timings: dict[str, float] = {}
    clock = t0

    def lap(stage, picture: str | None = None):
        nonlocal clock
        timings[stage] = round((time.perf_counter() - clock) * 1e3, 1)
        if on_stage is not None and picture is not None:
            on_stage(picture, world)
        clock = time.perf_counter()

    lap("setup")  # the checks, the calibration and the noise scenario's mean poses read
    # One client per process, reset for every trial (a GUI window gets its own).
    shared = dict(
        model=process_model(), client=None if gui else process_client(), hand_params=hand_params
    )
    if scenario == "noise":
        world = AssemblyWorld(hand, seed=seed, poses=noise_scene_poses(p), gui=gui, **shared)
    else:
        world = AssemblyWorld(hand, seed=seed, n_blocks=2, gui=gui, **shared)
    with world:
        share_model(world)
        lap("reset_load", "scene")
        # Pre-grasp: the picked block's and the other block's believed poses.
        if scenario == "noise":
            X_pick, X_other = (planar_noise(noise).apply(X_bar[0]) if noise else X_bar[0]), X_bar[1]
        else:
            dets = localize_table(world, rng, X_WC)
            lap("localize")
            if len(dets) < 2:
                record.reason = f"pre-grasp localization found {len(dets)} of 2 blocks"
                return _finish(record, world, timings, t0)
            k = int(rng.integers(len(dets)))
            X_pick = dets[k].X
            X_other = max((d for i, d in enumerate(dets) if i != k), key=lambda d: d.likelihood).X
        block = nearest_block(world, X_pick)
        lower = next(b for b in world.blocks if b is not block)
        # Grasp.
        grasp = execute_grasp(world, block, X_pick, on_stage=on_stage)
        timings.update({f"grasp_{stage}": ms for stage, ms in grasp.timings_ms.items()})
        clock = time.perf_counter()
        record.grasp_outcome = grasp.outcome
        record.inhand_error_before = error_dict(grasp.inhand_error)
        if not grasp.grasped:
            record.outcome = (
                grasp.outcome if grasp.outcome in ("unreachable", "knocked_off") else "failure"
            )
            return _finish(record, world, timings, t0)
        record.grasped = True
        X_EO = grasp.X_EO_planned
        X_EO_moved_from = (
            grasp.X_EO_true
        )  # where carry_drift starts: the grasp's end, or the IOL frame
        # In-hand localization (Algorithm 2).
        if iol:
            ih = localize_grasped(
                world, block, X_EO, X_WC=X_WC, X_WE=inspection_pose(world, X_EO, X_other, p)
            )
            world.last_inhand = ih
            X_EO_moved_from = ih.X_EO_true
            lap("inhand", "inhand")
            record.inhand_error_before = error_dict(ih.error_before)
            record.inhand_error_after = error_dict(ih.error_after)
            record.finger_mask_iou = (
                None if ih.finger_mask_iou is None else round(float(ih.finger_mask_iou), 4)
            )
            record.inhand_likelihood = (
                None if ih.likelihood is None else round(float(ih.likelihood), 4)
            )
            if ih.ok:
                X_EO = ih.X_EO_est
            else:  # the robot goes on with the planned grasp
                record.reason = f"in-hand localization failed: {ih.reason}"
        # Insert and lift.
        at_contact = {}

        def watch_contact(stage, w):
            if stage == "contact":
                at_contact["X_EO"] = invert(w.arm.true_tool_pose()) @ w.X_WO(block)
            if on_stage is not None:
                on_stage(stage, w)

        reachable, t_insert = insert(world, X_EO, X_other, p, watch_contact)
        if "X_EO" in at_contact:
            drift = pose_error(at_contact["X_EO"], X_EO_moved_from, block.model.symmetries)
            record.carry_drift = error_dict(drift)
        timings.update(t_insert)
        clock = time.perf_counter()
        up, low = bottom_height(world, block), bottom_height(world, lower)
        rose = reachable and up >= GRASP.success_height and low >= GRASP.success_height
        record.assembled = bool(rose)
        if rose:
            # Information only (the paper's test is "lifted together"): how far the upper brick sits
            # from X_bar_1^0, 16 mm for a brick clutched one stud over.
            X_01 = invert(world.X_WO(lower)) @ world.X_WO(block)
            record.stack_offset_mm = round(float(np.hypot(*X_01[:2, 3])) * 1e3, 2)
            record.outcome = "assembly"
        elif not reachable:
            record.outcome = "unreachable"
            record.reason = "no arm motion reaches the insertion pose"
        elif not on_table(world.X_WO(lower)):
            record.outcome = "knocked_off"
        else:
            record.outcome = "grasp_only"
        return _finish(record, world, timings, t0)


def _finish(record: TrialRecord, world, timings: dict, t0: float) -> TrialRecord:
    """Add the bricks' final true poses (determinism checks) and the total time to a record."""
    record.final_X_WO = [np.round(world.X_WO(b), 9).tolist() for b in world.blocks]
    record.timings_ms = {**timings, "total": round((time.perf_counter() - t0) * 1e3, 1)}
    return record
