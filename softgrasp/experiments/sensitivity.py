"""How far the soft configurations' results move with the soft hand's least-known parameters.

Each parameter of ``PARAMETERS`` (none has a published value: see ``params.SoftHandParams``) is set
to ``FACTORS`` times its default, one at a time, and S and SI run the first ``TRIALS`` trials of
both scenarios with that hand: noise draw i / scene seed i is trial i, as in the main experiments,
whose rows (``noise.csv``, ``complete.csv``) are the default hand's. Rows go to
``data/results/sensitivity.csv``; the experiment column names the run, e.g.
``noise lateral_friction x0.5``, and the ``factor`` column holds the multiplier.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from ..params import SOFT_HAND
from ..paths import results_dir
from ..results.outcomes import by_config
from ..results.stats import wilson
from ..trial.record import TrialRecord
from ..trial.run import run_trial, run_trial_branched
from .assembly import SCENARIO, complete_specs, noise_specs, run_experiment_specs
from .repeatability import mean_poses, scenario_beliefs
from .runner import ResultsFile, TrialSpec

#: The soft hand's three least-known parameters that act under its solver (``SoftHandParams``
#: fields; none measured on this hand): the fingers' and the post's friction on ABS, and the
#: joints' damping ratio. The pad stiffness has no published value either, but the MLCP solver the
#: hand steps with treats contacts as rigid, so it acts only through the pads' twist stiffness
#: (``SoftHandParams.pad_torsion_stiffness``, ``sim.contact.PatchTorsion``), not on the grip.
PARAMETERS = ("lateral_friction", "post_friction", "damping_ratio")
#: Multipliers of each default: half and double, as the plausible range of an unmeasured value.
FACTORS = (0.5, 2.0)
CONFIGS = ("S", "SI")
SCENARIOS = ("noise", "complete")
TRIALS = 30
COLUMNS = ("factor",)


def run_name(scenario: str, parameter: str, factor: float) -> str:
    """The experiment column of one run: scenario, parameter and multiplier."""
    return f"{scenario} {parameter} x{factor:g}"


#: Every run by its experiment name: (scenario, parameter, factor).
RUNS = {
    run_name(s, name, f): (s, name, f) for s in SCENARIOS for name in PARAMETERS for f in FACTORS
}


def hand_variant(parameter: str, factor: float):
    """The default soft hand with ``parameter`` scaled by ``factor``."""
    if parameter not in PARAMETERS:
        raise ValueError(f"unknown parameter {parameter!r}: choose from {', '.join(PARAMETERS)}")
    return replace(SOFT_HAND, **{parameter: getattr(SOFT_HAND, parameter) * factor})


def specs(trials: int = TRIALS) -> list[TrialSpec]:
    """Every trial of every run: the main experiments' first ``trials`` specs of S and SI, renamed."""
    base = {
        "noise": noise_specs(CONFIGS, trials),
        "complete": complete_specs(CONFIGS, trials),
    }
    return [
        replace(spec, experiment=name, extra=(("factor", float(factor)),))
        for name, (scenario, _, factor) in RUNS.items()
        for spec in base[scenario]
    ]


def run_variant(spec: TrialSpec) -> TrialRecord:
    """The trial function of ``runner.run_trials`` (module level, so workers can unpickle it)."""
    scenario, parameter, factor = RUNS[spec.experiment]
    return run_trial(
        spec.config,
        spec.seed,
        SCENARIO[scenario],
        spec.noise,
        X_bar=scenario_beliefs(SCENARIO[scenario]),
        hand_params=hand_variant(parameter, factor),
    )


def run_variant_branched(spec: TrialSpec, branch: TrialSpec) -> tuple[TrialRecord, TrialRecord]:
    """``run_variant`` of a pair of ``runner.branch_units`` (SI and S) from one grasp."""
    scenario, parameter, factor = RUNS[spec.experiment]
    return run_trial_branched(
        spec.config,
        branch.config,
        spec.seed,
        SCENARIO[scenario],
        spec.noise,
        X_bar=scenario_beliefs(SCENARIO[scenario]),
        hand_params=hand_variant(parameter, factor),
    )


def results_file(path: Path | None = None) -> ResultsFile:
    """``data/results/sensitivity.csv`` (or ``path``) with the study's ``factor`` column."""
    return ResultsFile(results_dir() / "sensitivity.csv" if path is None else path, COLUMNS)


def run_sensitivity(trials: int = TRIALS, workers: int = 1, scheduler=None, progress=True):
    """Run (or resume) every trial into ``data/results/sensitivity.csv``; the ResultsFile, the
    number of trials run now and their rate (trials/s)."""
    mean_poses()  # (re)computed here once, not by every worker
    return run_experiment_specs(
        specs(trials),
        run_variant,
        results_file(),
        workers,
        scheduler,
        progress,
        run_variant_branched,
    )


def sensitivity_runs(
    rows: list[dict], baseline: dict[str, list[dict]], trials: int = TRIALS
) -> dict[str, list[tuple[str | None, float, dict[str, list[dict]]]]]:
    """By scenario, every run as (parameter, factor, rows of each of ``CONFIGS``): first the default
    hand (parameter None, factor 1: ``baseline``, the main experiments' rows by scenario, their
    first ``trials`` trials), then each parameter at each factor, from ``rows``."""
    out = {}
    for scenario in SCENARIOS:
        base = {
            c: [r for r in rs if r["trial"] < trials]
            for c, rs in by_config(baseline.get(scenario, []), scenario).items()
        }
        groups = [(None, 1.0, base)] + [
            (name, f, by_config(rows, run_name(scenario, name, f)))
            for name in PARAMETERS
            for f in FACTORS
        ]
        out[scenario] = [(name, f, {c: g.get(c, []) for c in CONFIGS}) for name, f, g in groups]
    return out


def sensitivity_table(
    rows: list[dict], baseline: dict[str, list[dict]], trials: int = TRIALS
) -> str:
    """Markdown: grasp and assembly rates [95% Wilson CI] of S and SI for every run, beside the
    default hand's on the same trials (``baseline``: the main experiments' rows by scenario)."""
    head = "| scenario | parameter | factor | " + " | ".join(
        f"{c} grasp | {c} assembly" for c in CONFIGS
    )
    lines = [head + " |", "|---" * (3 + 2 * len(CONFIGS)) + "|"]

    def cells(group: dict[str, list[dict]]) -> str:
        out = []
        for c in CONFIGS:
            rs = group.get(c, [])
            n = len(rs)
            out.append(str(wilson(sum(r["grasped"] for r in rs), n)) + f" ({n})")
            out.append(str(wilson(sum(r["assembled"] for r in rs), n)))
        return " | ".join(out)

    for scenario, runs in sensitivity_runs(rows, baseline, trials).items():
        for name, f, group in runs:
            what = "| (default) | 1" if name is None else f"| {name} | {f:g}"
            lines.append(f"| {scenario} {what} | {cells(group)} |")
    return "\n".join(lines) + "\n"
