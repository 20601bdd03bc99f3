import numpy as np
import pytest

from softgrasp.experiments.tables import table1, table2
from softgrasp.results.outcomes import outcome_class, rates
from softgrasp.results.stats import wilson
from softgrasp.viz.results import fig5, plot_carry_drift_against_draw


def test_wilson_interval_known_values():
    r = wilson(5, 50)
    # Wilson 95% interval for 5/50: [0.0435, 0.2136] (e.g. Newcombe 1998, method 3)
    assert (r.low, r.high) == pytest.approx((0.0435, 0.2136), abs=5e-4)
    assert wilson(0, 20).low == 0 and wilson(0, 20).high > 0.1
    assert wilson(20, 20).high == 1 and wilson(20, 20).low < 0.9
    assert str(wilson(30, 50)) == "60% [46, 72]"
    # The interval holds the rate at every n, also at 0 and n, where rounding once left it out
    # (30 of 30 gave a high 1e-16 below 1, a negative error bar).
    for n in range(1, 201):
        for k in (0, 1, n - 1, n):
            r = wilson(k, n)
            assert r.low <= k / n <= r.high
    with pytest.raises(ValueError):
        wilson(3, 2)


def rows_like_paper():
    rows = []
    rng = np.random.default_rng(0)
    for config, (f, g, a) in {
        "H": (27, 18, 5),
        "HI": (23, 7, 20),
        "S": (11, 26, 13),
        "SI": (11, 9, 30),
    }.items():
        outcomes = [(0, 0)] * f + [(1, 0)] * g + [(1, 1)] * a
        for i, (gr, asm) in enumerate(outcomes):
            rows.append(
                {
                    "experiment": "noise",
                    "config": config,
                    "trial": i,
                    "grasped": gr,
                    "assembled": asm,
                    "noise_x_mm": rng.normal(0, 20),
                    "noise_y_mm": rng.normal(0, 20),
                    "noise_theta_deg": rng.normal(0, 20),
                }
            )
    return rows


def test_tables_count_like_the_paper():
    rows = rows_like_paper()
    assert outcome_class(rows[0]) == "failure"
    sub = [r for r in rows if r["config"] == "SI"]
    assert rates(sub)["grasp"].value == pytest.approx(0.78) and rates(sub)[
        "assembly"
    ].value == pytest.approx(0.60)
    t = table1(rows)
    assert "| # of assembly | 5 / 50 · paper 5 / 50 | 20 / 50 · paper 20 / 50 |" in t
    assert "| successful grasping | 46% [33, 60] · paper 46% |" in t
    complete = [dict(r, experiment="complete") for r in rows]
    assert "paper 92%" in table2(complete)


def test_fig5_draws_one_square_per_trial():
    import matplotlib

    matplotlib.use("Agg")
    fig = fig5(rows_like_paper())
    assert [len(ax.patches) for ax in fig.axes[:4]] == [50, 50, 50, 50]
    colours = {tuple(np.round(p.get_facecolor(), 3)) for p in fig.axes[3].patches}
    assert len(colours) == 3


def test_carry_drift_against_draw_plots_each_carried_trial_at_its_draw():
    import matplotlib

    matplotlib.use("Agg")
    rows = [
        {
            "experiment": "noise",
            "config": config,
            "grasped": k != 0,
            "noise_x_mm": -10.0 * k,
            "noise_theta_deg": 15.0 * k,
            "carry_drift_deg": np.nan if k == 1 else 0.5 * k,
        }
        for config in ("H", "HI", "S", "SI")
        for k in range(4)
    ]
    fig = plot_carry_drift_against_draw(rows)
    panels = fig.axes[:4]
    assert [ax.get_title() for ax in panels] == [f"{c} (2 carried)" for c in ("H", "HI", "S", "SI")]
    dots = panels[2].collections[0]
    assert np.allclose(dots.get_offsets(), [[20.0, 1.0], [30.0, 1.5]])  # |x|, drift: k = 2, 3
    assert np.allclose(dots.get_array(), [30.0, 45.0])  # |yaw| as the colour


def test_a_study_run_by_other_code_says_so_and_how_to_rerun_it():
    from softgrasp.experiments.provenance import provenance
    from softgrasp.notebook import stale_note

    rows = [{"version": provenance()}, {"version": "0.13.0"}, {"version": "0.13.0"}]
    note = stale_note(rows, "sweep")
    assert note.startswith("sweep: 2 of 3 rows were run by other code (0.13.0;")
    assert "make studies" in note
    assert stale_note(rows[:1], "sweep") is None


def test_inhand_gain_table_subtracts_each_hand_without_from_with_and_shows_the_papers():
    from softgrasp.experiments.tables import inhand_gain_table

    def rows(k, n=10):
        return [
            {
                "assembled": int(i < k),
                "grasped": 1,
                "outcome": "assembly" if i < k else "grasp_only",
                "stack_offset_mm": 0.0,
            }
            for i in range(n)
        ]

    runs = [
        (None, 1.0, {"H": rows(2), "HI": rows(5), "S": rows(7), "SI": rows(9)}),
        ("backlash_deg", 4.0, {"H": rows(0), "HI": rows(1), "S": rows(3), "SI": rows(2)}),
    ]
    lines = inhand_gain_table(runs, "complete").splitlines()
    assert lines[2] == "| (default) | 1 | 20 | 50 | 70 | 90 | +30 | +20 |"
    assert lines[3] == "| backlash_deg | 4 | 0 | 10 | 30 | 20 | +10 | -10 |"
    assert lines[4] == "| paper (Table 2) | | 41 | 66 | 72 | 92 | +25 | +20 |"
    assert (
        inhand_gain_table(runs, "noise")
        .splitlines()[-1]
        .endswith("| 10 | 40 | 26 | 60 | +30 | +34 |")
    )
