"""Helpers for the notebooks: the quick-mode pick, the interactive trial panel, and the results
text built from the results rows.

``pick(full, quick)`` shrinks a notebook's work in quick mode (``SOFTGRASP_QUICK=1``, as under
test). ``trial_panel()`` is an ipywidgets panel that runs one noise-scenario trial of any
configuration, noise offset (x mm, y mm, theta deg in the picked block's frame) and seed, and shows
its outcome and stage strip; the run itself is the plain function ``run_and_describe``.
``noise_findings``, ``complete_findings``, ``sweep_findings`` and ``results_summary`` state what the
stored rows measured, as Markdown, so that a notebook's text never goes stale against its tables.

Importing this module first in a notebook also imports Open3D with its output silenced: in a
Jupyter kernel Open3D announces its web visualizer on import, which would end up in the stored
outputs.
"""

from __future__ import annotations

from .native import quiet_native_output

with quiet_native_output():  # first, so that Open3D's Jupyter notice never lands in a notebook
    import open3d  # noqa: F401

import base64  # noqa: E402
import io  # noqa: E402
import math  # noqa: E402
from statistics import median  # noqa: E402

import ipywidgets as w  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .configs import CONFIGS, check_config, check_noise, check_seed  # noqa: E402
from .experiments.strips import FIG4_NOISE, stage_strip  # noqa: E402
from .experiments.tables import orderings  # noqa: E402
from .params import CLUTCH  # noqa: E402
from .paths import quick_mode  # noqa: E402
from .results import paper_numbers as paper  # noqa: E402
from .results.outcomes import by_config, rates  # noqa: E402
from .trial.record import TrialRecord  # noqa: E402
from .viz.strips import after_text, error_text, noise_text, plot_stage_strip  # noqa: E402


def pick(full, quick):
    """``quick`` in quick mode, else ``full`` (e.g. ``n = pick(100, 3)``)."""
    return quick if quick_mode() else full


def describe_trial(record: TrialRecord) -> str:
    """What one trial did, in a few lines: outcome, grasp outcome, in-hand errors before / after
    IOL (mm, deg, against the simulator), the trial's time (its stages, pictures not counted)."""
    ms = record.timings_ms
    stages_s = sum(v for k, v in ms.items() if k != "total") / 1e3
    lines = [
        f"{record.config}, seed {record.seed}, {record.scenario} scenario, noise {noise_text(record)}",
        f"outcome: {record.outcome}    grasp outcome: {record.grasp_outcome}",
        f"in-hand error before IOL: {error_text(record.inhand_error_before)}    after: {after_text(record)}",
        f"trial time: {stages_s:.1f} s (wall time with the pictures: {ms['total'] / 1e3:.1f} s)",
    ]
    if record.reason:
        lines.append(f"reason: {record.reason}")
    return "\n".join(lines)


def run_and_describe(config: str, seed: int, noise, stages=None):
    """Run one noise-scenario trial with its stage strip: (``describe_trial`` text, strip figure).
    Noise is (x mm, y mm, theta deg) in the picked block's frame."""
    strip = stage_strip(config, seed, "noise", noise, stages)
    return describe_trial(strip[0]), plot_stage_strip([strip])


#: Slider range of the panel's noise: +/- this many mm (x, y) and degrees (theta).
PANEL_NOISE_RANGE = 40.0


def _show(out, text: str, fig=None) -> None:
    """Replace what the Output widget ``out`` shows by ``text`` and the figure (as a PNG)."""
    outputs = [{"output_type": "stream", "name": "stdout", "text": text + "\n"}]
    if fig is not None:
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=90, bbox_inches="tight")
        plt.close(fig)
        outputs.append(
            {
                "output_type": "display_data",
                "metadata": {},
                "data": {
                    "image/png": base64.b64encode(buf.getvalue()).decode("ascii"),
                    "text/plain": "<stage strip>",
                },
            }
        )
    out.outputs = tuple(outputs)


def trial_panel(config: str = "SI", seed: int = 0, noise=FIG4_NOISE):
    """An ipywidgets panel (a VBox) to run one noise-scenario trial: configuration, noise offset
    sliders (x mm, y mm, theta deg in the picked block's frame), seed and a "Run trial" button;
    the Output below shows ``run_and_describe``'s text and strip figure."""
    check_config(config)
    noise = check_noise(noise) or (0.0, 0.0, 0.0)
    lim = PANEL_NOISE_RANGE
    config_box = w.Dropdown(options=list(CONFIGS), value=config, description="config")
    sliders = [
        w.FloatSlider(
            value=float(np.clip(v, -lim, lim)),
            min=-lim,
            max=lim,
            step=0.5,
            description=name,
            continuous_update=False,
            readout_format=".1f",
        )
        for v, name in zip(noise, ("x [mm]", "y [mm]", "theta [deg]"))
    ]
    seed_box = w.BoundedIntText(value=check_seed(seed), min=0, max=2**31 - 1, description="seed")
    button = w.Button(description="Run trial", button_style="primary", icon="play")
    out = w.Output()

    def on_click(_=None) -> None:
        choice = (config_box.value, int(seed_box.value), tuple(s.value for s in sliders))
        button.disabled = True
        _show(out, f"running {choice[0]}, seed {choice[1]}, noise {choice[2]} ...")
        try:
            _show(out, *run_and_describe(*choice))
        except ValueError as e:
            _show(out, f"error: {e}")
        finally:
            button.disabled = False

    button.on_click(on_click)
    return w.VBox([w.HBox([config_box, seed_box, button]), w.HBox(sliders), out])


# --- Results text, built from the rows (so that it never goes stale against the tables) ---------


def _pct(x: float) -> str:
    return f"{100 * x:.0f}%"


def _holds(value: bool | None) -> str:
    return {True: "holds", False: "does not hold", None: "cannot be checked (rows missing)"}[value]


def _paper_noise_rate(config: str, key: str) -> float:
    counts = paper.TABLE1_COUNTS[config]
    k = counts["assembly"] + (counts["grasp_only"] if key == "grasp" else 0)
    return k / paper.TABLE1_TRIALS


def _paper_rate(experiment: str, config: str, key: str) -> float:
    if experiment == "noise":
        return _paper_noise_rate(config, key)
    return paper.TABLE2_RATES[config][key]


def _median_error(rows: list[dict], which: str) -> str:
    """Median in-hand error (mm, deg) over the rows that have one, e.g. which='before'."""
    pairs = [
        (r[f"inhand_{which}_mm"], r[f"inhand_{which}_deg"])
        for r in rows
        if r["grasped"] and not math.isnan(r[f"inhand_{which}_mm"])
    ]
    if not pairs:
        return "none measured"
    return f"{median(p[0] for p in pairs):.1f} mm, {median(p[1] for p in pairs):.1f} deg"


def _gave_up(rows: list[dict]) -> tuple[int, int]:
    """(grasps on which in-hand localization returned no pose, grasps) of an HI or SI config."""
    held = [r for r in rows if r["grasped"]]
    return sum(1 for r in held if math.isnan(r["inhand_after_mm"])), len(held)


def _knocked(rows: list[dict]) -> tuple[int, int, int]:
    """(trials whose other brick moved more than the stud clutch's capture before the insertion, of
    them not assembled, trials that carried a brick to it) of one configuration."""
    carried = [r for r in rows if not math.isnan(r.get("lower_moved_mm", math.nan))]
    moved = [r for r in carried if r["lower_moved_mm"] > CLUTCH.lattice_tol * 1e3]
    return len(moved), sum(1 for r in moved if not r["assembled"]), len(carried)


def _findings(rows: list[dict], experiment: str, source: str) -> str:
    groups = by_config(rows, experiment)
    if not any(groups.values()):
        return f"*No {experiment} rows in `{source}` yet: run `softgrasp reproduce --experiment {experiment}`.*"
    r = {c: rates(rs) for c, rs in groups.items() if rs}

    def rate(c, key):
        return f"{r[c][key]}" if c in r else "not run"

    def paper_of(c, key):
        return _pct(_paper_rate(experiment, c, key))

    n = {c: len(rs) for c, rs in groups.items() if rs}
    close = [
        c for c in r if abs(r[c]["assembly"].value - _paper_rate(experiment, c, "assembly")) <= 0.15
    ]
    order = orderings(rows, experiment)
    lines = [
        f"Measured (`{source}`, {', '.join(f'{c}: {k}' for c, k in n.items())} trials; "
        "95% Wilson intervals):",
        "",
        f"* **Assembly.** Hard gripper: H {rate('H', 'assembly')} -> HI {rate('HI', 'assembly')} with "
        f"in-hand localization (paper {paper_of('H', 'assembly')} -> {paper_of('HI', 'assembly')}). "
        f"Soft hand: S {rate('S', 'assembly')} -> SI {rate('SI', 'assembly')} "
        f"(paper {paper_of('S', 'assembly')} -> {paper_of('SI', 'assembly')}). "
        f"{len(close)} of the {len(r)} assembly rates {'is' if len(close) == 1 else 'are'} within 15 points of the paper's"
        + (f" ({', '.join(close)})." if close else "."),
        "* **Grasp.** "
        + ", ".join(f"{c} {rate(c, 'grasp')} (paper {paper_of(c, 'grasp')})" for c in r)
        + ".",
        "* **The paper's orderings.** "
        + "; ".join(f"{name} {_holds(v)}" for name, v in order.items())
        + ".",
    ]
    errs = [
        f"{c}: {_median_error(groups[c], 'before')} before"
        + (f", {_median_error(groups[c], 'after')} after" if c in ("HI", "SI") else "")
        for c in r
    ]
    lines.append(
        "* **In-hand error** (median over grasped trials, against the simulator's truth, before "
        "and after in-hand localization): " + "; ".join(errs) + "."
    )
    gave_up = [
        f"{k} of {m} {c} grasps" for c in ("HI", "SI") if c in r for k, m in [_gave_up(groups[c])]
    ]
    if gave_up:
        lines.append(
            "* **In-hand localization gave up** (likelihood below 0.5; the robot then inserts with its "
            "planned grasp) on " + " and ".join(gave_up) + "."
        )
    knocks = {c: _knocked(groups[c]) for c in r}
    if any(k for k, _, _ in knocks.values()):
        lines.append(
            "* **The other brick knocked** (it moved more than the clutch's "
            f"{CLUTCH.lattice_tol * 1e3:g} mm capture before the insertion, so the robot aimed at a "
            "stale pose; `lower_moved_mm`): "
            + "; ".join(
                f"{c} {k} of {m} carries ({f} of them not assembled)"
                for c, (k, f, m) in knocks.items()
            )
            + "."
        )
    return "\n".join(lines)


def noise_findings(rows: list[dict]) -> str:
    """What the noise experiment's rows (Table 1) measured, beside the paper, as Markdown."""
    return _findings(rows, "noise", "data/results/noise.csv")


def complete_findings(rows: list[dict]) -> str:
    """What the complete system's rows (Table 2) measured, beside the paper, as Markdown."""
    return _findings(rows, "complete", "data/results/complete.csv")


def sweep_findings(rows: list[dict]) -> str:
    """What the noise sweep's rows measured, as Markdown: per level, whether in-hand localization
    lifts the assembly rate of each hand, and where each configuration stands."""
    groups = {c: rs for c, rs in by_config(rows, "sweep").items() if rs}
    if not groups:
        return "*No sweep rows yet: run `softgrasp reproduce --experiment sweep`.*"
    levels = sorted({r["sigma_t_mm"] for rs in groups.values() for r in rs})

    def at(c, t):
        return rates([x for x in groups.get(c, []) if x["sigma_t_mm"] == t])

    lines = ["Measured (`data/results/sweep.csv`):", ""]
    for hand, (plain, iol) in (("hard gripper", ("H", "HI")), ("soft hand", ("S", "SI"))):
        if plain not in groups or iol not in groups:
            continue
        lifted = [
            t
            for t in levels
            if at(
                iol,
                t,
            )["assembly"].value
            > at(plain, t)["assembly"].value
        ]
        lines.append(
            f"* **{hand}:** in-hand localization lifts the assembly rate at "
            + (
                "every level"
                if len(lifted) == len(levels)
                else (", ".join(f"{t:g}" for t in lifted) + " mm" if lifted else "no level")
            )
            + f"; assembly {plain} "
            + ", ".join(f"{_pct(at(plain, t)['assembly'].value)}" for t in levels)
            + f" and {iol} "
            + ", ".join(f"{_pct(at(iol, t)['assembly'].value)}" for t in levels)
            + f" at sigma_t = {', '.join(f'{t:g}' for t in levels)} mm."
        )
    if "H" in groups and "S" in groups:
        soft_more = [t for t in levels if at("S", t)["grasp"].value > at("H", t)["grasp"].value]
        lines.append(
            "* **Grasp:** the soft hand grasps more often than the hard gripper at "
            + (", ".join(f"{t:g}" for t in soft_more) + " mm." if soft_more else "no level.")
        )
    return "\n".join(lines)


def results_summary(noise_rows: list[dict], complete_rows: list[dict]) -> str:
    """Both experiments in a few lines of Markdown: the assembly rates that in-hand localization
    changes, ours beside the paper's."""
    out = []
    for experiment, rows, title in (
        ("noise", noise_rows, "Under pose noise (Table 1)"),
        ("complete", complete_rows, "Complete system (Table 2)"),
    ):
        groups = {c: rs for c, rs in by_config(rows, experiment).items() if rs}
        if not groups:
            out.append(f"* **{title}:** no rows yet.")
            continue
        cells = ", ".join(
            f"{c} {_pct(rates(rs)['assembly'].value)} (paper {_pct(_paper_rate(experiment, c, 'assembly'))})"
            for c, rs in groups.items()
        )
        out.append(f"* **{title}**, assembly: {cells}.")
    return "\n".join(out)


def stale_note(rows: list[dict], study: str, current: str | None = None) -> str | None:
    """A line saying that ``rows`` (a study's results) were run by other code than this checkout's
    (``current``, default the tabletop trials' ``provenance()``), and how to rerun them; None when
    every row is of this code."""
    from .experiments.provenance import provenance

    current = provenance() if current is None else current
    older = sorted({r["version"] for r in rows if r["version"] != current})
    if not older:
        return None
    return (
        f"{study}: {sum(r['version'] != current for r in rows)} of {len(rows)} rows were run "
        f"by other code ({', '.join(older)}; this is {current}): `make studies` reruns them"
    )
