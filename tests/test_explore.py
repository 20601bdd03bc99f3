"""Stage strips (Fig. 3b pictures of one trial) and the notebook trial panel."""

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
