"""Stage strips (Fig. 3b pictures of one trial) and the notebook trial panel."""

from pathlib import Path

import numpy as np
import pytest

from softgrasp import explore
from softgrasp.explore import FIG4_NOISE, STAGES, WINDOW_PX, stage_strip
from softgrasp.task import run_trial


@pytest.fixture(scope="module")
def si_strip():
    """One SI trial at the paper's Fig. 4 noise with its strip (about 8 s)."""
    return stage_strip("SI", 0, "noise", FIG4_NOISE)


def test_taking_pictures_never_changes_the_trial(si_strip):
    record, _ = si_strip
    plain = run_trial("SI", 0, "noise", FIG4_NOISE)
    for key in ("outcome", "grasp_outcome", "inhand_error_before", "inhand_error_after", "stack_offset_mm"):
        assert record[key] == plain[key], key
    np.testing.assert_array_equal(record["final_X_WO"], plain["final_X_WO"])


def test_strip_has_every_stage_in_order_as_equal_crops(si_strip):
    _, images = si_strip
    assert [label for label, _ in images] == [label for _, label in STAGES]
    for label, img in images:
        assert img.shape == (*WINDOW_PX, 3) and img.dtype == np.uint8, label
        assert img.std() > 5, label               # a picture, not a blank crop of the background
    assert not np.array_equal(images[0][1], images[1][1])   # the hand came into view


def test_window_stays_inside_the_image():
    rows, cols = explore.window_at((630.0, -20.0), (480, 640), (270, 360))
    assert (rows.start, rows.stop, cols.start, cols.stop) == (0, 270, 280, 640)
    rows, cols = explore.window_at((320.0, 240.0), (480, 640), (270, 360))
    assert (rows.start, cols.start) == (105, 140)


@pytest.mark.parametrize("args, word", [(("X", 0), "'X'"), (("H", 0, "noise", (1.0, 2.0)), "noise"),
                                        (("H", 0, "bogus"), "'bogus'")])
def test_bad_input_is_named_before_any_simulation(args, word):
    with pytest.raises(ValueError, match=word):
        stage_strip(*args)


def test_unknown_stage_is_named():
    with pytest.raises(ValueError, match="'grasp'"):
        stage_strip("H", 0, stages=("scene", "grasp"))


def _as_config(strip, config, keep=None):
    """A copy of a strip relabelled as another configuration (no new trial), keeping ``keep`` stages."""
    record, images = strip
    record = {**record, "config": config}
    if not config.endswith("I"):
        record["inhand_error_after"] = None
    return record, [(label, img) for label, img in images if keep is None or label in keep]


def test_plot_has_a_row_per_trial_and_says_why_a_cell_is_blank(si_strip):
    import matplotlib.pyplot as plt

    labels = [label for _, label in STAGES]
    h_like = _as_config(si_strip, "H", keep=[lb for lb in labels if lb != explore.STAGE_LABELS["inhand"]])
    short = _as_config(si_strip, "HI", keep=labels[:2])
    fig = explore.plot_stage_strip([si_strip, h_like, short])
    axes = np.array(fig.axes).reshape(3, len(STAGES))
    assert [a.get_title() for a in axes[0]] == labels
    assert "SI" in axes[0, 0].get_ylabel() and "assembly" in axes[0, 0].get_ylabel()
    assert "after 0.7 mm" in axes[0, 0].get_ylabel()
    assert "after no IOL" in axes[1, 0].get_ylabel()
    assert [t.get_text() for t in axes[1, 3].texts] == ["no IOL"]
    assert [t.get_text() for t in axes[2, 3].texts] == ["not reached"]
    assert len(axes[0, 3].images) == 1
    plt.close(fig)
    with pytest.raises(ValueError, match="at least one"):
        explore.plot_stage_strip([])


def test_save_stage_strips_runs_the_fig4_trials_and_writes_png_and_pdf(si_strip, tmp_path, monkeypatch):
    calls = []

    def fake_strip(config, seed, scenario="noise", noise=None, stages=None):
        calls.append((config, seed, scenario, noise))
        return _as_config(si_strip, config)

    monkeypatch.setattr(explore, "stage_strip", fake_strip)
    paths = explore.save_stage_strips(tmp_path, options=None)
    assert [p.name for p in paths] == ["fig3b_stage_strips.png", "fig3b_stage_strips.pdf"]
    assert all(p.exists() and p.stat().st_size > 1000 for p in paths)
    assert calls == [(c, 0, "noise", FIG4_NOISE) for c in ("H", "HI", "S", "SI")]


def test_save_stage_strips_names_an_unknown_configuration_before_running():
    from types import SimpleNamespace

    with pytest.raises(ValueError, match="'XX'"):
        explore.save_stage_strips(Path("/nonexistent"), options=SimpleNamespace(configs="H, XX"))
