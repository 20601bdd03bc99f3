"""The experiments' trial specs, the shared noise series and the reproduce command's bad input."""

import json
import pickle

import numpy as np
import pytest

from softgrasp.cli import main
from softgrasp.configs import CONFIGS
from softgrasp.experiments.assembly import (
    complete_specs,
    generate_noise_series,
    noise_series,
    noise_specs,
    run_experiment,
    run_spec,
)
from softgrasp.params import ASSEMBLY
from softgrasp.trial.record import TrialRecord


def test_noise_series_is_generated_once_saved_and_reused(tmp_path):
    path = tmp_path / "noise_series.json"
    first = noise_series(path)
    assert path.exists() and len(first) == ASSEMBLY.noise_draws == 50
    draws = np.array(first)
    # Eq. (2) with sigma_t 20 mm and sigma_r 20 deg: the sample spreads are near them.
    assert 14 < draws[:, :2].std() < 26 and 14 < draws[:, 2].std() < 26
    data = json.loads(path.read_text())
    data["draws"][0] = [99.0, 0.0, 0.0]  # an edited file is what is used: it is never regenerated
    path.write_text(json.dumps(data))
    assert noise_series(path)[0] == (99.0, 0.0, 0.0)
    assert generate_noise_series() == first  # the generator is seeded: the same series every time


def test_a_series_made_with_other_settings_is_refused(tmp_path):
    path = tmp_path / "noise_series.json"
    noise_series(path)
    data = json.loads(path.read_text())
    data["sigma_t_mm"] = 10.0
    path.write_text(json.dumps(data))
    with pytest.raises(ValueError, match="other settings"):
        noise_series(path)


def test_every_configuration_gets_the_same_draws_and_seeds():
    specs = noise_specs(trials=5)
    assert len(specs) == 5 * len(CONFIGS)
    by_config = {c: [(s.trial, s.seed, s.noise) for s in specs if s.config == c] for c in CONFIGS}
    assert all(v == by_config["H"] for v in by_config.values())
    assert [s.noise for s in specs if s.config == "S"] == noise_series()[:5]
    complete = complete_specs(["H", "SI"], trials=3)
    assert [(s.config, s.seed, s.noise) for s in complete] == [
        ("H", 0, None),
        ("H", 1, None),
        ("H", 2, None),
        ("SI", 0, None),
        ("SI", 1, None),
        ("SI", 2, None),
    ]
    assert len(complete_specs()) == 100 * len(CONFIGS)


def test_the_trial_function_pickles_by_name():
    assert pickle.loads(pickle.dumps(run_spec)) is run_spec


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: noise_specs(["H", "Q"]), "unknown config 'Q'"),
        (lambda: noise_specs(trials=0), "at least 1"),
        (lambda: run_experiment("sweepz"), "unknown experiment 'sweepz'"),
    ],
)
def test_bad_requests_are_clear_errors(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_reproduce_refuses_an_unknown_experiment(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["reproduce", "--experiment", "tables"])
    assert exit_.value.code == 2 and "invalid choice: 'tables'" in capsys.readouterr().err


def test_reproduce_refuses_an_unknown_configuration_before_running(capsys, tmp_path):
    with pytest.raises(SystemExit) as exit_:
        main(["reproduce", "--experiment", "noise", "--configs", "H,XX", "--out", str(tmp_path)])
    assert exit_.value.code == 2 and "'XX' is not a configuration" in capsys.readouterr().err


def test_the_results_folder_can_be_redirected(tmp_path, monkeypatch):
    from softgrasp.experiments.repeatability import mean_poses_path
    from softgrasp.paths import results_dir

    monkeypatch.setenv("SOFTGRASP_RESULTS_DIR", str(tmp_path / "scratch"))
    assert results_dir() == tmp_path / "scratch" and results_dir().is_dir()
    assert mean_poses_path().parent == tmp_path / "scratch"
    monkeypatch.delenv("SOFTGRASP_RESULTS_DIR")
    assert results_dir().parts[-2:] == ("data", "results")


# --- The noise sweep ------------------------------------------------------------------------------


@pytest.fixture
def scratch_results(tmp_path, monkeypatch):
    """A results folder of the test's own (the sweep writes its series there, never into data/results)."""
    monkeypatch.setenv("SOFTGRASP_RESULTS_DIR", str(tmp_path / "results"))
    return tmp_path / "results"


def test_the_sweep_series_is_seeded_saved_and_scales_the_same_draws(tmp_path):
    from softgrasp.experiments.assembly import generate_sweep_series, sweep_series

    path = tmp_path / "sweep_series.json"
    levels = sweep_series(path)
    assert path.exists() and sweep_series(path) == levels == generate_sweep_series()
    assert [(t, r) for t, r, _ in levels] == [
        (0.0, 0.0),
        (10.0, 10.0),
        (20.0, 20.0),
        (30.0, 30.0),
        (40.0, 40.0),
    ]
    assert all(len(d) == ASSEMBLY.sweep_draws == 20 for _, _, d in levels)
    assert all(v == 0.0 and str(v) == "0.0" for d in levels[0][2] for v in d)  # no -0.0 at sigma 0
    ten, forty = np.array(levels[1][2]), np.array(levels[4][2])
    np.testing.assert_allclose(forty, 4 * ten, atol=1e-5)  # common random numbers across levels
    assert 5 < ten[:, :2].std() < 15 and 5 < ten[:, 2].std() < 15


def test_a_sweep_series_made_with_other_settings_is_refused(tmp_path):
    from dataclasses import replace

    from softgrasp.experiments.assembly import sweep_series

    path = tmp_path / "sweep_series.json"
    sweep_series(path)
    before = path.read_bytes()
    for other in (
        replace(ASSEMBLY, sweep_draws=5),
        replace(ASSEMBLY, sweep_seed=1),
        replace(ASSEMBLY, sweep_sigma_t_mm=(0.0, 20.0)),
    ):
        with pytest.raises(ValueError, match="sweep series made with other settings"):
            sweep_series(path, other)
    assert path.read_bytes() == before
    with pytest.raises(ValueError, match="sweep_sigma_t_mm must be distinct non-negative"):
        sweep_series(tmp_path / "x.json", replace(ASSEMBLY, sweep_sigma_t_mm=(10.0, -5.0)))


def test_sweep_seeds_are_unique_across_levels_and_shared_by_the_configurations(scratch_results):
    from softgrasp.experiments.assembly import sweep_series, sweep_specs

    specs = sweep_specs(trials=3)
    assert (scratch_results / "sweep_series.json").exists()
    assert len(specs) == 4 * 5 * 3
    by_config = {
        c: [(s.trial, s.seed, s.noise, s.extra) for s in specs if s.config == c] for c in CONFIGS
    }
    assert all(v == by_config["H"] for v in by_config.values())
    seeds = [seed for _, seed, _, _ in by_config["H"]]
    assert len(set(seeds)) == len(seeds) == 15
    assert all(trial == seed for trial, seed, _, _ in by_config["H"])
    levels = sweep_series()
    for k, (t, _, draws) in enumerate(levels):
        level = [s for s in specs if s.config == "SI" and s.extra == (("sigma_t_mm", t),)]
        assert [s.noise for s in level] == draws[:3] and [s.seed for s in level] == [
            20 * k + i for i in range(3)
        ]
    # --trials limits the draws per level, never renumbers them
    assert {s.key for s in sweep_specs(["H"], trials=2)} <= {s.key for s in sweep_specs(["H"])}


def fake_trial(config, seed, scenario="noise", noise=None, **_):
    """Stands in for ``trial.run.run_trial``: no physics; records how it was called."""
    fake_trial.calls.append((config, seed, scenario, None if noise is None else tuple(noise)))
    grasped = noise is None or abs(noise[0]) < 15
    return TrialRecord(
        config,
        seed,
        scenario,
        outcome="assembly" if grasped else "failure",
        grasped=grasped,
        assembled=grasped,
        timings_ms={"total": 0.0},
    )


@pytest.mark.slow
def test_a_sweep_row_reruns_as_the_trial_command(scratch_results, monkeypatch, capsys):
    from softgrasp.experiments import assembly
    from softgrasp.experiments.assembly import run_experiment
    from softgrasp.trial import run

    fake_trial.calls = []
    monkeypatch.setattr(assembly, "run_trial", fake_trial)
    monkeypatch.setattr(run, "run_trial", fake_trial)
    results, n, _ = run_experiment("sweep", ["H", "S"], trials=2, progress=False)
    assert n == 20 and results.path == scratch_results / "sweep.csv"
    header = results.path.read_text().splitlines()[0]
    assert header.startswith("experiment,config,trial,seed,sigma_t_mm,noise_x_mm")
    ran = {call[:2]: call for call in fake_trial.calls}
    assert set(ran) == {(r["config"], r["seed"]) for r in results.rows}
    assert all(call[2] == "noise" for call in fake_trial.calls)
    row = next(r for r in results.rows if r["sigma_t_mm"] == 30.0)
    fake_trial.calls = []
    main(
        [
            "trial",
            "--config",
            row["config"],
            "--seed",
            str(row["seed"]),
            "--noise",
            *(repr(row[k]) for k in ("noise_x_mm", "noise_y_mm", "noise_theta_deg")),
            "--json",
        ]
    )
    assert fake_trial.calls == [ran[(row["config"], row["seed"])]]
    assert (
        run_experiment("sweep", ["H", "S"], trials=2, progress=False)[1] == 0
    )  # resumes: nothing to run


def synthetic_sweep_rows():
    rng = np.random.default_rng(3)
    rows = []
    for c, base in zip(CONFIGS, (0.6, 0.8, 0.8, 0.95)):
        for k, t in enumerate(ASSEMBLY.sweep_sigma_t_mm):
            for i in range(4):
                grasped = bool(rng.random() < base - t / 100)
                rows.append(
                    {
                        "experiment": "sweep",
                        "config": c,
                        "trial": 20 * k + i,
                        "sigma_t_mm": t,
                        "grasped": int(grasped),
                        "assembled": int(grasped and rng.random() < 0.5),
                    }
                )
    return rows


def test_the_sweep_figure_builds_from_a_handful_of_rows(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from softgrasp.experiments.tables import sweep_table
    from softgrasp.paths import save_figure
    from softgrasp.viz.results import sweep_figure

    rows = synthetic_sweep_rows()
    fig = sweep_figure(rows)
    assert len(fig.axes) == 2
    assert all(
        len([ln for ln in ax.get_lines() if ln.get_label() in CONFIGS]) == 4 for ax in fig.axes
    )
    assert all(any("paper's level" in ln.get_label() for ln in ax.get_lines()) for ax in fig.axes)
    png = save_figure(fig, "sweep_success_vs_noise", tmp_path, pdf=True)
    plt.close(fig)
    assert png.stat().st_size > 0 and (tmp_path / "sweep_success_vs_noise.pdf").exists()
    table = sweep_table(rows)
    assert table.count("\n") == 2 + len(ASSEMBLY.sweep_sigma_t_mm) and "| 20 |" in table
    with pytest.raises(ValueError, match="rows of the 'sweep' experiment"):
        sweep_figure([r | {"experiment": "noise"} for r in rows])


def test_all_is_the_papers_results_and_the_studies_the_rest():
    from softgrasp.experiments import ALL, NAMES, STUDIES
    from softgrasp.experiments.reproduce import EXPERIMENTS

    assert {"noise", "complete", "repeatability", "delta"} <= set(ALL)
    assert set(STUDIES) == {"sweep", "sensitivity", "capture", "budget", "inair"}
    assert not set(ALL) & set(STUDIES)
    assert set(ALL) | set(STUDIES) == set(NAMES) == set(EXPERIMENTS)
