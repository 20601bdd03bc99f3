"""In-hand localization with one fixed view, the planned view, and planned + fused views.

    .venv/bin/python benchmarks/bench_inhand_views.py [--trials 100] [--configs SI HI] [--out FILE]

Each configuration's ``--trials`` trials run the noise scenario (Table 1's set-up, sigma_t 20 mm,
sigma_r 20 deg) on fresh draws of the noise experiment's generator (``experiments.assembly``,
seed ``NOISE_SEED``, not Table 1's 2016), each only up to its in-hand stage: the stage as the
trials run it (the planned view, and a second view through the last wrist joint fused with it
when Algorithm 2 gives up on the first), then, on the same grasp, the view the planner chose when it
ranked the candidates by the brick's usable pixels alone (as up to 0.16.0; the trials' planner ranks
them by how well the visible surface pins the pose), then the paper's one fixed view (the
baseline; each later view is taken after the others: the brick may have shifted a little in the
hand, each frame is scored against its own truth). Prints per mode over the held grasps: how often
Algorithm 2 gives up (targets: <= 5 %), the error of the pose the robot goes on with (the
estimate, or the planned grasp when it gave up) at the 50th and 95th percentile (targets at the
95th: <= 1.5 mm and 1 deg), and Algorithm 2's time per view (target <= 40 ms), with ratios to the
fixed view. Single-threaded, about 3 s per trial. ``--out`` (default ``data/bench_inhand_views.json``;
``-`` for none) stores the figures, which notebook 04 shows.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core (before numpy is imported)
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import time

import numpy as np
from bench_inhand_prior import trial_arguments  # this folder's: the in-hand benchmarks' arguments
from tqdm.auto import tqdm

from softgrasp import __version__
from softgrasp.configs import check_config
from softgrasp.experiments.assembly import _draws
from softgrasp.experiments.repeatability import scenario_beliefs
from softgrasp.io import write_json
from softgrasp.params import ASSEMBLY
from softgrasp.perception.view_planning import ViewPlanParams
from softgrasp.trial.inhand import localize_grasped
from softgrasp.trial.run import run_trial

#: The draws' generator seed: fresh (Table 1 uses 2016, the sweep 2017, bench_inhand_prior 77).
NOISE_SEED = 2029
MODES = ("fixed", "planned by pixels", "planned", "fused")


#: The planner as up to 0.16.0: candidates ranked by the brick's usable pixels alone.
BY_PIXELS = ViewPlanParams(score="pixels")


class _Stop(Exception):
    """Ends a trial once its in-hand stage is done."""


def _held_block(world, X_WO):
    return min(world.blocks, key=lambda b: np.linalg.norm(world.X_WO(b)[:3, 3] - X_WO[:3, 3]))


def collect(config: str, n: int) -> list[dict]:
    """Per held grasp of ``n`` trials of ``config``: each mode's record (fixed, planned, fused)."""
    _, iol = check_config(config)
    if not iol:
        raise ValueError(f"{config} has no in-hand localization: use HI or SI")
    draws = _draws(NOISE_SEED, n, ASSEMBLY.noise_sigma_t_mm, ASSEMBLY.noise_sigma_r_deg)
    X_bar = scenario_beliefs("noise")
    out = []

    def stop(stage, world):
        if stage != "inhand":
            return
        fused = world.last_inhand
        planned = fused.first_view if fused.first_view is not None else fused
        block = _held_block(world, fused.X_WO_true)
        by_pixels = localize_grasped(
            world, block, fused.X_EO_planned, views="planned", plan_params=BY_PIXELS
        )
        fixed = localize_grasped(world, block, fused.X_EO_planned, views="fixed")
        out.append(
            {"fixed": fixed, "planned by pixels": by_pixels, "planned": planned, "fused": fused}
        )
        raise _Stop

    for i, noise in enumerate(tqdm(draws, desc=f"{config} in-hand views")):
        try:
            run_trial(config, i, "noise", noise, X_bar=X_bar, on_stage=stop)
        except _Stop:
            pass
    return out


def _went_on_with(rec):
    """The error of the pose the robot goes on with: the estimate, else the planned grasp."""
    return rec.error_after if rec.ok else rec.error_before


def summarize(held: list[dict], mode: str) -> dict:
    recs = [h[mode] for h in held]
    errs = [_went_on_with(r) for r in recs]
    mm, deg = np.array([e.mm for e in errs]), np.array([e.deg for e in errs])
    per_view = np.array([r.timings_ms["perception"] / r.views for r in recs])
    return {
        "held": len(recs),
        "gave_up": sum(not r.ok for r in recs),
        "second_views": sum(r.views > 1 for r in recs),
        "mm_p50": float(np.percentile(mm, 50)),
        "mm_p95": float(np.percentile(mm, 95)),
        "deg_p50": float(np.percentile(deg, 50)),
        "deg_p95": float(np.percentile(deg, 95)),
        "ms_per_view_p50": float(np.median(per_view)),
        "ms_per_view_p95": float(np.percentile(per_view, 95)),
        "plan_ms_p50": float(np.median([r.timings_ms.get("plan", 0.0) for r in recs])),
        "reasons": sorted({r.reason for r in recs if r.reason}),
    }


def main() -> None:
    args = trial_arguments(__doc__.splitlines()[0], 100, "configuration", "bench_inhand_views.json")
    stored = {
        "version": __version__,
        "trials": args.trials,
        "noise_seed": NOISE_SEED,
        "results": [],
    }
    for config in args.configs:
        t0 = time.perf_counter()
        held = collect(config, args.trials)
        print(
            f"{config}: {len(held)} of {args.trials} grasps held [{time.perf_counter() - t0:.0f} s]"
        )
        if not held:
            continue
        rows = {m: summarize(held, m) for m in MODES}
        base = rows["fixed"]
        for m, r in rows.items():
            rate = r["gave_up"] / r["held"]
            print(
                f"  {m:17s} gave up {r['gave_up']:3d}/{r['held']} ({rate:5.1%}); went on with "
                f"p50 {r['mm_p50']:5.2f} mm {r['deg_p50']:5.2f} deg, p95 {r['mm_p95']:6.2f} mm "
                f"{r['deg_p95']:5.2f} deg ({base['mm_p95'] / max(r['mm_p95'], 1e-9):.1f}x / "
                f"{base['deg_p95'] / max(r['deg_p95'], 1e-9):.1f}x the fixed view's); "
                f"Algorithm 2 {r['ms_per_view_p50']:.1f} ms a view (p95 "
                f"{r['ms_per_view_p95']:.1f}), plan {r['plan_ms_p50']:.1f} ms; "
                f"second views {r['second_views']}"
            )
            for reason in r["reasons"]:
                print(f"      gave up: {reason}")
            stored["results"].append({"config": config, "mode": m, **r})
        f = rows["fused"]
        met = (
            f["gave_up"] <= 0.05 * f["held"]
            and f["mm_p95"] <= 1.5
            and f["deg_p95"] <= 1.0
            and f["ms_per_view_p95"] <= 40.0
        )
        print(
            f"  targets (fused: gave up <= 5 %, p95 <= 1.5 mm and 1 deg, <= 40 ms a view): "
            f"{'met' if met else 'NOT met'}"
        )
    if args.out != "-":
        write_json(args.out, stored)
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
