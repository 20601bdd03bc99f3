"""``softgrasp reproduce``'s options: checked before anything runs, results and figures sent to
``--out``, files told apart as written or kept, user errors one line and bugs a traceback."""

import json
import shutil

import pytest

from softgrasp.cli import main
from softgrasp.cli.reproduce import available_cores
from softgrasp.experiments.provenance import provenance
from softgrasp.paths import data_dir


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--workers", "0"], "must be at least 1, got 0"),
        (["--trials", "0"], "must be at least 1, got 0"),
        (["--trials", "two"], "not a whole number: 'two'"),
        (["--configs", "H,,HX"], "'HX' is not a configuration"),
        (["--configs", ","], "is not a configuration"),
    ],
)
def test_counts_and_configurations_are_checked_before_anything_runs(
    capsys, tmp_path, argv, message
):
    with pytest.raises(SystemExit) as exit_:
        main(["reproduce", "--experiment", "noise", "--out", str(tmp_path), *argv])
    assert exit_.value.code == 2 and message in capsys.readouterr().err
    assert not (tmp_path / "results").exists()


def test_workers_default_to_the_cores_this_process_may_use():
    from softgrasp.cli import build_parser

    args = build_parser().parse_args(["reproduce"])
    assert args.workers == available_cores() >= 1


def test_out_receives_results_and_figures_and_kept_files_are_told_from_written(
    capsys, tmp_path, monkeypatch
):
    monkeypatch.delenv("SOFTGRASP_RESULTS_DIR", raising=False)
    results = tmp_path / "results"
    results.mkdir()
    stored = json.loads((data_dir() / "results" / "noise_mean_poses.json").read_text())
    (results / "noise_mean_poses.json").write_text(
        json.dumps({**stored, "provenance": provenance()})
    )
    before = (results / "noise_mean_poses.json").read_bytes()
    for name in ("noise.csv", "complete.csv"):
        shutil.copy(data_dir() / "results" / name, results / name)
    readme = (data_dir().parent / "README.md").read_bytes()

    main(["reproduce", "--experiment", "repeatability", "--out", str(tmp_path)])
    main(["reproduce", "--experiment", "scene", "--out", str(tmp_path)])
    main(["reproduce", "--experiment", "summary", "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert f"repeatability: kept {results / 'noise_mean_poses.json'}" in out
    assert (results / "noise_mean_poses.json").read_bytes() == before
    assert f"scene: wrote {tmp_path / 'figures' / 'scene_overview.png'}" in out
    assert (tmp_path / "figures" / "scene_overview.png").stat().st_size > 0
    assert f"summary: wrote {results / 'summary.md'}" in out
    assert "| config |" in (results / "summary.md").read_text()
    # a run on other results leaves the checkout's README as it is
    assert (data_dir().parent / "README.md").read_bytes() == readme


def test_a_bug_shows_its_traceback_and_is_not_turned_into_a_user_error(monkeypatch, tmp_path):
    import softgrasp.experiments.reproduce as rep

    def broken(out, options=None):
        raise ValueError("an internal mistake")

    monkeypatch.setitem(rep.EXPERIMENTS, "scene", broken)
    with pytest.raises(ValueError, match="an internal mistake"):
        main(["reproduce", "--experiment", "scene", "--out", str(tmp_path)])


def _notebook(model_id: str, text: str) -> dict:
    view = {"application/vnd.jupyter.widget-view+json": {"model_id": model_id}}
    state = {model_id: {"state": {"value": 3, "children": [f"IPY_MODEL_{model_id}"]}}}
    return {
        "cells": [
            {
                "cell_type": "code",
                "source": "run()",
                "metadata": {"execution": {"iopub.execute_input": text[:4]}},
                "outputs": [
                    {"output_type": "stream", "name": "stdout", "text": text},
                    {"output_type": "display_data", "data": view},
                ],
            }
        ],
        "metadata": {"widgets": {"application/vnd.jupyter.widget-state+json": {"state": state}}},
    }


def test_notebooks_compare_equal_across_runs_of_the_same_code_and_not_across_results():
    from softgrasp.cli.notebooks import comparable

    run = "grasped 7/20 in 0.49 s; timings [ms]: {'icp': 46.8}; CPU s per simulated s: free 0.03\n"
    again = (
        "grasped 7/20 in 0.61 s; timings [ms]: {'icp': 53.2}; CPU s per simulated s: free 0.04\n"
    )
    other = (
        "grasped 8/20 in 0.49 s; timings [ms]: {'icp': 46.8}; CPU s per simulated s: free 0.03\n"
    )
    a = comparable(_notebook("a" * 32, run))
    assert a == comparable(_notebook("b" * 32, again))
    assert a != comparable(_notebook("a" * 32, other))
