"""The paper's assembly experiments as trial specs for ``runner.run_trials``, and what they write.

* ``noise`` (Sec. 3.1, Table 1, Fig. 5): one series of 50 planar noise draws (Eq. 1-2,
  sigma_t 20 mm, sigma_r 20 deg), generated once from a seed and saved to
  ``data/results/noise_series.json``, the same draws for H, HI, S and SI.
* ``complete`` (Sec. 3.2, Table 2): 100 seeded random scenes, the same seeds for every configuration.
* ``sweep`` (beyond the paper): the noise scenario at sigma_t 0-40 mm (sigma_r at the paper's
  ratio), 20 draws per level saved to ``data/results/sweep_series.json``, the same for H, HI, S
  and SI; rows carry the level (``sigma_t_mm``) and go to ``data/results/sweep.csv``.
The noise scenario's pre-grasp poses X_bar come from the footnote 1-2 study
(``experiments.repeatability``).

Trial seeds are the trial indices (in the sweep, level k's draw i is trial k * draws + i, so no two
levels share a seed), so a row (config, seed, noise) reruns as
``softgrasp trial --config C --seed S --scenario X --noise DX DY DTHETA`` (X is ``noise`` for the sweep).
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from ..configs import CONFIGS, check_config
from ..errors import InputError
from ..geometry import sample_planar_noise
from ..io import write_json
from ..params import ASSEMBLY, AssemblyParams
from ..paths import results_dir
from ..trial.branch import can_fork
from ..trial.record import TrialRecord
from ..trial.run import run_trial, run_trial_branched
from .repeatability import mean_poses, scenario_beliefs
from .runner import ResultsFile, TrialSpec, run_trials

NOISE_SERIES_FILE = "noise_series.json"
SWEEP_SERIES_FILE = "sweep_series.json"
#: The ``trial.run_trial`` scenario each experiment's trials run in.
SCENARIO = {"noise": "noise", "complete": "complete", "sweep": "noise"}
#: Columns an experiment's rows carry besides ``runner.COLUMNS``.
EXTRA_COLUMNS = {"sweep": ("sigma_t_mm",)}
_SERIES_FRAME = {"units": ["mm", "mm", "deg"], "frame": "block (Eq. 1: X_bar @ X_tilde)"}


def _draws(
    seed: int, n: int, sigma_t_mm: float, sigma_r_deg: float
) -> list[tuple[float, float, float]]:
    """``n`` Eq. (2) draws from a generator seeded ``seed``: (x mm, y mm, theta deg), 6 decimals.
    The same seed gives the same standard-normal draws scaled by the sigmas."""
    rng = np.random.default_rng(seed)
    draws = sample_planar_noise(rng, n, sigma_t_mm * 1e-3, np.radians(sigma_r_deg))
    # + 0.0 turns the -0.0 of a zero sigma into 0.0
    return [
        (
            round(d.tx * 1e3, 6) + 0.0,
            round(d.ty * 1e3, 6) + 0.0,
            round(float(np.degrees(d.theta)), 6) + 0.0,
        )
        for d in draws
    ]


def _saved(path: Path, settings: dict, make, what: str) -> dict:
    """The JSON at ``path`` (written as ``settings`` plus ``make()`` when missing); a file whose
    settings differ is refused, since the trials run from it must stay the ones all configurations share."""
    if not path.exists():
        write_json(path, {**settings, **make()})
    data = json.loads(path.read_text())
    if any(data.get(k) != v for k, v in settings.items()):
        raise InputError(
            f"{path} holds a {what} made with other settings "
            f"({ {k: data.get(k) for k in settings} }, expected {settings}): move it away"
        )
    return data


def generate_noise_series(p: AssemblyParams = ASSEMBLY) -> list[tuple[float, float, float]]:
    """The series of ``p.noise_draws`` Eq. (2) draws from ``p.noise_seed``: (x mm, y mm, theta deg)."""
    return _draws(p.noise_seed, p.noise_draws, p.noise_sigma_t_mm, p.noise_sigma_r_deg)


def noise_series(
    path: Path | None = None, p: AssemblyParams = ASSEMBLY
) -> list[tuple[float, float, float]]:
    """The saved noise series (written from ``generate_noise_series`` when missing). A file made
    with other settings is refused: the series must stay the one all configurations share."""
    path = results_dir() / NOISE_SERIES_FILE if path is None else Path(path)
    settings = {
        "seed": p.noise_seed,
        "n": p.noise_draws,
        "sigma_t_mm": p.noise_sigma_t_mm,
        "sigma_r_deg": p.noise_sigma_r_deg,
    }
    data = _saved(
        path,
        settings,
        lambda: {**_SERIES_FRAME, "draws": [list(d) for d in generate_noise_series(p)]},
        "noise series",
    )
    return [tuple(float(v) for v in d) for d in data["draws"]]


SweepLevel = tuple[float, float, list[tuple[float, float, float]]]


def _check_sweep(p: AssemblyParams) -> None:
    levels = p.sweep_sigma_t_mm
    if (
        not levels
        or any(not np.isfinite(t) or t < 0 for t in levels)
        or len(set(levels)) != len(levels)
    ):
        raise ValueError(
            f"AssemblyParams.sweep_sigma_t_mm must be distinct non-negative numbers (mm), got {levels}"
        )
    if p.sweep_draws < 1:
        raise ValueError(f"AssemblyParams.sweep_draws must be at least 1, got {p.sweep_draws}")


def generate_sweep_series(p: AssemblyParams = ASSEMBLY) -> list[SweepLevel]:
    """Per sweep level (sigma_t mm, sigma_r deg, draws): ``p.sweep_draws`` Eq. (2) draws
    (x mm, y mm, theta deg) from ``p.sweep_seed``, the same standard-normal draws at every level."""
    _check_sweep(p)
    return [
        (float(t), float(r), _draws(p.sweep_seed, p.sweep_draws, t, r))
        for t, r in zip(p.sweep_sigma_t_mm, p.sweep_sigma_r_deg)
    ]


def sweep_series(path: Path | None = None, p: AssemblyParams = ASSEMBLY) -> list[SweepLevel]:
    """The saved sweep series (``data/results/sweep_series.json``, written from
    ``generate_sweep_series`` when missing); a file made with other settings is refused."""
    _check_sweep(p)
    path = results_dir() / SWEEP_SERIES_FILE if path is None else Path(path)
    settings = {
        "seed": p.sweep_seed,
        "n": p.sweep_draws,
        "sigma_t_mm": [float(t) for t in p.sweep_sigma_t_mm],
        "sigma_r_deg": [float(r) for r in p.sweep_sigma_r_deg],
    }
    data = _saved(
        path,
        settings,
        lambda: {
            **_SERIES_FRAME,
            "levels": [
                {"sigma_t_mm": t, "sigma_r_deg": r, "draws": [list(d) for d in draws]}
                for t, r, draws in generate_sweep_series(p)
            ],
        },
        "sweep series",
    )
    return [
        (
            float(lv["sigma_t_mm"]),
            float(lv["sigma_r_deg"]),
            [tuple(float(v) for v in d) for d in lv["draws"]],
        )
        for lv in data["levels"]
    ]


def _configs(configs) -> list[str]:
    configs = list(CONFIGS) if configs is None else list(configs)
    for c in configs:
        check_config(c)
    return configs


def _trials(trials: int | None, full: int) -> int:
    if trials is None:
        return full
    if trials < 1:
        raise InputError(f"--trials must be at least 1, got {trials}")
    return min(int(trials), full) if full else int(trials)


def noise_specs(
    configs=None, trials: int | None = None, p: AssemblyParams = ASSEMBLY
) -> list[TrialSpec]:
    """Noise-experiment trials: draw i of the series is trial i (seed i) of every configuration."""
    draws = noise_series(p=p)
    n = _trials(trials, len(draws))
    return [TrialSpec("noise", c, i, i, draws[i]) for c in _configs(configs) for i in range(n)]


def complete_specs(
    configs=None, trials: int | None = None, p: AssemblyParams = ASSEMBLY
) -> list[TrialSpec]:
    """Complete-system trials: scene seed i is trial i of every configuration."""
    n = _trials(trials, 0) if trials is not None else p.complete_trials
    return [TrialSpec("complete", c, i, i, None) for c in _configs(configs) for i in range(n)]


def sweep_specs(
    configs=None, trials: int | None = None, p: AssemblyParams = ASSEMBLY
) -> list[TrialSpec]:
    """Noise-sweep trials (noise scenario): draw i of level k is trial and seed k * ``p.sweep_draws`` + i of
    every configuration, its row tagged with the level's sigma_t (mm); ``trials`` limits the draws per level."""
    configs = _configs(configs)
    levels = sweep_series(p=p)
    n = _trials(trials, p.sweep_draws)
    return [
        TrialSpec(
            "sweep", c, k * p.sweep_draws + i, k * p.sweep_draws + i, draws[i], (("sigma_t_mm", t),)
        )
        for c in configs
        for k, (t, _, draws) in enumerate(levels)
        for i in range(n)
    ]


def run_spec(spec: TrialSpec) -> TrialRecord:
    """The trial function of ``run_trials`` (module level, so workers can unpickle it)."""
    scenario = SCENARIO[spec.experiment]
    return run_trial(
        spec.config,
        spec.seed,
        scenario,
        spec.noise,
        X_bar=scenario_beliefs(scenario),
        sigma_t_mm=dict(spec.extra).get("sigma_t_mm"),
    )


def run_spec_branched(spec: TrialSpec, branch: TrialSpec) -> tuple[TrialRecord, TrialRecord]:
    """``run_spec`` of a pair of ``runner.branch_units`` from one grasp (``run_trial_branched``)."""
    scenario = SCENARIO[spec.experiment]
    return run_trial_branched(
        spec.config,
        branch.config,
        spec.seed,
        scenario,
        spec.noise,
        X_bar=scenario_beliefs(scenario),
        sigma_t_mm=dict(spec.extra).get("sigma_t_mm"),
    )


def results_file(name: str, path: Path | None = None):
    """The ResultsFile of experiment ``name`` (default ``data/results/NAME.csv``), with its own columns."""
    return ResultsFile(
        results_dir() / f"{name}.csv" if path is None else path, EXTRA_COLUMNS.get(name, ())
    )


def run_experiment(
    name: str,
    configs=None,
    trials: int | None = None,
    workers: int = 1,
    scheduler: str | None = None,
    progress: bool = True,
    path: Path | None = None,
):
    """Run (or resume) experiment ``name`` ("noise" | "complete" | "sweep") into ``data/results/NAME.csv``;
    returns the ResultsFile and the trials per second of the trials run now."""
    builders = {"noise": noise_specs, "complete": complete_specs, "sweep": sweep_specs}
    if name not in builders:
        raise InputError(f"unknown experiment {name!r}: choose one of {', '.join(builders)}")
    specs = builders[name](configs, trials)
    if SCENARIO[name] == "noise":
        mean_poses()  # (re)computed here once, not by every worker
    return run_experiment_specs(
        specs, run_spec, results_file(name, path), workers, scheduler, progress, run_spec_branched
    )


def run_experiment_specs(
    specs, trial_fn, results, workers=1, scheduler=None, progress=True, branched_fn=None
):
    """``runner.run_trials`` of ``specs`` with ``trial_fn`` (and ``branched_fn`` for the pairs
    that share a grasp, where this system can fork) into ``results``; returns the ResultsFile, the
    number of trials run now and their rate (trials/s)."""
    t0 = time.perf_counter()
    added = run_trials(
        specs,
        trial_fn,
        results,
        workers=workers,
        scheduler=scheduler,
        progress=progress,
        branched_fn=branched_fn if can_fork() else None,
    )
    rate = len(added) / max(time.perf_counter() - t0, 1e-9)
    return results, len(added), rate


def load_rows(name: str) -> list[dict]:
    """The rows of ``data/results/NAME.csv`` (empty when the experiment has not run)."""
    return results_file(name).rows
