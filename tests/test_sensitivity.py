import pytest

from softgrasp.experiments import sensitivity as sens
from softgrasp.params import SOFT_HAND


def test_every_run_is_one_parameter_scaled_on_the_main_experiments_trials():
    specs = sens.specs(trials=3)
    assert len(specs) == len(sens.RUNS) * len(sens.CONFIGS) * 3
    assert len({s.key for s in specs}) == len(specs)  # resumable: every trial its own key
    for s in specs:
        scenario, parameter, factor = sens.RUNS[s.experiment]
        assert s.experiment == f"{scenario} {parameter} x{factor:g}"
        assert dict(s.extra) == {"factor": factor}
        assert s.config in sens.CONFIGS and s.seed == s.trial < 3
        assert (s.noise is None) == (scenario == "complete")


def test_hand_variant_scales_only_its_parameter():
    hand = sens.hand_variant("damping_ratio", 2.0)
    assert hand.damping_ratio == 2.0 * SOFT_HAND.damping_ratio
    assert hand.lateral_friction == SOFT_HAND.lateral_friction
    assert hand.damping > SOFT_HAND.damping  # what the controller uses follows
    with pytest.raises(ValueError, match="unknown parameter 'stiffnes'"):
        sens.hand_variant("stiffnes", 2.0)


def _row(experiment, config, trial, grasped, assembled):
    return dict(
        experiment=experiment, config=config, trial=trial, grasped=grasped, assembled=assembled
    )


def test_table_puts_each_run_beside_the_default_hand_on_the_same_trials():
    name = sens.run_name("noise", "post_friction", 0.5)
    rows = [_row(name, "S", i, 1, i % 2) for i in range(4)]
    # Trials beyond the study's are left out of the default hand's rates.
    baseline = {"noise": [_row("noise", "S", i, 1, 1) for i in range(sens.TRIALS + 5)]}
    text = sens.sensitivity_table(rows, baseline)
    default = next(line for line in text.splitlines() if "noise | (default)" in line)
    assert f"100% [89, 100] ({sens.TRIALS})" in default
    line = next(line for line in text.splitlines() if "noise | post_friction | 0.5" in line)
    assert "| 100% [51, 100] (4) | 50% [15, 85] |" in line
