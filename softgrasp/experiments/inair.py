"""Beyond the paper: dual-arm assembly in the air (``trial.inair``), as a study of its own (table 3).

Each configuration (the same hand on both arms, with or without in-hand localization) runs the
in-air trial in two scenarios like the tabletop ones: ``inair_noise`` (the Table 1 pose noise on
both grasps: the noise scene's two blocks at their mean poses X_bar, each perturbed by its own
Eq. 1-2 draw; the hold arm's brick's draw in the spec's noise, the press arm's in its extra
columns) and ``inair_complete`` (Algorithm 1 on one frame of a random scene). ``inair_capture``
is the in-air press's capture region, beside the tabletop capture map (``capture_map``): the noise
scene without noise, both in-hand poses read by an oracle, the seat moved by each offset of the
tabletop map's grid (``CAPTURE_MAP``; the offset in the spec's noise). Rows go to
``data/results/inair.csv`` through the resumable runner; ``inair_table`` is table 3, every stage's
rate with its Wilson interval, beside Table 2.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..configs import CONFIGS
from ..params import ASSEMBLY
from ..paths import results_dir
from ..trial.inair import OFFSET_KEYS, STAGES, run_inair_trial
from .capture_map import CAPTURE_MAP, CaptureMapParams
from .provenance import provenance
from .repeatability import mean_poses
from .runner import ResultsFile, TrialSpec, run_trials

INAIR_FILE = "inair.csv"
#: Where the study's trials start: its rows' provenance covers this module's import closure (the
#: in-air trial and the tabletop stages it is built from), not the tabletop experiments'.
ENTRIES = ("softgrasp.experiments.inair",)
SCENARIOS = ("inair_noise", "inair_complete")
CAPTURE = "inair_capture"
TRIALS = 100
#: The study's own columns: the press brick's noise draw (the spec's), then what each trial
#: measured (its record's): the stages reached after the grasps, the hold arm's in-hand error and
#: the relative pose errors before the press.
EXTRA = ("press_noise_x_mm", "press_noise_y_mm", "press_noise_theta_deg")
MEASURED = (
    tuple(f"reached_{s}" for s in STAGES[1:])
    + ("hold_inhand_after_mm", "hold_inhand_after_deg")
    + tuple(f"relative_{k}" for k in OFFSET_KEYS)
    + tuple(f"belief_{k}" for k in OFFSET_KEYS)
)
#: The noise series of the in-air noise scenario: its own generator, two draws per trial.
NOISE_STREAM = 31


def noise_pairs(n: int, p=ASSEMBLY) -> list[tuple[tuple[float, float, float], ...]]:
    """``n`` pairs of Eq. 1-2 draws (x mm, y mm, theta deg) at the paper's sigma_t, sigma_r: the
    hold brick's and the press brick's, seeded by ``p.noise_seed`` and ``NOISE_STREAM``."""
    rng = np.random.default_rng([NOISE_STREAM, p.noise_seed])
    sigma = np.array([p.noise_sigma_t_mm, p.noise_sigma_t_mm, p.noise_sigma_r_deg])
    draws = np.round(rng.normal(0.0, 1.0, size=(n, 2, 3)) * sigma, 4)
    return [tuple(tuple(float(v) for v in d) for d in pair) for pair in draws]


def inair_specs(trials: int = TRIALS, configs=None, scenarios=SCENARIOS) -> list[TrialSpec]:
    """The study's trials: every configuration in each scenario, ``trials`` each (seeds 0..)."""
    configs = tuple(CONFIGS) if configs is None else tuple(configs)
    specs = []
    pairs = noise_pairs(trials)
    for scenario in scenarios:
        for config in configs:
            for i in range(trials):
                hold, press = pairs[i] if scenario == "inair_noise" else ((0.0,) * 3,) * 2
                extra = tuple(zip(EXTRA, press))
                noise = hold if scenario == "inair_noise" else None
                specs.append(TrialSpec(scenario, config, i, i, noise, extra))
    return specs


def capture_specs(p: CaptureMapParams = CAPTURE_MAP) -> list[TrialSpec]:
    """The capture region's trials: the tabletop map's hands and offsets, one trial each (seed 0,
    the offset in the spec's noise, the press brick's noise columns zero)."""
    extra = tuple(zip(EXTRA, (0.0,) * 3))
    return [
        TrialSpec(CAPTURE, c, i, 0, off, extra)
        for c in p.configs
        for i, off in enumerate(p.offsets())
    ]


def inair_spec_trial(spec: TrialSpec):
    """The in-air trial of a spec (its record, which ``runner`` writes as a row)."""
    if spec.experiment == CAPTURE:
        zero = (0.0, 0.0, 0.0)
        return run_inair_trial(
            spec.config, spec.seed, "noise", [zero, zero], mean_poses(), seat_offset=spec.noise
        )
    if spec.experiment == "inair_noise":
        press = tuple(v for _, v in spec.extra)
        return run_inair_trial(
            spec.config, spec.seed, "noise", noise=[spec.noise, press], X_bar=mean_poses()
        )
    return run_inair_trial(spec.config, spec.seed, "complete")


def results_file(path: Path | None = None) -> ResultsFile:
    path = results_dir() / INAIR_FILE if path is None else path
    return ResultsFile(path, extra=EXTRA, current=provenance(ENTRIES), measured=MEASURED)


def run_inair(
    trials: int = TRIALS,
    configs=None,
    workers: int = 1,
    path=None,
    scheduler=None,
    capture: bool = True,
):
    """Run (or resume) the study into ``data/results/inair.csv`` (with ``capture`` the capture
    region's trials after table 3's); returns its ``ResultsFile``."""
    results = results_file(path)
    run_trials(
        inair_specs(trials, configs) + (capture_specs() if capture else []),
        inair_spec_trial,
        results,
        workers=workers,
        scheduler=scheduler,
    )
    return results
