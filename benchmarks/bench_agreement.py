"""Agreement of reruns with stored results: do stored rows rerun to the same outcomes?

    .venv/bin/python benchmarks/bench_agreement.py [--rows 20] [--workers 2] [--seed 0]

Samples ``--rows`` rows of ``data/results/{noise,complete,sweep}.csv`` (the baseline: what the
committed code wrote), spread evenly over every (experiment, configuration) cell, reruns each
trial from its spec with the code as it is now, and prints:
  * outcome agreement (100 % for a change that keeps behaviour; for one that may change it, the
    chaotic floor of ``--null-change`` is what it can be held to, not 100 %), and how many rows
    agree in every column but the time;
  * per (experiment, configuration) cell: the stored assembly rate of the sampled rows against the
    rerun's, and whether the rerun's rate lies inside the stored rate's 95 % Wilson interval;
  * the wall time per trial, stored against now (the ratio is the speed-up).
Rows that disagree are listed so that they can be rerun one by one with ``softgrasp trial``.

``--workers 1`` reruns them serially and ``--dask`` on a local Dask cluster of two worker processes:
against rows written with two local workers, every column agreeing shows that the scheduling
changes nothing.

``--branched`` reruns each sampled row together with its partner (the same trial of its hand with or
without in-hand localization) as one branched pair, from one grasp (``run_spec_branched``), as the
experiments run them; ``--workers 1 --branched`` or ``--dask --branched`` then shows that the fork
gives every row, in every column, in this process and in a Dask worker alike.

``--null-change`` reruns the same rows with gravity 1 ppm stronger (the difference between 0 and
3 m above sea level): a change no outcome should depend on. Its agreement is the chaotic floor,
what a behaviour-preserving physics change can be expected to reach on the same rows.

``--judge`` judges a physics change (the code as it is now, against the stored rows of the code
before it) in one run: it reruns the rows with the code as it is and again with the null change,
and accepts the change when no cell's assembly count moves from the stored rows by more than the
largest move the null change makes from the rerun, and every cell's Wilson interval of the rerun
overlaps the stored one's.
"""

from __future__ import annotations

import argparse
import math
import statistics
import tempfile
from collections import defaultdict
from pathlib import Path

import numpy as np

from softgrasp.experiments.assembly import results_file, run_spec, run_spec_branched
from softgrasp.experiments.runner import COLUMNS, ResultsFile, TrialSpec, run_trials
from softgrasp.params import PHYSICS
from softgrasp.results.stats import wilson

EXPERIMENTS = ("noise", "complete", "sweep")
#: Columns that must agree for a rerun to count as identical (time and version may differ).
COMPARED = [c for c in COLUMNS if c not in ("time_ms", "version")]


def spec_of(row: dict) -> TrialSpec:
    """The spec a stored row was run from."""
    noise = (
        None
        if row["experiment"] == "complete"
        else (row["noise_x_mm"], row["noise_y_mm"], row["noise_theta_deg"])
    )
    extra = (("sigma_t_mm", row["sigma_t_mm"]),) if "sigma_t_mm" in row else ()
    return TrialSpec(row["experiment"], row["config"], row["trial"], row["seed"], noise, extra)


PARTNER = {"H": "HI", "HI": "H", "S": "SI", "SI": "S"}


def with_partners(rows: list[dict]) -> list[dict]:
    """``rows`` and, for each, the stored row of the same trial of its hand with or without in-hand
    localization (its branched partner), each once."""
    stored = {
        (name, r["config"], r["trial"]): r for name in EXPERIMENTS for r in results_file(name).rows
    }
    out: dict[tuple, dict] = {}
    for r in rows:
        for c in (r["config"], PARTNER[r["config"]]):
            key = (r["experiment"], c, r["trial"])
            if key in stored:
                out.setdefault(key, stored[key])
    return list(out.values())


def sample_rows(n: int, seed: int) -> list[dict]:
    """``n`` stored rows, as evenly as possible over the (experiment, configuration) cells."""
    cells: dict[tuple[str, str], list[dict]] = defaultdict(list)
    for name in EXPERIMENTS:
        for r in results_file(name).rows:
            cells[(name, r["config"])].append(r)
    if not cells:
        raise SystemExit("no stored rows in data/results/: run `make reproduce` first")
    rng = np.random.default_rng(seed)
    order = {k: list(rng.permutation(len(v))) for k, v in cells.items()}
    picked: list[dict] = []
    while len(picked) < n and any(order.values()):
        for k in sorted(cells):
            if order[k] and len(picked) < n:
                picked.append(cells[k][order[k].pop(0)])
    return picked


def run_spec_null_change(spec: TrialSpec):
    """``run_spec`` with gravity 1 ppm stronger (module level: spawned workers unpickle it)."""
    import dataclasses

    import softgrasp.sim.scene as scene

    scene.PHYSICS = dataclasses.replace(PHYSICS, gravity=PHYSICS.gravity * (1 + 1e-6))
    return run_spec(spec)


def same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return (math.isnan(a) and math.isnan(b)) or a == b
    return a == b


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rows", type=int, default=20, help="stored rows to rerun (default 20)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0, help="seed of the row sample")
    ap.add_argument(
        "--null-change",
        action="store_true",
        help="rerun with gravity 1 ppm stronger: the agreement of a change nothing depends on",
    )
    ap.add_argument(
        "--dask",
        action="store_true",
        help="rerun on a local Dask cluster of two worker processes (one thread each)",
    )
    ap.add_argument(
        "--branched",
        action="store_true",
        help="rerun every sampled row with its partner (X and XI) as one pair from one grasp",
    )
    ap.add_argument(
        "--judge",
        action="store_true",
        help="rerun with the code as it is and with the null change, and judge the change by the "
        "null change's floor and the Wilson intervals",
    )
    args = ap.parse_args()
    if args.branched and args.null_change:
        ap.error("--branched reruns the code as it is: drop --null-change")
    if args.judge:
        judge(args)
        return
    trial = run_spec_null_change if args.null_change else run_spec
    if not args.dask:
        compare(args, trial, None)
        return
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster:
        compare(args, trial, cluster.scheduler_address)


def rerun_rows(stored, trial, workers: int, scheduler=None, branched=False) -> dict[tuple, dict]:
    """The ``stored`` rows rerun with ``trial`` into a scratch folder, by (experiment, config,
    trial)."""
    by_exp: dict[str, list[dict]] = defaultdict(list)
    for r in stored:
        by_exp[r["experiment"]].append(r)
    rerun: dict[tuple, dict] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, rows in by_exp.items():
            extra = ("sigma_t_mm",) if name == "sweep" else ()
            out = ResultsFile(Path(tmp) / f"{name}.csv", extra)
            run_trials(
                [spec_of(r) for r in rows],
                trial,
                out,
                workers=workers,
                scheduler=scheduler,
                branched_fn=run_spec_branched if branched else None,
            )
            rerun.update({(r["experiment"], r["config"], r["trial"]): r for r in out.rows})
    return rerun


def judge(args) -> None:
    """Print each cell's assembly count stored, rerun now and rerun with the null change, and
    whether the change stays within the null change's floor and the Wilson intervals."""
    stored = sample_rows(args.rows, args.seed)
    now = rerun_rows(stored, run_spec, args.workers)
    null = rerun_rows(stored, run_spec_null_change, args.workers)
    cells: dict[tuple[str, str], list[dict]] = defaultdict(list)
    for r in stored:
        cells[(r["experiment"], r["config"])].append(r)
    key = lambda r: (r["experiment"], r["config"], r["trial"])  # noqa: E731
    moves, floor, overlap = [], [], True
    print(f"\n{len(stored)} stored rows: assembled, stored -> now (null change of now)")
    for (name, config), rows in sorted(cells.items()):
        k_old = sum(r["assembled"] for r in rows)
        k_now = sum(now[key(r)]["assembled"] for r in rows)
        k_null = sum(null[key(r)]["assembled"] for r in rows)
        a, b = wilson(k_old, len(rows)), wilson(k_now, len(rows))
        overlaps = a.low <= b.high and b.low <= a.high
        overlap &= overlaps
        moves.append(abs(k_now - k_old))
        floor.append(abs(k_null - k_now))
        print(
            f"  {name:8s} {config:2s}: {k_old} -> {k_now} ({k_null}) of {len(rows)}; "
            f"move {k_now - k_old:+d}, null move {k_null - k_now:+d}; "
            f"intervals overlap: {'yes' if overlaps else 'NO'}"
        )
    flips = sum(now[key(r)]["outcome"] != null[key(r)]["outcome"] for r in stored)
    agree = sum(now[key(r)]["outcome"] == r["outcome"] for r in stored)
    print(
        f"outcomes: {agree}/{len(stored)} agree with the stored rows; the null change flips {flips}"
    )
    ok = max(moves) <= max(floor) and overlap
    print(
        f"largest cell move {max(moves)}, null floor {max(floor)}; every interval overlaps: "
        f"{'yes' if overlap else 'NO'} -> change {'accepted' if ok else 'NOT accepted'}"
    )


def compare(args, trial, scheduler: str | None) -> None:
    """Rerun the sampled rows with ``trial`` (locally, or on ``scheduler``) and print the agreement."""
    stored = sample_rows(args.rows, args.seed)
    if args.branched:
        stored = with_partners(stored)
    rerun = rerun_rows(stored, trial, args.workers, scheduler, args.branched)
    change = " with gravity 1 ppm stronger (--null-change)" if args.null_change else ""
    change += " on a local Dask cluster" if scheduler else f" with {args.workers} worker(s)"
    change += ", each with its partner as a branched pair" if args.branched else ""
    print(
        f"\n{len(stored)} stored rows rerun{change} (baseline: the rows in data/results/, as committed)"
    )
    differ, outcome_differ = [], []
    for r in stored:
        new = rerun[(r["experiment"], r["config"], r["trial"])]
        if r["outcome"] != new["outcome"]:
            outcome_differ.append((r, new))
        if not all(same(r[c], new[c]) for c in COMPARED if c in r):
            differ.append((r, new))
    n = len(stored)
    print(
        f"outcomes agree: {n - len(outcome_differ)}/{n} ({100 * (n - len(outcome_differ)) / n:.1f} %)"
    )
    print(f"every column but the time agrees: {n - len(differ)}/{n}")
    for r, new in differ:
        cols = [c for c in COMPARED if c in r and not same(r[c], new[c])]
        print(
            f"  {r['experiment']} {r['config']} trial {r['trial']} seed {r['seed']}: "
            + ", ".join(f"{c} {r[c]!r} -> {new[c]!r}" for c in cols)
        )

    print(
        "\nassembly rate of the sampled rows, per cell: stored [95% Wilson CI] -> rerun (inside?)"
    )
    cells: dict[tuple[str, str], list[tuple[dict, dict]]] = defaultdict(list)
    for r in stored:
        cells[(r["experiment"], r["config"])].append(
            (r, rerun[(r["experiment"], r["config"], r["trial"])])
        )
    inside_all = True
    for (name, config), pairs in sorted(cells.items()):
        k_old = sum(a["assembled"] for a, _ in pairs)
        k_new = sum(b["assembled"] for _, b in pairs)
        rate = wilson(k_old, len(pairs))
        # A tolerance: the interval of 0 of n starts at a rounding error above 0.
        inside = rate.low - 1e-9 <= k_new / len(pairs) <= rate.high + 1e-9
        inside_all &= inside
        print(
            f"  {name:8s} {config:2s}: {rate} -> {100 * k_new / len(pairs):.0f}% "
            f"({len(pairs)} rows) {'yes' if inside else 'NO'}"
        )
    print(f"every cell inside its interval: {'yes' if inside_all else 'NO'}")

    old_ms = statistics.median(r["time_ms"] for r in stored)
    new_ms = statistics.median(b["time_ms"] for _, b in sum(cells.values(), []))
    print(
        f"\nwall time per trial, median: stored {old_ms / 1e3:.2f} s, now {new_ms / 1e3:.2f} s "
        f"(speed-up {old_ms / new_ms:.2f}x; both with {args.workers} workers sharing the machine)"
    )


if __name__ == "__main__":
    main()
