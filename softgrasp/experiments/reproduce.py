"""The repository's main job: every experiment by name, each writing its results and figures.

Each experiment takes the figure folder and the parsed options (``softgrasp reproduce``'s:
``configs``, ``trials``, ``workers``, ``scheduler``; any may be missing) and returns the files it
wrote. Results go to ``paths.results_dir()``; finished trials are kept, so a rerun resumes.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import InputError
from ..paths import repo_root, results_dir, save_figure
from ..sim.scene import TabletopScene
from ..trial.inair import STAGES
from ..viz.budget import budget_figure
from ..viz.frames import frame_overview
from ..viz.inair import plot_relative_errors, plot_stage_rates
from ..viz.results import (
    capture_map_figure,
    delta_figure,
    fig5,
    sensitivity_figure,
    sweep_figure,
)
from .assembly import load_rows, run_experiment
from .capture_map import capture_summary, run_capture_map
from .delta_study import delta_study, delta_study_path, delta_table
from .error_budget import budget_table, capture_tolerance, load_budget, run_error_budget
from .inair import CAPTURE, run_inair
from .inair import TRIALS as INAIR_TRIALS
from .inair_results import (
    capture_comparison,
    doubling,
    doubling_table,
    inair_table,
    scenario_rows,
)
from .plane_residuals import sensor_study
from .repeatability import mean_poses, mean_poses_path
from .sensitivity import (
    ARM_TRIALS,
    TRIALS,
    run_sensitivity,
    sensitivity_runs,
    sensitivity_table,
)
from .strips import save_stage_strips
from .summary import results_summary, update_readme
from .tables import carry_drift_table, sweep_table, table1, table2


def scene_figure(out: Path, **_) -> list[Path]:
    """The simulated tabletop as the sensor sees it: ``figures/scene_overview.png``."""
    with TabletopScene(seed=0, n_blocks=2) as scene:
        frame = scene.render(noise="kinect")
    fig = frame_overview(frame, title="Simulated tabletop, Kinect v1-like sensor (seed 0)")
    return [save_figure(fig, "scene_overview", out)]


def repeatability(out: Path, options=None, **_) -> list[Path]:
    """Footnotes 1-2: 100 localizations of the noise scenario's fixed blocks, their mean poses (the
    noise trials' pre-grasp poses) and spreads: ``data/results/noise_mean_poses.json`` (kept when it
    exists, since the noise trials were run from it)."""
    mean_poses()
    return [mean_poses_path()]


def delta(out: Path, options=None, **_) -> list[Path]:
    """Beyond the paper: Algorithm 1's rotation step Delta against accuracy and time on seeded scenes
    (``data/results/delta_study.json``, kept while its settings hold: then only the figure is redrawn)
    and ``figures/delta_vs_accuracy.png/.pdf``."""
    study = delta_study()
    print(
        f"delta: Algorithm 1 against the rotation step Delta ({study['settings']['scenes']} scenes, "
        f"* = default; errors against simulator truth)\n" + delta_table(study)
    )
    return [
        delta_study_path(),
        save_figure(delta_figure(study), "delta_vs_accuracy", out, pdf=True),
    ]


def _configs(options) -> list[str] | None:
    text = getattr(options, "configs", None)
    return None if text is None else [c.strip() for c in text.split(",") if c.strip()]


def _report(name: str, results, n: int, rate: float) -> None:
    """Print how many trials ran now and how many finished ones of this code were kept."""
    kept = len(results.done()) - n
    speed = f" ({rate:.2f} trials/s)" if n else ""
    print(
        f"{name}: ran {n} trials{speed}, kept {kept} finished by this code; "
        f"{len(results.rows)} rows in {results.path}"
    )


def _run(name: str, options):
    results, n, rate = run_experiment(
        name,
        _configs(options),
        getattr(options, "trials", None),
        getattr(options, "workers", 1),
        getattr(options, "scheduler", None),
    )
    _report(name, results, n, rate)
    return results


def _tables(name: str, rows, file: str, title: str, table) -> Path:
    """Write the experiment's paper table (``table(rows)``) to ``data/results/<file>`` and print
    the carry drift and the contact yield of its rows; the table's path."""
    path = results_dir() / file
    path.write_text(f"# {title} (ours [95% Wilson CI] · paper)\n\n" + table(rows))
    print(
        f"{name}: carry drift of the held brick, last look to first contact\n"
        + carry_drift_table(rows, name)
        + f"{name}: contact yield, first contact to the guard's stop\n"
        + carry_drift_table(rows, name, "contact_yield")
    )
    return path


def noise(out: Path, options=None, **_) -> list[Path]:
    """Sec. 3.1: the noise trials (``data/results/noise.csv``), Table 1 and Fig. 5."""
    results = _run("noise", options)
    table = _tables(
        "noise", results.rows, "table1.md", "Table 1: success rates of the noise experiment", table1
    )
    fig = save_figure(fig5(results.rows), "fig5_noise_outcomes", out, pdf=True)
    return [results.path, table, fig]


def complete(out: Path, options=None, **_) -> list[Path]:
    """Sec. 3.2: the complete-system trials (``data/results/complete.csv``) and Table 2."""
    results = _run("complete", options)
    title = "Table 2: success rates of the complete system"
    return [results.path, _tables("complete", results.rows, "table2.md", title, table2)]


def strips(out: Path, options=None, **_) -> list[Path]:
    """Fig. 3b-like strips of sensor images of every stage, one trial of each configuration at the
    paper's Fig. 4 noise: ``figures/fig3b_stage_strips.png/.pdf``."""
    return save_stage_strips(out, options)


def capture(out: Path, options=None, **_) -> list[Path]:
    """Beyond the paper: each hand's insertion capture map, its in-hand pose known exactly
    (``data/results/capture.csv``) and ``figures/capture_map.png/.pdf``."""
    results = run_capture_map(workers=getattr(options, "workers", 1))
    for config, s in capture_summary(results.rows).items():
        print(f"capture {config}: {s}")
    fig = capture_map_figure(results.rows)
    return [results.path, save_figure(fig, "capture_map", out, pdf=True)]


def sweep(out: Path, options=None, **_) -> list[Path]:
    """Beyond the paper: the noise scenario at every noise level of ``params.AssemblyParams.sweep_*``
    (``data/results/sweep.csv``, draws in ``sweep_series.json``) and success against the level,
    ``figures/sweep_success_vs_noise.png/.pdf``."""
    results = _run("sweep", options)
    print(
        "sweep: success against the noise level (ours [95% Wilson CI], trials per level)\n"
        + sweep_table(results.rows)
    )
    return [
        results.path,
        save_figure(sweep_figure(results.rows), "sweep_success_vs_noise", out, pdf=True),
    ]


def sensitivity(out: Path, options=None, **_) -> list[Path]:
    """Beyond the paper: S and SI with each of the soft hand's three least-known parameters at half
    and double (``data/results/sensitivity.csv``), against the default hand's rows of the noise and
    complete experiments on the same trials (run those first): ``data/results/sensitivity.md`` and
    ``figures/sensitivity.png/.pdf``."""
    results, n, rate = run_sensitivity(
        workers=getattr(options, "workers", 1), scheduler=getattr(options, "scheduler", None)
    )
    _report("sensitivity", results, n, rate)
    baseline = {name: load_rows(name) for name in ("noise", "complete")}
    text = sensitivity_table(results.rows, baseline)
    print("sensitivity: success of S and SI with one soft-hand parameter changed\n" + text)
    table = results_dir() / "sensitivity.md"
    table.write_text(
        "# Soft hand: sensitivity to its least-known parameters (ours [95% Wilson CI])\n\n" + text
    )
    runs = sensitivity_runs(results.rows, baseline)
    fig = save_figure(sensitivity_figure(runs, TRIALS), "sensitivity", out, pdf=True)
    arm_text = sensitivity_table(results.rows, baseline, ARM_TRIALS, "arm")
    print("sensitivity: success of every configuration with one arm parameter changed\n" + arm_text)
    arm_table = results_dir() / "sensitivity_arm.md"
    arm_table.write_text(
        "# Arm: sensitivity to its least-known error parameters, at the ends of their ranges "
        "(ours [95% Wilson CI])\n\n" + arm_text
    )
    arm_runs = sensitivity_runs(results.rows, baseline, ARM_TRIALS, "arm")
    arm_title = "Arm: sensitivity to its least-known error parameters"
    arm_fig = save_figure(
        sensitivity_figure(arm_runs, ARM_TRIALS, arm_title), "sensitivity_arm", out, pdf=True
    )
    return [results.path, table, fig, arm_table, arm_fig]


def budget(out: Path, options=None, **_) -> list[Path]:
    """Beyond the paper: the complete system's error budget, the placement error at the
    insertion's first touch by source, each switched off alone (``data/results/error_budget.json``)
    beside the capture maps' tolerance, and ``figures/error_budget.png/.pdf``."""
    trials = getattr(options, "trials", None)
    data = run_error_budget(
        **({} if trials is None else {"trials": trials}), workers=getattr(options, "workers", 1)
    )
    capture = capture_tolerance()
    print("budget: placement error at the first touch, each source's share (mm)\n")
    print(budget_table(data["summary"], capture))
    fig = save_figure(budget_figure(data["summary"], capture), "error_budget", out, pdf=True)
    return [results_dir() / "error_budget.json", fig]


def inair(out: Path, options=None, **_) -> list[Path]:
    """Beyond the paper: dual-arm assembly in the air (``data/results/inair.csv``), table 3 every
    stage's rate, the relative error against the tabletop's and the capture region beside the
    tabletop map (``data/results/table3.md``), and ``figures/inair_stage_rates``,
    ``inair_relative_error`` and ``inair_capture_region`` (.png/.pdf)."""
    results = run_inair(
        trials=getattr(options, "trials", None) or INAIR_TRIALS,
        configs=_configs(options),
        workers=getattr(options, "workers", 1),
        scheduler=getattr(options, "scheduler", None),
    )
    rows = results.rows
    text = inair_table(rows)
    print("inair: the stages each configuration reached, in the air\n" + text)
    relative = doubling(rows, load_budget())
    capture_rows = scenario_rows(rows, CAPTURE)
    table = results_dir() / "table3.md"
    table.write_text(
        "# Table 3: dual-arm assembly in the air, stages reached (ours [95% Wilson CI])\n\n"
        + text
        + "\n\n## The relative error before the press, against the tabletop's placement error\n\n"
        + "Complete scenario; in air: |(x, y)| of the upper brick's truth against its intended place"
        + " with the press hand at its approach; tabletop: the error budget's truth at the first"
        + " touch, every source on (`error_budget.json`).\n\n"
        + doubling_table(relative)
        + "\n## The capture region of the press, in air and on the table (in-hand pose known)\n\n"
        + capture_comparison(capture_summary(capture_rows), capture_tolerance())
    )
    figures = [
        save_figure(plot_stage_rates(rows, STAGES), "inair_stage_rates", out, pdf=True),
        save_figure(plot_relative_errors(rows, relative), "inair_relative_error", out, pdf=True),
    ]
    if capture_rows:
        title = "In-air press capture region: both in-hand poses known exactly"
        fig = capture_map_figure(capture_rows, title=title)
        figures.append(save_figure(fig, "inair_capture_region", out, pdf=True))
    return [results.path, table, *figures]


def real(out: Path, options=None, **_) -> list[Path]:
    """Algorithm 1 on the real calibration set (``data/real/``): ``data/results/real_set.json`` and
    ``figures/real_set_precision_recall.png`` (see ``experiments.real_set``)."""
    from .real_set import run, table

    result, files = run(out)
    print("real: leave-one-dataset-out\n" + table(result["leave_one_dataset_out"]))
    return files


def summary(out: Path, options=None, **_) -> list[Path]:
    """The results at a glance (Tables 1-2 and footnote 2 beside the paper's) from the results
    folder: ``summary.md`` there, and the README's block between its results markers when the
    folder is the checkout's own ``data/results/`` (a scratch run leaves the README alone)."""
    text = results_summary(results_dir())
    path = results_dir() / "summary.md"
    path.write_text(text)
    written = [path]
    if results_dir().resolve() == (repo_root() / "data" / "results").resolve():
        readme = repo_root() / "README.md"
        update_readme(readme, text)
        written.append(readme)
    return written


#: Experiments by name. Each takes the output folder and the parsed options and returns the files it wrote.
EXPERIMENTS = {
    "scene": scene_figure,
    "repeatability": repeatability,
    "sensor": sensor_study,
    "delta": delta,
    "noise": noise,
    "complete": complete,
    "strips": strips,
    "real": real,
    "summary": summary,
    "capture": capture,
    "inair": inair,
    "sweep": sweep,
    "sensitivity": sensitivity,
    "budget": budget,
}


def reproduce(names, out: Path, options=None) -> list[Path]:
    """Run the experiments ``names`` (keys of ``EXPERIMENTS``; ``experiments.ALL`` is the main job's
    list, ``experiments.STUDIES`` the studies') in order; the files they wrote (each printed as
    "wrote", or as "kept" when the experiment reused it as it was)."""
    unknown = [n for n in names if n not in EXPERIMENTS]
    if unknown:
        raise InputError(f"unknown experiment {unknown[0]!r}: choose from {', '.join(EXPERIMENTS)}")
    written = []
    for name in names:
        before = _stats(results_dir(), out)
        for path in EXPERIMENTS[name](out, options=options):
            fresh = before.get(Path(path).resolve()) != _stat(Path(path))
            print(f"{name}: {'wrote' if fresh else 'kept'} {path}")
            if fresh:
                written.append(path)
    return written


def _stat(path: Path) -> tuple[int, int, int]:
    s = path.stat()
    return (s.st_ino, s.st_size, s.st_mtime_ns)


def _stats(*folders: Path) -> dict[Path, tuple[int, int, int]]:
    """(inode, size, mtime) of every file in ``folders`` (not below them): a file an experiment
    reuses as it was keeps all three (files are replaced by renaming, so a rewrite changes the inode)."""
    return {
        p.resolve(): _stat(p)
        for f in folders
        if Path(f).is_dir()
        for p in Path(f).iterdir()
        if p.is_file()
    }
