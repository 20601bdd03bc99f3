"""Helpers for the notebooks: the quick-mode switch and where figures go.

Set ``SOFTGRASP_QUICK=1`` (the notebook tests do) to shrink every notebook's work to
seconds; the full run is the default. Set ``SOFTGRASP_RESULTS_DIR=DIR`` to read and write the
experiments' results (CSV rows, noise series, mean poses, studies) in DIR instead of
``data/results/`` (a scratch run that must not touch the checkout's results).
"""

from __future__ import annotations

import os
from pathlib import Path


def quick_mode() -> bool:
    """True when ``SOFTGRASP_QUICK`` is set to a non-empty value other than 0."""
    return os.environ.get("SOFTGRASP_QUICK", "") not in ("", "0")


def pick(full, quick):
    """``quick`` in quick mode, else ``full`` (e.g. ``n = pick(100, 3)``)."""
    return quick if quick_mode() else full


def repo_root() -> Path:
    """The repository checkout this package is installed from (editable install)."""
    return Path(__file__).resolve().parents[1]


def figures_dir() -> Path:
    """``figures/`` of the checkout; in quick mode a scratch folder, so that test runs never
    overwrite the figures of a full run."""
    if quick_mode():
        import tempfile

        path = Path(tempfile.gettempdir()) / "softgrasp-quick-figures"
    else:
        path = repo_root() / "figures"
    path.mkdir(exist_ok=True)
    return path


def data_dir() -> Path:
    """``data/`` of the checkout (calibration, classifiers, results)."""
    path = repo_root() / "data"
    path.mkdir(exist_ok=True)
    return path


def results_dir() -> Path:
    """Where the experiments' results live: ``$SOFTGRASP_RESULTS_DIR`` when set (created if
    missing), else ``data/results/`` of the checkout."""
    env = os.environ.get("SOFTGRASP_RESULTS_DIR", "")
    path = Path(env).expanduser() if env else data_dir() / "results"
    path.mkdir(parents=True, exist_ok=True)
    return path
