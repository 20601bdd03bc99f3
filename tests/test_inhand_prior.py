"""Algorithm 2's variants on the robot's own in-hand frames (experiments.inhand_prior)."""

import numpy as np
import pytest

from softgrasp.experiments.assembly import noise_series
from softgrasp.experiments.inhand_prior import (
    HELD_OUT_SCENE_SEED,
    held_frames,
    held_out_noise,
    in_hand_spread,
    relocalize,
    variants,
)
from softgrasp.params import ASSEMBLY


@pytest.fixture(scope="module")
def frames():
    return held_frames("SI", "complete", 2, progress=False)


def test_held_out_trials_are_not_the_tables():
    assert HELD_OUT_SCENE_SEED >= ASSEMBLY.complete_trials
    draws = held_out_noise(50)
    assert draws == held_out_noise(50)  # seeded
    table_1 = {tuple(np.round(d, 3)) for d in noise_series()}
    assert not table_1 & {tuple(np.round(d, 3)) for d in draws}
    assert np.std(np.array(draws)[:, 0]) == pytest.approx(ASSEMBLY.noise_sigma_t_mm, rel=0.3)


@pytest.mark.slow
def test_frames_carry_what_algorithm_2_needs(frames):
    assert len(frames) == 2
    for r in frames:
        assert r.X_EO_planned.shape == (4, 4) and r.X_WC.shape == (4, 4)
        assert r.fk_covariance.shape == (6, 6) and np.all(np.linalg.eigvalsh(r.fk_covariance) > 0)


def test_variants_relocalize_the_same_frames(frames):
    runs = {name: relocalize(frames, p, "soft") for name, p in variants("soft").items()}
    assert len(runs) == 4 and "prior, gate 5 % (default)" in runs
    for r in runs.values():
        assert len(r.ok) == 2 and np.all(np.isfinite(r.mm)) and np.all(r.mm < 30)
        s = r.summary()
        assert s["frames"] == 2 and 0 <= s["captured"] <= 2
    # Without the prior and the gate the estimate is the data's: another pose than with them.
    a, b = runs["no prior, gate 25 % (baseline)"], runs["prior, gate 5 % (default)"]
    assert not np.allclose(a.deg, b.deg)


def test_the_in_hand_spread_is_the_rms_offset_per_axis_under_the_symmetry():
    from types import SimpleNamespace

    from softgrasp.geometry import rot_z, se3

    plan = se3(rot_z(0.3), (0.01, 0.0, 0.05))
    half_turn = se3(rot_z(np.pi))
    offsets = [(0.003, 0.0, 0.0, 0.0), (-0.004, 0.0, 0.0, 3.0), (0.0, 0.0, 0.0, 180.0 - 4.0)]
    records = [
        SimpleNamespace(X_EO_planned=plan, X_EO_true=plan @ se3(rot_z(np.radians(deg)), t))
        for *t, deg in offsets
    ]
    t_mm, r_deg = in_hand_spread(records, (np.eye(4), half_turn))
    assert t_mm == pytest.approx((np.sqrt(25 / 3), 0.0, 0.0), abs=1e-9)
    # The third brick sits a half turn and 4 deg from the plan: under the symmetry, 4 deg off.
    assert r_deg == pytest.approx((0.0, 0.0, np.sqrt((9 + 16) / 3)), abs=1e-9)
    assert in_hand_spread(records)[1][2] > 100  # without it, the half turn counts
    with pytest.raises(ValueError, match="undefined"):
        in_hand_spread([])


def test_only_configurations_with_in_hand_localization():
    with pytest.raises(ValueError, match="no in-hand localization"):
        held_frames("S", "complete", 1, progress=False)
