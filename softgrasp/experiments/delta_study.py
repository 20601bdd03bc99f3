"""Algorithm 1's multi-start rotation step Delta against accuracy and time (beyond the paper).

Pre-grasp localization only (no robot, no physics beyond settling the scene): ``scenes`` seeded
two-block tabletop scenes, each rendered once with Kinect v1 noise (``sim.scene.render_seeded_frames``,
the frames of ``benchmarks/bench_pregrasp.py``), localized with every Delta, scored against simulator
truth with the symmetry-aware ``geometry.pose_error``. The camera pose is the simulator's (exact), so
the errors are Algorithm 1's alone, not the calibration's. Results: ``data/results/delta_study.json``
and ``figures/delta_vs_accuracy.png/.pdf``.

Per Delta: median and 95th percentile of the translation (mm) and rotation (deg) errors of the
detections matched to a true block (within ``match_mm``; blocks stand at least 81 mm apart, so a run
that converged to a wrong orientation shows as a large error, not as a miss), the blocks missed and
the false detections, the success rate (error within ``success_mm`` and ``success_deg``; a miss fails)
with its 95% Wilson interval, and the median time per localization (one frame, PlaneSeg and ICP):
CPU time (what to compare: it does not count waiting for a core on a shared machine), wall-clock
time, and the wall-clock time of the ICP stage alone (the only stage Delta changes).
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from ..io import write_json
from ..models import load_model
from ..paths import results_dir
from ..perception.icp import in_plane_starts, prepare
from ..perception.pregrasp import DEFAULT_MIN_LIKELIHOOD, DEFAULT_STEP_DEG, localize
from ..results.stats import wilson
from ..sim.scene import render_seeded_frames
from .provenance import provenance
from .scoring import match_to_truth

DELTA_STUDY_FILE = "delta_study.json"
#: Layout of the saved study; a file of another layout is recomputed.
STUDY_FORMAT = 2


@dataclass(frozen=True)
class DeltaStudyParams:
    """Settings of the Delta study. ``deltas_deg`` always gains Algorithm 1's default step."""

    deltas_deg: tuple[float, ...] = (5.0, 15.0, 30.0, 45.0, 60.0, 90.0, 120.0, 180.0)
    scenes: int = 30
    first_seed: int = 1000  # scene seeds first_seed .. first_seed + scenes - 1 (bench_pregrasp's)
    n_blocks: int = 2
    noise: str = "kinect"
    model: str = "duplo_2x4"
    match_mm: float = 25.0  # a detection this near a true block is its estimate
    success_mm: float = 5.0
    success_deg: float = 5.0

    @property
    def deltas(self) -> tuple[float, ...]:
        """The Deltas studied (deg), ascending, Algorithm 1's default included."""
        return tuple(sorted({float(d) for d in self.deltas_deg} | {float(DEFAULT_STEP_DEG)}))

    def check(self) -> None:
        """A ValueError naming the first setting that cannot be used."""
        if any(not np.isfinite(d) or not 0 < d <= 360 for d in self.deltas_deg):
            raise ValueError(
                f"DeltaStudyParams.deltas_deg must lie in (0, 360] deg, got {self.deltas_deg}"
            )
        for name in ("scenes", "n_blocks"):
            if getattr(self, name) < 1:
                raise ValueError(
                    f"DeltaStudyParams.{name} must be at least 1, got {getattr(self, name)}"
                )
        for name in ("match_mm", "success_mm", "success_deg"):
            if not getattr(self, name) > 0:
                raise ValueError(
                    f"DeltaStudyParams.{name} must be positive, got {getattr(self, name)}"
                )

    def settings(self) -> dict:
        """What a saved study must have been computed with to be reused (JSON-ready)."""
        s = {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(self).items()}
        return {
            **s,
            "deltas_deg": list(self.deltas),
            "default_step_deg": float(DEFAULT_STEP_DEG),
            "min_likelihood": DEFAULT_MIN_LIKELIHOOD,
            "camera_pose": "simulator X_WC",
            "version": provenance(),
            "format": STUDY_FORMAT,
        }


DELTA_STUDY = DeltaStudyParams()


def _percentiles(values: list[float]) -> dict:
    v = np.asarray(values, dtype=float)
    if not len(v):
        return {"median": None, "p95": None}
    return {"median": round(float(np.median(v)), 4), "p95": round(float(np.percentile(v, 95)), 4)}


def summarize(
    delta: float,
    starts: int,
    errors: list,
    false: int,
    times_ms: dict[str, list[float]],
    p: DeltaStudyParams,
) -> dict:
    """One Delta's row of the study from its per-block errors (``PoseError`` or None for a miss) and
    its per-frame times (ms) by kind ("cpu", "wall", "icp_wall")."""
    found = [e for e in errors if e is not None]
    ok = sum(e.mm <= p.success_mm and e.deg <= p.success_deg for e in found)
    rate = wilson(ok, len(errors))
    return {
        "delta_deg": delta,
        "starts": starts,
        "blocks": len(errors),
        "found": len(found),
        "missed": len(errors) - len(found),
        "false": false,
        "translation_mm": _percentiles([e.mm for e in found]),
        "rotation_deg": _percentiles([e.deg for e in found]),
        "success": {
            "k": rate.k,
            "n": rate.n,
            "rate": round(rate.value, 4),
            "low": round(rate.low, 4),
            "high": round(rate.high, 4),
        },
        "time_ms": {
            f"{kind}_median": round(float(np.median(v)), 2) for kind, v in times_ms.items()
        },
        "errors": [None if e is None else [round(e.mm, 4), round(e.deg, 4)] for e in errors],
    }


def compute_delta_study(p: DeltaStudyParams = DELTA_STUDY, progress: bool = True) -> dict:
    """Render the study's scenes, localize each with every Delta (interleaved, so a busy machine slows
    every Delta alike) and summarize; JSON-ready (see the module docstring)."""
    p.check()
    t0 = time.perf_counter()
    model = load_model(p.model)
    surface = prepare(model)
    seeds = range(p.first_seed, p.first_seed + p.scenes)
    frames = render_seeded_frames(
        tqdm(seeds, desc="rendering scenes", disable=not progress),
        n_blocks=p.n_blocks,
        noise=p.noise,
        model=p.model,
    )
    localize(frames[0][0], [model])  # warm-up: imports and caches out of the timing
    errors = {d: [] for d in p.deltas}
    false = dict.fromkeys(p.deltas, 0)
    times = {d: {"cpu": [], "wall": [], "icp_wall": []} for d in p.deltas}
    for frame, truth in tqdm(frames, desc="localizing", disable=not progress):
        for d in p.deltas:
            c0 = time.process_time()
            dets = localize(frame, [model], step_deg=d)
            times[d]["cpu"].append(1e3 * (time.process_time() - c0))
            times[d]["wall"].append(dets.timings_ms["total"])
            times[d]["icp_wall"].append(dets.timings_ms["icp"])
            e, f = match_to_truth([x.X for x in dets], truth, model.symmetries, p.match_mm)
            errors[d] += e
            false[d] += f
    rows = [
        summarize(
            d,
            len(in_plane_starts(np.zeros(3), d, surface.z_order)),
            errors[d],
            false[d],
            times[d],
            p,
        )
        for d in p.deltas
    ]
    return {
        "settings": p.settings(),
        "frame": "world (W), errors against simulator truth",
        "units": {"translation": "mm", "rotation": "deg", "time": "ms"},
        "seeds": [seeds[0], seeds[-1]],
        "rows": rows,
        "seconds": round(time.perf_counter() - t0, 1),
    }


def delta_study_path() -> Path:
    """``delta_study.json`` in the results folder (``paths.results_dir``)."""

    return results_dir() / DELTA_STUDY_FILE


def delta_study(
    path: Path | None = None, p: DeltaStudyParams = DELTA_STUDY, progress: bool = True
) -> dict:
    """The saved study at ``path`` (default ``data/results/delta_study.json``) when it was computed
    with ``p``'s settings; else computed now and written atomically (replacing a file of other settings)."""
    path = delta_study_path() if path is None else Path(path)
    p.check()
    if path.exists():
        data = json.loads(path.read_text())
        if data.get("settings") == p.settings():
            return data
        print(f"{path} was computed with other settings: recomputing it")
    path.parent.mkdir(parents=True, exist_ok=True)
    data = compute_delta_study(p, progress)
    write_json(path, data)
    return data


def delta_table(data: dict) -> str:
    """The study as Markdown: a row per Delta (the default starred)."""
    default = data["settings"]["default_step_deg"]
    head = (
        "| Delta [deg] | starts | t median / p95 [mm] | r median / p95 [deg] | success [95% CI] | "
        "missed | false | CPU ms | wall ms | ICP wall ms |\n|---|---|---|---|---|---|---|---|---|---|\n"
    )

    def pair(q):
        return "-" if q["median"] is None else f"{q['median']:.2f} / {q['p95']:.2f}"

    lines = []
    for r in data["rows"]:
        s = r["success"]
        lines.append(
            f"| {r['delta_deg']:g}{' *' if r['delta_deg'] == default else ''} | {r['starts']} | "
            f"{pair(r['translation_mm'])} | {pair(r['rotation_deg'])} | "
            f"{100 * s['rate']:.0f}% [{100 * s['low']:.0f}, {100 * s['high']:.0f}] ({s['k']}/{s['n']}) | "
            f"{r['missed']} | {r['false']} | {r['time_ms']['cpu_median']:.1f} | "
            f"{r['time_ms']['wall_median']:.1f} | {r['time_ms']['icp_wall_median']:.1f} |"
        )
    return head + "\n".join(lines) + "\n"
