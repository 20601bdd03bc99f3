"""``softgrasp reproduce``: rebuild results and figures (the repository's main job).

The experiments themselves live in ``softgrasp.experiments.reproduce``; this verb parses and
checks the options and calls them. Its machinery is imported when it runs, so ``softgrasp --help``
stays quick.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import matplotlib

from ..experiments import ALL, NAMES, STUDIES


def available_cores() -> int:
    """The cores this process may run on (its CPU affinity), at least 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # no affinity on this system (macOS, Windows)
        return max(1, os.cpu_count() or 1)


def positive_int(text: str) -> int:
    """An argparse type: an integer of at least 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def add_workers(p, what: str) -> None:
    """Add ``--workers`` (``what`` it counts) to parser ``p``, default ``available_cores()``."""
    p.add_argument(
        "--workers",
        type=positive_int,
        default=available_cores(),
        help=f"{what} (default: the cores this process may use, here {available_cores()})",
    )


def config_list(text: str) -> str:
    """An argparse type: comma-separated configurations, each one of H, HI, S, SI."""
    from ..configs import CONFIGS

    names = [c.strip() for c in text.split(",") if c.strip()]
    unknown = [c for c in names if c not in CONFIGS]
    if not names or unknown:
        raise argparse.ArgumentTypeError(
            f"{(unknown or [text])[0]!r} is not a configuration: give some of {','.join(CONFIGS)}"
        )
    return ",".join(names)


def add_parser(sub) -> None:
    p = sub.add_parser(
        "reproduce",
        help="rebuild the experiments' results and figures",
        description="Run the named experiment (or a group of them) and write its results and "
        "figures. Finished trials whose rows were written by this code (the provenance stored in "
        "each row) are kept, so a killed run resumes where it stopped; rows of other code rerun.",
    )
    p.add_argument(
        "--experiment",
        default="all",
        choices=[*NAMES, "all", "studies"],
        help=f"what to rebuild (all = the paper's: {', '.join(ALL)}; "
        f"studies = beyond it: {', '.join(STUDIES)})",
    )
    p.add_argument(
        "--out",
        type=Path,
        default=None,
        metavar="DIR",
        help="write results to DIR/results and figures to DIR/figures (default: the checkout's "
        "data/results, or $SOFTGRASP_RESULTS_DIR, and figures/)",
    )
    p.add_argument(
        "--trials",
        type=positive_int,
        default=None,
        help="trials per configuration (default: the paper's, 50 noise / 100 complete); "
        "for the sweep, draws per noise level (default 20)",
    )
    p.add_argument(
        "--configs",
        type=config_list,
        default=None,
        metavar="C,..",
        help="comma-separated configurations of H, HI, S, SI (default all four)",
    )
    add_workers(p, "local worker processes, or Dask workers with --scheduler local")
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run the trials on the Dask cluster of this scheduler (e.g. tcp://host:8786), or on "
        "a local Dask cluster of --workers processes with 'local'",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    matplotlib.use("Agg")  # files only, before any figure module loads pyplot
    if args.out is not None:  # before anything reads the results folder, workers included
        os.environ["SOFTGRASP_RESULTS_DIR"] = str((args.out / "results").resolve())
    from ..experiments.reproduce import reproduce
    from ..paths import figures_dir

    out = args.out / "figures" if args.out is not None else figures_dir()
    groups = {"all": list(ALL), "studies": list(STUDIES)}
    reproduce(groups.get(args.experiment, [args.experiment]), out, options=args)
    return 0
