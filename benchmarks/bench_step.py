"""Where a physics step goes inside Bullet: its own profiler's phases, stage by stage of a trial.

    .venv/bin/python benchmarks/bench_step.py [--seeds 1] [--configs H S] [--scenarios complete]
        [--baseline]

``benchmarks/bench_trial.py`` finds that most of a trial is ``stepSimulation``; this splits that
time further. Each trial runs as ``experiments.assembly.run_spec`` does, with Bullet's profile
timings (``STATE_LOGGING_PROFILE_TIMINGS``) logged stage by stage, and prints, per stage, mean
microseconds per step of:
  * step: ``internalSingleStepSimulation``, the whole step;
  * collide: collision detection (``performDiscreteCollisionDetection``), of it ``aabb``, the
    bounding-box update of every object;
  * setup: building the solver rows (``solveGroupCacheFriendlySetup``), of it ``torsion``, the
    torsional-friction rows (``setupMultiBodyRollingFrictionConstraint``). The soft hand's MLCP
    leaves those rows out and uses them only when it falls back to PGS (``SoftHandParams``);
  * solve: the MLCP (``createMLCPFast`` + ``solveMLCP``) or the PGS iterations;
  * integrate: the multibodies' velocity and position updates;
and the contact points solved per step (three rows each: normal and two friction directions) and
the steps in which the MLCP failed and fell back to PGS. The profiler's own cost is inside the
figures, so they are a few per cent above ``bench_trial.py``'s. Every trial runs in a fresh process
(pybullet's profile buffer fills up over a trial or two and then records nothing).

``--baseline`` also runs every trial with the robot's own link pairs left in the broadphase
(``sim.bodies.exclude_self_pairs`` off, as up to 0.8.0) and prints the ratio of the step phases.
Its trajectories differ at rounding level (the simulation islands are united in another order), so
the two runs' stages can differ in length.
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import tempfile
from collections import defaultdict
from pathlib import Path

from bench_trial import specs_of  # the trial specs bench_trial.py times (same folder)

import softgrasp.trial.run as t_run
from softgrasp.experiments.assembly import SCENARIO
from softgrasp.experiments.repeatability import scenario_beliefs

#: column -> Bullet profile zones summed into it (names without their trailing thread digits)
ZONES = {
    "step": ("internalSingleStepSimulation",),
    "collide": ("performDiscreteCollisionDetection",),
    "aabb": ("updateAabbs",),
    "setup": ("solveGroupCacheFriendlySetup",),
    "torsion": ("setupMultiBodyRollingFrictionConstraint",),
    "solve": ("createMLCPFast", "solveMLCP", "solveGroupCacheFriendlyIterations"),
    "integrate": ("btMultiBody stepVelocities", "btMultiBody stepPositions"),
}
#: counted zones: steps, contact rows (3 per point), PGS runs (an MLCP fallback, or PGS itself)
COUNTS = {
    "steps": "internalSingleStepSimulation",
    "rows": "setupMultiBodyContactConstraint",
    "pgs": "solveGroupCacheFriendlyIterations",
}


def zone_times(path: Path) -> dict:
    """Inclusive microseconds per zone name and call counts of one profile file."""
    events = json.loads(path.read_text())["traceEvents"]
    open_at: dict[str, list[float]] = defaultdict(list)
    spent, calls = defaultdict(float), defaultdict(int)
    for e in events:
        name = re.sub(r"\d+$", "", e.get("name", ""))
        if e.get("ph") == "B":
            open_at[name].append(e["ts"])
        elif e.get("ph") == "E" and open_at[name]:
            spent[name] += e["ts"] - open_at[name].pop()
            calls[name] += 1
    return {"spent": spent, "calls": calls}


def profile_trial(spec, folder: Path) -> dict[str, dict]:
    """Run one trial with a profile log per stage; {stage: zone_times}, stages in order."""
    logs: list[tuple[str, Path]] = []
    state = {"log": None, "path": None, "i": 0}

    def on_stage(stage: str, world) -> None:
        c = world.client
        if state["log"] is not None:
            c.stopStateLogging(state["log"])
            logs.append((stage, state["path"]))
        state["i"] += 1
        state["path"] = folder / f"{spec.config}_{spec.seed}_{state['i']:02d}"
        state["log"] = c.startStateLogging(c.STATE_LOGGING_PROFILE_TIMINGS, str(state["path"]))

    t_run.run_trial(
        spec.config,
        spec.seed,
        SCENARIO[spec.experiment],
        spec.noise,
        X_bar=scenario_beliefs(SCENARIO[spec.experiment]),
        on_stage=on_stage,
    )
    out: dict[str, dict] = {}
    for stage, path in logs:
        files = sorted(path.parent.glob(path.name + "_*.json"))  # one file per profiled thread
        name = stage if stage not in out else f"{stage} 2"
        out[name] = zone_times(files[0]) if files else {"spent": {}, "calls": {}}
    return out


def table(title: str, trials: list[dict[str, dict]]) -> dict[str, float]:
    """Print the table; return the mean microseconds per step of every column over all stages."""
    cols = list(ZONES) + ["points", "fallbacks"]
    print(f"\n{title} ({len(trials)} trials; us per step, contact points per step)")
    print(f"{'stage':10s}{'steps':>7s}" + "".join(f"{c:>10s}" for c in cols))
    total = {"spent": defaultdict(float), "calls": defaultdict(int)}
    stages = list(dict.fromkeys(s for t in trials for s in t))
    for stage in stages + ["total"]:
        if stage == "total":
            spent, calls = total["spent"], total["calls"]
        else:
            spent, calls = defaultdict(float), defaultdict(int)
            for t in trials:
                for k, v in t.get(stage, {}).get("spent", {}).items():
                    spent[k] += v
                    total["spent"][k] += v
                for k, v in t.get(stage, {}).get("calls", {}).items():
                    calls[k] += v
                    total["calls"][k] += v
        steps = calls[COUNTS["steps"]]
        if not steps:
            continue
        per = [sum(spent[z] for z in zones) / steps for zones in ZONES.values()]
        # Under the MLCP a PGS run is a fallback; under PGS (the jaws) every step is one.
        mlcp = calls["solveMLCP"] > 0
        fallbacks = f"{calls[COUNTS['pgs']]:d}" if mlcp else "-"
        print(
            f"{stage:10s}{steps / len(trials):7.0f}"
            + "".join(f"{v:10.0f}" for v in per)
            + f"{calls[COUNTS['rows']] / 3 / steps:10.1f}{fallbacks:>10s}"
        )
    s = total["spent"]
    steps = total["calls"][COUNTS["steps"]] or 1
    step = s[ZONES["step"][0]] or 1.0
    shares = {k: sum(s[z] for z in zones) / step for k, zones in ZONES.items() if k != "step"}
    print(
        "share of the step: "
        + ", ".join(f"{k} {100 * v:.0f} %" for k, v in shares.items())
        + " (aabb is inside collide, torsion inside setup)"
    )
    return {k: sum(s[z] for z in zones) / steps for k, zones in ZONES.items()}


def run_in_fresh_process(
    config: str, scenario: str, seed: int, folder: Path, self_pairs: bool = False
) -> dict:
    extra = ["--self-pairs"] if self_pairs else []
    out = subprocess.run(
        [sys.executable, __file__, "--one", config, scenario, str(seed), str(folder), *extra],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    return json.loads(out.strip().splitlines()[-1])


def one(config: str, scenario: str, seed: int, folder: Path, self_pairs: bool) -> None:
    """Profile one trial in this process; print its stages' zone times as JSON. ``self_pairs``:
    leave the robot's own link pairs in the broadphase."""
    if self_pairs:
        import softgrasp.sim.arm as arm

        arm.exclude_self_pairs = lambda client, body: None
    print(json.dumps(profile_trial(specs_of(scenario, config, [seed])[0], folder)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=1, help="trials per type, seeds 0.. (default 1)")
    ap.add_argument("--configs", nargs="+", default=["H", "S"])
    ap.add_argument("--scenarios", nargs="+", default=["complete"])
    ap.add_argument(
        "--baseline",
        action="store_true",
        help="also with the robot's own link pairs in the broadphase, and the ratios",
    )
    ap.add_argument("--one", nargs=4, help=argparse.SUPPRESS)
    ap.add_argument("--self-pairs", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one:
        config, scenario, seed, folder = args.one
        one(config, scenario, int(seed), Path(folder), args.self_pairs)
        return
    if args.seeds < 1:
        ap.error(f"--seeds must be at least 1, got {args.seeds}")
    with tempfile.TemporaryDirectory() as tmp:
        for scenario in args.scenarios:
            for config in args.configs:
                trials = [
                    run_in_fresh_process(config, scenario, seed, Path(tmp))
                    for seed in range(args.seeds)
                ]
                now = table(f"{scenario} {config}", trials)
                if args.baseline:
                    base = [
                        run_in_fresh_process(config, scenario, seed, Path(tmp), self_pairs=True)
                        for seed in range(args.seeds)
                    ]
                    then = table(f"{scenario} {config}, baseline: robot self pairs kept", base)
                    print(
                        "ratio to the baseline, us per step: "
                        + ", ".join(f"{k} {now[k] / then[k]:.2f}" for k in now if then[k])
                    )


if __name__ == "__main__":
    main()
