"""Throughput of the trial runner on 1 and more workers, local processes and Dask, and its scaling.

    .venv/bin/python benchmarks/bench_parallel.py [--draws 8] [--workers 2] [--configs H,HI,S,SI]

Runs the first ``--draws`` trials of the noise experiment for every configuration (each X / XI
pair from one grasp, as ``softgrasp reproduce`` does) four ways into scratch results folders:
serially (the baseline), in ``--workers`` local processes, and on a Dask LocalCluster of 1 and of
``--workers`` single-threaded worker processes. It prints each way's wall time, trials per second,
speed-up against the serial run and the scaling efficiency (speed-up / workers; target >= 0.9),
and checks that all four wrote the same rows, byte for byte but for ``time_ms``.

The same command points at a cluster: ``softgrasp reproduce --experiment noise --scheduler
tcp://HOST:8786`` runs the trials on the Dask scheduler at HOST (start it with ``dask scheduler``
and each worker host with ``dask worker tcp://HOST:8786 --nthreads 1``; every host needs this
checkout installed, at the same commit).
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time
from pathlib import Path

from softgrasp.experiments.assembly import (
    noise_specs,
    results_file,
    run_experiment_specs,
    run_spec,
    run_spec_branched,
)
from softgrasp.experiments.repeatability import mean_poses
from softgrasp.experiments.runner import COLUMNS, LOCAL_CLUSTER
from softgrasp.paths import data_dir

#: The noise scenario's inputs, copied into the scratch results folder the trials read.
INPUTS = ("noise_series.json", "noise_mean_poses.json")


def run_way(specs, folder: Path, workers: int, scheduler: str | None) -> float:
    """Run ``specs`` into ``folder/noise.csv`` (inputs from ``$SOFTGRASP_RESULTS_DIR``); the wall
    time (s)."""
    folder.mkdir(parents=True)
    t0 = time.perf_counter()
    run_experiment_specs(
        specs,
        run_spec,
        results_file("noise", folder / "noise.csv"),
        workers,
        scheduler,
        progress=False,
        branched_fn=run_spec_branched,
    )
    return time.perf_counter() - t0


def stable_lines(path: Path) -> list[str]:
    """The file's lines without the ``time_ms`` column."""
    keep = [i for i, c in enumerate(COLUMNS) if c != "time_ms"]
    return [",".join(line.split(",")[i] for i in keep) for line in path.read_text().splitlines()]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--draws", type=int, default=8, help="noise draws per configuration")
    ap.add_argument("--workers", type=int, default=2, help="workers of the parallel runs")
    ap.add_argument("--configs", default="H,HI,S,SI")
    args = ap.parse_args()
    # the scratch folders hold the inputs too, so that no run reads or writes data/results
    scratch = Path(tempfile.mkdtemp(prefix="bench-parallel-"))
    os.environ["SOFTGRASP_RESULTS_DIR"] = str(scratch / "inputs")
    (scratch / "inputs").mkdir()
    for name in INPUTS:
        shutil.copy(data_dir() / "results" / name, scratch / "inputs" / name)
    specs = noise_specs(args.configs.split(","), args.draws)
    mean_poses()  # recomputed (untimed) if the stored ones are of other code
    ways = [
        ("serial", 1, None),
        (f"{args.workers} processes", args.workers, None),
        ("Dask, 1 worker", 1, LOCAL_CLUSTER),
        (f"Dask, {args.workers} workers", args.workers, LOCAL_CLUSTER),
    ]
    print(
        f"{len(specs)} noise trials ({args.draws} draws x {args.configs}), {os.cpu_count()} cores"
    )
    print(f"{'way':<20} {'wall s':>8} {'trials/s':>9} {'speed-up':>9} {'efficiency':>11}")
    base = None
    rows = {}
    try:
        for label, workers, scheduler in ways:
            folder = scratch / label.replace(" ", "_").replace(",", "")
            wall = run_way(specs, folder, workers, scheduler)
            base = wall if base is None else base
            speedup = base / wall
            print(
                f"{label:<20} {wall:8.1f} {len(specs) / wall:9.3f} {speedup:9.2f} "
                f"{speedup / workers:11.2f}"
            )
            rows[label] = stable_lines(folder / "noise.csv")
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    first = next(iter(rows.values()))
    same = all(r == first for r in rows.values())
    print(f"rows of all {len(rows)} ways identical but for time_ms: {same}")
    if not same:
        raise SystemExit(1)


if __name__ == "__main__":
    main()
