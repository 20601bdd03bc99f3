"""Where a trial's time goes: physics steps, rendering, perception and everything else, per stage.

    .venv/bin/python benchmarks/bench_trial.py [--seeds 2] [--configs H HI S SI]
        [--scenarios noise complete] [--cold]
    .venv/bin/python benchmarks/bench_trial.py --one SI noise 3      # one trial, this process only
    .venv/bin/python benchmarks/bench_trial.py --seeds 2 --baseline [REF]   # before / after

Runs, in this one process, ``--seeds`` seeded trials of every (scenario, configuration) as
``experiments.assembly.run_spec`` does (noise: draw i of the stored series, seed i; complete: seed i),
after one untimed warm-up trial per hand (a worker process runs many trials: what a process builds
once is not a trial's cost). Each stage's wall time (stage ends from ``run_trial``'s ``on_stage``
hook; "localize" from the pre-grasp localization's return; "finish" is scoring after the lift) is
split into:
  * step: ``BulletClient.stepSimulation``;
  * render: ``RgbdCamera.render`` (the rasterizer, traced planes and the sensor's noise model);
  * perception: Algorithm 1 (``perception.pregrasp.localize``), Algorithm 2
    (``perception.inhand.localize_in_hand``) and the finger classifier's ``predict``;
  * other: the rest (world building, URDF loading, planning, IK, the controllers, files read).
It prints one table of means per trial (ms) and the share of a trial outside step + render
(target: at most 15 %).

``--baseline REF`` (default 1507d58, the last commit before the cuts of Python around the steps)
runs the same trials twice with the same harness, each set in a process of its own: on this tree,
and on REF checked out into a temporary ``git worktree`` (removed afterwards) with ``PYTHONPATH``
pointing at it. The two processes take the trials in turn (which goes first alternates), so that a
change of the machine's load falls on both. It prints each set's mean wall and CPU time
(``time.process_time``) per trial and its split per (scenario, configuration), the trials per
second of each and the ratio new / old. A change that keeps every trial bit-identical leaves
"steps" and "step" as they were: what they move by is the measurement's noise.

``--cold`` adds the in-hand stage of trials each run in a fresh process (default SI noise seed 3
and SI complete seed 3), split further into model preparation (``perception.icp.prepare``) and
loading the finger classifier, to show what a first trial in a process pays for.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from contextlib import contextmanager
from pathlib import Path

from pybullet_utils.bullet_client import BulletClient

import softgrasp.perception.icp as icp
import softgrasp.perception.inhand as p_inhand
import softgrasp.perception.pregrasp as p_pregrasp
import softgrasp.trial.inhand as t_inhand
import softgrasp.trial.run as t_run
from softgrasp.camera import RgbdCamera
from softgrasp.experiments.assembly import SCENARIO, complete_specs, noise_specs
from softgrasp.experiments.repeatability import scenario_beliefs
from softgrasp.perception.hand_classifier import HandClassifier

CATEGORIES = ("step", "render", "perception")
#: ``--baseline``'s default: the last commit before the cuts of the Python around the steps.
BASELINE = "1507d58"
REPO = Path(__file__).resolve().parent.parent
#: Timed only as details of the in-hand stage (they nest inside the categories above).
DETAILS = ("prepare", "classifier_load")


class Clock:
    """Time per category (outermost timed call wins, so nothing is counted twice) and per detail,
    with stage marks that close the time since the previous mark."""

    def __init__(self):
        self.depth = 0
        self.spent = defaultdict(float)
        self.steps = 0
        self.reset()

    def reset(self):
        self.stages: list[tuple[str, float, dict, int]] = []
        self.t_mark = time.perf_counter()
        self.at_mark = dict(self.spent)
        self.steps_at_mark = self.steps

    @contextmanager
    def timing(self, category: str, detail: bool = False):
        outer = detail or self.depth == 0
        if not detail:
            self.depth += 1
        t0 = time.perf_counter()
        try:
            yield
        finally:
            if outer:
                self.spent[category] += time.perf_counter() - t0
            if not detail:
                self.depth -= 1

    def mark(self, stage: str) -> None:
        """Close a stage; a name seen before in the trial (the final "lift") becomes "lift 2"."""
        now = time.perf_counter()
        seen = sum(1 for s in self.stages if s[0].split(" ")[0] == stage)
        stage = f"{stage} {seen + 1}" if seen else stage
        delta = {k: v - self.at_mark.get(k, 0.0) for k, v in self.spent.items()}
        self.stages.append((stage, now - self.t_mark, delta, self.steps - self.steps_at_mark))
        self.t_mark, self.at_mark, self.steps_at_mark = now, dict(self.spent), self.steps


CLOCK = Clock()


def _wrap(owner, name: str, category: str, detail: bool = False) -> None:
    fn = getattr(owner, name)

    def timed(*args, **kwargs):
        with CLOCK.timing(category, detail):
            return fn(*args, **kwargs)

    setattr(owner, name, timed)


def install() -> None:
    """Wrap the timed entry points (in this benchmark process only)."""
    getattr_ = BulletClient.__getattr__

    def bullet_getattr(self, name):
        attribute = getattr_(self, name)
        if name != "stepSimulation":
            return attribute

        def step(*args, **kwargs):
            CLOCK.steps += 1
            with CLOCK.timing("step"):
                return attribute(*args, **kwargs)

        return step

    BulletClient.__getattr__ = bullet_getattr
    _wrap(RgbdCamera, "render", "render")
    _wrap(t_run, "localize", "perception")
    _wrap(t_inhand, "localize_in_hand", "perception")
    _wrap(HandClassifier, "predict", "perception")
    _wrap(p_pregrasp, "prepare", "prepare", detail=True)
    _wrap(p_inhand, "prepare", "prepare", detail=True)
    _wrap(icp, "prepare", "prepare", detail=True)
    _wrap(t_inhand, "load_hand_classifier", "classifier_load", detail=True)
    localize_table = t_run.localize_table

    def localize_marked(*args, **kwargs):
        out = localize_table(*args, **kwargs)
        CLOCK.mark("localize")
        return out

    t_run.localize_table = localize_marked


def run_one(spec) -> list[tuple[str, float, dict, int]]:
    """Run one trial as ``run_spec`` does; its stages as (stage, wall s, seconds per category, steps),
    the trial's CPU time (s) under the pseudo-category "cpu" of its last stage."""
    CLOCK.reset()
    cpu = time.process_time()
    t_run.run_trial(
        spec.config,
        spec.seed,
        SCENARIO[spec.experiment],
        spec.noise,
        X_bar=scenario_beliefs(SCENARIO[spec.experiment]),
        on_stage=lambda stage, world: CLOCK.mark(stage),
    )
    CLOCK.mark("finish")
    CLOCK.stages[-1][2]["cpu"] = time.process_time() - cpu
    return CLOCK.stages


def specs_of(scenario: str, config: str, seeds):
    build = noise_specs if scenario == "noise" else complete_specs
    specs = build([config], trials=max(seeds) + 1)
    return [s for s in specs if s.seed in set(seeds)]


def table(results: dict) -> float:
    """Print the table of means per trial; return the share of time outside step + render."""
    head = (
        f"{'scenario':9s}{'cfg':4s}{'stage':10s}{'wall ms':>9s}{'steps':>7s}{'step':>8s}"
        f"{'render':>8s}{'percep':>8s}{'other':>8s}{'other%':>7s}"
    )
    print(head)
    print("-" * len(head))
    wall_all = outside_all = 0.0
    for (scenario, config), trials in results.items():
        n = len(trials)
        order, sums = [], {}
        for stages in trials:
            for stage, wall, spent, steps in stages:
                if stage not in sums:
                    order.append(stage)
                    sums[stage] = defaultdict(float)
                s = sums[stage]
                s["wall"] += wall
                s["steps"] += steps
                for c in CATEGORIES:
                    s[c] += spent.get(c, 0.0)
        total = defaultdict(float)
        for stage in order + ["total"]:
            s = total if stage == "total" else sums[stage]
            if stage != "total":
                for k, v in s.items():
                    total[k] += v
            other = s["wall"] - sum(s[c] for c in CATEGORIES)
            print(
                f"{scenario:9s}{config:4s}{stage:10s}{1e3 * s['wall'] / n:9.0f}{s['steps'] / n:7.0f}"
                + "".join(f"{1e3 * s[c] / n:8.0f}" for c in CATEGORIES)
                + f"{1e3 * other / n:8.0f}{100 * other / max(s['wall'], 1e-9):6.0f}%"
            )
        wall_all += total["wall"]
        outside_all += total["wall"] - total["step"] - total["render"]
        print()
    share = outside_all / wall_all
    print(
        f"time outside stepSimulation + rendering: {100 * share:.1f} % of {wall_all:.1f} s "
        f"(target <= 15 %); {sum(len(t) for t in results.values()) / wall_all:.2f} trials/s "
        "on one core"
    )
    return share


def totals(results: dict) -> dict:
    """(scenario, config) -> mean ms per trial of wall, cpu, steps and each category."""
    out = {}
    for key, trials in results.items():
        t = defaultdict(float)
        for stages in trials:
            for _, wall, spent, steps in stages:
                t["wall"] += wall
                t["steps"] += steps
                for k, v in spent.items():
                    t[k] += v
        n = len(trials)
        out[key] = {k: (v / n if k == "steps" else 1e3 * v / n) for k, v in t.items()}
        out[key]["n"] = n
    return out


def compare(old: dict, new: dict) -> None:
    """Print both runs' means per trial (old > new) and the ratios new / old."""
    cols = ("wall", "cpu", "step", "render", "percep", "other")
    print("mean ms per trial, old > new; ratio new/old of cpu and other")
    print(
        f"{'':13s}{'steps':>6s}" + "".join(f"{c:>12s}" for c in cols) + f"{'cpu':>6s}{'other':>6s}"
    )
    sums = {"old": defaultdict(float), "new": defaultdict(float)}
    for key in old:
        o, n = dict(old[key]), dict(new[key])
        for name, t in (("old", o), ("new", n)):
            t["percep"] = t.get("perception", 0.0)
            t["other"] = t["wall"] - sum(t.get(c, 0.0) for c in CATEGORIES)
            for c in ("wall", "cpu"):
                sums[name][c] += t[c] * t["n"]
            sums[name]["n"] += t["n"]
        print(
            f"{key[0]:9s}{key[1]:4s}{n['steps']:6.0f}"
            + "".join(f"{o.get(c, 0.0):7.0f}>{n.get(c, 0.0):4.0f}" for c in cols)
            + f"{n['cpu'] / o['cpu']:6.2f}{n['other'] / max(o['other'], 1e-9):6.2f}"
        )
    o, n = sums["old"], sums["new"]
    print(
        f"trials/s on one core: old {1e3 * o['n'] / o['wall']:.3f}, new {1e3 * n['n'] / n['wall']:.3f}"
        f" (x{o['wall'] / n['wall']:.2f}) by wall time; old {1e3 * o['n'] / o['cpu']:.3f}, new "
        f"{1e3 * n['n'] / n['cpu']:.3f} (x{o['cpu'] / n['cpu']:.2f}) by CPU time"
    )


#: A ``--serve`` process's answer lines start with this (pybullet prints to stdout too).
ANSWER = "@@"


def serve() -> None:
    """``--baseline``'s runner: warm up, say so, then run one trial per (scenario, config, seed)
    line read from stdin and answer with its stages as JSON."""
    install()
    for config in ("HI", "SI"):  # warm-up: one trial per hand, untimed
        run_one(specs_of("complete", config, [0])[0])
    print(ANSWER, flush=True)
    for line in sys.stdin:
        scenario, config, seed = json.loads(line)
        print(ANSWER + json.dumps(run_one(specs_of(scenario, config, [seed])[0])), flush=True)


class Runner:
    """A warmed-up ``serve`` process on the package of ``tree``."""

    def __init__(self, tree: Path):
        self.proc = subprocess.Popen(
            [sys.executable, __file__, "--serve"],
            cwd=tree,
            env=dict(os.environ, PYTHONPATH=str(tree)),
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )

    def answer(self) -> str:
        for line in self.proc.stdout:
            if line.startswith(ANSWER):
                return line[len(ANSWER) :]
        raise RuntimeError(f"the bench process ended (exit {self.proc.wait()})")

    def run(self, scenario: str, config: str, seed: int) -> list:
        self.proc.stdin.write(json.dumps([scenario, config, seed]) + "\n")
        self.proc.stdin.flush()
        return json.loads(self.answer())

    def close(self) -> None:
        self.proc.stdin.close()
        self.proc.wait()


def baseline(ref: str, seeds: int, scenarios, configs) -> None:
    """``--baseline``: the same trials on ``ref`` (a temporary worktree) and on this tree, one
    process each, trial by trial in turn (which goes first alternates), so that both sets see the
    same load."""
    tmp = Path(tempfile.mkdtemp(prefix="bench_trial_"))
    tree = tmp / "tree"
    subprocess.run(
        ["git", "-C", str(REPO), "worktree", "add", "--detach", "--quiet", str(tree), ref],
        check=True,
    )
    try:
        sha = subprocess.run(
            ["git", "-C", str(tree), "rev-parse", "--short", "HEAD"],
            check=True,
            capture_output=True,
            text=True,
        ).stdout.strip()
        print(f"old: {ref} ({sha}), new: this tree; one process each, trials taken in turn")
        runners = {"old": Runner(tree), "new": Runner(REPO)}
        try:
            for r in runners.values():
                r.answer()  # warmed up
            results = {name: defaultdict(list) for name in runners}
            turn = 0
            for scenario in scenarios:
                for config in configs:
                    for seed in range(seeds):
                        order = ("old", "new") if turn % 2 == 0 else ("new", "old")
                        turn += 1
                        for name in order:
                            stages = runners[name].run(scenario, config, seed)
                            results[name][(scenario, config)].append(stages)
        finally:
            for r in runners.values():
                r.close()
    finally:
        subprocess.run(
            ["git", "-C", str(REPO), "worktree", "remove", "--force", str(tree)], check=False
        )
        subprocess.run(["rm", "-rf", str(tmp)], check=False)
    compare(totals(results["old"]), totals(results["new"]))


def one(config: str, scenario: str, seed: int) -> None:
    """One trial in this process: print its stages as JSON (for ``--cold``)."""
    install()
    spec = specs_of(scenario, config, [seed])[0]
    stages = run_one(spec)
    print(
        json.dumps(
            [
                {"stage": st, "wall_ms": 1e3 * w, "steps": n, **{k: 1e3 * v for k, v in sp.items()}}
                for st, w, sp, n in stages
            ]
        )
    )


def cold(trials) -> None:
    print("\nin-hand stage of a trial run first in a fresh process (ms):")
    print(
        f"{'trial':22s}{'wall':>7s}{'steps':>7s}{'step':>7s}{'render':>7s}{'percep':>7s}"
        f"{'prepare':>8s}{'clf load':>9s}{'other':>7s}"
    )
    for config, scenario, seed in trials:
        out = subprocess.run(
            [sys.executable, __file__, "--one", config, scenario, str(seed)],
            check=True,
            capture_output=True,
            text=True,
        ).stdout
        stages = {s["stage"]: s for s in json.loads(out.strip().splitlines()[-1])}
        s = defaultdict(float, stages["inhand"])
        other = s["wall_ms"] - sum(s[c] for c in CATEGORIES)
        loc = stages.get("localize", {}).get("prepare", 0.0)
        print(
            f"{f'{config} {scenario} seed {seed}':22s}{s['wall_ms']:7.0f}{s['steps']:7.0f}"
            f"{s['step']:7.0f}"
            f"{s['render']:7.0f}{s['perception']:7.0f}{s['prepare']:8.0f}"
            f"{s['classifier_load']:9.0f}{other:7.0f}"
            + (f"   (pre-grasp localize prepared the model: {loc:.0f} ms)" if loc else "")
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=2, help="trials per type, seeds 0.. (default 2)")
    ap.add_argument("--configs", nargs="+", default=["H", "HI", "S", "SI"])
    ap.add_argument("--scenarios", nargs="+", default=["noise", "complete"])
    ap.add_argument("--cold", action="store_true", help="also the fresh-process in-hand stages")
    ap.add_argument(
        "--baseline",
        nargs="?",
        const=BASELINE,
        metavar="REF",
        help=f"the same trials on git REF too (default {BASELINE}), and the ratios",
    )
    ap.add_argument("--serve", action="store_true", help=argparse.SUPPRESS)  # --baseline's runner
    ap.add_argument(
        "--one", nargs=3, metavar=("CONFIG", "SCENARIO", "SEED"), help=argparse.SUPPRESS
    )
    args = ap.parse_args()
    if args.one:
        one(args.one[0], args.one[1], int(args.one[2]))
        return
    if args.serve:
        serve()
        return
    if args.baseline:
        baseline(args.baseline, args.seeds, args.scenarios, args.configs)
        return
    install()
    for config in ("HI", "SI"):  # warm-up: one trial per hand, untimed
        run_one(specs_of("complete", config, [0])[0])
    results = {}
    for scenario in args.scenarios:
        for config in args.configs:
            specs = specs_of(scenario, config, list(range(args.seeds)))
            results[(scenario, config)] = [run_one(s) for s in specs]
    table(results)
    if args.cold:
        cold([("SI", "noise", 3), ("SI", "complete", 3)])


if __name__ == "__main__":
    main()
