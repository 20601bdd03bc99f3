"""Algorithm 2 with and without the grasp prior, on the robot's own in-hand frames.

Trials run up to their in-hand localization (one noisy frame, the brick held where
``AssemblyParams.inspect_at`` says), on scenes and noise draws the tables do not use, and every variant of ``variants``
re-localizes the same frames. The estimate a trial would insert with is the refined pose when
Algorithm 2 accepts it, else the planned grasp; its error against the simulator is the figure.
The gate's rates (``gate_rates``) say how often the true pose passes Algorithm 2's likelihood
threshold and how often a pose slid along the brick fails it. Poses are world-frame 4x4, metres.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.spatial.transform import Rotation
from tqdm.auto import tqdm

from ..configs import check_config
from ..geometry import pose_error, rotation_angle, se3
from ..params import ASSEMBLY
from ..perception.icp import FIXED_KERNELS, DepthView, likelihood, prepare, subsample
from ..perception.inhand import InHandParams, localize_in_hand
from ..trial.inhand import in_hand_params, load_hand_classifier
from ..trial.run import run_trial
from ..trial.world import process_model
from .repeatability import scenario_beliefs

#: Complete-scenario scene seeds start here (Table 2 uses 0-99, the sweep and sensitivity less).
HELD_OUT_SCENE_SEED = 200
#: The generator of the noise draws (Table 1's series comes from ``ASSEMBLY.noise_seed``, 2016).
HELD_OUT_NOISE_SEED = 77
#: An estimate this close to the truth is within the stud clutch's capture (``capture.csv``:
#: about 1.2 mm and 3 deg).
CAPTURE_MM, CAPTURE_DEG = 1.2, 3.0


class _Stop(Exception):
    """Ends a trial once its in-hand frame is taken."""


def held_out_noise(n: int) -> list[tuple[float, float, float]]:
    """``n`` draws of the paper's pose noise (x mm, y mm, theta deg) from ``HELD_OUT_NOISE_SEED``."""
    rng = np.random.default_rng(HELD_OUT_NOISE_SEED)
    sd = (ASSEMBLY.noise_sigma_t_mm, ASSEMBLY.noise_sigma_t_mm, ASSEMBLY.noise_sigma_r_deg)
    return [tuple(float(v) for v in rng.normal(0.0, sd)) for _ in range(n)]


def held_frames(config: str, scenario: str, n: int, progress: bool = True) -> list:
    """The ``InHandRecord`` of ``n`` trials of ``config`` (HI or SI) in ``scenario``, each run only
    up to its in-hand localization: complete scenes from seed ``HELD_OUT_SCENE_SEED``, or the
    noise scenario with ``held_out_noise`` (trial i, seed i). Trials whose grasp failed give none."""
    _, iol = check_config(config)
    if not iol:
        raise ValueError(f"{config} has no in-hand localization: use HI or SI")
    records = []

    def stop(stage, world):
        if stage == "inhand":
            records.append(world.last_inhand)
            raise _Stop

    noise = held_out_noise(n) if scenario == "noise" else [None] * n
    X_bar = scenario_beliefs(scenario)
    for i in tqdm(range(n), desc=f"{config} {scenario} frames", disable=not progress):
        seed = HELD_OUT_SCENE_SEED + i if scenario == "complete" else i
        try:
            run_trial(config, seed, scenario, noise[i], X_bar=X_bar, on_stage=stop)
        except _Stop:
            pass
    return records


def in_hand_spread(records, symmetries=(np.eye(4),)) -> tuple[np.ndarray, np.ndarray]:
    """How far the brick is from the planned grasp when the in-hand frame is taken, per axis of the
    planned brick frame O over ``InHandRecord``s: the RMS offset, translation mm along x, y, z and
    rotation deg (the rotation vector's components about them), of inv(X_EO_planned) @ X_EO_true
    (both in the true tool frame, so the arm's error is not in it), each offset taken under the
    object's symmetry (``symmetries``, 4x4 in O) that turns it least: a brick held a half turn
    from the plan is the same brick."""
    S = [np.asarray(x, dtype=float) for x in symmetries]
    offsets = []
    for r in records:
        D = np.linalg.inv(r.X_EO_planned) @ r.X_EO_true
        turned = [D @ x for x in S]
        offsets.append(min(turned, key=lambda T: rotation_angle(np.eye(3), T[:3, :3])))
    if not offsets:
        raise ValueError("no in-hand frame: the in-hand spread is undefined")
    D = np.array(offsets)
    t = D[:, :3, 3] * 1e3
    r = np.degrees(Rotation.from_matrix(D[:, :3, :3]).as_rotvec())
    return np.sqrt((t**2).mean(axis=0)), np.sqrt((r**2).mean(axis=0))


def variants(hand_kind: str, scenario: str = "noise") -> dict[str, InHandParams]:
    """Algorithm 2's variants, by name: as the paper has it (no prior, the table's coverage gate of
    25 %), either change alone, and the default (``in_hand_params`` at the scenario's belief: the
    paper's noise, or Algorithm 1's precision in the complete scenario)."""
    sigma = ASSEMBLY.noise_sigma_t_mm if scenario == "noise" else 0.0  # as ``held_frames`` draws
    default = in_hand_params(hand_kind, sigma)
    return {
        "no prior, gate 25 % (baseline)": InHandParams(likelihood=FIXED_KERNELS),
        "no prior, gate 5 %": replace(default, prior=None),
        "prior, gate 25 %": replace(default, likelihood=FIXED_KERNELS),
        "prior, gate 5 % (default)": default,
    }


@dataclass
class Relocalized:
    """One variant on a set of frames: per frame, whether Algorithm 2 accepted its estimate and the
    error (mm, deg) of the pose the trial would insert with (the estimate, else the plan)."""

    ok: np.ndarray
    mm: np.ndarray
    deg: np.ndarray

    @property
    def captured(self) -> int:
        """Frames whose inserted-with pose is within the clutch's capture."""
        return int(((self.mm < CAPTURE_MM) & (self.deg < CAPTURE_DEG)).sum())

    def summary(self) -> dict:
        """The figures of ``line`` as numbers (mm, deg; counts)."""
        return {
            "frames": len(self.ok),
            "accepted": int(self.ok.sum()),
            "median_mm": round(float(np.median(self.mm)), 3),
            "median_deg": round(float(np.median(self.deg)), 3),
            "p90_mm": round(float(np.percentile(self.mm, 90)), 3),
            "p90_deg": round(float(np.percentile(self.deg, 90)), 3),
            "captured": self.captured,
        }

    def line(self) -> str:
        n = len(self.ok)
        return (
            f"accepted {int(self.ok.sum()):3d}/{n}, error median {np.median(self.mm):5.2f} mm "
            f"{np.median(self.deg):5.2f} deg, p90 {np.percentile(self.mm, 90):6.2f} mm "
            f"{np.percentile(self.deg, 90):6.2f} deg, within capture {self.captured:3d}/{n}"
        )


def _localize(r, params: InHandParams, model, clf):
    """Algorithm 2 with ``params`` on an ``InHandRecord``'s frame, FK, plan and calibration."""
    return localize_in_hand(
        r.frame,
        model,
        r.X_WE_fk,
        r.X_EO_planned,
        clf,
        X_WC=r.X_WC,
        params=params,
        fk_covariance=r.fk_covariance,
    )


def relocalize(records, params: InHandParams, hand_kind: str) -> Relocalized:
    """Algorithm 2 with ``params`` on every record's frame (its FK, planned grasp and calibration)."""
    model, clf = process_model(), load_hand_classifier(hand_kind)
    out = []
    for r in records:
        res = _localize(r, params, model, clf)
        used = res.X_WO if res.ok else r.X_WE_fk @ r.X_EO_planned
        e = pose_error(used, r.X_WO_true, model.symmetries)
        out.append((res.ok, e.mm, e.deg))
    a = np.array(out, dtype=float).reshape(-1, 3)
    return Relocalized(a[:, 0] > 0, a[:, 1], a[:, 2])


def gate_rates(records, params: InHandParams, hand_kind: str, slide: float = 0.005):
    """(share of frames whose true pose scores at least ``params.min_likelihood``, share of poses
    slid ``slide`` m either way along the brick that score below it), with the frame's own erasing
    mask and readings (Algorithm 2's: ``InHandResult.points_W``, subsampled as its final likelihood)."""
    model, clf = process_model(), load_hand_classifier(hand_kind)
    surface = prepare(model)
    passed, rejected = [], []
    for r in records:
        res = _localize(r, params, model, clf)
        if res.points_W is None:
            continue  # ICP never ran (too few readings near the object): nothing to score
        erased = r.frame.depth.astype(np.float32, copy=True)
        erased[res.hand_mask] = np.nan
        pts = subsample(res.points_W, params.max_points)  # the final likelihood's points
        view = DepthView(erased, np.asarray(r.frame.K, dtype=float), r.X_WC)
        T = r.X_WO_true
        poses = np.stack([T, T @ se3(None, (slide, 0.0, 0.0)), T @ se3(None, (-slide, 0.0, 0.0))])
        lik, _, _ = likelihood(pts, surface, poses, view, params.likelihood)
        passed.append(lik[0] >= params.min_likelihood)
        rejected.extend(lik[1:] < params.min_likelihood)
    return float(np.mean(passed)), float(np.mean(rejected))
