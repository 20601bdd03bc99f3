"""Algorithm 2 with and without the grasp prior, on held-out trials' in-hand frames.

The frames are taken where ``AssemblyParams.inspect_at`` says (in front of the sensor by default).

    .venv/bin/python benchmarks/bench_inhand_prior.py [--trials 50] [--configs SI HI] [--out FILE]

For each configuration (SI: the soft hand, HI: the jaws) and scenario, ``--trials`` trials run up to
their in-hand frame (complete: scene seeds 200 on, which no table uses; noise: the paper's noise
drawn from seed 77, not Table 1's series), and every variant of Algorithm 2 re-localizes the same
frames (``softgrasp.experiments.inhand_prior``). Prints first how far the brick is from the plan
in those frames (``in_hand_spread``: the hands' ``grasp_spread_*`` come from it), then per variant: how many estimates Algorithm 2
accepts, the error of the pose the trial would insert with (the estimate, else the planned grasp),
and how many lie within the clutch's capture (1.2 mm and 3 deg), against the named baseline, the
variant without the prior and with the table's coverage gate (Algorithm 2 as built before); then
the gate's rates: the true pose's pass rate and the rejection of poses slid 5 mm along the brick.
Single-threaded; about 3 s per trial to collect its frame. ``--out`` (default
``data/bench_inhand_prior.json``; ``-`` for none) stores the figures, which notebook 04 shows.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core (before numpy is imported)
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import json
from dataclasses import replace

from softgrasp import __version__
from softgrasp.configs import check_config
from softgrasp.experiments.inhand_prior import (
    gate_rates,
    held_frames,
    in_hand_spread,
    relocalize,
    variants,
)
from softgrasp.paths import repo_root
from softgrasp.trial.inhand import grasp_spread_at
from softgrasp.trial.world import process_model


def trial_arguments(description: str, trials: int, what: str, out_name: str):
    """The in-hand benchmarks' arguments: ``--trials`` (default ``trials``, per ``what``),
    ``--configs`` (HI and/or SI) and ``--out`` (default ``data/OUT_NAME``), parsed and checked."""
    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("--trials", type=int, default=trials, help=f"trials per {what}")
    ap.add_argument("--configs", nargs="+", default=["SI", "HI"], help="HI and/or SI")
    ap.add_argument("--out", default=str(repo_root() / "data" / out_name))
    args = ap.parse_args()
    if args.trials < 1:
        ap.error(f"--trials must be at least 1, got {args.trials}")
    return args


def main() -> None:
    args = trial_arguments(
        __doc__.splitlines()[0], 50, "configuration and scenario", "bench_inhand_prior.json"
    )
    stored = {"version": __version__, "trials": args.trials, "results": []}
    for config in args.configs:
        hand, _ = check_config(config)
        for scenario in ("complete", "noise"):
            records = held_frames(config, scenario, args.trials)
            print(f"{config}, {scenario} scenario: {len(records)} in-hand frames")
            t, r = in_hand_spread(records, process_model().symmetries)
            t_prior, r_prior = grasp_spread_at(hand, 20.0 if scenario == "noise" else 0.0)
            print(
                f"  in-hand spread (RMS offset from the plan): {t.round(2)} mm, "
                f"{r.round(2)} deg; the prior's scales: {t_prior.round(2)} mm, {r_prior.round(2)} deg"
            )
            stored.setdefault("spread", []).append(
                {"config": config, "scenario": scenario, "t_mm": t.tolist(), "r_deg": r.tolist()}
            )
            results = {
                name: relocalize(records, p, hand) for name, p in variants(hand, scenario).items()
            }
            base = next(iter(results.values()))
            for name, r in results.items():
                ratio = r.captured / max(base.captured, 1)
                print(f"  {name:32s} {r.line()}  ({ratio:.2f}x the baseline's captured)")
                stored["results"].append(
                    {"config": config, "scenario": scenario, "variant": name, **r.summary()}
                )
            default = variants(hand, scenario)["prior, gate 5 % (default)"]
            for share in (0.25, 0.05):
                p = replace(default, likelihood=replace(default.likelihood, min_known=share))
                passed, rejected = gate_rates(records, p, hand)
                print(
                    f"  gate {share * 100:2.0f} %: the true pose passes in {passed:.0%}, "
                    f"a pose slid 5 mm along the brick fails in {rejected:.0%}"
                )
    if args.out != "-":
        with open(args.out, "w") as f:
            json.dump(stored, f, indent=1)
            f.write("\n")
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
