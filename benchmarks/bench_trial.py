"""Where a trial's time goes: physics steps, rendering, perception and everything else, per stage.

    .venv/bin/python benchmarks/bench_trial.py [--seeds 2] [--configs H HI S SI]
        [--scenarios noise complete] [--cold]
    .venv/bin/python benchmarks/bench_trial.py --one SI noise 3      # one trial, this process only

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

``--cold`` adds the in-hand stage of trials each run in a fresh process (default SI noise seed 3
and SI complete seed 3), split further into model preparation (``perception.icp.prepare``) and
loading the finger classifier, to show what a first trial in a process pays for.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from collections import defaultdict
from contextlib import contextmanager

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
    """Run one trial as ``run_spec`` does; its stages as (stage, wall s, seconds per category, steps)."""
    CLOCK.reset()
    t_run.run_trial(
        spec.config,
        spec.seed,
        SCENARIO[spec.experiment],
        spec.noise,
        X_bar=scenario_beliefs(SCENARIO[spec.experiment]),
        on_stage=lambda stage, world: CLOCK.mark(stage),
    )
    CLOCK.mark("finish")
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
        "--one", nargs=3, metavar=("CONFIG", "SCENARIO", "SEED"), help=argparse.SUPPRESS
    )
    args = ap.parse_args()
    if args.one:
        one(args.one[0], args.one[1], int(args.one[2]))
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
