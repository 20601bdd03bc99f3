import json

import pytest

from softgrasp.cli import main
from softgrasp.configs import OUTCOMES


@pytest.mark.slow
def test_trial_json_has_the_design_fields(capsys):
    assert main(["trial", "--config", "S", "--seed", "3", "--noise", "5", "-4", "3", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["config"] == "S" and out["seed"] == 3 and out["scenario"] == "noise"
    assert out["noise"] == {"dx_mm": 5.0, "dy_mm": -4.0, "dtheta_deg": 3.0}
    assert out["outcome"] in OUTCOMES and out["grasped"] is True
    assert out["assembled"] == (out["outcome"] == "assembly")
    assert set(out["inhand_error_before"]) == {"mm", "deg"} and out["inhand_error_before"]["mm"] > 0
    assert (
        out["inhand_error_after"] is None and out["finger_mask_iou"] is None
    )  # S: no in-hand localization
    timings = out["timings_ms"]
    assert {"setup", "reset_load", "grasp_close", "carry", "insert", "lift", "total"} <= set(
        timings
    )
    # The total covers every stage (stages are rounded to 0.1 ms each).
    stages = sum(v for k, v in timings.items() if k != "total")
    assert timings["total"] >= stages - 0.05 * len(timings)


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--config", "Q", "--seed", "0"], "invalid choice: 'Q'"),
        (["--config", "H", "--seed", "0", "--scenario", "table"], "invalid choice: 'table'"),
        (
            ["--config", "H", "--seed", "0", "--scenario", "complete", "--noise", "1", "0", "0"],
            "adds no pose noise",
        ),
        (["--config", "H", "--seed", "0", "--noise", "1", "2"], "expected 3 arguments"),
        (["--config", "H", "--seed", "0", "--noise", "1", "x", "2"], "not a number: 'x'"),
        (["--config", "H", "--seed", "0", "--noise", "1", "nan", "2"], "must be finite"),
    ],
)
def test_bad_arguments_are_clear_errors(capsys, argv, message):
    with pytest.raises(SystemExit) as exit_:
        main(["trial", *argv])
    assert exit_.value.code == 2
    assert message in capsys.readouterr().err
