import csv
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
import runner_fixtures as fx

from softgrasp.experiments.provenance import provenance
from softgrasp.experiments.runner import (
    COLUMNS,
    LOCAL_CLUSTER,
    ResultsError,
    ResultsFile,
    TrialSpec,
    run_trials,
)

HERE = Path(__file__).parent


def specs(n=8, configs=("H", "SI")):
    rng = np.random.default_rng(0)
    noise = [
        tuple(float(v) for v in (rng.normal(0, 20), rng.normal(0, 20), rng.normal(0, 20)))
        for _ in range(n)
    ]
    return [TrialSpec("noise", c, i, 1000 + i, noise[i]) for c in configs for i in range(n)]


def stable(rows):
    """Rows without their timing, NaN made comparable."""
    return [
        {
            k: ("nan" if isinstance(v, float) and np.isnan(v) else v)
            for k, v in r.items()
            if k != "time_ms"
        }
        for r in rows
    ]


def test_rows_are_written_sorted_and_a_rerun_skips_them(tmp_path):
    path = tmp_path / "noise.csv"
    added = run_trials(specs(), fx.seeded_trial, ResultsFile(path), progress=False)
    assert len(added) == 16
    again = run_trials(specs(), fx.seeded_trial, ResultsFile(path), progress=False)
    assert again == []
    rows = ResultsFile(path).rows
    assert [(r["config"], r["trial"]) for r in rows] == sorted(
        (r["config"], r["trial"]) for r in rows
    )
    assert all(r["version"] == provenance() for r in rows)
    assert np.isnan(rows[0]["inhand_after_mm"])  # H has no in-hand localization
    header = path.read_text().splitlines()[0].split(",")
    assert tuple(header) == COLUMNS


@pytest.mark.slow
def test_serial_parallel_and_dask_write_identical_rows(tmp_path, monkeypatch):
    from distributed import LocalCluster

    serial = run_trials(specs(), fx.seeded_trial, ResultsFile(tmp_path / "a.csv"), progress=False)
    run_trials(specs(), fx.seeded_trial, ResultsFile(tmp_path / "b.csv"), workers=2, progress=False)
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(HERE), os.environ.get("PYTHONPATH", "")]))
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        run_trials(
            specs(),
            fx.seeded_trial,
            ResultsFile(tmp_path / "c.csv"),
            scheduler=cluster.scheduler_address,
            progress=False,
        )
    run_trials(
        specs(),
        fx.seeded_trial,
        ResultsFile(tmp_path / "d.csv"),
        workers=2,
        scheduler=LOCAL_CLUSTER,
        progress=False,
    )
    a = stable(ResultsFile(tmp_path / "a.csv").rows)
    assert a == stable(sorted(serial, key=lambda r: (r["config"], r["trial"])))
    assert a == stable(ResultsFile(tmp_path / "b.csv").rows)
    assert a == stable(ResultsFile(tmp_path / "c.csv").rows)
    assert a == stable(ResultsFile(tmp_path / "d.csv").rows)
    # byte for byte but for the one column that varies between runs
    dropped = [
        [",".join(v for k, v in zip(COLUMNS, line.split(",")) if k != "time_ms")]
        for line in (tmp_path / "a.csv").read_text().splitlines()
    ]
    for other in ("b.csv", "c.csv", "d.csv"):
        lines = (tmp_path / other).read_text().splitlines()
        assert [
            [",".join(v for k, v in zip(COLUMNS, line.split(",")) if k != "time_ms")]
            for line in lines
        ] == dropped


def test_a_killed_run_resumes_without_loss_or_duplicates(tmp_path):
    path = tmp_path / "noise.csv"
    script = textwrap.dedent(f"""
        import runner_fixtures as fx
        from test_runner import specs
        from softgrasp.experiments.runner import ResultsFile, run_trials
        run_trials(specs(40), fx.slow_trial, ResultsFile({str(path)!r}), progress=False)
    """)
    env = dict(
        os.environ, PYTHONPATH=os.pathsep.join([str(HERE), os.environ.get("PYTHONPATH", "")])
    )
    proc = subprocess.Popen([sys.executable, "-c", script], env=env)
    deadline = time.time() + 60
    while time.time() < deadline and (not path.exists() or len(path.read_text().splitlines()) < 6):
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    partial = ResultsFile(path).rows  # parses: no half-written row
    assert 5 <= len(partial) < 80
    run_trials(specs(40), fx.seeded_trial, ResultsFile(path), progress=False)
    rows = ResultsFile(path).rows
    assert len(rows) == 80
    assert len({(r["config"], r["trial"]) for r in rows}) == 80
    kept = {(r["config"], r["trial"]): r for r in rows}
    assert all(stable([kept[(r["config"], r["trial"])]]) == stable([r]) for r in partial)


def test_a_failing_trial_keeps_the_rows_before_it(tmp_path):
    path = tmp_path / "x.csv"
    with pytest.raises(RuntimeError, match="trial 3 broke"):
        run_trials(specs(6, ("H",)), fx.failing_trial, ResultsFile(path), progress=False)
    assert [r["trial"] for r in ResultsFile(path).rows] == [0, 1, 2]


def write_rows(path, rows):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        for r in rows:
            w.writerow(r)


def test_foreign_and_malformed_files_are_refused_untouched(tmp_path):
    good = tmp_path / "good.csv"
    run_trials(specs(2, ("H",)), fx.seeded_trial, ResultsFile(good), progress=False)
    lines = good.read_text().splitlines()

    short = tmp_path / "short.csv"
    short.write_text(lines[0] + "\nnoise,H,0\n")
    with pytest.raises(ResultsError, match="malformed row"):
        ResultsFile(short)

    other = tmp_path / "other.csv"
    write_rows(other, [["a", "b"], ["1", "2"]])
    with pytest.raises(ResultsError, match="columns"):
        ResultsFile(other)

    bad_number = tmp_path / "bad.csv"
    bad_number.write_text("\n".join([lines[0], lines[1].replace(",1000,", ",x,")]) + "\n")
    with pytest.raises(ResultsError, match="'seed' holds 'x'"):
        ResultsFile(bad_number)


@pytest.mark.slow
def test_unreachable_scheduler_is_a_clear_error_and_touches_nothing(tmp_path):
    path = tmp_path / "r.csv"
    run_trials(specs(2, ("H",)), fx.seeded_trial, ResultsFile(path), progress=False)
    before = path.read_bytes()
    with pytest.raises(ResultsError, match="does not answer"):
        run_trials(
            specs(4, ("H",)),
            fx.seeded_trial,
            ResultsFile(path),
            scheduler="tcp://127.0.0.1:9",
            progress=False,
        )
    assert path.read_bytes() == before
    with pytest.raises(ResultsError, match="workers"):
        run_trials(specs(1), fx.seeded_trial, ResultsFile(path), workers=0)


def test_extra_columns_stand_after_the_seed_and_must_match_the_file(tmp_path):
    path = tmp_path / "sweep.csv"
    level = [
        TrialSpec(s.experiment, s.config, s.trial, s.seed, s.noise, (("sigma_t_mm", 10.0),))
        for s in specs(3)
    ]
    run_trials(level, fx.seeded_trial, ResultsFile(path, extra=("sigma_t_mm",)), progress=False)
    header = path.read_text().splitlines()[0].split(",")
    assert header[:5] == ["experiment", "config", "trial", "seed", "sigma_t_mm"]
    assert [r["sigma_t_mm"] for r in ResultsFile(path, extra=("sigma_t_mm",)).rows] == [10.0] * 6
    with pytest.raises(ResultsError, match="columns"):
        ResultsFile(path)  # read without its extra column
    with pytest.raises(ResultsError, match="carries the columns"):
        run_trials(
            specs(3), fx.seeded_trial, ResultsFile(path, extra=("sigma_t_mm",)), progress=False
        )
    with pytest.raises(ResultsError, match="repeat a column"):
        ResultsFile(tmp_path / "x.csv", extra=("seed",))


def test_a_row_run_with_other_settings_is_refused_untouched(tmp_path):
    path = tmp_path / "noise.csv"
    run_trials(specs(3), fx.seeded_trial, ResultsFile(path), progress=False)
    before = path.read_bytes()
    moved = [TrialSpec(s.experiment, s.config, s.trial, s.seed, (1.0, 2.0, 3.0)) for s in specs(4)]
    with pytest.raises(
        ResultsError, match=r"trial \('noise', 'H', 0\) was run with other settings \(noise_x_mm"
    ):
        run_trials(moved, fx.seeded_trial, ResultsFile(path), progress=False)
    reseeded = [TrialSpec(s.experiment, s.config, s.trial, s.seed + 1, s.noise) for s in specs(4)]
    with pytest.raises(ResultsError, match="seed 1000 \\(now 1001\\)"):
        run_trials(reseeded, fx.seeded_trial, ResultsFile(path), progress=False)
    assert path.read_bytes() == before


def test_pairs_that_share_a_grasp_run_as_one_unit_and_write_the_same_rows(tmp_path):
    from softgrasp.experiments.runner import branch_units

    units = branch_units(specs(3, ("H", "HI", "S", "SI")) + [TrialSpec("noise", "SI", 7, 1)])
    pairs = [tuple(s.config for s in u) for u in units if len(u) == 2]
    assert pairs == [("HI", "H")] * 3 + [("SI", "S")] * 3  # each with in-hand localization first
    assert [u[0].trial for u in units if len(u) == 1] == [7]  # no partner: alone
    assert all(u[0].trial == u[1].trial for u in units if len(u) == 2)
    alone = run_trials(
        specs(4, ("H", "HI")), fx.seeded_trial, ResultsFile(tmp_path / "a.csv"), progress=False
    )
    for workers in (1, 2):
        paired = run_trials(
            specs(4, ("H", "HI")),
            fx.seeded_trial,
            ResultsFile(tmp_path / f"b{workers}.csv"),
            workers=workers,
            progress=False,
            branched_fn=fx.seeded_branched,
        )
        assert stable(sorted(paired, key=lambda r: (r["config"], r["trial"]))) == stable(
            sorted(alone, key=lambda r: (r["config"], r["trial"]))
        )
    half = ResultsFile(tmp_path / "c.csv")
    run_trials(specs(4, ("H",)), fx.seeded_trial, half, progress=False)  # H done, HI not
    rest = run_trials(
        specs(4, ("H", "HI")), fx.seeded_trial, half, progress=False, branched_fn=fx.seeded_branched
    )
    assert sorted(r["config"] for r in rest) == ["HI"] * 4  # a partner already stored runs alone


def test_rows_of_other_code_rerun_and_are_replaced_while_rows_of_this_code_are_kept(tmp_path):
    path = tmp_path / "noise.csv"
    run_trials(specs(3, ("H",)), fx.seeded_trial, ResultsFile(path), progress=False)
    lines = path.read_text().splitlines()
    # trial 1's row as an older checkout would have written it: another version, another outcome
    old = lines[2].replace(provenance(), "0.0.1+000000000000").replace(",grasp_only,", ",failure,")
    assert old != lines[2]
    path.write_text("\n".join([lines[0], lines[1], old, lines[3]]) + "\n")
    stored = ResultsFile(path)
    assert stored.stale() == {("noise", "H", 1)}
    assert stored.done() == {("noise", "H", 0), ("noise", "H", 2)}
    added = run_trials(specs(3, ("H",)), fx.seeded_trial, stored, progress=False)
    assert [r["trial"] for r in added] == [1]
    rows = ResultsFile(path).rows
    assert [r["trial"] for r in rows] == [0, 1, 2]
    assert all(r["version"] == provenance() for r in rows)
    assert stable(rows) == stable(
        run_trials(
            specs(3, ("H",)), fx.seeded_trial, ResultsFile(tmp_path / "b.csv"), progress=False
        )
    )
