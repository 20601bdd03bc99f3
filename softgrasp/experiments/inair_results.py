"""Table 3 and the in-air study's summaries, from the rows of ``experiments.inair`` (kept apart
from it, so that how the results are shown never changes the rows' fingerprint)."""

from __future__ import annotations

import math
from collections import Counter

import numpy as np

from ..configs import CONFIGS
from ..results.stages import reached
from ..results.stats import wilson
from ..trial.inair import OFFSET_KEYS, STAGES
from .inair import SCENARIOS


def inair_table(rows: list[dict]) -> str:
    """Table 3: per scenario and configuration, the share of trials that reached each stage
    (ours [95% Wilson CI]), the failures by outcome, and the relative pose error before the press
    (RMS of the truth against the intended place; and of the belief against the truth)."""
    head = ["scenario", "config", "n"] + list(STAGES) + ["failures", "relative RMS", "belief RMS"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for scenario in SCENARIOS:
        for config in CONFIGS:
            rs = [r for r in rows if r["experiment"] == scenario and r["config"] == config]
            if not rs:
                continue
            n = len(rs)
            cells = []
            for stage in STAGES:
                k = sum(reached(r, stage) for r in rs)
                w = wilson(k, n)
                cells.append(f"{100 * w.value:.0f}% [{100 * w.low:.0f}, {100 * w.high:.0f}]")
            failures = ", ".join(f"{k} {v}" for k, v in sorted(_failures(rs).items())) or "-"
            lines.append(
                f"| {scenario} | {config} | {n} | "
                + " | ".join(cells)
                + f" | {failures} | {_rms(rs, 'relative')} | {_rms(rs, 'belief')} |"
            )
    return "\n".join(lines)


def _failures(rows: list[dict]) -> Counter:
    """How many of ``rows`` ended in each outcome other than "held"."""
    return Counter(r["outcome"] for r in rows if r["outcome"] != "held")


def _rms(rows: list[dict], kind: str) -> str:
    """'x / y mm, yaw / tilt deg' RMS over the rows that measured it."""
    vals = [
        [r[f"{kind}_{k}"] for k in OFFSET_KEYS]
        for r in rows
        if not any(math.isnan(r[f"{kind}_{k}"]) for k in OFFSET_KEYS)
    ]
    if not vals:
        return "-"
    x, y, yaw, tilt = np.sqrt(np.mean(np.square(vals), axis=0))
    return f"{x:.1f} / {y:.1f} mm, {yaw:.1f} / {tilt:.1f} deg ({len(vals)})"


def load_rows(path=None) -> list[dict]:
    """The in-air study's stored rows (``data/results/inair.csv``, or ``path``)."""
    from .inair import results_file

    return results_file(path).rows


def scenario_rows(rows: list[dict], scenario: str, config: str | None = None) -> list[dict]:
    """The rows of one scenario ("inair_noise", "inair_complete", "inair_capture"), of one
    configuration when given."""
    return [
        r for r in rows if r["experiment"] == scenario and (config is None or r["config"] == config)
    ]


def planar_offsets_mm(rows: list[dict], kind: str = "relative") -> np.ndarray:
    """|(x, y)| (mm) of the ``kind`` ("relative": truth against the intended place; "belief":
    the belief against the truth) pose offsets of the rows that measured one."""
    xy = [
        (r[f"{kind}_x_mm"], r[f"{kind}_y_mm"])
        for r in rows
        if not (math.isnan(r[f"{kind}_x_mm"]) or math.isnan(r[f"{kind}_y_mm"]))
    ]
    return np.hypot(*np.asarray(xy, dtype=float).T) if xy else np.zeros(0)


def doubling(rows: list[dict], budget: dict, scenario: str = "inair_complete") -> dict:
    """Per configuration: the in-air relative error before the press (RMS and median of |(x, y)|,
    mm, over the trials that reached the approach) beside the tabletop's placement error at the
    first touch (``budget``: ``error_budget.json``, the complete scenario with every error source
    on: its truth RMS, and the median of its rows), and their ratios: the paper's "doubles the
    uncertainties" (Sec. 4) would be about 2. The median ratio is the one a few far-off presses
    (a brick a pitch off, or turned in its grip) do not decide."""
    out = {}
    for config in CONFIGS:
        d = planar_offsets_mm(scenario_rows(rows, scenario, config))
        belief = planar_offsets_mm(scenario_rows(rows, scenario, config), "belief")
        tabletop = budget.get("summary", {}).get(config, {}).get("truth_rms_mm", math.nan)
        touch = [
            math.hypot(*r["truth"][:2])
            for r in budget.get("rows", [])
            if r["config"] == config and r["variant"] == "all" and "truth" in r
        ]
        tabletop_median = float(np.median(touch)) if touch else math.nan
        rms = float(np.sqrt(np.mean(d**2))) if d.size else math.nan
        median = float(np.median(d)) if d.size else math.nan
        out[config] = {
            "n": int(d.size),
            "inair_rms_mm": rms,
            "inair_median_mm": median,
            "belief_rms_mm": float(np.sqrt(np.mean(belief**2))) if belief.size else math.nan,
            "tabletop_n": len(touch),
            "tabletop_rms_mm": float(tabletop),
            "tabletop_median_mm": tabletop_median,
            "ratio": rms / tabletop if tabletop else math.nan,
            "median_ratio": median / tabletop_median if tabletop_median else math.nan,
        }
    return out


def doubling_table(summary: dict) -> str:
    """Markdown of ``doubling``."""
    lines = [
        "| config | n | in-air RMS mm | in-air median mm | belief RMS mm | tabletop n | tabletop RMS mm "
        "| tabletop median mm | RMS ratio | median ratio |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for config, s in summary.items():
        lines.append(
            f"| {config} | {s['n']} | {s['inair_rms_mm']:.2f} | {s['inair_median_mm']:.2f} | "
            f"{s['belief_rms_mm']:.2f} | {s['tabletop_n']} | {s['tabletop_rms_mm']:.2f} | "
            f"{s['tabletop_median_mm']:.2f} | {s['ratio']:.1f} | {s['median_ratio']:.1f} |"
        )
    return "\n".join(lines) + "\n"


def capture_comparison(inair: dict, tabletop: dict) -> str:
    """Markdown: per hand the capture summary (``capture_map.capture_summary``) of the in-air
    press beside the tabletop map's."""
    lines = [
        "| hand | where | translation grid inserted | centred square half-width mm | yaws inserted deg |",
        "|---|---|---|---|---|",
    ]
    for config in sorted(set(inair) | set(tabletop)):
        for where, summary in (("in air", inair), ("tabletop", tabletop)):
            s = summary.get(config)
            if s is None:
                continue
            yaws = ", ".join(f"{y:g}" for y in s["yaws_inserted_deg"]) or "none"
            lines.append(
                f"| {config} | {where} | {s['grid_inserted']} | {s['square_half_width_mm']:g} | {yaws} |"
            )
    return "\n".join(lines) + "\n"


def held_rates(rows: list[dict]) -> dict:
    """{scenario: {config: (held, n)}} of table 3's scenarios."""
    return {
        scenario: {
            c: (sum(r["outcome"] == "held" for r in rs), len(rs))
            for c in CONFIGS
            if (rs := scenario_rows(rows, scenario, c))
        }
        for scenario in SCENARIOS
    }


def inair_findings(rows: list[dict], doubled: dict) -> str:
    """What the stored in-air rows measured, as Markdown: the pull test's rate per configuration
    and scenario with the in-hand localization's gain, the commonest failure, and the relative
    error against the tabletop's (``doubling``)."""
    lines = []
    for scenario, by in held_rates(rows).items():
        if not by:
            continue
        cells = []
        for c, (k, n) in by.items():
            w = wilson(k, n)
            cells.append(
                f"{c} {100 * w.value:.0f}% [{100 * w.low:.0f}, {100 * w.high:.0f}] (n={n})"
            )
        gains = [
            f"{iol} - {plain} = {100 * (by[iol][0] / by[iol][1] - by[plain][0] / by[plain][1]):+.0f}"
            for plain, iol in (("H", "HI"), ("S", "SI"))
            if plain in by and iol in by
        ]
        fails = _failures(scenario_rows(rows, scenario))
        top = max(fails, key=fails.get) if fails else None
        text = f"- **{scenario}**: held after the pull test: " + ", ".join(cells)
        if gains:
            text += "; in-hand localization's gain, points: " + ", ".join(gains)
        if top:
            text += f"; commonest failure: {top} ({fails[top]} of {sum(fails.values())} failures)"
        lines.append(text + ".")
    ratios = [
        f"{c} {s['median_ratio']:.1f}x (RMS {s['ratio']:.1f}x)"
        for c, s in doubled.items()
        if s["n"]
    ]
    if ratios:
        lines.append(
            "- **Relative error before the press**, in air against the tabletop's placement error "
            "(median, complete scenario): "
            + ", ".join(ratios)
            + ' (the paper expects "doubles": 2x).'
        )
    return "\n".join(lines)
