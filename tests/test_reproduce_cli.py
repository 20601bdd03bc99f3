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
