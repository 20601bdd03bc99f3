"""``softgrasp reproduce``: rebuild results and figures (the repository's main job)."""

from __future__ import annotations

from pathlib import Path


def scene_figure(out: Path, **_) -> list[Path]:
    """The simulated tabletop as the sensor sees it: ``figures/scene_overview.png``."""
    import matplotlib

    matplotlib.use("Agg")
    from ..plots import frame_overview, save_figure
    from ..sim.scene import TabletopScene

    with TabletopScene(seed=0, n_blocks=2) as scene:
        frame = scene.render(noise="kinect")
    fig = frame_overview(frame, title="Simulated tabletop, Kinect v1-like sensor (seed 0)")
    return [save_figure(fig, "scene_overview", out)]


def repeatability(out: Path, options=None, **_) -> list[Path]:
    """Footnotes 1-2: 100 localizations of the noise scenario's fixed blocks, their mean poses (the
    noise trials' pre-grasp poses) and spreads: ``data/results/noise_mean_poses.json`` (kept when it
    exists, since the noise trials were run from it)."""
    from ..task import mean_poses, mean_poses_path

    mean_poses()
    return [mean_poses_path()]


def delta(out: Path, options=None, **_) -> list[Path]:
    """Beyond the paper: Algorithm 1's rotation step Delta against accuracy and time on seeded scenes
    (``data/results/delta_study.json``, kept while its settings hold: then only the figure is redrawn)
    and ``figures/delta_vs_accuracy.png/.pdf``."""
    import matplotlib

    matplotlib.use("Agg")
    from ..delta_study import delta_study, delta_study_path, delta_table
    from ..plots import delta_figure, save_figure

    study = delta_study()
    print(f"delta: Algorithm 1 against the rotation step Delta ({study['settings']['scenes']} scenes, "
          f"* = default; errors against simulator truth)\n" + delta_table(study))
    return [delta_study_path(), save_figure(delta_figure(study), "delta_vs_accuracy", out, pdf=True)]


def _configs(options) -> list[str] | None:
    text = getattr(options, "configs", None)
    return None if text is None else [c.strip() for c in text.split(",") if c.strip()]


def _run(name: str, options) -> tuple:
    from ..experiments import run_experiment

    results, n, rate = run_experiment(name, _configs(options), getattr(options, "trials", None),
                                      getattr(options, "workers", 1), getattr(options, "scheduler", None))
    print(f"{name}: {n} trials run, {rate:.2f} trials/s; {len(results.rows)} rows in {results.path}")
    return results


def noise(out: Path, options=None, **_) -> list[Path]:
    """Sec. 3.1: the noise trials (``data/results/noise.csv``), Table 1 and Fig. 5."""
    import matplotlib

    matplotlib.use("Agg")
    from ..experiments import results_dir
    from ..plots import fig5, save_figure
    from ..results import table1

    results = _run("noise", options)
    table = results_dir() / "table1.md"
    table.write_text("# Table 1: success rates of the noise experiment (ours [95% Wilson CI] · paper)\n\n"
                     + table1(results.rows))
    return [results.path, table, save_figure(fig5(results.rows), "fig5_noise_outcomes", out, pdf=True)]


def complete(out: Path, options=None, **_) -> list[Path]:
    """Sec. 3.2: the complete-system trials (``data/results/complete.csv``) and Table 2."""
    from ..experiments import results_dir
    from ..results import table2

    results = _run("complete", options)
    table = results_dir() / "table2.md"
    table.write_text("# Table 2: success rates of the complete system (ours [95% Wilson CI] · paper)\n\n"
                     + table2(results.rows))
    return [results.path, table]


def strips(out: Path, options=None, **_) -> list[Path]:
    """Fig. 3b-like strips of sensor images of every stage, one trial of each configuration at the
    paper's Fig. 4 noise: ``figures/fig3b_stage_strips.png/.pdf``."""
    import matplotlib

    matplotlib.use("Agg")
    from ..explore import save_stage_strips

    return save_stage_strips(out, options)


def sweep(out: Path, options=None, **_) -> list[Path]:
    """Beyond the paper: the noise scenario at every noise level of ``params.AssemblyParams.sweep_*``
    (``data/results/sweep.csv``, draws in ``sweep_series.json``) and success against the level,
    ``figures/sweep_success_vs_noise.png/.pdf``."""
    import matplotlib

    matplotlib.use("Agg")
    from ..plots import save_figure, sweep_figure
    from ..results import sweep_table

    results = _run("sweep", options)
    print("sweep: success against the noise level (ours [95% Wilson CI], trials per level)\n"
          + sweep_table(results.rows))
    return [results.path, save_figure(sweep_figure(results.rows), "sweep_success_vs_noise", out, pdf=True)]


#: Experiments by name. Each takes the output folder and the parsed options and returns the files it wrote.
EXPERIMENTS = {"scene": scene_figure, "repeatability": repeatability, "delta": delta, "noise": noise,
               "complete": complete, "strips": strips, "sweep": sweep}
#: What ``--experiment all`` runs, in order. The sweep (100 physics trials per configuration) is
#: left out: it runs as its own command after ``all`` (see the Makefile's ``reproduce`` target).
ALL = ("scene", "repeatability", "delta", "noise", "complete", "strips")


def add_parser(sub) -> None:
    p = sub.add_parser("reproduce", help="rebuild the experiments' results and figures",
                       description="Run the named experiment (or all of them) and write results to data/results "
                                   "(or $SOFTGRASP_RESULTS_DIR) and figures to --out. Trials already in a results "
                                   "file are skipped: a killed run resumes where it stopped.")
    p.add_argument("--experiment", default="all", choices=[*EXPERIMENTS, "all"],
                   help=f"what to rebuild (all = {', '.join(ALL)}; the sweep runs only when named)")
    p.add_argument("--out", type=Path, default=None, help="figure folder (default: the repository's figures/)")
    p.add_argument("--trials", type=int, default=None,
                   help="trials per configuration (default: the paper's, 50 noise / 100 complete); "
                        "for the sweep, draws per noise level (default 20)")
    p.add_argument("--configs", default=None, help="comma-separated configurations (default H,HI,S,SI)")
    p.add_argument("--workers", type=int, default=1, help="local worker processes (default 1)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run the trials on the Dask cluster of this scheduler (e.g. tcp://host:8786)")
    p.set_defaults(func=run)


def run(args) -> int:
    from ..nb import figures_dir

    out = args.out if args.out is not None else figures_dir()
    names = list(ALL) if args.experiment == "all" else [args.experiment]
    for name in names:
        for path in EXPERIMENTS[name](out, options=args):
            print(f"{name}: wrote {path}")
    return 0
