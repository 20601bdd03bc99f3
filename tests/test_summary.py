import csv
import re
import shutil

import pytest

from softgrasp.experiments.summary import BEGIN, END, results_summary, update_readme
from softgrasp.paths import repo_root
from softgrasp.results.stats import wilson

COMMITTED = repo_root() / "data" / "results"
NEEDED = ("noise.csv", "complete.csv", "noise_mean_poses.json")


def results_copy(tmp_path):
    """The committed results files the summary reads, copied to a scratch folder."""
    folder = tmp_path / "results"
    folder.mkdir()
    for name in NEEDED:
        shutil.copy(COMMITTED / name, folder / name)
    return folder


def readme_block(text: str) -> str:
    return text.split(BEGIN + "\n", 1)[1].split(END, 1)[0]


def test_the_readme_shows_the_summary_of_the_committed_results():
    readme = (repo_root() / "README.md").read_text()
    assert readme_block(readme) == results_summary(COMMITTED)


def test_the_summary_holds_both_tables_and_the_repeatability_within_100_columns():
    summary = results_summary(COMMITTED)
    assert max(len(line) for line in summary.splitlines()) <= 100
    rows = {line.split(" | ")[0]: line for line in summary.splitlines() if line.startswith("| ")}
    # Table 1's SI: its assembled rows of the committed noise.csv and their Wilson interval, beside
    # the paper's 30 of 50.
    si = [r for r in csv.DictReader(open(COMMITTED / "noise.csv")) if r["config"] == "SI"]
    rate = wilson(sum(r["outcome"] == "assembly" for r in si), len(si))
    assert len(si) == 50 and f"{rate} · 60%" in rows["| SI"], (str(rate), rows["| SI"])
    assert "0.26 |" in rows["| left block"] and "0.17 |" in rows["| right block"]
    assert "0.14, 0.46, 0.28" in rows["| left block"]
    assert "Table 1: 50 trials per configuration" in summary


def test_the_summary_follows_the_rows(tmp_path):
    folder = results_copy(tmp_path)
    path = folder / "noise.csv"
    lines = path.read_text().splitlines(keepends=True)
    si = [i for i, line in enumerate(lines) if line.startswith("noise,SI,")]
    # Ten fewer SI trials: the count names each configuration's, and SI's rate moves.
    path.write_text("".join(line for i, line in enumerate(lines) if i not in si[:10]))
    summary = results_summary(folder)
    assert summary != results_summary(COMMITTED)
    assert "50 (H)/50 (HI)/50 (S)/40 (SI)" in summary
    # No SI rows at all: an error that names the file.
    path.write_text("".join(line for i, line in enumerate(lines) if i not in si))
    with pytest.raises(ValueError, match=r"noise\.csv: no rows of SI"):
        results_summary(folder)


@pytest.mark.parametrize("name", NEEDED)
def test_a_missing_results_file_is_named(tmp_path, name):
    folder = results_copy(tmp_path)
    (folder / name).unlink()
    with pytest.raises(FileNotFoundError, match=re.escape(str(folder / name))):
        results_summary(folder)


def test_update_readme_replaces_only_the_block_and_is_idempotent(tmp_path):
    readme = tmp_path / "README.md"
    before, after = "# title\n\nintro\n", "\n## next\n\ntail\n"
    readme.write_text(f"{before}{BEGIN}\nstale table\n{END}{after}")
    assert update_readme(readme, "| new | table |\n") is True
    assert readme.read_text() == f"{before}{BEGIN}\n| new | table |\n{END}{after}"
    assert update_readme(readme, "| new | table |") is False
    assert readme.read_text() == f"{before}{BEGIN}\n| new | table |\n{END}{after}"


@pytest.mark.parametrize(
    "text",
    ["no markers\n", f"{BEGIN}\nonly the first\n", f"{END}\nreversed\n{BEGIN}\n"],
)
def test_update_readme_without_its_markers_names_the_file(tmp_path, text):
    readme = tmp_path / "README.md"
    readme.write_text(text)
    with pytest.raises(ValueError, match=re.escape(str(readme))):
        update_readme(readme, "| table |\n")
    assert readme.read_text() == text
