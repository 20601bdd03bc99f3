"""An in-air trial's time against a tabletop complete trial's (issue target: at most 2x).

    .venv/bin/python benchmarks/bench_inair.py [--seeds 20 21 22] [--configs H HI S SI]

Runs, in this one process and in turn, the tabletop complete trial (``trial.run.run_trial``, the
baseline: what Table 2 runs) and the in-air trial (``trial.inair.run_inair_trial``, complete
scenario) of every configuration and seed, after one untimed warm-up of each kind per hand (a
worker runs many trials: what a process builds once is not a trial's cost). Taking them in turn puts
a change of the machine's load on both. Prints per configuration the mean wall and CPU time
(``time.process_time``) of each kind, the ratio in-air / tabletop, and the in-air trial's mean time
per stage (``InAirRecord.timings_ms``), so that the stage that costs the ratio shows.
"""

from __future__ import annotations

import argparse
import time
from collections import defaultdict

import numpy as np

from softgrasp.configs import CONFIGS
from softgrasp.trial.inair import run_inair_trial
from softgrasp.trial.run import run_trial

TARGET = 2.0


def timed(fn, *args):
    w, c = time.perf_counter(), time.process_time()
    record = fn(*args)
    return record, time.perf_counter() - w, time.process_time() - c


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[20, 21, 22])
    ap.add_argument("--configs", nargs="+", default=list(CONFIGS), choices=CONFIGS)
    args = ap.parse_args()
    for hand_config in {c[0] for c in args.configs}:  # warm-up: one of each kind per hand
        run_trial(hand_config, 99, "complete")
        run_inair_trial(hand_config, 99, "complete")
    times = defaultdict(list)
    stages = defaultdict(lambda: defaultdict(list))
    for config in args.configs:
        for seed in args.seeds:
            _, w, c = timed(run_trial, config, seed, "complete")
            times[config, "tabletop"].append((w, c))
            record, w, c = timed(run_inair_trial, config, seed, "complete")
            times[config, "inair"].append((w, c))
            for stage, ms in record.timings_ms.items():
                if stage != "total":
                    stages[config][stage].append(ms / 1e3)
            print(f"  {config} seed {seed}: in air {w:.1f} s ({record.outcome})", flush=True)
    print(f"\nmean per trial over seeds {args.seeds} (s); target in air <= {TARGET:g} x tabletop")
    print("| config | tabletop wall | tabletop CPU | in-air wall | in-air CPU | ratio (wall) |")
    print("|---|---|---|---|---|---|")
    ratios = []
    for config in args.configs:
        t = np.mean(times[config, "tabletop"], axis=0)
        a = np.mean(times[config, "inair"], axis=0)
        ratios.append(a[0] / t[0])
        print(
            f"| {config} | {t[0]:.1f} | {t[1]:.1f} | {a[0]:.1f} | {a[1]:.1f} | {a[0] / t[0]:.2f} |"
        )
    print(
        f"overall ratio {np.mean(ratios):.2f} (target {TARGET:g}: {'met' if max(ratios) <= TARGET else 'not met'})"
    )
    print("\nin-air mean time per stage (s), stages that reached them:")
    names = list(dict.fromkeys(s for c in args.configs for s in stages[c]))
    print("| config | " + " | ".join(names) + " |")
    print("|---" * (len(names) + 1) + "|")
    for config in args.configs:
        cells = [f"{np.mean(stages[config][s]):.2f}" if stages[config][s] else "-" for s in names]
        print(f"| {config} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
