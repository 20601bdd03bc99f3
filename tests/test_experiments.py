"""The experiments' trial specs, the shared noise series and the reproduce command's bad input."""

import json
import pickle

import numpy as np
import pytest

from softgrasp.cli import main
from softgrasp.experiments import (complete_specs, generate_noise_series, noise_series, noise_specs,
                                   run_experiment, run_spec)
from softgrasp.params import ASSEMBLY
from softgrasp.task import CONFIGS


def test_noise_series_is_generated_once_saved_and_reused(tmp_path):
    path = tmp_path / "noise_series.json"
    first = noise_series(path)
    assert path.exists() and len(first) == ASSEMBLY.noise_draws == 50
    draws = np.array(first)
    # Eq. (2) with sigma_t 20 mm and sigma_r 20 deg: the sample spreads are near them.
    assert 14 < draws[:, :2].std() < 26 and 14 < draws[:, 2].std() < 26
    data = json.loads(path.read_text())
    data["draws"][0] = [99.0, 0.0, 0.0]            # an edited file is what is used: it is never regenerated
    path.write_text(json.dumps(data))
    assert noise_series(path)[0] == (99.0, 0.0, 0.0)
    assert generate_noise_series() == first        # the generator is seeded: the same series every time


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
    assert [(s.config, s.seed, s.noise) for s in complete] == [("H", 0, None), ("H", 1, None), ("H", 2, None),
                                                               ("SI", 0, None), ("SI", 1, None), ("SI", 2, None)]
    assert len(complete_specs()) == 100 * len(CONFIGS)


def test_the_trial_function_pickles_by_name():
    assert pickle.loads(pickle.dumps(run_spec)) is run_spec


@pytest.mark.parametrize("call, message", [
    (lambda: noise_specs(["H", "Q"]), "unknown config 'Q'"),
    (lambda: noise_specs(trials=0), "at least 1"),
    (lambda: run_experiment("sweepz"), "unknown experiment 'sweepz'"),
])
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
    assert exit_.value.code == 2 and "unknown config 'XX'" in capsys.readouterr().err


def test_the_results_folder_can_be_redirected(tmp_path, monkeypatch):
    from softgrasp.experiments import results_dir
    from softgrasp.task import mean_poses_path

    monkeypatch.setenv("SOFTGRASP_RESULTS_DIR", str(tmp_path / "scratch"))
    assert results_dir() == tmp_path / "scratch" and results_dir().is_dir()
    assert mean_poses_path().parent == tmp_path / "scratch"
    monkeypatch.delenv("SOFTGRASP_RESULTS_DIR")
    assert results_dir().parts[-2:] == ("data", "results")
